"""``springskin ros2-sim SCENARIO``: the simulator as a ROS 2 robot.

The MuJoCo world of a scenario runs as :class:`springskin.sim.runner.Simulation` runs it
(the same physics, servos, contacts, clearance and recording), with one change: the robot's
controller is :class:`RemoteController`, which publishes what a real robot's drivers publish
and returns the command the ROS 2 node sends back. Every control period ``1 / rate_hz`` of
simulated time:

1. ``sensor_msgs/JointState`` on ``joint_states`` (every joint of the model, the base as its
   virtual joints ``base_x``, ``base_y``, ``base_yaw``), the base's pose and body-frame
   velocity as ``nav_msgs/Odometry`` on ``odom`` (``/odom``), each sensor as its model and its
   input (``[inputs]`` of the node's configuration) have it, then ``rosgraph_msgs/Clock`` on
   ``/clock``, stamped with the simulated time. A ``range`` input gets a ``sensor_msgs/Range``
   every period (``+inf`` nothing seen, ``NaN`` a failed reading); with a time-of-flight model
   a ``zones-image`` input gets a ``16UC1`` image of the frame's zones in millimetres (0: a
   failed zone, 65535: nothing seen) and a ``pointcloud`` input a ``PointCloud2`` (x, y, z,
   intensity; one point per zone along its axis, failed zones NaN, zones that see nothing
   dropped), each once per frame, when the model delivers it (at the sensor's own rate), and
   stamped with the frame's sample time, not its publication;
2. it waits for the node's answer to that tick: the ``std_msgs/Float64MultiArray`` on
   ``commands`` (the non-base joints when the base is driven by ``geometry_msgs/Twist`` on
   ``cmd_vel``, or every joint), and the node's diagnostics stamped with this tick's time;
3. the world advances one control period with that command held (physics at the scenario's
   ``physics_dt``).

So the simulation runs in lockstep with the node, as fast as the two processes allow (faster
than real time), the node on simulated time (``use_sim_time``). Tick 0 is answered by a zero
command: a node timer on simulated time first fires one period after the clock starts.
"""

from __future__ import annotations

import json
import math
import time
from typing import Any

import numpy as np

from springskin.control import Command, Diagnostics
from springskin.errors import SpringskinError
from springskin.ros2 import Ros2Error, Ros2Unavailable, import_rclpy
from springskin.ros2.config import BASE_JOINTS, Inputs, Topics
from springskin.sim.runner import Recording, RobotRun, Simulation
from springskin.sim.scenario import Scenario

__all__ = ["RemoteController", "SimBridge", "default_inputs", "zone_image", "zone_cloud"]

#: The millimetres of a zone image's "nothing seen" (0 is a failed zone).
NO_TARGET_MM = 65535


def default_inputs(kind: str) -> Inputs:
    """The inputs a sensor model publishes as: zone images for a time-of-flight model."""
    if kind == "ideal":
        return Inputs()
    return Inputs(kind="zones-image", model=kind)


def zone_image(zones: np.ndarray, rows: int, cols: int, stamp: Any, frame_id: str) -> Image:
    """A frame's zone distances [m] as a driver's ``16UC1`` image in millimetres.

    NaN (a failed zone) becomes 0, ``inf`` (nothing seen) :data:`NO_TARGET_MM`.
    """
    z = np.asarray(zones, float)
    seen = np.isfinite(z)
    mm = np.zeros(z.shape)
    mm[seen] = np.clip(np.rint(z[seen] * 1e3), 1, 65534)
    mm = np.where(z == np.inf, NO_TARGET_MM, mm).astype("<u2")
    img = Image()
    img.header.stamp = stamp
    img.header.frame_id = frame_id
    img.height, img.width = rows, cols
    img.encoding = "16UC1"
    img.is_bigendian = 0
    img.step = 2 * cols
    img.data = mm.tobytes()
    return img


def zone_cloud(zones: np.ndarray, axes: np.ndarray, stamp: Any, frame_id: str) -> PointCloud2:
    """A frame's zones as a driver's ``PointCloud2``: x, y, z, intensity (float32).

    Each zone that sees something is its distance along its axis (intensity 1), a failed zone
    is a NaN point (intensity 0), a zone that sees nothing is dropped.
    """
    z = np.asarray(zones, float)
    keep = z != np.inf
    pts = np.zeros((int(keep.sum()), 4), "<f4")
    pts[:, :3] = z[keep, None] * axes[keep]
    pts[:, 3] = np.where(np.isnan(z[keep]), 0.0, 1.0)
    pc = PointCloud2()
    pc.header.stamp = stamp
    pc.header.frame_id = frame_id
    pc.height, pc.width = 1, pts.shape[0]
    pc.fields = [
        PointField(name=c, offset=4 * i, datatype=PointField.FLOAT32, count=1)
        for i, c in enumerate(("x", "y", "z", "intensity"))
    ]
    pc.is_bigendian = False
    pc.point_step = 16
    pc.row_step = 16 * pts.shape[0]
    pc.is_dense = not np.isnan(z).any()
    pc.data = pts.tobytes()
    return pc


rclpy = import_rclpy()
try:
    from builtin_interfaces.msg import Time
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import Twist
    from nav_msgs.msg import Odometry
    from rclpy.node import Node
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import Image, JointState, PointCloud2, PointField, Range
    from std_msgs.msg import Float64MultiArray
except ImportError as _err:  # a message package of the extra is missing
    raise Ros2Unavailable(str(_err)) from None


def _time(t: float) -> Time:
    ns = int(round(t * 1e9))
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


class SimBridge(Node):
    """The simulator's ROS 2 side: publishers, subscriptions, the lockstep exchange.

    Args:
        scn: the scenario (one robot).
        rate_hz: the control rate [Hz]; ``1 / rate_hz`` must be a whole number of ``t_s``.
        topics: the topic names (the node's configuration has the same).
        inputs: how each sensor is published (the node's configuration has the same);
            default: :func:`default_inputs` of the scenario's sensor model.
        duration: override the scenario's duration [s].
        kinematic: integrate the commands exactly (no dynamics).
        timeout_s: longest wall-clock wait for the node's answer to one tick [s].
        startup_s: longest wall-clock wait for the node to appear [s].
    """

    def __init__(
        self,
        scn: Scenario,
        *,
        rate_hz: float = 100.0,
        topics: Topics | None = None,
        inputs: Inputs | None = None,
        duration: float | None = None,
        kinematic: bool = False,
        timeout_s: float = 10.0,
        startup_s: float = 120.0,
    ) -> None:
        if len(scn.robot) != 1:
            raise Ros2Error(
                f"{scn.source}: ros2-sim drives one robot, the scenario has {len(scn.robot)}"
            )
        every = 1.0 / (rate_hz * scn.t_s)
        if rate_hz <= 0 or abs(every - round(every)) > 1e-6 or round(every) < 1:
            raise SpringskinError(
                f"--rate {rate_hz:g} Hz: the control period must be a whole number of the "
                f"scenario's t_s = {scn.t_s:g} s"
            )
        super().__init__("springskin_sim")
        self.scn = scn
        self.topics = topics or Topics()
        self.every = int(round(every))
        self.timeout_s = timeout_s
        self.startup_s = startup_s
        # the node is the controller and runs the skin's memory itself (from the zone images
        # this side publishes): the simulator's stand-in for it runs none
        self.sim = Simulation(scn, duration=duration, kinematic=kinematic, memory=False)
        self.robot_run = self.sim.runs[0]
        names = self.robot_run.kin.info.joint_names
        self.joint_names = list(names)
        self.base_idx = (
            [names.index(j) for j in BASE_JOINTS] if set(BASE_JOINTS) <= set(names) else []
        )
        self.arm_idx = [i for i in range(len(names)) if i not in self.base_idx]
        skin = self.robot_run.skin
        t = self.topics
        self.inputs = inputs or default_inputs(scn.sensor_model.kind)
        self.kinds = [self.inputs.of(s).kind for s in skin.names]
        sens = self.robot_run.sensors
        self.zone_src = sens if hasattr(sens, "held_zones") else None
        if self.zone_src is None and any(k != "range" for k in self.kinds):
            raise Ros2Error(
                f"{scn.source}: zone images and point clouds need one time-of-flight sensor "
                f"model for the whole skin (sensor_model.kind is {scn.sensor_model.kind!r})"
            )
        self.sent = np.full(len(skin), -1, np.int64)  # the last frame published per sensor
        self.pub_js = self.create_publisher(JointState, t.joint_states, 10)
        types = {"range": Range, "zones-image": Image, "pointcloud": PointCloud2}
        self.pub_range = [
            self.create_publisher(types[k], self.inputs.of(s).topic_of(s, t), 10)
            for s, k in zip(skin.names, self.kinds, strict=True)
        ]
        self.pub_clock = self.create_publisher(Clock, "/clock", 10)
        self.pub_odom = (
            self.create_publisher(Odometry, t.odom or "/odom", 10) if self.base_idx else None
        )
        self.n_cmd = self.n_twist = self.n_diag = 0
        self.cmd: list[float] | None = None
        self.twist: Twist | None = None
        self.diag_t = -math.inf
        self.diag_values: dict[str, Any] = {}
        self.create_subscription(Float64MultiArray, t.commands, self._on_cmd, 10)
        self.create_subscription(Twist, t.cmd_vel, self._on_twist, 10)
        self.create_subscription(DiagnosticArray, t.diagnostics, self._on_diag, 10)
        self.fov = float(np.deg2rad(min(scn.sensor_model.fov_deg, 360.0)))
        self.remote = RemoteController(self, self.robot_run)
        self.robot_run.controller = self.remote
        self.exchanges = 0
        self.late = 0
        self.frames = 0  # zone images or point clouds published
        self.zero_answers = 0  # ticks the node answered with a zero command
        self.memory_points_max: int | None = None  # the most the node's memory held (None: none)
        self.step_us: list[float] = []  # the node's tick [µs], from its diagnostics
        self.wait_s = 0.0
        # one executor for the whole run (rclpy.spin_once(node) would make one per call)
        from springskin.ros2.node import make_executor

        self._exec = make_executor()
        self._exec.add_node(self)

    # -- callbacks ---------------------------------------------------------------------------
    def _on_cmd(self, msg: Float64MultiArray) -> None:
        self.cmd = list(msg.data)
        self.n_cmd += 1

    def _on_twist(self, msg: Twist) -> None:
        self.twist = msg
        self.n_twist += 1

    def _on_diag(self, msg: DiagnosticArray) -> None:
        self.n_diag += 1
        self.diag_t = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
        values = {}
        for st in msg.status[:1]:  # the node's own status; one per sensor may follow
            for kv in st.values:
                try:
                    values[kv.key] = json.loads(kv.value)
                except ValueError:
                    values[kv.key] = kv.value
        self.diag_values = values

    # -- the exchange ------------------------------------------------------------------------
    def wait_for_node(self) -> None:
        """Block until a node listens to every topic this side publishes and commands it."""
        t0 = time.monotonic()
        pubs = [self.pub_js, self.pub_clock, *self.pub_range]
        while time.monotonic() - t0 < self.startup_s:
            if all(p.get_subscription_count() > 0 for p in pubs) and (
                self.count_publishers(self.topics.commands) > 0
            ):
                return
            self._exec.spin_once(timeout_sec=0.05)
        raise Ros2Error(
            f"no springskin node listened on {self.topics.joint_states} and published "
            f"{self.topics.commands} within {self.startup_s:g} s (is `springskin ros2` running "
            "with the same ROS_DOMAIN_ID?)"
        )

    def publish_state(self, t: float, q: np.ndarray, qdot: np.ndarray, inp: Any) -> None:
        """JointState, one Range per sensor, then the clock, all at time ``t``."""
        stamp = _time(t)
        js = JointState()
        js.header.stamp = stamp
        js.name = self.joint_names
        js.position = [float(v) for v in q]
        js.velocity = [float(v) for v in qdot]
        self.pub_js.publish(js)
        if self.pub_odom is not None:
            ix, iy, iyaw = self.base_idx
            od = Odometry()
            od.header.stamp = stamp
            od.header.frame_id = "odom"
            od.child_frame_id = "base_link"
            od.pose.pose.position.x, od.pose.pose.position.y = float(q[ix]), float(q[iy])
            yaw = float(q[iyaw])
            od.pose.pose.orientation.z, od.pose.pose.orientation.w = (
                math.sin(yaw / 2),
                math.cos(yaw / 2),
            )
            c, s = math.cos(yaw), math.sin(yaw)
            od.twist.twist.linear.x = c * float(qdot[ix]) + s * float(qdot[iy])
            od.twist.twist.linear.y = -s * float(qdot[ix]) + c * float(qdot[iy])
            od.twist.twist.angular.z = float(qdot[iyaw])
            self.pub_odom.publish(od)
        skin = self.robot_run.skin
        zs = self.zone_src
        for k, pub in enumerate(self.pub_range):
            if self.kinds[k] != "range":
                f = int(zs.held_frame[k])
                if f <= self.sent[k]:
                    continue  # no new frame delivered since the last period
                self.sent[k] = f
                at, fid = _time(float(zs.held[k, 0])), f"skin/{skin.names[k]}"
                zones = zs.held_zones[k]
                if self.kinds[k] == "zones-image":
                    rows, cols = zs.spec.zones
                    pub.publish(zone_image(zones, rows, cols, at, fid))
                else:
                    pub.publish(zone_cloud(zones, zs.axes, at, fid))
                self.frames += 1
                continue
            r = Range()
            r.header.stamp = stamp
            r.header.frame_id = f"skin/{skin.names[k]}"
            r.radiation_type = Range.INFRARED
            r.field_of_view = self.fov
            r.min_range = 0.0
            r.max_range = float(skin.range[k])
            d = float(inp.distance[k])
            r.range = math.nan if (not inp.valid[k] or math.isnan(d)) else d
            pub.publish(r)
        self.pub_clock.publish(Clock(clock=stamp))

    def answer(self, t: float, q: np.ndarray) -> np.ndarray:
        """Wait for the node's command for the tick at ``t``; the joint velocities (n,)."""
        t0 = time.monotonic()
        twist = bool(self.base_idx)
        while True:
            done = (
                self.diag_t >= t - 1e-9
                and self.n_cmd >= self.n_diag
                and (not twist or self.n_twist >= self.n_diag or len(self.cmd or []) == len(q))
            )
            if done:
                break
            if time.monotonic() - t0 > self.timeout_s:
                raise Ros2Error(
                    f"no command from the node for t = {t:.3f} s within {self.timeout_s:g} s "
                    f"(is it on simulated time? `springskin ros2 CONFIG --use-sim-time`)"
                )
            self._exec.spin_once(timeout_sec=0.01)
        self.wait_s += time.monotonic() - t0
        self.exchanges += 1
        if self.diag_values.get("zero_command"):
            self.zero_answers += 1
        if "memory_points" in self.diag_values:
            n = int(self.diag_values["memory_points"])
            self.memory_points_max = max(self.memory_points_max or 0, n)
        if "step_us" in self.diag_values:
            self.step_us.append(float(self.diag_values["step_us"]))
        if float(self.diag_values.get("joint_state_age_s") or 0.0) > 1e-9:
            self.late += 1  # the node's timer fired before this tick's data arrived
        n = len(q)
        qdot = np.zeros(n)
        cmd = np.asarray(self.cmd or [], float)
        if len(cmd) == n:
            return cmd
        if len(cmd) != len(self.arm_idx):
            raise Ros2Error(
                f"{self.topics.commands}: expected {len(self.arm_idx)} joint velocities "
                f"({', '.join(self.joint_names[i] for i in self.arm_idx)}) or {n}, got {len(cmd)}"
            )
        qdot[self.arm_idx] = cmd
        if twist and self.twist is not None:
            ix, iy, iyaw = self.base_idx
            c, s = math.cos(q[iyaw]), math.sin(q[iyaw])
            vx, vy = self.twist.linear.x, self.twist.linear.y
            qdot[ix], qdot[iy], qdot[iyaw] = c * vx - s * vy, s * vx + c * vy, self.twist.angular.z
        return qdot

    def run(self, progress: Any = None) -> Recording:
        """Wait for the node, then run the scenario to its end in lockstep with it."""
        self.wait_for_node()
        return self.sim.run(progress)


class RemoteController:
    """Stands in for the robot's controller inside :class:`Simulation`: the ROS 2 round trip.

    Every ``every`` ticks it publishes the robot's state and readings and returns the node's
    command; in between it holds the last one (as a real robot's drive holds a command for a
    control period).
    """

    def __init__(self, bridge: SimBridge, run: RobotRun) -> None:
        self.bridge = bridge
        self.run = run
        n, N = run.kin.n, len(run.skin)
        self.n, self.N = n, N
        self.held = self._command(np.zeros(n), np.full(N, np.inf), np.ones(N, bool))

    def reset(self) -> None:
        """Start afresh (the simulator resets its controller after the dry tick)."""
        self.bridge.sent[:] = -1
        self.held = self._command(np.zeros(self.n), np.full(self.N, np.inf), np.ones(self.N, bool))

    def _command(self, qdot: np.ndarray, dist: np.ndarray, valid: np.ndarray) -> Command:
        v = self.bridge.diag_values
        skin = self.run.skin
        names = skin.names
        active = np.array([s in (v.get("active") or []) for s in names], bool)
        d = np.where(np.isfinite(dist), dist, np.inf)
        r = np.asarray(skin.rest_length)
        energy = np.where(d < r, 0.5 * (d - r) ** 2, 0.0)
        closest = v.get("closest_m")
        diag = Diagnostics(
            sigma=float(v.get("sigma_m2", 0.0)),
            energy=energy,
            J_o=np.zeros(self.n),
            lam=float(v.get("lambda", 0.0)),
            d_min=float(closest) if closest is not None else math.inf,
            active=active,
            failed=~np.asarray(valid, bool),
            qdot_o=qdot,
            qdot_g=qdot,
            limited=v.get("limited"),
            task_error=np.zeros(3),
        )
        return Command(qdot=qdot, diagnostics=diag)

    def step(self, inp: Any) -> Command:
        """The command for this tick (a round trip to the node every ``every`` ticks)."""
        b = self.bridge
        k = int(round(inp.t / b.scn.t_s))
        if k % b.every:
            return self.held
        d = b.sim.world.data
        qdot_meas = d.qvel[self.run.world.dof_adr]
        b.publish_state(inp.t, inp.q, qdot_meas, inp)
        if k == 0:
            qdot = np.zeros(self.n)
        else:
            qdot = b.answer(inp.t, inp.q)
        self.held = self._command(qdot, inp.distance, inp.valid)
        return self.held
