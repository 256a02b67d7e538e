"""The collision counter counts: each kind of event is made to happen, on both backends.

Every "no collision" claim rests on ``collisions`` and ``self_collisions`` in metrics.json. These
tests make a self-collision, a robot-obstacle hit and a robot-robot hit happen in small scenes
and check that each is counted with the right kind and geoms, with the compiled contact scan
and with the numpy reference (``SPRINGSKIN_NO_JIT=1``), in kinematic and in dynamic mode.
tests/sim/test_contact_scan.py checks the scan itself on hand-made contact lists.
"""

from __future__ import annotations

import textwrap
from pathlib import Path

import mujoco
import numpy as np
import pytest

from springskin.analysis.metrics import run_metrics
from springskin.sim.runner import Recording, simulate
from springskin.sim.scenario import Scenario, load_scenario
from springskin.sim.world import build_world

#: The arm folded back over the base, the hand pushed into the chassis (inside the joint limits).
ARM_IN_CHASSIS = "[0, 0, 0, 0, 1.5, 2.5, 1.7, 0]"
#: The arm raised out of the way of the base.
ARM_UP = "[0, 0, 0, 0, 1.4, 1.0, 0.5, 0]"


def load(tmp_path: Path, text: str) -> Scenario:
    p = tmp_path / "scene.toml"
    p.write_text(textwrap.dedent(text))
    return load_scenario(p)


def self_collision_scene(tmp_path: Path, mode: str) -> Scenario:
    """A blind robot that stands still with its hand inside its own chassis."""
    return load(
        tmp_path,
        f"""
        name = "hand-in-chassis"
        t_s = 0.01
        duration = 0.3
        mode = "{mode}"
        [sensor_model]
        self_sensing = false
        [[robot]]
        skin = "base8"
        skin_params = {{ enabled = false }}
        initial_q = {ARM_IN_CHASSIS}
        task = "planar"
        [robot.path]
        points = [[0, 0]]
        """,
    )


def obstacle_scene(tmp_path: Path, mode: str) -> Scenario:
    """A blind robot drives into a ball; a box stands aside, never touched."""
    t_s = 0.01 if mode == "kinematic" else 0.005
    return load(
        tmp_path,
        f"""
        name = "blind-into-ball"
        t_s = {t_s}
        duration = 1.5
        mode = "{mode}"
        [sensor_model]
        self_sensing = false
        [[robot]]
        skin = "base8"
        skin_params = {{ enabled = false }}
        initial_q = {ARM_UP}
        task = "planar"
        allow_unfinished_path = true  # the run ends at the crash, before the path does
        [robot.path]
        points = [[0, 0], [1.0, 0]]
        speed = 0.4
        [[obstacle]]
        name = "ball"
        type = "sphere"
        size = [0.2]
        pos = [0.8, 0.05, 0.2]
        [[obstacle]]
        name = "aside"
        type = "box"
        size = [0.2, 0.2, 0.2]
        pos = [0.5, 1.5, 0.2]
        """,
    )


def robots_scene(tmp_path: Path, mode: str) -> Scenario:
    """Two blind robots on one line, b ahead of a, drive into each other."""
    t_s = 0.01 if mode == "kinematic" else 0.005
    robot = """
        [[robot]]
        name = "{name}"
        skin = "base8"
        skin_params = {{ enabled = false }}
        initial_q = [{x0}, 0, 0, 0, 1.4, 1.0, 0.5, 0]
        task = "planar"
        allow_unfinished_path = true  # the run ends at the crash, before the path does
        [robot.path]
        points = [[{x0}, 0], [{x1}, 0]]
        speed = 0.4
        """
    return load(
        tmp_path,
        f"""
        name = "head-on"
        t_s = {t_s}
        duration = 2.0
        mode = "{mode}"
        [sensor_model]
        self_sensing = false
        """
        + robot.format(name="a", x0=0.0, x1=1.0)
        + robot.format(name="b", x0=1.6, x1=0.6),
    )


def touching_pairs(scn: Scenario) -> set[tuple[str, str]]:
    """The geom pairs that touch (distance <= 0) in the scene's initial pose, from MuJoCo."""
    world = build_world(scn)
    m, d = world.model, world.data
    mujoco.mj_forward(m, d)
    n = d.ncon
    return {
        tuple(sorted((world.geom_name(g[0]), world.geom_name(g[1]))))
        for g, x in zip(d.contact.geom[:n], d.contact.dist[:n], strict=True)
        if x <= 0
    }


def events(rec: Recording, robot: int = 0) -> list[tuple[float, str, str, str]]:
    return [(e.t, e.kind, e.geom1, e.geom2) for e in rec.robots[robot].events]


@pytest.mark.parametrize("mode", ["kinematic", "dynamic"])
def test_a_robot_touching_itself_counts_self_collisions(tmp_path, backend, mode) -> None:
    scn = self_collision_scene(tmp_path, mode)
    rec = simulate(scn)
    m = run_metrics(rec)
    assert m["self_collisions"] >= 1
    assert m["collisions"] == 0
    assert m["collision_events"], "the events are listed"
    for ev in m["collision_events"]:
        assert ev["kind"] == "self"
        assert ev["robot_geom"].startswith("youbot/") and ev["other_geom"].startswith("youbot/")
    pairs = {tuple(sorted((e[2], e[3]))) for e in events(rec)}
    assert ("youbot/base_chassis", "youbot/gripper_palm") in pairs


def test_each_touching_pair_of_a_still_robot_is_one_event_at_the_first_step(
    tmp_path, backend
) -> None:
    """Kinematic mode, the robot does not move: the pairs MuJoCo finds touching in the initial
    pose are the events, each exactly once, all at the end of the first physics step."""
    scn = self_collision_scene(tmp_path, "kinematic")
    want = touching_pairs(scn)
    assert len(want) >= 2  # the hand and the fingers are in the chassis
    rec = simulate(scn)
    r = rec.robots[0].rec
    np.testing.assert_array_equal(r["q"], np.broadcast_to(r["q"][0], r["q"].shape))
    got = events(rec)
    assert sorted(tuple(sorted((e[2], e[3]))) for e in got) == sorted(want)
    assert all(e[0] == pytest.approx(scn.t_s) for e in got)
    assert run_metrics(rec)["self_collisions"] == len(want)


@pytest.mark.parametrize("mode", ["kinematic", "dynamic"])
def test_a_robot_hitting_an_obstacle_counts_a_collision_naming_it(tmp_path, backend, mode) -> None:
    scn = obstacle_scene(tmp_path, mode)
    rec = simulate(scn)
    m = run_metrics(rec)
    assert m["collisions"] >= 1
    assert m["self_collisions"] == 0
    assert m["min_clearance_m"] <= 0.0
    for ev in m["collision_events"]:
        assert ev["kind"] == "obstacle"
        assert ev["robot_geom"].startswith("youbot/")
        assert ev["other_geom"] == "ball"
    # the first event falls in the first tick whose clearance is not positive
    clearance, t = rec.robots[0].rec["clearance"], rec.t
    k = int(np.flatnonzero(clearance <= 0.0)[0])
    first = rec.robots[0].events[0].t
    assert t[k] < first <= t[k] + scn.t_s + 1e-9
    assert np.all(np.isnan(clearance[:k]) | (clearance[:k] > 0.0))


def test_a_pair_that_stays_in_contact_is_one_event(tmp_path, backend) -> None:
    """Kinematic mode drives the base straight through the ball: each robot geom that meets it
    starts touching once and stays in contact until it leaves."""
    rec = simulate(obstacle_scene(tmp_path, "kinematic"))
    pairs = [(e[2], e[3]) for e in events(rec)]
    assert len(pairs) == len(set(pairs))
    assert ("youbot/base_chassis", "ball") in pairs


@pytest.mark.parametrize("mode", ["kinematic", "dynamic"])
def test_robots_hitting_each_other_count_a_collision_each(tmp_path, backend, mode) -> None:
    rec = simulate(robots_scene(tmp_path, mode))
    m = run_metrics(rec)
    a, b = m["robots"]
    assert a["collisions"] >= 1 and b["collisions"] >= 1
    assert a["self_collisions"] == 0 and b["self_collisions"] == 0
    assert m["collisions"] == a["collisions"] + b["collisions"]
    for me, other, per in (("a", "b", a), ("b", "a", b)):
        for ev in per["collision_events"]:
            assert ev["kind"] == "robot"
            assert ev["robot_geom"].startswith(f"{me}/")
            assert ev["other_geom"].startswith(f"{other}/")
    # each contact is one event of each robot, at the same time, with the geoms swapped
    seen_by_a = sorted((t, g1, g2) for t, _, g1, g2 in events(rec, 0))
    seen_by_b = sorted((t, g2, g1) for t, _, g1, g2 in events(rec, 1))
    assert seen_by_a == seen_by_b
