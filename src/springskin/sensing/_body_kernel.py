"""The virtual sensors' closest pairs as one compiled loop (see :mod:`springskin.sensing.body`).

Per point and geom: the broad phase (the distance between the point and the geom's centre,
less the geom's bounding radius and the point's radius, beyond ``reach``: skipped), then the
exact signed distance of :func:`springskin.sensing._kernels._nearest`; the nearest point per
geom wins (the first on a tie, as ``argmin`` in the numpy reference).
"""

from __future__ import annotations

import math

import numpy as np

from springskin._jit import njit
from springskin.sensing._kernels import _nearest

__all__ = ["closest_pairs"]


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
            if math.sqrt(c0 * c0 + c1 * c1 + c2 * c2) - rbound[g] - rk > reach[g]:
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
