"""End to end: case 1 with the VL53L5CX 4x4 zones, with and without the memory.

With the memory there is no contact in either mode. Without it the sphere, lost between the
cones, is passed closer (in dynamic mode it used to be hit, 88 contact events: an artefact of
the loop, whose sensors read MuJoCo's geometry a physics step behind their own pose and went
blind while the base backed off; ``tests/sim/test_sensing_instant.py``). The ideal sensors
run without a memory by default, and their trajectories are those of a run that turns it off
explicitly, bit for bit.
"""

from __future__ import annotations

from functools import cache

import numpy as np
import pytest

from springskin.analysis.metrics import run_metrics
from springskin.sim.runner import Recording, simulate
from springskin.sim.scenario import resolve_scenario
from springskin.sim.variants import with_sensor_model


@cache
def _run(case: str, kind: str, mode: str, memory: bool | None) -> Recording:
    scn = with_sensor_model(resolve_scenario(case), kind)
    return simulate(scn, kinematic=mode == "kinematic", memory=memory)


@pytest.mark.parametrize("mode", ["dynamic", "kinematic"])
def test_case1_with_the_4x4_zones_and_the_memory_has_no_contact(mode):
    rec = _run("case1", "vl53l5cx-4x4", mode, None)  # on by default with time-of-flight
    m = run_metrics(rec)
    assert m["collisions"] == 0
    assert m["min_clearance_m"] > 0.05
    assert m["final_error_m"] < 1e-3
    robot = rec.robots[0]
    assert robot.rec["energy"].shape[1] == len(robot.skin.names)  # the skin's rows only


def test_case1_with_the_4x4_zones_passes_closer_without_the_memory():
    """What the memory changes: the same run with it off passes the sphere closer (dynamic)."""
    off = run_metrics(_run("case1", "vl53l5cx-4x4", "dynamic", False))
    on = run_metrics(_run("case1", "vl53l5cx-4x4", "dynamic", None))
    assert off["collisions"] == 0
    assert on["min_clearance_m"] > off["min_clearance_m"] + 0.02


def test_ideal_sensors_run_without_a_memory_bit_for_bit():
    scn = resolve_scenario("case1")
    a = simulate(scn, duration=3.0)
    b = simulate(scn, duration=3.0, memory=False)
    c = simulate(scn, duration=3.0, memory=True)  # no zones: nothing to remember, no rows
    for other in (b, c):
        for key in ("q", "qdot_cmd", "energy"):
            np.testing.assert_array_equal(a.robots[0].rec[key], other.robots[0].rec[key])


def test_mixed_sensor_groups_feed_one_memory():
    """Groups of zone and ideal sensors: the memory gets every zone sensor's frames (padded to
    the largest zone grid), the ideal ones none (no zones, no reach)."""
    from springskin.sensing.system import MixedSensors
    from springskin.sim.runner import Simulation
    from springskin.sim.scenario import SensorGroupSpec

    scn = resolve_scenario("case3")
    grp = SensorGroupSpec(links=["gripper"], kind="ideal")
    grp2 = SensorGroupSpec(links=["arm_link_3"], kind="vl53l1x")
    sm = scn.sensor_model.model_copy(update={"kind": "vl53l5cx-4x4", "group": [grp, grp2]})
    sim = Simulation(scn.model_copy(update={"sensor_model": sm}), kinematic=True, duration=0.5)
    run = sim.runs[0]
    assert isinstance(run.sensors, MixedSensors)
    mem = run.ctl.memory
    assert mem is not None and mem.n_zones == 16
    links = np.array(run.skin.links)
    assert np.all(mem.reach[links == "gripper"] == 0.0)
    assert np.all(mem.reach[links != "gripper"] > 0.0)
    rec = sim.run()
    assert np.isfinite(rec.robots[0].rec["q"]).all()
    fr = run.sensors.zone_frames()
    assert np.all(fr.frame[links == "gripper"] == -1)
    assert np.all(fr.frame[links != "gripper"] >= 0)  # every zone sensor delivered frames
    assert np.all(np.isnan(fr.zones[links == "arm_link_3"][:, 1:]))  # one zone, padded
