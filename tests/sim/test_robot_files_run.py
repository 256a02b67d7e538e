"""Robots as ROS packages and Menagerie publish them, run in scenes (dynamic and kinematic).

The robot files are written by ``tests/ros_robots.py`` into each test's tmp folder.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from ros_robots import write_menagerie, write_ros_package
from springskin.analysis.metrics import run_metrics
from springskin.control.types import Command
from springskin.errors import InvalidFile
from springskin.robot.collision import acm_path
from springskin.robot.resolve import RobotFileWarning
from springskin.sim.runner import Simulation
from springskin.sim.scenario import load_scenario

pytestmark = pytest.mark.filterwarnings("ignore::springskin.robot.resolve.RobotFileWarning")

ARM = '["shoulder_pan", "shoulder_lift", "elbow", "forearm_roll", "wrist_pitch", "wrist_roll"]'

#: The ROS arm holds its tool on a short path while a ball is thrown across its forearm.
BALL = """name = "rosarm-ball"
story = "a ball thrown across the forearm of a ROS-packaged arm"
t_s = 0.002
duration = 10.0
[sensor_model]
self_sensing = false
[[robot]]
name = "arm"
model = "{model}"
skin = "auto:24"
{springs}joints = {joints}
initial_q = {q0}
initial_ik = true
controller = "nsb-linear"
task = "position"
{gains}[robot.path]
points = {points}
speed = 0.1
[[obstacle]]
name = "ball"
type = "sphere"
size = [0.04]
pos = {ball0}
[obstacle.motion]
waypoints = [{ball1}]
speed = 0.2
start_time = 0.2
"""


@pytest.fixture(autouse=True)
def _cache(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("SPRINGSKIN_CACHE_DIR", str(tmp_path / "cache"))


def _run(scene: Path, mode: str, duration: float | None = None):  # noqa: ANN202
    sim = Simulation(load_scenario(scene), kinematic=mode == "kinematic", duration=duration)
    rec = sim.run()
    return rec, run_metrics(rec)


def _forearm_distance(rec, ball0, ball1) -> float:  # noqa: ANN001
    """The ball's closest approach to the forearm's sensors [m] had the arm not moved."""
    r = rec.robots[0]
    on = [k for k, lk in enumerate(r.skin.links) if lk == "forearm_link"]
    p0 = r.rec["sensor_pos"][0][on]
    a, b = np.asarray(ball0), np.asarray(ball1)
    s = np.clip(((p0 - a) @ (b - a)) / ((b - a) @ (b - a)), 0, 1)
    return float(np.min(np.linalg.norm(a + s[:, None] * (b - a) - p0, axis=1)))


#: The defaults (the skin's springs, gamma_o = 1), and the springs and gain set for the scene.
SETTINGS = {
    "defaults": ("", "", 0.0),
    "tuned": (
        "skin_params = { rest_length = 0.25, threshold = 0.15, range = 0.5 }\n",
        "params = { gamma_o = 4.0 }\n",
        0.02,
    ),
}


@pytest.mark.parametrize("settings", list(SETTINGS))
@pytest.mark.parametrize("mode", ["dynamic", "kinematic"])
def test_a_ros_package_arm_avoids_a_ball_thrown_at_its_forearm(
    tmp_path: Path, mode: str, settings: str
) -> None:
    write_ros_package(tmp_path / "ws")
    scene = tmp_path / "ball.toml"
    ball0, ball1 = [0.36, -0.7, 0.93], [0.36, 1.3, 0.93]
    springs, gains, clearance = SETTINGS[settings]
    scene.write_text(
        BALL.format(
            springs=springs,
            gains=gains,
            model="ws/src/rosarm_description/urdf/rosarm.urdf",
            joints=ARM,
            q0="[0.0, 0.6, 0.9, 0.0, 0.5, 0.0]",
            points="[[0.62, 0.0, 0.8], [0.6, 0.15, 0.8]]",
            ball0=ball0,
            ball1=ball1,
        )
    )
    rec, m = _run(scene, mode)
    # the ball's line passes through the forearm where the arm starts: without avoidance it hits
    assert _forearm_distance(rec, ball0, ball1) < 0.04 + 0.01
    assert m["collisions"] == 0 and m["self_collisions"] == 0, m["collision_events"]
    assert m["min_clearance_m"] > clearance  # the defaults graze it (5 mm), the tuned 4.7 cm
    assert m["final_error_m"] < 0.005  # the goal reached once the ball has gone by
    assert rec.robots[0].joint_names == tuple(ARM.strip("[]").replace('"', "").split(", "))


@pytest.mark.parametrize("mode", ["dynamic", "kinematic"])
@pytest.mark.parametrize(
    ("model", "box_y"),
    [("ws/src/rosarm_description/urdf/rosarm.urdf", 0.05), ("rosarm_mj/rosarm.xml", 0.15)],
    ids=["urdf", "mjcf"],
)
def test_a_fixed_base_robot_with_a_planar_base_drives_round_a_box(
    tmp_path: Path, mode: str, model: str, box_y: float
) -> None:
    write_ros_package(tmp_path / "ws")
    write_menagerie(tmp_path)
    scene = tmp_path / "planar.toml"
    scene.write_text(
        """name = "rosarm-planar"
story = "a fixed-base URDF on a planar base drives round a box to its goal"
t_s = 0.002
duration = 11.0
[sensor_model]
self_sensing = false
[[robot]]
name = "mm"
model = "ws/src/rosarm_description/urdf/rosarm.urdf"
base = "planar"
joints = ["base_x", "base_y", "base_yaw"]
locked = { shoulder_lift = 0.3, elbow = 1.2 }
skin = "auto:32"
skin_params = { rest_length = 0.4, threshold = 0.25, range = 0.6 }
controller = "nsb-linear"
task = "planar"
[robot.path]
points = [[0.0, 0.0], [2.0, 0.0]]
speed = 0.3
[[obstacle]]
name = "box"
type = "box"
size = [0.1, 0.1, 0.4]
pos = [1.0, 0.05, 0.4]
""".replace("ws/src/rosarm_description/urdf/rosarm.urdf", model).replace(
            "0.05, 0.4]", f"{box_y}, 0.4]"
        )
    )
    rec, m = _run(scene, mode)
    run = rec.robots[0]
    assert run.joint_names == ("base_x", "base_y", "base_yaw")
    assert m["collisions"] == 0 and m["min_clearance_m"] > 0.05
    assert m["final_error_m"] < 0.01
    q = run.rec["q"]
    # it went round: the base left the straight line by more than the box's half width
    assert np.max(np.abs(q[:, 1])) > 0.15 and q[-1, 0] == pytest.approx(2.0, abs=0.01)
    # and stayed within its own speed limits (0.8 m/s, 0.8 m/s, 1 rad/s)
    assert np.all(np.abs(run.rec["qdot_cmd"]) <= np.array([0.8, 0.8, 1.0]) + 1e-9)


SELF = """name = "rosarm-self"
story = "{story}"
t_s = 0.002
duration = {duration}
mode = "{mode}"
[sensor_model]
self_sensing = false
[[robot]]
name = "arm"
model = "ws/src/rosarm_description/urdf/rosarm.urdf"
skin = "auto:8"
joints = {joints}
initial_q = {q0}
controller = "nsb-linear"
task = "position"
allow_unfinished_path = true
[robot.path]
points = {points}
speed = 0.2
"""


@pytest.mark.parametrize("mode", ["dynamic", "kinematic"])
def test_pairs_that_touch_by_construction_are_not_self_collisions(
    tmp_path: Path, mode: str
) -> None:
    urdf = write_ros_package(tmp_path / "ws")
    scene = tmp_path / "still.toml"
    scene.write_text(
        SELF.format(
            story="the arm moves a little; its forearm mesh reaches into the upper arm",
            duration=1.0,
            mode=mode,
            joints=ARM,
            q0="[0.0, 0.3, 0.6, 0.0, 0.3, 0.0]",
            points="[[0.55, 0.0, 1.1], [0.5, 0.1, 1.1]]",
        )
    )
    rec, m = _run(scene, mode)
    assert m["self_collisions"] == 0, m["collision_events"]
    # the same run with a matrix that allows nothing counts that pair: the test can fail
    acm_path(urdf).write_text("samples = 0\nseed = 0\n")
    rec, m = _run(scene, mode)
    pairs = {frozenset((e["robot_geom"], e["other_geom"])) for e in m["collision_events"]}
    assert frozenset(("upper_arm_link", "forearm_link")) in pairs  # a link and its grandchild
    # the shoulder ball sits in the torso's top (a child of the world-fixed torso: MuJoCo's
    # parent filter does not cover it); nothing else touches
    assert pairs <= {
        frozenset(("upper_arm_link", "forearm_link")),
        frozenset(("shoulder_link", "torso_link")),
    }


@pytest.mark.parametrize("mode", ["dynamic", "kinematic"])
def test_the_arm_folded_into_the_torso_is_still_a_self_collision(tmp_path: Path, mode: str) -> None:
    write_ros_package(tmp_path / "ws")
    scene = tmp_path / "fold.toml"
    scene.write_text(
        SELF.format(
            story="the tool is sent into the torso: the arm folds into it",
            duration=4.0,
            mode=mode,
            joints=ARM,
            q0="[0.0, 0.3, 0.6, 0.0, 0.3, 0.0]",
            points="[[0.5, 0.0, 0.9], [0.0, 0.0, 0.5]]",
        )
    )
    rec, m = _run(scene, mode)
    ev = rec.robots[0].events
    assert m["self_collisions"] >= 1
    hits = {e.geom1 for e in ev if e.kind == "self"} | {e.geom2 for e in ev if e.kind == "self"}
    assert "torso_link" in hits  # named by link, not geomN
    assert m["collision_events_total"] == len(ev)


@pytest.mark.parametrize("mode", ["dynamic", "kinematic"])
def test_a_menagerie_style_mjcf_avoids_a_ball_at_its_forearm(tmp_path: Path, mode: str) -> None:
    write_menagerie(tmp_path)
    scene = tmp_path / "mj.toml"
    ball0, ball1 = [0.16, -0.7, 0.5], [0.16, 1.3, 0.5]
    scene.write_text(
        BALL.format(
            springs=SETTINGS["tuned"][0],
            gains=SETTINGS["tuned"][1],
            model="rosarm_mj/rosarm.xml",
            joints='["shoulder_pan", "shoulder_lift", "elbow", "wrist_pitch"]',
            q0="[0.0, 0.4, 1.0, 0.5]",
            points="[[0.4, 0.0, 0.4], [0.38, 0.1, 0.4]]",
            ball0=ball0,
            ball1=ball1,
        )
    )
    rec, m = _run(scene, mode)
    assert _forearm_distance(rec, ball0, ball1) < 0.04 + 0.01
    assert m["collisions"] == 0 and m["self_collisions"] == 0, m["collision_events"]
    assert m["final_error_m"] < 0.005


def test_self_seen_at_rest_and_contacts_at_the_start_are_reported_at_load(tmp_path: Path) -> None:
    urdf = write_ros_package(tmp_path / "ws")
    scene = tmp_path / "rest.toml"
    text = SELF.format(
        story="the wrist sees the upper arm at rest",
        duration=0.1,
        mode="kinematic",
        joints=ARM,
        q0="[0.0, 0.45, 1.35, 0.0, 0.9, 0.0]",
        points="[[0.55, 0.0, 0.7]]",
    )
    scene.write_text(text.replace("self_sensing = false", "self_sensing = true"))
    with pytest.warns(RobotFileWarning, match=r"sensors see its own body within their rest"):
        Simulation(load_scenario(scene))
    acm_path(urdf).write_text("samples = 0\nseed = 0\n")  # nothing allowed
    with pytest.warns(RobotFileWarning, match=r"in contact at t = 0.*upper_arm_link"):
        Simulation(load_scenario(scene))


@pytest.mark.parametrize("mode", ["dynamic", "kinematic"])
def test_a_mimic_finger_follows_its_driven_leader_in_the_simulation(
    tmp_path: Path, mode: str
) -> None:
    write_ros_package(tmp_path / "ws")
    scene = tmp_path / "grip.toml"
    joints = ARM[:-1] + ', "finger_l"]'
    scene.write_text(
        SELF.format(
            story="the gripper's left finger is driven, the right one mimics it",
            duration=0.4,
            mode=mode,
            joints=joints,
            q0="[0.0, 0.3, 0.6, 0.0, 0.3, 0.0, 0.03]",
            points="[[0.55, 0.0, 1.1]]",
        )
    )
    sim = Simulation(load_scenario(scene), kinematic=mode == "kinematic")
    ctl = sim.runs[0].ctl
    inner = ctl.controller

    class CloseGripper:  # the control law's command, and the gripper closing at 5 cm/s
        def step(self, inp):  # noqa: ANN001, ANN202
            cmd = inner.step(inp)
            qdot = cmd.qdot.copy()
            qdot[-1] = -0.05
            return Command(qdot, cmd.diagnostics)

    ctl.use_controller(CloseGripper())
    sim.run()
    m, d = sim.world.model, sim.world.data
    fl, fr = (d.qpos[m.jnt_qposadr[m.joint(f"arm/{j}").id]] for j in ("finger_l", "finger_r"))
    assert fl == pytest.approx(0.03 - 0.05 * 0.4, abs=3e-3)  # the leader closed
    assert fr == pytest.approx(fl, abs=1e-3)  # and the follower with it


def test_mimic_joints_between_driven_ones_are_refused_by_the_simulator_with_advice(
    tmp_path: Path,
) -> None:
    inertial = (
        '<inertial><mass value="0.1"/><inertia ixx="1e-4" iyy="1e-4" izz="1e-4" ixy="0" '
        'ixz="0" iyz="0"/></inertial>'
    )

    def link(name: str) -> str:
        box = '<collision><geometry><box size="0.04 0.04 0.04"/></geometry></collision>'
        return f'<link name="{name}">{box}{inertial}</link>'

    def joint(name: str, parent: str, child: str, xyz: str, extra: str = "") -> str:
        return (
            f'<joint name="{name}" type="revolute"><parent link="{parent}"/>'
            f'<child link="{child}"/><origin xyz="{xyz}"/><axis xyz="0 0 1"/>'
            f'<limit lower="-1" upper="1" velocity="1" effort="1"/>{extra}</joint>'
        )

    (tmp_path / "hand.urdf").write_text(
        '<robot name="hand">'
        + "".join(link(n) for n in ("base", "l1", "fa", "fb", "l2"))
        + joint("j1", "base", "l1", "0 0 0.1")
        + joint("fa", "l1", "fa", "0.05 0 0.1")
        + joint("fb", "l1", "fb", "-0.05 0 0.1", '<mimic joint="fa"/>')
        + joint("j2", "l1", "l2", "0 0 0.3")
        + "</robot>"
    )
    scene = tmp_path / "hand.toml"
    scene.write_text(
        'name = "hand"\nstory = "a mimic finger between driven joints"\nt_s = 0.002\n'
        'duration = 0.1\n[[robot]]\nname = "h"\nmodel = "hand.urdf"\nskin = "auto:4"\n'
        'task = "position"\nallow_unfinished_path = true\n[robot.path]\n'
        "points = [[0.0, 0.0, 0.4]]\n"
    )
    with pytest.raises(InvalidFile, match=r"robot\[0\] \('h'\)\.joints.*fb.*lock them"):
        Simulation(load_scenario(scene))
    scene.write_text(
        scene.read_text().replace('skin = "auto:4"', 'skin = "auto:4"\njoints = ["j1", "j2"]')
    )
    Simulation(load_scenario(scene)).run()  # the finger locked: it runs
