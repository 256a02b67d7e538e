"""``springskin ros2 CONFIG``: the controller as an rclpy node.

Subscribes (topic names from :class:`springskin.ros2.config.Topics`):

* ``sensor_msgs/JointState`` on ``joint_states``: the positions of the model's joints, matched
  by name; a mobile base's planar pose comes either as the virtual joints ``base_x``,
  ``base_y``, ``base_yaw`` in the same message, or, when ``odom`` names a topic, from
  ``nav_msgs/Odometry`` there (x, y and the yaw of its pose);
* one ``sensor_msgs/Range`` per sensor on ``range_prefix + <sensor name>``: ``range`` as REP 117
  has it (``+inf`` nothing within range, ``-inf`` something closer than the sensor can
  measure, read as ``min_range``, ``NaN`` a failed reading, a value beyond ``max_range``
  nothing seen); the direction of each reading is its sensor's axis
  (:mod:`springskin.ros2.tick`);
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
  joint state used [s], the tick's wall time [µs].

Missing or stale joint states or readings (older than ``stale_after_s`` by the node's clock)
give a zero command, a warning (at most once a second) and an ERROR diagnostic: never a stale
command.
"""

from __future__ import annotations

import json
import math
import time
from typing import Any

import numpy as np

from springskin.ros2 import Ros2Error, Ros2Unavailable, import_rclpy
from springskin.ros2.config import BASE_JOINTS, NodeConfig
from springskin.ros2.tick import ControllerTick, desired_path
from springskin.sim.trajectory import PolylineTrajectory

__all__ = ["SkinNode", "make_executor", "run_node"]

rclpy = import_rclpy()
try:
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
    from geometry_msgs.msg import PoseStamped, Twist
    from nav_msgs.msg import Odometry
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
    from rclpy.node import Node
    from rclpy.parameter import Parameter
    from sensor_msgs.msg import JointState, Range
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


class SkinNode(Node):
    """The node: subscriptions, the control timer, the publishers.

    Args:
        cfg: the validated configuration.
        use_sim_time: follow ``/clock`` (overrides the configuration's ``use_sim_time``).
        context: the rclpy context (the default one when None).
    """

    def __init__(
        self, cfg: NodeConfig, *, use_sim_time: bool | None = None, context: Any = None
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
        self.valid = np.ones(self.N, bool)
        self.r_stamp = np.full(self.N, -math.inf)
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
        t = cfg.topics
        self.create_subscription(JointState, t.joint_states, self._on_joint_state, 10)
        for k, s in enumerate(self.tick.skin.names):
            self.create_subscription(
                Range, t.range_topic(s), lambda msg, k=k: self._on_range(k, msg), 10
            )
        self.create_subscription(PoseStamped, t.target, self._on_target, 10)
        if self.odom_idx:
            self.create_subscription(Odometry, t.odom, self._on_odom, 10)
        self.pub_cmd = self.create_publisher(Float64MultiArray, t.commands, 10)
        self.pub_twist = self.create_publisher(Twist, t.cmd_vel, 10) if self.base_idx else None
        self.pub_diag = self.create_publisher(DiagnosticArray, t.diagnostics, 10)
        self.timer = self.create_timer(cfg.dt, self._on_timer)

    # -- inputs ------------------------------------------------------------------------------
    def _on_joint_state(self, msg: JointState) -> None:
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
        self.q[self.from_js] = [pos[i] for i in self._src]
        self.js_stamp = _seconds(msg.header.stamp)
        self.q_stamp = min(self.js_stamp, self.odom_stamp)

    def _on_odom(self, msg: Odometry) -> None:
        p, o = msg.pose.pose.position, msg.pose.pose.orientation
        yaw = math.atan2(2 * (o.w * o.z + o.x * o.y), 1 - 2 * (o.y * o.y + o.z * o.z))
        self.q[self.odom_idx] = (p.x, p.y, yaw)
        self.odom_stamp = _seconds(msg.header.stamp)
        self.q_stamp = min(self.js_stamp, self.odom_stamp)

    def _on_range(self, k: int, msg: Range) -> None:
        r = float(msg.range)
        if math.isnan(r):
            self.dist[k], self.valid[k] = np.nan, False
        elif r == -math.inf:  # REP 117: too close to measure, the closest it could be
            self.dist[k], self.valid[k] = max(float(msg.min_range), 0.0), True
        elif r == math.inf or (msg.max_range > 0 and r > msg.max_range):
            self.dist[k], self.valid[k] = np.inf, True
        else:
            self.dist[k], self.valid[k] = max(r, 0.0), True
        self.r_stamp[k] = _seconds(msg.header.stamp)

    def _on_target(self, msg: PoseStamped) -> None:
        p, o = msg.pose.position, msg.pose.orientation
        self.target = (np.array([p.x, p.y, p.z]), _quat_to_R(o.w, o.x, o.y, o.z))

    def _warn(self, text: str) -> None:
        now = self.get_clock().now().nanoseconds * 1e-9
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

    def fresh(self, now: float) -> str | None:
        """Why the data cannot be used now (None when they can)."""
        stale = self.cfg.stale_after_s
        if self.q_stamp == -math.inf:
            return "no joint state yet" if self.js_stamp == -math.inf else "no odometry yet"
        if now - self.q_stamp > stale:
            return f"joint state is {now - self.q_stamp:.3f} s old"
        old = now - self.r_stamp > stale
        if old.any():
            names = [s for s, o in zip(self.tick.skin.names, old, strict=True) if o]
            return f"readings missing or stale: {', '.join(names)}"
        return None

    def _on_timer(self) -> None:
        now_t = self.get_clock().now()
        now = now_t.nanoseconds * 1e-9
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
            cmd = self.tick.step(self.q, self.dist, self.valid, x_d, R_d, xdot_d, now - self.t0)
            step_us = (time.perf_counter_ns() - c0) / 1e3
            qdot = cmd.qdot
            g = cmd.diagnostics
            active = [s for s, a in zip(self.tick.skin.names, g.active, strict=True) if a]
            level = DiagnosticStatus.WARN if active else DiagnosticStatus.OK
            message = "avoiding" if active else "following the path"
            values = {
                "sigma_m2": float(g.sigma),
                "lambda": float(g.lam),
                "closest_m": float(g.d_min) if math.isfinite(g.d_min) else None,
                "active": active,
                "limited": g.limited,
                "joint_state_age_s": now - self.q_stamp,
                "step_us": step_us,
            }
        self.ticks += 1
        self._publish(now_t, qdot, level, message, values)

    def _publish(
        self, now_t: Any, qdot: np.ndarray, level: int, message: str, values: dict
    ) -> None:
        out = Float64MultiArray()
        out.data = [float(qdot[i]) for i in self.cmd_idx]
        self.pub_cmd.publish(out)
        if self.pub_twist is not None:
            ix, iy, iyaw = self.base_idx
            yaw = float(self.q[iyaw])
            c, s = math.cos(yaw), math.sin(yaw)
            tw = Twist()
            tw.linear.x = c * float(qdot[ix]) + s * float(qdot[iy])
            tw.linear.y = -s * float(qdot[ix]) + c * float(qdot[iy])
            tw.angular.z = float(qdot[iyaw])
            self.pub_twist.publish(tw)
        diag = DiagnosticArray()
        diag.header.stamp = now_t.to_msg()
        st = DiagnosticStatus()
        st.level = level
        st.name = f"springskin: {self.cfg.name}"
        st.message = message
        st.hardware_id = self.cfg.robot.name
        st.values = [KeyValue(key=k, value=json.dumps(v)) for k, v in values.items()]
        diag.status = [st]
        self.pub_diag.publish(diag)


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

    rclpy.init()
    node = SkinNode(cfg, use_sim_time=use_sim_time)
    signal.signal(signal.SIGTERM, lambda *_: rclpy.try_shutdown())
    node.get_logger().info(
        f"springskin node {cfg.name}: {node.N} sensors, {cfg.rate_hz:g} Hz, commands "
        f"{', '.join(node.cmd_joint_names)} on {cfg.topics.commands}"
        + (f", base on {cfg.topics.cmd_vel}" if node.base_idx else "")
    )
    # the events executor misses timers on simulated time: the node keeps the plain one
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    try:
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
