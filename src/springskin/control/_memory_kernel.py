"""The memory's update as one compiled loop (see :mod:`springskin.control.memory`).

The same steps, in the same order, as :meth:`SkinMemory._update_numpy
<springskin.control.memory.SkinMemory._update_numpy>`: push the pose, per new frame find the
pose at its sample time, update its zones' closing speeds once the speed window has passed,
clear the points its zones' rays passed through, add or refresh one point per zone return, then
forget the expired points. Nothing is allocated.
"""

from __future__ import annotations

import math

import numpy as np

from springskin._jit import njit
from springskin.control.frames import sensor_basis

__all__ = ["update"]

_TIME_TOL = 1e-9


#: Rows x, y, z of a sensor frame: the one formula, compiled once.
_basis = sensor_basis


@njit
def update(
    t: float,
    pos: np.ndarray,
    nrm: np.ndarray,
    frame: np.ndarray,
    sample_t: np.ndarray,
    zones: np.ndarray,
    axes: np.ndarray,
    cos_clear: np.ndarray,
    cos_spread: np.ndarray,
    sin_spread: np.ndarray,
    reach: np.ndarray,
    empty_reach: np.ndarray,
    clear_free: np.ndarray,
    fpar: np.ndarray,
    ipar: np.ndarray,
    last_frame: np.ndarray,
    hist_t: np.ndarray,
    hist_pos: np.ndarray,
    hist_nrm: np.ndarray,
    P: np.ndarray,
    seen_t: np.ndarray,
    radius: np.ndarray,
    alive: np.ndarray,
    rate: np.ndarray,
    direct: np.ndarray,
    ref_t: np.ndarray,
    ref_pos: np.ndarray,
    ref_nrm: np.ndarray,
    ref_d: np.ndarray,
    speed: np.ndarray,
) -> None:
    """One update of the memory, in place (arguments as the arrays of ``SkinMemory``)."""
    retention, merge, margin = fpar[0], fpar[1], fpar[2]
    smax, window, band0, band1, floor = fpar[5], fpar[6], fpar[7], fpar[8], fpar[9]
    track2 = fpar[10] * fpar[10]
    h = hist_t.shape[0]
    n = pos.shape[0]
    nz = axes.shape[1]
    cap = P.shape[0]
    head = (ipar[0] + 1) % h
    ipar[0] = head
    ipar[1] = min(ipar[1] + 1, h)
    hist_t[head] = t
    for k in range(n):
        for c in range(3):
            hist_pos[head, k, c] = pos[k, c]
            hist_nrm[head, k, c] = nrm[k, c]
    count = ipar[1]
    merge2 = merge * merge
    for k in range(n):
        f = frame[k]
        if f < 0 or f == last_frame[k]:
            continue
        last_frame[k] = f
        ts = sample_t[k]
        # the pose at the sample time
        found = -1
        newer = -1
        for back in range(count):
            i = (head - back) % h
            if hist_t[i] <= ts + _TIME_TOL:
                found = i
                break
            newer = i
        if found < 0:
            continue
        if newer < 0 or ts - hist_t[found] <= _TIME_TOL:
            w = 0.0
            newer = found
        else:
            w = (ts - hist_t[found]) / (hist_t[newer] - hist_t[found])
        s0 = hist_pos[found, k, 0] + w * (hist_pos[newer, k, 0] - hist_pos[found, k, 0])
        s1 = hist_pos[found, k, 1] + w * (hist_pos[newer, k, 1] - hist_pos[found, k, 1])
        s2 = hist_pos[found, k, 2] + w * (hist_pos[newer, k, 2] - hist_pos[found, k, 2])
        m0 = hist_nrm[found, k, 0] + w * (hist_nrm[newer, k, 0] - hist_nrm[found, k, 0])
        m1 = hist_nrm[found, k, 1] + w * (hist_nrm[newer, k, 1] - hist_nrm[found, k, 1])
        m2 = hist_nrm[found, k, 2] + w * (hist_nrm[newer, k, 2] - hist_nrm[found, k, 2])
        x0, x1, x2, y0, y1, y2, z0, z1, z2 = _basis(m0, m1, m2)
        if smax > 0.0:
            _closing_speeds(
                k, ts, s0, s1, s2, m0, m1, m2, x0, x1, x2, y0, y1, y2, z0, z1, z2, zones, axes,
                cos_clear, cos_spread, reach, empty_reach, smax, window, band0, band1, ref_t,
                ref_pos, ref_nrm, ref_d, speed,
            )  # fmt: skip
        # clear: every point a zone's rays passed through
        for i in range(cap):
            if not alive[i]:
                continue
            r0, r1, r2 = P[i, 0] - s0, P[i, 1] - s1, P[i, 2] - s2
            dist = math.sqrt(r0 * r0 + r1 * r1 + r2 * r2)
            if dist <= 0.0:
                continue
            for z in range(nz):
                d = zones[k, z]
                if d != d:
                    continue
                upto = (min(d, reach[k]) if d < np.inf else clear_free[k, z]) - margin
                if not dist < upto:
                    continue
                a0, a1, a2 = axes[k, z, 0], axes[k, z, 1], axes[k, z, 2]
                u0 = a0 * x0 + a1 * y0 + a2 * z0
                u1 = a0 * x1 + a1 * y1 + a2 * z1
                u2 = a0 * x2 + a1 * y2 + a2 * z2
                if (r0 * u0 + r1 * u1 + r2 * u2) / dist >= cos_clear[k, z]:
                    alive[i] = False
                    break
        # add or refresh
        for z in range(nz):
            d = zones[k, z]
            if not d <= reach[k]:  # NaN, inf or beyond the reach: no point
                continue
            a0, a1, a2 = axes[k, z, 0], axes[k, z, 1], axes[k, z, 2]
            p0 = s0 + d * (a0 * x0 + a1 * y0 + a2 * z0)
            p1 = s1 + d * (a0 * x1 + a1 * y1 + a2 * z1)
            p2 = s2 + d * (a0 * x2 + a1 * y2 + a2 * z2)
            best = np.inf
            bi = -1
            free = -1
            oldest = 0
            near = 0.0  # the fastest point seen approaching within the track radius
            for i in range(cap):
                if alive[i]:
                    g = (P[i, 0] - p0) ** 2 + (P[i, 1] - p1) ** 2 + (P[i, 2] - p2) ** 2
                    if g < best:
                        best, bi = g, i
                    if direct[i] and g <= track2:
                        near = max(near, rate[i])
                elif free < 0:
                    free = i
                if seen_t[i] < seen_t[oldest]:
                    oldest = i
            own = speed[k, z]
            c = own if own > 0.0 else near
            if bi < 0 or best > merge2:
                bi = free if free >= 0 else oldest
                origin = own > 0.0
            else:  # a refreshed point stays approaching
                c = max(c, rate[bi])
                origin = own > 0.0 or direct[bi]
            if own > 0.0:  # the points around a return seen approaching: one moving obstacle
                for i in range(cap):
                    if alive[i]:
                        g = (P[i, 0] - p0) ** 2 + (P[i, 1] - p1) ** 2 + (P[i, 2] - p2) ** 2
                        if g <= track2:
                            rate[i] = max(rate[i], own, floor)
            P[bi, 0], P[bi, 1], P[bi, 2] = p0, p1, p2
            seen_t[bi] = ts
            radius[bi] = d * sin_spread[k, z]
            rate[bi] = max(c, floor) if c > 0.0 else 0.0
            direct[bi] = origin
            alive[bi] = True
    for i in range(cap):
        if alive[i] and t - seen_t[i] > retention:
            alive[i] = False


@njit
def _closing_speeds(
    k, ts, s0, s1, s2, m0, m1, m2, x0, x1, x2, y0, y1, y2, z0, z1, z2, zones, axes, cos_clear,
    cos_spread, reach, empty_reach, smax, window, band0, band1, ref_t, ref_pos, ref_nrm, ref_d,
    speed,
):  # fmt: skip
    """Sensor k's zones' closing speeds against its reference frame.

    As ``SkinMemory._closing_speeds``; the frame becomes the new reference once the window has
    passed.
    """
    nz = axes.shape[1]
    rt = ref_t[k]
    el = ts - rt
    if rt > -np.inf and el < window - _TIME_TOL:
        return
    for z in range(nz):
        speed[k, z] = 0.0
    if rt > -np.inf and el > 0.0:
        q0, q1, q2, w0, w1, w2, v0, v1, v2 = _basis(ref_nrm[k, 0], ref_nrm[k, 1], ref_nrm[k, 2])
        for z in range(nz):
            d = zones[k, z]
            if not d <= reach[k]:
                continue
            a0, a1, a2 = axes[k, z, 0], axes[k, z, 1], axes[k, z, 2]
            r0 = s0 + d * (a0 * x0 + a1 * y0 + a2 * z0) - ref_pos[k, 0]
            r1 = s1 + d * (a0 * x1 + a1 * y1 + a2 * z1) - ref_pos[k, 1]
            r2 = s2 + d * (a0 * x2 + a1 * y2 + a2 * z2) - ref_pos[k, 2]
            dist = math.sqrt(r0 * r0 + r1 * r1 + r2 * r2)
            if not dist > 0.0:
                continue
            e = -np.inf
            for zr in range(nz):
                rd = ref_d[k, zr]
                if rd != rd:
                    continue
                upto = min(rd, reach[k]) if rd < np.inf else empty_reach[k]
                b0, b1, b2 = axes[k, zr, 0], axes[k, zr, 1], axes[k, zr, 2]
                u0 = b0 * q0 + b1 * w0 + b2 * v0
                u1 = b0 * q1 + b1 * w1 + b2 * v1
                u2 = b0 * q2 + b1 * w2 + b2 * v2
                cos = (r0 * u0 + r1 * u1 + r2 * u2) / dist
                # its own zone: anywhere within the cone circumscribing it
                if cos >= cos_clear[k, zr] or (zr == z and cos >= cos_spread[k, z]):
                    e = max(e, upto - dist)
            if e > band0 + band1 * d:
                speed[k, z] = min(e / el, smax)
    ref_t[k] = ts
    ref_pos[k, 0], ref_pos[k, 1], ref_pos[k, 2] = s0, s1, s2
    ref_nrm[k, 0], ref_nrm[k, 1], ref_nrm[k, 2] = m0, m1, m2
    for z in range(nz):
        ref_d[k, z] = zones[k, z]
