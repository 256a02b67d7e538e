"""The virtual sensors' closest pairs as one compiled loop (see :mod:`springskin.sensing.body`).

Per point and geom: the broad phase (the distance between the point and the geom's centre,
less the geom's bounding radius and the point's radius, beyond ``reach``: skipped), then the
exact signed distance of :func:`springskin.sensing._kernels._nearest`, unless that lower
bound already reaches the geom's best so far; the nearest point per geom wins (the first on
a tie, as ``argmin`` in the numpy reference).
"""

from __future__ import annotations

import math

import numpy as np

from springskin._jit import njit
from springskin.sensing._kernels import _nearest

__all__ = ["closest_pairs", "closest_pairs_memory"]


@njit
def closest_pairs(
    points: np.ndarray,
    radius: np.ndarray,
    pos: np.ndarray,
    rot: np.ndarray,
    rbound: np.ndarray,
    reach: np.ndarray,
    par: np.ndarray,
    ints: np.ndarray,
    link: np.ndarray,
    dist: np.ndarray,
    direc: np.ndarray,
) -> None:
    """Fill link (G, 3), dist (G,) and direc (G, 3) (inf and zeros where nothing is near)."""
    n_geoms = pos.shape[0]
    best = np.full(n_geoms, np.inf)
    for g in range(n_geoms):
        dist[g] = np.inf
        link[g, 0], link[g, 1], link[g, 2] = pos[g, 0], pos[g, 1], pos[g, 2]
        direc[g, 0] = direc[g, 1] = direc[g, 2] = 0.0
    for k in range(points.shape[0]):
        p0, p1, p2 = points[k, 0], points[k, 1], points[k, 2]
        rk = radius[k]
        for g in range(n_geoms):
            c0, c1, c2 = p0 - pos[g, 0], p1 - pos[g, 1], p2 - pos[g, 2]
            low = math.sqrt(c0 * c0 + c1 * c1 + c2 * c2) - rbound[g] - rk  # <= the distance
            if low > reach[g] or low >= best[g]:
                continue
            d, v0, v1, v2 = _nearest(p0, p1, p2, pos, rot, g, par, ints, g)
            e = d - rk
            if e < best[g]:
                best[g] = e
                link[g, 0] = d * v0 + p0
                link[g, 1] = d * v1 + p1
                link[g, 2] = d * v2 + p2
                direc[g, 0], direc[g, 1], direc[g, 2] = -v0, -v1, -v2
    for g in range(n_geoms):
        if best[g] <= reach[g]:
            dist[g] = max(best[g], 0.0)
        else:
            link[g, 0], link[g, 1], link[g, 2] = pos[g, 0], pos[g, 1], pos[g, 2]
            direc[g, 0] = direc[g, 1] = direc[g, 2] = 0.0


@njit
def closest_pairs_memory(
    P: np.ndarray,
    seen_t: np.ndarray,
    spread: np.ndarray,
    alive: np.ndarray,
    rate: np.ndarray,
    grow: np.ndarray,
    t: float,
    pos: np.ndarray,
    rot: np.ndarray,
    rows: np.ndarray,
    rbound: np.ndarray,
    reach: np.ndarray,
    par: np.ndarray,
    ints: np.ndarray,
    link: np.ndarray,
    dist: np.ndarray,
    direc: np.ndarray,
) -> None:
    """:func:`closest_pairs` on a memory's own arrays: its live points, radii grown with age.

    ``grow`` is ``[obstacle_speed, inflate_max, approach_max]``; a point's radius is its
    spread radius plus the larger of ``min(obstacle_speed * age, inflate_max)`` and
    ``min(rate * age, approach_max)``, age ``max(t - seen, 0)``, as
    :meth:`springskin.control.memory.SkinMemory.points`. ``pos`` and ``rot`` are MjData's
    ``geom_xpos`` and ``geom_xmat`` (every geom); ``rows`` the G geoms' rows in them.
    """
    n_geoms = rows.shape[0]
    best = np.full(n_geoms, np.inf)
    for g in range(n_geoms):
        r = rows[g]
        dist[g] = np.inf
        link[g, 0], link[g, 1], link[g, 2] = pos[r, 0], pos[r, 1], pos[r, 2]
        direc[g, 0] = direc[g, 1] = direc[g, 2] = 0.0
    speed, cap, amax = grow[0], grow[1], grow[2]
    for k in range(P.shape[0]):
        if not alive[k]:
            continue
        p0, p1, p2 = P[k, 0], P[k, 1], P[k, 2]
        age = max(t - seen_t[k], 0.0)
        rk = spread[k] + max(min(speed * age, cap), min(rate[k] * age, amax))
        for g in range(n_geoms):
            r = rows[g]
            c0, c1, c2 = p0 - pos[r, 0], p1 - pos[r, 1], p2 - pos[r, 2]
            low = math.sqrt(c0 * c0 + c1 * c1 + c2 * c2) - rbound[g] - rk  # <= the distance
            if low > reach[g] or low >= best[g]:
                continue
            d, v0, v1, v2 = _nearest(p0, p1, p2, pos, rot, r, par, ints, g)
            e = d - rk
            if e < best[g]:
                best[g] = e
                link[g, 0] = d * v0 + p0
                link[g, 1] = d * v1 + p1
                link[g, 2] = d * v2 + p2
                direc[g, 0], direc[g, 1], direc[g, 2] = -v0, -v1, -v2
    for g in range(n_geoms):
        if best[g] <= reach[g]:
            dist[g] = max(best[g], 0.0)
        else:
            r = rows[g]
            link[g, 0], link[g, 1], link[g, 2] = pos[r, 0], pos[r, 1], pos[r, 2]
            direc[g, 0] = direc[g, 1] = direc[g, 2] = 0.0
