r"""The youBot's Denavit-Hartenberg chain from the thesis, an independent kinematics.

This module is deliberately separate from MuJoCo: it rebuilds the chain from the thesis's table
alone so that tests can cross-check the MuJoCo model against it.

Standard DH convention: the transform from frame i-1 to frame i is

.. math::

    A_i = \mathrm{Rot}_z(\theta_i)\,\mathrm{Trans}_z(d_i)\,\mathrm{Trans}_x(a_i)\,
          \mathrm{Rot}_x(\alpha_i)

and joint i moves along or about :math:`z_{i-1}`. Frame 0 is fixed to the world by
:data:`YOUBOT_BASE_TRANSFORM`: origin 0.098 m above the floor, axes
:math:`(x_0, y_0, z_0) = (Z_w, -Y_w, X_w)`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["DHJoint", "DHChain", "YOUBOT_DH", "YOUBOT_BASE_TRANSFORM", "youbot_dh_chain"]


@dataclass(frozen=True)
class DHJoint:
    """One row of a DH table.

    Attributes:
        theta: joint angle offset [rad] (the full angle for a prismatic joint).
        d: offset along z [m] (the full offset for a revolute joint).
        alpha: twist [rad].
        a: length [m].
        prismatic: True when q adds to ``d``, False when it adds to ``theta``.
    """

    theta: float
    d: float
    alpha: float
    a: float
    prismatic: bool


#: The thesis's table (chapter 4): q1, q2 prismatic, q3..q8 revolute.
YOUBOT_DH: tuple[DHJoint, ...] = (
    DHJoint(0.0, 0.0, np.pi / 2, 0.0, prismatic=True),
    DHJoint(np.pi / 2, 0.0, np.pi / 2, 0.0, prismatic=True),
    DHJoint(0.0, 0.0, 0.0, 0.167, prismatic=False),
    DHJoint(0.0, 0.147, np.pi / 2, 0.033, prismatic=False),
    DHJoint(0.0, 0.0, 0.0, 0.155, prismatic=False),
    DHJoint(0.0, 0.0, 0.0, 0.135, prismatic=False),
    DHJoint(0.0, 0.0, np.pi / 2, 0.0, prismatic=False),
    DHJoint(0.0, 0.2175, 0.0, 0.0, prismatic=False),
)

#: World pose of DH frame 0 (4x4): 0.098 m above the floor, columns (Z_w, -Y_w, X_w).
YOUBOT_BASE_TRANSFORM = np.array(
    [
        [0.0, 0.0, 1.0, 0.0],
        [0.0, -1.0, 0.0, 0.0],
        [1.0, 0.0, 0.0, 0.098],
        [0.0, 0.0, 0.0, 1.0],
    ]
)


def _dh_matrix(theta: float, d: float, alpha: float, a: float) -> np.ndarray:
    ct, st = np.cos(theta), np.sin(theta)
    ca, sa = np.cos(alpha), np.sin(alpha)
    return np.array(
        [
            [ct, -st * ca, st * sa, a * ct],
            [st, ct * ca, -ct * sa, a * st],
            [0.0, sa, ca, d],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


class DHChain:
    """A serial chain given by DH rows and a fixed world transform of frame 0.

    Args:
        joints: the DH rows.
        base: 4x4 world pose of frame 0.
    """

    def __init__(self, joints: tuple[DHJoint, ...], base: np.ndarray) -> None:
        self.joints = joints
        self.base = np.array(base, dtype=float)
        self.base.setflags(write=False)
        self.n = len(joints)

    def __repr__(self) -> str:
        return f"DHChain(n={self.n})"

    def frames(self, q: np.ndarray) -> np.ndarray:
        """World poses of DH frames 0..n.

        Args:
            q: joint values (n,) [m, rad].

        Returns:
            (n+1, 4, 4) homogeneous transforms; entry i is frame i.
        """
        q = np.asarray(q, dtype=float)
        out = np.empty((self.n + 1, 4, 4))
        out[0] = self.base
        for i, j in enumerate(self.joints):
            theta = j.theta + (0.0 if j.prismatic else q[i])
            d = j.d + (q[i] if j.prismatic else 0.0)
            out[i + 1] = out[i] @ _dh_matrix(theta, d, j.alpha, j.a)
        return out

    def point_jacobian(self, q: np.ndarray, link: int, p_local: np.ndarray) -> np.ndarray:
        r"""Position and Jacobian of a point fixed in DH frame ``link``.

        Column j is :math:`z_{j-1}` for a prismatic joint and
        :math:`z_{j-1} \times (p - o_{j-1})` for a revolute one, for joints j <= link.

        Args:
            q: joint values (n,).
            link: the DH frame (0..n) the point is fixed in.
            p_local: the point in that frame (3,) [m].

        Returns:
            (p, J): world position (3,) and Jacobian (3, n).
        """
        T = self.frames(q)
        p = T[link, :3, :3] @ np.asarray(p_local, float) + T[link, :3, 3]
        J = np.zeros((3, self.n))
        for j in range(link):
            z, o = T[j, :3, 2], T[j, :3, 3]
            J[:, j] = z if self.joints[j].prismatic else np.cross(z, p - o)
        return p, J

    def geometric_jacobian(self, q: np.ndarray) -> np.ndarray:
        """Geometric Jacobian (6, n) of frame n's origin: rows [linear; angular]."""
        T = self.frames(q)
        p = T[-1, :3, 3]
        J = np.zeros((6, self.n))
        for j in range(self.n):
            z, o = T[j, :3, 2], T[j, :3, 3]
            if self.joints[j].prismatic:
                J[:3, j] = z
            else:
                J[:3, j] = np.cross(z, p - o)
                J[3:, j] = z
        return J


def youbot_dh_chain() -> DHChain:
    """The youBot's DH chain of the thesis, placed in the world."""
    return DHChain(YOUBOT_DH, YOUBOT_BASE_TRANSFORM)
