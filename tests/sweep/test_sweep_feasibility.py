"""The infeasibility rule on hand-made scenes."""

from __future__ import annotations

import copy
from typing import Any

import numpy as np
import pytest

from springskin.errors import InvalidName, SpringskinError
from springskin.robot.model import robot_info
from springskin.robot.skin import preset
from springskin.scenes.feasibility import coverage_gaps, flee_speed
from springskin.scenes.feasibility import scenario_feasibility as feasibility
from springskin.sim.scenario import parse_scenario, resolve_scenario

BASE: dict[str, Any] = {
    "name": "hand",
    "t_s": 0.01,
    "duration": 8.0,
    "mode": "kinematic",
    "sensor_model": {"fov_deg": 360.0, "self_sensing": False},
    "robot": [
        {
            "skin": "base8",
            "skin_params": {"rest_length": 0.9, "threshold": 0.4, "range": 1.0},
            "task": "planar",
            "params": {"gamma_o": 1.0, "gamma_g": 2.0},
            "path": {"points": [[0.0, 0.0], [2.0, 0.0]], "speed": 0.4},
        }
    ],
    "obstacle": [],
}
# The base8 sensors on a side lie 0.29 m apart: a contact between them is 0.145 m from both.
BASE8_FLEE = (0.9 - 0.145) / 2


def scene(*obstacles: dict[str, Any], **robot: Any) -> Any:
    d = copy.deepcopy(BASE)
    d["obstacle"] = list(obstacles)
    d["robot"][0].update(robot)
    return parse_scenario(d, "hand-made")


def sphere(pos: list[float], r: float = 0.15, **extra: Any) -> dict[str, Any]:
    return {"name": f"s{len(str(pos))}{r}", "type": "sphere", "size": [r], "pos": pos, **extra}


def test_benign_scene_is_feasible() -> None:
    f = feasibility(scene(sphere([1.0, 0.6, 0.15])))
    assert f.feasible and f.reasons == ()
    assert f.flee_speed_mps == pytest.approx(BASE8_FLEE)
    assert f.goal_clearance_m == pytest.approx(np.hypot(1.0, 0.6) - 0.15, abs=0.01)
    assert f.goal_margin_m == 0.9


def test_sphere_parked_on_the_goal_is_infeasible() -> None:
    f = feasibility(scene(sphere([2.3, 0.0, 0.15])))
    assert not f.feasible
    assert len(f.reasons) == 1 and f.reasons[0].startswith("(i)")


def test_mover_that_ends_on_the_goal_is_infeasible_and_one_that_passes_is_not() -> None:
    parks = sphere([2.0, -2.0, 0.15], motion={"waypoints": [[2.0, 0.2, 0.15]], "speed": 0.3})
    passes = sphere([2.0, -1.0, 0.15], motion={"waypoints": [[2.0, 4.0, 0.15]], "speed": 0.3})
    assert feasibility(scene(parks)).reasons[0].startswith("(i)")
    assert feasibility(scene(passes)).feasible


def walker(x: float, speed: float) -> dict[str, Any]:
    """A person (cylinder, radius 0.25 m) walking head-on down the x axis from ``x``."""
    return {
        "name": "person",
        "type": "cylinder",
        "size": [0.25, 0.85],
        "pos": [x, 0.0, 0.85],
        "motion": {"waypoints": [[-6.0, 0.0, 0.85]], "speed": speed, "start_time": 0.5},
    }


def test_a_ball_faster_than_the_springs_flee_is_feasible_when_the_base_can_step_aside() -> None:
    # the springs' flee speed is 0.38 m/s; a ball crossing the path at 0.5 m/s is seen from
    # 1 m and the base drives out of its way at up to 0.8 m/s (the rule before this one,
    # obstacle speed against flee speed, called it infeasible)
    fast = sphere([1.0, -3.0, 0.15], motion={"waypoints": [[1.0, 3.0, 0.15]], "speed": 0.5})
    f = feasibility(scene(fast))
    assert f.max_obstacle_speed_mps == 0.5 > f.flee_speed_mps
    assert f.feasible and f.test == "escape" and f.reasons == ()


def test_a_person_walking_head_on_at_the_driving_base_leaves_no_escape() -> None:
    f = feasibility(scene(walker(6.0, 2.0)))
    assert not f.feasible and f.test == "escape"
    assert len(f.reasons) == 1 and f.reasons[0].startswith("(ii) no escape")
    # the same person at a walk the base outpaces sideways (it ends its walk on the goal:
    # rule (i) still applies, rule (ii) no more)
    slow = feasibility(scene(walker(6.0, 0.6)))
    assert [r[:4] for r in slow.reasons] == ["(i) "]


def test_the_rule_judges_the_sensor_model_the_scene_runs_with() -> None:
    # the base holds its place, its sensors see 1.5 m: a person at 1.6 m/s is avoidable 10 ms
    # after ideal sensors see it, not 0.25 s after the 8x8 zones' held reading could
    hold = scene(
        walker(4.0, 1.6),
        path={"points": [[0.0, 0.0]], "speed": 0.4},
        skin_params={"rest_length": 0.9, "threshold": 0.4, "range": 1.5},
    )
    ideal, zones = feasibility(hold), feasibility(hold, "vl53l5cx-8x8")
    assert ideal.feasible and ideal.sensor_model == "ideal"
    assert not zones.feasible and zones.reasons[0].startswith("(ii)")
    assert zones.as_dict()["feasibility_sensor_model"] == "vl53l5cx-8x8"
    # standing obstacles only: nothing to escape, the rule does not depend on the sensors
    still = scene(sphere([1.0, 0.6, 0.15]))
    assert feasibility(still, "vl53l5cx-8x8").test == "construction"
    assert feasibility(still, "vl53l5cx-8x8").feasible


def test_an_unknown_sensor_model_or_robot_is_a_clear_error() -> None:
    with pytest.raises(InvalidName, match="sensor"):
        feasibility(scene(sphere([1.0, 0.6, 0.15])), "no-such-sensor")
    scn = scene(walker(6.0, 0.6))
    other = scn.robot[0].model_copy(update={"model": "panda"})
    with pytest.raises(SpringskinError, match="youBot only"):
        feasibility(scn.model_copy(update={"robot": [other]}))


def test_both_reasons_are_listed() -> None:
    f = feasibility(scene(sphere([2.0, 0.3, 0.15]), walker(6.0, 2.0)))
    assert [r[:4] for r in f.reasons] == ["(i) ", "(ii)"]


def test_flee_speed_follows_gamma_springs_and_limits() -> None:
    links = robot_info("youbot").link_names
    skin = preset("base8", links).with_params(rest_length=0.9, threshold=0.4, range=1.0)
    assert coverage_gaps(skin).max() == pytest.approx(0.145)
    assert flee_speed(skin, 1.0) == pytest.approx(BASE8_FLEE)
    assert flee_speed(skin, 2.0) == pytest.approx(0.755)
    assert flee_speed(skin, 4.0) == pytest.approx(0.8)  # the base's velocity limit
    slow = np.array([0.2, 0.3, 1.0, 1.5, 1.5, 1.5, 1.5, 1.5])
    assert flee_speed(skin, 1.0, slow) == pytest.approx(0.2)
    ruled = feasibility(scene(limits={"qdot_max": slow.tolist()}, params={"gamma_o": 1.0}))
    assert ruled.flee_speed_mps == pytest.approx(0.2)


def test_a_sensor_switched_off_at_the_goal_does_not_hold_it() -> None:
    scn = resolve_scenario("case5")
    assert scn.robot[0].sensor_switch
    assert feasibility(scn).feasible
    always_on = scn.robot[0].model_copy(update={"sensor_switch": []})
    f = feasibility(scn.model_copy(update={"robot": [always_on]}))
    assert not f.feasible and f.reasons[0].startswith("(i)")
