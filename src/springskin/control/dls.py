r"""Damped least squares: the path task's pseudo-inverse, robust near singularities.

.. math::

    \dot q = J^T (J J^T + \mu^2 I)^{-1} v

The damping grows as the smallest singular value :math:`s_{min}` of J falls below a
threshold :math:`\epsilon_s` (Nakamura and Hanafusa 1986; the rule of Chiaverini 1997):

.. math::

    \mu^2 = \begin{cases} 0 & s_{min} \ge \epsilon_s \\
             \left(1 - (s_{min}/\epsilon_s)^2\right) \mu_{max}^2 & s_{min} < \epsilon_s
             \end{cases}

so away from singularities the solution is the exact minimum-norm one. With
:math:`\epsilon_s = \infty` the damping is fixed at :math:`\mu_{max}`. For m = 2 and m = 3
task rows (planar and position tasks) :math:`s_{min}^2` (the smallest eigenvalue of
:math:`J J^T`) and the solve are closed forms on scalars (:func:`solve2`, :func:`solve3`: plain
float code that the compiled NSB kernel runs too); m = 6 uses ``numpy.linalg``.
:func:`path_velocity`, the path behaviour's (optionally joint-weighted) CLIK velocity, is
written once too: the numpy NSB step calls it and the compiled one compiles it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from springskin.control import validate as _validate

__all__ = [
    "DampedLeastSquares",
    "damping2",
    "path_velocity",
    "solve2",
    "solve3",
    "solve_damped",
]

_TWO_PI_3 = 2.0 * math.pi / 3.0


def _min_eig_sym3(a00: float, a01: float, a02: float, a11: float, a12: float, a22: float) -> float:
    """Smallest eigenvalue of a symmetric 3x3 matrix (trigonometric method, Smith 1961).

    Accurate to about ``1e-8`` of the largest entry at repeated eigenvalues (the arccosine's
    sensitivity there), far finer than the damping rule needs.
    """
    q = (a00 + a11 + a22) / 3.0
    b00, b11, b22 = a00 - q, a11 - q, a22 - q
    p1 = a01 * a01 + a02 * a02 + a12 * a12
    p2 = b00 * b00 + b11 * b11 + b22 * b22 + 2.0 * p1
    if p2 <= 1e-30 * q * q or p2 == 0.0:
        return q
    p = math.sqrt(p2 / 6.0)
    det_b = (
        b00 * (b11 * b22 - a12 * a12)
        - a01 * (a01 * b22 - a12 * a02)
        + a02 * (a01 * a12 - b11 * a02)
    )
    r = det_b / (2.0 * p * p * p)
    r = -1.0 if r < -1.0 else (1.0 if r > 1.0 else r)
    return q + 2.0 * p * math.cos(math.acos(r) / 3.0 + _TWO_PI_3)


def damping2(smin2: float, mu2_max: float, inv_t2: float) -> float:
    r"""The squared damping :math:`\mu^2` of the rule above.

    Args:
        smin2: :math:`s_{min}^2`, the squared smallest singular value (clipped at 0).
        mu2_max: :math:`\mu_{max}^2`.
        inv_t2: :math:`1 / \epsilon_s^2` (0 for fixed damping).
    """
    if smin2 < 0.0:
        smin2 = 0.0
    ratio = smin2 * inv_t2
    return 0.0 if ratio >= 1.0 else (1.0 - ratio) * mu2_max


def solve3(
    a00: float,
    a01: float,
    a02: float,
    a11: float,
    a12: float,
    a22: float,
    v0: float,
    v1: float,
    v2: float,
    mu2_max: float,
    inv_t2: float,
) -> tuple[bool, float, float, float]:
    r"""Solve :math:`(A + \mu^2 I) y = v` for a symmetric 3 x 3 :math:`A = J J^T`.

    Plain float arithmetic, so that the compiled kernels run this very function.

    Returns:
        ``(ok, y0, y1, y2)``; ``ok`` is False for non-finite input or a singular system.
    """
    if not math.isfinite(a00 + a11 + a22 + a01 + a02 + a12 + v0 + v1 + v2):
        return False, 0.0, 0.0, 0.0
    c00 = a11 * a22 - a12 * a12
    c01 = a02 * a12 - a01 * a22
    c02 = a01 * a12 - a02 * a11
    det = a00 * c00 + a01 * c01 + a02 * c02
    tr = a00 + a11 + a22
    # s_min^2 >= det / (s_1^2 s_2^2) >= 4 det / tr^2: skip the eigenvalue when that bound
    # already says "no damping".
    if not 4.0 * det * inv_t2 >= tr * tr:
        mu2 = damping2(_min_eig_sym3(a00, a01, a02, a11, a12, a22), mu2_max, inv_t2)
        if mu2 > 0.0:
            a00 += mu2
            a11 += mu2
            a22 += mu2
            c00 = a11 * a22 - a12 * a12
            c01 = a02 * a12 - a01 * a22
            c02 = a01 * a12 - a02 * a11
            det = a00 * c00 + a01 * c01 + a02 * c02
    c11 = a00 * a22 - a02 * a02
    c12 = a01 * a02 - a00 * a12
    c22 = a00 * a11 - a01 * a01
    if det == 0.0:
        return False, 0.0, 0.0, 0.0
    inv = 1.0 / det
    return (
        True,
        (c00 * v0 + c01 * v1 + c02 * v2) * inv,
        (c01 * v0 + c11 * v1 + c12 * v2) * inv,
        (c02 * v0 + c12 * v1 + c22 * v2) * inv,
    )


def solve2(
    a00: float, a01: float, a11: float, v0: float, v1: float, mu2_max: float, inv_t2: float
) -> tuple[bool, float, float]:
    r"""Solve :math:`(A + \mu^2 I) y = v` for a symmetric 2 x 2 :math:`A = J J^T`.

    Returns:
        ``(ok, y0, y1)``; ``ok`` is False for non-finite input or a singular system.
    """
    if not math.isfinite(a00 + a01 + a11):
        return False, 0.0, 0.0
    half = 0.5 * (a00 - a11)
    smin2 = 0.5 * (a00 + a11) - math.sqrt(half * half + a01 * a01)
    mu2 = damping2(smin2, mu2_max, inv_t2)
    a00 += mu2
    a11 += mu2
    det = a00 * a11 - a01 * a01
    if det == 0.0 or not math.isfinite(v0 + v1):
        return False, 0.0, 0.0
    inv = 1.0 / det
    return True, (a11 * v0 - a01 * v1) * inv, (a00 * v1 - a01 * v0) * inv


def solve_damped(
    J: np.ndarray, v: np.ndarray | list[float], mu2_max: float, inv_t2: float
) -> np.ndarray:
    r""":math:`J^T (J J^T + \mu^2 I)^{-1} v` with the damping rule above (numpy).

    Args:
        J: (m, n) task Jacobian.
        v: (m,) task velocity (an array or a list of floats).
        mu2_max: :math:`\mu_{max}^2`.
        inv_t2: :math:`1 / \epsilon_s^2` (0 for fixed damping).

    Returns:
        (n,) joint velocity; NaN for non-finite input or a singular system.
    """
    m = J.shape[0]
    A = np.dot(J, J.T)
    if m == 3:
        a00, a01, a02, _, a11, a12, _, _, a22 = A.ravel().tolist()
        v0, v1, v2 = v.tolist() if isinstance(v, np.ndarray) else v
        ok, *y = solve3(a00, a01, a02, a11, a12, a22, v0, v1, v2, mu2_max, inv_t2)
        if not ok:
            return np.full(J.shape[1], np.nan)
    elif m == 2:
        a00, a01, _, a11 = A.ravel().tolist()
        v0, v1 = v.tolist() if isinstance(v, np.ndarray) else v
        ok, *y = solve2(a00, a01, a11, v0, v1, mu2_max, inv_t2)
        if not ok:
            return np.full(J.shape[1], np.nan)
    else:
        if not np.isfinite(A).all():
            return np.full(J.shape[1], np.nan)
        mu2 = damping2(float(np.linalg.eigvalsh(A)[0]), mu2_max, inv_t2)
        A.flat[:: m + 1] += mu2
        try:
            y = np.linalg.solve(A, np.asarray(v, dtype=float))
        except np.linalg.LinAlgError:
            return np.full(J.shape[1], np.nan)
    return np.dot(y, J)


def path_velocity(
    J: np.ndarray,
    xdot: np.ndarray | Sequence[float],
    e: np.ndarray | Sequence[float],
    gain: float,
    scale: np.ndarray | None,
    weighted: bool,
    mu2_max: float,
    inv_t2: float,
) -> tuple[np.ndarray, np.ndarray]:
    r"""Closed-loop inverse kinematics, optionally weighted: :math:`\dot q_g = S (J S)^+ v`.

    :math:`v = \dot x_d + \gamma\, e` and :math:`(\cdot)^+` the damped least-squares inverse
    (:func:`solve_damped`); with joint weights :math:`W`, :math:`S = W^{-1/2}` makes it the
    weighted least-norm solution :math:`W^{-1} J^T (J W^{-1} J^T + \mu^2 I)^{-1} v`. Written
    once: the numpy step calls it, the compiled NSB step compiles it
    (:func:`springskin._jit.njit_reference`, its ``solve_damped`` the compiled solve).

    Args:
        J: (m, n) the path task's Jacobian rows.
        xdot: the desired task velocity :math:`\dot x_d` (at least m entries; the first m
            are used; an array, or a list of floats, which the numpy step passes).
        e: (m,) the task error (the same).
        gain: :math:`\gamma` [1/s].
        scale: (n,) :math:`S` (read only when ``weighted``).
        weighted: apply the joint weights.
        mu2_max: :math:`\mu_{max}^2`.
        inv_t2: :math:`1 / \epsilon_s^2` (0 for fixed damping).

    Returns:
        ``(qdot_g, v)``: the (n,) joint velocity (NaN where the solve fails, as
        :func:`solve_damped`) and the (m,) task velocity v.
    """
    m = J.shape[0]
    v = np.empty(m)
    for i in range(m):
        v[i] = xdot[i] + gain * e[i]
    if weighted:
        return solve_damped(J * scale, v, mu2_max, inv_t2) * scale, v
    return solve_damped(J, v, mu2_max, inv_t2), v


class DampedLeastSquares:
    r"""Damped least-squares solver with singular-value-dependent damping.

    Args:
        damping: :math:`\mu_{max}`, the damping at a singularity, in the units of the
            Jacobian's singular values (m/rad or m/m for position rows); > 0.
        threshold: :math:`\epsilon_s`, where the damping starts; > 0, ``inf`` for fixed
            damping.

    Raises:
        InvalidParameter: a parameter is not a positive number.
    """

    __slots__ = ("damping", "threshold", "_mu2", "_inv_t2")

    def __init__(self, damping: float = 0.04, threshold: float = 0.04) -> None:
        self.damping = _validate.positive("dls_damping", damping)
        self.threshold = _validate.positive("dls_threshold", threshold, allow_inf=True)
        self._mu2 = self.damping * self.damping
        self._inv_t2 = 1.0 / (self.threshold * self.threshold)

    def damping2(self, smin2: float) -> float:
        r"""The squared damping :math:`\mu^2` for a squared smallest singular value."""
        return damping2(smin2, self._mu2, self._inv_t2)

    def clik(self, J: np.ndarray, xdot: np.ndarray, e: np.ndarray, gain: float) -> np.ndarray:
        r"""Closed-loop inverse kinematics: :math:`J^+_{DLS} (\dot x_d + gain\, e)`.

        Args:
            J: (m, n) task Jacobian.
            xdot: (m,) desired task velocity.
            e: (m,) task error.
            gain: the feedback gain [1/s].

        Returns:
            (n,) joint velocity, as :meth:`solve` (:func:`path_velocity`, unweighted).
        """
        return path_velocity(
            J, xdot.tolist(), e.tolist(), gain, None, False, self._mu2, self._inv_t2
        )[0]

    def solve(self, J: np.ndarray, v: np.ndarray | list[float]) -> np.ndarray:
        r"""Return :math:`J^T (J J^T + \mu^2 I)^{-1} v`.

        Args:
            J: (m, n) task Jacobian.
            v: (m,) task velocity (an array or a list of floats).

        Returns:
            (n,) joint velocity. Non-finite inputs give a non-finite result (the safety
            envelope then stops the robot).
        """
        return solve_damped(J, v, self._mu2, self._inv_t2)

    def __repr__(self) -> str:
        return f"DampedLeastSquares(damping={self.damping!r}, threshold={self.threshold!r})"
