"""End-to-end simulations on small scenes: collisions, avoidance, two robots, determinism."""

from __future__ import annotations

import numpy as np
import pytest

from springskin.analysis.metrics import run_metrics
from springskin.sim.runner import simulate
from springskin.sim.scenario import parse_scenario


def scene(controller: str = "nsb-linear", *, sensors: bool = True, mode: str = "kinematic"):
    """The base drives a straight line through a sphere at 0.3 m/s."""
    return parse_scenario(
        {
            "name": "straight-into-sphere",
            "t_s": 0.005,
            "duration": 14.0,
            "mode": mode,
            "sensor_model": {"fov_deg": 360.0, "self_sensing": False},
            "robot": [
                {
                    "skin": "base8",
                    "skin_params": {
                        "rest_length": 0.9,
                        "threshold": 0.4,
                        "range": 1.0,
                        "enabled": sensors,
                    },
                    "initial_q": [0, 0, 0, 0, 1.4, 1.0, 0.5, 0],
                    "controller": controller,
                    "task": "planar",
                    "params": {"gamma_o": 1.0, "gamma_g": 2.0},
                    "path": {"points": [[0, 0], [3.0, 0]], "speed": 0.3},
                }
            ],
            "obstacle": [
                {"name": "ball", "type": "sphere", "size": [0.2], "pos": [1.6, 0.05, 0.2]}
            ],
        },
        "inline",
    )


def test_path_alone_collides_and_nsb_avoids() -> None:
    blind = run_metrics(simulate(scene(sensors=False)))
    assert blind["collisions"] >= 1
    assert blind["collision_events"][0]["other_geom"] == "ball"
    assert blind["min_clearance_m"] <= 0.0
    seeing = run_metrics(simulate(scene(sensors=True)))
    assert seeing["collisions"] == 0
    assert seeing["min_clearance_m"] > 0.05
    assert seeing["final_error_m"] < 0.01


@pytest.mark.parametrize("controller", ["nsb-arctan", "apf"])
def test_other_controllers_avoid_too(controller: str) -> None:
    m = run_metrics(simulate(scene(controller)))
    assert m["collisions"] == 0
    assert m["min_clearance_m"] > 0.0


def test_dynamics_track_the_path_and_avoid() -> None:
    m = run_metrics(simulate(scene(mode="dynamic")))
    assert m["collisions"] == 0
    assert m["final_error_m"] < 0.01
    assert m["joint_limit_violations"] == 0


def test_dynamic_servos_follow_a_free_path_closely() -> None:
    scn = scene(mode="dynamic")
    rec = simulate(scn.model_copy(update={"obstacle": []}))
    r = rec.robots[0].rec
    err = np.linalg.norm((r["x"] - r["x_d"])[:, :2], axis=1)
    assert err.max() < 0.02  # the servo lag behind a 0.3 m/s reference
    assert err[-1] < 1e-3
    # while the path runs at constant speed (0.5 s after its start, before its end at 10 s),
    # the measured base velocity follows the command one tick later; the arm, not commanded,
    # swings back to rest after the base's start
    t = rec.t
    steady = (t[:-1] > 0.5) & (t[:-1] < 9.5)
    lag = np.abs(r["qdot"][1:, :3] - r["qdot_cmd"][:-1, :3])[steady]
    assert lag.max() < 0.01
    assert np.abs(r["q"][-1, 3:] - r["q"][0, 3:]).max() < 0.01


def test_two_robots_on_crossing_paths_do_not_collide() -> None:
    base = {
        "skin": "base8",
        "skin_params": {"rest_length": 0.9, "threshold": 0.4, "range": 1.0},
        "controller": "nsb-linear",
        "task": "planar",
        "params": {"gamma_o": 1.0, "gamma_g": 2.0},
    }
    scn = parse_scenario(
        {
            "name": "crossing",
            "t_s": 0.005,
            "duration": 24.0,
            "mode": "kinematic",
            "sensor_model": {"fov_deg": 360.0, "self_sensing": False},
            "robot": [
                base
                | {
                    "name": "a",
                    "initial_q": [0, 0, 0, 0, 1.4, 1.0, 0.5, 0],
                    "path": {"points": [[0, 0], [4, 0]], "speed": 0.25},
                },
                base
                | {
                    "name": "b",
                    "initial_q": [2, -2, 1.5708, 0, 1.4, 1.0, 0.5, 0],
                    "path": {"points": [[2, -2], [2, 2]], "speed": 0.25},
                },
            ],
        },
        "inline",
    )
    m = run_metrics(simulate(scn))
    assert m["collisions"] == 0
    assert len(m["robots"]) == 2
    assert all(r["min_clearance_m"] > 0.05 for r in m["robots"])
    assert all(r["final_error_m"] < 0.01 for r in m["robots"])
    # they did meet: each deviated from its straight line
    assert all(r["path_max_error_m"] > 0.1 for r in m["robots"])


def test_same_scenario_and_seed_give_identical_trajectories() -> None:
    scn = scene().model_copy(
        update={"sensor_model": scene().sensor_model.model_copy(update={"noise_std": 0.01})}
    )
    a = simulate(scn, duration=6.0).arrays()
    b = simulate(scn, duration=6.0).arrays()
    for key in ("youbot/q", "youbot/qdot_cmd", "youbot/distance"):
        np.testing.assert_array_equal(a[key], b[key])
    other = scn.model_copy(update={"seed": scn.seed + 1})
    c = simulate(other, duration=6.0).arrays()
    assert not np.array_equal(a["youbot/distance"], c["youbot/distance"], equal_nan=True)


def test_dropout_marks_failed_sensors_and_the_run_stays_finite() -> None:
    scn = scene()
    scn = scn.model_copy(
        update={"sensor_model": scn.sensor_model.model_copy(update={"dropout": 0.2})}
    )
    rec = simulate(scn)
    r = rec.robots[0].rec
    assert r["failed"].mean() == pytest.approx(0.2, abs=0.03)
    assert np.isfinite(r["qdot_cmd"]).all()
    assert run_metrics(rec)["collisions"] == 0


def test_self_sensing_sees_the_robots_own_far_links_but_not_adjacent_ones() -> None:
    from springskin.sim.runner import Simulation

    def folded(self_sensing: bool) -> Simulation:
        return Simulation(
            parse_scenario(
                {
                    "name": "folded",
                    "t_s": 0.01,
                    "duration": 1.0,
                    "mode": "kinematic",
                    "sensor_model": {"fov_deg": 360.0, "self_sensing": self_sensing},
                    "robot": [
                        {
                            "skin": "full17",
                            "skin_params": {"rest_length": 0.3, "threshold": 0.1, "range": 1.0},
                            # the arm folded back and down: the gripper hangs over the base
                            "initial_q": [0, 0, 0, 0, 1.2, 2.2, 1.4, 0],
                            "path": {"points": [[0.0, 0.0, 0.3]]},
                        }
                    ],
                },
                "inline",
            )
        )

    sim = folded(True)
    run = sim.runs[0]
    q = sim.world.data.qpos[run.world.qpos_adr].copy()
    sp = run.kin.sensor_points(q, run.skin)
    rd = run.sensors.read(sim.world.data, sp.pos, sp.normal)
    m = sim.world.model
    tip = run.skin.names.index("ee_tip")
    assert np.isfinite(rd.distance[tip])
    seen_body = m.body(int(m.geom_bodyid[rd.geom[tip]])).name
    assert seen_body.startswith("youbot/")
    assert seen_body not in ("youbot/gripper", "youbot/arm_link_5", "youbot/arm_link_4")
    # no sensor ever reports its own link
    for k, link in enumerate(run.skin.links):
        if rd.geom[k] >= 0:
            assert m.body(int(m.geom_bodyid[rd.geom[k]])).name != f"youbot/{link}"
    # with self-sensing off, the lone robot sees nothing at all
    off = folded(False)
    rd_off = off.runs[0].sensors.read(off.world.data, sp.pos, sp.normal)
    assert np.all(np.isinf(rd_off.distance))
