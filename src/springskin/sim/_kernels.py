"""Compiled kernels of the simulation loop (see :mod:`springskin._jit`)."""

from __future__ import annotations

import numpy as np

from springskin._jit import njit

__all__ = ["scan_contacts"]


@njit
def scan_contacts(geom, dist, owner, near):
    """One pass over MuJoCo's contact list: near distances per robot and the touching contacts.

    Args:
        geom: (ncon, 2) the geoms of each contact.
        dist: (ncon,) their distances [m] (negative: penetration).
        owner: (ngeom,) the robot index of each geom, -1 for obstacles.
        near: (robots,) updated in place: the smallest distance of a contact between the robot
            and anything that is not itself.

    Returns:
        The indices of the contacts that touch (distance <= 0) and involve a robot.
    """
    ncon = dist.shape[0]
    hits = np.empty(ncon, np.int64)
    count = 0
    for c in range(ncon):
        o1 = owner[geom[c, 0]]
        o2 = owner[geom[c, 1]]
        dc = dist[c]
        if o1 != o2:
            if o1 >= 0 and dc < near[o1]:
                near[o1] = dc
            if o2 >= 0 and dc < near[o2]:
                near[o2] = dc
        if dc <= 0.0 and (o1 >= 0 or o2 >= 0):
            hits[count] = c
            count += 1
    return hits[:count]
