r"""Kinematics of a robot whose model has joints the controller does not drive (mimic joints).

A mimic joint follows its leader, :math:`q_f = c_0 + c_1 q_l`; over all joints the model's
configuration is affine in the controlled joints' q:

.. math::

    q_{model} = c + E\,q, \qquad J_q = J_{model}\,E

(:attr:`springskin.robot.resolve.RobotModel.coupling`). :class:`CoupledKinematics` evaluates
:class:`~springskin.robot.kinematics.MujocoKinematics` at :math:`c + E q` and maps every
Jacobian by E, so a sensor on a follower finger moves with its leader's column. A robot without
mimic joints uses :class:`~springskin.robot.kinematics.MujocoKinematics` directly.
"""

from __future__ import annotations

import numpy as np

from springskin.errors import SpringskinError
from springskin.robot.kinematics import FramePose, MujocoKinematics, SensorPoints, SkinLike

__all__ = ["CoupledKinematics", "kinematics_for"]


class CoupledKinematics:
    """The kinematics of the controlled joints q of a model with mimic followers.

    Args:
        robot: a resolved robot with a :attr:`~springskin.robot.resolve.RobotModel.coupling`.
        jit: use the compiled kernels (None: :func:`springskin._jit.jit_enabled`).
    """

    def __init__(self, robot, *, jit: bool | None = None) -> None:  # noqa: ANN001
        self.full = MujocoKinematics(robot, jit=jit)
        E, c = robot.coupling
        self._E, self._c = np.asarray(E, float), np.asarray(c, float)
        self.info = robot.info
        self.model, self.data, self.jit = self.full.model, self.full.data, self.full.jit
        self.n = self._E.shape[1]

    def __repr__(self) -> str:
        return f"CoupledKinematics(robot={self.info.name!r}, n={self.n}, jit={self.jit})"

    def __getattr__(self, name: str):  # noqa: ANN204 - bind, frame_ref, site_id, ...
        return getattr(self.full, name)

    def _q(self, q: np.ndarray) -> np.ndarray:
        q = np.asarray(q, float)
        if q.shape != (self.n,):
            raise SpringskinError(
                f"q: expected {self.n} joint values (one per joint, in {self.info.joint_names} "
                f"order), got {q.shape}"
            )
        return self._c + self._E @ q

    def _map(self, sp: SensorPoints | None, fp: FramePose | None) -> None:
        if sp is not None:
            sp.jac = sp.jac @ self._E
        if fp is not None:
            fp.jac = fp.jac @ self._E

    def sensor_points(self, q: np.ndarray, skin: SkinLike) -> SensorPoints:
        """Sensor positions, normals and Jacobians (N, 3, n) at q."""
        sp = self.full.sensor_points(self._q(q), skin)
        self._map(sp, None)
        return sp

    def frame_pose(self, q: np.ndarray, frame: str) -> FramePose:
        """Pose and (6, n) Jacobian of a site or body at q."""
        fp = self.full.frame_pose(self._q(q), frame)
        self._map(None, fp)
        return fp

    def tick(self, q: np.ndarray, skin: SkinLike, frame: str) -> tuple[SensorPoints, FramePose]:
        """The sensor points and the controlled frame at q, Jacobians over the n joints."""
        sp, fp = self.full.tick(self._q(q), skin, frame)
        self._map(sp, fp)
        return sp, fp


def kinematics_for(robot, *, jit: bool | None = None):  # noqa: ANN001, ANN201
    """:class:`CoupledKinematics` for a robot with mimic followers, else MujocoKinematics."""
    if getattr(robot, "coupling", None) is not None:
        return CoupledKinematics(robot, jit=jit)
    return MujocoKinematics(robot, jit=jit)
