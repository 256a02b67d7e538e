"""Fuzzing the node's whole path, from its callbacks to the command it publishes.

Any sequence of messages (zone images, point clouds, Ranges, joint states, odometry, target
poses), built with the real message classes and stamped anywhere (the past, the future, out
of order, a clock that jumps back, fields a publisher may fill with anything), with bursts of
NaN, handed to the node's callbacks between ticks of its loop: no callback and no tick raises,
and every command published is finite and within the joint speed limits (zero when the data
cannot be used). The node runs with the skin's memory and the health checks, its sensors on
zone images, one on a point cloud and one on ``sensor_msgs/Range``. No ROS graph: the
callbacks are called directly and the publishers are lists.
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

pytest.importorskip("rclpy", reason="rclpy is not installed (extra 'ros2', Python 3.11)")

from ros2_helpers import rclpy_context  # noqa: E402

from springskin.ros2.config import parse_config  # noqa: E402

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "ros2" / "youbot.toml"
T0 = 500.0
Q0 = [0.5, 0.5, 0.0, 0.0, 1.4, 1.0, 0.5, 0.0]
FUZZ = settings(
    max_examples=60,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)


class _Sink:
    def __init__(self) -> None:
        self.msgs: list = []

    def publish(self, msg: object) -> None:
        self.msgs.append(msg)


def _config() -> object:
    data = tomllib.loads(EXAMPLE.read_text())
    data["inputs"] = {
        "kind": "zones-image",
        "model": "vl53l5cx-8x8",
        "startup_grace_s": 0.2,
        "sensors": {"base_back": {"kind": "pointcloud"}, "base_left": {"kind": "range"}},
    }
    data["robot"]["health"] = {"enabled": True}  # the memory is on with zone inputs
    return parse_config(data, "fuzz.toml", EXAMPLE.parent)


@pytest.fixture(scope="module")
def make_node():
    """One node for every example, its state as built again before each (a node is slow to
    build: its model, skin and kernels)."""
    with rclpy_context(29) as ctx:
        from springskin.ros2.node import SkinNode

        node = SkinNode(_config(), context=ctx, timer=False)

        def make():
            _reset(node)
            return node

        yield make
        node.destroy_node()


def _reset(n) -> None:
    """The node's state as its constructor leaves it."""
    n.pub_cmd, n.pub_twist, n.pub_diag, n.pub_beat = _Sink(), _Sink(), _Sink(), _Sink()
    n.q[:] = 0.0
    n.q_stamp = n.js_stamp = n.first_state = n.last_now = -math.inf
    n.odom_stamp = -math.inf if n.odom_idx else math.inf
    n.dist[:], n.valid[:], n.r_stamp[:] = math.inf, True, -math.inf
    n.dirs[:] = (0.0, 0.0, 1.0)
    n._names_seen, n._src = None, []
    n.path, n.target, n.t0, n.R_d = None, None, 0.0, np.eye(3)
    n.ticks = n.zero_ticks = 0
    n._last_warn = n._last_sensor_diag = n._last_diag = -math.inf
    for s in n.sensors:
        s.frame, s.last_ok, s.error, s.bad, s.out_of_order = None, -math.inf, "", 0, 0
        s.stamps.clear()
    n.tick.ctl.reset()  # the law's state, the memory's points, the health checks'
    if n.memory is not None:
        n.memory.reset()


# -- messages ---------------------------------------------------------------------------------
floats = st.floats(allow_nan=True, allow_infinity=True)
near = st.floats(-3.0, 3.0)  # positions and offsets of a sane magnitude
offsets = st.one_of(
    st.floats(-0.3, 0.3),  # about now: a little old, a little ahead
    st.floats(-1e3, 1e3),  # far off
    st.sampled_from([-T0, 2.0**31 - T0 - 1.0]),  # stamp 0, the last second of int32
)


def _set_stamp(msg, t: float) -> None:
    ns = max(0, int(round(t * 1e9)))
    msg.header.stamp.sec = min(ns // 10**9, 2**31 - 1)
    msg.header.stamp.nanosec = ns % 10**9


@st.composite
def images(draw, t: float):
    from sensor_msgs.msg import Image

    img = Image()
    _set_stamp(img, t)
    kind = draw(st.sampled_from(["zones", "burst", "garbage"]))
    if kind == "garbage":  # any size, encoding, step and bytes
        img.height, img.width = draw(st.integers(0, 10)), draw(st.integers(0, 10))
        img.encoding = draw(st.sampled_from(["16UC1", "mono16", "32FC1", "rgb8", ""]))
        img.step = draw(st.integers(0, 40))
        img.is_bigendian = draw(st.integers(0, 1))
        img.data = draw(st.binary(max_size=200))
        return img
    if kind == "burst":  # every zone failed (0 mm) or nothing seen
        mm = np.full(64, draw(st.sampled_from([0, 65535])), "<u2")
    else:
        mm = np.asarray(draw(st.lists(st.integers(0, 65535), min_size=64, max_size=64)), "<u2")
    img.height, img.width, img.encoding, img.step = 8, 8, "16UC1", 16
    img.data = mm.tobytes()
    return img


@st.composite
def clouds(draw, t: float):
    from sensor_msgs.msg import PointCloud2, PointField

    n = draw(st.integers(0, 70))
    pts = np.asarray(
        draw(st.lists(st.floats(width=32), min_size=3 * n, max_size=3 * n)), "<f4"
    ).reshape(n, 3)
    if n and draw(st.booleans()):
        pts[:] = np.nan  # a burst of failed zones
    pc = PointCloud2()
    _set_stamp(pc, t)
    pc.height, pc.width = 1, n
    pc.fields = [PointField(name=c, offset=4 * i, datatype=7, count=1) for i, c in enumerate("xyz")]
    pc.point_step, pc.row_step = 12, 12 * n
    pc.data = pts.tobytes()
    if draw(st.integers(0, 5)) == 0:  # a field's layout that does not match its bytes
        pc.point_step = draw(st.integers(0, 20))
    return pc


@st.composite
def ranges(draw, t: float):
    from sensor_msgs.msg import Range

    r = Range()
    _set_stamp(r, t)
    r.range = draw(st.floats(width=32))
    r.min_range = draw(st.sampled_from([0.0, 0.01, math.nan]))
    r.max_range = draw(st.sampled_from([1.0, 4.0, math.inf, math.nan, 0.0]))
    r.field_of_view = draw(st.floats(width=32))
    return r


@st.composite
def joint_states(draw, names: list[str], t: float):
    from sensor_msgs.msg import JointState

    js = JointState()
    _set_stamp(js, t)
    js.name = list(names) if draw(st.integers(0, 6)) else list(reversed(names))[:-1]
    q = [v + draw(st.floats(-0.05, 0.05)) for v in Q0]
    if draw(st.integers(0, 4)) == 0:  # a NaN or an inf among the positions
        q[draw(st.integers(0, len(q) - 1))] = draw(st.sampled_from([math.nan, math.inf]))
    if draw(st.integers(0, 8)) == 0:
        q = q[:-2]  # fewer positions than names
    js.position = q
    return js


@st.composite
def odometry(draw, t: float):
    from nav_msgs.msg import Odometry

    od = Odometry()
    _set_stamp(od, t)
    p, o = od.pose.pose.position, od.pose.pose.orientation
    hostile = draw(st.integers(0, 4)) == 0
    val = floats if hostile else near
    p.x, p.y = draw(val) + 0.5 * (not hostile), draw(val) + 0.5 * (not hostile)
    o.z, o.w = draw(val), draw(val)
    if not hostile and o.z == 0 and o.w == 0:
        o.w = 1.0
    return od


@st.composite
def targets(draw):
    from geometry_msgs.msg import PoseStamped

    ps = PoseStamped()
    val = floats if draw(st.integers(0, 3)) == 0 else near
    ps.pose.position.x, ps.pose.position.y, ps.pose.position.z = draw(val), draw(val), draw(val)
    o = ps.pose.orientation
    o.x, o.y, o.z, o.w = draw(val), draw(val), draw(val), draw(val)
    return ps


@st.composite
def events(draw, n_sensors: int, names: list[str]):
    """(what, sensor, message or tick time) in the order they reach the node."""
    out = []
    now = T0
    for _ in range(draw(st.integers(1, 40))):
        what = draw(st.sampled_from(["tick", "tick", "sensors", "sensor", "joints", "target"]))
        if what == "tick":  # the clock mostly moves on, sometimes jumps back or far ahead
            now += draw(st.one_of(st.just(0.01), st.floats(-2.0, 2.0), st.just(100.0)))
            now = max(now, 1.0)
            out.append(("tick", None, now))
            continue
        if what == "target":
            out.append(("target", None, draw(targets())))
            continue
        t = now + draw(offsets)
        if what == "joints":
            out.append(("joints", None, draw(joint_states(names, t))))
            out.append(("odom", None, draw(odometry(t))))
            continue
        ks = range(n_sensors) if what == "sensors" else [draw(st.integers(0, n_sensors - 1))]
        for k in ks:
            out.append(("sensor", k, t))
    return out


def _message(draw, node, k: int, t: float):
    kind = node.sensors[k].spec.kind
    if kind == "range":
        return draw(ranges(t))
    if kind == "pointcloud":
        return draw(clouds(t))
    return draw(images(t))


def _check(node, qdot: np.ndarray) -> None:
    lim = np.asarray(node.tick.limits.qdot_max)
    assert qdot.shape == (node.n,)
    assert np.isfinite(qdot).all(), qdot
    assert (np.abs(qdot) <= lim * (1 + 1e-9)).all(), (qdot, lim)
    data = np.asarray(node.pub_cmd.msgs[-1].data)
    assert np.isfinite(data).all() and np.array_equal(data, qdot[node.cmd_idx])
    tw = node.pub_twist.msgs[-1]
    speeds = [tw.linear.x, tw.linear.y, tw.angular.z]
    assert all(math.isfinite(v) for v in speeds), speeds
    vx, vy = lim[node.base_idx[0]], lim[node.base_idx[1]]
    assert math.hypot(tw.linear.x, tw.linear.y) <= math.hypot(vx, vy) * (1 + 1e-9)
    assert len(node.pub_diag.msgs) > 0


@FUZZ
@given(data=st.data())
def test_any_message_sequence_gives_a_finite_command_within_the_limits(make_node, data) -> None:
    from rclpy.time import Time

    node = make_node()
    names = list(node.tick.joint_names)
    seq = data.draw(events(node.N, names))
    ticks = 0
    callbacks = {
        "joints": node._on_joint_state,
        "odom": node._on_odom,
        "target": node._on_target,
    }
    cb = {"range": node._on_range, "pointcloud": node._on_cloud, "zones-image": node._on_image}
    for what, k, x in seq:
        if what == "tick":
            qdot = node.control(Time(nanoseconds=int(round(x * 1e9))))
            _check(node, qdot)
            ticks += 1
        elif what == "sensor":
            cb[node.sensors[k].spec.kind](k, _message(data.draw, node, k, x))
        else:
            callbacks[what](x)
    assert node.ticks == ticks


@settings(FUZZ, max_examples=25)
@given(data=st.data())
def test_a_healthy_stream_with_hostile_bursts_keeps_commanding(make_node, data) -> None:
    """Fresh data every tick, with now and then a burst of NaN or garbage: still no traceback,
    a finite command within the limits every tick, and commands that move the robot once the
    burst is over (the hostile messages do not wedge the node)."""
    from rclpy.time import Time
    from sensor_msgs.msg import Image, JointState, PointCloud2, PointField, Range

    node = make_node()
    names = list(node.tick.joint_names)
    burst_at = data.draw(st.integers(5, 25))
    burst = data.draw(st.lists(st.integers(0, node.N - 1), min_size=1, max_size=node.N))
    for i in range(40):
        now = T0 + 0.01 * i
        js = JointState()
        _set_stamp(js, now)
        js.name = names
        js.position = list(Q0)
        node._on_joint_state(js)
        od = data.draw(odometry(now)) if i == burst_at else None
        if od is None:
            from nav_msgs.msg import Odometry

            od = Odometry()
            _set_stamp(od, now)
            od.pose.pose.position.x = od.pose.pose.position.y = 0.5
            od.pose.pose.orientation.w = 1.0
        node._on_odom(od)
        for k, s in enumerate(node.sensors):
            if i == burst_at and k in burst:
                msg = _message(data.draw, node, k, now + data.draw(offsets))
            elif s.spec.kind == "range":
                msg = Range()
                _set_stamp(msg, now)
                msg.range, msg.max_range, msg.field_of_view = math.inf, 1.0, 0.4
            elif s.spec.kind == "pointcloud":  # no point: the zones see nothing
                msg = PointCloud2()
                _set_stamp(msg, now)
                msg.height, msg.point_step = 1, 12
                msg.fields = [
                    PointField(name=c, offset=4 * j, datatype=7, count=1)
                    for j, c in enumerate("xyz")
                ]
            else:
                if i % 7:
                    continue  # zone frames at about 15 Hz
                msg = Image()
                _set_stamp(msg, now)
                msg.height, msg.width, msg.encoding, msg.step = 8, 8, "16UC1", 16
                msg.data = np.full(64, 65535, "<u2").tobytes()
            {"range": node._on_range, "pointcloud": node._on_cloud}.get(
                s.spec.kind, node._on_image
            )(k, msg)
        qdot = node.control(Time(nanoseconds=int(round((now + 0.001) * 1e9))))
        _check(node, qdot)
    assert np.linalg.norm(qdot) > 0.01  # following the path again
