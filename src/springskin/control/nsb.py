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
sensor's measured closing speed (:mod:`springskin.control.closing`).
"""

from __future__ import annotations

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
from springskin.control.dls import DampedLeastSquares
from springskin.control.escape import TANGENT_TAU, escape_velocity, new_escape_state
from springskin.control.readings import ReadingClassifier
from springskin.control.safety import SafetyEnvelope
from springskin.control.tasks import make_path_task, sensed_springs
from springskin.control.types import Command, Diagnostics, InvalidParameter, Limits, TickInput

__all__ = ["JO_TINY", "NSBController", "null_projector", "row_pinv"]

#: Below this squared norm of :math:`J_o` [m⁴] the avoidance task is treated as absent.
JO_TINY = 1e-12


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


class NSBController:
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
        jit: step with the compiled kernel of :mod:`springskin.control._kernels` (same law,
            same numbers to rounding, a few times faster); None follows
            :func:`springskin._jit.jit_enabled`. False runs the numpy reference, as does a
            combination function other than the three built-in ones.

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
        jit: bool | None = None,
    ) -> None:
        self.n = _validate.positive_int("n", n)
        if joint_weights is None:
            self.joint_weights: tuple[float, ...] | None = None
            self._path_scale = np.ones(self.n)
        else:
            self.joint_weights = _validate.positive_vector("joint_weights", joint_weights, self.n)
            self._path_scale = 1.0 / np.sqrt(np.array(self.joint_weights))
        self._path_scale.setflags(write=False)
        self.safety = SafetyEnvelope(limits, dt)
        if limits.n != self.n:
            raise InvalidParameter("limits", f"limits for n={self.n} joints, got {limits.n}")
        if not callable(combination):
            raise InvalidParameter("combination", "a task combination function")
        self.combination = combination
        self.task = make_path_task(task)
        self.gamma_o = _validate.positive("gamma_o", gamma_o)
        self.gamma_g = _validate.positive("gamma_g", gamma_g)
        self.dls = DampedLeastSquares() if dls is None else dls
        if not isinstance(self.dls, DampedLeastSquares):
            raise InvalidParameter("dls", f"a DampedLeastSquares, got {type(dls).__name__}")
        self.name = name if name is not None else f"nsb-{getattr(combination, 'name', 'custom')}"
        self._N = -1
        self._readings = ReadingClassifier(0)
        self.escape_gain = _validate.nonnegative("escape_gain", escape_gain)
        self._escape = new_escape_state()
        self._escape_alpha = self.safety.dt / (TANGENT_TAU + self.safety.dt)
        self.closing_gain = _validate.nonnegative("closing_gain", closing_gain)
        self.closing_bandwidth = _validate.positive("closing_bandwidth", closing_bandwidth)
        self._closing = (
            ClosingSpeed(self.closing_gain, self.closing_bandwidth, self.safety.dt)
            if self.closing_gain > 0.0
            else None
        )
        if jit is not None and not isinstance(jit, bool):
            raise InvalidParameter("jit", f"true, false or unset, got {jit!r}")
        # The kernel knows the three built-in combination functions; any other callable runs
        # the numpy step.
        builtin = type(combination) in (CrispCombination, ArctanCombination, LinearCombination)
        self.jit = (jit_enabled() if jit is None else jit) and builtin
        if self._closing is not None:
            self._closing.jit = self.jit
        if self.jit:
            kernels = _load_kernels()
            self._task_code = kernels.TASK_CODES[self.task.name]
            self._lo_dt, self._hi_dt = self.safety.bounds_per_tick
            self._mu2 = self.dls.damping * self.dls.damping
            self._inv_t2 = 1.0 / (self.dls.threshold * self.dls.threshold)
            comb = type(combination)
            self._comb_code = kernels.COMBINATION_CODES[comb.__name__]
            self._comb_param = float(getattr(combination, "K", getattr(combination, "eps", 0)))

    @property
    def limits(self) -> Limits:
        """The joint limits."""
        return self.safety.limits

    @property
    def dt(self) -> float:
        """The tick length [s]."""
        return self.safety.dt

    def _resize(self, inp: TickInput) -> None:
        self._N = inp.check(self.n)
        self._readings = ReadingClassifier(self._N)

    def reset(self) -> None:
        """Forget the sensor count seen last (inputs are validated again on the next step).

        Also forgets the escape's side and the closing-speed estimates.
        """
        self._N = -1
        self._escape = new_escape_state()
        if self._closing is not None:
            self._closing.reset()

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

    def step(self, inp: TickInput) -> Command:
        """Compute one tick's command (see the module docstring for the law).

        Non-finite readings are legal input: the floating-point warnings they would raise
        are silenced inside ``step`` and their values never reach the command.

        Args:
            inp: this tick's readings, kinematics and path.

        Returns:
            The limited command and its diagnostics.

        Raises:
            InvalidParameter: the input's shapes do not fit (checked when N changes).
        """
        if self._closing is not None:
            inp = self._closing.apply(inp)
        if self.jit:
            return self._step_jit(inp)
        return self._step_numpy(inp)

    @np.errstate(invalid="ignore", over="ignore", divide="ignore")
    def _step_numpy(self, inp: TickInput) -> Command:
        """:meth:`step` as numpy expressions: the reference the kernels are tested against."""
        if len(inp.distance) != self._N:
            self._resize(inp)
        d_eff, failed, d_min, margin, _, spring = sensed_springs(self._readings, inp)
        lam = self.combination(margin)
        e, J, xdot = self.task.evaluate(inp)
        if self.joint_weights is None:
            qdot_g = self.dls.clik(J, xdot, e, self.gamma_g)
        else:  # W^-1 J^T (J W^-1 J^T + mu^2 I)^-1 v = S (J S)^+_DLS v, S = W^-1/2
            scale = self._path_scale
            qdot_g = scale * self.dls.clik(J * scale, xdot, e, self.gamma_g)
        J_o = spring.J_o
        sigma = spring.sigma
        if spring.norm2 >= JO_TINY:
            if self.joint_weights is None:
                coef = (-self.gamma_o * sigma - float(np.dot(J_o, qdot_g))) / spring.norm2
                corr = J_o * coef  # J_o^+ (gamma_o (0 - sigma) - J_o qdot_g)
            else:  # the same with J_o^+_W = W^-1 J_o^T / (J_o W^-1 J_o^T)
                winv_J_o = self._path_scale * self._path_scale * J_o
                coef = (-self.gamma_o * sigma - float(np.dot(J_o, qdot_g))) / float(
                    np.dot(J_o, winv_J_o)
                )
                corr = winv_J_o * coef
            if self.escape_gain > 0.0:
                if lam != 0.0:
                    qdot_e = escape_velocity(
                        J_o,
                        qdot_g,
                        J,
                        xdot + self.gamma_g * e,
                        xdot,
                        self._path_scale,
                        self.dls,
                        self.escape_gain,
                        JO_TINY,
                        self._escape_alpha,
                        self._escape,
                    )
                    if qdot_e is not None:
                        corr = corr + qdot_e
                else:
                    self._escape[1] = 0.0
            qdot_o = qdot_g + corr
            if lam == 1.0:
                qdot = qdot_o
            elif lam == 0.0:
                qdot = qdot_g
            else:  # lam qdot_o + (1 - lam) qdot_g = qdot_g + lam corr
                corr *= lam
                corr += qdot_g
                qdot = corr
        else:
            qdot_o = qdot = qdot_g
            self._escape[1] = 0.0
        out, limited = self.safety.apply(qdot, inp.q)
        if limited is not None and limited[0] == "z":
            limited = _zero_reason(limited, qdot_g, spring.J_o, sigma)
        diag = Diagnostics(
            sigma,
            spring.eps,
            J_o,
            lam,
            d_min,
            spring.active,
            failed,
            qdot_o,
            qdot_g,
            limited,
            e,
        )
        return Command(out, diag)

    def _step_jit(self, inp: TickInput) -> Command:
        """:meth:`step` through the fused kernel :func:`springskin.control._kernels.step`."""
        if len(inp.distance) != self._N:
            self._resize(inp)
        k = _kernels
        safety = self.safety
        n, N, m = self.n, self._N, self._task_code
        fbuf = np.empty(4 * n + m + N)
        bbuf = np.empty(2 * N, np.bool_)
        code, sigma, lam, d_min = k.step(
            inp.distance,
            inp.direction,
            inp.valid,
            inp.enabled,
            inp.threshold,
            inp.rest_length,
            inp.sensor_jac,
            self._comb_code,
            self._comb_param,
            self.gamma_o,
            JO_TINY,
            m,
            inp.x,
            inp.x_d,
            inp.R,
            inp.R_d,
            inp.jac_g,
            inp.xdot_d,
            self.gamma_g,
            self._path_scale,
            self._mu2,
            self._inv_t2,
            inp.q,
            self._lo_dt,
            self._hi_dt,
            safety.inv_dt,
            safety.inv_vmax,
            fbuf,
            bbuf,
            self.escape_gain,
            self._escape_alpha,
            self._escape,
        )
        out, qdot_o, qdot_g, J_o = (
            fbuf[:n],
            fbuf[n : 2 * n],
            fbuf[2 * n : 3 * n],
            fbuf[3 * n : 4 * n],
        )
        limited = k.SAFETY_REASONS[code]
        if code == 4:
            limited = _zero_reason(limited, qdot_g, J_o, sigma)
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

    def __repr__(self) -> str:
        return (
            f"NSBController(name={self.name!r}, n={self.n}, task={self.task.name!r}, "
            f"gamma_o={self.gamma_o!r}, gamma_g={self.gamma_g!r}, "
            f"combination={self.combination!r}, dls={self.dls!r}, "
            f"joint_weights={self.joint_weights!r}, escape_gain={self.escape_gain!r}, "
            f"closing_gain={self.closing_gain!r}, closing_bandwidth={self.closing_bandwidth!r}, "
            f"dt={self.dt!r}, "
            f"limits={self.limits!r})"
        )


def _zero_reason(limited: str, qdot_g: np.ndarray, J_o: np.ndarray, sigma: float) -> str:
    """Name the stage that produced a non-finite command (slow path, zeroed ticks only)."""
    if limited != "zeroed: non-finite command":
        return limited
    if not np.isfinite(qdot_g).all():
        return "zeroed: non-finite path task (x, x_d, xdot_d, R, R_d or jac_g)"
    if not (np.isfinite(J_o).all() and np.isfinite(sigma)):
        return "zeroed: non-finite avoidance task"
    return limited
