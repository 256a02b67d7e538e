r"""``qp-damper``: the velocity-damper obstacle avoidance solved as a quadratic program.

The formulation of the velocity damper (Faverjon and Tournassoud 1987) as used by mink's
``CollisionAvoidanceLimit`` and the NEO controller (Haviland and Corke 2021), on the same
proximity readings as the NSB controllers. Each tick, the decision variable is the joint
velocity :math:`\dot q \in \mathbb{R}^n`:

.. math::

    \min_{\dot q}\ & \tfrac12 \|J \dot q - v\|^2 + \tfrac12 \mu \|\dot q\|^2,
        \qquad v = \dot x_d + \gamma_g e \\
    \text{s.t.}\ & v_k^T J_{s_k} \dot q \le \xi \frac{d_k - d_s}{d_i - d_s}
        \quad \text{for every counted sensor with } d_k \le d_i \\
    & \max\left(-\dot q_{max},\ \min\left(\frac{q_{min} - q}{t_s}, 0\right)\right)
        \le \dot q \le
        \min\left(\dot q_{max},\ \max\left(\frac{q_{max} - q}{t_s}, 0\right)\right)

- e, J and :math:`\dot x_d` are the path task's error, Jacobian and desired velocity
  (:mod:`~springskin.control.tasks`: ``position``, ``pose`` or ``planar``), so without active
  constraints the solution is the closed-loop inverse kinematics of the NSB controllers with
  the fixed damping :math:`\mu`: :math:`\dot q = J^T (J J^T + \mu I)^{-1} v`.
- :math:`v_k^T J_{s_k} \dot q` is sensor k's approach speed toward the obstacle it sees
  (:math:`v_k` points from the sensor to the obstacle, so :math:`\dot d_k = -v_k^T J_{s_k}
  \dot q` for a standing obstacle). Inside the influence distance :math:`d_i` the allowed
  approach speed falls linearly from :math:`\xi` to 0 at the stopping distance :math:`d_s`;
  inside :math:`d_s` the bound is negative, so the sensor must move away.
- The joint bounds are the position limits as velocity bounds over one tick intersected with
  the speed limits; like the :class:`~springskin.control.safety.SafetyEnvelope` they always
  contain 0, so a joint already past a limit may stay or move back.

Sensors count as in every controller (:mod:`~springskin.control.readings`): failed, disabled
and non-finite readings are left out, and so is a sensor whose Jacobian row is non-finite
(reported as failed).

**Defaults.** :math:`d_i = r_k`, each sensor's spring rest length, so the damper sees the same
obstacles as the springs of the NSB controllers; :math:`d_s = f_k`, each sensor's supervisor
threshold (``d_s_fraction`` = 1), where the NSB controllers are in full avoidance, so both
keep the sensors near the same distance. The damper holds the *sensor points* at
:math:`d_s`, not the hull between or beyond them, so a small stopping distance does not
protect the robot. In kinematic runs of the case studies (defaults otherwise): a constant
:math:`d_s = 0.02` m lets case 1's sphere reach the chassis between two base sensors;
:math:`f_k/4` and :math:`f_k/2` still collide in cases 2, 3 and 4 (a walking person, the
gripper around its sensor, the ball); :math:`f_k` leaves cases 1, 2, 3 and 5 free of contact
(case 4's ball still touches the gripper palm, which carries no sensor there).
:math:`\xi = 0.5` m/s: a sensor at :math:`d_i` may approach at 0.5 m/s, twice the youBot
base's path speed in the case studies, and a sensor inside :math:`d_s` retreats at up to
:math:`\xi\, d_s / (d_i - d_s)`. :math:`\mu = 10^{-3}`, about the NSB controllers' damping
at a singularity (:math:`0.04^2`), enough for a strictly convex QP and small against the
task's singular values away from singularities. :math:`d_i - d_s` is floored at
:data:`MIN_DAMPER_SPAN` so the bound stays finite when a rest length is at most :math:`d_s`.

**Solver.** The QP is dense and tiny (n variables, n box bounds and one row per sensor in
range), so a dense active-set solver fits: DAQP (Arnström, Bemporad and Axehill 2022), a dual
active-set method in C, solves it in a few microseconds and is the default. It is called
through its own API (``daqp.solve``), which needs neither qpsolvers nor SciPy: on the youBot's
problems (n = 8, a few damper rows, speed limits active) the call takes 5 to 7 µs, while
``qpsolvers.solve_qp(..., solver="daqp")`` on the same problem takes about 14 µs (its checks
and conversions) and makes the whole step about 1.4 times as long. ``via_qpsolvers=True``
uses qpsolvers, and with it any solver qpsolvers offers by name. The solver packages are
imported when a controller is built, not when this module is.

**When the QP has no solution.** With every damper bound :math:`\ge 0` the QP is feasible
(:math:`\dot q = 0` satisfies everything). It can be infeasible only when sensors inside
:math:`d_s` ask for retreats that the joint bounds or each other forbid; then the damper
bounds are relaxed to :math:`\max(\cdot, 0)` ("approach no further", always feasible) and the
QP is solved again, reported as ``"relaxed: ..."``. A non-finite path task (x, x_d, xdot_d,
R, R_d or jac_g) is dropped: the QP then minimises :math:`\|\dot q\|^2` under the same
constraints (zero unless a sensor must retreat), reported as ``"avoidance only: ..."``. If
the solver still fails, or the joint positions are not finite, the command is zero with a
``"zeroed: <reason>"``. ``step`` never raises on readings or solver failures.

**Diagnostics.** ``sigma``, ``eps``, ``J_o`` and ``active`` are the spring quantities computed
as in the NSB controllers (for comparison, not used by the law); ``lam`` is 1 when a damper
constraint is active at the solution (positive multiplier), else 0; ``qdot_o`` and ``qdot_g``
are both the solution; ``limited`` is None, ``"velocity"``, ``"position"`` or
``"velocity+position"`` when a joint bound from the speed or the position limits is active at
the solution, or one of the fallback reasons above.
"""

from __future__ import annotations

import importlib.util
import math
from ctypes import c_int
from typing import Any, NamedTuple

import numpy as np

from springskin.control import validate as _validate
from springskin.control.params import Gains
from springskin.control.skeleton import ControllerSkeleton
from springskin.control.tasks import Sensed
from springskin.control.types import Command, InvalidParameter, Limits, TickInput
from springskin.errors import PeerUnavailable

__all__ = [
    "DAMPER_DEFAULTS",
    "DamperProblem",
    "MIN_DAMPER_SPAN",
    "PeerUnavailable",
    "QPDamperController",
    "qp_damper_available",
]

#: Default damper parameters: d_i (None: each sensor's rest length) [m], d_s (None: each
#: sensor's threshold times d_s_fraction) [m], d_s_fraction, xi [m/s], mu (regulariser weight,
#: task units² per joint unit²).
DAMPER_DEFAULTS: dict[str, Any] = {
    "d_i": None,
    "d_s": None,
    "d_s_fraction": 1.0,
    "xi": 0.5,
    "mu": 1e-3,
}

#: Floor of :math:`d_i - d_s` in the damper bound [m].
MIN_DAMPER_SPAN = 1e-3

#: A multiplier above this counts as an active constraint.
_ACTIVE_TOL = 1e-12
#: DAQP's "no bound".
_NO_BOUND = 1e30
_sum = np.add.reduce
_min = np.minimum.reduce
_max = np.maximum.reduce
_TASK_DROPPED = "avoidance only: non-finite path task (x, x_d, xdot_d, R, R_d or jac_g)"


def qp_damper_available() -> bool:
    """True when DAQP, the default solver of ``qp-damper``, can be imported."""
    try:
        return importlib.util.find_spec("daqp") is not None
    except (ImportError, ValueError):  # a broken or blocked installation
        return False


class DamperProblem(NamedTuple):
    r"""One tick's QP, as copies (the controller keeps its own buffers).

    .. math::

        \min_x \tfrac12 x^T H x + f^T x \quad \text{s.t.} \quad G x \le h,\ lb \le x \le ub

    Attributes:
        H: (n, n) cost matrix :math:`J^T J + \mu I` (I when the task was dropped).
        f: (n,) cost vector :math:`-J^T v` (0 when the task was dropped).
        G: (k, n) damper rows :math:`v_k^T J_{s_k}`.
        h: (k,) damper bounds [m/s].
        lb: (n,) lower joint velocity bounds.
        ub: (n,) upper joint velocity bounds.
        sensors: (k,) the sensor index of each damper row.
        task_dropped: True when the path task was non-finite and left out.
    """

    H: np.ndarray
    f: np.ndarray
    G: np.ndarray
    h: np.ndarray
    lb: np.ndarray
    ub: np.ndarray
    sensors: np.ndarray
    task_dropped: bool


class _DaqpBackend:
    """``daqp.solve`` on the stacked bounds: the first n entries of the bounds are boxes."""

    __slots__ = ("name", "_solve", "_settings")

    def __init__(self, primal_tol: float) -> None:
        try:
            import daqp
        except ImportError:
            raise PeerUnavailable(
                "controller 'qp-damper'", "daqp", "pip install 'qpsolvers[daqp]'"
            ) from None
        self.name = "daqp"
        self._solve = daqp.solve
        self._settings = {"primal_tol": primal_tol}

    def __call__(
        self,
        H: np.ndarray,
        f: np.ndarray,
        A: np.ndarray,
        bu: np.ndarray,
        bl: np.ndarray,
        sense: np.ndarray,
        n: int,
    ) -> tuple[np.ndarray | None, np.ndarray | None, str]:
        try:
            x, _, flag, info = self._solve(H, f, A, bu, bl, sense, **self._settings)
        except Exception as exc:  # a solver error must not stop the control loop
            return None, None, f"daqp raised {type(exc).__name__}"
        if flag > 0:
            return x, info["lam"], ""
        return None, None, f"daqp exit flag {flag}"


class _QpsolversBackend:
    """``qpsolvers.solve_problem`` with any solver qpsolvers knows."""

    __slots__ = ("name", "_problem", "_solve", "_settings")

    def __init__(self, solver: str, primal_tol: float) -> None:
        try:
            import qpsolvers
        except ImportError:
            raise PeerUnavailable(
                "controller 'qp-damper' with via_qpsolvers=True",
                "qpsolvers",
                "pip install 'qpsolvers[daqp]'",
            ) from None
        if solver not in qpsolvers.available_solvers:
            valid = ", ".join(sorted(qpsolvers.available_solvers)) or "(none)"
            raise InvalidParameter("solver", f"a QP solver installed for qpsolvers ({valid})")
        self.name = solver
        self._problem = qpsolvers.Problem
        self._solve = qpsolvers.solve_problem
        self._settings = {"primal_tol": primal_tol} if solver == "daqp" else {}

    def __call__(
        self,
        H: np.ndarray,
        f: np.ndarray,
        A: np.ndarray,
        bu: np.ndarray,
        bl: np.ndarray,
        sense: np.ndarray,
        n: int,
    ) -> tuple[np.ndarray | None, np.ndarray | None, str]:
        k = A.shape[0]
        G, h = (A, bu[n:]) if k else (None, None)
        try:
            sol = self._solve(
                self._problem(H, f, G, h, lb=bl[:n], ub=bu[:n]), self.name, **self._settings
            )
        except Exception as exc:  # a solver error must not stop the control loop
            return None, None, f"{self.name} raised {type(exc).__name__}"
        if not sol.found or sol.x is None:
            return None, None, f"{self.name} found no solution"
        lam = np.zeros(n + k)
        if sol.z_box is not None:
            lam[:n] = sol.z_box
        if k and sol.z is not None:
            lam[n:] = sol.z
        return np.array(sol.x, dtype=float), lam, ""


class QPDamperController(ControllerSkeleton):
    r"""Velocity-damper avoidance as one QP per tick (see the module docstring).

    Args:
        n: number of joints.
        limits: joint limits, imposed as bounds of the QP.
        dt: tick length :math:`t_s` [s].
        task: path task name, ``position``, ``pose`` or ``planar``.
        gamma_g: path gain :math:`\gamma_g` [1/s], > 0.
        d_i: influence distance :math:`d_i` [m], > d_s; None for each sensor's rest length
            :math:`r_k`.
        d_s: stopping distance :math:`d_s` [m], >= 0; None for ``d_s_fraction`` times each
            sensor's threshold :math:`f_k`.
        d_s_fraction: the stopping distance as a fraction of :math:`f_k` (when ``d_s`` is
            None), >= 0.
        xi: damper gain :math:`\xi` [m/s], > 0: the approach speed allowed at :math:`d_i`.
        mu: regulariser weight :math:`\mu` > 0 (task units² per joint unit², e.g. m²/rad²).
        solver: the QP solver's name; ``daqp`` unless ``via_qpsolvers``.
        via_qpsolvers: call the solver through ``qpsolvers`` instead of DAQP's own API.
        primal_tol: the solver's primal feasibility tolerance (DAQP) [m/s or rad/s].
        name: the registry name.
        jit: classify the readings and evaluate the springs with the compiled kernel (the QP
            is the solver's); None follows :func:`springskin._jit.jit_enabled`.

    Raises:
        InvalidParameter: a parameter has the wrong type or value.
        InvalidName: unknown task.
        PeerUnavailable: the solver's package is not installed.
    """

    def __init__(
        self,
        n: int,
        limits: Limits,
        dt: float,
        *,
        task: str = "position",
        gamma_g: float = 2.0,
        d_i: float | None = DAMPER_DEFAULTS["d_i"],
        d_s: float | None = DAMPER_DEFAULTS["d_s"],
        d_s_fraction: float = DAMPER_DEFAULTS["d_s_fraction"],
        xi: float = DAMPER_DEFAULTS["xi"],
        mu: float = DAMPER_DEFAULTS["mu"],
        solver: str = "daqp",
        via_qpsolvers: bool = False,
        primal_tol: float = 1e-9,
        name: str = "qp-damper",
        jit: bool | None = None,
    ) -> None:
        super().__init__(n, limits, dt, task=task, name=name, jit=jit)
        self.gamma_g = _validate.positive("gamma_g", gamma_g)
        self.d_s = None if d_s is None else _validate.nonnegative("d_s", d_s)
        self.d_s_fraction = _validate.nonnegative("d_s_fraction", d_s_fraction)
        self.d_i = None if d_i is None else _validate.positive("d_i", d_i)
        if self.d_i is not None and self.d_s is not None and not self.d_i > self.d_s:
            raise InvalidParameter("d_i", f"> d_s = {self.d_s}, got {self.d_i}")
        self.xi = _validate.positive("xi", xi)
        self.mu = _validate.positive("mu", mu)
        self.via_qpsolvers = _validate.flag("via_qpsolvers", via_qpsolvers)
        self.primal_tol = _validate.positive("primal_tol", primal_tol)
        if not isinstance(solver, str) or not solver:
            raise InvalidParameter("solver", f"a QP solver name, got {solver!r}")
        if not via_qpsolvers and solver != "daqp":
            raise InvalidParameter(
                "solver", f"'daqp' (other solvers need via_qpsolvers=True), got {solver!r}"
            )
        self.solver = solver
        self._backend = (
            _QpsolversBackend(solver, self.primal_tol)
            if via_qpsolvers
            else _DaqpBackend(self.primal_tol)
        )
        inv_dt = 1.0 / self.dt
        self._vmax = limits.qdot_max
        self._vmax_near = (limits.qdot_max * (1.0 - 1e-9)).tolist()  # "at the speed limit"
        self._neg_vmax = -limits.qdot_max
        self._qmin_dt = limits.q_min * inv_dt
        self._qmax_dt = limits.q_max * inv_dt
        self._inv_dt = inv_dt
        self._H = np.empty((self.n, self.n))
        self._diag = self._H.reshape(-1)[:: self.n + 1]
        self._eye = np.eye(self.n)
        self._zeros_n = np.zeros(self.n)
        self._work = np.empty(self.n)
        self._resized(0)

    # -- set-up --------------------------------------------------------------------------------
    def _options(self) -> dict[str, Any]:
        """The damper's and the solver's settings, as ``params`` and ``repr`` show them."""
        return {
            "d_i": self.d_i,
            "d_s": self.d_s,
            "d_s_fraction": self.d_s_fraction,
            "xi": self.xi,
            "mu": self.mu,
            "solver": self.solver,
            "via_qpsolvers": self.via_qpsolvers,
            "primal_tol": self.primal_tol,
        }

    def _parameters(self) -> tuple[Gains, None, dict[str, Any]]:
        extra = self._options()
        for key in ("d_i", "d_s"):
            if extra[key] is None:
                del extra[key]
        return Gains(None, self.gamma_g), None, extra

    def _repr_fields(self) -> dict[str, Any]:
        return {"gamma_g": self.gamma_g, **self._options()}

    def _resized(self, N: int) -> None:
        n = self.n
        self._A = np.empty((N, n))
        self._A3 = self._A.reshape(N, 1, n)
        self._bu = np.empty(n + N)
        self._bl = np.full(n + N, -_NO_BOUND)
        self._sense = np.zeros(n + N, dtype=c_int)

    # -- the problem ---------------------------------------------------------------------------
    def _bounds(self, q: np.ndarray) -> None:
        """Write the joint bounds into the first n entries of the stacked bounds."""
        n = self.n
        lo, hi, w = self._bl[:n], self._bu[:n], self._work
        np.multiply(q, self._inv_dt, out=w)
        np.subtract(self._qmin_dt, w, out=lo)
        np.minimum(lo, 0.0, out=lo)
        np.maximum(lo, self._neg_vmax, out=lo)
        np.subtract(self._qmax_dt, w, out=hi)
        np.maximum(hi, 0.0, out=hi)
        np.minimum(hi, self._vmax, out=hi)

    def _rows(
        self, inp: TickInput, d_eff: np.ndarray, failed: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Fill the damper rows and bounds; return their sensor indices and raw bounds."""
        n = self.n
        d_i = inp.rest_length if self.d_i is None else self.d_i
        index = np.flatnonzero(d_eff <= d_i)
        k = index.size
        if k == 0:
            return index, self._zeros_n[:0]
        A = self._A[:k]
        np.matmul(
            inp.direction.take(index, 0)[:, None, :],
            inp.sensor_jac.take(index, 0),
            out=self._A3[:k],
        )
        if not math.isfinite(_sum(A, axis=None)):
            bad = ~np.isfinite(A).all(axis=1)
            failed[index[bad]] = True
            keep = ~bad
            index = index[keep]
            k = index.size
            self._A[:k] = A[keep]
        if self.d_s is None:  # a NaN threshold gives d_s = 0
            d_s = np.fmax(inp.threshold.take(index) * self.d_s_fraction, 0.0)
        else:
            d_s = self.d_s
        span = (d_i if self.d_i is not None else d_i.take(index)) - d_s
        h = d_eff.take(index) - d_s
        h *= self.xi / np.maximum(span, MIN_DAMPER_SPAN)
        self._bu[n : n + k] = h
        return index, h

    def _cost(self, inp: TickInput) -> tuple[np.ndarray, np.ndarray, bool]:
        """Fill H and return ``(f, e, task_dropped)``."""
        e, J, xdot = self.task.evaluate(inp)
        v = xdot + self.gamma_g * e
        H = self._H
        np.dot(J.T, J, out=H)
        self._diag += self.mu
        f = np.dot(v, J)
        np.negative(f, out=f)
        if math.isfinite(_sum(self._diag) + _sum(f)):
            return f, e, False
        H[...] = self._eye
        return self._zeros_n, e, True

    def build(self, inp: TickInput) -> DamperProblem:
        """Build this tick's QP without solving it (for tests and inspection).

        Args:
            inp: this tick's readings, kinematics and path.

        Returns:
            The problem, as copies.
        """
        if len(inp.distance) != self._N:
            self._resize(inp)
        d_eff, failed, *_ = self._readings(
            inp.distance, inp.direction, inp.valid, inp.enabled, inp.threshold
        )
        with np.errstate(invalid="ignore", over="ignore", divide="ignore"):
            self._bounds(inp.q)
            index, h = self._rows(inp, d_eff, failed.copy())
            f, _, dropped = self._cost(inp)
        n, k = self.n, index.size
        return DamperProblem(
            self._H.copy(),
            f.copy(),
            self._A[:k].copy(),
            h.copy(),
            self._bl[:n].copy(),
            self._bu[:n].copy(),
            index,
            dropped,
        )

    # -- the step ------------------------------------------------------------------------------
    def _law(self, inp: TickInput, sensed: Sensed) -> Command:
        """Build and solve this tick's QP (see the module docstring)."""
        index, h = self._rows(inp, sensed.d_eff, sensed.failed)
        f, e, dropped = self._cost(inp)
        if math.isfinite(_sum(inp.q)):
            self._bounds(inp.q)
            qdot, limited, lam = self._solve(f, index.size, h)
            if dropped and (limited is None or limited[0] != "z"):
                limited = _TASK_DROPPED
        else:
            qdot, limited, lam = np.zeros(self.n), "zeroed: non-finite joint position", 0.0
        return self._command(sensed, qdot, limited, lam, qdot, qdot, e)

    def _solve(self, f: np.ndarray, k: int, h: np.ndarray) -> tuple[np.ndarray, str | None, float]:
        """Solve, with the relaxed fallback; return ``(qdot, limited, lam)``."""
        n = self.n
        m = n + k
        A, bu, bl, sense = self._A[:k], self._bu[:m], self._bl[:m], self._sense[:m]
        x, mult, why = self._backend(self._H, f, A, bu, bl, sense, n)
        relaxed = None
        if x is None and k and _min(h) < 0.0:
            np.maximum(bu[n:], 0.0, out=bu[n:])
            relaxed = f"relaxed: no velocity meets every retreat bound ({why})"
            x, mult, why = self._backend(self._H, f, A, bu, bl, sense, n)
        if x is None or not math.isfinite(_sum(x)):
            return np.zeros(n), f"zeroed: QP not solved ({why or 'non-finite solution'})", 0.0
        np.maximum(x, bl[:n], out=x)  # the solver's tolerance, not more
        np.minimum(x, bu[:n], out=x)
        lam = 1.0 if k and _max(mult[n:]) > _ACTIVE_TOL else 0.0
        if relaxed is not None:
            return x, relaxed, lam
        return x, self._bound_reason(mult[:n].tolist(), x.tolist()), lam

    def _bound_reason(self, box: list[float], x: list[float]) -> str | None:
        """Name the kind of the active joint bounds: a joint at its speed limit or not."""
        speed = position = False
        for mult, v, vmax in zip(box, x, self._vmax_near, strict=True):
            if mult > _ACTIVE_TOL or mult < -_ACTIVE_TOL:
                if v >= vmax or v <= -vmax:
                    speed = True
                else:
                    position = True
        if speed:
            return "velocity+position" if position else "velocity"
        return "position" if position else None
