r"""Khatib's artificial potential field, kinematic form: the baseline (seed notes, chapter 2).

The controlled point is attracted to the path and every sensor point is repelled by the
obstacle it sees:

.. math::

    U_d = \tfrac12 k_p \|e\|^2, \qquad
    U_{o,k} = \begin{cases} \tfrac12 \eta \left(\frac{1}{\rho_k} - \frac{1}{\rho_{0,k}}
        \right)^2 & \rho_k \le \rho_{0,k} \\ 0 & \text{else} \end{cases}

with :math:`\rho_k = d_k` and the FIRAS force on sensor point k (away from the obstacle,
since :math:`v_k` points from the sensor to it)

.. math::

    F_k = -\eta \left(\frac{1}{\rho_k} - \frac{1}{\rho_{0,k}}\right) \frac{1}{\rho_k^2}\, v_k

Dissipation: the kinematic form is the overdamped limit of Khatib's
:math:`M \ddot q + B \dot q = \tau` with a joint-space viscous damping
:math:`B = b I` and no inertia, so the generalised force maps to a velocity through
:math:`B^{-1}`:

.. math::

    \dot q = J^+ \dot x_d + \frac{1}{b} \left(J^T k_p e + \sum_k J_{s_k}^T F_k\right)

(``b = 1`` is the plain gradient flow :math:`\dot q = -\nabla U`). The feed-forward
:math:`J^+ \dot x_d` (damped least squares) lets the point keep up with a moving path as the
NSB controller does; ``feedforward=False`` drops it. :math:`\rho_k` is floored at
``rho_min`` so the force stays finite at contact. The command then passes the same
:class:`~springskin.control.safety.SafetyEnvelope`.

Diagnostics: ``lam`` is 1 when any repulsion acts, else 0; ``qdot_o`` is the repulsive
velocity :math:`\frac1b \sum_k J_{s_k}^T F_k`, ``qdot_g`` the attractive one (with the
feed-forward); ``sigma``, ``eps``, ``J_o`` are the spring quantities computed exactly as for
the NSB controllers, for comparison. The input checks, the springs, the safety envelope and
the command's assembly are the shared :class:`~springskin.control.skeleton.ControllerSkeleton`'s;
this module holds the law.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from springskin.control import validate as _validate
from springskin.control.dls import DampedLeastSquares
from springskin.control.readings import joint_sum, nonfinite_rows
from springskin.control.skeleton import ControllerSkeleton
from springskin.control.tasks import DENSE_MAX_N, Sensed
from springskin.control.types import Command, InvalidParameter, Limits, TickInput

__all__ = ["APFController"]


class APFController(ControllerSkeleton):
    r"""The artificial potential field baseline.

    Args:
        n: number of joints.
        limits: joint limits.
        dt: tick length [s].
        task: path task name, ``position``, ``pose`` or ``planar``.
        k_p: attractive gain :math:`k_p` [1/s with b = 1], > 0.
        eta: repulsive gain :math:`\eta` [m⁴/s with b = 1], > 0. The default is tuned on case
            1 (:mod:`springskin.analysis.studies`, ``benchmarks/study.py apf``).
        rho_0: influence distance :math:`\rho_0` [m]; None for each sensor's rest length.
        damping: joint-space viscous damping b (dimensionless scale), > 0.
        rho_min: floor of :math:`\rho_k` in the force [m], > 0.
        feedforward: add :math:`J^+ \dot x_d`.
        dls: the damped least-squares solver for the feed-forward.
        joint_weights: (n,) per-joint costs :math:`w_j > 0`, as in
            :class:`~springskin.control.nsb.NSBController`: a joint-space viscous damping
            :math:`b\,w_j` per joint (both forces move joint j by :math:`1 / (b w_j)`) and the
            weighted least-norm feed-forward; None for all ones (Khatib's law).
        name: the registry name.
        jit: classify the readings and evaluate the springs with the compiled kernel (the
            law stays numpy); None follows :func:`springskin._jit.jit_enabled`.

    Raises:
        InvalidParameter: a parameter has the wrong type or value.
        InvalidName: unknown task.
    """

    def __init__(
        self,
        n: int,
        limits: Limits,
        dt: float,
        *,
        task: str = "position",
        k_p: float = 2.0,
        eta: float = 0.02,
        rho_0: float | None = None,
        damping: float = 1.0,
        rho_min: float = 1e-3,
        feedforward: bool = True,
        dls: DampedLeastSquares | None = None,
        joint_weights: object = None,
        name: str = "apf",
        jit: bool | None = None,
    ) -> None:
        super().__init__(n, limits, dt, task=task, name=name, jit=jit)
        self.joint_weights = (
            None
            if joint_weights is None
            else _validate.positive_vector("joint_weights", joint_weights, self.n)
        )
        w = np.ones(self.n) if self.joint_weights is None else np.array(self.joint_weights)
        self._inv_w = 1.0 / w
        self._scale = np.sqrt(self._inv_w)
        self.k_p = _validate.positive("k_p", k_p)
        self.eta = _validate.positive("eta", eta)
        self.rho_min = _validate.positive("rho_min", rho_min)
        self.rho_0 = None if rho_0 is None else _validate.positive("rho_0", rho_0)
        if self.rho_0 is not None and self.rho_0 <= self.rho_min:
            raise InvalidParameter("rho_0", f"> rho_min = {self.rho_min}, got {self.rho_0}")
        self.damping = _validate.positive("damping", damping)
        self.feedforward = _validate.flag("feedforward", feedforward)
        self.dls = DampedLeastSquares() if dls is None else dls
        if not isinstance(self.dls, DampedLeastSquares):
            raise InvalidParameter("dls", f"a DampedLeastSquares, got {type(dls).__name__}")

    def _potential(self) -> dict[str, Any]:
        """The potential's settings, as ``params`` and ``repr`` show them."""
        return {
            "k_p": self.k_p,
            "eta": self.eta,
            "rho_0": self.rho_0,
            "damping": self.damping,
            "rho_min": self.rho_min,
            "feedforward": self.feedforward,
        }

    def _parameters(self) -> tuple[None, None, dict[str, Any]]:
        extra = self._potential()
        extra["dls_damping"] = self.dls.damping
        extra["dls_threshold"] = self.dls.threshold
        if self.rho_0 is None:
            del extra["rho_0"]
        if self.joint_weights is not None:
            extra["joint_weights"] = self.joint_weights
        return None, None, extra

    def _repr_fields(self) -> dict[str, Any]:
        return {**self._potential(), "dls": self.dls, "joint_weights": self.joint_weights}

    def _law(self, inp: TickInput, sensed: Sensed) -> Command:
        """Repulsion of the sensor points and attraction of the controlled point."""
        failed = sensed.failed
        # Repulsion of the sensor points within their influence distance.
        rho_0 = inp.rest_length if self.rho_0 is None else self.rho_0
        qdot_o, bad = self._repulsion(
            sensed.d_eff, rho_0, inp.direction, inp.sensor_jac, sensed.clean
        )
        if bad is not None:
            failed[bad] = True
        lam = 0.0 if qdot_o is None else 1.0
        if qdot_o is None:
            qdot_o = np.zeros(self.n)
        elif self.joint_weights is not None:
            qdot_o = qdot_o * self._inv_w
        # Attraction of the controlled point, plus the feed-forward.
        e, J, xdot = self.task.evaluate(inp)
        qdot_g = np.dot(e, J)
        qdot_g *= self.k_p / self.damping
        if self.joint_weights is None:
            if self.feedforward:
                qdot_g += self.dls.solve(J, xdot)
        else:
            qdot_g *= self._inv_w
            if self.feedforward:
                qdot_g += self._scale * self.dls.solve(J * self._scale, xdot)
        out, limited = self._safe(qdot_g + qdot_o, inp.q, qdot_g)
        return self._command(sensed, out, limited, lam, qdot_o, qdot_g, e)

    def _repulsion(
        self,
        d_eff: np.ndarray,
        rho_0: np.ndarray | float,
        direction: np.ndarray,
        sensor_jac: np.ndarray,
        dense: bool,
    ) -> tuple[np.ndarray | None, np.ndarray | None]:
        """The repulsive velocity, or None if no sensor is within its influence distance.

        Returns:
            ``(qdot_o, bad)``: bad lists sensors whose Jacobian made the sum non-finite (left
            out), or is None.
        """
        within = d_eff <= rho_0
        k = np.count_nonzero(within)
        if k == 0:
            return None, None
        N = d_eff.shape[0]
        if dense and (N <= DENSE_MAX_N or 4 * k >= N):
            # (1/rho - 1/rho_0)^+ / rho^2 for every sensor: 0 outside the influence distance
            inv = 1.0 / np.maximum(d_eff, self.rho_min)
            mag = np.maximum(inv - 1.0 / rho_0, 0.0)
            mag *= within
            mag *= inv * (-self.eta / self.damping)
            mag *= inv
            qdot_o = joint_sum(direction * mag[:, None], sensor_jac)
            if math.isfinite(np.dot(qdot_o, qdot_o)):
                return qdot_o, None
        index = np.flatnonzero(within)
        inv = 1.0 / np.maximum(d_eff[index], self.rho_min)
        r0 = rho_0 if self.rho_0 is not None else rho_0[index]
        mag = np.maximum(inv - 1.0 / r0, 0.0)
        mag *= inv * (-self.eta / self.damping)
        mag *= inv
        c = direction[index] * mag[:, None]
        jac_c = sensor_jac[index]
        qdot_o = joint_sum(c, jac_c)
        if math.isfinite(np.dot(qdot_o, qdot_o)):
            return qdot_o, None
        broken = nonfinite_rows(c, jac_c)
        keep = ~broken
        if not keep.any():
            return None, index[broken]
        return joint_sum(c[keep], jac_c[keep]), index[broken]
