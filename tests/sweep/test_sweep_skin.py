"""The sweep's ``--skin``: every scene on another skin, the scenes' springs and feasibility kept.

Scene 100067 (an arm scene of seed 1: a small sphere crosses the arm) with the VL53L5CX 4x4
zones and the memory: on the scene's own ``full17`` the sphere passes through a sector no zone
sees and hits arm link 4; on the shipped real-sensor skin ``tof87`` the zones see it and the
arm keeps clear, in dynamic mode (the sweep's claims) and kinematic mode (its fast variant).
``sweep.json`` names the skin it ran on; a bad skin fails before any scene runs.
"""

from __future__ import annotations

import json
from functools import cache

import pytest
from typer.testing import CliRunner

from springskin.cli import app
from springskin.errors import SpringskinError
from springskin.sweep.runner import run_scene, run_sweep

#: An arm scene of sweep seed 1 whose obstacle the 4x4 zones of full17 lose (index 67).
SCENE = 100067


@cache
def _run(mode: str, skin: str | None) -> dict:
    out = run_scene(
        SCENE, ["nsb-linear"], dynamic=mode == "dynamic", sensor_model="vl53l5cx-4x4", skin=skin
    )
    return out


@pytest.mark.parametrize("mode", ["dynamic", "kinematic"])
def test_the_real_sensor_skin_sees_what_full17_lets_through(mode):
    own, real = _run(mode, None), _run(mode, "tof87")
    assert own["results"][0]["collisions"] > 0, "full17 no longer leaves this sphere unseen"
    assert real["results"][0]["collisions"] == 0
    assert real["results"][0]["min_clearance_m"] > 0.05
    # the scene is judged as drawn, on its own skin, whatever skin it runs on
    assert real["scene"] == own["scene"]


def test_sweep_json_names_the_skin_and_the_command_line_passes_it(tmp_path):
    args = ["sweep", "--scenes", "1", "--seed", "1", "--controllers", "nsb-linear"]
    args += ["--workers", "1", "--sensor-model", "vl53l5cx-4x4", "--no-memory"]
    res = CliRunner().invoke(app, [*args, "--skin", "tof87", "--out", str(tmp_path / "a")])
    assert res.exit_code == 0, res.output
    assert json.loads((tmp_path / "a" / "sweep.json").read_text())["skin"] == "tof87"
    own = run_sweep(1, 1, ["nsb-linear"], 1, None, tmp_path / "b", sensor_model="vl53l5cx-4x4")
    assert own["skin"] is None


def test_an_unknown_skin_fails_before_any_scene_runs(tmp_path):
    with pytest.raises(SpringskinError, match="no-such-skin"):
        run_sweep(3, 1, ["nsb-linear"], 1, None, tmp_path, skin="no-such-skin")
    assert not (tmp_path / "sweep.json").exists()
    res = CliRunner().invoke(app, ["sweep", "--scenes", "1", "--skin", "no-such-skin"])
    assert res.exit_code == 2
    assert "no-such-skin" in res.output
