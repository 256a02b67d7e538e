r"""Compiled kernels of the simulated proximity sensors (numba).

The numpy code of :mod:`.geometry` and :mod:`.proximity` is the reference; these kernels compute
the same numbers (to rounding) in one compiled loop over points and shapes, without temporary
arrays, and are used when :func:`springskin._jit.jit_enabled` says so. Each step below names the
reference function it follows.

The shapes come as two tables built by :class:`.geometry.PrimitiveDistance`: ``par`` (G,
:data:`N_PAR`) floats and ``ints`` (G, 4) integers, columns as the constants below say. Poses
are read in place: ``pos`` (·, 3) origins and ``rot`` (·, 9) row-major rotations, local to
world (MuJoCo's ``geom_xpos`` and ``geom_xmat``), with a row index per shape.

Returned arrays are allocated by the kernels at every call, so the caller owns them.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from springskin._jit import njit
from springskin.sensing.shapes import CYLINDER, ELLIPSOID
from springskin.sensing.shapes import ELL_MAX_ITER as _ELL_MAX_ITER
from springskin.sensing.shapes import ELL_SNAP as _ELL_SNAP
from springskin.sensing.shapes import ELL_TOL as _ELL_TOL
from springskin.sensing.shapes import ON_SURFACE as _ON_SURFACE

# Kinds of shape in ints[:, KIND]: a (possibly unbounded) core box rounded by a radius (plane,
# sphere, capsule, box), the same with a radial clamp (cylinder), an ellipsoid.
KIND_CORE = 0
KIND_CYLINDER = 1
KIND_ELLIPSOID = 2

# Columns of ``par``: core box bounds, rounding radius, cylinder radius and its inverse (0 for
# other shapes), the semi-axes (ellipsoids), the semi-axes in descending order (ellipsoids),
# the radius of a ball about the origin that holds the shape (inf for a plane).
LO = 0
HI = 3
RADIUS = 6
CYL_R = 7
INV_CYL_R = 8
AXES = 9
SORTED_AXES = 12
BOUND = 15
N_PAR = 16
# A shape is skipped when its bounding ball is beyond the nearest shape so far (or the range)
# by more than this margin [m] plus this fraction of the distance compared: far more than the
# rounding of the distances in any scene within 1e6 m of the origin, so that a skipped shape
# could not have been seen.
_SKIP_MARGIN = 1e-9
# Columns of ``ints``: the kind, then for ellipsoids the original axis of each sorted axis.
KIND = 0
ORDER = 1

# Status codes of :func:`sense`.
OK = 0
BAD_NORMALS = 1
BAD_POSITIONS = 2
BAD_DATA = 3

# The field of view test of sensing_tables' ``cone``: none, a hemisphere (the side the normal
# points to), a cone of half angle acos(cos_half) about the normal.
CONE_NONE = 0
CONE_HEMISPHERE = 1
CONE_HALF_ANGLE = 2


class SensingSettings(NamedTuple):
    """A sensor set's settings, the last entry of :func:`sensing_tables`' record.

    The kernels take them as a plain tuple (``tuple(settings)``, which numba's dispatcher
    types in C) and name the fields again inside (``SensingSettings(*settings)``).

    Attributes:
        cone: the field of view test, :data:`CONE_NONE`, :data:`CONE_HEMISPHERE` or
            :data:`CONE_HALF_ANGLE` (half angle ``acos(cos_half)``).
        cos_half: cosine of the cone's half angle (used with :data:`CONE_HALF_ANGLE`).
        reach: the sensing range [m].
        noise_std: noise standard deviation [m].
        dropout: probability of a failed reading.
    """

    cone: int
    cos_half: float
    reach: float
    noise_std: float
    dropout: float


def shape_tables(
    types: np.ndarray,
    sizes: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    radius: np.ndarray,
    cyl_radius: np.ndarray,
    ell_axes: np.ndarray | None,
    ell_order: np.ndarray | None,
) -> tuple[np.ndarray, np.ndarray]:
    """The ``par`` and ``ints`` tables of a set of shapes (read-only arrays).

    Args:
        types: (G,) geom types.
        sizes: (G, 3) MuJoCo sizes [m].
        lo: (G, 3) core box lower bounds [m].
        hi: (G, 3) core box upper bounds [m].
        radius: (G,) rounding radii [m].
        cyl_radius: (G,) cylinder radii (0 for other shapes) [m].
        ell_axes: (E, 3) the ellipsoids' semi-axes in descending order (None: no ellipsoid).
        ell_order: (E, 3) the original axis of each sorted one (None: no ellipsoid).

    Returns:
        (G, N_PAR) float parameters and (G, 4) integer kinds and axis orders.
    """
    g = len(types)
    par = np.zeros((g, N_PAR))
    ints = np.zeros((g, 4), dtype=np.int64)
    par[:, LO : LO + 3] = lo
    par[:, HI : HI + 3] = hi
    par[:, RADIUS] = radius
    par[:, CYL_R] = cyl_radius
    cyl = types == CYLINDER
    par[cyl, INV_CYL_R] = 1.0 / cyl_radius[cyl]
    par[:, AXES : AXES + 3] = sizes
    ints[cyl, KIND] = KIND_CYLINDER
    ell = types == ELLIPSOID
    ints[ell, KIND] = KIND_ELLIPSOID
    if np.any(ell):
        par[ell, SORTED_AXES : SORTED_AXES + 3] = ell_axes
        ints[ell, ORDER : ORDER + 3] = ell_order
    # Bounding balls: the core box's corner plus the rounding radius; for cylinders the rim.
    corner = np.maximum(np.abs(lo), np.abs(hi))
    bound = np.sqrt(np.sum(corner * corner, axis=1)) + radius
    bound[cyl] = np.hypot(cyl_radius[cyl], hi[cyl, 2])
    bound[ell] = sizes[ell].max(axis=1)
    par[:, BOUND] = bound * (1.0 + 1e-12)
    par.flags.writeable = False
    ints.flags.writeable = False
    return par, ints


@njit
def _pick(a: float, b: float, c: float, i: int) -> float:
    if i == 0:
        return a
    if i == 1:
        return b
    return c


@njit
def _ellipsoid_first_octant(
    y0: float, y1: float, y2: float, e0: float, e1: float, e2: float
) -> tuple[float, float, float]:
    """One point of :func:`.geometry._ellipsoid_first_octant` (same closed form and search)."""
    s0, s1, s2 = e0 * e0, e1 * e1, e2 * e2
    snap = _ELL_SNAP * e0
    if y0 < snap:
        y0 = 0.0
    if y1 < snap:
        y1 = 0.0
    if y2 < snap:
        y2 = 0.0
    nz0, nz1, nz2 = y0 > 0, y1 > 0, y2 > 0

    # Closed form off the plane y_2 = 0 (inside only).
    den0 = s0 - s2
    den1 = s1 - s2
    ok0, ok1 = den0 > 0, den1 > 0
    xde0 = e0 * y0 / (den0 if ok0 else 1.0) if nz0 else 0.0
    xde1 = e1 * y1 / (den1 if ok1 else 1.0) if nz1 else 0.0
    valid = not ((nz0 and not ok0) or (nz1 and not ok1))
    discr = 1.0 - (xde0 * xde0 + xde1 * xde1)
    if not nz2 and valid and discr > 0:
        return e0 * xde0, e1 * xde1, e2 * math.sqrt(discr)

    if nz2:
        em, ym, sm = e2, y2, s2
    elif nz1:
        em, ym, sm = e1, y1, s1
    else:
        em, ym, sm = e0, y0, s0
    off0 = max(s0 - sm, 0.0)
    off1 = max(s1 - sm, 0.0)
    off2 = max(s2 - sm, 0.0)
    a0 = (e0 * y0) * (e0 * y0)
    a1 = (e1 * y1) * (e1 * y1)
    a2 = (e2 * y2) * (e2 * y2)

    s = em * ym
    sb = e0 * math.sqrt(y0 * y0 + y1 * y1 + y2 * y2)
    _, newton = _phi_and_step(s, a0, a1, a2, off0, off1, off2)
    for _ in range(_ELL_MAX_ITER):
        if newton - s <= _ELL_TOL * s or sb - s <= _ELL_TOL * sb:
            break
        geo = math.sqrt(s * sb)
        c = newton if newton >= geo else geo
        phi_c, newton_c = _phi_and_step(c, a0, a1, a2, off0, off1, off2)
        if phi_c <= 0:
            s = c
            newton = newton_c
        else:
            sb = c
    root = min(max(newton, s), sb)
    return s0 * y0 / (root + off0), s1 * y1 / (root + off1), s2 * y2 / (root + off2)


@njit
def _phi_and_step(
    s: float, a0: float, a1: float, a2: float, off0: float, off1: float, off2: float
) -> tuple[float, float]:
    si0, si1, si2 = s + off0, s + off1, s + off2
    t0, t1, t2 = a0 / (si0 * si0), a1 / (si1 * si1), a2 / (si2 * si2)
    h = t0 + t1 + t2
    dh = t0 / si0 + t1 / si1 + t2 / si2
    root_h = math.sqrt(h)
    phi = 1.0 / root_h - 1.0
    return phi, s - phi * h * root_h / dh


@njit
def _ellipsoid(
    x0: float,
    x1: float,
    x2: float,
    a0: float,
    a1: float,
    a2: float,
    e0: float,
    e1: float,
    e2: float,
    o0: int,
    o1: int,
    o2: int,
) -> tuple[float, float, float, float]:
    """One point of :meth:`.geometry.PrimitiveDistance._ellipsoids`, local frame.

    ``a`` are the semi-axes, ``e`` the same in descending order, ``o`` the original axis of
    each sorted one.
    """
    q0s, q1s, q2s = _ellipsoid_first_octant(
        abs(_pick(x0, x1, x2, o0)),
        abs(_pick(x0, x1, x2, o1)),
        abs(_pick(x0, x1, x2, o2)),
        e0,
        e1,
        e2,
    )
    # Back to the original axes: sorted axis j is original axis o_j.
    q0 = q0s if o0 == 0 else (q1s if o1 == 0 else q2s)
    q1 = q0s if o0 == 1 else (q1s if o1 == 1 else q2s)
    q2 = q0s if o0 == 2 else (q1s if o1 == 2 else q2s)
    if x0 < 0:
        q0 = -q0
    if x1 < 0:
        q1 = -q1
    if x2 < 0:
        q2 = -q2
    n0, n1, n2 = q0 / (a0 * a0), q1 / (a1 * a1), q2 / (a2 * a2)
    length = math.sqrt(n0 * n0 + n1 * n1 + n2 * n2)
    n0, n1, n2 = n0 / length, n1 / length, n2 / length
    d0, d1, d2 = x0 - q0, x1 - q1, x2 - q2
    depth = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
    u0, u1, u2 = x0 / a0, x1 / a1, x2 / a2
    inside = u0 * u0 + u1 * u1 + u2 * u2 < 1.0
    return (-depth if inside else depth), -n0, -n1, -n2


@njit
def _inside_core(
    x0: float,
    x1: float,
    x2: float,
    lo0: float,
    lo1: float,
    lo2: float,
    hi0: float,
    hi1: float,
    hi2: float,
    radius: float,
    cyl_r: float,
    cylinder: bool,
) -> tuple[float, float, float, float]:
    """One point of :meth:`.geometry.PrimitiveDistance._inside_core`: out by the nearest face."""
    c0, c1 = x0, x1
    rho = 0.0
    if cylinder:
        # The radial coordinate as a first axis bounded by [-r, r].
        rho = math.hypot(x0, x1)
        c0, c1 = rho, 0.0
        lo0, hi0 = -cyl_r, cyl_r
    up0, up1, up2 = hi0 - c0, hi1 - c1, hi2 - x2
    down0, down1, down2 = c0 - lo0, c1 - lo1, x2 - lo2
    depth0, depth1, depth2 = min(up0, down0), min(up1, down1), min(up2, down2)
    # The first smallest depth, as numpy's argmin.
    k, depth, up, down = 0, depth0, up0, down0
    if depth1 < depth:
        k, depth, up, down = 1, depth1, up1, down1
    if depth2 < depth:
        k, depth, up, down = 2, depth2, up2, down2
    sign = 1.0 if up <= down else -1.0
    n0 = sign if k == 0 else 0.0
    n1 = sign if k == 1 else 0.0
    n2 = sign if k == 2 else 0.0
    if cylinder:
        # Back from (rho, 0, z) to (x, y, z); on the axis the radial direction is +x.
        if rho == 0.0:
            cs, sn = 1.0, 0.0
        else:
            cs, sn = x0 / rho, x1 / rho
        a = n0
        n0, n1 = a * cs, a * sn
    return -depth - radius, -n0, -n1, -n2


@njit
def _nearest(
    p0: float,
    p1: float,
    p2: float,
    pos: np.ndarray,
    rot: np.ndarray,
    row: int,
    par: np.ndarray,
    ints: np.ndarray,
    g: int,
) -> tuple[float, float, float, float]:
    """Signed distance and world direction into shape ``g`` (pose ``row``) from one point.

    The steps of :meth:`.geometry.PrimitiveDistance._compute` for one point and one shape.
    All array elements are read before the first branch: numba does not prune the reference
    counting of an array that is read on one path and not on another that calls a function,
    and the atomic increments and decrements at every call made this several times slower.
    """
    r0, r1, r2 = p0 - pos[row, 0], p1 - pos[row, 1], p2 - pos[row, 2]
    m0, m1, m2 = rot[row, 0], rot[row, 1], rot[row, 2]
    m3, m4, m5 = rot[row, 3], rot[row, 4], rot[row, 5]
    m6, m7, m8 = rot[row, 6], rot[row, 7], rot[row, 8]
    # Local frame: x = R^T (p - c), i.e. (p - c) @ R for a row vector.
    x0 = r0 * m0 + r1 * m3 + r2 * m6
    x1 = r0 * m1 + r1 * m4 + r2 * m7
    x2 = r0 * m2 + r1 * m5 + r2 * m8
    kind = ints[g, KIND]
    # Core box, rounding radius, cylinder radius (unused for ellipsoids).
    lo0, lo1, lo2 = par[g, LO], par[g, LO + 1], par[g, LO + 2]
    hi0, hi1, hi2 = par[g, HI], par[g, HI + 1], par[g, HI + 2]
    radius, cyl_r, inv_r = par[g, RADIUS], par[g, CYL_R], par[g, INV_CYL_R]
    if kind == KIND_ELLIPSOID:
        signed, v0, v1, v2 = _ellipsoid(
            x0,
            x1,
            x2,
            par[g, AXES],
            par[g, AXES + 1],
            par[g, AXES + 2],
            par[g, SORTED_AXES],
            par[g, SORTED_AXES + 1],
            par[g, SORTED_AXES + 2],
            ints[g, ORDER],
            ints[g, ORDER + 1],
            ints[g, ORDER + 2],
        )
    else:
        # Clamp to the core box; cylinders also radially to the disc.
        near0 = min(max(x0, lo0), hi0)
        near1 = min(max(x1, lo1), hi1)
        near2 = min(max(x2, lo2), hi2)
        cylinder = kind == KIND_CYLINDER
        if cylinder:
            scale = max(math.sqrt(x0 * x0 + x1 * x1) * inv_r, 1.0)
            near0 /= scale
            near1 /= scale
        d0, d1, d2 = near0 - x0, near1 - x1, near2 - x2
        dist = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
        if dist > _ON_SURFACE:
            signed = dist - radius
            v0, v1, v2 = d0 / dist, d1 / dist, d2 / dist
        else:
            signed, v0, v1, v2 = _inside_core(
                x0, x1, x2, lo0, lo1, lo2, hi0, hi1, hi2, radius, cyl_r, cylinder
            )
    # World frame: R v.
    w0 = v0 * m0 + v1 * m1 + v2 * m2
    w1 = v0 * m3 + v1 * m4 + v2 * m5
    w2 = v0 * m6 + v1 * m7 + v2 * m8
    return signed, w0, w1, w2


@njit
def nearest_points(
    points: np.ndarray, pos: np.ndarray, rot: np.ndarray, par: np.ndarray, ints: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every point against every shape, as :meth:`.geometry.PrimitiveDistance.__call__`.

    Args:
        points: (P, 3) query points [m].
        pos: (G, 3) shape origins [m].
        rot: (G, 9) row-major rotations, local to world.
        par: (G, N_PAR) shape parameters.
        ints: (G, 4) shape kinds and axis orders.

    Returns:
        (P, G) signed distances, (P, G, 3) nearest points, (P, G, 3) directions.
    """
    n_points, n_shapes = points.shape[0], par.shape[0]
    distance = np.empty((n_points, n_shapes))
    point = np.empty((n_points, n_shapes, 3))
    direction = np.empty((n_points, n_shapes, 3))
    for k in range(n_points):
        p0, p1, p2 = points[k, 0], points[k, 1], points[k, 2]
        for g in range(n_shapes):
            d, v0, v1, v2 = _nearest(p0, p1, p2, pos, rot, g, par, ints, g)
            distance[k, g] = d
            direction[k, g, 0] = v0
            direction[k, g, 1] = v1
            direction[k, g, 2] = v2
            point[k, g, 0] = d * v0 + p0
            point[k, g, 1] = d * v1 + p1
            point[k, g, 2] = d * v2 + p2
    return distance, point, direction


def sensing_tables(
    ids: np.ndarray,
    par: np.ndarray,
    ints: np.ndarray,
    exclude: np.ndarray,
    cone: int,
    cos_half: float,
    reach: float,
    noise_std: float,
    dropout: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, tuple[int, float, float, float, float]]:
    """Pack a sensor set's kernel constants, once, into the record :func:`sense` reads.

    Args:
        ids: (G,) geom id of each shape.
        par: (G, N_PAR) shape parameters (:func:`shape_tables`).
        ints: (G, 4) shape kinds and axis orders.
        exclude: (N, G) True where a shape is invisible to a sensor, or (0, 0) for none.
        cone: :attr:`SensingSettings.cone`.
        cos_half: :attr:`SensingSettings.cos_half`.
        reach: :attr:`SensingSettings.reach` [m].
        noise_std: :attr:`SensingSettings.noise_std` [m].
        dropout: :attr:`SensingSettings.dropout`.

    Returns:
        ``(ids, par, ints, exclude, settings)``, settings ``tuple(SensingSettings)``.
    """
    settings = SensingSettings(
        int(cone), float(cos_half), float(reach), float(noise_std), float(dropout)
    )
    return ids, par, ints, exclude, tuple(settings)


@njit
def sense(
    positions: np.ndarray,
    normals: np.ndarray,
    xpos: np.ndarray,
    xmat: np.ndarray,
    tables: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, tuple[float, ...]],
) -> tuple[int, np.ndarray, np.ndarray, np.ndarray]:
    """The nearest seen primitive of every sensor, before noise and dropout.

    Follows the geometry pass and the reduction of ``ProximitySensors._read_numpy``: a shape
    excluded for the sensor, or outside its cone while the sensor is outside the shape, is
    skipped; the first nearest remaining shape is seen if its distance is at most ``reach``.
    Shapes that provably cannot be nearer than the nearest one so far, nor within range, are
    not computed (a bounding ball test), which changes no reading.

    Args:
        positions: (N, 3) sensor positions [m].
        normals: (N, 3) sensor normals.
        xpos: MuJoCo ``geom_xpos`` (all geoms).
        xmat: MuJoCo ``geom_xmat`` (all geoms).
        tables: the sensor set's constants (:func:`sensing_tables`).

    Returns:
        The status (:data:`OK`, or :data:`BAD_DATA` if a pose row is missing,
        :data:`BAD_NORMALS`, :data:`BAD_POSITIONS`, checked in that order before anything is
        computed), the (N,) signed distance of the seen shape (``reach`` where none), the
        (N, 3) direction into it (zeros where none) and the (N,) geom id seen (-1 where none).
    """
    ids, par, ints, exclude, settings = tables
    s = SensingSettings(*settings)
    cone = s.cone
    cos_half = s.cos_half
    reach = s.reach
    n, n_shapes = positions.shape[0], ids.shape[0]
    dist = np.empty(n)
    direction = np.zeros((n, 3))
    geom = np.full(n, -1, dtype=np.int64)
    # Indexing is not bounds-checked: every pose row must exist.
    rows = min(xpos.shape[0], xmat.shape[0])
    if xpos.shape[1] != 3 or xmat.shape[1] != 9:
        return BAD_DATA, dist, direction, geom
    for g in range(n_shapes):
        if not 0 <= ids[g] < rows:
            return BAD_DATA, dist, direction, geom
    if cone == CONE_HALF_ANGLE:
        for k in range(n):
            a0, a1, a2 = normals[k, 0], normals[k, 1], normals[k, 2]
            if not math.sqrt(a0 * a0 + a1 * a1 + a2 * a2) > 1e-12:
                return BAD_NORMALS, dist, direction, geom
    for k in range(n):
        if not (
            math.isfinite(positions[k, 0])
            and math.isfinite(positions[k, 1])
            and math.isfinite(positions[k, 2])
        ):
            return BAD_POSITIONS, dist, direction, geom
    use_exclude = exclude.shape[0] > 0
    for k in range(n):
        p0, p1, p2 = positions[k, 0], positions[k, 1], positions[k, 2]
        a0, a1, a2 = normals[k, 0], normals[k, 1], normals[k, 2]
        thresh = 0.0
        if cone == CONE_HALF_ANGLE:
            thresh = cos_half * math.sqrt(a0 * a0 + a1 * a1 + a2 * a2)
        best = np.inf
        best_g = -1
        b0 = b1 = b2 = 0.0
        for g in range(n_shapes):
            if use_exclude and exclude[k, g]:
                continue
            row = ids[g]
            # Skip a shape whose bounding ball is beyond the nearest so far or the range:
            # its signed distance is at least |p - c| - bound.
            limit = min(best, reach) + par[g, BOUND]
            if limit < np.inf:
                limit += _SKIP_MARGIN * (1.0 + abs(limit))
                c0, c1, c2 = p0 - xpos[row, 0], p1 - xpos[row, 1], p2 - xpos[row, 2]
                if limit < 0.0 or c0 * c0 + c1 * c1 + c2 * c2 > limit * limit:
                    continue
            d, v0, v1, v2 = _nearest(p0, p1, p2, xpos, xmat, row, par, ints, g)
            # Outside the shape, its nearest point must lie in the cone.
            if cone != CONE_NONE and d > 0.0 and v0 * a0 + v1 * a1 + v2 * a2 < thresh:
                continue
            if d < best:
                best, best_g = d, g
                b0, b1, b2 = v0, v1, v2
        if best_g >= 0 and best <= reach:
            dist[k] = best
            direction[k, 0] = b0
            direction[k, 1] = b1
            direction[k, 2] = b2
            geom[k] = ids[best_g]
        else:
            dist[k] = reach
    return OK, dist, direction, geom


@njit
def finish(
    positions: np.ndarray,
    found: tuple[np.ndarray, np.ndarray, np.ndarray],
    noise: np.ndarray,
    uniform: np.ndarray,
    settings: tuple[int, float, float, float, float],
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Obstacle points, noise and dropout, as the end of ``ProximitySensors._read_numpy``.

    Args:
        positions: (N, 3) sensor positions [m].
        found: what :func:`sense` found: the (N,) signed distance of the seen geom
            (``reach`` where none) [m], the (N, 3) direction into it (zeroed in place where a
            reading failed) and the (N,) geom seen (-1 where none; set to -1 in place where a
            reading failed).
        noise: (N,) standard normal draws, or empty for no noise.
        uniform: (N,) uniform draws in [0, 1), or empty for no dropout.
        settings: ``tuple(SensingSettings)``, of :func:`sensing_tables` (noise, dropout, range).

    Returns:
        The (N,) distance read, the (N, 3) obstacle points and the (N,) validity.
    """
    dist, direction, geom = found
    s = SensingSettings(*settings)
    noise_std = s.noise_std
    dropout = s.dropout
    reach = s.reach
    n = positions.shape[0]
    distance = np.empty(n)
    point = np.empty((n, 3))
    valid = np.ones(n, dtype=np.bool_)
    noisy = noise.shape[0] > 0
    failing = uniform.shape[0] > 0
    for k in range(n):
        d = dist[k]
        for i in range(3):
            point[k, i] = direction[k, i] * d + positions[k, i]
        d = max(d, 0.0)
        if noisy:
            d = min(max(d + noise[k] * noise_std, 0.0), reach)
        if geom[k] < 0:
            d = np.inf
        if failing and uniform[k] < dropout:
            d = np.nan
            valid[k] = False
            geom[k] = -1
            for i in range(3):
                direction[k, i] = 0.0
                point[k, i] = positions[k, i]
        distance[k] = d
    return distance, point, valid


@njit
def read(
    positions: np.ndarray,
    normals: np.ndarray,
    xpos: np.ndarray,
    xmat: np.ndarray,
    tables: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, tuple[float, ...]],
    out: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray],
) -> int:
    """:func:`sense` then :func:`finish` without noise or dropout, in one call.

    The results go into arrays the caller allocates (handing arrays back from a compiled
    function costs more than filling them), ``out``: the (N,) distance read, the (2, N, 3)
    direction and obstacle point, the (N,) validity and the (N,) geom id seen.

    Returns:
        The status of :func:`sense`.
    """
    distance_out, vectors_out, valid_out, geom_out = out
    status, dist, direction, geom = sense(positions, normals, xpos, xmat, tables)
    none = np.empty(0)
    distance, point, valid = finish(positions, (dist, direction, geom), none, none, tables[4])
    distance_out[:] = distance
    vectors_out[0] = direction
    vectors_out[1] = point
    valid_out[:] = valid
    geom_out[:] = geom
    return status
