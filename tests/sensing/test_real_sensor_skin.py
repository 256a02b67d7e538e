"""The cases on the real-sensor skin tof87: its springs are the case's, and case 3 no longer hits.

With full17 the VL53L5CX's 8x8 zones let the gripper run into case 3's ball (118 contact
events in dynamic mode, docs/memory.md); on tof87, laid out for the 4x4 zones with the zones
the robot's own links mask counted blind (docs/sensor-models.md), the arm goes around it with
the 8x8 and with the 4x4 zones.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from springskin.analysis.metrics import run_metrics
from springskin.errors import InvalidName
from springskin.robot.resolve import resolve_robot
from springskin.sim.assembly import inherited_link, scenario_skin, with_memory, with_skin
from springskin.sim.runner import Simulation
from springskin.sim.scenario import resolve_scenario
from springskin.sim.variants import with_sensor_model


def test_a_bare_link_takes_the_springs_of_the_nearest_named_link_towards_the_tip() -> None:
    model = resolve_robot("youbot").model
    named = {"arm_link_2", "arm_link_3", "gripper"}
    assert inherited_link(model, "arm_link_4", named) == "gripper"
    assert inherited_link(model, "arm_link_1", named) == "arm_link_2"
    assert inherited_link(model, "arm_base", named) is None  # fixed to the base: the common
    assert inherited_link(model, "arm_link_4", {"arm_link_2"}) == "arm_link_2"  # else up


def test_case5_on_tof87_keeps_its_springs_and_its_switch() -> None:
    scn = with_skin(resolve_scenario("case5"), "tof87")
    links = resolve_robot("youbot").info.link_names
    skin = scenario_skin(scn, 0, links)
    assert len(skin) == 87 and "ee_tip" in skin.names
    by_link = {lk: set() for lk in skin.links}
    for lk, r, f in zip(skin.links, skin.rest_length, skin.threshold, strict=True):
        by_link[lk].add((round(float(r), 6), round(float(f), 6)))
    assert by_link["base_link"] == {(0.35, 0.35)}  # skin_params
    assert by_link["arm_link_2"] == by_link["arm_link_1"] == {(0.3, 0.3)}
    assert by_link["arm_link_3"] == {(0.1, 0.1)}
    assert by_link["gripper"] == by_link["arm_link_4"] == {(0.02, 0.02)}
    assert by_link["arm_base"] == by_link["plate"] == {(0.35, 0.35)}
    assert np.all(skin.range == 1.0)


def test_case3_on_tof87_has_the_case_springs_everywhere() -> None:
    scn = with_skin(resolve_scenario("case3"), "tof87")
    skin = scenario_skin(scn, 0, resolve_robot("youbot").info.link_names)
    np.testing.assert_array_equal(skin.rest_length, 0.2)
    np.testing.assert_array_equal(skin.threshold, 0.1)


def test_an_unknown_skin_names_the_presets() -> None:
    with pytest.raises(InvalidName) as exc:
        with_skin(resolve_scenario("case3"), "tof86")
    assert "tof87" in str(exc.value)


@pytest.mark.parametrize("kind", ["vl53l5cx-8x8", "vl53l5cx-4x4"])
def test_case3_with_zones_on_tof87_goes_around_the_ball(kind: str) -> None:
    scn = with_skin(with_memory(with_sensor_model(resolve_scenario("case3"), kind), True), "tof87")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the self-seen-at-rest notice of the arm's sensors
        m = run_metrics(Simulation(scn).run())  # dynamic, the case's mode
    assert m["collisions"] == 0
    assert m["self_collisions"] == 0
    assert m["min_clearance_m"] > 0.005
    assert m["final_error_m"] < m["goal_tolerance_m"]
