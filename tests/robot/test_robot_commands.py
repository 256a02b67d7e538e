"""`springskin skin` and `springskin model` for any robot, shipped or the user's own file."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from typer.testing import CliRunner

from springskin.cli import app
from springskin.robot.resolve import resolve_robot
from springskin.robot.skin import auto_layout, load_skin

runner = CliRunner()


def test_skin_writes_a_layout_that_loads_back(tmp_path: Path, arm2_urdf: Path) -> None:
    out = tmp_path / "arm.toml"
    res = runner.invoke(
        app, ["skin", str(arm2_urdf), "--sensors", "10", "--out", str(out), "--threshold", "0.1"]
    )
    assert res.exit_code == 0, res.output
    rm = resolve_robot(arm2_urdf)
    skin = load_skin(out, rm.info.link_names)
    assert len(skin) == 10 and set(skin.links) == {"link1", "link2"}  # base is not moving
    assert np.all(skin.threshold == 0.1) and np.all(skin.rest_length == 0.3)
    want = auto_layout(rm.model, ("link1", "link2"), 10, rest_length=0.3, threshold=0.1, range=0.5)
    assert np.allclose(skin.positions, want.positions, atol=1e-6)
    assert np.allclose(skin.normals, want.normals, atol=1e-6)
    assert out.with_suffix(".png").stat().st_size > 10_000


def test_skin_for_a_shipped_robot_and_bad_counts(tmp_path: Path) -> None:
    res = runner.invoke(
        app, ["skin", "panda", "--sensors", "16", "--out", str(tmp_path / "p.toml")]
    )
    assert res.exit_code == 0 and "panda: 16 sensors" in res.output
    res = runner.invoke(app, ["skin", "panda", "--sensors", "0"])
    assert res.exit_code != 0 and "--sensors" in res.output
    res = runner.invoke(app, ["skin", "no-such-robot"])
    assert res.exit_code != 0 and "unknown robot" in res.output


def test_model_works_for_a_robot_file(tmp_path: Path, arm3_xml: Path) -> None:
    res = runner.invoke(app, ["model", str(arm3_xml), "--out", str(tmp_path), "--q", "0,0.5,0.5"])
    assert res.exit_code == 0, res.output
    assert "arm3: 3 joints" in res.output and "controlled frame 'tool'" in res.output
    assert (tmp_path / "arm3_auto24.png").exists()
    res = runner.invoke(app, ["model", str(arm3_xml), "--out", str(tmp_path), "--q", "0,1"])
    assert res.exit_code != 0 and "expected 3 values" in res.output


def test_skin_coverage_prints_the_zones_table_and_draws_the_blind_points(tmp_path: Path) -> None:
    out = tmp_path / "f17.toml"
    res = runner.invoke(
        app,
        ["skin", "youbot", "--sensor-model", "vl53l5cx-8x8", "--skin", "full17", "--shell",
         "0.1", "--out", str(out)],
        terminal_width=120,
    )  # fmt: skip
    assert res.exit_code == 0, res.output
    assert "widest blind" in res.output and "gripper" in res.output
    assert (tmp_path / "f17_vl53l5cx-8x8_coverage.png").stat().st_size > 10_000


def test_skin_for_zones_lays_out_tilted_sensors_that_load_back(tmp_path: Path, arm2_urdf: Path):
    out = tmp_path / "arm.toml"
    res = runner.invoke(
        app,
        ["skin", str(arm2_urdf), "--sensors", "4", "--sensor-model", "vl53l7cx-8x8", "--out",
         str(out), "--coverage", "--candidates", "40"],
        terminal_width=120,
    )  # fmt: skip
    assert res.exit_code == 0, res.output
    rm = resolve_robot(arm2_urdf)
    skin = load_skin(out, rm.info.link_names)
    assert len(skin) == 4 and skin.name == "tof4"
    assert "--sensor-model vl53l7cx-8x8" in out.read_text().splitlines()[0]
    assert "seen" in res.output


def test_skin_coverage_needs_a_time_of_flight_model() -> None:
    res = runner.invoke(app, ["skin", "youbot", "--coverage"])
    assert res.exit_code == 2 and "--coverage" in res.output
    res = runner.invoke(app, ["skin", "youbot", "--sensor-model", "vl53l9"])
    assert res.exit_code == 2 and "vl53l5cx-8x8" in res.output
