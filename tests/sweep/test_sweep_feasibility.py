"""The infeasibility rule on hand-made scenes."""

from __future__ import annotations

import copy
from typing import Any

import numpy as np
import pytest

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


def test_ball_faster_than_the_flee_speed_is_infeasible() -> None:
    fast = sphere([1.0, -3.0, 0.15], motion={"waypoints": [[1.0, 3.0, 0.15]], "speed": 0.5})
    slow = sphere([1.0, -3.0, 0.15], motion={"waypoints": [[1.0, 3.0, 0.15]], "speed": 0.3})
    f = feasibility(scene(fast))
    assert not f.feasible and f.reasons[0].startswith("(ii)")
    assert f.max_obstacle_speed_mps == 0.5
    assert feasibility(scene(slow)).feasible


def test_both_reasons_are_listed() -> None:
    fast = sphere([1.0, -3.0, 0.15], motion={"waypoints": [[1.0, 3.0, 0.15]], "speed": 0.6})
    f = feasibility(scene(sphere([2.0, 0.3, 0.15]), fast))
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
