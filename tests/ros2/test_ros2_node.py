"""The node in one process: zero commands on missing or stale data, commands, the base's Twist.

Messages are handed to the node's callbacks and its publishers are replaced by lists, so the
tests need no second process and no network; rclpy still runs (ROS_DOMAIN_ID of the tests'
own, discovery on this machine only).
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("rclpy", reason="rclpy is not installed (extra 'ros2', Python 3.11)")

from springskin.ros2.config import load_config  # noqa: E402

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "ros2" / "youbot.toml"


class _Sink:
    def __init__(self) -> None:
        self.msgs: list = []

    def publish(self, msg: object) -> None:
        self.msgs.append(msg)


@pytest.fixture(scope="module")
def node():
    env = {
        "ROS_DOMAIN_ID": str(150 + os.getpid() % 50),
        "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST",
    }
    old = {k: os.environ.get(k) for k in env}
    os.environ.update(env)
    import rclpy

    from springskin.ros2.node import SkinNode

    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    n = SkinNode(load_config(EXAMPLE), context=ctx)
    n.timer.cancel()  # the tests call the loop themselves
    yield n
    n.destroy_node()
    rclpy.try_shutdown(context=ctx)
    for k, v in old.items():
        if v is None:
            os.environ.pop(k, None)
        else:
            os.environ[k] = v


@pytest.fixture()
def sinks(node):
    node.pub_cmd, node.pub_twist, node.pub_diag, node.pub_beat = _Sink(), _Sink(), _Sink(), _Sink()
    node.q_stamp = node.js_stamp = node.odom_stamp = -math.inf
    node.r_stamp[:] = -math.inf
    for st in node.sensors:
        st.frame, st.last_ok, st.error, st.bad, st.out_of_order = None, -math.inf, "", 0, 0
        st.stamps.clear()
    node.path = None
    node.target = None
    return node.pub_cmd, node.pub_twist, node.pub_diag


def _now(node) -> float:
    return node.get_clock().now().nanoseconds * 1e-9


def _stamp(t: float):
    from builtin_interfaces.msg import Time

    ns = int(t * 1e9)
    return Time(sec=ns // 10**9, nanosec=ns % 10**9)


def _joint_state(node, q, t):
    from sensor_msgs.msg import JointState

    js = JointState()
    js.header.stamp = _stamp(t)
    # a driver's order differs from the model's: the node matches by name
    order = list(reversed(range(node.n)))
    js.name = [node.tick.joint_names[i] for i in order]
    js.position = [float(q[i]) for i in order]
    return js


def _range(r, t, max_range=1.0):
    from sensor_msgs.msg import Range

    msg = Range()
    msg.header.stamp = _stamp(t)
    msg.max_range = max_range
    msg.range = r
    return msg


def _odometry(q, t):
    from nav_msgs.msg import Odometry

    od = Odometry()
    od.header.stamp = _stamp(t)
    od.pose.pose.position.x, od.pose.pose.position.y = float(q[0]), float(q[1])
    od.pose.pose.orientation.z, od.pose.pose.orientation.w = math.sin(q[2] / 2), math.cos(q[2] / 2)
    return od


def _feed(node, q, ranges, t_q, t_r):
    node._on_joint_state(_joint_state(node, q, t_q))
    node._on_odom(_odometry(q, t_q))
    for k, r in enumerate(ranges):
        node._on_range(k, _range(r, t_r))


Q0 = np.array([0.5, 0.5, 0.0, 0.0, 1.4, 1.0, 0.5, 0.0])


def _diag(pub) -> tuple[int, str, dict]:
    st = pub.msgs[-1].status[0]  # the node's own; one per sensor may follow
    level = st.level if isinstance(st.level, int) else ord(st.level)  # a ROS byte
    return level, st.message, {kv.key: json.loads(kv.value) for kv in st.values}


def test_no_data_gives_a_zero_command_and_an_error(node, sinks) -> None:
    cmd, twist, diag = sinks
    node._on_timer()
    assert list(cmd.msgs[-1].data) == [0.0] * 5
    assert twist.msgs[-1].linear.x == 0.0 and twist.msgs[-1].linear.y == 0.0
    level, message, _ = _diag(diag)
    assert level == 2 and "no joint state" in message


def test_fresh_data_drive_the_base_along_the_path(node, sinks) -> None:
    cmd, twist, diag = sinks
    now = _now(node)
    _feed(node, Q0, [math.inf] * 8, now, now)
    node._on_timer()
    level, message, values = _diag(diag)
    assert level == 0, message
    assert values["sigma_m2"] == 0.0 and values["active"] == []
    tw = twist.msgs[-1]
    # the path heads from (0.5, 0.5) to (4.5, 5.3) at 0.25 m/s; yaw 0: body = world axes
    heading = np.array([4.0, 4.8]) / np.hypot(4.0, 4.8)
    v = np.array([tw.linear.x, tw.linear.y])
    assert np.linalg.norm(v) > 0.1
    assert float(v @ heading) / np.linalg.norm(v) > 0.99


def test_a_close_reading_activates_its_spring(node, sinks) -> None:
    cmd, twist, diag = sinks
    now = _now(node)
    ranges = [math.inf] * 8
    ranges[0] = 0.3  # base_front, closer than its rest length 0.9 and threshold 0.4
    _feed(node, Q0, ranges, now, now)
    node._on_timer()
    level, _, values = _diag(diag)
    assert level == 1
    assert values["active"] == ["base_front"]
    assert values["closest_m"] == pytest.approx(0.3, abs=1e-6)
    assert values["sigma_m2"] == pytest.approx(0.5 * 0.6**2, rel=1e-5)
    assert twist.msgs[-1].linear.x < 0  # backs away from what is in front


def test_stale_readings_or_joint_states_give_zero(node, sinks) -> None:
    cmd, twist, diag = sinks
    now = _now(node)
    _feed(node, Q0, [math.inf] * 8, now, now - 1.0)
    node._on_timer()
    assert list(cmd.msgs[-1].data) == [0.0] * 5 and twist.msgs[-1].linear.x == 0.0
    level, message, _ = _diag(diag)
    assert level == 2 and "stale" in message and "base_front" in message
    _feed(node, Q0, [math.inf] * 8, now - 1.0, now)
    node._on_timer()
    level, message, _ = _diag(diag)
    assert level == 2 and "joint state is" in message
    assert twist.msgs[-1].linear.x == 0.0


def test_the_base_pose_comes_from_odometry(node, sinks) -> None:
    cmd, twist, diag = sinks
    now = _now(node)
    node._on_joint_state(_joint_state(node, Q0, now))
    node._on_timer()
    level, message, _ = _diag(diag)
    assert level == 2 and "no odometry" in message
    q = Q0.copy()
    q[:3] = (1.0, -2.0, 0.7)
    node._on_odom(_odometry(q, now))
    np.testing.assert_allclose(node.q[:3], q[:3])
    np.testing.assert_allclose(node.q[3:], Q0[3:])


def test_failed_and_out_of_range_readings(node, sinks) -> None:
    now = _now(node)
    ranges = [math.inf] * 8
    ranges[1], ranges[2], ranges[3] = math.nan, 5.0, -math.inf  # failed; beyond 1.0; too close
    _feed(node, Q0, ranges, now, now)
    assert not node.valid[1] and np.isnan(node.dist[1])
    assert node.valid[2] and node.dist[2] == math.inf
    assert node.valid[3] and node.dist[3] == 0.0  # REP 117's -inf: at min_range, here 0


def test_the_twist_is_in_the_base_frame(node, sinks) -> None:
    cmd, twist, diag = sinks
    now = _now(node)
    q = Q0.copy()
    q[2] = math.pi / 2  # the base faces +y
    _feed(node, q, [math.inf] * 8, now, now)
    node._on_timer()
    tw = twist.msgs[-1]
    # world velocity along the path (mostly +x and +y) becomes body x = world y, body y = -world x
    heading = np.array([4.0, 4.8]) / np.hypot(4.0, 4.8)
    body = np.array([heading[1], -heading[0]])
    v = np.array([tw.linear.x, tw.linear.y])
    assert float(v @ body) / np.linalg.norm(v) > 0.99


def test_a_target_pose_replaces_the_path(node, sinks) -> None:
    from geometry_msgs.msg import PoseStamped

    cmd, twist, diag = sinks
    now = _now(node)
    goal = PoseStamped()
    goal.pose.position.x, goal.pose.position.y = 0.5, -1.5  # straight behind in -y
    goal.pose.orientation.w = 1.0
    node._on_target(goal)
    _feed(node, Q0, [math.inf] * 8, now, now)
    node._on_timer()
    tw = twist.msgs[-1]
    assert tw.linear.y < -0.1 and abs(tw.linear.x) < 1e-6
