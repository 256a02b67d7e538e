"""The node's configuration, the demo's TOML, the in-process reference loop (no rclpy needed)."""

from __future__ import annotations

import tomllib
from pathlib import Path

import numpy as np
import pytest
from ros2_helpers import BASE_SCENE
from typer.testing import CliRunner

from springskin.cli import app
from springskin.errors import InvalidFile
from springskin.ros2.config import load_config, parse_config
from springskin.ros2.demo import config_from_scenario, to_toml
from springskin.ros2.reference import NodeInTheLoop, simulate_node_in_process
from springskin.sim.scenario import parse_scenario, resolve_scenario

EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "ros2"


def test_the_example_is_case_1s_robot_as_the_demo_derives_it() -> None:
    cfg = load_config(EXAMPLES / "youbot.toml")
    derived = parse_config(config_from_scenario(resolve_scenario("case1"), 100.0), "derived")
    assert cfg.robot == derived.robot
    assert cfg.rate_hz == derived.rate_hz == 100.0
    assert cfg.topics.range_topic("base_front") == "/skin/base_front"
    assert cfg.topics.commands == "/forward_velocity_controller/commands"


def test_the_controller_yaml_lists_the_joints_the_node_commands() -> None:
    yaml = pytest.importorskip("yaml")
    ctl = yaml.safe_load((EXAMPLES / "youbot_controllers.yaml").read_text())
    joints = ctl["forward_velocity_controller"]["ros__parameters"]["joints"]
    from springskin.robot.model import robot_info

    arm = [j for j in robot_info("youbot").joint_names if not j.startswith("base_")]
    assert joints == arm
    assert ctl["controller_manager"]["ros__parameters"]["update_rate"] == 100


def test_demo_toml_reads_back_to_the_same_configuration() -> None:
    data = config_from_scenario(resolve_scenario("case5"), 250.0, base="joints")
    text = to_toml(data)
    back = parse_config(tomllib.loads(text), "back")
    assert back.model_dump() == parse_config(data, "orig").model_dump()
    assert back.base == "joints" and back.rate_hz == 250.0


@pytest.mark.parametrize(
    ("patch", "field"),
    [
        ({"rate_hz": -5}, "rate_hz"),
        ({"base": "wheels"}, "base"),
        ({"colour": "red"}, "colour"),
        ({"robot": {"task": "planar", "path": {"points": [[0, 0, 0]]}}}, "robot"),
        ({"topics": {"joint_states": 3}}, "topics.joint_states"),
    ],
)
def test_bad_fields_are_named(patch: dict, field: str) -> None:
    data = tomllib.loads((EXAMPLES / "youbot.toml").read_text()) | patch
    with pytest.raises(InvalidFile) as err:
        parse_config(data, "node.toml")
    assert str(err.value).startswith(f"node.toml: {field}")


def test_ros2_command_with_a_bad_file_gives_one_line(tmp_path: Path) -> None:
    p = tmp_path / "node.toml"
    p.write_text('rate_hz = "fast"\n')
    res = CliRunner().invoke(app, ["ros2", str(p)])
    assert res.exit_code == 2
    assert "rate_hz" in res.output and "Traceback" not in res.output
    res = CliRunner().invoke(app, ["ros2", str(tmp_path / "missing.toml")])
    assert res.exit_code == 2 and "no such file" in res.output


SCENE = BASE_SCENE | {"name": "ros2-ref", "duration": 4.0}


def test_the_reference_loop_holds_each_command_for_a_period_and_follows_the_path() -> None:
    scn = parse_scenario(SCENE, "ros2-ref")
    cfg = parse_config(config_from_scenario(scn, 50.0), "ref")
    loop = NodeInTheLoop(cfg, scn.t_s)
    assert loop.every == 10
    rec = simulate_node_in_process(scn, cfg)
    cmd = rec.robots[0].rec["qdot_cmd"]
    assert np.all(cmd[:10] == 0)  # tick 0's answer is zero, held for a period
    changes = np.flatnonzero(np.any(np.diff(cmd, axis=0) != 0, axis=1)) + 1
    assert len(changes) > 50 and np.all(changes % 10 == 0)
    err = np.linalg.norm(rec.robots[0].rec["x"][:, :2] - rec.robots[0].rec["x_d"][:, :2], axis=1)
    assert err[-1] < 0.02 and err.max() < 0.1


def test_without_rclpy_the_commands_say_how_to_install_it(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    import sys

    from springskin.ros2 import Ros2Unavailable, import_rclpy

    monkeypatch.setitem(sys.modules, "rclpy", None)  # import rclpy now fails
    with pytest.raises(Ros2Unavailable, match=r"pip install 'springskin\[ros2\]'"):
        import_rclpy()
    res = CliRunner().invoke(app, ["ros2-demo", "case1", "--out", str(tmp_path)])
    assert res.exit_code == 2 and "springskin[ros2]" in res.output
    assert "Traceback" not in res.output


def test_the_panda_example_reads_a_multizone_skin_as_zone_images() -> None:
    from springskin.ros2.tick import ControllerTick

    cfg = load_config(EXAMPLES / "panda_tof.toml")
    tick = ControllerTick(cfg.robot, cfg.dt, base_dir=cfg.base_dir, source=cfg.source)
    assert len(tick.skin) == 24 and cfg.base == "joints"
    name = tick.skin.names[3]
    inp = cfg.inputs.of(name)
    assert inp.kind == "zones-image" and inp.n_zones() == 64
    assert inp.topic_of(name, cfg.topics) == f"/skin/{name}/image"
    assert inp.frame_of(name) == f"skin/{name}"
    # the model's own timeout: measurement, a turn of the bus (one 19 ms read), two periods
    assert inp.timeout_or(cfg.stale_after_s) == pytest.approx(1 / 15 + 0.019 + 0.019 + 2 / 15)
    yaml = pytest.importorskip("yaml")
    ctl = yaml.safe_load((EXAMPLES / "panda_controllers.yaml").read_text())
    assert ctl["forward_velocity_controller"]["ros__parameters"]["joints"] == list(tick.joint_names)
    assert ctl["controller_manager"]["ros__parameters"]["update_rate"] == cfg.rate_hz


def test_inputs_overrides_are_validated_and_named() -> None:
    data = tomllib.loads((EXAMPLES / "youbot.toml").read_text())
    data["inputs"] = {"kind": "zones-image", "sensors": {"base_left": {"zero_mm": "maybe"}}}
    with pytest.raises(InvalidFile, match="sensors.base_left.zero_mm"):
        parse_config(data, "bad.toml")
    data["inputs"] = {"kind": "pointcloud", "model": "vl53l9"}
    with pytest.raises(InvalidFile, match="unknown sensor model 'vl53l9'"):
        parse_config(data, "bad.toml")
    data["inputs"] = {"kind": "zones-image", "sensors": {"base_left": {"kind": "range"}}}
    cfg = parse_config(data, "ok.toml")
    assert cfg.inputs.of("base_left").kind == "range"
    assert cfg.inputs.of("base_front").kind == "zones-image"
    assert cfg.inputs.of("base_left").topic_of("base_left", cfg.topics) == "/skin/base_left"


def test_a_robot_description_replaces_the_model(tmp_path) -> None:
    from springskin.ros2.config import with_robot_description

    cfg = load_config(EXAMPLES / "panda_tof.toml")
    urdf = Path(__file__).resolve().parents[1] / "data" / "robots" / "arm2.urdf"
    new = with_robot_description(cfg, urdf)
    assert new.robot.model == str(urdf) and new.robot.skin == cfg.robot.skin
    assert new.source == cfg.source and new.base_dir == cfg.base_dir
    with pytest.raises(InvalidFile, match="no such file"):
        with_robot_description(cfg, tmp_path / "missing.urdf")
