"""The robot side's watchdog: zero commands once springskin's heartbeat is older than T."""

from __future__ import annotations

import math
import os
import tomllib
from pathlib import Path

import numpy as np
import pytest

from springskin.ros2.watchdog import Heartbeat

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "ros2" / "youbot.toml"


def test_the_heartbeat_expires_after_its_timeout_and_when_stamped_ahead() -> None:
    hb = Heartbeat(0.05)
    assert hb.expired(10.0)  # none yet
    hb.beat(10.0, 5)
    assert not hb.expired(10.0) and not hb.expired(10.049)
    assert hb.expired(10.0501)
    hb.beat(9.0, 5)  # an older heartbeat arriving late does not make it younger or older
    assert hb.stamp == 10.0
    assert hb.expired(9.9)  # the heartbeat lies 0.1 s ahead of this clock: clocks disagree
    with pytest.raises(ValueError, match="timeout_s"):
        Heartbeat(math.nan)


class _Sink:
    def __init__(self) -> None:
        self.msgs: list = []

    def publish(self, msg: object) -> None:
        self.msgs.append(msg)


def test_the_watchdog_zeroes_the_forward_controller_when_the_node_stops() -> None:
    pytest.importorskip("rclpy", reason="rclpy is not installed (extra 'ros2', Python 3.11)")
    os.environ["ROS_DOMAIN_ID"] = str(150 + (os.getpid() + 31) % 50)
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    import rclpy
    from nav_msgs.msg import Odometry
    from rclpy.time import Time
    from sensor_msgs.msg import JointState, Range

    from springskin.ros2.config import parse_config
    from springskin.ros2.node import SkinNode
    from springskin.ros2.watchdog import WatchdogNode

    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    cfg = parse_config(tomllib.loads(EXAMPLE.read_text()), str(EXAMPLE), EXAMPLE.parent)
    node = SkinNode(cfg, context=ctx, timer=False)
    wd = WatchdogNode(timeout_s=0.05, context=ctx)
    try:
        node.pub_cmd, node.pub_twist, node.pub_diag, node.pub_beat = (_Sink() for _ in range(4))
        wd.pub_cmd, wd.pub_twist = _Sink(), _Sink()
        t = 500.0
        stamp = Time(nanoseconds=int(t * 1e9)).to_msg()
        js = JointState()
        js.header.stamp = stamp
        js.name = list(node.tick.joint_names)
        js.position = [0.5, 0.5, 0.0, 0.0, 1.4, 1.0, 0.5, 0.0]
        node._on_joint_state(js)
        od = Odometry()
        od.header.stamp = stamp
        od.pose.pose.position.x = od.pose.pose.position.y = 0.5
        od.pose.pose.orientation.w = 1.0
        node._on_odom(od)
        for k in range(node.N):
            r = Range()
            r.header.stamp, r.max_range, r.range = stamp, 1.0, math.inf
            node._on_range(k, r)
        node.control(Time(nanoseconds=int(t * 1e9)))
        beat = node.pub_beat.msgs[-1]
        assert list(beat.name[:5]) == node.cmd_joint_names
        assert np.abs(beat.velocity).max() > 0.1  # the node drives the base
        wd.on_beat(beat)
        assert not wd.check(t + 0.04)  # fresh: the watchdog stays quiet
        assert wd.pub_cmd.msgs == [] and wd.pub_twist.msgs == []
        assert wd.check(t + 0.06)  # the node went silent: zero for the forward controller
        assert list(wd.pub_cmd.msgs[-1].data) == [0.0] * 5
        tw = wd.pub_twist.msgs[-1]
        assert (tw.linear.x, tw.linear.y, tw.angular.z) == (0.0, 0.0, 0.0)
        assert wd.check(t + 1.0) and len(wd.pub_cmd.msgs) == 2  # and keeps zeroing
    finally:
        wd.node.destroy_node()
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)
