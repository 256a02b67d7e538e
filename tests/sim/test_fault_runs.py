"""Sensor faults in case 1, with and without the skin's health checks (docs/reliability.md).

Case 1 with the VL53L5CX 4x4 zones and the memory (the default with time-of-flight sensors):
without faults the base goes round the sphere, no contact. ``base_front_left`` faces the
sphere along the path: it is the first to see it (6.7 s). Stuck from 5 s on a reading beyond
its spring (0.95 m), or dead, it never sees it: the base drives into the sphere. With the
checks the stuck sensor is found (its reading does not change while the base closes in along
it), both are failed, and the blind side is guarded: the base stops short, no contact, the
goal not reached (the price: it cannot see on).
"""

from __future__ import annotations

from functools import cache

import numpy as np
import pytest

from springskin.analysis.metrics import run_metrics
from springskin.sim.runner import Simulation
from springskin.sim.scenario import FaultSpec, HealthSpec, resolve_scenario
from springskin.sim.variants import with_sensor_model

PATH_SIDE = ("base_front_left",)
DURATION = 16.0  # the sphere is reached at about 12 s


@cache
def _run(faults: tuple, health: bool, mode: str, model: str = "vl53l5cx-4x4", dur=DURATION):
    scn = resolve_scenario("case1")
    if model != "ideal":
        scn = with_sensor_model(scn, model)
    specs = [FaultSpec(**{k: list(v) if isinstance(v, tuple) else v for k, v in f}) for f in faults]
    sm = scn.sensor_model.model_copy(update={"faults": specs})
    robots = [r.model_copy(update={"health": HealthSpec(enabled=health)}) for r in scn.robot]
    scn = scn.model_copy(update={"sensor_model": sm, "robot": robots})
    sim = Simulation(scn, kinematic=mode == "kinematic", duration=dur)
    rec = sim.run()
    return rec, sim.runs[0].ctl.health()


def _fault(kind: str, **kw) -> tuple:
    return (tuple({"kind": kind, "sensors": PATH_SIDE, "start_s": 5.0, **kw}.items()),)


def _state(health, name: str):
    return next(h for h in health if h.name == name)


@pytest.mark.parametrize("mode", ["dynamic", "kinematic"])
def test_a_stuck_sensor_on_the_path_side_hits_the_sphere_unless_it_is_found(mode):
    stuck = _fault("stuck", value_m=0.95)
    rec, _ = _run(stuck, False, mode)
    assert run_metrics(rec)["collisions"] > 0
    rec, health = _run(stuck, True, mode)
    m = run_metrics(rec)
    assert m["collisions"] == 0
    assert m["min_clearance_m"] > 0.2
    me = _state(health, "base_front_left")
    assert me.state == "stuck" and me.stuck_ticks > 0.9 * (DURATION - 5.5) * 1000
    assert me.blind_ticks > 0
    others = [h for h in health if h.name != "base_front_left"]
    assert all(h.stuck_ticks == 0 and h.blind_ticks == 0 for h in others)
    assert m["sensor_health"] and m["sensor_health"][0]["name"] in {h.name for h in health}


def test_a_dead_sensor_on_the_path_side_guards_its_side():
    dead = _fault("dead")
    assert run_metrics(_run(dead, False, "dynamic")[0])["collisions"] > 0
    rec, health = _run(dead, True, "dynamic")
    assert run_metrics(rec)["collisions"] == 0
    me = _state(health, "base_front_left")
    assert me.state == "blind" and me.stuck_ticks == 0


@pytest.mark.parametrize("mode", ["dynamic", "kinematic"])
def test_a_sensor_stuck_at_nothing_seen_is_found_by_what_it_saw_in_its_cone(mode):
    """Stuck at "nothing seen" from 7.5 s, after it first saw the sphere (6.7 s).

    Its "nothing" says nothing is wrong: without the checks its springs relax, the points it
    remembered expire (3 s) and the base drives into the sphere. With them, what its last
    frame saw 17 ms before still lies in its view (an obstacle at 0.5 m/s could not have
    left it): after 3 frames it is empty, failed and its side guarded; no contact.
    """
    empty = (tuple({"kind": "empty", "sensors": PATH_SIDE, "start_s": 7.5}.items()),)
    assert run_metrics(_run(empty, False, mode)[0])["collisions"] > 0
    rec, health = _run(empty, True, mode)
    assert run_metrics(rec)["collisions"] == 0
    me = _state(health, "base_front_left")
    assert me.state == "empty" and me.empty_ticks > 0.9 * (DURATION - 7.6) * 1000
    assert me.blind_ticks > 0.9 * (DURATION - 7.7) * 1000
    assert all(h.empty_ticks == 0 for h in health if h.name != "base_front_left")


def test_without_faults_the_checks_change_nothing_that_matters():
    rec, health = _run((), True, "dynamic")
    m = run_metrics(rec)
    ref = run_metrics(_run((), False, "dynamic")[0])
    assert m["collisions"] == ref["collisions"] == 0
    assert m["min_clearance_m"] == pytest.approx(ref["min_clearance_m"], abs=0.005)
    assert all(
        h.stuck_ticks == 0 and h.blind_ticks == 0 and h.stale_ticks == 0 and h.empty_ticks == 0
        for h in health
    )


ALL = (
    "base_front", "base_front_left", "base_left", "base_back_left", "base_back",
    "base_back_right", "base_right", "base_front_right",
)  # fmt: skip
GHOSTS = (
    (("kind", "ghost"), ("sensors", ALL), ("start_s", 1.0), ("rate_hz", 2.0), ("value_m", 0.05)),
)


def test_single_frame_ghosts_do_not_throw_the_robot():
    """Ideal sensors (a frame every tick), ghosts at 5 cm twice a second on every sensor.

    Unfiltered, a ghost compresses its spring by 0.85 m for a tick: the command jumps to the
    speed limit (0.8 m/s) and the path is left by millimetres. Filtered, a ghost reaches a
    spring only as a jump of at most ghost_jump_m (0.25 m) from the last frame, i.e. when the
    sphere is already that near.
    """
    base = _run((), False, "dynamic", "ideal", 12.0)[0].robots[0].rec
    speeds, devs = {}, {}
    for health in (False, True):
        r = _run(GHOSTS, health, "dynamic", "ideal", 12.0)[0].robots[0].rec
        speeds[health] = np.abs(r["qdot_cmd"] - base["qdot_cmd"]).max()
        devs[health] = np.linalg.norm(r["x"][:, :2] - base["x"][:, :2], axis=1).max()
    assert speeds[False] > 0.8 and devs[False] > 0.002
    assert speeds[True] < 0.4 and devs[True] < 0.5 * devs[False]


GHOST_PAIRS = (GHOSTS[0] + (("frames", 2),),)


def test_ghost_pairs_do_not_throw_the_robot_and_the_sphere_is_still_avoided():
    """Ideal sensors, ghosts at 5 cm twice a second on every sensor, two frames each.

    A one-frame hold lets each pair through on its second frame; held until three frames
    agree, a pair is dropped. The sphere, which enters the cones as suddenly, is taken
    two ticks late: no contact.
    """
    base = _run((), False, "dynamic", "ideal", 12.0)[0].robots[0].rec
    speeds, devs = {}, {}
    for health in (False, True):
        rec, _ = _run(GHOST_PAIRS, health, "dynamic", "ideal", 12.0)
        r = rec.robots[0].rec
        speeds[health] = np.abs(r["qdot_cmd"] - base["qdot_cmd"]).max()
        devs[health] = np.linalg.norm(r["x"][:, :2] - base["x"][:, :2], axis=1).max()
        assert run_metrics(rec)["collisions"] == 0
    assert speeds[False] > 0.8 and devs[False] > 0.002
    assert speeds[True] < 0.4 and devs[True] < 0.5 * devs[False]


SUNLIGHT = (
    (("kind", "sunlight"), ("sensors", ALL), ("start_s", 1.0), ("duration_s", 4.0),
     ("invalid", 0.3), ("noise_m", 0.01), ("ghost", 0.02)),
)  # fmt: skip


def test_a_sunlight_burst_fails_frames_and_its_ghosts_are_held():
    """Ideal sensors, 4 s of sunlight: 30 % of the frames fail, 2 % read a near ghost."""
    base = _run((), False, "dynamic", "ideal", 6.0)[0].robots[0].rec
    speeds = {}
    for health in (False, True):
        rec, h = _run(SUNLIGHT, health, "dynamic", "ideal", 6.0)
        r = rec.robots[0].rec
        speeds[health] = np.abs(r["qdot_cmd"] - base["qdot_cmd"]).max()
    assert speeds[False] > 0.9  # the speed limit
    # the failed frames' springs flicker either way (0.54 at the time of writing); the
    # ghosts held back no longer add to it
    assert speeds[True] < 0.7 * speeds[False]
    assert all(s.ghost_frames > 20 and s.failed_ticks > 500 for s in h)


def test_stamps_falling_behind_fail_past_max_age():
    _, health = _run(_fault("clock", jump_s=0.3), True, "dynamic")
    me = _state(health, "base_front_left")
    assert me.stale_ticks > 0.9 * (DURATION - 5.0) * 1000
    assert all(h.stale_ticks == 0 for h in health if h.name != "base_front_left")


def test_a_bias_step_is_not_detected():
    """A consistent offset looks like a farther obstacle: documented as not detected; its
    effect is bounded by the springs' margin (the clearance falls, no contact)."""
    rec, health = _run(_fault("bias", bias_m=0.3), True, "dynamic")
    me = _state(health, "base_front_left")
    assert me.stuck_ticks == 0 and me.blind_ticks == 0 and me.stale_ticks == 0
    assert me.empty_ticks == 0 and run_metrics(rec)["collisions"] == 0
    assert (
        run_metrics(rec)["min_clearance_m"]
        < run_metrics(_run((), True, "dynamic")[0])["min_clearance_m"]
    )
