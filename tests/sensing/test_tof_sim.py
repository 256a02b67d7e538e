"""Time-of-flight sensors in the simulator, the replay and the command line."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from springskin.cli import app
from springskin.report.replay import ZONE_IDLE_LENGTH, replay_scene_bytes, zone_segments
from springskin.sensing.system import (
    IdealSensors,
    MixedSensors,
    ToFSensors,
    sensor_frame,
    zone_cones,
    zone_rays,
)
from springskin.sensing.tof import tof_spec
from springskin.sim.runner import Simulation
from springskin.sim.scenario import resolve_scenario
from springskin.sim.variants import with_sensor_model


@pytest.fixture(scope="module")
def tof_recording():
    scn = with_sensor_model(resolve_scenario("case1"), "vl53l5cx-4x4", latency_margin=True)
    sim = Simulation(scn, kinematic=True, duration=1.0)
    return sim, sim.run()


def test_the_runner_builds_and_records_the_time_of_flight_sensors(tof_recording) -> None:
    sim, rec = tof_recording
    run = sim.runs[0]
    assert isinstance(run.sensors, ToFSensors) and run.sensors.kind == "vl53l5cx-4x4"
    assert run.margin is not None
    n = len(run.skin)
    assert np.array_equal(rec.robots[0].zone_axes, run.sensors.axes)  # what the replay draws
    frames = rec.replay["t"].shape[0]
    assert run.rec["zone_distance"].shape == (frames, n, 16)
    age = run.rec["sensor_age"]
    spec = run.sensors.spec
    late = rec.replay["t"] > spec.period_s + spec.latency_s + 0.01
    assert np.all(age[late] >= spec.latency_s - 1e-6)
    assert np.all(age[late] <= spec.latency_s + spec.period_s + 2 * rec.scenario.t_s)
    # about rate x duration frames per sensor
    assert abs(run.sensors.casts / n - spec.rate_hz * 1.0) <= 1.5


def test_ideal_stays_todays_sensors_and_records_no_zones() -> None:
    sim = Simulation(resolve_scenario("case1"), kinematic=True, duration=0.05)
    run = sim.runs[0]
    assert isinstance(run.sensors, IdealSensors) and run.margin is None
    rec = sim.run()
    assert "zone_distance" not in rec.robots[0].rec


def test_sensor_groups_mix_models_by_link() -> None:
    from springskin.sim.scenario import SensorGroupSpec

    scn = resolve_scenario("case3")
    grp = SensorGroupSpec(links=["gripper"], kind="ideal")
    grp2 = SensorGroupSpec(links=["arm_link_3"], kind="vl53l1x", rate_hz=25.0)
    sm = scn.sensor_model.model_copy(update={"kind": "vl53l5cx-4x4", "group": [grp, grp2]})
    sim = Simulation(scn.model_copy(update={"sensor_model": sm}), kinematic=True, duration=0.2)
    run = sim.runs[0]
    assert isinstance(run.sensors, MixedSensors)
    kinds = {s.kind: len(idx) for idx, s in run.sensors.parts}
    links = run.skin.links
    assert kinds == {
        "vl53l5cx-4x4": sum(lk not in ("gripper", "arm_link_3") for lk in links),
        "ideal": links.count("gripper"),
        "vl53l1x": links.count("arm_link_3"),
    }
    l1x = next(s for _, s in run.sensors.parts if s.kind == "vl53l1x")
    assert l1x.spec.rate_hz == 25.0
    rec = sim.run()
    assert np.isfinite(rec.robots[0].rec["q"]).all()


def test_zone_segments_point_along_the_zone_axes() -> None:
    spec = tof_spec("vl53l5cx-4x4")
    _, _, axes = zone_rays(spec)
    pos = np.array([[[0.0, 0.0, 0.1], [1.0, 2.0, 0.3]]])
    normal = np.array([[[1.0, 0.0, 0.0], [0.0, 0.6, 0.8]]])
    d = np.full((1, 2, 16), 0.4)
    d[0, 0, 3] = np.inf
    d[0, 1, 5] = np.nan
    seg, col = zone_segments(pos, normal, d, axes, np.array([0.9, 0.9]))
    assert seg.shape == (1, 32, 2, 3) and col.shape == (1, 32, 2, 3)
    end = pos[0, 1] + (axes @ sensor_frame(normal[0, 1]))[0] * 0.4
    np.testing.assert_allclose(seg[0, 16, 1], end, atol=0.003)
    length = np.linalg.norm(seg[0, :, 1] - seg[0, :, 0], axis=1)
    assert length[3] == pytest.approx(ZONE_IDLE_LENGTH, abs=0.005)
    assert length[16 + 5] == 0.0
    assert not np.array_equal(col[0, 0], col[0, 3])  # seen and idle zones differ in colour


def test_the_replay_of_a_time_of_flight_run_builds(tof_recording) -> None:
    _, rec = tof_recording
    assert len(replay_scene_bytes(rec)) > 1000


def test_zone_cones_draw_every_zone_edge() -> None:
    spec = tof_spec("vl53l5cx-4x4")
    segs = zone_cones(np.zeros((2, 3)), np.array([[1.0, 0, 0], [0, 0, 1.0]]), spec, 0.25)
    # per sensor: 25 corner rays and 10 grid lines of 4 segments
    assert segs.shape == (2 * (25 + 40), 2, 3)
    tips = segs[:25, 1]
    np.testing.assert_allclose(np.linalg.norm(tips, axis=1), 0.25)
    assert np.all(tips[:, 0] >= 0.25 * np.cos(np.radians(spec.fov_deg)))


def test_cli_sensor_model_option(tmp_path: Path) -> None:
    runner = CliRunner()
    res = runner.invoke(app, ["run", "case1", "--sensor-model", "sonar", "--out", str(tmp_path)])
    assert res.exit_code == 2 and "unknown sensor model 'sonar'" in res.output
    res = runner.invoke(
        app, ["model", "youbot", "--sensor-model", "vl53l5cx-4x4", "--out", str(tmp_path)]
    )
    assert res.exit_code == 0, res.output
    assert (tmp_path / "youbot_full17_vl53l5cx-4x4.png").stat().st_size > 10_000


def test_the_margin_changes_nothing_for_ideal_sensors() -> None:
    scn = resolve_scenario("case1")
    robot = scn.robot[0].model_copy(update={"initial_q": [2.0, 2.2, 0.9, 0, 1.4, 1.0, 0.5, 0]})
    scn = scn.model_copy(update={"robot": [robot]})
    runs = []
    for margin in (False, True):
        s = with_sensor_model(scn, None, margin)
        runs.append(Simulation(s, kinematic=True, duration=0.3).run().robots[0].rec)
    assert runs[0]["energy"].max() > 0  # springs are compressed, so the margin had work to do
    np.testing.assert_array_equal(runs[0]["q"], runs[1]["q"])


def test_the_margin_raises_lambda_for_old_readings_of_a_closing_robot() -> None:
    scn = resolve_scenario("case1")
    robot = scn.robot[0].model_copy(update={"initial_q": [2.0, 2.2, 0.9, 0, 1.4, 1.0, 0.5, 0]})
    scn = scn.model_copy(update={"robot": [robot]})
    lam = []
    for margin in (False, True):
        s = with_sensor_model(scn, "vl53l5cx-4x4", margin, obstacle_speed=0.5)
        lam.append(Simulation(s, kinematic=True, duration=0.4).run().robots[0].rec["lam"])
    # until the runs part, the states are the same; where they part, the margin (an assumed
    # obstacle speed times the reading's age) has raised the threshold and with it λ
    differ = np.flatnonzero(lam[1] != lam[0])
    assert differ.size and lam[1][differ[0]] > lam[0][differ[0]]
