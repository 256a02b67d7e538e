r"""The scan of MuJoCo's contact list that the collision accounting rests on.

After every physics step the simulation reads MuJoCo's contact list, one pair of geoms and its
distance :math:`d_c` [m] per contact (negative: penetration), and the owner of each geom (the
robot's index, -1 for obstacles). One pass over it gives

* per robot, the *near distance*: the smallest :math:`d_c` over the contacts between the robot
  and anything that is not itself (obstacles within the contact band, other robots), which
  feeds the clearance signal;
* the *touching* contacts: :math:`d_c \le 0` (a contact at exactly zero distance is a touch)
  with at least one robot geom; the simulation turns the pairs that start touching into
  collision events (obstacle, robot or self).

:func:`scan_contacts` is the numpy reference; :func:`springskin.sim._kernels.scan_contacts` is
the same pass as a numba kernel. :func:`contact_scanner` picks one as
:func:`springskin._jit.jit_enabled` says; both have the same contract.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from springskin._jit import jit_enabled

__all__ = ["scan_contacts", "contact_scanner"]


def scan_contacts(
    geom: np.ndarray, dist: np.ndarray, owner: np.ndarray, near: np.ndarray
) -> np.ndarray:
    """Near distances per robot and the touching contacts (numpy reference).

    Args:
        geom: (ncon, 2) the geoms of each contact.
        dist: (ncon,) their distances [m] (negative: penetration).
        owner: (ngeom,) the robot index of each geom, -1 for obstacles.
        near: (robots,) updated in place: the smallest distance of a contact between the robot
            and anything that is not itself.

    Returns:
        The indices of the contacts that touch (distance <= 0) and involve a robot.
    """
    own = owner[geom]
    for r in range(len(near)):
        mine = own == r
        other = mine[:, 0] ^ mine[:, 1]
        if other.any():
            near[r] = min(near[r], float(dist[other].min()))
    return np.flatnonzero((dist <= 0) & ((own[:, 0] >= 0) | (own[:, 1] >= 0)))


def contact_scanner() -> Callable[[np.ndarray, np.ndarray, np.ndarray, np.ndarray], np.ndarray]:
    """The compiled kernel when the kernels are on, else the numpy reference."""
    if jit_enabled():
        from springskin.sim._kernels import scan_contacts as kernel

        return kernel
    return scan_contacts
