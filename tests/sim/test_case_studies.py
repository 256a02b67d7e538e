"""The thesis's claims, checked on the shipped case studies (kinematic mode unless stated).

Every number asserted here is a claim of the thesis (shared notes, "Claims to check") or of the
case-study issue; where a claim does not hold with the thesis's parameters the test says so
with ``xfail(strict=True)`` and the reason, so that a change making it hold is noticed.
"""

from __future__ import annotations

from functools import cache
from typing import Any

import pytest

from springskin.analysis.metrics import run_metrics
from springskin.sim.runner import simulate
from springskin.sim.scenario import resolve_scenario


@cache
def metrics(case: str, controller: str, kinematic: bool = True) -> dict[str, Any]:
    return run_metrics(simulate(resolve_scenario(case), controller=controller, kinematic=kinematic))


ALL_CASES = ["case1", "case2", "case3", "case4", "case5", "case5-table", "case5-free"]


@pytest.mark.parametrize("controller", ["nsb-linear", "nsb-arctan"])
@pytest.mark.parametrize("case", ALL_CASES)
def test_no_part_of_any_robot_collides(case: str, controller: str) -> None:
    m = metrics(case, controller)
    assert m["collisions"] == 0, m.get("collision_events") or m.get("robots")
    assert m["self_collisions"] == 0
    assert m["joint_limit_violations"] == 0


def test_case1_with_dynamics_no_collision_and_back_on_the_path() -> None:
    m = metrics("case1", "nsb-linear", kinematic=False)
    assert m["collisions"] == 0
    assert m["min_clearance_m"] > 0.1
    assert m["final_error_m"] < 0.01
    assert m["return_time_s"] is not None


def test_case1_crisp_supervisor_chatters_and_the_combination_functions_do_not() -> None:
    crisp = metrics("case1", "nsb-crisp")["chattering"]
    for smooth in ("nsb-linear", "nsb-arctan"):
        assert crisp >= 5 * metrics("case1", smooth)["chattering"], smooth


def test_case1_nsb_returns_to_the_path_sooner_than_the_artificial_potential() -> None:
    nsb = metrics("case1", "nsb-linear")["return_time_s"]
    apf = metrics("case1", "apf")["return_time_s"]
    assert nsb is not None and apf is not None
    assert nsb < apf


def test_case1_the_path_goes_through_the_obstacle_so_avoidance_was_needed() -> None:
    m = metrics("case1", "nsb-linear")
    assert m["path_max_error_m"] > 0.3  # the sphere's radius plus the base's half width
    assert m["min_sensor_distance_m"] < 0.9  # springs were compressed


def test_case2_nobody_is_touched_and_both_robots_reach_their_goals() -> None:
    m = metrics("case2", "nsb-arctan")
    assert m["collisions"] == 0
    assert len(m["robots"]) == 2
    for r in m["robots"]:
        assert r["collisions"] == 0
        assert r["min_clearance_m"] > 0.0
        assert r["final_error_m"] < 0.01, r["name"]


def test_case3_the_end_effector_goes_around_the_obstacle_and_back_onto_the_line() -> None:
    m = metrics("case3", "nsb-linear")
    assert m["path_max_error_m"] > 0.05  # deviates by more than the ball's radius
    assert m["final_error_m"] < 0.01
    assert m["return_time_s"] is not None


def test_case4_the_end_effector_returns_to_the_desired_point() -> None:
    m = metrics("case4", "nsb-linear")
    assert m["path_max_error_m"] > 0.05  # the robot did dodge
    assert m["final_error_m"] < 0.01


def test_case5_free_space_the_ball_is_reached() -> None:
    assert metrics("case5-free", "nsb-linear")["final_error_m"] < 0.01


@pytest.mark.xfail(
    strict=True,
    reason=(
        "the thesis's thresholds keep the base (f = 0.35 m) and the first arm link "
        "(f = 0.30 m) so far from the table that the ball, 5 cm inside the table's edge, stays "
        "about 9 cm out of the youBot's reach; with f = 0.15 m on the base and 0.10 m on the "
        "first link the final error is 6 mm (measured)"
    ),
)
@pytest.mark.parametrize("case", ["case5", "case5-table"])
def test_case5_with_the_table_the_ball_is_reached(case: str) -> None:
    assert metrics(case, "nsb-linear")["final_error_m"] < 0.01
