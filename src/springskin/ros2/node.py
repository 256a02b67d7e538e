"""``springskin ros2 CONFIG``: the controller as an rclpy node.

Subscribes (topic names from :class:`springskin.ros2.config.Topics`):

* ``sensor_msgs/JointState`` on ``joint_states``: the positions of the model's joints, matched
  by name; a mobile base's planar pose comes either as the virtual joints ``base_x``,
  ``base_y``, ``base_yaw`` in the same message, or, when ``odom`` names a topic, from
  ``nav_msgs/Odometry`` there (x, y and the yaw of its pose);
* per sensor, what its driver publishes (``[inputs]`` of the configuration,
  :class:`springskin.ros2.config.SensorInput`): a ``sensor_msgs/Range`` (REP 117), a
  ``16UC1`` zone image in millimetres or a ``PointCloud2``, decoded into a
  :class:`springskin.ros2.zones.ZoneFrame` (a ray per zone, kept in :attr:`SkinNode.frames`);
  the controller gets the nearest valid zone with that zone's axis as direction, as the
  simulator's time-of-flight model gives it;
* ``geometry_msgs/PoseStamped`` on ``target``: a goal that replaces the configured path from
  then on (position; the orientation too for a ``pose`` task).

Publishes, every ``1 / rate_hz`` (a timer on the node's clock; with ``use_sim_time`` it follows
``/clock``):

* ``std_msgs/Float64MultiArray`` on ``commands``: joint velocities [m/s, rad/s] in the model's
  joint order (without the base joints when ``base = "cmd_vel"``), what ros2_control's
  ``forward_command_controller`` (``velocity_controllers/JointGroupVelocityController``) takes;
* ``geometry_msgs/Twist`` on ``cmd_vel`` (``base = "cmd_vel"``): the base's velocity in its own
  frame (x forward, y left, yaw rate);
* ``diagnostic_msgs/DiagnosticArray`` on ``diagnostics``: σ [m²], λ, the closest reading [m],
  the active sensors, whether the safety envelope changed the command, the age of the
  joint state used [s], the tick's wall time [µs]; with ``[robot.health]`` the sensors the
  health checks refuse or hold back (``health``: name -> ``stuck``, ``failed``, ``blind``,
  ``ghost-held``), and in each sensor's status its state and counts
  (:meth:`springskin.SkinController.health`).

* ``sensor_msgs/JointState`` on ``heartbeat`` (``commands_stamped``): the same command with
  the joints' names, stamped with the tick's time, every tick: a robot-side watchdog
  (:mod:`springskin.ros2.watchdog`) zeroes the forward controller when it grows old, since a
  forward controller holds its last command forever.

Stamps are the truth: a reading's age is the node's clock minus its header stamp. A joint
state older than ``stale_after_s``, a sensor whose last reading is older than its timeout
(``inputs.timeout_s``), stamped further in the future than ``inputs.future_tolerance_s``, or
whose last valid reading is older than its timeout (a burst of failed zones), give a zero
command, a warning (at most once a second) and an ERROR diagnostic naming the sensor: never a
stale command. A single failed reading (every zone NaN or invalid) reaches the controller as a
failed reading, as the simulator's model hands it over. A message stamped before the one held
is dropped (out of order), unless the held one lies in the future (the clock jumped back). A
message that cannot be decoded is counted and named, never raised. When the clock jumps back,
the path keeps its progress (its start moves back with the clock). With ``[robot.health]``
the controller's health checks (:mod:`springskin.control.health`) see each reading with its
age: a stuck sensor's reading fails, and after ``blind_after_s`` its side is guarded. One
status per sensor (rate, age, state) joins the diagnostics every ``1 / sensor_diagnostics_hz``
and at once when a sensor is at fault.
"""

from __future__ import annotations

import json
import math
import threading
import time
from collections import deque
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from springskin.errors import InvalidFile, SpringskinError
from springskin.ros2 import Ros2Error, Ros2Unavailable, import_rclpy
from springskin.ros2.config import BASE_JOINTS, NodeConfig, SensorInput
from springskin.ros2.memory import NodeMemory, memory_wanted
from springskin.ros2.tick import ControllerTick, desired_path
from springskin.ros2.zones import (
    BadMessage,
    ZoneFrame,
    ZoneLayout,
    frame_from_cloud,
    frame_from_image,
    frame_from_range,
)
from springskin.sim.trajectory import PolylineTrajectory

__all__ = ["LoopThread", "SensorState", "SkinNode", "make_executor", "run_node"]

rclpy = import_rclpy()
try:
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
    from geometry_msgs.msg import PoseStamped, Twist
    from nav_msgs.msg import Odometry
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
    from rclpy.node import Node
    from rclpy.parameter import Parameter
    from rclpy.qos import qos_profile_sensor_data
    from sensor_msgs.msg import CameraInfo, Image, JointState, PointCloud2, Range
    from std_msgs.msg import Float64MultiArray
except ImportError as _err:  # a message package of the extra is missing
    raise Ros2Unavailable(str(_err)) from None


def _seconds(stamp: Any) -> float:
    return stamp.sec + stamp.nanosec * 1e-9


def _quat_to_R(w: float, x: float, y: float, z: float) -> np.ndarray:
    n = math.sqrt(w * w + x * x + y * y + z * z) or 1.0
    w, x, y, z = w / n, x / n, y / n, z / n
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


@dataclass
class SensorState:
    """What the node knows of one sensor's input.

    Attributes:
        name: the sensor.
        spec: its input (kind, topic, frame, layout, QoS, timeout).
        topic: its topic.
        timeout: readings older than this fail [s].
        layout: the zone grid of a zone image (None until a CameraInfo arrived, if from one).
        frame: the last frame accepted (None: none yet).
        last_ok: stamp of the last frame with a valid zone [s].
        stamps: the stamps of the last frames accepted (the measured rate).
        out_of_order: frames dropped for a stamp before the held one.
        bad: messages that could not be decoded.
        error: why the last bad message was refused ('' : none).
    """

    name: str
    spec: SensorInput
    topic: str
    timeout: float
    layout: ZoneLayout | None = None
    frame: ZoneFrame | None = None
    last_ok: float = -math.inf
    stamps: deque = field(default_factory=lambda: deque(maxlen=16))
    out_of_order: int = 0
    bad: int = 0
    error: str = ""

    def rate_hz(self) -> float | None:
        """Frames per second over the last stamps (None before two)."""
        if len(self.stamps) < 2 or self.stamps[-1] <= self.stamps[0]:
            return None
        return (len(self.stamps) - 1) / (self.stamps[-1] - self.stamps[0])

    def fault(self, now: float, tolerance: float) -> str | None:
        """Why this sensor's reading cannot be used at ``now`` (None: it can)."""
        if self.frame is None:
            return f"no reading yet ({self.error})" if self.error else "no reading yet"
        age = now - self.frame.stamp
        if age < -tolerance:
            return f"stamped {-age:.3f} s in the future"
        if age > self.timeout:
            why = f"last reading {age:.3f} s old"
            return f"{why} ({self.error})" if self.error else why
        if now - self.last_ok > self.timeout:
            return f"no valid zone for {now - self.last_ok:.3f} s"
        return None


class SkinNode(Node):
    """The node: subscriptions, the control timer, the publishers.

    Args:
        cfg: the validated configuration.
        use_sim_time: follow ``/clock`` (overrides the configuration's ``use_sim_time``).
        context: the rclpy context (the default one when None).
        timer: create the control timer (False: the caller runs :meth:`control`).

    Raises:
        InvalidFile: ``inputs.sensors`` names a sensor the skin has not.
        Ros2Error: the base cannot be commanded as configured.
    """

    def __init__(
        self,
        cfg: NodeConfig,
        *,
        use_sim_time: bool | None = None,
        context: Any = None,
        timer: bool = True,
    ) -> None:
        sim_time = cfg.use_sim_time if use_sim_time is None else use_sim_time
        super().__init__(
            cfg.name,
            context=context,
            parameter_overrides=[Parameter("use_sim_time", Parameter.Type.BOOL, sim_time)],
        )
        self.cfg = cfg
        self.tick = ControllerTick(cfg.robot, cfg.dt, base_dir=cfg.base_dir, source=cfg.source)
        names = self.tick.joint_names
        self.n = len(names)
        self.N = len(self.tick.skin)
        base = [names.index(j) for j in BASE_JOINTS if j in names]
        if cfg.base == "cmd_vel" and len(base) != 3:
            raise Ros2Error(
                f"{cfg.source}: base: 'cmd_vel' needs the joints {', '.join(BASE_JOINTS)} "
                f"in the model; it has {', '.join(names)} (use base = 'joints')"
            )
        self.base_idx = base if cfg.base == "cmd_vel" else []
        self.cmd_idx = [i for i in range(self.n) if i not in self.base_idx]
        self.cmd_joint_names = [names[i] for i in self.cmd_idx]
        # latest data and their stamps [s]
        self.q = np.zeros(self.n)
        self.q_stamp = -math.inf
        self.dist = np.full(self.N, np.inf)
        self.dirs = np.zeros((self.N, 3))  # in the sensors' frames
        self.dirs[:, 2] = 1.0
        self.valid = np.ones(self.N, bool)
        self.r_stamp = np.full(self.N, -math.inf)
        self.age = np.empty(self.N)  # each reading's age at the tick [s] (the health checks')
        self.skin_range = np.asarray(self.tick.skin.range, float)
        # the base's pose from odometry (topics.odom), or from joint states like the others
        self.odom_idx = [names.index(j) for j in BASE_JOINTS] if cfg.topics.odom else []
        if cfg.topics.odom and len(base) != 3:
            raise Ros2Error(
                f"{cfg.source}: topics.odom needs the joints {', '.join(BASE_JOINTS)} in the "
                f"model; it has {', '.join(names)}"
            )
        self.from_js = [i for i in range(self.n) if i not in self.odom_idx]
        self.js_stamp = -math.inf
        self.odom_stamp = -math.inf if self.odom_idx else math.inf
        self._names_seen: tuple[str, ...] | None = None
        self._src: list[int] = []
        self.path: PolylineTrajectory | None = None
        self.t0 = 0.0
        self.R_d = np.eye(3)
        self.target: tuple[np.ndarray, np.ndarray | None] | None = None
        self.ticks = 0
        self.zero_ticks = 0
        self._last_warn = -math.inf
        self._last_sensor_diag = self._last_diag = -math.inf
        self.first_state = -math.inf  # stamp of the first joint state [s]
        self.last_now = -math.inf  # the node's clock at the last tick [s]
        # callbacks and the tick may run on two threads (LoopThread): one lock for the data
        self.lock = threading.Lock()
        t = cfg.topics
        skin_names = list(self.tick.skin.names)
        unknown = sorted(set(cfg.inputs.sensors) - set(skin_names))
        if unknown:
            raise InvalidFile(
                cfg.source,
                f"inputs.sensors.{unknown[0]}",
                f"no such sensor in the skin; valid: {', '.join(skin_names)}",
            )
        self.sensors: list[SensorState] = []
        for k, s in enumerate(skin_names):
            spec = cfg.inputs.of(s)
            st = SensorState(s, spec, spec.topic_of(s, t), spec.timeout_or(cfg.stale_after_s))
            self.sensors.append(st)
            qos = qos_profile_sensor_data if spec.qos == "sensor_data" else 10
            if spec.kind == "range":
                msg_type, cb = Range, self._on_range
            elif spec.kind == "pointcloud":
                msg_type, cb = PointCloud2, self._on_cloud
            else:
                msg_type, cb = Image, self._on_image
                if spec.layout == "model":
                    st.layout = ZoneLayout.from_model(spec.model, spec.zones, spec.fov_deg)
                else:
                    self.create_subscription(
                        CameraInfo,
                        spec.camera_info_of(s, t),
                        lambda msg, k=k: self._on_camera_info(k, msg),
                        qos,
                    )
            self.create_subscription(msg_type, st.topic, lambda msg, k=k, cb=cb: cb(k, msg), qos)
        self.create_subscription(JointState, t.joint_states, self._on_joint_state, 10)
        self.create_subscription(PoseStamped, t.target, self._on_target, 10)
        if self.odom_idx:
            self.create_subscription(Odometry, t.odom, self._on_odom, 10)
        self.pub_cmd = self.create_publisher(Float64MultiArray, t.commands, 10)
        self.pub_twist = self.create_publisher(Twist, t.cmd_vel, 10) if self.base_idx else None
        self.pub_diag = self.create_publisher(DiagnosticArray, t.diagnostics, 10)
        self.pub_beat = (
            self.create_publisher(JointState, cfg.heartbeat, 10) if cfg.heartbeat else None
        )
        self.beat_names = self.cmd_joint_names + (
            [f"{j}_velocity" for j in BASE_JOINTS] if self.base_idx else []
        )
        beat = JointState()
        beat.name = self.beat_names
        self._msgs = (Float64MultiArray(), Twist(), beat)
        #: the skin's memory (:mod:`springskin.ros2.memory`), None when off
        self.memory: NodeMemory | None = None
        specs = [st.spec for st in self.sensors]
        if memory_wanted(cfg.robot.memory, specs):
            try:
                self.memory = NodeMemory(specs, self.skin_range, cfg.robot.memory)
            except SpringskinError as err:
                raise InvalidFile(cfg.source, "robot.memory", str(err)) from None
            own = cfg.robot.memory.self_springs
            self.tick.use_memory(self.memory, self_springs=True if own is None else own)
        self.timer = self.create_timer(cfg.dt, self._on_timer) if timer else None

    @property
    def frames(self) -> list[ZoneFrame | None]:
        """The last zone frame of every sensor (rays in the sensors' frames; None: none yet)."""
        return [s.frame for s in self.sensors]

    # -- inputs ------------------------------------------------------------------------------
    def _on_joint_state(self, msg: JointState) -> None:
        with self.lock:
            self._joint_state(msg)

    def _joint_state(self, msg: JointState) -> None:
        names = tuple(msg.name)
        if names != self._names_seen:
            want = [self.tick.joint_names[i] for i in self.from_js]
            missing = [j for j in want if j not in names]
            if missing:
                self._warn(f"joint_states lacks {', '.join(missing)}: commands stay zero")
                return
            self._src = [names.index(j) for j in want]
            self._names_seen = names
        if len(msg.position) < len(names):
            self._warn("joint_states without positions")
            return
        pos = msg.position
        q = [pos[i] for i in self._src]
        if not all(math.isfinite(v) for v in q):
            self._warn("joint_states with a non-finite position: ignored")
            return
        self.q[self.from_js] = q
        self.js_stamp = _seconds(msg.header.stamp)
        self.q_stamp = min(self.js_stamp, self.odom_stamp)
        if self.first_state == -math.inf:
            self.first_state = self.js_stamp

    def _on_odom(self, msg: Odometry) -> None:
        p, o = msg.pose.pose.position, msg.pose.pose.orientation
        yaw = math.atan2(2 * (o.w * o.z + o.x * o.y), 1 - 2 * (o.y * o.y + o.z * o.z))
        if not (math.isfinite(p.x) and math.isfinite(p.y) and math.isfinite(yaw)):
            with self.lock:
                self._warn("odometry with a non-finite pose: ignored")
            return
        with self.lock:
            self.q[self.odom_idx] = (p.x, p.y, yaw)
            self.odom_stamp = _seconds(msg.header.stamp)
            self.q_stamp = min(self.js_stamp, self.odom_stamp)

    def _on_range(self, k: int, msg: Range) -> None:
        self._accept(k, msg, frame_from_range)

    def _on_image(self, k: int, msg: Image) -> None:
        st = self.sensors[k]
        if st.layout is None:
            st.bad += 1
            st.error = "no CameraInfo yet"
            return
        self._accept(
            k,
            msg,
            lambda m: frame_from_image(
                m, st.layout, zero=st.spec.zero_mm, max_range=st.spec.max_range_or()
            ),
        )

    def _on_cloud(self, k: int, msg: PointCloud2) -> None:
        st = self.sensors[k]
        mr, nz = st.spec.max_range_or(), st.spec.n_zones()
        self._accept(k, msg, lambda m: frame_from_cloud(m, max_range=mr, n_zones=nz))

    def _on_camera_info(self, k: int, msg: CameraInfo) -> None:
        st = self.sensors[k]
        try:
            st.layout = ZoneLayout.from_camera_info(msg)
        except BadMessage as err:
            st.bad += 1
            st.error = str(err)

    def _accept(self, k: int, msg: Any, decode: Any) -> None:
        """Decode one sensor message and hold it as the sensor's reading; never raises."""
        st = self.sensors[k]
        want = st.spec.frame_of(st.name)
        try:
            if want and msg.header.frame_id != want:
                raise BadMessage(f"frame_id {msg.header.frame_id!r}, expected {want!r}")
            frame = decode(msg)
        except (BadMessage, ValueError, TypeError, AttributeError) as err:
            st.bad += 1
            st.error = str(err)
            return
        with self.lock:
            self._hold(k, st, frame)

    def _hold(self, k: int, st: SensorState, frame: ZoneFrame) -> None:
        old = st.frame
        if old is not None and frame.stamp < old.stamp:
            # the clock as the last tick read it: a held frame ahead of it, the clock jumped back
            if old.stamp - self.last_now <= self.cfg.inputs.future_tolerance_s:
                st.out_of_order += 1  # keep the newer frame
                return
            st.stamps.clear()  # the held frame lies in the future: the clock jumped back
        st.frame = frame
        st.error = ""
        d, v, ok = frame.reading()
        if d > self.skin_range[k]:  # beyond the skin's range: nothing seen, as simulated
            d = math.inf
        self.dist[k], self.valid[k], self.r_stamp[k] = d, ok, frame.stamp
        self.dirs[k] = v if ok and math.isfinite(d) else (0.0, 0.0, 1.0)
        if ok:
            st.last_ok = frame.stamp
        st.stamps.append(frame.stamp)
        if self.memory is not None:
            self.memory.push(k, frame)

    def _on_target(self, msg: PoseStamped) -> None:
        p, o = msg.pose.position, msg.pose.orientation
        x, R = np.array([p.x, p.y, p.z]), _quat_to_R(o.w, o.x, o.y, o.z)
        if not (np.isfinite(x).all() and np.isfinite(R).all()):
            with self.lock:
                self._warn("target pose not finite: ignored")
            return
        self.target = (x, R)

    def _now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _warn(self, text: str) -> None:
        now = self._now()
        if now - self._last_warn >= 1.0 or now < self._last_warn:
            self.get_logger().warning(text)
            self._last_warn = now

    # -- the loop ----------------------------------------------------------------------------
    def _desired(self, t: float, fp_z: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        if self.target is not None:
            x, R = self.target
            x = x.copy()
            if self.cfg.robot.task == "planar":
                x[2] = fp_z
            return x, (R if self.cfg.robot.task == "pose" else self.R_d), np.zeros(6)
        if self.path is None:
            self._start_path()
        x_d, xdot_d = self.path.pose_and_twist(t - self.t0)
        return x_d, self.R_d, xdot_d

    def _start_path(self) -> None:
        fp = self.tick.frame_pose(self.q)
        self.path, self.R_d = desired_path(self.cfg.robot.path, fp)
        self.t0 = self.q_stamp
        self.z0 = float(fp.pos[2])

    def sensor_faults(self, now: float) -> dict[str, str]:
        """The sensors whose readings cannot be used at ``now``, and why."""
        tol = self.cfg.inputs.future_tolerance_s
        grace = self.first_state + self.cfg.inputs.startup_grace_s
        out = {}
        for k, st in enumerate(self.sensors):
            if st.frame is None and now <= grace:
                self.valid[k], self.dist[k] = False, math.nan  # not yet: a failed reading
                continue
            why = st.fault(now, tol)
            if why is not None:
                out[st.name] = why
        return out

    def fresh(self, now: float) -> str | None:
        """Why the data cannot be used now (None when they can)."""
        stale = self.cfg.stale_after_s
        if self.q_stamp == -math.inf:
            return "no joint state yet" if self.js_stamp == -math.inf else "no odometry yet"
        if now - self.q_stamp > stale:
            return f"joint state is {now - self.q_stamp:.3f} s old"
        if self.q_stamp - now > self.cfg.inputs.future_tolerance_s:
            return f"joint state stamped {self.q_stamp - now:.3f} s in the future"
        faults = self.sensor_faults(now)
        if faults:
            return "readings missing, stale or from the future: " + "; ".join(
                f"{k} ({v})" for k, v in faults.items()
            )
        return None

    def _on_timer(self) -> None:
        self.control(self.get_clock().now())

    def control(self, now_t: Any) -> np.ndarray:
        """One tick at the node's time ``now_t`` (an rclpy Time): command, diagnostics.

        Returns:
            The joint velocities commanded (zero when the data cannot be used).
        """
        with self.lock:
            return self._control(now_t)

    def _control(self, now_t: Any) -> np.ndarray:
        now = now_t.nanoseconds * 1e-9
        if self.last_now - now > self.cfg.inputs.future_tolerance_s and self.path is not None:
            self.t0 -= self.last_now - now  # the clock jumped back: the path keeps its progress
        self.last_now = now
        why = self.fresh(now)
        values: dict[str, Any]
        if why is not None:
            qdot = self.tick.zero()
            self.zero_ticks += 1
            self._warn(f"zero command: {why}")
            level, message = DiagnosticStatus.ERROR, f"zero command: {why}"
            values = {"zero_command": True}
        else:
            if self.path is None:
                self._start_path()
            x_d, R_d, xdot_d = self._desired(now, self.z0)
            c0 = time.perf_counter_ns()
            mem = self.memory
            np.subtract(now, self.r_stamp, out=self.age)  # no reading yet: inf
            cmd = self.tick.step(
                self.q,
                self.dist,
                self.valid,
                x_d,
                R_d,
                xdot_d,
                now - self.t0,
                self.dirs,
                memory=mem,
                rounds=mem.rounds(self.t0) if mem is not None else (),
                age=self.age,
            )
            step_us = (time.perf_counter_ns() - c0) / 1e3
            qdot = cmd.qdot
            if not np.isfinite(qdot).all():  # never sent: what no input should reach
                qdot = self.tick.zero()
                self.zero_ticks += 1
                self._warn("zero command: the controller's command was not finite")
            g = cmd.diagnostics
            names = self.tick.skin.names
            active = [s for s, a in zip(names, g.active, strict=True) if a]
            failed = [s for s, f in zip(names, g.failed, strict=True) if f]
            level = DiagnosticStatus.WARN if active or failed else DiagnosticStatus.OK
            message = "avoiding" if active else "following the path"
            if failed:
                message += f"; failed readings: {', '.join(failed)}"
            checks = self.tick.ctl.health_checks
            if checks is not None:  # the sensors the health checks refused or hold back
                states = checks.state()
                unwell = {s: x for s, x in zip(names, states, strict=True) if x != "ok"}
                if unwell:
                    message += "; health: " + ", ".join(f"{s} {x}" for s, x in unwell.items())
            values = {
                "sigma_m2": float(g.sigma),
                "lambda": float(g.lam),
                "closest_m": float(g.d_min) if math.isfinite(g.d_min) else None,
                "active": active,
                "failed": failed,
                "limited": g.limited,
                "joint_state_age_s": now - self.q_stamp,
                "step_us": step_us,
            }
            if mem is not None:
                values["memory_points"] = mem.memory.count
            if checks is not None:
                values["health"] = unwell
        self.ticks += 1
        self._publish(now_t, qdot, level, message, values)
        return qdot

    def sensor_statuses(self, now: float) -> list[Any]:
        """One ``DiagnosticStatus`` per sensor: its kind, topic, measured rate, age, faults."""
        tol = self.cfg.inputs.future_tolerance_s
        health = self.tick.ctl.health()  # None without [robot.health]
        out = []
        for k, st in enumerate(self.sensors):
            why = st.fault(now, tol)
            h = health[k] if health is not None else None
            d = DiagnosticStatus()
            d.name = f"springskin: {self.cfg.name}/{st.name}"
            d.hardware_id = st.topic
            rate = st.rate_hz()
            frame = st.frame
            failed_zones = int((~frame.valid).sum()) if frame is not None else None
            if why is not None:
                d.level, d.message = DiagnosticStatus.ERROR, why
            elif frame is not None and not self.valid[k]:
                d.level, d.message = DiagnosticStatus.WARN, "failed reading (no valid zone)"
            elif h is not None and h.state != "ok":
                # the health checks refused the reading (stuck, stale, blind) or hold it back
                bad = h.state != "ghost-held"
                d.level = DiagnosticStatus.ERROR if bad else DiagnosticStatus.WARN
                d.message = f"health: {h.state}" + (" (reading failed)" if bad else "")
            elif st.error:
                d.level, d.message = DiagnosticStatus.WARN, st.error
            else:
                d.level, d.message = DiagnosticStatus.OK, "ok"
            values = {
                "kind": st.spec.kind,
                "rate_hz": rate,
                "age_s": (now - frame.stamp) if frame is not None else None,
                "timeout_s": st.timeout,
                "zones": frame.n_zones if frame is not None else None,
                "failed_zones": failed_zones,
                "out_of_order": st.out_of_order,
                "bad_messages": st.bad,
                "last_error": st.error,
            }
            if h is not None:
                values["health"] = h.state
                values["health_counts"] = {
                    "failed_ticks": h.failed_ticks,
                    "stuck_ticks": h.stuck_ticks,
                    "ghost_frames": h.ghost_frames,
                    "blind_ticks": h.blind_ticks,
                    "stale_ticks": h.stale_ticks,
                }
            d.values = [KeyValue(key=k, value=json.dumps(v)) for k, v in values.items()]
            out.append(d)
        return out

    def _publish(
        self, now_t: Any, qdot: np.ndarray, level: int, message: str, values: dict
    ) -> None:
        # one message of each kind, refilled (publish serialises it at once): building them
        # cost a fifth of a tick
        out, tw, beat = self._msgs
        data = qdot[self.cmd_idx].tolist()
        out.data = data
        self.pub_cmd.publish(out)
        if self.pub_twist is not None:
            ix, iy, iyaw = self.base_idx
            yaw = float(self.q[iyaw])
            c, s = math.cos(yaw), math.sin(yaw)
            vx, vy, w = float(qdot[ix]), float(qdot[iy]), float(qdot[iyaw])
            tw.linear.x = c * vx + s * vy
            tw.linear.y = -s * vx + c * vy
            tw.angular.z = w
            self.pub_twist.publish(tw)
            data += [tw.linear.x, tw.linear.y, w]
        stamp = now_t.to_msg()
        now = now_t.nanoseconds * 1e-9
        if self.pub_beat is not None:
            beat.header.stamp = stamp
            beat.velocity = data
            self.pub_beat.publish(beat)
        every = self.cfg.diagnostics_hz
        fault = level == DiagnosticStatus.ERROR or bool(values.get("failed"))
        if every is not None and not fault and 0 <= now - self._last_diag < 1.0 / every:
            return
        self._last_diag = now
        diag = DiagnosticArray()
        diag.header.stamp = stamp
        st = DiagnosticStatus()
        st.level = level
        st.name = f"springskin: {self.cfg.name}"
        st.message = message
        st.hardware_id = self.cfg.robot.name
        st.values = [KeyValue(key=k, value=json.dumps(v)) for k, v in values.items()]
        diag.status = [st]
        period = 1.0 / self.cfg.sensor_diagnostics_hz
        if fault or not (0 <= now - self._last_sensor_diag < period):
            diag.status.extend(self.sensor_statuses(now))
            self._last_sensor_diag = now
        self.pub_diag.publish(diag)


class LoopThread:
    """The node's loop on a thread of its own, at absolute deadlines of the wall clock.

    It sleeps to ``spin_s`` before each deadline ``t_0 + k / rate_hz``, spins on the clock
    for the rest, and runs :meth:`SkinNode.control`; the executor serves the subscriptions on
    the caller's thread. A tick that ends past the next deadline skips the deadlines already
    gone (counted in :attr:`missed`) instead of bunching ticks. An exception in a tick is
    logged and the tick publishes a zero command; the loop goes on.

    Args:
        node: the node (built with ``timer=False``).
        rate_hz: the loop's rate [Hz].
        spin_s: how long before a deadline the thread stops sleeping [s].
    """

    def __init__(self, node: SkinNode, rate_hz: float, spin_s: float = 0.0003) -> None:
        self.node = node
        self.period_ns = int(round(1e9 / rate_hz))
        self.spin_ns = int(spin_s * 1e9)
        self.missed = 0
        self.errors = 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="springskin-loop", daemon=True)

    def start(self) -> None:
        """Start the loop; the interpreter's thread switch interval drops to a tenth of a period.

        (By default Python hands the GIL between threads every 5 ms, longer than a period at
        500 Hz: the executor's thread would hold the loop up.)
        """
        import sys

        sys.setswitchinterval(min(sys.getswitchinterval(), self.period_ns * 1e-10))
        self._thread.start()

    def stop(self) -> None:
        """Stop the loop and wait for its thread."""
        self._stop.set()
        self._thread.join(1.0)

    def _run(self) -> None:
        clock = time.monotonic_ns
        node = self.node
        nxt = clock() + self.period_ns
        while not self._stop.is_set() and node.context.ok():
            wait = nxt - clock() - self.spin_ns
            if wait > 0:
                time.sleep(wait * 1e-9)
            while clock() < nxt:
                time.sleep(0)  # spin, but let the executor's thread take the GIL
            try:
                node.control(node.get_clock().now())
            except Exception as err:  # never let the loop die with the robot moving
                self.errors += 1
                node.get_logger().error(f"tick failed, zero command: {err!r}")
                with node.lock:
                    node._publish(
                        node.get_clock().now(), node.tick.zero(), 2, f"tick failed: {err}", {}
                    )
            nxt += self.period_ns
            late = clock() - nxt
            if late > 0:
                skip = late // self.period_ns + 1
                self.missed += int(skip)
                nxt += skip * self.period_ns


def make_executor() -> Any:
    """The events executor of rclpy (less overhead per message), else the single-threaded one."""
    try:
        from rclpy.experimental import EventsExecutor

        return EventsExecutor()
    except ImportError:  # pragma: no cover - older rclpy
        from rclpy.executors import SingleThreadedExecutor

        return SingleThreadedExecutor()


def run_node(cfg: NodeConfig, *, use_sim_time: bool | None = None) -> None:
    """Run the node until interrupted (Ctrl-C or SIGTERM)."""
    import signal

    sim_time = cfg.use_sim_time if use_sim_time is None else use_sim_time
    if cfg.loop != "timer" and sim_time:
        raise Ros2Error(f"{cfg.source}: loop = {cfg.loop!r} runs on the wall clock, not /clock")
    rclpy.init()
    node = SkinNode(cfg, use_sim_time=use_sim_time, timer=cfg.loop != "thread")
    loop = LoopThread(node, cfg.rate_hz) if cfg.loop == "thread" else None
    signal.signal(signal.SIGTERM, lambda *_: rclpy.try_shutdown())
    node.get_logger().info(
        f"springskin node {cfg.name}: {node.N} sensors, {cfg.rate_hz:g} Hz, commands "
        f"{', '.join(node.cmd_joint_names)} on {cfg.topics.commands}"
        + (f", base on {cfg.topics.cmd_vel}" if node.base_idx else "")
    )
    # the events executor misses timers on simulated time: there the node keeps the plain one
    executor = make_executor() if cfg.loop == "events" else SingleThreadedExecutor()
    executor.add_node(node)
    if loop is not None:
        loop.start()
    try:
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if loop is not None:
            loop.stop()
        node.destroy_node()
        rclpy.try_shutdown()
