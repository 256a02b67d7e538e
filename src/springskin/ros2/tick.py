"""The controller tick of the ROS 2 node: a thin wrapper around :class:`springskin.SkinController`.

:class:`ControllerTick` builds the robot's :class:`~springskin.SkinController` from the node's
configuration exactly as the simulator does (:func:`springskin.sim.assembly.make_run`: the same
skin, limits, controller and parameters), adds the sensor switches of the scenario format, and
runs ``prepare(q)`` then ``step(...)``: the node holds no copy of the tick.

The direction :math:`v_k` of each reading is given in the sensor's own frame (z along the
skin's normal moved by the kinematics, x and y as
:func:`springskin.sensing.system.sensor_frame` builds them): the axis of the zone that gave
the reading, or the sensor's axis ``(0, 0, 1)`` for a ``sensor_msgs/Range``. The tick turns it
into the world frame with the sensor's pose at ``q``, as the simulator's time-of-flight model
does. A simulated omnidirectional ideal sensor (``fov_deg = 360``) reports the direction of
the nearest point instead, which no driver's message carries.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import mujoco
import numpy as np

from springskin.control import Command, Controller, Limits
from springskin.controller import SkinController, Target
from springskin.errors import InvalidFile, InvalidName, SpringskinError
from springskin.robot.kinematics import FramePose
from springskin.robot.resolve import resolve_robot
from springskin.ros2.zones import world_directions
from springskin.sim.assembly import robot_skin
from springskin.sim.scenario import PathSpec, RobotSpec
from springskin.sim.trajectory import PolylineTrajectory

if TYPE_CHECKING:
    from springskin.ros2.memory import NodeMemory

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
    """The SkinController of one robot, built from the node's configuration.

    Args:
        spec: the robot (model, skin, controller, task, params, limits, sensor switches).
        dt: the control period [s].
        base_dir: folder that a skin file's (or robot file's) path is relative to.
        source: the configuration file (for messages).
    """

    def __init__(self, spec: RobotSpec, dt: float, *, base_dir: Path, source: str) -> None:
        self.spec = spec
        self.source = source
        rm = resolve_robot(spec.model, base_dir=base_dir)
        info = rm.info
        self.joint_names = info.joint_names
        self.skin = robot_skin(
            spec, info.link_names, base_dir=base_dir, source=source, model=rm.model
        )
        qdot_max = (
            np.asarray(spec.limits.qdot_max, float)
            if spec.limits.qdot_max is not None
            else rm.qdot_max
        )
        if qdot_max.shape != (info.n,):
            raise InvalidFile(source, "robot.limits.qdot_max", f"expected {info.n} values")
        self.limits = Limits(qdot_max=qdot_max, q_min=info.q_min, q_max=info.q_max)
        try:
            self.ctl = SkinController(
                rm,
                self.skin,
                spec.controller,
                params=spec.params,
                task=spec.task,
                frame=spec.frame,
                limits=self.limits,
                dt=dt,
                health=spec.health.params(),
            )
        except InvalidName as err:
            if err.kind == "controller":
                raise
            raise InvalidFile(source, "robot", str(err)) from None
        except SpringskinError as err:
            raise InvalidFile(source, "robot.params", str(err)) from None
        self.kin = self.ctl.kin
        self.frame = self.ctl.frame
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

    @property
    def controller(self) -> Controller:
        """The control law inside the SkinController (the registry's controller)."""
        return self.ctl.controller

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
        direction: np.ndarray | None = None,
        *,
        world_direction: np.ndarray | None = None,
        memory: NodeMemory | None = None,
        rounds: Sequence[Any] = (),
        age: np.ndarray | None = None,
    ) -> Command:
        """One tick: ``SkinController.prepare(q)`` then ``step`` with the zones' axes.

        Args:
            q: (n,) joint positions [m, rad].
            distance: (N,) readings [m]; ``inf`` nothing seen, ``NaN`` failed.
            valid: (N,) False where the reading failed.
            x_d: (3,) desired position [m].
            R_d: (3, 3) desired orientation.
            xdot_d: (6,) desired twist [m/s, rad/s].
            t: time [s].
            direction: (N, 3) unit directions of the readings in the sensors' frames (the
                zone's axis); None: the sensors' axes.
            world_direction: (N, 3) the directions in the world frame already (in place of
                ``direction``; the in-process reference passes the simulator's).
            memory: the node's memory (the one :meth:`use_memory` gave the controller).
            rounds: the zone frames queued since the last tick
                (:meth:`springskin.ros2.memory.NodeMemory.rounds`), the oldest first: all but
                the last update the memory at this tick's sensor poses, the last goes with the
                step.
            age: (N,) each reading's age [s] (the node's clock minus its stamp), for the
                health checks (``[robot.health]``); None: every reading new.
        """
        ctl = self.ctl
        sp = ctl.prepare(np.asarray(q, float))
        frames = None
        if memory is not None and rounds:
            for rnd in rounds[:-1]:
                memory.memory.update(t, sp.pos, sp.normal, memory.apply(rnd))
            frames = memory.apply(rounds[-1])
        enabled = None
        if self.switches:  # as the simulator: a sensor off near a point of the task
            fp = ctl.frame_pose
            enabled = self.skin.enabled.copy()
            for idx, radius, point in self.switches:
                if np.linalg.norm(fp.pos - point) < radius:
                    enabled[idx] = False
        target = Target(np.asarray(x_d, float), np.asarray(xdot_d, float), np.asarray(R_d, float))
        world = sp.normal if world_direction is None else world_direction
        if direction is not None and world_direction is None:
            # only a finite reading's direction counts: turn those into the world frame
            seen = np.isfinite(distance)
            if seen.any():
                world = sp.normal.copy()
                d = np.asarray(direction, float)[seen]
                world[seen] = world_directions(d, sp.normal[seen])
        return ctl.step(distance, world, valid, target, t, enabled=enabled, frames=frames, age=age)

    def use_memory(self, memory: NodeMemory, *, self_springs: bool) -> None:
        """Give the controller the node's memory (whole-body springs from its points).

        Args:
            memory: the node's memory.
            self_springs: also spring each geom from the robot's own distant geoms.

        Raises:
            InvalidFile: bad memory parameters (names ``robot.memory``).
        """
        try:
            self.ctl.use_memory(memory.memory, memory.springs, self_springs=self_springs)
        except SpringskinError as err:
            raise InvalidFile(self.source, "robot.memory", str(err)) from None

    def zero(self) -> np.ndarray:
        """The command when data are missing or stale."""
        return np.zeros(self.n)
