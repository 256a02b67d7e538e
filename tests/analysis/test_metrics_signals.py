"""The metrics of metrics.json on hand-made signals whose answers are known.

The metric functions are checked directly; ``run_metrics`` is checked on a real recording of a
tiny scene whose recorded signals and events are replaced by hand-made ones (11 ticks of 0.1 s,
so that (T - 1) t_s = 1 s).
"""

from __future__ import annotations

import dataclasses
import textwrap
from pathlib import Path

import numpy as np
import pytest

from springskin.analysis.metrics import (
    LIMIT_TOLERANCE,
    RETURN_TOLERANCE_M,
    avoidance_end,
    return_time,
    run_metrics,
    threshold_margin,
)
from springskin.control import chattering
from springskin.sim.runner import CollisionEvent, Recording, simulate
from springskin.sim.scenario import load_scenario

T, DT = 11, 0.1
TIMES = np.arange(T) * DT


# -- avoidance_end, return_time, threshold_margin --------------------------------------------
def test_avoidance_ends_at_the_last_negative_margin() -> None:
    t = np.arange(6) * 0.5
    margin = np.array([np.inf, -0.1, 0.2, -0.05, 0.0, 0.3])
    assert avoidance_end(t, margin) == 1.5  # a margin of exactly 0 is not an avoidance


def test_without_avoidance_it_ends_at_the_start() -> None:
    t = 2.0 + np.arange(4) * 0.5
    assert avoidance_end(t, np.array([0.0, np.inf, 0.1, 0.0])) == 2.0


def test_return_time_counts_from_the_end_of_avoidance_to_the_first_tick_that_stays_under() -> None:
    margin = np.full(T, 0.5)
    margin[[2, 3]] = -0.1  # avoidance ends at t = 0.3
    err = np.array([0.0, 0.0, 0.5, 0.5, 0.3, 0.02, 0.011, 0.005, 0.001, 0.0, 0.0])
    assert return_time(TIMES, margin, err, 0.01) == pytest.approx(0.7 - 0.3, abs=1e-12)
    # an error of exactly the tolerance is not under it
    err[7] = 0.01
    assert return_time(TIMES, margin, err, 0.01) == pytest.approx(0.8 - 0.3, abs=1e-12)


def test_return_time_is_none_when_the_error_ends_at_or_above_the_tolerance() -> None:
    margin = np.full(T, 0.5)
    err = np.zeros(T)
    err[-1] = 0.01
    assert return_time(TIMES, margin, err, 0.01) is None
    err[-1] = 0.2
    assert return_time(TIMES, margin, err, 0.01) is None


def test_return_time_without_avoidance_is_counted_from_the_start() -> None:
    t = 1.0 + TIMES
    margin = np.full(T, np.inf)
    assert return_time(t, margin, np.zeros(T), 0.01) == 0.0
    err = np.zeros(T)
    err[:4] = 0.3  # under the tolerance from the tick at t = 1.4 on
    assert return_time(t, margin, err, 0.01) == pytest.approx(0.4, abs=1e-12)


def test_return_time_is_zero_when_the_path_is_regained_before_the_avoidance_ends() -> None:
    margin = np.full(T, 0.5)
    margin[6] = -0.2
    err = np.zeros(T)
    err[1] = 0.5
    assert return_time(TIMES, margin, err, 0.01) == 0.0


def test_threshold_margin_uses_each_sensors_threshold_and_skips_disabled_and_nan() -> None:
    rec = {
        "distance": np.array(
            [
                [0.5, 0.35, np.nan],  # 0.1, 0.25: sensor 1 is nearer but farther from its f
                [0.45, np.inf, 0.05],  # sensor 2 (disabled) would give -0.15
                [np.nan, np.nan, np.nan],  # nothing seen
                [0.1, 0.6, 0.3],  # sensor 0 (disabled) would give -0.3
            ]
        ),
        "enabled": np.array(
            [[True, True, True], [True, True, False], [True, True, True], [False, True, True]]
        ),
    }
    threshold = np.array([0.4, 0.1, 0.2])
    got = threshold_margin(rec, threshold)
    np.testing.assert_allclose(got, [0.1, 0.05, np.inf, 0.1], rtol=1e-12)
    assert got[2] == np.inf


# -- chattering -------------------------------------------------------------------------------
def test_chattering_of_one_step_up_and_back_over_half_a_second() -> None:
    assert chattering(np.array([[0.0], [1.0], [0.0]]), 0.25) == 4.0  # TV 2 over 0.5 s
    assert chattering(np.array([0.0, 1.0, 0.0]), 0.25) == 4.0
    assert chattering(np.array([[0.0, 0.0], [1.0, -2.0], [0.0, 0.0]]), 0.25) == 12.0
    assert chattering(np.array([[0.0], [1.0], [0.0]]), 0.5) == 2.0  # the same over 1 s
    assert chattering(np.array([[0.0], [2.0]]), 0.5) == 4.0


# -- run_metrics on a recording with hand-made signals ---------------------------------------
@pytest.fixture(scope="module")
def base(tmp_path_factory: pytest.TempPathFactory) -> Recording:
    p = Path(tmp_path_factory.mktemp("metrics")) / "scene.toml"
    p.write_text(
        textwrap.dedent(
            """
            name = "still"
            t_s = 0.1
            duration = 0.2
            mode = "kinematic"
            [[robot]]
            skin = "base8"
            skin_params = { rest_length = 0.9, threshold = 0.4, range = 1.0 }
            task = "planar"
            [robot.path]
            points = [[0, 0]]
            """
        )
    )
    return simulate(load_scenario(p))


def recording(base: Recording, task: str = "planar", events=(), **signals) -> Recording:
    """``base`` with T hand-made ticks: quiet defaults, replaced by ``signals``."""
    run = base.robots[0]
    n, N = len(run.joint_names), len(run.skin)
    rec = {
        "x": np.zeros((T, 3)),
        "x_d": np.zeros((T, 3)),
        "distance": np.full((T, N), np.nan),
        "enabled": np.ones((T, N), bool),
        "clearance": np.full(T, 1.0),
        "self_clearance": np.full(T, np.inf),  # sampled at the replay frames; inf: far apart
        "q": np.zeros((T, n)),
        "qdot_cmd": np.zeros((T, n)),
        "ctrl_us": np.ones(T),
        "lam": np.zeros(T),
        "active": np.zeros((T, N), bool),
    }
    rec.update(signals)
    run = dataclasses.replace(run, rec=rec, events=tuple(events), task=task)
    return dataclasses.replace(base, t=TIMES.copy(), robots=[run])


def test_quiet_signals_give_quiet_metrics(base) -> None:
    m = run_metrics(recording(base))
    assert m["collisions"] == 0 and m["self_collisions"] == 0
    assert m["min_clearance_m"] == 1.0
    assert m["final_error_m"] == 0.0 and m["path_max_error_m"] == 0.0
    assert m["return_time_s"] == 0.0
    assert m["chattering"] == 0.0
    assert m["joint_limit_violations"] == 0
    assert m["min_sensor_distance_m"] is None


def test_min_clearance_skips_the_ticks_without_a_value(base) -> None:
    c = np.full(T, np.nan)
    c[[0, 3, 5, 10]] = [0.3, -0.02, 0.1, 0.4]
    assert run_metrics(recording(base, clearance=c))["min_clearance_m"] == -0.02
    far = np.full(T, np.inf)  # nothing to be near: no clearance at all
    assert run_metrics(recording(base, clearance=far))["min_clearance_m"] is None


def test_joint_limit_violations_count_ticks_beyond_a_limit_by_more_than_the_tolerance(base) -> None:
    lo, hi = base.robots[0].q_min, base.robots[0].q_max
    tol = LIMIT_TOLERANCE
    q = np.zeros((T, 8))
    q[2, 3] = hi[3] + 2 * tol  # beyond
    q[4, 4] = lo[4] - 0.5 * tol  # within the tolerance
    q[6, 3], q[6, 5] = hi[3] + 3 * tol, lo[5] - 3 * tol  # two joints, one tick
    q[8, :3] = [1e6, -1e6, 40.0]  # the base joints have no limits
    assert np.isinf(lo[:3]).all()
    assert run_metrics(recording(base, q=q))["joint_limit_violations"] == 2


def test_min_self_clearance_is_the_smallest_sampled_value(base) -> None:
    sc = np.full(4, np.inf)  # sampled at the replay rate, not every tick
    sc[[1, 2]] = [0.03, 0.012]
    assert run_metrics(recording(base, self_clearance=sc))["min_self_clearance_m"] == 0.012
    far = np.full(4, np.inf)  # no pair of links that could collide
    assert run_metrics(recording(base, self_clearance=far))["min_self_clearance_m"] is None


def test_final_error_is_the_last_tick_in_the_tasks_coordinates(base) -> None:
    x = np.zeros((T, 3))
    x[:-1, 0] = 1.0  # a large error until the last tick
    x[-1] = [0.03, 0.04, 5.0]
    planar = run_metrics(recording(base, x=x))
    assert planar["final_error_m"] == pytest.approx(0.05, rel=1e-12)  # x and y only
    assert planar["path_max_error_m"] == 1.0
    assert planar["path_rms_error_m"] == pytest.approx(np.sqrt(10 / 11 + 0.05**2 / 11), rel=1e-12)
    position = run_metrics(recording(base, task="position", x=x))
    assert position["final_error_m"] == pytest.approx(np.sqrt(0.05**2 + 25.0), rel=1e-12)


def test_chattering_in_the_metrics_is_per_second_of_the_run(base) -> None:
    qdot = np.zeros((T, 8))
    qdot[3, 0] = 1.0  # TV 2
    qdot[5:, 4] = -0.5  # TV 0.5
    assert run_metrics(recording(base, qdot_cmd=qdot))["chattering"] == pytest.approx(2.5, 1e-12)


def test_return_time_in_the_metrics_uses_the_skins_threshold(base) -> None:
    dist = np.full((T, 8), np.nan)
    dist[2:4, 5] = 0.35  # under f = 0.4: avoidance until t = 0.3
    dist[4:7, 5] = 0.45  # over f: no avoidance
    x = np.zeros((T, 3))
    x[2:7, 1] = 0.2  # back on the path (under 1 cm) from t = 0.7 on
    x[6, 1] = RETURN_TOLERANCE_M
    m = run_metrics(recording(base, distance=dist, x=x))
    assert m["return_time_s"] == pytest.approx(0.4, abs=1e-12)
    assert m["min_sensor_distance_m"] == 0.35
    off = np.ones((T, 8), bool)
    off[:, 5] = False  # the sensor switched off: no avoidance, counted from the start
    m = run_metrics(recording(base, distance=dist, x=x, enabled=off))
    assert m["return_time_s"] == pytest.approx(0.7, abs=1e-12)


def test_collisions_and_self_collisions_are_counted_by_kind(base) -> None:
    evs = [
        CollisionEvent(0.1, "youbot", "obstacle", "youbot/base_chassis", "ball"),
        CollisionEvent(0.2, "youbot", "self", "youbot/base_chassis", "youbot/gripper_palm"),
        CollisionEvent(0.3, "youbot", "robot", "youbot/plate", "other/base_chassis"),
        CollisionEvent(0.4, "youbot", "self", "youbot/arm_link_1", "youbot/arm_link_3"),
        CollisionEvent(0.5, "youbot", "self", "youbot/arm_link_1", "youbot/arm_link_4"),
    ]
    m = run_metrics(recording(base, events=evs))
    assert m["collisions"] == 2
    assert m["self_collisions"] == 3
    assert [e["kind"] for e in m["collision_events"]] == [e.kind for e in evs]
    assert m["collision_events"][0] == {
        "t_s": 0.1,
        "kind": "obstacle",
        "robot_geom": "youbot/base_chassis",
        "other_geom": "ball",
    }


def test_several_robots_report_the_worst_case_on_top(base) -> None:
    c = np.full(T, 0.5)
    c[4] = 0.05
    far_off = np.zeros((T, 3))
    far_off[:, 0] = 0.5  # never back on the path
    ev = CollisionEvent(0.1, "youbot", "obstacle", "youbot/base_chassis", "ball")
    a = recording(base, events=[ev], clearance=c)
    b = recording(base, events=[ev, ev], x=far_off)
    both = dataclasses.replace(a, robots=[a.robots[0], b.robots[0]])
    m = run_metrics(both)
    assert len(m["robots"]) == 2
    assert m["collisions"] == 3
    assert m["min_clearance_m"] == 0.05
    assert m["final_error_m"] == 0.5
    assert m["return_time_s"] is None  # one robot never returns
