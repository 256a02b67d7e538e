r"""The null-space-based behavioural (NSB) controller of the thesis (chapter 3).

Avoidance is the top-priority behaviour; the path behaviour acts in its null space:

.. math::

    \dot q_o &= J_o^+ \gamma_o (\sigma_d - \sigma) + (I - J_o^+ J_o)\, \dot q_g,
        \qquad \sigma_d = 0,\ \dot\sigma_d = 0 \\
    \dot q_g &= J_g^+ (\dot x_d + \gamma_g e) \\
    \dot q &= \lambda \dot q_o + (1 - \lambda) \dot q_g

:math:`J_o` is a single row, so its pseudo-inverse is the closed form
:math:`J_o^+ = J_o^T / (J_o J_o^T)`; when :math:`\|J_o\|^2 <` :data:`JO_TINY` (no spring
compressed, or their pushes cancel) the avoidance task contributes nothing and the projector
is I. :math:`J_g^+` is the damped least-squares inverse of
:class:`~springskin.control.dls.DampedLeastSquares`, optionally weighted per joint (below);
:math:`\lambda` comes from a
:mod:`task combination function <springskin.control.combination>`; the result passes the
:class:`~springskin.control.safety.SafetyEnvelope` last.

Joint weights (an option of springskin, not of the thesis, whose pseudo-inverses are the plain
:math:`J^T (J J^T)^{-1}`): a per-joint cost :math:`W = \mathrm{diag}(w)` is the joint-space
metric of both behaviours' least-norm solutions,

.. math::

    J_{g,W}^+ = W^{-1} J_g^T (J_g W^{-1} J_g^T + \mu^2 I)^{-1}, \qquad
    J_{o,W}^+ = W^{-1} J_o^T / (J_o W^{-1} J_o^T),

the first computed as the plain damped solution for :math:`J_g S` scaled by
:math:`S = W^{-1/2}`; :math:`J_o J_{o,W}^+ = 1` still, so the avoidance task keeps its exact
decay :math:`\dot\sigma = -\gamma_o \sigma` at :math:`\lambda = 1`, and
:math:`I - J_{o,W}^+ J_o` is still a projector onto the null space of :math:`J_o`. On a
mobile manipulator the plain solution puts most of the path velocity on the base's prismatic
joints (1 m of motion per m, against a lever arm of a few decimetres for a revolute arm joint);
when springs hold the base back, only the arm's small share of that solution remains after the
null-space projection and the path error decays many times slower than :math:`\gamma_g`
(case 5: 96 % of the path velocity on the base, the error falling 7 cm in 60 s). A larger cost
on the base joints hands the reach to the arm. ``None`` (all ones) is the thesis's law.

Two more options of springskin, both off (0) by default, which is the thesis's law:
``escape_gain`` slides around an obstacle the path runs into head-on, in the avoidance task's
null space (:mod:`springskin.control.escape`); ``closing_gain`` grows each spring with its
sensor's measured closing speed (:mod:`springskin.control.closing`); ``sidestep_gain`` turns
the springs' pushes out of the line of an obstacle approaching faster than the robot can
retreat (:mod:`springskin.control.sidestep`).

Two backends, chosen once at construction (``jit``): the numpy reference below
(:class:`~springskin.control.skeleton.ControllerSkeleton` classifies the readings and evaluates
the springs, :meth:`NSBController._law` runs the law) and the fused compiled step of
:mod:`springskin.control._kernels`, which compiles the law's
:func:`~springskin.control.law.avoidance_correction` and :func:`blend` (and the task
combination functions, the springs' formulas, the orientation error, the CLIK velocity
:func:`~springskin.control.dls.path_velocity`, the least-squares solves and the safety rules
of their modules) instead of copying them.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from springskin._jit import jit_enabled
from springskin.control import validate as _validate
from springskin.control.closing import ClosingSpeed
from springskin.control.combination import (
    ArctanCombination,
    CrispCombination,
    LinearCombination,
    TaskCombination,
)
from springskin.control.dls import DampedLeastSquares, path_velocity
from springskin.control.escape import TANGENT_TAU, escape_velocity, new_escape_state
from springskin.control.law import JO_TINY, avoidance_coefficient, avoidance_correction, blend
from springskin.control.params import Combination, Gains
from springskin.control.safety import ZEROED_COMMAND
from springskin.control.sidestep import SidestepTracker
from springskin.control.skeleton import ControllerSkeleton, kernel_readings, zero_reason
from springskin.control.tasks import Sensed
from springskin.control.types import Command, Diagnostics, InvalidParameter, Limits, TickInput

__all__ = [
    "JO_TINY",
    "NSBController",
    "avoidance_coefficient",
    "blend",
    "null_projector",
    "row_pinv",
]

#: The task combination functions the compiled step knows (any other runs the numpy step).
_BUILTIN = (CrispCombination, ArctanCombination, LinearCombination)

_kernels = None  # springskin.control._kernels, imported when a controller first needs it


def _load_kernels():
    """Import the compiled kernels (and numba) on first use."""
    global _kernels
    if _kernels is None:
        from springskin.control import _kernels as kernels

        _kernels = kernels
    return _kernels


def row_pinv(J_o: np.ndarray) -> np.ndarray:
    """The pseudo-inverse of a 1 x n row: :math:`J_o^T / (J_o J_o^T)`, zero when tiny.

    Args:
        J_o: (n,) the row.

    Returns:
        (n,) :math:`J_o^+` (a column, stored flat).
    """
    norm2 = float(J_o @ J_o)
    if not norm2 >= JO_TINY:
        return np.zeros_like(J_o, dtype=float)
    return J_o / norm2


def null_projector(J_o: np.ndarray) -> np.ndarray:
    """The null-space projector :math:`P = I - J_o^+ J_o` (I when :math:`J_o` is tiny).

    Args:
        J_o: (n,) the row.

    Returns:
        (n, n) P; symmetric, idempotent, :math:`J_o P = 0`.
    """
    return np.eye(J_o.shape[0]) - np.outer(row_pinv(J_o), J_o)


class NSBController(ControllerSkeleton):
    r"""NSB obstacle avoidance with a task combination function.

    Args:
        n: number of joints.
        limits: joint limits (applied by the safety envelope).
        dt: tick length :math:`t_s` [s].
        combination: the task combination function :math:`\lambda(m)`.
        task: path task name, ``position``, ``pose`` or ``planar``.
        gamma_o: avoidance gain :math:`\gamma_o` [1/s], > 0.
        gamma_g: path gain :math:`\gamma_g` [1/s], > 0.
        dls: the path task's damped least-squares solver (default settings when None).
        name: the registry name; ``nsb-<combination.name>`` when None.
        joint_weights: (n,) per-joint costs :math:`w_j > 0`, the joint-space metric of both
            behaviours' least-norm solutions (see the module docstring); None is the thesis's
            unweighted law.
        escape_gain: :math:`k_e \ge 0`, the deadlock escape of
            :mod:`springskin.control.escape`; 0 is the thesis's law.
        closing_gain: :math:`k_c \ge 0` [s], springs grown by each sensor's closing speed
            (:mod:`springskin.control.closing`); 0 is the thesis's law.
        closing_bandwidth: :math:`\omega` [rad/s] of the closing-speed observers, > 0.
        sidestep_gain: :math:`k_s \ge 0`, the sidestep of :mod:`springskin.control.sidestep`;
            0 is the thesis's law.
        sidestep_speed: :math:`v_r` [m/s], the robot's straight retreat speed, > 0.
        sidestep_bandwidth: :math:`\omega` [rad/s] of the sidestep's observers, > 0.
        jit: step with the compiled kernel of :mod:`springskin.control._kernels` (same law,
            same numbers to rounding, a few times faster); None follows
            :func:`springskin._jit.jit_enabled`. False runs the numpy reference, as does a
            combination function other than the three built-in ones (whose closing-speed
            observers still run compiled when jit is not False). Chosen once, here.

    Raises:
        InvalidParameter: a parameter has the wrong type or value.
        InvalidName: unknown task.
    """

    def __init__(
        self,
        n: int,
        limits: Limits,
        dt: float,
        combination: TaskCombination,
        *,
        task: str = "position",
        gamma_o: float = 1.0,
        gamma_g: float = 2.0,
        dls: DampedLeastSquares | None = None,
        name: str | None = None,
        joint_weights: object = None,
        escape_gain: float = 0.0,
        closing_gain: float = 0.0,
        closing_bandwidth: float = 10.0,
        sidestep_gain: float = 0.0,
        sidestep_speed: float = 0.8,
        sidestep_bandwidth: float = 5.0,
        jit: bool | None = None,
    ) -> None:
        if not callable(combination):
            raise InvalidParameter("combination", "a task combination function")
        if name is None:
            name = f"nsb-{getattr(combination, 'name', 'custom')}"
        if jit is not None and not isinstance(jit, bool):
            raise InvalidParameter("jit", f"true, false or unset, got {jit!r}")
        # The kernel knows the three built-in combination functions (by their formula code);
        # any other callable runs the numpy step. The closing-speed observers do not read the
        # combination: they follow the requested backend either way.
        requested = jit_enabled() if jit is None else jit
        jit = requested and type(combination) in _BUILTIN
        super().__init__(n, limits, dt, task=task, name=name, jit=jit)
        if joint_weights is None:
            self.joint_weights: tuple[float, ...] | None = None
            self._path_scale = np.ones(self.n)
        else:
            self.joint_weights = _validate.positive_vector("joint_weights", joint_weights, self.n)
            self._path_scale = 1.0 / np.sqrt(np.array(self.joint_weights))
        self._path_scale.setflags(write=False)
        self._weighted = bool(np.any(self._path_scale != 1.0))  # as NSBConstants.weighted
        self._scale_list = self._path_scale.tolist()
        self.combination = combination
        self.gamma_o = _validate.positive("gamma_o", gamma_o)
        self.gamma_g = _validate.positive("gamma_g", gamma_g)
        self.dls = DampedLeastSquares() if dls is None else dls
        if not isinstance(self.dls, DampedLeastSquares):
            raise InvalidParameter("dls", f"a DampedLeastSquares, got {type(dls).__name__}")
        self.escape_gain = _validate.nonnegative("escape_gain", escape_gain)
        self._escape = new_escape_state()
        self._escape_alpha = self.dt / (TANGENT_TAU + self.dt)
        self.closing_gain = _validate.nonnegative("closing_gain", closing_gain)
        self.closing_bandwidth = _validate.positive("closing_bandwidth", closing_bandwidth)
        self._closing = (
            ClosingSpeed(self.closing_gain, self.closing_bandwidth, self.dt, jit=requested)
            if self.closing_gain > 0.0
            else None
        )
        self.sidestep_gain = _validate.nonnegative("sidestep_gain", sidestep_gain)
        self.sidestep_speed = _validate.positive("sidestep_speed", sidestep_speed)
        self.sidestep_bandwidth = _validate.positive("sidestep_bandwidth", sidestep_bandwidth)
        self._sidestep = (
            SidestepTracker(
                self.sidestep_gain, self.sidestep_speed, self.sidestep_bandwidth, self.dt
            )
            if self.sidestep_gain > 0.0
            else None
        )
        if self.jit:
            self._bind_kernel()
        self._law_step = self._step  # the step of the chosen backend
        if self._closing is not None or self._sidestep is not None:
            self._step = self._options_step

    def _bind_kernel(self) -> None:
        """Make the kernel's constants once and bind the compiled step."""
        kernels = _load_kernels()
        self._m = kernels.TASK_CODES[self.task.name]
        lo_dt, hi_dt = self.safety.bounds_per_tick
        self._constants = kernels.nsb_constants(
            gamma_o=self.gamma_o,
            gamma_g=self.gamma_g,
            jo_tiny=JO_TINY,
            mu2_max=self.dls.damping * self.dls.damping,
            inv_t2=1.0 / (self.dls.threshold * self.dls.threshold),
            comb_code=self.combination.code,
            comb_param=self.combination.param,
            task_code=self._m,
            path_scale=self._path_scale,
            lo_dt=lo_dt,
            hi_dt=hi_dt,
            inv_dt=self.safety.inv_dt,
            inv_vmax=self.safety.inv_vmax,
            escape_gain=self.escape_gain,
            escape_alpha=self._escape_alpha,
        )
        # One float array: numba's dispatcher types each item of a tuple on every call.
        self._consts = kernels.pack_nsb(self._constants)
        self._kernel = kernels.step
        self._reasons = kernels.SAFETY_REASONS
        self._step = self._kernel_step

    # -- what it is --------------------------------------------------------------------------
    def _parameters(self) -> tuple[Gains, Combination | None, dict[str, Any]]:
        comb = self.combination
        typed = None
        if type(comb) in _BUILTIN:
            typed = Combination(
                comb.name,
                **({"K": comb.param} if comb.code == ArctanCombination.code else {}),
                **({"eps": comb.param} if comb.code == LinearCombination.code else {}),
            )
        extra: dict[str, Any] = {
            "dls_damping": self.dls.damping,
            "dls_threshold": self.dls.threshold,
            "escape_gain": self.escape_gain,
            "closing_gain": self.closing_gain,
            "closing_bandwidth": self.closing_bandwidth,
        }
        if self.sidestep_gain > 0.0:
            extra["sidestep_gain"] = self.sidestep_gain
            extra["sidestep_speed"] = self.sidestep_speed
            extra["sidestep_bandwidth"] = self.sidestep_bandwidth
        if self.joint_weights is not None:
            extra["joint_weights"] = self.joint_weights
        return Gains(self.gamma_o, self.gamma_g), typed, extra

    def _repr_fields(self) -> dict[str, Any]:
        return {
            "gamma_o": self.gamma_o,
            "gamma_g": self.gamma_g,
            "combination": self.combination,
            "dls": self.dls,
            "joint_weights": self.joint_weights,
            "escape_gain": self.escape_gain,
            "closing_gain": self.closing_gain,
            "closing_bandwidth": self.closing_bandwidth,
            "sidestep_gain": self.sidestep_gain,
        }

    def _reset_state(self) -> None:
        """Forget the escape's side, the closing-speed estimates and the sidestep's."""
        self._escape = new_escape_state()
        if self._closing is not None:
            self._closing.reset()
        if self._sidestep is not None:
            self._sidestep.reset()

    @property
    def escape_side(self) -> int:
        """The escape's side: +1 counterclockwise about the obstacle seen from above, -1 not."""
        return int(self._escape[0])

    @property
    def escaping(self) -> bool:
        """True while an escape episode holds its side (see :mod:`springskin.control.escape`)."""
        return bool(self._escape[1])

    @property
    def closing_speed(self) -> np.ndarray | None:
        """(N,) each sensor's closing speed [m/s] at the last tick; None when the option is off."""
        return None if self._closing is None else self._closing.closing

    @property
    def sidestep_activation(self) -> np.ndarray | None:
        """(N,) each sensor's sidestep activation :math:`a_k` at the last tick; None: off."""
        return None if self._sidestep is None else self._sidestep.activation.copy()

    # -- the tick ----------------------------------------------------------------------------
    def _options_step(self, inp: TickInput) -> Command:
        """The backend's step on this tick's input, the options applied first (when on).

        The closing springs grow the rest lengths and thresholds, then the sidestep turns
        the directions. The input is validated first (when N changes, as the law's step
        does), since the observers read its sensor points and directions.
        """
        if len(inp.distance) != self._N:
            self._resize(inp)
        if self._closing is not None:
            inp = self._closing.apply(inp)
        if self._sidestep is not None:
            inp = self._sidestep.apply(inp)
        return self._law_step(inp)

    def _law(self, inp: TickInput, sensed: Sensed) -> Command:
        """The NSB law on numpy arrays: the reference the compiled step is tested against."""
        spring = sensed.spring
        lam = self.combination(sensed.margin)
        e, J, xdot = self.task.evaluate(inp)
        mu2_max = self.dls.damping * self.dls.damping
        inv_t2 = 1.0 / (self.dls.threshold * self.dls.threshold)
        # W^-1 J^T (J W^-1 J^T + mu^2 I)^-1 v = S (J S)^+_DLS v, S = W^-1/2
        qdot_g, v = path_velocity(  # lists of floats: the plain loop runs faster on them
            J,
            xdot.tolist(),
            e.tolist(),
            self.gamma_g,
            self._path_scale,
            self._weighted,
            mu2_max,
            inv_t2,
        )
        J_o = spring.J_o
        sigma = spring.sigma
        if spring.norm2 >= JO_TINY:
            corr = np.empty(self.n)  # J_o^+_W (gamma_o (0 - sigma) - J_o qdot_g)
            avoidance_correction(
                J_o.tolist(),
                qdot_g.tolist(),
                self._scale_list,
                self._weighted,
                self.gamma_o,
                sigma,
                spring.norm2,
                corr,
            )
            if self.escape_gain > 0.0:
                if lam != 0.0:
                    escaping, qdot_e = escape_velocity(
                        J_o,
                        qdot_g,
                        J,
                        v,
                        xdot,
                        self._path_scale,
                        mu2_max,
                        inv_t2,
                        self.escape_gain,
                        JO_TINY,
                        self._escape_alpha,
                        self._escape,
                    )
                    if escaping:
                        corr = corr + qdot_e
                else:
                    self._escape[1] = 0.0
            qdot_o = qdot_g + corr
            qdot = blend(lam, qdot_g, corr)
        else:
            qdot_o = qdot = qdot_g
            self._escape[1] = 0.0
        out, limited = self._safe(qdot, inp.q, qdot_g, spring)
        return self._command(sensed, out, limited, lam, qdot_o, qdot_g, e)

    def _kernel_step(self, inp: TickInput) -> Command:
        """The step through the fused kernel :func:`springskin.control._kernels.step`."""
        if len(inp.distance) != self._N:
            self._resize(inp)
        n, N, m = self.n, self._N, self._m
        fbuf = np.empty(4 * n + m + N)
        bbuf = np.empty(2 * N, np.bool_)
        code, sigma, lam, d_min = self._kernel(
            self._consts,
            kernel_readings(inp),
            (inp.q, inp.x, inp.x_d, inp.R, inp.R_d, inp.jac_g, inp.xdot_d),
            fbuf,
            bbuf,
            self._escape,
        )
        out, qdot_o, qdot_g, J_o = (
            fbuf[:n],
            fbuf[n : 2 * n],
            fbuf[2 * n : 3 * n],
            fbuf[3 * n : 4 * n],
        )
        limited = self._reasons[code]
        if code == ZEROED_COMMAND:  # which input was non-finite
            limited = zero_reason(qdot_g, J_o, sigma)
        diag = Diagnostics(
            sigma,
            fbuf[4 * n + m :],
            J_o,
            lam,
            d_min,
            bbuf[:N],
            bbuf[N:],
            qdot_o,
            qdot_g,
            limited,
            fbuf[4 * n : 4 * n + m],
        )
        return Command(out, diag)
