"""The node with faulty inputs: a safe command, a diagnostic naming the sensor, no exception.

The node runs on zone images (``vl53l5cx-8x8``; one sensor on a point cloud) and the tests
call its callbacks and its tick with explicit times, so every stamp and every clock reading is
chosen here: a sensor whose topic stops, a clock that jumps back, stamps out of order, a burst
of failed (NaN) zones, malformed messages, a reading from the future.
"""

from __future__ import annotations

import json
import math
import os
import tomllib
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("rclpy", reason="rclpy is not installed (extra 'ros2', Python 3.11)")

from springskin.ros2.config import parse_config  # noqa: E402

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "ros2" / "youbot.toml"
Q0 = np.array([0.5, 0.5, 0.0, 0.0, 1.4, 1.0, 0.5, 0.0])
T0 = 1000.0
TIMEOUT = 0.205  # vl53l5cx-8x8: latency 71.7 ms + 2 frame periods of 66.7 ms


class _Sink:
    def __init__(self) -> None:
        self.msgs: list = []

    def publish(self, msg: object) -> None:
        self.msgs.append(msg)


@pytest.fixture(scope="module")
def node():
    env = {
        "ROS_DOMAIN_ID": str(150 + (os.getpid() + 19) % 50),
        "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST",
    }
    old = {k: os.environ.get(k) for k in env}
    os.environ.update(env)
    import rclpy

    from springskin.ros2.node import SkinNode

    data = tomllib.loads(EXAMPLE.read_text())
    data["inputs"] = {
        "kind": "zones-image",
        "model": "vl53l5cx-8x8",
        "sensors": {"base_back": {"kind": "pointcloud"}, "base_right": {"frame": "tof/{name}"}},
    }
    # the readings' faults alone: with the memory (on with zone inputs) its remembered points
    # would be the closest in the diagnostics (the memory: tests/ros2/test_ros2_memory.py)
    data["robot"]["memory"] = {"enabled": False}
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    n = SkinNode(parse_config(data, "faults.toml", EXAMPLE.parent), context=ctx, timer=False)
    yield n
    n.destroy_node()
    rclpy.try_shutdown(context=ctx)
    for k, v in old.items():
        if v is None:
            os.environ.pop(k, None)
        else:
            os.environ[k] = v


@pytest.fixture()
def pubs(node):
    node.pub_cmd, node.pub_twist, node.pub_diag, node.pub_beat = _Sink(), _Sink(), _Sink(), _Sink()
    node.q_stamp = node.js_stamp = node.odom_stamp = node.first_state = -math.inf
    node.r_stamp[:] = -math.inf
    for st in node.sensors:
        st.frame, st.last_ok, st.error, st.bad, st.out_of_order = None, -math.inf, "", 0, 0
        st.stamps.clear()
    node.path = None
    node.target = None
    node.last_now = -math.inf
    return node.pub_cmd, node.pub_twist, node.pub_diag


def _time(t: float):
    from rclpy.time import Time

    return Time(nanoseconds=int(round(t * 1e9)))


def _stamp(t: float):
    return _time(t).to_msg()


def _image(
    t: float, mm: np.ndarray | int, rows: int = 8, cols: int = 8, enc: str = "16UC1", frame=""
):
    from sensor_msgs.msg import Image

    a = np.broadcast_to(np.asarray(mm, np.uint16), (rows, cols))
    img = Image()
    img.header.stamp = _stamp(t)
    img.header.frame_id = frame
    img.height, img.width, img.encoding, img.step = rows, cols, enc, 2 * cols
    img.data = np.ascontiguousarray(a, "<u2").tobytes()
    return img


def _cloud(t: float, pts: np.ndarray, fields: str = "xyz"):
    from sensor_msgs.msg import PointCloud2, PointField

    p = np.asarray(pts, "<f4").reshape(-1, len(fields))
    pc = PointCloud2()
    pc.header.stamp = _stamp(t)
    pc.height, pc.width = 1, p.shape[0]
    pc.fields = [
        PointField(name=c, offset=4 * i, datatype=7, count=1) for i, c in enumerate(fields)
    ]
    pc.point_step, pc.row_step = 4 * len(fields), 4 * len(fields) * p.shape[0]
    pc.data = p.tobytes()
    return pc


def _state(node, t: float) -> None:
    from nav_msgs.msg import Odometry
    from sensor_msgs.msg import JointState

    js = JointState()
    js.header.stamp = _stamp(t)
    js.name = list(node.tick.joint_names)
    js.position = [float(v) for v in Q0]
    node._on_joint_state(js)
    od = Odometry()
    od.header.stamp = _stamp(t)
    od.pose.pose.position.x, od.pose.pose.position.y = float(Q0[0]), float(Q0[1])
    od.pose.pose.orientation.w = 1.0
    node._on_odom(od)


def _sensors(node, t: float, skip: tuple[str, ...] = ()) -> None:
    """Every sensor sees nothing (65535 mm, an empty cloud), stamped ``t``."""
    for k, name in enumerate(node.tick.skin.names):
        if name in skip:
            continue
        if name == "base_back":
            node._on_cloud(k, _cloud(t, np.zeros((0, 3))))
        else:
            node._on_image(k, _image(t, 65535, frame=f"tof/{name}"))


def _diag(pub) -> tuple[int, str, dict, dict]:
    def level(st) -> int:
        return st.level if isinstance(st.level, int) else ord(st.level)

    main, *per = pub.msgs[-1].status
    values = {kv.key: json.loads(kv.value) for kv in main.values}
    sensors = {
        st.name.rsplit("/", 1)[1]: (
            level(st),
            st.message,
            {kv.key: json.loads(kv.value) for kv in st.values},
        )
        for st in per
    }
    return level(main), main.message, values, sensors


def _moving(cmd, twist) -> bool:
    return abs(twist.msgs[-1].linear.x) + abs(twist.msgs[-1].linear.y) > 1e-3


def _zero(cmd, twist) -> bool:
    return list(cmd.msgs[-1].data) == [0.0] * 5 and not _moving(cmd, twist)


def test_fresh_zone_images_drive_and_name_every_sensor(node, pubs) -> None:
    cmd, twist, diag = pubs
    for i in range(10):  # 15 Hz frames, 80 ms after they were sampled
        _sensors(node, T0 + i / 15)
    _state(node, T0 + 9 / 15 + 0.08)
    qdot = node.control(_time(T0 + 9 / 15 + 0.08))
    assert np.isfinite(qdot).all() and _moving(cmd, twist)
    level, message, values, sensors = _diag(diag)  # the first tick lists every sensor
    assert level == 0, message
    assert set(sensors) == set(node.tick.skin.names)
    lv, msg, v = sensors["base_front"]
    assert lv == 0 and v["kind"] == "zones-image" and v["zones"] == 64
    assert v["rate_hz"] == pytest.approx(15.0, rel=1e-6)
    assert v["age_s"] == pytest.approx(0.08, abs=1e-6)
    beat = node.pub_beat.msgs[-1]  # the heartbeat: the same command, stamped
    assert beat.header.stamp.sec == int(T0 + 9 / 15 + 0.08)
    assert list(beat.velocity[:5]) == list(cmd.msgs[-1].data)


def test_a_sensor_whose_topic_stops_zeroes_the_command_and_is_named(node, pubs) -> None:
    cmd, twist, diag = pubs
    _sensors(node, T0)
    _state(node, T0 + 0.01)
    node.control(_time(T0 + 0.01))
    assert _moving(cmd, twist)
    t = T0 + 0.3  # base_left's last frame is now older than its timeout; the others are fresh
    _sensors(node, t - 0.05, skip=("base_left",))
    _state(node, t)
    qdot = node.control(_time(t))
    assert not qdot.any() and _zero(cmd, twist)
    level, message, values, sensors = _diag(diag)
    assert level == 2 and "base_left" in message and "base_front" not in message
    assert values["zero_command"] is True
    assert sensors["base_left"][0] == 2 and "old" in sensors["base_left"][1]
    assert sensors["base_front"][0] == 0


def test_a_clock_jumping_back_zeroes_until_new_stamps_arrive(node, pubs) -> None:
    cmd, twist, diag = pubs
    _sensors(node, T0)
    _state(node, T0)
    node.control(_time(T0 + 0.01))
    assert _moving(cmd, twist)
    back = T0 - 10.0  # the clock jumps 10 s back: every reading lies in the future
    node.control(_time(back))
    level, message, _, sensors = _diag(diag)
    assert _zero(cmd, twist) and level == 2
    assert "future" in message
    assert all(s[0] == 2 and "future" in s[1] for s in sensors.values()), sensors
    _sensors(node, back + 0.01)  # older than what is held, yet taken: the clock went back
    _state(node, back + 0.01)
    assert all(st.frame.stamp == pytest.approx(back + 0.01) for st in node.sensors)
    node.control(_time(back + 0.02))
    assert _diag(diag)[0] != 2 and _moving(cmd, twist)


def test_out_of_order_stamps_keep_the_newer_frame(node, pubs) -> None:
    cmd, twist, diag = pubs
    _sensors(node, T0)
    node._on_image(0, _image(T0 + 0.05, 500))  # base_front sees 0.5 m
    _state(node, T0 + 0.05)
    node.control(_time(T0 + 0.055))
    node._on_image(0, _image(T0 + 0.02, 300))  # an older frame arriving late: dropped
    assert node.dist[0] == pytest.approx(0.5) and node.sensors[0].out_of_order == 1
    assert node.sensors[0].frame.stamp == pytest.approx(T0 + 0.05)
    _state(node, T0 + 0.06)
    node.control(_time(T0 + 0.06))
    level, _, values, _ = _diag(diag)
    assert values["closest_m"] == pytest.approx(0.5)
    (front, *_) = node.sensor_statuses(T0 + 0.06)  # the next sensor report says so
    assert front.name.endswith("/base_front")
    assert {kv.key: json.loads(kv.value) for kv in front.values}["out_of_order"] == 1


def test_a_burst_of_nan_zones_is_a_failed_reading_then_a_zero_command(node, pubs) -> None:
    cmd, twist, diag = pubs
    _sensors(node, T0)
    # every zone of base_front invalid (0 mm), every point of base_back NaN
    node._on_image(0, _image(T0 + 0.01, 0))
    k_back = node.tick.skin.names.index("base_back")
    node._on_cloud(k_back, _cloud(T0 + 0.01, np.full((64, 3), np.nan)))
    assert not node.valid[0] and not node.valid[k_back]
    _state(node, T0 + 0.02)
    qdot = node.control(_time(T0 + 0.02))
    level, message, values, sensors = _diag(diag)
    assert np.isfinite(qdot).all() and level == 1  # failed readings, ignored as the model does
    assert values["failed"] == ["base_front", "base_back"]
    assert sensors["base_front"][0] == 1 and "failed" in sensors["base_front"][1]
    assert sensors["base_front"][2]["failed_zones"] == 64
    t = T0
    while t < T0 + TIMEOUT + 0.02:  # the burst lasts longer than the timeout
        t += 1 / 15
        node._on_image(0, _image(t, 0))
        node._on_cloud(k_back, _cloud(t, np.full((64, 3), np.nan)))
        _sensors(node, t, skip=("base_front", "base_back"))
    _state(node, t + 0.01)
    qdot = node.control(_time(t + 0.01))
    level, message, _, sensors = _diag(diag)
    assert not qdot.any() and level == 2
    assert "base_front (no valid zone" in message and "base_back (no valid zone" in message


def _truncated(img):
    img.data = b"\x01\x02\x03"
    return img


@pytest.mark.parametrize(
    "bad",
    [
        lambda t: _image(t, 500, enc="32FC1"),  # another encoding
        lambda t: _image(t, 500, rows=4, cols=4),  # a 4x4 frame on an 8x8 sensor
        lambda t: _truncated(_image(t, 500)),
        lambda t: _image(t, 500, frame="somewhere_else"),
    ],
    ids=["encoding", "size", "truncated", "frame_id"],
)
def test_malformed_images_are_counted_and_named_never_raised(node, pubs, bad) -> None:
    cmd, twist, diag = pubs
    _sensors(node, T0)
    k = node.tick.skin.names.index("base_right")
    node._on_image(k, bad(T0 + 0.05))
    st = node.sensors[k]
    assert st.bad == 1 and st.error and st.frame.stamp == pytest.approx(T0)
    _state(node, T0 + 0.3)
    _sensors(node, T0 + 0.25, skip=("base_right",))
    node.control(_time(T0 + 0.3))  # no good frame since T0: base_right is stale
    level, message, _, sensors = _diag(diag)
    assert _zero(cmd, twist) and level == 2 and "base_right" in message and st.error in message
    assert sensors["base_right"][2]["bad_messages"] == 1
    assert sensors["base_right"][2]["last_error"] == st.error


def test_a_cloud_without_z_is_refused(node, pubs) -> None:
    cmd, twist, diag = pubs
    k = node.tick.skin.names.index("base_back")
    node._on_cloud(k, _cloud(T0, np.zeros((2, 2)), fields="xy"))
    assert node.sensors[k].bad == 1 and "z" in node.sensors[k].error
    assert node.sensors[k].frame is None


def test_a_reading_from_the_future_zeroes_the_command(node, pubs) -> None:
    cmd, twist, diag = pubs
    _sensors(node, T0)
    node._on_image(0, _image(T0 + 0.5, 65535))  # stamped half a second ahead of the clock
    _state(node, T0 + 0.01)
    node.control(_time(T0 + 0.01))
    level, message, _, sensors = _diag(diag)
    assert _zero(cmd, twist) and level == 2
    assert "base_front (stamped 0.490 s in the future)" in message
