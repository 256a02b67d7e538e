"""The Recording: plain typed data, saved to a run's folder and loaded back losslessly."""

from __future__ import annotations

import dataclasses
import json
import shutil
from pathlib import Path

import mujoco
import numpy as np
import pytest
from pydantic import BaseModel

from springskin.errors import NotARun
from springskin.sim import recorder
from springskin.sim.recorder import (
    FORMAT,
    RECORDING_NAME,
    SCENARIO_NAME,
    TRAJECTORY_NAME,
    Recording,
)
from springskin.sim.runner import Simulation
from springskin.sim.scenario import Scenario, resolve_scenario
from springskin.sim.variants import with_sensor_model


@pytest.fixture(scope="module")
def runs() -> dict[str, tuple[Simulation, Recording]]:
    """Short real runs: case4 in dynamic mode (a moving obstacle), case1 with time-of-flight
    sensors in kinematic mode (zone axes and zone signals)."""
    out = {}
    sim = Simulation(resolve_scenario("case4"), duration=0.4)
    out["case4"] = (sim, sim.run())
    tof = with_sensor_model(resolve_scenario("case1"), "vl53l5cx-4x4")
    sim = Simulation(tof, kinematic=True, duration=0.3)
    out["tof"] = (sim, sim.run())
    # case1 with its ball on the base from the start: collision events to record
    scn = resolve_scenario("case1")
    x0, y0 = scn.robot[0].path.points[0][:2]
    on_base = {"pos": (x0 + 0.2, y0, 0.15), "allow_start_overlap": True}
    ball = scn.obstacle[0].model_copy(update=on_base)
    sim = Simulation(scn.model_copy(update={"obstacle": [ball]}), kinematic=True, duration=0.2)
    out["hit"] = (sim, sim.run())
    return out


@pytest.fixture(scope="module")
def saved(runs, tmp_path_factory) -> dict[str, Path]:
    out = {}
    for name, (_, rec) in runs.items():
        folder = tmp_path_factory.mktemp(name)
        rec.save(folder)
        out[name] = folder
    return out


#: Types a Recording may hold: arrays, numbers, text, bytes, containers, its own dataclasses
#: and the validated scenario (pydantic, frozen).
PLAIN = (np.ndarray, np.generic, str, bytes, int, float, bool, type(None))


def _leaves(value, path="recording"):
    """Every (path, value) leaf of a recording, descending into its dataclasses and containers."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        assert type(value).__module__ == recorder.__name__, f"{path}: {type(value)}"
        assert type(value).__dataclass_params__.frozen, f"{path}: {type(value)} is not frozen"
        for f in dataclasses.fields(value):
            yield from _leaves(getattr(value, f.name), f"{path}.{f.name}")
    elif isinstance(value, dict):
        for k, v in value.items():
            yield from _leaves(v, f"{path}[{k!r}]")
    elif isinstance(value, list | tuple):
        for i, v in enumerate(value):
            yield from _leaves(v, f"{path}[{i}]")
    else:
        yield path, value


def assert_same(a, b, path="recording") -> None:
    """Equal field by field: arrays bit-equal (same dtype and shape), the rest ``==``."""
    assert type(a) is type(b), f"{path}: {type(a)} != {type(b)}"
    if dataclasses.is_dataclass(a):
        for f in dataclasses.fields(a):
            assert_same(getattr(a, f.name), getattr(b, f.name), f"{path}.{f.name}")
    elif isinstance(a, np.ndarray):
        assert a.dtype == b.dtype and a.shape == b.shape, f"{path}: {a.dtype}{a.shape}"
        assert a.tobytes() == b.tobytes(), f"{path}: values differ"
    elif isinstance(a, dict):
        assert list(a) == list(b), f"{path}: keys {list(a)} != {list(b)}"
        for k in a:
            assert_same(a[k], b[k], f"{path}[{k!r}]")
    elif isinstance(a, list | tuple):
        assert len(a) == len(b), f"{path}: length"
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            assert_same(x, y, f"{path}[{i}]")
    elif isinstance(a, BaseModel):
        assert a == b, f"{path}: the scenarios differ"
        assert (a.source, a.base_dir) == (b.source, b.base_dir), f"{path}: source"
    else:
        assert a == b, f"{path}: {a!r} != {b!r}"


@pytest.mark.parametrize("name", ["case4", "tof", "hit"])
def test_a_recording_holds_plain_data_only(runs, name) -> None:
    _, rec = runs[name]
    for path, leaf in _leaves(rec):
        if isinstance(leaf, Scenario):
            continue
        assert isinstance(leaf, PLAIN), f"{path}: a live {type(leaf).__name__}"


@pytest.mark.parametrize("name", ["case4", "tof", "hit"])
def test_save_and_load_round_trip_every_field(runs, saved, name) -> None:
    _, rec = runs[name]
    back = Recording.load(saved[name])
    assert_same(rec, back)
    assert back.world.mover_bodies == rec.world.mover_bodies
    if name == "case4":
        assert len(rec.world.mover_bodies) == 1 and rec.mode == "dynamic"
        assert rec.robots[0].rec["q"].shape == (400, 8)
    elif name == "tof":
        assert rec.robots[0].zone_axes.shape == (16, 3) and rec.mode == "kinematic"
    else:
        assert len(rec.robots[0].events) > 0 and rec.robots[0].zone_axes is None
    again = Path(str(saved[name]) + "-again")
    back.save(again)  # a loaded recording saves to the same files
    for f in (RECORDING_NAME, SCENARIO_NAME):
        assert (again / f).read_text() == (saved[name] / f).read_text()


def test_the_recorded_world_model_is_the_runs(runs) -> None:
    sim, rec = runs["case4"]
    m, back = sim.world.model, rec.world.model
    assert isinstance(back, mujoco.MjModel) and back is not m
    assert (back.ngeom, back.nbody, back.nmocap) == (m.ngeom, m.nbody, m.nmocap)
    for attr in ("geom_type", "geom_size", "geom_rgba", "geom_bodyid", "body_pos", "geom_group"):
        assert np.array_equal(getattr(back, attr), getattr(m, attr)), attr
    names = {int(g): n for g, n in sim.world.obstacle_names.items()}
    assert rec.world.obstacle_names == names
    assert [rec.world.geom_name(g) for g in names] == [sim.world.geom_name(g) for g in names]
    assert rec.world.mover_bodies == tuple(mv.body_id for mv in sim.world.movers)


def test_the_robot_recording_describes_the_robot_and_its_controller(runs) -> None:
    sim, rec = runs["case4"]
    run, r = sim.runs[0], rec.robots[0]
    assert r.joint_names == run.kin.info.joint_names and r.frame == run.frame
    assert np.array_equal(r.q_min, run.world.q_min) and np.array_equal(r.q_max, run.world.q_max)
    assert r.skin.names == run.skin.names and np.array_equal(r.skin.threshold, run.skin.threshold)
    p = r.params
    params = run.ctl.params
    assert p["gains"] == {"gamma_o": params.gains.gamma_o, "gamma_g": params.gains.gamma_g}
    assert p["combination"]["kind"] == params.combination.kind
    assert p["controller"] == repr(run.ctl.controller)
    assert r.controller == rec.controller_names[0] == run.ctl.name
    assert r.rec["q"] is run.rec["q"]  # the run's arrays, not copies


def test_trajectory_npz_stays_readable_with_the_same_names(runs, saved) -> None:
    _, rec = runs["case4"]
    with np.load(saved["case4"] / TRAJECTORY_NAME) as z:
        for key in ("t", "obstacle_pos", "youbot/q", "youbot/distance", "youbot/lam",
                    "youbot/sensor_names", "youbot/rest_length", "replay/geom_pos",
                    "replay/t"):  # fmt: skip
            assert key in z.files, key
        assert np.array_equal(z["youbot/x"], rec.robots[0].rec["x"])
    meta = json.loads((saved["case4"] / RECORDING_NAME).read_text())
    assert meta["format"] == FORMAT
    assert meta["robots"][0]["signals"] == list(rec.robots[0].rec)


def _copy(src: Path, tmp_path: Path) -> Path:
    dst = tmp_path / "run"
    shutil.copytree(src, dst)
    return dst


def test_loading_a_missing_or_empty_folder_says_it_is_not_a_run(tmp_path) -> None:
    with pytest.raises(NotARun, match="no such folder"):
        Recording.load(tmp_path / "nothing")
    with pytest.raises(NotARun, match=f"not a springskin run folder \\(no {RECORDING_NAME}\\)"):
        Recording.load(tmp_path)


def test_an_older_run_folder_is_named_as_such(saved, tmp_path) -> None:
    run = _copy(saved["case4"], tmp_path)
    (run / RECORDING_NAME).unlink()
    with pytest.raises(NotARun, match="older springskin"):
        Recording.load(run)


def test_an_unknown_format_is_refused_with_the_version(saved, tmp_path) -> None:
    run = _copy(saved["case4"], tmp_path)
    meta = json.loads((run / RECORDING_NAME).read_text())
    meta["format"] = FORMAT + 1
    (run / RECORDING_NAME).write_text(json.dumps(meta))
    with pytest.raises(NotARun, match=f"format {FORMAT + 1}; this springskin reads format"):
        Recording.load(run)
    del meta["format"]
    (run / RECORDING_NAME).write_text(json.dumps(meta))
    with pytest.raises(NotARun, match="no 'format' field"):
        Recording.load(run)


def test_a_missing_field_file_or_array_is_named(saved, tmp_path) -> None:
    run = _copy(saved["case4"], tmp_path)
    meta = json.loads((run / RECORDING_NAME).read_text())
    del meta["robots"][0]["joint_names"]
    (run / RECORDING_NAME).write_text(json.dumps(meta))
    with pytest.raises(NotARun, match=r"recording.json: .*no robots\[0\].'joint_names'"):
        Recording.load(run)
    shutil.copy(saved["case4"] / RECORDING_NAME, run / RECORDING_NAME)
    with np.load(run / TRAJECTORY_NAME) as z:
        arrays = {k: z[k] for k in z.files if k != "youbot/lam"}
    np.savez_compressed(run / TRAJECTORY_NAME, **arrays)
    with pytest.raises(NotARun, match="trajectory.npz: .*no array 'youbot/lam'"):
        Recording.load(run)
    (run / SCENARIO_NAME).unlink()
    with pytest.raises(NotARun, match=f"no {SCENARIO_NAME}"):
        Recording.load(run)


def test_analysis_and_report_import_of_sim_only_the_recording_and_the_scenario() -> None:
    """They read a run's Recording; the studies (which run scenarios) are the one exception."""
    import ast

    src = Path(recorder.__file__).parent.parent
    allowed = {"springskin.sim.recorder", "springskin.sim.scenario"}
    found = {}
    for pkg in ("analysis", "report"):
        for path in sorted((src / pkg).glob("*.py")):
            if path.name == "studies.py":
                continue
            for node in ast.walk(ast.parse(path.read_text())):
                mods = []
                if isinstance(node, ast.ImportFrom) and node.module:
                    mods = [node.module]
                elif isinstance(node, ast.Import):
                    mods = [a.name for a in node.names]
                for mod in mods:
                    if mod.startswith("springskin.sim") and mod not in allowed:
                        found[f"{pkg}/{path.name}:{node.lineno}"] = mod
                    if mod.startswith(("springskin.robot", "springskin.controller")):
                        robot_commands = ("robot_commands.py", "robot_check.py", "tune.py")
                        pictures = ("picture.py", "coverage_picture.py")  # draw robot models
                        if path.name not in (*pictures, *robot_commands):
                            found[f"{pkg}/{path.name}:{node.lineno}"] = mod
    assert found == {}


def test_metrics_measured_outside_the_loop_travel_with_the_recording(runs, tmp_path) -> None:
    from springskin.analysis.metrics import run_metrics

    _, rec = runs["case4"]
    extra = {"control_step_us_median": 123.5, "ros2": {"rate_hz": 50.0, "exchanges": 20}}
    rec = dataclasses.replace(rec, metrics_extra=extra)  # as ros2-sim records the node's
    rec.save(tmp_path)
    m = run_metrics(Recording.load(tmp_path))
    assert m == run_metrics(rec)
    assert m["control_step_us_median"] == 123.5 and m["ros2"] == extra["ros2"]
    assert run_metrics(runs["case4"][1])["control_step_us_median"] != 123.5


def test_the_recorded_arrays_are_read_only(runs, saved) -> None:
    for rec in (runs["case4"][1], Recording.load(saved["case4"])):
        with pytest.raises(ValueError, match="read-only"):
            rec.robots[0].rec["q"][0, 0] = 1.0
        with pytest.raises(ValueError, match="read-only"):
            rec.replay["geom_pos"][0] = 0.0
        with pytest.raises(ValueError, match="read-only"):
            rec.robots[0].skin.threshold[0] = 0.0
