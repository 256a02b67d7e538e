"""The thesis's claims, checked on the shipped case studies in both modes.

Every claim is checked in dynamic mode (what ``springskin run`` does by default) and in
kinematic mode. Every number asserted here is a claim of the thesis (shared notes, "Claims to
check") or of the physics issue; where a claim does not hold the test says so with
``xfail(strict=True)`` and the measured numbers, so that a change making it hold is noticed.
Runs are cached per (scenario, controller, mode, parameters) and shared between tests.
"""

from __future__ import annotations

from functools import cache
from typing import Any

import numpy as np
import pytest

from springskin.analysis.metrics import path_error, run_metrics
from springskin.analysis.studies import (
    deviation_locality,
    epsilon_sweep,
    pick_apf,
    with_params,
)
from springskin.sim.runner import Recording, simulate
from springskin.sim.scenario import resolve_scenario

MODES = ["dynamic", "kinematic"]
ALL_CASES = [
    "case1",
    "case2",
    "case3",
    "case4",
    "case5",
    "case5-table",
    "case5-free",
    "self-collision",
]
#: The APF setting the case-1 tuning rule picks (docs/apf_tuning.json; the rule is re-run on
#: a grid around it below).
TUNED_APF = {"eta": 0.02, "rho_0": 0.7}


def _key(params: dict[str, Any] | None) -> tuple:
    items = ((k, tuple(v) if isinstance(v, list) else v) for k, v in (params or {}).items())
    return tuple(sorted(items, key=lambda kv: kv[0]))


@cache
def _run(case: str, controller: str | None, mode: str, params: tuple) -> Recording:
    scn = resolve_scenario(case)
    if params:
        scn = with_params(scn, **dict(params))
    return simulate(scn, controller=controller, kinematic=mode == "kinematic")


def recording(case: str, controller: str | None, mode: str, **params: Any) -> Recording:
    return _run(case, controller, mode, _key(params))


@cache
def _metrics(case: str, controller: str | None, mode: str, params: tuple) -> dict[str, Any]:
    return run_metrics(_run(case, controller, mode, params))


def metrics(case: str, controller: str | None, mode: str, **params: Any) -> dict[str, Any]:
    return _metrics(case, controller, mode, _key(params))


def shipped_controller(case: str) -> str:
    return resolve_scenario(case).robot[0].controller


# -- every case, both modes ------------------------------------------------------------------
@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("controller", ["nsb-linear", "nsb-arctan"])
@pytest.mark.parametrize("case", ALL_CASES)
def test_no_part_of_any_robot_collides(case: str, controller: str, mode: str) -> None:
    m = metrics(case, controller, mode)
    assert m["collisions"] == 0, m.get("collision_events") or m.get("robots")
    assert m["self_collisions"] == 0, m.get("collision_events")
    assert m["joint_limit_violations"] == 0


@pytest.mark.parametrize("case", ["case1", "case2", "case3", "case4"])
def test_cases_1_to_4_ship_the_arctan_function_as_the_thesis_ran_them(case: str) -> None:
    assert shipped_controller(case) == "nsb-arctan"


def test_cases_5_ship_the_linear_function_and_17_sensors() -> None:
    for case in ("case5", "case5-table", "case5-free"):
        scn = resolve_scenario(case)
        assert scn.robot[0].controller == "nsb-linear"
        assert scn.robot[0].skin == "full17"


@pytest.mark.parametrize("mode", MODES)
def test_dynamic_and_kinematic_modes_tell_the_same_story(mode: str) -> None:
    """The physics adds no force field: dynamic clearances follow the kinematic ones."""
    for case in ("case2", "case3", "case4", "case5-table"):
        dyn = metrics(case, None, "dynamic")["min_clearance_m"]
        kin = metrics(case, None, "kinematic")["min_clearance_m"]
        assert abs(dyn - kin) < 0.01, (case, dyn, kin)


# -- case 1 ----------------------------------------------------------------------------------
@pytest.mark.parametrize("mode", MODES)
def test_case1_no_collision_and_back_on_the_path(mode: str) -> None:
    m = metrics("case1", "nsb-arctan", mode)
    assert m["min_clearance_m"] > 0.1
    assert m["final_error_m"] < 0.01
    assert m["return_time_s"] is not None
    assert m["path_max_error_m"] > 0.3  # the path goes through the sphere: avoidance needed
    assert m["min_sensor_distance_m"] < 0.9  # springs were compressed


@pytest.mark.parametrize("mode", MODES)
def test_case1_crisp_supervisor_chatters_and_the_combination_functions_do_not(mode: str) -> None:
    crisp = metrics("case1", "nsb-crisp", mode)["chattering"]
    for smooth in ("nsb-linear", "nsb-arctan"):
        assert crisp >= 50 * metrics("case1", smooth, mode)["chattering"], smooth


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("nsb", ["nsb-arctan", "nsb-linear"])
def test_case1_nsb_returns_to_the_path_sooner_than_the_tuned_potential(nsb: str, mode: str) -> None:
    apf = metrics("case1", "apf", mode, **TUNED_APF)
    assert apf["collisions"] == 0
    ours = metrics("case1", nsb, mode)["return_time_s"]
    assert ours is not None and apf["return_time_s"] is not None
    assert ours < apf["return_time_s"] - 0.2


@pytest.mark.parametrize("mode", MODES)
def test_case1_arctan_stays_closer_to_the_path_than_the_tuned_potential(mode: str) -> None:
    apf = metrics("case1", "apf", mode, **TUNED_APF)
    ours = metrics("case1", "nsb-arctan", mode)
    assert ours["path_rms_error_m"] < apf["path_rms_error_m"]
    assert ours["path_max_error_m"] < apf["path_max_error_m"]


@pytest.mark.xfail(
    strict=True,
    reason=(
        "nsb-linear (eps = 0.08 m) keeps more clearance than the tuned APF (0.31 m against "
        "0.21 m) and strays farther from the path to do it: RMS error 0.296 m against 0.269 m, "
        "max 1.03 m against 0.92 m (dynamic mode, measured)"
    ),
)
@pytest.mark.parametrize("mode", MODES)
def test_case1_linear_stays_closer_to_the_path_than_the_tuned_potential(mode: str) -> None:
    apf = metrics("case1", "apf", mode, **TUNED_APF)
    ours = metrics("case1", "nsb-linear", mode)
    assert ours["path_rms_error_m"] < apf["path_rms_error_m"]


def test_case1_apf_tuning_rule_picks_the_shipped_comparison_values() -> None:
    """The rule of springskin.analysis.studies, on a grid around the pick, in dynamic mode."""
    nsb = [metrics("case1", name, "dynamic") for name in ("nsb-linear", "nsb-arctan")]
    rows = [
        {"eta": eta, "rho_0": 0.7, **metrics("case1", "apf", "dynamic", eta=eta, rho_0=0.7)}
        for eta in (0.01, 0.02, 0.05)
    ]
    pick = pick_apf(rows, nsb)
    assert (pick["eta"], pick["rho_0"]) == (TUNED_APF["eta"], TUNED_APF["rho_0"])
    # the faster setting next to it is less safe than the NSB controllers
    assert rows[0]["min_clearance_m"] < min(r["min_clearance_m"] for r in nsb)


def test_case1_the_linear_function_chatters_more_as_its_ramp_narrows() -> None:
    rows, crisp = epsilon_sweep((0.0005, 0.005, 0.08))
    chatter = [r["chattering"] for r in rows]
    assert chatter[0] > chatter[1] > chatter[2]
    assert chatter[0] > 2.5 * chatter[2]
    assert crisp["chattering"] > 50 * chatter[0]  # the crisp supervisor is the limit eps -> 0


# -- cases 2 to 4 ----------------------------------------------------------------------------
@pytest.mark.parametrize("mode", MODES)
def test_case2_nobody_is_touched_and_both_robots_reach_their_goals(mode: str) -> None:
    m = metrics("case2", "nsb-arctan", mode)
    assert len(m["robots"]) == 2
    for r in m["robots"]:
        assert r["collisions"] == 0
        assert r["min_clearance_m"] > 0.0
        assert r["final_error_m"] < 0.01, r["name"]


@pytest.mark.parametrize("mode", MODES)
def test_case3_the_end_effector_goes_around_the_obstacle_and_back_onto_the_line(mode: str) -> None:
    m = metrics("case3", "nsb-arctan", mode)
    assert m["path_max_error_m"] > 0.05  # deviates by more than the ball's radius
    assert m["final_error_m"] < 0.01
    assert m["return_time_s"] is not None


@pytest.mark.parametrize("mode", MODES)
def test_case3_the_path_is_adjusted_locally(mode: str) -> None:
    """Off the path (> 1 cm) only while the planned point is near the ball: within its radius
    plus the springs' rest length, less than half the 0.8 m line, under a third of the run."""
    scn = resolve_scenario("case3")
    ball = next(o for o in scn.obstacle if o.name == "ball")
    rec = recording("case3", "nsb-arctan", mode)
    reach, share = deviation_locality(rec.robots[0].rec, np.array(ball.pos))
    assert 0.0 < reach < ball.size[0] + scn.robot[0].skin_params["rest_length"]
    assert share < 1 / 3


@pytest.mark.parametrize("mode", MODES)
def test_case4_the_end_effector_returns_to_the_desired_point(mode: str) -> None:
    m = metrics("case4", "nsb-arctan", mode)
    assert m["path_max_error_m"] > 0.05  # the robot did dodge
    assert m["final_error_m"] < 0.01


# -- case 5 ----------------------------------------------------------------------------------
@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("case", ["case5", "case5-table", "case5-free"])
def test_case5_the_end_effector_error_converges_below_1_cm(case: str, mode: str) -> None:
    rec = recording(case, "nsb-linear", mode)
    err = path_error(rec.robots[0].rec, planar=False)
    assert err[-1] < 0.01
    # converged, not passing by: the last 5 s stay under 1 cm
    assert err[rec.t > rec.t[-1] - 5.0].max() < 0.01


def test_case5_the_box_is_a_separate_obstacle_between_the_last_waypoint_and_the_ball() -> None:
    scn = resolve_scenario("case5")
    box = next(o for o in scn.obstacle if o.name == "box")
    ball = next(o for o in scn.obstacle if o.name == "ball")
    lo = np.array(box.pos) - np.array(box.size)
    hi = np.array(box.pos) + np.array(box.size)
    gap = np.linalg.norm(np.maximum(0, np.maximum(lo - ball.pos, np.array(ball.pos) - hi)))
    assert gap > ball.size[0] + 0.02  # apart by more than 2 cm
    pf1, pf = scn.robot[0].path.points[-2], scn.robot[0].path.points[-1]
    assert pf1[1] < lo[1] and hi[1] < pf[1] + ball.size[0]  # between them along the approach
    assert np.allclose(2 * np.array(box.size), 0.04)  # the 4 cm cube the file says


def test_case5_the_thesis_unweighted_law_converges_only_slowly() -> None:
    """The cause the shipped joint weights fix: with the thesis's plain pseudo-inverses the
    base carries the path task into the springs and the error decays many times slower."""
    plain = recording("case5-table", "nsb-linear", "kinematic", joint_weights=[1.0] * 8)
    err = path_error(plain.robots[0].rec, planar=False)
    t = plain.t
    assert err[-1] > 0.05
    assert err[t > 22.0][0] > err[-1]  # still falling at the end


@pytest.mark.xfail(
    strict=True,
    reason=(
        "the thesis says the linear function moves more fluidly than the arctan one on case 5; "
        "in ours the two are the same to 1 %: chattering 0.0443 against 0.0443 (kinematic), "
        "0.0475 against 0.0475 (dynamic); the springs barely engage once the arm does the reach"
    ),
)
@pytest.mark.parametrize("mode", MODES)
def test_case5_linear_moves_more_fluidly_than_arctan(mode: str) -> None:
    lin = metrics("case5", "nsb-linear", mode)["chattering"]
    arc = metrics("case5", "nsb-arctan", mode)["chattering"]
    assert lin < 0.9 * arc


# -- self-collision --------------------------------------------------------------------------
@pytest.mark.parametrize("mode", MODES)
def test_self_sensing_avoids_self_collision_and_blindness_does_not(mode: str) -> None:
    seeing = metrics("self-collision", "nsb-arctan", mode)
    assert seeing["self_collisions"] == 0
    assert 0.01 < seeing["min_self_clearance_m"] < 0.1  # it came close, and stopped
    scn = resolve_scenario("self-collision")
    blind_scn = scn.model_copy(
        update={"sensor_model": scn.sensor_model.model_copy(update={"self_sensing": False})}
    )
    blind = run_metrics(simulate(blind_scn, kinematic=mode == "kinematic"))
    assert blind["self_collisions"] >= 1
    assert all(e["kind"] == "self" for e in blind["collision_events"])
    assert blind["min_self_clearance_m"] <= 0.0
