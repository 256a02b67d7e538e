"""The controller tick of the ROS 2 node, in one small adapter.

:class:`ControllerTick` does what the simulator's ``Simulation._control_tick``
(:mod:`springskin.sim.runner`) does, without the simulator: the robot's own kinematics give
the sensor points, their Jacobians and the controlled frame (``kinematics.tick``); the
readings, the desired pose and those fill one :class:`springskin.control.TickInput`; the
controller's ``step`` gives the :class:`springskin.control.Command`. It is the one place to
swap for ``springskin.SkinController`` once that object exists: the node calls only
:meth:`ControllerTick.step` and :meth:`ControllerTick.frame_pose`.

The direction :math:`v_k` of each reading is the sensor's axis (its frame's x axis, the
skin's normal moved by the kinematics): what a ``sensor_msgs/Range`` means. A simulated
omnidirectional sensor (``fov_deg = 360``) reports the direction of the nearest point instead;
that is the one difference between the node's tick and the simulator's.
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np

from springskin.control import Command, Limits, TickInput, make_controller
from springskin.errors import InvalidFile, InvalidName, SpringskinError
from springskin.robot.kinematics import FramePose, MujocoKinematics
from springskin.robot.model import DEFAULT_QDOT_MAX
from springskin.sim.runner import robot_skin
from springskin.sim.scenario import PathSpec, RobotSpec
from springskin.sim.trajectory import PolylineTrajectory

__all__ = ["ControllerTick", "desired_path"]


def desired_path(spec: PathSpec, fp: FramePose) -> tuple[PolylineTrajectory, np.ndarray]:
    """The configured path and desired orientation, as the simulator sets them up.

    A planar path runs at the controlled point's height ``fp``; without ``euler_deg`` the
    desired orientation is ``fp``'s.
    """
    pts = np.asarray(spec.points, float)
    if pts.shape[1] == 2:
        pts = np.column_stack([pts, np.full(len(pts), fp.pos[2])])
    path = PolylineTrajectory(
        pts,
        speed=spec.speed,
        durations=None if spec.durations is None else np.asarray(spec.durations),
        start_time=spec.start_time,
    )
    if spec.euler_deg is None:
        return path, fp.R.copy()
    quat = np.zeros(4)
    mujoco.mju_euler2Quat(quat, np.deg2rad(np.asarray(spec.euler_deg)), "xyz")
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, quat)
    return path, R.reshape(3, 3)


class ControllerTick:
    """Kinematics, tick input and controller step of one robot.

    Args:
        spec: the robot (model, skin, controller, task, params, limits, sensor switches).
        dt: the control period [s].
        base_dir: folder that a skin file's path is relative to.
        source: the configuration file (for messages).
    """

    def __init__(self, spec: RobotSpec, dt: float, *, base_dir: Path, source: str) -> None:
        from springskin.peers import register_peers

        register_peers()
        self.spec = spec
        self.kin = MujocoKinematics(spec.model)
        info = self.kin.info
        self.joint_names = info.joint_names
        self.skin = robot_skin(spec, info.link_names, base_dir=base_dir, source=source)
        self.frame = info.base_site if spec.task == "planar" else info.ee_site
        qdot_max = (
            np.asarray(spec.limits.qdot_max, float)
            if spec.limits.qdot_max is not None
            else np.asarray(DEFAULT_QDOT_MAX[spec.model], float)
        )
        if qdot_max.shape != (info.n,):
            raise InvalidFile(source, "robot.limits.qdot_max", f"expected {info.n} values")
        self.limits = Limits(qdot_max=qdot_max, q_min=info.q_min, q_max=info.q_max)
        try:
            self.controller = make_controller(
                spec.controller, n=info.n, limits=self.limits, dt=dt, task=spec.task, **spec.params
            )
        except InvalidName:
            raise
        except SpringskinError as err:
            raise InvalidFile(source, "robot.params", str(err)) from None
        self.n = info.n
        self.switches = []
        for j, sw in enumerate(spec.sensor_switch):
            if sw.sensor not in self.skin.names:
                raise InvalidFile(
                    source,
                    f"robot.sensor_switch[{j}].sensor",
                    f"unknown sensor {sw.sensor!r}; valid: {', '.join(self.skin.names)}",
                )
            self.switches.append(
                (self.skin.names.index(sw.sensor), sw.off_within, np.asarray(sw.of))
            )

    def frame_pose(self, q: np.ndarray) -> FramePose:
        """The controlled frame's pose at ``q``."""
        return self.kin.frame_pose(np.asarray(q, float), self.frame)

    def step(
        self,
        q: np.ndarray,
        distance: np.ndarray,
        valid: np.ndarray,
        x_d: np.ndarray,
        R_d: np.ndarray,
        xdot_d: np.ndarray,
        t: float,
    ) -> Command:
        """One tick: sensor kinematics, tick input, controller step.

        Args:
            q: (n,) joint positions [m, rad].
            distance: (N,) readings [m]; ``inf`` nothing seen, ``NaN`` failed.
            valid: (N,) False where the reading failed.
            x_d: (3,) desired position [m].
            R_d: (3, 3) desired orientation.
            xdot_d: (6,) desired twist [m/s, rad/s].
            t: time [s].
        """
        sp, fp = self.kin.tick(q, self.skin, self.frame)
        enabled = self.skin.enabled
        if self.switches:  # as the simulator: a sensor off near a point of the task
            enabled = enabled.copy()
            for idx, radius, point in self.switches:
                if np.linalg.norm(fp.pos - point) < radius:
                    enabled[idx] = False
        inp = TickInput(
            q,
            sp.pos,
            sp.jac,
            distance,
            sp.normal,
            valid,
            self.skin.rest_length,
            self.skin.threshold,
            enabled,
            fp.pos,
            fp.R,
            fp.jac,
            x_d,
            R_d,
            xdot_d,
            t,
        )
        return self.controller.step(inp)

    def zero(self) -> np.ndarray:
        """The command when data are missing or stale."""
        return np.zeros(self.n)
