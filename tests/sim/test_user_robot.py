"""A scenario with the user's own robot file (MJCF or URDF, not shipped) and an auto skin."""

from __future__ import annotations

import json
import shutil
import struct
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
    sim = Simulation(load_scenario(scene), kinematic=True, duration=1.0)
    rec = sim.run()
    run = rec.robots[0]
    assert run.joint_names == ("j1", "j2") and run.frame == "tool"
    assert np.allclose(sim.runs[0].ctl.limits.qdot_max, [1.2, 1.7])  # from the URDF
    # the generated servos track the command
    assert np.abs(run.rec["qdot_cmd"]).max() > 0.1


@pytest.mark.parametrize(
    ("edit", "field"),
    [
        (('model = "robots/arm3.xml"', 'model = "robots/none.xml"'), "no such robot file"),
        (('frame = "tool"', 'frame = "hand"'), r"robot\[0\] \('arm'\)\.frame"),
        (('skin = "auto:24"', 'skin = "auto:many"'), r"robot\[0\] \('arm'\)\.skin: expected"),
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


def _cube_stl(path: Path, half: float) -> None:
    v = (np.array([[i & 1, (i >> 1) & 1, (i >> 2) & 1] for i in range(8)], float) * 2 - 1) * half
    faces = [(0, 2, 1), (1, 2, 3), (4, 5, 6), (5, 7, 6), (0, 1, 4), (1, 5, 4)]
    faces += [(2, 6, 3), (3, 6, 7), (0, 4, 2), (2, 4, 6), (1, 3, 5), (3, 7, 5)]
    with path.open("wb") as fh:
        fh.write(b"\0" * 80 + struct.pack("<I", len(faces)))
        for a, b, c in faces:
            n = np.cross(v[b] - v[a], v[c] - v[a])
            fh.write(struct.pack("<12fH", *(n / np.linalg.norm(n)), *v[a], *v[b], *v[c], 0))


def test_a_urdf_with_a_mesh_relative_to_the_file(tmp_path: Path) -> None:
    (tmp_path / "robot" / "meshes").mkdir(parents=True)
    _cube_stl(tmp_path / "robot" / "meshes" / "box.stl", 0.05)
    inertia = 'ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"'
    inertial = f'<inertial><mass value="1"/><inertia {inertia}/></inertial>'
    (tmp_path / "robot" / "arm.urdf").write_text(
        f"""<robot name="mesh_arm">
  <link name="base"><collision><geometry><box size="0.1 0.1 0.1"/></geometry></collision>
    {inertial}</link>
  <link name="arm"><collision><origin xyz="0.2 0 0"/>
    <geometry><mesh filename="meshes/box.stl"/></geometry></collision>{inertial}</link>
  <joint name="j" type="revolute"><parent link="base"/><child link="arm"/>
    <origin xyz="0 0 0.2"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" velocity="1" effort="1"/></joint>
</robot>"""
    )
    scene = tmp_path / "scene.toml"
    scene.write_text(
        """name = "mesh"
story = "a robot with a mesh link"
t_s = 0.002
duration = 1.0
mode = "kinematic"
[sensor_model]
fov_deg = 360.0
[[robot]]
model = "robot/arm.urdf"
skin = "auto:6"
task = "position"
[robot.path]
points = [[0.0, 0.2, 0.2]]
[[obstacle]]
name = "ball"
type = "sphere"
size = [0.05]
pos = [0.2, 0.2, 0.2]
"""
    )
    rec = Simulation(load_scenario(scene)).run()
    run = rec.robots[0]
    assert set(run.skin.links) == {"arm"}  # sensors on the mesh's bounding box
    seen = np.isfinite(run.rec["distance"]).any()
    assert seen and np.nanmin(run.rec["clearance"]) > 0
