"""SkinBench's scenes are seeded and versioned, its feasibility rule decides hand-made cases,
every family runs in both modes, and its json keeps its schema on the pool and on Ray."""

from __future__ import annotations

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from springskin.bench.skinbench import (
    CONTESTANTS,
    DEFAULT_SENSOR_MODELS,
    FAMILIES,
    VERSION,
    _run,
    _summary,
    run_skinbench,
    scene_draw,
    skinbench_scene,
)
from springskin.cli import app
from springskin.errors import SpringskinError
from springskin.scenes.families import WHOLE_BODY, Draw
from springskin.scenes.feasibility import feasibility
from springskin.sim.runner import simulate


@pytest.mark.parametrize("family", sorted(FAMILIES))
def test_a_scene_is_the_same_for_the_same_family_and_index(family):
    a, b, c = skinbench_scene(family, 0), skinbench_scene(family, 0), skinbench_scene(family, 1)
    assert a.model_dump() == b.model_dump()
    assert [o.model_dump() for o in a.obstacle] != [o.model_dump() for o in c.obstacle]
    assert a.name == f"{family}-0"


def test_the_version_is_part_of_the_seed(monkeypatch):
    import springskin.bench.skinbench as sb

    a = sb.scene_draw("clutter", 0)
    monkeypatch.setattr(sb, "VERSION", "9.9")
    sb.scene_draw.cache_clear()
    try:
        b = sb.scene_draw("clutter", 0)
    finally:
        sb.scene_draw.cache_clear()
    assert VERSION == "0.3" and a.obstacles != b.obstacles


def test_whole_body_families_move_the_end_effector_with_base_and_arm_free():
    for family in WHOLE_BODY:
        spec = skinbench_scene(family, 0).robot[0]
        assert spec.skin == "full17" and spec.task == "position" and len(spec.initial_q) == 8


def test_a_bad_family_or_index_is_a_clear_error():
    with pytest.raises(SpringskinError, match="expected one of"):
        scene_draw("no-such-family", 0)
    with pytest.raises(SpringskinError, match="index"):
        scene_draw("clutter", -1)


def _ball_at_the_base(speed: float) -> Draw:
    ball = {
        "name": "ball",
        "type": "sphere",
        "size": [0.15],
        "pos": [4.0, 0.0, 0.15],
        "motion": {"waypoints": [[-6.0, 0.0, 0.15]], "speed": speed},
    }
    return Draw([ball], 10.0 / speed, hold=True)


def test_a_slow_ball_at_the_base_is_feasible():
    assert feasibility(_ball_at_the_base(0.5)) == (True, "escape")


def test_a_ball_too_fast_to_step_aside_from_is_infeasible():
    # seen 1 m off a sensor, it arrives in 1 m / 4 m/s; the base needs ~0.5 m sideways at 0.8
    assert feasibility(_ball_at_the_base(4.0)) == (False, "escape")


def test_a_wall_sweeping_the_floor_is_infeasible_and_one_that_stops_short_is_not():
    def wall(stop_x: float) -> Draw:
        w = {
            "name": "wall",
            "type": "box",
            "size": [0.1, 6.0, 0.5],
            "pos": [3.0, 0.0, 0.5],
            "motion": {"waypoints": [[stop_x, 0.0, 0.5]], "speed": 0.9},
        }
        return Draw([w], 12.0, hold=True)

    assert not feasibility(wall(-8.0))[0]  # faster than the base can back off, and 12 m wide
    assert feasibility(wall(1.5))[0]


def test_standing_scenes_are_feasible_by_construction_or_by_the_planner():
    assert feasibility(scene_draw("symmetric-pillar", 0)) == (True, "construction")
    bar = scene_draw("bar-across-reach", 0)
    assert feasibility(bar)[1] == "planner"
    # the bar moved onto the goal leaves no route
    blocked = Draw(
        [{**bar.obstacles[0], "pos": bar.ee_path[-1]}],
        bar.duration,
        whole_body=True,
        q0=bar.q0,
        ee_path=bar.ee_path,
        static_feasible="planner",
    )
    assert feasibility(blocked) == (False, "planner")


def test_most_person_crossings_are_feasible():
    assert sum(feasibility(scene_draw("person-crossing", i))[0] for i in range(6)) >= 4


def test_contestants_get_their_own_parameters():
    scn = skinbench_scene("clutter", 0, CONTESTANTS["nsb-linear+escape+closing"][1])
    assert scn.robot[0].params["escape_gain"] == 1.0
    assert "escape_gain" not in skinbench_scene("clutter", 0).robot[0].params
    wb = skinbench_scene("lowered-object", 0, CONTESTANTS["nsb-linear+escape+closing"][1])
    assert wb.robot[0].params["closing_gain"] == 1.0


@pytest.mark.parametrize("mode", ["kinematic", "dynamic"])
@pytest.mark.parametrize("family", sorted(FAMILIES))
def test_every_family_runs_a_few_ticks(family, mode):
    scn = skinbench_scene(family, 0, mode=mode, duration=0.05)
    rec = simulate(scn, controller="nsb-linear", kinematic=mode == "kinematic")
    r = rec.robots[0].rec
    assert r["q"].shape == (10, 8) and np.isfinite(r["qdot_cmd"]).all()


@pytest.mark.parametrize("family", sorted(FAMILIES))
def test_both_modes_give_the_same_verdict_with_the_options(family):
    # scene 0 of each family, whole, nsb-linear with both options: forward dynamics must not
    # change whether it succeeds or collides (the benchmark's numbers are from kinematic mode)
    verdicts = {}
    for mode in ("kinematic", "dynamic"):
        row = _run((family, 0, "nsb-linear+escape+closing", mode, None))
        verdicts[mode] = (row["success"], row["collisions"] > 0)
    assert verdicts["dynamic"] == verdicts["kinematic"]


def test_the_summary_rates_and_percentiles():
    rows = [
        {
            "family": "pinch",
            "contestant": "nsb-linear",
            "feasible": f,
            "success": s,
            "collisions": k,
            "clearance_m": c,
            "time_to_goal_s": 5.0,
            "chattering": 0.1,
            "jerk": 1.0,
            "step_us": 5.0,
        }
        for f, s, k, c in (
            (True, True, 0, 0.3),
            (False, False, 2, 0.0),
            (True, True, 0, 0.2),
            (True, False, 1, 0.4),
        )
    ]
    (s,) = _summary(rows)
    assert s["success_rate"] == 0.5 and s["collision_rate"] == 0.5
    assert s["feasible_runs"] == 3 and s["collision_rate_feasible"] == pytest.approx(1 / 3)
    assert s["success_rate_feasible"] == pytest.approx(2 / 3)
    assert s["clearance_p0_m"] == 0.0 and s["clearance_p50_m"] == pytest.approx(0.25)


@pytest.mark.parametrize(
    "args",
    [["--scenes", "0"], ["--workers", "0"], ["--mode", "fast"], ["--sensor-model", "sonar"]],
)
def test_bad_options_are_one_line_errors(args, tmp_path):
    res = CliRunner().invoke(app, ["bench", "--skinbench", "--out", str(tmp_path), *args])
    assert res.exit_code == 2
    assert "expected" in res.output


def test_a_bad_mode_is_refused_once_before_any_run(tmp_path):
    # run_skinbench checks the mode (the CLI and the scenes pass it on): one line, nothing run
    res = CliRunner().invoke(
        app, ["bench", "--skinbench", "--out", str(tmp_path), "--mode", "fast"]
    )
    assert res.exit_code == 2, res.output
    assert "mode: expected 'kinematic' or 'dynamic', got 'fast'" in res.output
    assert "Traceback" not in res.output and len(res.output.strip().splitlines()) == 1
    assert not list(tmp_path.iterdir())
    with pytest.raises(SpringskinError, match="got 'Dynamic'"):
        run_skinbench(tmp_path, scenes=1, mode="Dynamic")


RUN_KEYS = {
    "family",
    "index",
    "contestant",
    "sensor_model",
    "memory",
    "skin",
    "feasible",
    "feasible_by",
    "success",
    "collisions",
    "clearance_m",
    "final_error_m",
    "time_to_goal_s",
    "chattering",
    "jerk",
    "step_us",
    "wall_s",
}
SUMMARY_KEYS = {
    "family",
    "contestant",
    "sensor_model",
    "runs",
    "feasible_runs",
    "success_rate",
    "success_rate_feasible",
    "collision_rate",
    "collision_rate_feasible",
    "clearance_p0_m",
    "clearance_p5_m",
    "clearance_p50_m",
    "time_to_goal_s",
    "chattering",
    "jerk",
    "step_us",
}


def _check_schema(res: dict, out) -> None:
    on_disk = json.loads((out / "skinbench.json").read_text())
    assert set(on_disk) == {
        "version",
        "scenes_per_family",
        "mode",
        "sensor_models",
        "memory",
        "skin",
        "backend",
        "runs",
        "summary",
        "wall_s",
    }
    assert on_disk["version"] == VERSION and (out / "skinbench.png").stat().st_size > 0
    for row in on_disk["runs"]:
        assert set(row) == RUN_KEYS
    for row in on_disk["summary"]:
        assert set(row) == SUMMARY_KEYS
    assert on_disk["runs"] == json.loads(json.dumps(res["runs"]))


def test_the_json_schema_on_the_process_pool(tmp_path):
    res = run_skinbench(
        tmp_path,
        scenes=1,
        workers=1,
        contestants=["nsb-linear"],
        families=["pinch", "lowered-object"],
        duration=0.2,
    )
    _check_schema(res, tmp_path)
    # every scene on each default sensor model: ideal, and the VL53L5CX 8x8 at real timing
    assert [(r["family"], r["sensor_model"]) for r in res["runs"]] == [
        ("pinch", "ideal"),
        ("pinch", "vl53l5cx-8x8"),
        ("lowered-object", "ideal"),
        ("lowered-object", "vl53l5cx-8x8"),
    ]
    assert res["sensor_models"] == list(DEFAULT_SENSOR_MODELS)
    assert res["backend"] == {"backend": "local", "workers": 1}


def test_two_tiny_scenes_on_a_local_ray(tmp_path):
    ray = pytest.importorskip("ray", reason="ray is the 'cluster' extra")
    try:
        res = run_skinbench(
            tmp_path,
            scenes=1,
            workers=2,
            contestants=["nsb-linear"],
            families=["pinch", "clutter"],
            duration=0.2,
            ray_address="local",
        )
    except SpringskinError as err:  # pragma: no cover - a machine where Ray cannot start
        pytest.skip(f"Ray cannot start a local instance here: {err}")
    assert not ray.is_initialized()  # the instance it started is shut down
    _check_schema(res, tmp_path)
    assert res["backend"]["backend"] == "ray" and res["backend"]["cluster_cpus"] == 2
    pool = run_skinbench(
        tmp_path / "pool",
        scenes=1,
        workers=1,
        contestants=["nsb-linear"],
        families=["pinch", "clutter"],
        duration=0.2,
    )
    keep = ("family", "index", "collisions", "final_error_m")
    assert [{k: r[k] for k in keep} for r in res["runs"]] == [
        {k: r[k] for k in keep} for r in pool["runs"]
    ]


def test_a_mover_scene_sensing_with_the_options_against_mink_with_the_geometry():
    """mink's damper only restricts the robot's own motion: a ball rolling at it still hits."""
    pytest.importorskip("mink")
    ours = _run(("head-on-mover", 0, "nsb-linear+escape+closing", "kinematic", None))
    assert ours["success"] and ours["collisions"] == 0 and ours["clearance_m"] > 0.2
    oracle = _run(("head-on-mover", 0, "mink (exact geometry)", "kinematic", None))
    assert oracle["collisions"] > 0 and not oracle["success"]
    assert ours["feasible"] and oracle["feasible"]


def test_ray_at_an_address_where_nothing_answers_is_a_one_line_error(tmp_path):
    pytest.importorskip("ray", reason="ray is the 'cluster' extra")
    res = CliRunner().invoke(
        app, ["bench", "--skinbench", "--out", str(tmp_path), "--ray", "127.0.0.1:9"]
    )
    assert res.exit_code == 2
    assert "--ray 127.0.0.1:9" in res.output and "Traceback" not in res.output


def test_jerk_leaves_out_the_paths_own_steps_and_sees_chattering():
    from springskin.bench.skinbench import _jerk

    dt = 0.005
    t = np.arange(400) * dt
    ref = np.stack([np.minimum(0.25 * t, 0.5), np.zeros_like(t)], axis=1)  # starts and stops
    follow = np.zeros((400, 3))
    follow[:, 0] = np.where(t < 2.0, 0.25, 0.0)  # the planned velocity, steps and all
    assert _jerk(follow, ref, dt) == pytest.approx(0.0, abs=1e-9)
    chatter = follow.copy()
    chatter[100:300, 1] = 0.01 * (-1.0) ** np.arange(200)
    assert _jerk(chatter, ref, dt) > 100.0


def test_every_person_approach_walks_at_a_standard_speed_hits_a_still_base_and_is_seen_far():
    from springskin.scenes.families import PERSON_RANGE, PERSON_SPEEDS
    from springskin.scenes.feasibility import CHECK_DT, _clearance
    from springskin.scenes.primitives import (
        _ARM_STOWED,
        obstacle_positions,
        robot_hull,
        youbot_kinematics,
    )

    assert PERSON_SPEEDS == (1.6, 2.0)  # ISO/TS 15066's approach speed, ISO 13855's walking
    kin, hull = youbot_kinematics(), robot_hull()
    pts = kin.sensor_points(np.array([0.0, 0.0, 0.0, *_ARM_STOWED]), hull).pos
    speeds = set()
    for i in range(8):
        draw = scene_draw("person-approach", i)
        for kind in DEFAULT_SENSOR_MODELS:
            assert feasibility(draw, kind) == (True, "escape")
        (person,) = draw.obstacles
        assert person["type"] == "cylinder" and person["size"] == [0.25, 0.85]
        speeds.add(person["motion"]["speed"])
        # a base that stays where it is gets hit: the scene asks for avoidance
        times = np.arange(0.0, draw.duration, CHECK_DT)
        track = obstacle_positions(person, times)
        assert _clearance(pts, hull.radii, person, -(track - track[0])).min() < 0.0
        assert draw.hold
        assert skinbench_scene("person-approach", i).robot[0].skin_params["range"] == PERSON_RANGE
    assert speeds == set(PERSON_SPEEDS)


def _walker_at_the_base(speed: float, skin_range: float) -> Draw:
    """A person (radius 0.25 m) walking head-on through the holding base's centre."""
    person = {
        "name": "person",
        "type": "cylinder",
        "size": [0.25, 0.85],
        "pos": [4.0, 0.0, 0.85],
        "kind": "person",
        "motion": {"waypoints": [[-6.0, 0.0, 0.85]], "speed": speed, "start_time": 0.5},
    }
    return Draw([person], 0.5 + 10.0 / speed + 3.0, hold=True, skin_range=skin_range)


def test_the_rule_counts_the_sensors_reaction_time():
    # seen at 1.5 m, a person at 1.6 m/s can be sidestepped 10 ms after (ideal sensors: a
    # tick's reading and a control period), not 0.25 s after (the 8x8 zones' held reading's
    # age bound and a control period)
    from springskin.scenes.feasibility import reaction_steps

    assert reaction_steps("ideal") == 1 and reaction_steps("vl53l5cx-8x8") == 13
    walker = _walker_at_the_base(1.6, 1.5)
    assert feasibility(walker, "ideal") == (True, "escape")
    assert feasibility(walker, "vl53l5cx-8x8") == (False, "escape")


def test_the_rule_refuses_a_person_seen_too_late_and_accepts_one_seen_in_time():
    # at 2 m/s a person seen at the base8 skin's 1 m leaves no escape to any sensing robot
    # (version 0.2's rule, acting the instant the sensor could see, at full speed at once,
    # called it feasible); seen from the person family's range it does
    from springskin.scenes.families import PERSON_RANGE

    for kind in DEFAULT_SENSOR_MODELS:
        assert feasibility(_walker_at_the_base(2.0, 1.0), kind) == (False, "escape")
        assert feasibility(_walker_at_the_base(2.0, PERSON_RANGE), kind) == (True, "escape")


def test_the_rule_counts_the_bases_acceleration(monkeypatch):
    import springskin.scenes.feasibility as rule

    walker = _walker_at_the_base(2.0, 1.0)
    assert not feasibility(walker, "ideal")[0]
    # at the measured stop's rate the base takes 0.6 s to reach its limit; were that
    # instant, the same scene would pass
    assert 1.0 < rule._base_acceleration() < 2.0
    monkeypatch.setattr(rule, "_base_acceleration", lambda: 1e9)
    assert feasibility(walker, "ideal") == (True, "escape")


def test_the_sensing_contestants_run_on_each_sensor_model_and_the_oracle_once(tmp_path):
    pytest.importorskip("mink")
    res = run_skinbench(
        tmp_path,
        scenes=1,
        workers=1,
        contestants=["nsb-linear", "mink (exact geometry)"],
        families=["person-approach"],
        duration=0.3,
        sensor_models=["ideal", "vl53l1x", "vl53l5cx-8x8"],
    )
    got = [(r["contestant"], r["sensor_model"]) for r in res["runs"]]
    assert got == [
        ("nsb-linear", "ideal"),
        ("nsb-linear", "vl53l1x"),
        ("nsb-linear", "vl53l5cx-8x8"),
        ("mink (exact geometry)", "exact"),
    ]
    assert {(s["contestant"], s["sensor_model"]) for s in res["summary"]} == set(got)
    with pytest.raises(SpringskinError, match="sensor model: expected one of"):
        run_skinbench(tmp_path, scenes=1, sensor_models=["sonar"])


@pytest.mark.parametrize("mode", ["kinematic", "dynamic"])
def test_a_time_of_flight_scene_reads_its_sensors_at_real_timing(mode):
    from springskin.sensing.system import ToFSensors
    from springskin.sim.runner import Simulation

    scn = skinbench_scene("person-approach", 0, mode=mode, sensor_model="vl53l5cx-8x8")
    sim = Simulation(scn, kinematic=mode == "kinematic", duration=2.0)
    sensors = sim.runs[0].sensors
    assert isinstance(sensors, ToFSensors) and sensors.spec.clock_spread > 0
    r = sim.run().robots[0].rec
    assert np.isfinite(r["q"]).all()
    # the person came into view: some sensor read it, at 15 Hz, not every tick
    seen = np.isfinite(r["distance"]) & (r["distance"] < 1.0)
    assert seen.any()
    k = int(np.flatnonzero(seen.any(axis=0))[0])
    changes = np.count_nonzero(np.diff(r["distance"][:, k][seen[:, k]]))
    assert changes < 0.1 * seen[:, k].sum()


def test_a_scene_on_another_skin_keeps_the_familys_springs_and_names_it(tmp_path):
    from springskin.sim.runner import Simulation

    for family, own in (("pinch", "base8"), ("lowered-object", "full17")):
        scn = skinbench_scene(family, 0, sensor_model="vl53l5cx-8x8", skin="tof87")
        ctl = Simulation(scn, controller="nsb-linear").runs[0].ctl
        skin = ctl.skin
        assert len(skin) == 87 and scn.robot[0].skin == "tof87"
        base = np.array([link == "base_link" for link in skin.links])
        # the base's sensors keep the family's springs (and the person family's range)
        assert np.allclose(skin.rest_length[base], 0.9) and np.allclose(skin.threshold[base], 0.4)
        assert skinbench_scene(family, 0).robot[0].skin == own
    assert skin.range[base].max() == pytest.approx(1.0)
    far = skinbench_scene("person-approach", 0, skin="tof87")
    far_skin = Simulation(far, controller="nsb-linear").runs[0].ctl.skin
    assert far_skin.range.max() == pytest.approx(2.5)
    res = run_skinbench(
        tmp_path,
        scenes=1,
        workers=1,
        contestants=["nsb-linear"],
        families=["pinch"],
        duration=0.1,
        sensor_models=["vl53l5cx-8x8"],
        skin="tof87",
    )
    assert res["skin"] == "tof87" and [r["skin"] for r in res["runs"]] == ["tof87"]
    with pytest.raises(SpringskinError, match="skin"):
        run_skinbench(tmp_path, scenes=1, skin="no-such-skin")
