"""The node runs the skin's health checks (``[robot.health]``) on the messages it receives.

The node takes zone images (``vl53l5cx-8x8``, 15 Hz) and odometry that moves the base along
the front sensor's normal; the tests call its callbacks and its tick with explicit times. A
front sensor whose images repeat one distance while the base closes in is stuck: the
diagnostics name it (its own status ERROR, ``health: stuck``), the reading fails and, blind,
the command no longer moves that sensor along its normal. The same run with images that
change as the motion says stays healthy, and each reading's age (the node's clock minus the
image's stamp) reaches the checks: an image older than ``max_age_s`` fails as stale.
"""

from __future__ import annotations

import json
import math
import tomllib
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("rclpy", reason="rclpy is not installed (extra 'ros2', Python 3.11)")

from ros2_helpers import rclpy_context  # noqa: E402

from springskin.ros2.config import parse_config  # noqa: E402

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "ros2" / "youbot.toml"
Q0 = np.array([0.5, 0.5, 0.0, 0.0, 1.4, 1.0, 0.5, 0.0])
T0 = 2000.0
DT = 0.01
SPEED = 0.2  # the base along the front sensor's normal [m/s]
D0 = 0.8  # the front sensor's first reading [m]


class _Sink:
    def __init__(self) -> None:
        self.msgs: list = []

    def publish(self, msg: object) -> None:
        self.msgs.append(msg)


def _config(health: dict | None) -> object:
    data = tomllib.loads(EXAMPLE.read_text())
    data["inputs"] = {"kind": "zones-image", "model": "vl53l5cx-8x8"}
    data["robot"]["memory"] = {"enabled": False}  # the readings' checks alone
    if health is not None:
        data["robot"]["health"] = health
    # the node's and the sensors' timeouts above the health checks' max_age_s (0.25 s here)
    data["inputs"]["timeout_s"] = 0.5
    return parse_config(data, "health.toml", EXAMPLE.parent)


@pytest.fixture(scope="module")
def ctx():
    with rclpy_context(23) as c:
        yield c


@pytest.fixture()
def make_node(ctx):
    from springskin.ros2.node import SkinNode

    made = []

    def make(health: dict | None = None):
        n = SkinNode(_config(health), context=ctx, timer=False)
        n.pub_cmd, n.pub_twist, n.pub_diag, n.pub_beat = _Sink(), _Sink(), _Sink(), _Sink()
        made.append(n)
        return n

    yield make
    for n in made:
        n.destroy_node()


def _time(t: float):
    from rclpy.time import Time

    return Time(nanoseconds=int(round(t * 1e9)))


def _image(t: float, mm: int):
    from sensor_msgs.msg import Image

    img = Image()
    img.header.stamp = _time(t).to_msg()
    img.height, img.width, img.encoding, img.step = 8, 8, "16UC1", 16
    img.data = np.full((8, 8), mm, "<u2").tobytes()
    return img


def _odom_and_joints(node, t: float, q: np.ndarray) -> None:
    from nav_msgs.msg import Odometry
    from sensor_msgs.msg import JointState

    js = JointState()
    js.header.stamp = _time(t).to_msg()
    js.name = list(node.tick.joint_names)
    js.position = [float(v) for v in q]
    node._on_joint_state(js)
    od = Odometry()
    od.header.stamp = _time(t).to_msg()
    od.pose.pose.position.x, od.pose.pose.position.y = float(q[0]), float(q[1])
    od.pose.pose.orientation.w = 1.0
    node._on_odom(od)


def _front(node) -> tuple[int, np.ndarray]:
    k = list(node.tick.skin.names).index("base_front")
    n = node.tick.ctl.prepare(Q0).normal[k]
    return k, n / np.linalg.norm(n[:2])


def _run(node, seconds: float, stuck: bool, late: float = 0.0) -> np.ndarray:
    """Drive the node: odometry along the front normal, images at 15 Hz; the last command."""
    k, n = _front(node)
    frame = -1
    qdot = np.zeros(node.n)
    for i in range(int(round(seconds / DT)) + 1):
        now = T0 + i * DT
        s = SPEED * i * DT
        q = Q0.copy()
        q[:2] += s * n[:2]
        f = math.floor((i * DT + 1e-9) * 15)
        if f != frame:  # a new frame of every sensor, sampled now
            frame = f
            d = D0 if stuck else D0 - s  # a standing obstacle ahead: nearer as the base moves
            for j in range(node.N):
                mm = int(round(d * 1e3)) if j == k else 65535
                node._on_image(j, _image(now - late, mm))
        _odom_and_joints(node, now, q)
        qdot = node.control(_time(now))
    return qdot


def _diag(node) -> tuple[str, dict, dict]:
    def level(st) -> int:
        return st.level if isinstance(st.level, int) else ord(st.level)

    main, *per = node.pub_diag.msgs[-1].status
    sensors = {
        st.name.rsplit("/", 1)[1]: (
            level(st),
            st.message,
            {kv.key: json.loads(kv.value) for kv in st.values},
        )
        for st in per
    }
    return main.message, {kv.key: json.loads(kv.value) for kv in main.values}, sensors


def test_a_stuck_sensor_is_named_failed_and_its_side_guarded(make_node) -> None:
    node = make_node({"enabled": True})
    qdot = _run(node, 1.0, stuck=True)
    message, values, sensors = _diag(node)
    assert "base_front" in values["failed"], message
    assert values["health"].get("base_front") in ("stuck", "blind"), values
    assert "health: base_front" in message
    lv, msg, v = sensors["base_front"]  # a fault: every sensor's status in the same message
    assert lv == 2 and msg.startswith("health:"), msg
    assert v["health"] in ("stuck", "blind")
    assert v["health_counts"]["stuck_ticks"] > 0 and v["health_counts"]["blind_ticks"] > 0
    assert sensors["base_left"][2]["health"] == "ok"
    # a safe command: finite, within the limits, not towards what the sensor can't see
    lim = node.tick.limits.qdot_max
    assert np.isfinite(qdot).all() and (np.abs(qdot) <= lim + 1e-12).all()
    k = list(node.tick.skin.names).index("base_front")
    sp = node.tick.ctl.prepare(node.q)
    assert sp.normal[k] @ sp.jac[k] @ qdot <= 1e-9


def test_readings_that_follow_the_motion_stay_healthy(make_node) -> None:
    node = make_node({"enabled": True})
    qdot = _run(node, 1.0, stuck=False)
    message, values, sensors = _diag(node)
    assert values["health"] == {}, message
    assert "base_front" not in values["failed"]
    h = {s.name: s for s in node.tick.ctl.health()}
    assert h["base_front"].ok, h["base_front"]
    assert np.isfinite(qdot).all()


def test_each_reading_age_reaches_the_checks(make_node) -> None:
    node = make_node({"enabled": True, "max_age_s": 0.1})
    _run(node, 0.3, stuck=False, late=0.15)  # every image 150 ms old when it arrives
    h = {s.name: s for s in node.tick.ctl.health()}
    assert all(s.stale_ticks > 0 for s in h.values()), h
    message, values, _ = _diag(node)
    assert set(values["failed"]) == set(node.tick.skin.names), message


def test_without_health_section_the_node_runs_no_checks(make_node) -> None:
    node = make_node(None)
    _run(node, 1.0, stuck=True)
    assert node.tick.ctl.health() is None
    message, values, _ = _diag(node)
    assert "health" not in values and "base_front" not in values["failed"], message
