r"""Compiled ray casting against MuJoCo primitives, and the time-of-flight tick (numba).

:func:`ray_geom` intersects a ray :math:`p + x\,u` (:math:`x \ge 0`) with one primitive in its
world pose (``geom_xpos``, ``geom_xmat``) and returns the nearest :math:`x`, or -1 for no hit.
It follows MuJoCo's ``mju_rayGeom`` (engine_ray.c) case by case, so the two agree number for
number (tests/sensing/test_raycast.py): a plane is one-sided and bounded by its size where the
size is positive; a ray that starts inside a solid returns the distance to where it leaves it;
capsules and cylinders are their round side plus caps or discs; boxes are six faces.

:func:`tof_tick` is one control tick of N time-of-flight sensors (:mod:`.system` holds the
reference in numpy and MuJoCo calls, and the meaning of every array): each sensor whose next
frame has started casts its rays, reduces them to zones and the zones to one reading, and
stores it in a ring of pending frames (only the frames the bus delivers, from the schedule's
table, :mod:`.schedule`); each sensor whose frame is due is handed over; every
sensor then reports its held reading, its age, and fails when the age passes the timeout.
The random numbers (noise, dropout) come from a counter-based hash of (seed, sensor, frame,
zone), :func:`hash_uniform`, so they do not depend on the order of evaluation or on which path
computes them.
"""

from __future__ import annotations

import math

import numpy as np

from springskin._jit import njit
from springskin.control.frames import sensor_basis

__all__ = ["ray_geom", "tof_tick", "hash_uniform", "MINVAL"]

#: MuJoCo's mjMINVAL.
MINVAL = 1e-15
_PLANE, _SPHERE, _CAPSULE, _ELLIPSOID, _CYLINDER, _BOX = 0, 2, 3, 4, 5, 6


@njit
def _quad(a: float, b: float, c: float) -> tuple[float, float, float]:
    """MuJoCo's ray_quad: the roots of a x^2 + 2 b x + c, and the first one >= 0 (or -1)."""
    det = b * b - a * c
    if det < MINVAL:
        return -1.0, -1.0, -1.0
    det = math.sqrt(det)
    x0 = (-b - det) / a
    x1 = (-b + det) / a
    if x0 >= 0:
        return x0, x0, x1
    if x1 >= 0:
        return x1, x0, x1
    return -1.0, x0, x1


@njit
def _sphere_test(d0: float, d1: float, d2: float, u0: float, u1: float, u2: float, r2: float):
    """The ray from ``pos + d`` along ``u`` meets the ball of squared radius r2 (MuJoCo's)."""
    a = u0 * u0 + u1 * u1 + u2 * u2
    b = u0 * d0 + u1 * d1 + u2 * d2
    c = d0 * d0 + d1 * d1 + d2 * d2 - r2
    return _quad(a, b, c)[0]


@njit
def ray_geom(
    p0: float,
    p1: float,
    p2: float,
    u0: float,
    u1: float,
    u2: float,
    xpos: np.ndarray,
    xmat: np.ndarray,
    row: int,
    kind: int,
    s0: float,
    s1: float,
    s2: float,
) -> float:
    """Nearest intersection of the ray ``p + x u`` (x >= 0) with geom ``row``, or -1.

    Args:
        p0: ray origin, x [m] (``p1``, ``p2``: y, z).
        p1: ray origin, y [m].
        p2: ray origin, z [m].
        u0: ray direction, x (the result is in units of its length).
        u1: ray direction, y.
        u2: ray direction, z.
        xpos: MuJoCo ``geom_xpos``.
        xmat: MuJoCo ``geom_xmat``.
        row: the geom's row in ``xpos``/``xmat``.
        kind: MuJoCo geom type (plane, sphere, capsule, ellipsoid, cylinder, box).
        s0: MuJoCo geom size[0] [m].
        s1: MuJoCo geom size[1] [m].
        s2: MuJoCo geom size[2] [m].
    """
    d0, d1, d2 = p0 - xpos[row, 0], p1 - xpos[row, 1], p2 - xpos[row, 2]
    m0, m1, m2 = xmat[row, 0], xmat[row, 1], xmat[row, 2]
    m3, m4, m5 = xmat[row, 3], xmat[row, 4], xmat[row, 5]
    m6, m7, m8 = xmat[row, 6], xmat[row, 7], xmat[row, 8]
    if kind == _SPHERE:
        return _sphere_test(d0, d1, d2, u0, u1, u2, s0 * s0)
    if kind == _CAPSULE:
        ssz = s0 + s1
        if _sphere_test(d0, d1, d2, u0, u1, u2, ssz * ssz) < 0:
            return -1.0
    elif kind == _CYLINDER:
        if _sphere_test(d0, d1, d2, u0, u1, u2, s0 * s0 + s1 * s1) < 0:
            return -1.0
    elif kind == _BOX:
        if _sphere_test(d0, d1, d2, u0, u1, u2, s0 * s0 + s1 * s1 + s2 * s2) < 0:
            return -1.0
    # Local frame: R^T (p - pos), R^T u.
    l0 = m0 * d0 + m3 * d1 + m6 * d2
    l1 = m1 * d0 + m4 * d1 + m7 * d2
    l2 = m2 * d0 + m5 * d1 + m8 * d2
    v0 = m0 * u0 + m3 * u1 + m6 * u2
    v1 = m1 * u0 + m4 * u1 + m7 * u2
    v2 = m2 * u0 + m5 * u1 + m8 * u2
    if kind == _PLANE:
        if v2 > -MINVAL:
            return -1.0
        x = -l2 / v2
        if x < 0:
            return -1.0
        q0 = l0 + x * v0
        q1 = l1 + x * v1
        if (s0 <= 0 or abs(q0) <= s0) and (s1 <= 0 or abs(q1) <= s1):
            return x
        return -1.0
    if kind == _ELLIPSOID:
        i0, i1, i2 = 1.0 / (s0 * s0), 1.0 / (s1 * s1), 1.0 / (s2 * s2)
        a = i0 * v0 * v0 + i1 * v1 * v1 + i2 * v2 * v2
        b = i0 * v0 * l0 + i1 * v1 * l1 + i2 * v2 * l2
        c = i0 * l0 * l0 + i1 * l1 * l1 + i2 * l2 * l2 - 1.0
        return _quad(a, b, c)[0]
    if kind == _BOX:
        x = -1.0
        for i in range(3):
            if i == 0:
                li, vi, si = l0, v0, s0
            elif i == 1:
                li, vi, si = l1, v1, s1
            else:
                li, vi, si = l2, v2, s2
            if abs(vi) <= MINVAL:
                continue
            for side in (-1.0, 1.0):
                sol = (side * si - li) / vi
                if sol < 0:
                    continue
                q0 = l0 + sol * v0
                q1 = l1 + sol * v1
                q2 = l2 + sol * v2
                if i == 0:
                    inside = abs(q1) <= s1 and abs(q2) <= s2
                elif i == 1:
                    inside = abs(q0) <= s0 and abs(q2) <= s2
                else:
                    inside = abs(q0) <= s0 and abs(q1) <= s1
                if inside and (x < 0 or sol < x):
                    x = sol
        return x
    # Cylinder and capsule: the round side first.
    x = -1.0
    a = v0 * v0 + v1 * v1
    b = v0 * l0 + v1 * l1
    c = l0 * l0 + l1 * l1 - s0 * s0
    sol = _quad(a, b, c)[0]
    if sol >= 0 and abs(l2 + sol * v2) <= s1:
        x = sol
    if kind == _CYLINDER:
        if abs(v2) > MINVAL:
            for side in (-1.0, 1.0):
                sol = (side * s1 - l2) / v2
                if sol >= 0:
                    q0 = l0 + sol * v0
                    q1 = l1 + sol * v1
                    if q0 * q0 + q1 * q1 <= s0 * s0 and (x < 0 or sol < x):
                        x = sol
        return x
    # Capsule caps: the half spheres beyond the flat ends.
    a += v2 * v2
    for side in (1.0, -1.0):
        e2 = l2 - side * s1
        b = v0 * l0 + v1 * l1 + v2 * e2
        c = l0 * l0 + l1 * l1 + e2 * e2 - s0 * s0
        _, x0, x1 = _quad(a, b, c)
        for root in (x0, x1):
            if root >= 0:
                z = l2 + root * v2
                if (side > 0 and z >= s1) or (side < 0 and z <= -s1):
                    if x < 0 or root < x:
                        x = root
    return x


_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)
_GOLD = np.uint64(0x9E3779B97F4A7C15)
_PRIME = np.uint64(0x100000001B3)


@njit
def hash_uniform(seed: int, sensor: int, frame: int, slot: int) -> float:
    """A uniform number in (0, 1] from (seed, sensor, frame, slot): splitmix64 of a key."""
    key = np.uint64(seed) * _PRIME
    key = (key ^ np.uint64(sensor)) * _PRIME
    key = (key ^ np.uint64(frame)) * _PRIME
    key = (key ^ np.uint64(slot)) + _GOLD
    z = (key ^ (key >> np.uint64(30))) * _M1
    z = (z ^ (z >> np.uint64(27))) * _M2
    z = z ^ (z >> np.uint64(31))
    return (float(z >> np.uint64(11)) + 1.0) * (1.0 / 9007199254740992.0)


@njit
def cone_candidates(
    o0: float,
    o1: float,
    o2: float,
    z0: float,
    z1: float,
    z2: float,
    rays: np.ndarray,
    xpos: np.ndarray,
    ids: np.ndarray,
    kinds: np.ndarray,
    rbound: np.ndarray,
    limit: float,
    cand: np.ndarray,
) -> int:
    """The geoms a sensor's rays can hit, written to ``cand``; returns how many.

    Every ray lies in the cone of half-angle alpha about the sensor's axis z, where cos alpha is
    the smallest z component of the (unit) rays. A geom's bounding ball of radius rb about the
    point w (from the ray origin) meets that cone only if the angle between w and z is at most
    alpha + asin(rb / |w|), and meets the rays' reach only if |w| - rb <= ``limit``; a ball
    that holds the origin and every plane (unbounded) are kept. The test is conservative: a
    geom it drops no ray of the sensor can hit, so the hits are those of testing every geom.
    """
    cmin = 1.0
    for r in range(rays.shape[0]):
        if rays[r, 2] < cmin:
            cmin = rays[r, 2]
    alpha = math.acos(max(-1.0, min(1.0, cmin)))
    nc = 0
    for g in range(ids.shape[0]):
        keep = kinds[g] == _PLANE
        if not keep:
            row = ids[g]
            w0 = xpos[row, 0] - o0
            w1 = xpos[row, 1] - o1
            w2 = xpos[row, 2] - o2
            dist = math.sqrt(w0 * w0 + w1 * w1 + w2 * w2)
            rb = rbound[g]
            if dist <= rb:
                keep = True
            elif dist - rb <= limit:
                cw = max(-1.0, min(1.0, (w0 * z0 + w1 * z1 + w2 * z2) / dist))
                keep = math.acos(cw) <= alpha + math.asin(rb / dist) + 1e-9
        if keep:
            cand[nc] = g
            nc += 1
    return nc


@njit
def cast_zones(
    p: np.ndarray,
    n: np.ndarray,
    rays: np.ndarray,
    ray_zone: np.ndarray,
    xpos: np.ndarray,
    xmat: np.ndarray,
    ids: np.ndarray,
    kinds: np.ndarray,
    sizes: np.ndarray,
    rbound: np.ndarray,
    is_self: np.ndarray,
    reach: float,
    offset: float,
    other_out: np.ndarray,
    self_out: np.ndarray,
    cand: np.ndarray,
) -> None:
    """Per zone, the nearest hit of a sensor's rays on other geoms and on the robot itself.

    Rays start ``offset`` along the normal from the sensor point (so that the surface it sits
    on is not hit) and their distances are counted from the sensor point; hits beyond
    ``reach`` are ignored (inf where nothing is hit). ``cand`` (at least as long as ``ids``)
    is scratch space: the geoms the sensor's cone can reach (:func:`cone_candidates`), found
    once per sensor, so that each ray tests only those.
    """
    x0, x1, x2, y0, y1, y2, z0, z1, z2 = sensor_basis(n[0], n[1], n[2])
    o0 = p[0] + offset * z0
    o1 = p[1] + offset * z1
    o2 = p[2] + offset * z2
    other_out[:] = np.inf
    self_out[:] = np.inf
    limit = reach - offset
    nc = cone_candidates(o0, o1, o2, z0, z1, z2, rays, xpos, ids, kinds, rbound, limit, cand)
    for r in range(rays.shape[0]):
        a, b, c = rays[r, 0], rays[r, 1], rays[r, 2]
        u0 = a * x0 + b * y0 + c * z0
        u1 = a * x1 + b * y1 + c * z1
        u2 = a * x2 + b * y2 + c * z2
        best_o = limit
        best_s = limit
        for i in range(nc):
            g = cand[i]
            row = ids[g]
            kind = kinds[g]
            best = best_s if is_self[g] else best_o
            if kind != _PLANE:
                # bounding ball: the ray's closest approach and its entry beyond the best
                w0 = xpos[row, 0] - o0
                w1 = xpos[row, 1] - o1
                w2 = xpos[row, 2] - o2
                tc = w0 * u0 + w1 * u1 + w2 * u2
                rb = rbound[g]
                if tc + rb < 0:
                    continue
                perp = w0 * w0 + w1 * w1 + w2 * w2 - tc * tc
                if perp > rb * rb:
                    continue
                if tc - rb > best:
                    continue
            x = ray_geom(
                o0, o1, o2, u0, u1, u2, xpos, xmat, row, kind, sizes[g, 0], sizes[g, 1], sizes[g, 2]
            )
            if x >= 0 and x < best:
                if is_self[g]:
                    best_s = x
                else:
                    best_o = x
        z = ray_zone[r]
        if best_o < limit and best_o + offset < other_out[z]:
            other_out[z] = best_o + offset
        if best_s < limit and best_s + offset < self_out[z]:
            self_out[z] = best_s + offset


@njit
def zone_reading(
    other: np.ndarray,
    own: np.ndarray,
    mask: bool,
    tol: float,
    min_range: float,
    reach: float,
    noise: float,
    noise_rel: float,
    dropout: float,
    seed: int,
    sensor: int,
    frame: int,
    zone_out: np.ndarray,
    bias: float,
    bias_slope: float,
    free_out: np.ndarray,
) -> tuple[float, int, bool]:
    """Zone distances of one frame (into ``zone_out``; NaN where a zone failed) and the reading.

    A zone's distance d reads ``d + bias + bias_slope d`` plus its noise (:mod:`.tof`).
    ``free_out`` gets how far each zone's rays are known to have passed through free space
    when it reads no target: inf, except for a zone the self-mask discarded, whose rays
    stopped at the robot's own link: its expected self-distance less the mask's tolerance.

    Returns:
        The reading's distance (inf: nothing seen; NaN: every zone failed), its zone (-1 when
        none) and its validity.
    """
    best = np.inf
    best_z = -1
    any_valid = False
    for z in range(other.shape[0]):
        d = min(other[z], own[z])
        free_out[z] = np.inf
        if mask and own[z] - tol <= d:
            d = np.inf  # the calibrated mask: the robot's own body explains this return
            free_out[z] = max(own[z] - tol, 0.0)
        u_drop = hash_uniform(seed, sensor, frame, 3 * z)
        if d < min_range or u_drop <= dropout:
            zone_out[z] = np.nan
            continue
        any_valid = True
        if d < np.inf:
            u1 = hash_uniform(seed, sensor, frame, 3 * z + 1)
            u2 = hash_uniform(seed, sensor, frame, 3 * z + 2)
            g = math.sqrt(-2.0 * math.log(u1)) * math.cos(2.0 * math.pi * u2)
            d = min(max(d + (bias + bias_slope * d) + (noise + noise_rel * d) * g, 0.0), reach)
        zone_out[z] = d
        if d < best or best_z < 0:
            best = d
            best_z = z
    if not any_valid:
        return np.nan, -1, False
    if best == np.inf:
        return np.inf, -1, True
    return best, best_z, True


@njit
def tof_tick(
    t: float,
    positions: np.ndarray,
    normals: np.ndarray,
    xpos: np.ndarray,
    xmat: np.ndarray,
    consts: tuple,
    state: tuple,
    out: tuple,
) -> int:
    """One tick of N time-of-flight sensors (see ``ToFSensors._tick_numpy`` for the meaning).

    Args:
        t: the tick's time [s].
        positions: (N, 3) the sensor points [m].
        normals: (N, 3) their unit normals.
        xpos: MjData's ``geom_xpos``.
        xmat: MjData's ``geom_xmat``.
        consts: the sensors' constants, built once (``ToFSensors``): ``(ids, kinds, sizes,
            rbound, is_self, rays, ray_zone, axes, fpar, ipar)``, with ``fpar`` = (period,
            latency, timeout, reach, min_range, noise, noise_rel, dropout, mask_tol, offset,
            bias, bias_slope) and ``ipar`` = (seed, self_mask, ring size).
        state: the schedule and the held readings, updated in place: ``(start, delay,
            frame, count, base, next_entry, last_cast, slot_frame, slot_t, slot_delay,
            slot_dist, slot_zone, slot_valid, slot_zones, held, held_frame, held_zone,
            held_zones, work, cand, slot_free, held_free)``; ``slot_free`` and ``held_free``
            the zones' free distances (:func:`zone_reading`) beside ``slot_zones`` and
            ``held_zones``; ``start``, ``delay``, ``frame``, ``count`` and ``base`` are the
            delivered frames (:class:`.schedule.FrameSchedule`: entry e of sensor k is column
            ``e - base[k]``), ``next_entry`` each sensor's first entry not
            yet started; ``last_cast``, ``slot_frame`` and ``held_frame`` count entries of
            that table; ``held`` is (N, 3): the held reading's sample time, distance and
            validity.
        out: ``(distance, direction, valid, age)``, written.

    Returns:
        The number of sensors that cast.
    """
    ids, kinds, sizes, rbound, is_self, rays, ray_zone, axes, fpar, ipar = consts
    (
        start, delay, frame, count, base, next_entry, last_cast, slot_frame, slot_t,
        slot_delay, slot_dist, slot_zone, slot_valid, slot_zones, held, held_frame, held_zone,
        held_zones, work, cand, slot_free, held_free,
    ) = state  # fmt: skip
    distance, direction, valid, age = out
    period, timeout = fpar[0], fpar[2]
    reach, min_range, noise, noise_rel = fpar[3], fpar[4], fpar[5], fpar[6]
    dropout, tol, offset = fpar[7], fpar[8], fpar[9]
    bias, bias_slope = fpar[10], fpar[11]
    seed, mask, ring = ipar[0], ipar[1] != 0, ipar[2]
    other = work[0]
    own = work[1]
    cast = 0
    late = t + 1e-9 * period
    for k in range(positions.shape[0]):
        # the newest delivered frame whose start has come
        e = next_entry[k]
        b = base[k]
        started = -1
        while e - b < count[k] and start[k, e - b] <= late:
            started = e
            e += 1
        next_entry[k] = e
        if started >= 0:
            cast_zones(
                positions[k], normals[k], rays, ray_zone, xpos, xmat, ids, kinds, sizes,
                rbound, is_self, reach, offset, other, own, cand,
            )  # fmt: skip
            s = started % ring
            d, z, ok = zone_reading(
                other, own, mask, tol, min_range, reach, noise, noise_rel, dropout, seed, k,
                frame[k, started - b], slot_zones[k, s], bias, bias_slope, slot_free[k, s],
            )  # fmt: skip
            slot_frame[k, s] = started
            slot_t[k, s] = t
            slot_delay[k, s] = delay[k, started - b]
            slot_dist[k, s] = d
            slot_zone[k, s] = z
            slot_valid[k, s] = ok
            last_cast[k] = started
            cast += 1
        # hand over, in order, every cast frame whose delay has passed since it sampled
        for f in range(max(held_frame[k] + 1, last_cast[k] - ring + 1), last_cast[k] + 1):
            s = f % ring
            if slot_frame[k, s] != f:
                continue  # never cast (the tick skipped it)
            if slot_t[k, s] + slot_delay[k, s] > t + 1e-12:
                break
            held[k, 0] = slot_t[k, s]
            held[k, 1] = slot_dist[k, s]
            held[k, 2] = 1.0 if slot_valid[k, s] else 0.0
            held_zone[k] = slot_zone[k, s]
            held_zones[k] = slot_zones[k, s]
            held_free[k] = slot_free[k, s]
            held_frame[k] = f
        a = t - held[k, 0]
        age[k] = a
        ok = held[k, 2] > 0.5 and a <= timeout
        valid[k] = ok
        z = held_zone[k]
        if not ok:
            distance[k] = np.nan
        else:
            distance[k] = held[k, 1]
        if ok and z >= 0:
            x0, x1, x2, y0, y1, y2, z0, z1, z2 = sensor_basis(
                normals[k, 0], normals[k, 1], normals[k, 2]
            )
            a0, a1, a2 = axes[z, 0], axes[z, 1], axes[z, 2]
            direction[k, 0] = a0 * x0 + a1 * y0 + a2 * z0
            direction[k, 1] = a0 * x1 + a1 * y1 + a2 * z1
            direction[k, 2] = a0 * x2 + a1 * y2 + a2 * z2
        else:
            direction[k, 0] = 0.0
            direction[k, 1] = 0.0
            direction[k, 2] = 0.0
    return cast
