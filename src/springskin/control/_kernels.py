r"""The NSB control law as one compiled kernel (see :mod:`springskin._jit`).

:func:`step` runs, in one call, what the numpy modules do in many: :func:`springs` (classify
the readings, evaluate :math:`\epsilon_k`, :math:`\sigma`, :math:`J_o`, drop compressed
sensors whose Jacobian is non-finite, the smallest distance and the combination margin, as
:func:`~springskin.control.tasks.sensed_springs`), the task combination function and
:func:`command` (the path task's error, the damped least-squares CLIK of
:class:`~springskin.control.dls.DampedLeastSquares`, the NSB combination and the
:class:`~springskin.control.safety.SafetyEnvelope`).

Formulas are not copied: the kernels compile the reference modules' own plain-float functions
(:func:`springskin._jit.njit_reference`): which readings count
(:mod:`~springskin.control.readings`), the three task combination functions
(:mod:`~springskin.control.combination`), the compression, pseudo-energy and term of
:math:`J_o` of a spring and the orientation error (:mod:`~springskin.control.tasks`), the
path behaviour's CLIK velocity, weighted or not, and the least-squares solves
(:mod:`~springskin.control.dls`), the NSB law's avoidance correction and blend
(:mod:`~springskin.control.law`), the deadlock escape (:mod:`~springskin.control.escape`),
the safety rules (:mod:`~springskin.control.safety`) and each sensor's closing-speed observer
(:mod:`~springskin.control.growth`, in :func:`closing`). What stays here is the looping:
sums and minima over sensors and joints that numpy does with array operations (the sums of
:math:`J_o` and :math:`\sigma`, the smallest distance and the combination margin, where a NaN
never wins, as :func:`~springskin.control.combination.combination_margin`: fused into the one
pass over the sensors, since a separate shared pass would cost the kernel a second loop and an
array), and the solve for more than three task rows (Jacobi eigenvalue and LU here, LAPACK in
numpy). The tests compare the kernel with the numpy step number for number.

Signatures are short: a controller makes its constants once, at construction, as a named tuple
(:class:`NSBConstants`, whose fields the kernels read by name), packs them into one float
array (:func:`pack_nsb`, laid out by the named tuple's own field order) that the kernels name
again (:func:`unpack_nsb`), and hands each tick's inputs over as two tuples, the readings
(:data:`READINGS`) and the pose (:data:`POSE`). Codes are
named too: the path task (:data:`TASK_POSE` ...), the combination formula
(:data:`~springskin.control.combination.CRISP` ...) and the safety reason
(:data:`~springskin.control.safety.ZEROED_COMMAND` ...).
"""

from __future__ import annotations

import math
from typing import NamedTuple, get_type_hints

import numpy as np

from springskin._jit import njit, njit_reference
from springskin.control import combination as _comb
from springskin.control import dls, escape, growth, law, safety, tasks
from springskin.control import readings as _readings

__all__ = [
    "POSE",
    "READINGS",
    "SAFETY_REASONS",
    "TASK_CODES",
    "TASK_PLANAR",
    "TASK_POSE",
    "TASK_POSITION",
    "ClosingConstants",
    "NSBConstants",
    "NSB_ROWS",
    "NSB_SCALARS",
    "closing",
    "closing_constants",
    "combination",
    "command",
    "nsb_constants",
    "pack_nsb",
    "sensed_springs",
    "springs",
    "step",
    "unpack_nsb",
]

#: The kernel's safety code -> the ``limited`` reason of :class:`~springskin.control.Diagnostics`.
SAFETY_REASONS = safety.REASONS
#: The readings tuple of :func:`step`, in this order (the :class:`~springskin.control.TickInput`
#: fields).
READINGS = ("distance", "direction", "valid", "enabled", "threshold", "rest_length", "sensor_jac")
#: The pose tuple of :func:`step`, in this order.
POSE = ("q", "x", "x_d", "R", "R_d", "jac_g", "xdot_d")

#: The path task codes (each the task's dimension m: its rows of the error and of J_g).
TASK_PLANAR = 2
TASK_POSITION = 3
TASK_POSE = 6
#: Path task name -> the kernel's task code.
TASK_CODES = {"planar": TASK_PLANAR, "position": TASK_POSITION, "pose": TASK_POSE}


class NSBConstants(NamedTuple):
    r"""An NSB controller's kernel constants, made once at construction (:func:`nsb_constants`).

    The kernels take them packed into one float array (:func:`pack_nsb`) and name the fields
    again inside (:func:`unpack_nsb`, a compiled field access): numba's dispatcher types each
    item of a tuple argument on every call (a plain tuple of these 16 fields 2.5-3 µs, a named
    tuple in Python besides), one array in about 1.3 µs.

    Attributes:
        gamma_o: the avoidance gain :math:`\gamma_o` [1/s].
        gamma_g: the path gain :math:`\gamma_g` [1/s].
        jo_tiny: below this squared norm of :math:`J_o` the avoidance task is absent.
        mu2_max: the largest squared damping of the least-squares solver.
        inv_t2: one over the squared singular-value threshold where damping starts.
        inv_dt: one over the tick length [1/s].
        escape_gain: :math:`k_e` of :mod:`springskin.control.escape` (0: off).
        escape_alpha: the escape tangent filter's factor.
        comb_code: the task combination function's formula, :data:`~springskin.control.
            combination.CRISP`, :data:`~springskin.control.combination.ARCTAN` or
            :data:`~springskin.control.combination.LINEAR`.
        comb_param: its parameter (K or eps; ignored by crisp).
        task: the path task code, :data:`TASK_PLANAR`, :data:`TASK_POSITION` or
            :data:`TASK_POSE`.
        weighted: True when some joint weight is not 1 (``path_scale`` not all ones).
        path_scale: (n,) :math:`S = W^{-1/2}` of the joint weights (all ones: unweighted).
        lo_dt: (n,) lower position limits divided by the tick length.
        hi_dt: (n,) upper position limits divided by the tick length.
        inv_vmax: (n,) one over the joint speed limits.
    """

    gamma_o: float
    gamma_g: float
    jo_tiny: float
    mu2_max: float
    inv_t2: float
    inv_dt: float
    escape_gain: float
    escape_alpha: float
    comb_code: int
    comb_param: float
    task: int
    weighted: bool
    path_scale: np.ndarray
    lo_dt: np.ndarray
    hi_dt: np.ndarray
    inv_vmax: np.ndarray


_HINTS = get_type_hints(NSBConstants)
#: The fields of :class:`NSBConstants` that are (n,) rows, in field order.
NSB_ROWS = tuple(f for f in NSBConstants._fields if _HINTS[f] is np.ndarray)
#: The fields that are numbers, in field order: the head of the packed array, then the rows.
NSB_SCALARS = tuple(f for f in NSBConstants._fields if f not in NSB_ROWS)
_K = len(NSB_SCALARS)
_R = len(NSB_ROWS)
# Positions in the packed array, derived from the field order (numba freezes these ints into
# the compiled unpack_nsb): the scalar fields' at their index, the rows' by their number.
_GAMMA_O = NSB_SCALARS.index("gamma_o")
_GAMMA_G = NSB_SCALARS.index("gamma_g")
_JO_TINY = NSB_SCALARS.index("jo_tiny")
_MU2_MAX = NSB_SCALARS.index("mu2_max")
_INV_T2 = NSB_SCALARS.index("inv_t2")
_INV_DT = NSB_SCALARS.index("inv_dt")
_ESCAPE_GAIN = NSB_SCALARS.index("escape_gain")
_ESCAPE_ALPHA = NSB_SCALARS.index("escape_alpha")
_COMB_CODE = NSB_SCALARS.index("comb_code")
_COMB_PARAM = NSB_SCALARS.index("comb_param")
_TASK = NSB_SCALARS.index("task")
_WEIGHTED = NSB_SCALARS.index("weighted")
_PATH_SCALE = NSB_ROWS.index("path_scale")
_LO_DT = NSB_ROWS.index("lo_dt")
_HI_DT = NSB_ROWS.index("hi_dt")
_INV_VMAX = NSB_ROWS.index("inv_vmax")


def pack_nsb(constants: NSBConstants) -> np.ndarray:
    """:class:`NSBConstants` as one read-only float array, the form the kernels take.

    Laid out by the field order: the :data:`NSB_SCALARS` first (ints and bools as floats),
    then the :data:`NSB_ROWS` of n entries each. :func:`unpack_nsb` names them again.
    """
    head = np.array([float(getattr(constants, f)) for f in NSB_SCALARS])
    out = np.concatenate([head, *(np.asarray(getattr(constants, f)) for f in NSB_ROWS)])
    out = out.astype(np.float64)
    out.setflags(write=False)
    return out


def _row(values: np.ndarray) -> np.ndarray:
    """A read-only float64 copy of an (n,) row (one array type for every kernel call)."""
    out = np.array(values, dtype=np.float64)
    out.setflags(write=False)
    return out


def nsb_constants(
    *,
    gamma_o: float,
    gamma_g: float,
    jo_tiny: float,
    mu2_max: float,
    inv_t2: float,
    comb_code: int,
    comb_param: float,
    task_code: int,
    path_scale: np.ndarray,
    lo_dt: np.ndarray,
    hi_dt: np.ndarray,
    inv_dt: float,
    inv_vmax: np.ndarray,
    escape_gain: float,
    escape_alpha: float,
) -> NSBConstants:
    """An NSB controller's kernel constants, each field of the type the kernel compiles for.

    The arguments are the fields of :class:`NSBConstants` (``task_code`` its ``task``);
    ``weighted`` follows from ``path_scale``. Numbers become Python floats and ints, the rows
    read-only float64 copies, so that every controller calls the same compiled signature.
    """
    path_scale = _row(path_scale)
    return NSBConstants(
        gamma_o=float(gamma_o),
        gamma_g=float(gamma_g),
        jo_tiny=float(jo_tiny),
        mu2_max=float(mu2_max),
        inv_t2=float(inv_t2),
        inv_dt=float(inv_dt),
        escape_gain=float(escape_gain),
        escape_alpha=float(escape_alpha),
        comb_code=int(comb_code),
        comb_param=float(comb_param),
        task=int(task_code),
        weighted=bool(np.any(path_scale != 1.0)),
        path_scale=path_scale,
        lo_dt=_row(lo_dt),
        hi_dt=_row(hi_dt),
        inv_vmax=_row(inv_vmax),
    )


@njit
def unpack_nsb(consts):
    """The :class:`NSBConstants` of a packed array (:func:`pack_nsb`), inside a kernel.

    Each field is built by its name (a field added to :class:`NSBConstants` and not here
    fails to compile) from its position in the field order; the rows are views.
    """
    n = (consts.shape[0] - _K) // _R
    rows = consts[_K:].reshape((_R, n))
    return NSBConstants(
        gamma_o=consts[_GAMMA_O],
        gamma_g=consts[_GAMMA_G],
        jo_tiny=consts[_JO_TINY],
        mu2_max=consts[_MU2_MAX],
        inv_t2=consts[_INV_T2],
        inv_dt=consts[_INV_DT],
        escape_gain=consts[_ESCAPE_GAIN],
        escape_alpha=consts[_ESCAPE_ALPHA],
        comb_code=int(consts[_COMB_CODE]),
        comb_param=consts[_COMB_PARAM],
        task=int(consts[_TASK]),
        weighted=consts[_WEIGHTED] != 0.0,
        path_scale=rows[_PATH_SCALE],
        lo_dt=rows[_LO_DT],
        hi_dt=rows[_HI_DT],
        inv_vmax=rows[_INV_VMAX],
    )


_usable_reading = njit_reference(_readings.usable_reading)
_compression = njit_reference(tasks.compression)
_spring_energy = njit_reference(tasks.spring_energy)
_spring_row = njit_reference(tasks.spring_row)
_rotation_error_vee = njit_reference(tasks.rotation_error_vee)
_row_dot3 = njit_reference(tasks.row_dot3)
_rotation_error = njit_reference(
    tasks.rotation_error, row_dot3=_row_dot3, rotation_error_vee=_rotation_error_vee
)
_avoidance_coefficient = njit_reference(law.avoidance_coefficient)
_avoidance_correction = njit_reference(
    law.avoidance_correction, avoidance_coefficient=_avoidance_coefficient
)
_blend = njit_reference(law.blend)
_crisp = njit_reference(_comb.crisp)
_arctan = njit_reference(_comb.arctan)
_linear = njit_reference(_comb.linear)
#: The built-in task combination functions by code: ``combination(code, param, margin)``.
combination = njit_reference(_comb.combination_value, crisp=_crisp, arctan=_arctan, linear=_linear)


@njit
def springs(readings):
    """Readings, springs, smallest distance and margin in one pass.

    Args:
        readings: the tuple :data:`READINGS`.

    Returns:
        ``(energy, active, failed, J_o, sigma, norm2, d_min, margin)`` as
        :func:`~springskin.control.tasks.sensed_springs` and its
        :class:`~springskin.control.tasks.SpringState` define them.
    """
    distance, direction, valid, enabled, threshold, rest_length, sensor_jac = readings
    N = distance.shape[0]
    n = sensor_jac.shape[2]
    energy = np.zeros(N)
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
        if not _usable_reading(valid[k], d, v0 + v1 + v2):
            failed[k] = True
            continue
        u = _compression(rest_length[k], d)
        if u >= 0.0:
            c0 = v0 * u
            c1 = v1 * u
            c2 = v2 * u
            s = 0.0
            for j in range(n):
                rj = _spring_row(
                    u, v0, v1, v2, sensor_jac[k, 0, j], sensor_jac[k, 1, j], sensor_jac[k, 2, j]
                )
                row[j] = rj
                s += rj
            if not math.isfinite(s + c0 + c1 + c2):
                failed[k] = True  # its Jacobian is unusable: dropped like a failed reading
                continue
            for j in range(n):
                J_o[j] += row[j]
            active[k] = True
            energy[k] = _spring_energy(u * u)
            uu += u * u
        if d < d_min:
            d_min = d
        m = d - threshold[k]
        if m < margin:  # NaN (inf - inf, NaN threshold) never wins
            margin = m
    norm2 = 0.0
    for j in range(n):
        norm2 += J_o[j] * J_o[j]
    return energy, active, failed, J_o, _spring_energy(uu), norm2, d_min, margin


@njit
def sensed_springs(readings, fbuf, bbuf):
    """:func:`springskin.control.tasks.sensed_springs` for any controller, in one call.

    :func:`springs`, plus the effective distances and the "clean tick" flag of
    :class:`~springskin.control.readings.ReadingClassifier`. The arrays go into buffers the
    caller allocates: ``fbuf`` (2N + n,) receives ``[d_eff | energy | J_o]``, ``bbuf`` (2N,)
    ``[active | failed]``.

    Args:
        readings: the tuple :data:`READINGS`.
        fbuf: the float output buffer.
        bbuf: the bool output buffer.

    Returns:
        ``(sigma, norm2, d_min, margin, clean, count)``.
    """
    distance, direction, valid, enabled, threshold, rest_length, sensor_jac = readings
    energy, active, failed, J_o, sigma, norm2, d_min, margin = springs(readings)
    N = distance.shape[0]
    n = J_o.shape[0]
    clean = True
    dir_sum = 0.0
    count = 0
    for k in range(N):
        d = distance[k]
        m = d - threshold[k]
        if not (enabled[k] and valid[k] and d > -np.inf and m == m):  # m == m: not NaN
            clean = False
        dir_sum += direction[k, 0] + direction[k, 1] + direction[k, 2]
        fbuf[k] = d if enabled[k] and not failed[k] else np.inf
        if active[k]:
            count += 1
    if not math.isfinite(dir_sum):
        clean = False
    fbuf[N : 2 * N] = energy
    fbuf[2 * N : 2 * N + n] = J_o
    bbuf[:N] = active
    bbuf[N:] = failed
    return sigma, norm2, d_min, margin, clean, count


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


#: :func:`springskin.control.escape.escape_velocity` itself, its least-squares solve compiled.
escape_velocity = njit_reference(escape.escape_velocity, solve_damped=_dls)
_path_velocity = njit_reference(dls.path_velocity, solve_damped=_dls)


@njit
def command(consts, pose, J_o, norm2, sigma, lam, escape_state):
    """Path error, CLIK, NSB combination and safety envelope for one tick.

    Args:
        consts: the controller's constants, packed (:func:`pack_nsb` of :func:`nsb_constants`).
        pose: the tuple :data:`POSE` (joint positions, the controlled point and its target).
        J_o: (n,) the avoidance Jacobian, from :func:`springs`.
        norm2: its squared norm.
        sigma: the pseudo-energy.
        lam: the task combination value.
        escape_state: (5,) the escape's ``[side, latched, t_f]``, updated in place.

    Returns:
        ``(qdot, qdot_o, qdot_g, e, code)``: the safe command, the two behaviour velocities,
        the task error and the index of the reason in :data:`SAFETY_REASONS`.
    """
    c = unpack_nsb(consts)
    q, x, x_d, R, R_d, jac_g, xdot_d = pose
    n = q.shape[0]
    m = c.task
    path_scale = c.path_scale
    weighted = c.weighted
    mu2_max = c.mu2_max
    inv_t2 = c.inv_t2
    e = np.empty(m)
    for i in range(min(m, 3)):
        e[i] = x_d[i] - x[i]
    if m == TASK_POSE:
        e[3], e[4], e[5] = _rotation_error(R, R_d)
    qdot_g, v = _path_velocity(
        jac_g[:m], xdot_d, e, c.gamma_g, path_scale, weighted, mu2_max, inv_t2
    )
    qdot_o = np.empty(n)
    qdot = qdot_g.copy()
    if norm2 >= c.jo_tiny:
        corr = qdot_o  # the correction first, then qdot_o in its place
        _avoidance_correction(J_o, qdot_g, path_scale, weighted, c.gamma_o, sigma, norm2, corr)
        escaping = False
        qdot_e = qdot_o  # a placeholder of the right type when the escape is off
        if c.escape_gain > 0.0:
            if lam != 0.0:
                escaping, qdot_e = escape_velocity(
                    J_o,
                    qdot_g,
                    jac_g[:m],
                    v,
                    xdot_d,
                    path_scale,
                    mu2_max,
                    inv_t2,
                    c.escape_gain,
                    c.jo_tiny,
                    c.escape_alpha,
                    escape_state,
                )
            else:
                escape_state[1] = 0.0
        for j in range(n):
            cj = corr[j]
            if escaping:
                cj = cj + qdot_e[j]
            qdot_o[j] = qdot_g[j] + cj
            qdot[j] = _blend(lam, qdot_g[j], cj)
    else:
        qdot_o[:] = qdot_g
        escape_state[1] = 0.0
    out = np.empty(n)
    code = _limit(qdot, q, c.lo_dt, c.hi_dt, c.inv_vmax, c.inv_dt, out)
    return out, qdot_o, qdot_g, e, code


@njit
def step(consts, readings, pose, fbuf, bbuf, escape_state):
    """:func:`springs`, the task combination function and :func:`command` in one call.

    The arrays go into two buffers the caller allocates (handing arrays back from a compiled
    function costs more than the law itself): ``fbuf`` (4n + m + N,) receives
    ``[qdot | qdot_o | qdot_g | J_o | e | energy]``, ``bbuf`` (2N,) ``[active | failed]``.

    Args:
        consts: the controller's constants, packed (:func:`pack_nsb` of :func:`nsb_constants`).
        readings: the tuple :data:`READINGS`.
        pose: the tuple :data:`POSE`.
        fbuf: the float output buffer.
        bbuf: the bool output buffer.
        escape_state: (5,) the escape's state, updated in place.

    Returns:
        ``(code, sigma, lam, d_min)``, ``code`` the index of the safety reason in
        :data:`SAFETY_REASONS`.
    """
    energy, active, failed, J_o, sigma, norm2, d_min, margin = springs(readings)
    c = unpack_nsb(consts)
    lam = combination(c.comb_code, c.comb_param, margin)
    qdot, qdot_o, qdot_g, e, code = command(consts, pose, J_o, norm2, sigma, lam, escape_state)
    n = qdot.shape[0]
    N = energy.shape[0]
    m = e.shape[0]
    fbuf[0:n] = qdot
    fbuf[n : 2 * n] = qdot_o
    fbuf[2 * n : 3 * n] = qdot_g
    fbuf[3 * n : 4 * n] = J_o
    fbuf[4 * n : 4 * n + m] = e
    fbuf[4 * n + m :] = energy
    bbuf[:N] = active
    bbuf[N:] = failed
    return code, sigma, lam, d_min


class ClosingConstants(NamedTuple):
    r"""The closing-speed observers' constants (:class:`~springskin.control.closing.ClosingSpeed`).

    Passed to :func:`closing` as a plain tuple, as :class:`NSBConstants` is.

    Attributes:
        bandwidth: the observers' bandwidth :math:`\omega` [rad/s].
        jump: a reading farther than this from its observer's estimate restarts it [m].
        gain: :math:`k_c` [s], the growth of a spring per m/s of closing speed.
    """

    bandwidth: float
    jump: float
    gain: float


def closing_constants(bandwidth: float, jump: float, gain: float) -> ClosingConstants:
    """The closing-speed observers' constants, as Python floats (one compiled signature)."""
    return ClosingConstants(float(bandwidth), float(jump), float(gain))


_approach_rate = njit_reference(growth.approach_rate)
_pick = njit_reference(growth.pick)
_observer_step = njit_reference(growth.observer_step, select=_pick)
_closing_speed = njit_reference(growth.closing_speed)


@njit
def closing(consts, readings, state, prev_p, dt):
    """:meth:`springskin.control.closing.ClosingSpeed.apply` as one loop.

    Each sensor goes through :func:`~springskin.control.growth.observer_step`, compiled.

    Args:
        consts: ``tuple(ClosingConstants)`` (:func:`closing_constants`).
        readings: ``(distance, valid, enabled, rest_length, threshold, sensor_pos,
            direction)`` of this tick, as in :class:`~springskin.control.TickInput`.
        state: (4, N) ``[d_hat; v_hat; u1; u_hat]``, the observers and the sensors' own
            rates of approach after one and two lags, updated in place.
        prev_p: (N, 3) the sensor points of the last tick [m], updated in place.
        dt: the time since the last tick [s].

    Returns:
        ``(rest_length', threshold')``: the grown springs.
    """
    distance, valid, enabled, rest_length, threshold, sensor_pos, direction = readings
    c = ClosingConstants(*consts)
    w = c.bandwidth
    jump = c.jump
    gain = c.gain
    N = distance.shape[0]
    rest = np.empty(N)
    thr = np.empty(N)
    for k in range(N):
        u = _approach_rate(
            direction[k, 0],
            direction[k, 1],
            direction[k, 2],
            sensor_pos[k, 0] - prev_p[k, 0],
            sensor_pos[k, 1] - prev_p[k, 1],
            sensor_pos[k, 2] - prev_p[k, 2],
            dt,
        )
        state[0, k], state[1, k], state[2, k], state[3, k] = _observer_step(
            state[0, k],
            state[1, k],
            state[2, k],
            state[3, k],
            distance[k],
            valid[k] and enabled[k],
            u,
            w,
            dt,
            jump,
        )
        for j in range(3):
            prev_p[k, j] = sensor_pos[k, j]
        g = gain * _closing_speed(state[1, k], state[3, k])
        rest[k] = rest_length[k] + g
        thr[k] = threshold[k] + g
    return rest, thr
