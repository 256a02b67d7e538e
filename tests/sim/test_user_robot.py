"""A scenario with the user's own robot file (MJCF or URDF, not shipped) and an auto skin."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from springskin.cli import app
from springskin.errors import InvalidFile
from springskin.sim.runner import Simulation
from springskin.sim.scenario import load_scenario

runner = CliRunner()

SCENE = """
name = "my-arm"
story = "A user's arm moving its tool along a line"
t_s = 0.002
duration = 3.0
figures = ["paths3d", "error", "joints"]
[[robot]]
name = "arm"
model = "robots/{file}"
frame = "tool"
skin = "auto:24"
skin_params = {{ rest_length = 0.25, threshold = 0.12, range = 0.5 }}
initial_q = {q0}
initial_ik = true
controller = "nsb-linear"
task = "position"
[robot.path]
points = {points}
speed = 0.25
[[obstacle]]
name = "ball"
type = "sphere"
size = [0.06]
pos = [0.35, 0.3, 0.55]
"""


def _scene(tmp_path: Path, robot: Path, q0: str, points: str) -> Path:
    (tmp_path / "robots").mkdir()
    shutil.copy(robot, tmp_path / "robots" / robot.name)
    p = tmp_path / "scene.toml"
    p.write_text(SCENE.format(file=robot.name, q0=q0, points=points))
    return p


def test_a_user_mjcf_runs_end_to_end(tmp_path: Path, arm3_xml: Path) -> None:
    scene = _scene(tmp_path, arm3_xml, "[0, 0.3, 0.5]", "[[0.45, 0.0, 0.5], [0.0, 0.45, 0.5]]")
    out = tmp_path / "out"
    res = runner.invoke(app, ["run", str(scene), "--out", str(out)])
    assert res.exit_code == 0, res.output
    m = json.loads((out / "metrics.json").read_text())
    assert m["collisions"] == 0 and m["self_collisions"] == 0
    assert m["final_error_m"] < 0.01  # the tool reaches the end of its path
    assert m["path_max_error_m"] < 0.05
    z = np.load(out / "trajectory.npz")
    assert z["arm/q"].shape == (1500, 3) and z["arm/distance"].shape == (1500, 24)
    assert (out / "report.html").exists()


def test_a_user_urdf_runs(tmp_path: Path, arm2_urdf: Path) -> None:
    scene = _scene(tmp_path, arm2_urdf, "[0, 0.3]", "[[0.3, 0.0, 0.5], [0.0, 0.3, 0.5]]")
    rec = Simulation(load_scenario(scene), kinematic=True, duration=1.0).run()
    run = rec.robots[0]
    assert run.kin.info.joint_names == ("j1", "j2") and run.frame == "tool"
    assert np.allclose(run.ctl.limits.qdot_max, [1.2, 1.7])  # from the URDF
    # the generated servos track the command
    assert np.abs(run.rec["qdot_cmd"]).max() > 0.1


@pytest.mark.parametrize(
    ("edit", "field"),
    [
        (('model = "robots/arm3.xml"', 'model = "robots/none.xml"'), "no such robot file"),
        (('frame = "tool"', 'frame = "hand"'), r"robot\[0\] \('arm'\)\.frame"),
        (('skin = "auto:24"', 'skin = "auto:many"'), r"robot\[0\]\.skin"),
    ],
)
def test_bad_robot_fields_name_the_field(
    tmp_path: Path, arm3_xml: Path, edit: tuple[str, str], field: str
) -> None:
    scene = _scene(tmp_path, arm3_xml, "[0, 0.3, 0.5]", "[[0.45, 0.0, 0.5]]")
    scene.write_text(scene.read_text().replace(*edit))
    with pytest.raises(InvalidFile, match=field):
        Simulation(load_scenario(scene))
    res = runner.invoke(app, ["run", str(scene), "--out", str(tmp_path / "o")])
    assert res.exit_code != 0 and "Traceback" not in res.output
