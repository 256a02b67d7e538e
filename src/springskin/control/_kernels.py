r"""The NSB control law as one compiled kernel (see :mod:`springskin._jit`).

:func:`step` runs, in one call, what the numpy modules do in many: :func:`springs` (classify
the readings, evaluate :math:`\epsilon_k`, :math:`\sigma`, :math:`J_o`, drop compressed
sensors whose Jacobian is non-finite, the smallest distance and the combination margin, as
:func:`~springskin.control.tasks.sensed_springs`), :func:`combination` (the three built-in task
combination functions) and :func:`command` (the path task's error, the damped least-squares
CLIK of :class:`~springskin.control.dls.DampedLeastSquares`, the NSB combination and the
:class:`~springskin.control.safety.SafetyEnvelope`). The scalar closed forms of the
least-squares solve and the safety rules are not copied: the kernels compile the reference
modules' own plain-float functions (:func:`springskin._jit.njit_reference`). The tests compare
the kernel with the numpy step number for number.
"""

from __future__ import annotations

import math

import numpy as np

from springskin._jit import njit, njit_reference
from springskin.control import dls, safety

__all__ = [
    "COMBINATION_CODES",
    "SAFETY_REASONS",
    "TASK_CODES",
    "combination",
    "command",
    "springs",
    "step",
]

#: Path task name -> the kernel's task code (its dimension).
TASK_CODES = {"planar": 2, "position": 3, "pose": 6}
#: The kernel's safety code -> the ``limited`` reason of :class:`~springskin.control.Diagnostics`.
SAFETY_REASONS = safety.REASONS

_TWO_PI_3 = 2.0 * math.pi / 3.0
_INV_PI = 1.0 / math.pi
_SHRINK = 1.0 - 2.0**-47


@njit
def springs(distance, direction, valid, enabled, threshold, rest_length, sensor_jac):
    """Readings, springs, smallest distance and margin in one pass.

    Returns:
        ``(eps, active, failed, J_o, sigma, norm2, d_min, margin)`` as
        :func:`~springskin.control.tasks.sensed_springs` and its
        :class:`~springskin.control.tasks.SpringState` define them.
    """
    N = distance.shape[0]
    n = sensor_jac.shape[2]
    eps = np.zeros(N)
    active = np.zeros(N, np.bool_)
    failed = np.zeros(N, np.bool_)
    J_o = np.zeros(n)
    row = np.empty(n)
    uu = 0.0
    d_min = np.inf
    margin = np.inf
    for k in range(N):
        if not enabled[k]:
            continue
        d = distance[k]
        v0 = direction[k, 0]
        v1 = direction[k, 1]
        v2 = direction[k, 2]
        usable = valid[k] and d > -np.inf
        if usable and d < np.inf and not math.isfinite(v0 + v1 + v2):
            usable = False
        if not usable:
            failed[k] = True
            continue
        u = rest_length[k] - d
        if u >= 0.0:
            c0 = v0 * u
            c1 = v1 * u
            c2 = v2 * u
            s = 0.0
            for j in range(n):
                rj = c0 * sensor_jac[k, 0, j] + c1 * sensor_jac[k, 1, j] + c2 * sensor_jac[k, 2, j]
                row[j] = rj
                s += rj
            if not math.isfinite(s + c0 + c1 + c2):
                failed[k] = True  # its Jacobian is unusable: dropped like a failed reading
                continue
            for j in range(n):
                J_o[j] += row[j]
            active[k] = True
            eps[k] = 0.5 * u * u
            uu += u * u
        if d < d_min:
            d_min = d
        m = d - threshold[k]
        if m < margin:  # NaN (inf - inf, NaN threshold) never wins
            margin = m
    norm2 = 0.0
    for j in range(n):
        norm2 += J_o[j] * J_o[j]
    return eps, active, failed, J_o, 0.5 * uu, norm2, d_min, margin


_min_eig_sym3 = njit_reference(dls._min_eig_sym3)
_damping2 = njit_reference(dls.damping2)
_solve3 = njit_reference(dls.solve3, _min_eig_sym3=_min_eig_sym3, damping2=_damping2)
_solve2 = njit_reference(dls.solve2, damping2=_damping2)
_limit = njit_reference(safety.limit)


@njit
def _min_eig_jacobi(A):
    """Smallest eigenvalue of a small symmetric matrix (cyclic Jacobi rotations)."""
    m = A.shape[0]
    B = A.copy()
    scale = 0.0
    for i in range(m):
        for j in range(m):
            scale += B[i, j] * B[i, j]
    for _sweep in range(30):  # converges quadratically: a handful of sweeps in practice
        off = 0.0
        for i in range(m):
            for j in range(i + 1, m):
                off += B[i, j] * B[i, j]
        if off <= 1e-30 * scale:  # eigenvalues then exact to ~1e-15 of the largest
            break
        for p in range(m):
            for r in range(p + 1, m):
                apr = B[p, r]
                if apr == 0.0:
                    continue
                theta = (B[r, r] - B[p, p]) / (2.0 * apr)
                t = (1.0 if theta >= 0.0 else -1.0) / (abs(theta) + math.sqrt(theta * theta + 1.0))
                c = 1.0 / math.sqrt(t * t + 1.0)
                s = t * c
                for i in range(m):  # columns p, r
                    bip = B[i, p]
                    bir = B[i, r]
                    B[i, p] = c * bip - s * bir
                    B[i, r] = s * bip + c * bir
                for i in range(m):  # rows p, r
                    bpi = B[p, i]
                    bri = B[r, i]
                    B[p, i] = c * bpi - s * bri
                    B[r, i] = s * bpi + c * bri
    low = B[0, 0]
    for i in range(1, m):
        if B[i, i] < low:
            low = B[i, i]
    return low


@njit
def _solve_lu(A, v):
    """Solve A y = v by Gaussian elimination with partial pivoting; NaN if singular."""
    m = A.shape[0]
    M = A.copy()
    y = v.copy()
    for c in range(m):
        piv = c
        big = abs(M[c, c])
        for i in range(c + 1, m):
            if abs(M[i, c]) > big:
                big = abs(M[i, c])
                piv = i
        if big == 0.0:
            y[:] = np.nan
            return y
        if piv != c:
            for j in range(m):
                tmp = M[c, j]
                M[c, j] = M[piv, j]
                M[piv, j] = tmp
            tmp = y[c]
            y[c] = y[piv]
            y[piv] = tmp
        for i in range(c + 1, m):
            f = M[i, c] / M[c, c]
            if f != 0.0:
                for j in range(c, m):
                    M[i, j] -= f * M[c, j]
                y[i] -= f * y[c]
    for i in range(m - 1, -1, -1):
        s = y[i]
        for j in range(i + 1, m):
            s -= M[i, j] * y[j]
        y[i] = s / M[i, i]
    return y


@njit
def _dls(J, v, mu2_max, inv_t2):
    r""":math:`J^T (J J^T + \mu^2 I)^{-1} v` with the damping rule of DampedLeastSquares."""
    m, n = J.shape
    A = np.empty((m, m))
    for i in range(m):
        for j in range(i, m):
            s = 0.0
            for c in range(n):
                s += J[i, c] * J[j, c]
            A[i, j] = s
            A[j, i] = s
    y = np.empty(m)
    if m == 3:
        ok, y[0], y[1], y[2] = _solve3(
            A[0, 0], A[0, 1], A[0, 2], A[1, 1], A[1, 2], A[2, 2], v[0], v[1], v[2], mu2_max, inv_t2
        )
        if not ok:
            return np.full(n, np.nan)
    elif m == 2:
        ok, y[0], y[1] = _solve2(A[0, 0], A[0, 1], A[1, 1], v[0], v[1], mu2_max, inv_t2)
        if not ok:
            return np.full(n, np.nan)
    else:
        s = 0.0
        for i in range(m):
            for j in range(m):
                s += A[i, j]
        if not math.isfinite(s):
            return np.full(n, np.nan)
        mu2 = _damping2(_min_eig_jacobi(A), mu2_max, inv_t2)
        for i in range(m):
            A[i, i] += mu2
        y = _solve_lu(A, v)
    out = np.zeros(n)
    for i in range(m):
        yi = y[i]
        for c in range(n):
            out[c] += yi * J[i, c]
    return out


@njit
def command(
    J_o,
    norm2,
    sigma,
    lam,
    gamma_o,
    jo_tiny,
    m,
    x,
    x_d,
    R,
    R_d,
    jac_g,
    xdot_d,
    gamma_g,
    path_scale,
    mu2_max,
    inv_t2,
    q,
    lo_dt,
    hi_dt,
    inv_dt,
    inv_vmax,
):
    """Path error, CLIK, NSB combination and safety envelope for one tick.

    Args:
        J_o: (n,) the avoidance Jacobian, from :func:`springs`.
        norm2: its squared norm.
        sigma: the pseudo-energy.
        lam: the task combination value.
        gamma_o: the avoidance gain.
        jo_tiny: below this ``norm2`` the avoidance task is absent.
        m: the path task code of :data:`TASK_CODES` (2 planar, 3 position, 6 pose).
        x: (3,) controlled point.
        x_d: (3,) its desired position.
        R: (3, 3) its orientation.
        R_d: (3, 3) the desired orientation.
        jac_g: (6, n) its geometric Jacobian.
        xdot_d: (6,) desired twist.
        gamma_g: the path gain.
        path_scale: (n,) :math:`S = W^{-1/2}` of the joint weights (all ones: unweighted); the
            metric of both pseudo-inverses.
        mu2_max: the largest squared damping of the least-squares solver.
        inv_t2: one over the squared singular-value threshold where damping starts.
        q: (n,) joint positions.
        lo_dt: (n,) lower position limits divided by the tick length.
        hi_dt: (n,) upper position limits divided by the tick length.
        inv_dt: one over the tick length.
        inv_vmax: (n,) one over the joint speed limits.

    Returns:
        ``(qdot, qdot_o, qdot_g, e, code)``: the safe command, the two behaviour velocities,
        the task error and the index of the reason in :data:`SAFETY_REASONS`.
    """
    n = q.shape[0]
    e = np.empty(m)
    for i in range(min(m, 3)):
        e[i] = x_d[i] - x[i]
    if m == 6:  # E = R_d R^T; e_o = vee(skew(E))
        E = np.empty((3, 3))
        for i in range(3):
            for j in range(3):
                E[i, j] = R_d[i, 0] * R[j, 0] + R_d[i, 1] * R[j, 1] + R_d[i, 2] * R[j, 2]
        e[3] = 0.5 * (E[2, 1] - E[1, 2])
        e[4] = 0.5 * (E[0, 2] - E[2, 0])
        e[5] = 0.5 * (E[1, 0] - E[0, 1])
    v = np.empty(m)
    for i in range(m):
        v[i] = xdot_d[i] + gamma_g * e[i]
    weighted = False
    for j in range(n):
        if path_scale[j] != 1.0:
            weighted = True
    if weighted:  # S (J S)^+ v, S = W^-1/2: the weighted least-norm solution
        Js = np.empty((m, n))
        for i in range(m):
            for j in range(n):
                Js[i, j] = jac_g[i, j] * path_scale[j]
        qdot_g = _dls(Js, v, mu2_max, inv_t2)
        for j in range(n):
            qdot_g[j] *= path_scale[j]
    else:
        qdot_g = _dls(jac_g[:m], v, mu2_max, inv_t2)
    qdot_o = qdot_g.copy()
    qdot = qdot_g.copy()
    if norm2 >= jo_tiny:
        dot = 0.0
        norm2_w = 0.0  # J_o W^-1 J_o^T (norm2 when unweighted)
        for j in range(n):
            dot += J_o[j] * qdot_g[j]
            norm2_w += J_o[j] * J_o[j] * path_scale[j] * path_scale[j]
        coef = (-gamma_o * sigma - dot) / (norm2_w if weighted else norm2)
        for j in range(n):
            corr = J_o[j] * coef
            if weighted:
                corr *= path_scale[j] * path_scale[j]
            qdot_o[j] = qdot_g[j] + corr
            if lam == 1.0:
                qdot[j] = qdot_o[j]
            elif lam != 0.0:
                qdot[j] = qdot_g[j] + lam * corr
    out = np.empty(n)
    code = _limit(qdot, q, lo_dt, hi_dt, inv_vmax, inv_dt, out)
    return out, qdot_o, qdot_g, e, code


#: Built-in task combination class name -> the kernel's combination code.
COMBINATION_CODES = {"CrispCombination": 0, "ArctanCombination": 1, "LinearCombination": 2}


@njit
def combination(code, param, margin):
    """The built-in task combination functions (:mod:`springskin.control.combination`).

    Args:
        code: 0 crisp, 1 arctan (``param`` = K), 2 linear (``param`` = eps).
        param: the function's parameter.
        margin: the margin m [m].
    """
    if margin != margin:  # NaN: err on the side of avoidance
        return 1.0
    if code == 0:
        return 0.0 if margin >= 0.0 else 1.0
    if code == 1:
        return _INV_PI * math.atan(-param * margin) + 0.5
    if margin < -param:
        return 1.0
    if margin > param:
        return 0.0
    return (param - margin) / (2.0 * param)


@njit
def step(
    distance,
    direction,
    valid,
    enabled,
    threshold,
    rest_length,
    sensor_jac,
    comb_code,
    comb_param,
    gamma_o,
    jo_tiny,
    m,
    x,
    x_d,
    R,
    R_d,
    jac_g,
    xdot_d,
    gamma_g,
    path_scale,
    mu2_max,
    inv_t2,
    q,
    lo_dt,
    hi_dt,
    inv_dt,
    inv_vmax,
    fbuf,
    bbuf,
):
    """:func:`springs`, :func:`combination` and :func:`command` in one call.

    The arrays go into two buffers the caller allocates (handing arrays back from a compiled
    function costs more than the law itself): ``fbuf`` (4n + m + N,) receives
    ``[qdot | qdot_o | qdot_g | J_o | e | eps]``, ``bbuf`` (2N,) ``[active | failed]``.

    Returns:
        ``(code, sigma, lam, d_min)``.
    """
    eps, active, failed, J_o, sigma, norm2, d_min, margin = springs(
        distance, direction, valid, enabled, threshold, rest_length, sensor_jac
    )
    lam = combination(comb_code, comb_param, margin)
    qdot, qdot_o, qdot_g, e, code = command(
        J_o,
        norm2,
        sigma,
        lam,
        gamma_o,
        jo_tiny,
        m,
        x,
        x_d,
        R,
        R_d,
        jac_g,
        xdot_d,
        gamma_g,
        path_scale,
        mu2_max,
        inv_t2,
        q,
        lo_dt,
        hi_dt,
        inv_dt,
        inv_vmax,
    )
    n = q.shape[0]
    N = distance.shape[0]
    fbuf[0:n] = qdot
    fbuf[n : 2 * n] = qdot_o
    fbuf[2 * n : 3 * n] = qdot_g
    fbuf[3 * n : 4 * n] = J_o
    fbuf[4 * n : 4 * n + m] = e
    fbuf[4 * n + m :] = eps
    bbuf[:N] = active
    bbuf[N:] = failed
    return code, sigma, lam, d_min
