"""The verdict: a run that went badly says so, from its metrics alone."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from springskin.analysis.metrics import run_metrics
from springskin.analysis.verdict import verdict
from springskin.errors import InvalidFile
from springskin.robot.skin import read_toml
from springskin.sim.runner import simulate
from springskin.sim.scenario import Scenario, load_scenario, parse_scenario

GOOD = {
    "collisions": 0,
    "self_collisions": 0,
    "joint_limit_violations": 0,
    "final_error_m": 0.004,
    "goal_tolerance_m": 0.02,
}


def test_a_clean_run_passes_and_says_why() -> None:
    v = verdict(GOOD)
    assert v.ok
    assert v.line() == (
        "OK: no collisions, no self-collisions, no joint-limit violations, "
        "goal reached (final error 0.4 cm)"
    )


def test_each_failure_is_named_with_its_number() -> None:
    bad = GOOD | {"collisions": 30, "joint_limit_violations": 29907, "final_error_m": 0.075}
    v = verdict(bad)
    assert not v.ok
    assert [c.key for c in v.failed] == ["collisions", "joint_limit_violations", "final_error_m"]
    line = v.line()
    assert line.startswith("FAILED: 30 collisions, no self-collisions, 29907 joint-limit")
    assert "goal missed by 7.5 cm (tolerance 2.0 cm)" in line


def test_one_self_collision_fails_alone() -> None:
    v = verdict(GOOD | {"self_collisions": 1})
    assert [c.text for c in v.failed] == ["1 self-collision"]


def test_the_goal_tolerance_comes_from_the_metrics_or_the_caller() -> None:
    m = GOOD | {"final_error_m": 0.03}
    assert not verdict(m).ok
    assert verdict(m | {"goal_tolerance_m": 0.05}).ok
    assert verdict(m, goal_tolerance_m=0.05).ok


def test_missing_metrics_are_not_judged() -> None:
    v = verdict({"collisions": 0})
    assert v.ok
    assert "not recorded" in v.line()


# --- what the verdict says, from metrics: in time, out of reach, held, how deep -------------


def test_a_path_that_outlasts_the_run_is_not_reached_whatever_the_error() -> None:
    v = verdict(GOOD | {"path_end_s": 120.0, "duration_s": 20.0})
    assert not v.ok
    assert v.failed[0].text.startswith(
        "goal not reached in time: the path needs 120 s, the run 20 s"
    )
    assert verdict(GOOD | {"path_end_s": 20.0, "duration_s": 20.0}).ok


def test_a_missed_goal_says_why() -> None:
    far = GOOD | {"final_error_m": 0.443}
    assert "outside reach by 31.0 cm" in verdict(far | {"reach_gap_m": 0.31}).line()
    held = verdict(far | {"reach_gap_m": 0.0, "final_compressed": ["a", "b"], "final_lambda": 1})
    assert "held by the springs of a, b at λ = 1.00" in held.line()
    assert "outside reach" not in held.line()
    idle = verdict(far | {"reach_gap_m": 0.0, "final_compressed": [], "final_lambda": 0.0})
    assert "within reach and no spring compressed" in idle.line()
    body = verdict(far | {"reach_gap_m": 0.0, "final_compressed": [], "final_lambda": 0.7})
    assert "held by the whole-body springs at λ = 0.70" in body.line()  # the memory's rows


def test_limit_violations_give_their_depth_and_joint() -> None:
    m = GOOD | {
        "joint_limit_violations": 12,
        "joint_limit_depth": 0.009,
        "joint_limit_joint": "arm_joint_2",
        "joint_limit_unit": "rad",
    }
    assert "12 joint-limit violations (deepest 9.0 mrad past arm_joint_2's limit)" in (
        verdict(m).line()
    )
    slide = m | {"joint_limit_depth": 0.004, "joint_limit_joint": "x", "joint_limit_unit": "m"}
    assert "(deepest 0.4 cm past x's limit)" in verdict(slide).line()


# --- the same, end to end: scenarios under tests/data/verdict, in both modes ----------------

VERDICT_SCENES = Path(__file__).parent / "data" / "verdict"


def _scene(name: str, mode: str, **change: Any) -> Scenario:
    p = VERDICT_SCENES / f"{name}.toml"
    data = read_toml(p) | {"mode": mode}
    robot = change.pop("robot", {})
    data |= change
    data["robot"][0] |= robot
    return parse_scenario(data, str(p), p.parent)


def test_a_path_longer_than_the_run_is_refused_at_load_with_the_time_it_needs() -> None:
    with pytest.raises(InvalidFile) as err:
        load_scenario(VERDICT_SCENES / "long-path.toml")
    msg = str(err.value)
    assert "robot[0] ('youbot').path" in msg
    assert "the path needs 120 s (30 m at 0.25 m/s) but duration is 20 s" in msg
    assert "allow_unfinished_path = true" in msg


@pytest.mark.parametrize("mode", ["dynamic", "kinematic"])
def test_an_unfinished_path_run_anyway_fails_not_in_time(mode: str) -> None:
    m = run_metrics(
        simulate(_scene("long-path", mode, duration=3.0, robot={"allow_unfinished_path": True}))
    )
    v = verdict(m)
    assert not v.ok
    assert v.failed[0].text.startswith("goal not reached in time: the path needs 120 s")
    # the error is to the goal, 30 m away, not to the planned point of the last tick
    assert m["final_error_m"] > 29.0


@pytest.mark.parametrize("mode", ["dynamic", "kinematic"])
def test_an_unreachable_goal_says_by_how_much(mode: str) -> None:
    m = run_metrics(simulate(_scene("unreachable", mode)))
    text = verdict(m).failed[-1].text
    assert "outside reach by" in text
    # the hand is stretched towards the goal: nearly all of the miss is the reach gap
    assert 0.5 < m["reach_gap_m"] <= m["final_error_m"] + 1e-9
    assert m["reach_gap_m"] > 0.95 * m["final_error_m"]


@pytest.mark.parametrize("mode", ["dynamic", "kinematic"])
def test_a_goal_behind_a_wall_is_held_by_named_springs(mode: str) -> None:
    m = run_metrics(simulate(_scene("held", mode)))
    assert m["collisions"] == 0
    text = verdict(m).failed[-1].text
    assert "goal missed by" in text and "held by the springs of base_front" in text
    assert "outside reach" not in text
    assert m["reach_gap_m"] == pytest.approx(0.0, abs=1e-6)
    assert m["final_lambda"] > 0.5


@pytest.mark.parametrize("mode", ["dynamic", "kinematic"])
def test_a_start_past_a_limit_is_reported_with_its_depth(mode: str) -> None:
    m = run_metrics(simulate(_scene("outside-limits", mode)))
    assert m["joint_limit_violations"] >= 1
    assert m["joint_limit_joint"] == "arm_joint_3"
    assert m["joint_limit_depth"] == pytest.approx(0.05, abs=2e-3)
    assert "deepest 50.0 mrad past arm_joint_3's limit" in verdict(m).line()
