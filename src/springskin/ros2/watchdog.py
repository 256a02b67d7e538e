"""The robot side's watchdog: zero the forward controller when springskin's heartbeat is old.

ros2_control's ``forward_command_controller`` holds the last command it received for ever (it
has no timeout of its own), so a node that dies or hangs leaves the robot moving. springskin's
node publishes, every tick, its command stamped with the tick's time as a
``sensor_msgs/JointState`` on ``heartbeat`` (``commands_stamped``: the commanded joints'
names and velocities, the base's twist as ``base_*_velocity``). The watchdog runs on the
robot's side (beside the controller manager, on the robot's clock) and, while the newest
heartbeat is older than ``timeout_s`` (or none came yet, or it is stamped further ahead than
``timeout_s``), publishes a zero ``std_msgs/Float64MultiArray`` on the forward controller's
topic and a zero ``geometry_msgs/Twist`` on ``cmd_vel`` at its own rate; while the heartbeat is
fresh it publishes nothing, and the node's own commands go through.

:class:`Heartbeat` is the rule on plain numbers; :class:`WatchdogNode` is the rclpy node
(``springskin ros2-watchdog``).
"""

from __future__ import annotations

import math
from typing import Any

__all__ = ["Heartbeat", "WatchdogNode", "run_watchdog"]


class Heartbeat:
    """The newest heartbeat and whether it is too old.

    Args:
        timeout_s: a heartbeat older than this has expired [s].
    """

    def __init__(self, timeout_s: float) -> None:
        if not (math.isfinite(timeout_s) and timeout_s > 0):
            raise ValueError(f"timeout_s: expected a finite value > 0, got {timeout_s}")
        self.timeout_s = timeout_s
        self.stamp = -math.inf
        self.n_joints: int | None = None

    def beat(self, stamp: float, n_joints: int) -> None:
        """A heartbeat stamped ``stamp`` [s] for ``n_joints`` commanded joints arrived."""
        if stamp > self.stamp or not math.isfinite(self.stamp):
            self.stamp = stamp
        self.n_joints = n_joints

    def expired(self, now: float) -> bool:
        """True when no heartbeat came, the newest is older than the timeout or too far ahead."""
        age = now - self.stamp
        return not (-self.timeout_s <= age <= self.timeout_s)

    def age(self, now: float) -> float:
        """The newest heartbeat's age [s] (inf before the first)."""
        return now - self.stamp


class WatchdogNode:
    """The watchdog as an rclpy node (built on demand, so this module imports without rclpy).

    Args:
        timeout_s: the heartbeat's timeout [s].
        heartbeat: the node's stamped commands (``sensor_msgs/JointState``).
        commands: the forward controller's topic (``std_msgs/Float64MultiArray``).
        cmd_vel: the base's ``geometry_msgs/Twist`` topic ('' : none).
        n_joints: the forward controller's joints (the zero command's length) until a
            heartbeat says.
        rate_hz: how often it checks and, when expired, publishes zero [Hz].
        context: the rclpy context.
    """

    def __init__(
        self,
        *,
        timeout_s: float = 0.05,
        heartbeat: str = "commands_stamped",
        commands: str = "/forward_velocity_controller/commands",
        cmd_vel: str = "/cmd_vel",
        n_joints: int = 0,
        rate_hz: float = 100.0,
        context: Any = None,
    ) -> None:
        from springskin.ros2 import import_rclpy

        import_rclpy()
        from geometry_msgs.msg import Twist
        from rclpy.node import Node
        from sensor_msgs.msg import JointState
        from std_msgs.msg import Float64MultiArray

        self._Float64MultiArray, self._Twist = Float64MultiArray, Twist
        self.node = Node("springskin_watchdog", context=context)
        self.state = Heartbeat(timeout_s)
        self.n_joints = n_joints
        self.expired_ticks = 0
        self._was_expired = False
        self.pub_cmd = self.node.create_publisher(Float64MultiArray, commands, 10)
        self.pub_twist = self.node.create_publisher(Twist, cmd_vel, 10) if cmd_vel else None
        self.node.create_subscription(JointState, heartbeat, self.on_beat, 10)
        self.timer = self.node.create_timer(1.0 / rate_hz, self._on_timer)

    def on_beat(self, msg: Any) -> None:
        """A heartbeat: its stamp and how many of its joints the forward controller takes."""
        n = sum(1 for j in msg.name if not (j.startswith("base_") and j.endswith("_velocity")))
        self.state.beat(msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9, n)

    def _on_timer(self) -> None:
        self.check(self.node.get_clock().now().nanoseconds * 1e-9)

    def check(self, now: float) -> bool:
        """Publish zero if the heartbeat expired at ``now`` [s]; True when it did."""
        expired = self.state.expired(now)
        if expired:
            n = self.state.n_joints if self.state.n_joints is not None else self.n_joints
            out = self._Float64MultiArray()
            out.data = [0.0] * n
            self.pub_cmd.publish(out)
            if self.pub_twist is not None:
                self.pub_twist.publish(self._Twist())
            self.expired_ticks += 1
            if not self._was_expired:
                self.node.get_logger().warning(
                    f"springskin heartbeat {self.state.age(now):.3f} s old "
                    f"(timeout {self.state.timeout_s:g} s): zero command"
                )
        elif self._was_expired:
            self.node.get_logger().info("springskin heartbeat back: commands pass")
        self._was_expired = expired
        return expired


def run_watchdog(**kwargs: Any) -> None:
    """Run :class:`WatchdogNode` until interrupted (Ctrl-C or SIGTERM)."""
    import signal

    from springskin.ros2 import import_rclpy

    rclpy = import_rclpy()
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor

    rclpy.init()
    wd = WatchdogNode(**kwargs)
    signal.signal(signal.SIGTERM, lambda *_: rclpy.try_shutdown())
    ex = SingleThreadedExecutor()
    ex.add_node(wd.node)
    try:
        ex.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        wd.node.destroy_node()
        rclpy.try_shutdown()
