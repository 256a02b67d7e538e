"""run.mcap: every topic, message counts and content against the recording it was made from."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from ros2_helpers import BASE_SCENE
from typer.testing import CliRunner

from springskin.cli import app
from springskin.sim.runner import simulate
from springskin.sim.scenario import parse_scenario

mcap_ros2_reader = pytest.importorskip(
    "mcap_ros2.reader", reason="mcap-ros2-support is not installed (extra 'ros2')"
)

from springskin.report.mcap import topics, write_mcap  # noqa: E402

# Case 1's scene, a moving box added, short and kinematic so that it runs in a second.
SCENE = BASE_SCENE | {
    "name": "mcap-scene",
    "duration": 3.0,
    "obstacle": [
        {"name": "ball", "type": "sphere", "size": [0.15], "pos": [1.6, 0.8, 0.15]},
        {
            "name": "crate",
            "type": "box",
            "size": [0.1, 0.1, 0.1],
            "pos": [2.0, -1.0, 0.1],
            "motion": {"waypoints": [[2.0, 1.0, 0.1]], "speed": 0.4},
        },
    ],
}
RATE = 25.0  # every 20 ticks of 2 ms


@pytest.fixture(scope="module")
def written(tmp_path_factory: pytest.TempPathFactory) -> tuple:
    scn = parse_scenario(SCENE, "mcap-scene")
    rec = simulate(scn)
    arrays = rec.arrays()
    path = tmp_path_factory.mktemp("mcap") / "run.mcap"
    counts = write_mcap(path, rec, rate_hz=RATE)
    msgs: dict[str, list] = {}
    for m in mcap_ros2_reader.read_ros2_messages(str(path)):
        msgs.setdefault(m.channel.topic, []).append(m)
    return scn, arrays, counts, msgs, path


def test_every_topic_is_there_with_one_message_per_sample(written: tuple) -> None:
    scn, arrays, counts, msgs, _ = written
    T = len(arrays["t"])
    frames = np.arange(0, T, 20)
    expect = topics(scn, {"youbot": tuple(arrays["youbot/sensor_names"])})
    assert len(expect) == 2 + 3 + 8
    assert set(msgs) == set(expect)
    for topic, typ in expect.items():
        assert len(msgs[topic]) == len(frames) == counts[topic], topic
        assert msgs[topic][0].schema.name == typ.replace("/", "/msg/")  # as rosbag2 names it
        times = [m.log_time_ns for m in msgs[topic]]
        assert times == [int(round(arrays["t"][k] * 1e9)) for k in frames]


def test_joint_states_and_commands_are_the_recorded_ones(written: tuple) -> None:
    _, arrays, _, msgs, _ = written
    for i, m in enumerate(msgs["/youbot/joint_states"]):
        k = 20 * i
        js = m.ros_msg
        assert list(js.name)[:3] == ["base_x", "base_y", "base_yaw"]
        np.testing.assert_array_equal(js.position, arrays["youbot/q"][k])
        np.testing.assert_array_equal(js.velocity, arrays["youbot/qdot"][k])
        stamp = js.header.stamp.sec + js.header.stamp.nanosec * 1e-9
        assert stamp == pytest.approx(arrays["t"][k], abs=1e-9)
    cmds = [m.ros_msg.data for m in msgs["/youbot/commands"]]
    np.testing.assert_array_equal(np.array(cmds), arrays["youbot/qdot_cmd"][::20])


def test_ranges_follow_the_recorded_distances(written: tuple) -> None:
    _, arrays, _, msgs, _ = written
    names = list(arrays["youbot/sensor_names"])
    dist = arrays["youbot/distance"][::20]
    seen_any = False
    for j, s in enumerate(names):
        rng = np.array([m.ros_msg.range for m in msgs[f"/youbot/skin/{s}"]])
        frame = {m.ros_msg.header.frame_id for m in msgs[f"/youbot/skin/{s}"]}
        assert frame == {f"youbot/skin/{s}"}
        d = dist[:, j]
        seen = np.isfinite(d)
        seen_any |= bool(seen.any())
        np.testing.assert_allclose(rng[seen], d[seen], rtol=1e-6)  # float32 on the wire
        assert np.all(np.isposinf(rng[~seen]))  # REP 117: nothing within range
        assert msgs[f"/youbot/skin/{s}"][0].ros_msg.max_range == pytest.approx(1.0)
    assert seen_any  # the ball is seen on the way


def test_tf_puts_the_sensor_frames_where_the_run_had_them(written: tuple) -> None:
    _, arrays, _, msgs, _ = written
    names = list(arrays["youbot/sensor_names"])
    replay_t = arrays["replay/t"]
    checked = 0
    for m in msgs["/tf"]:
        t = m.log_time_ns * 1e-9
        tf = {x.child_frame_id: x for x in m.ros_msg.transforms}
        assert {f"youbot/skin/{s}" for s in names} <= set(tf)
        assert "youbot/base_link" in tf or any(c.startswith("youbot/base") for c in tf)
        hit = np.flatnonzero(np.isclose(replay_t, t, atol=1e-9))
        if len(hit) == 0:
            continue
        for j, s in enumerate(names):
            tr = tf[f"youbot/skin/{s}"].transform.translation
            np.testing.assert_allclose(
                [tr.x, tr.y, tr.z], arrays["youbot/sensor_pos"][hit[0], j], atol=1e-5
            )
            r = tf[f"youbot/skin/{s}"].transform.rotation
            assert math.isclose(r.w**2 + r.x**2 + r.y**2 + r.z**2, 1.0, abs_tol=1e-9)
        checked += 1
    assert checked >= 2  # ticks where both the replay (30 fps) and the file (25 Hz) sampled


def test_markers_show_obstacles_where_they_were_and_one_spring_per_sensor(written: tuple) -> None:
    _, arrays, _, msgs, _ = written
    first, last = msgs["/markers"][0].ros_msg.markers, msgs["/markers"][-1].ros_msg.markers
    by_ns = {}
    for mk in first:
        by_ns.setdefault(mk.ns, []).append(mk)
    assert len(by_ns["springs"]) == 8
    assert len(by_ns["path"]) == 1 and len(by_ns["path"][0].points) > 10
    ball, crate = by_ns["obstacles"]
    assert (ball.pose.position.x, ball.pose.position.y) == (1.6, 0.8)
    assert ball.scale.x == pytest.approx(0.3)
    assert [mk.scale.x for mk in by_ns["springs"]] == [pytest.approx(1.8)] * 8
    crate_last = [mk for mk in last if mk.ns == "obstacles"][1]
    k = 20 * (len(msgs["/markers"]) - 1)
    np.testing.assert_allclose(
        [crate_last.pose.position.x, crate_last.pose.position.y, crate_last.pose.position.z],
        arrays["obstacle_pos"][k, 0],
    )
    assert crate_last.pose.position.y > crate.pose.position.y + 0.5  # it moved
    assert "path" not in {mk.ns for mk in last}


def test_diagnostics_carry_sigma_lambda_and_the_active_sensors(written: tuple) -> None:
    _, arrays, _, msgs, _ = written
    names = list(arrays["youbot/sensor_names"])
    levels = []
    for i, m in enumerate(msgs["/youbot/diagnostics"]):
        k = 20 * i
        (status,) = m.ros_msg.status
        values = {kv.key: json.loads(kv.value) for kv in status.values}
        assert values["sigma_m2"] == pytest.approx(arrays["youbot/sigma"][k])
        assert values["lambda"] == pytest.approx(arrays["youbot/lam"][k])
        active = [s for s, a in zip(names, arrays["youbot/active"][k], strict=True) if a]
        assert values["active"] == active
        levels.append(status.level)
    assert 0 in levels and 1 in levels  # some ticks avoid, some only follow


def test_messages_decode_with_the_ros2_type_support(written: tuple) -> None:
    """The bytes are what rclpy itself (de)serializes, not only what the mcap reader reads."""
    rclpy_serialization = pytest.importorskip(
        "rclpy.serialization", reason="rclpy is not installed (extra 'ros2')"
    )
    from mcap.reader import make_reader
    from sensor_msgs.msg import JointState, Range
    from visualization_msgs.msg import MarkerArray

    *_, path = written
    types = {
        "/youbot/joint_states": JointState,
        "/youbot/skin/base_front": Range,
        "/markers": MarkerArray,
    }
    seen = set()
    with open(path, "rb") as f:
        for _, channel, message in make_reader(f).iter_messages(topics=list(types)):
            msg = rclpy_serialization.deserialize_message(message.data, types[channel.topic])
            seen.add(channel.topic)
            if channel.topic == "/markers":
                assert msg.markers[0].ns == "obstacles"
            if channel.topic == "/youbot/joint_states":
                assert len(msg.position) == 8
    assert seen == set(types)


def test_run_mcap_option_writes_run_mcap(tmp_path: Path) -> None:
    scn = tmp_path / "scene.toml"
    scn.write_text(
        "\n".join(
            [
                'name = "mcap-cli"',
                "t_s = 0.01",
                "duration = 1.0",
                'mode = "kinematic"',
                'figures = ["paths"]',
                "[[robot]]",
                'skin = "base8"',
                'task = "planar"',
                "[robot.path]",
                "points = [[0, 0], [0.5, 0]]",
                "speed = 0.5",
            ]
        )
    )
    out = tmp_path / "run"
    res = CliRunner().invoke(app, ["run", str(scn), "--out", str(out), "--mcap"])
    assert res.exit_code == 0, res.output
    got = {m.channel.topic for m in mcap_ros2_reader.read_ros2_messages(str(out / "run.mcap"))}
    assert "/youbot/joint_states" in got and "/tf" in got and "/youbot/skin/base_front" in got


def test_the_embedded_definitions_are_the_installed_message_packages() -> None:
    """tools/ros2_msgdefs.py regenerates them; they must match the wheels that are installed."""
    import importlib.util
    import sys

    from springskin.report._msgdefs import MSGDEFS

    share = Path(sys.prefix) / "share"
    if not (share / "sensor_msgs" / "msg" / "JointState.msg").exists():
        pytest.skip("the ROS 2 message wheels are not installed (extra 'ros2')")
    tool = Path(__file__).resolve().parents[2] / "tools" / "ros2_msgdefs.py"
    spec = importlib.util.spec_from_file_location("ros2_msgdefs", tool)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    assert set(MSGDEFS) == set(mod.TYPES)
    for name in mod.TYPES:
        assert MSGDEFS[name] == mod.definition(share, name), name
    assert "MSG: geometry_msgs/TransformStamped" in MSGDEFS["tf2_msgs/TFMessage"]


def test_run_mcap_from_a_run_folder_is_the_same_file(written: tuple, tmp_path: Path) -> None:
    from springskin.report.mcap import write_mcap_from_dir

    scn, _, _, _, path = written
    rec = simulate(scn)
    rec.save(tmp_path)  # the folder alone: recording.json, scenario.json, trajectory.npz
    write_mcap_from_dir(tmp_path, rate_hz=RATE)
    again = tmp_path / "again.mcap"
    from springskin.report.mcap import write_mcap as write

    write(again, rec, rate_hz=RATE)
    assert (tmp_path / "run.mcap").read_bytes() == again.read_bytes()


def test_the_foxglove_layout_shows_topics_run_mcap_holds(written: tuple) -> None:
    """The layout shipped beside the writer names the topics and keys of a youBot's run.mcap."""
    import re
    from importlib.resources import files

    _, arrays, _, msgs, _ = written
    layout = json.loads((files("springskin.report") / "foxglove_layout.json").read_text())
    panels = layout["configById"]
    named = set(panels["3D!springskin"]["topics"])
    paths = [p["value"] for k, c in panels.items() if k.startswith("Plot!") for p in c["paths"]]
    named |= {re.match(r"(/[^.]+)", p).group(1) for p in paths}
    named.add(panels["DiagnosticSummary!springskin"]["topicToRender"])
    assert named <= set(msgs), named - set(msgs)
    keys = {kv.key for kv in msgs["/youbot/diagnostics"][0].ros_msg.status[0].values}
    for p in paths:
        for key in re.findall(r'key=="([^"]+)"', p):
            assert key in keys, key

    def leaves(node):
        if isinstance(node, str):
            return [node]
        return leaves(node["first"]) + leaves(node["second"])

    assert sorted(leaves(layout["layout"])) == sorted(panels)
