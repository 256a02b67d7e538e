"""The memory switch reaches a sweep's runs and SkinBench's, and their JSON says how they ran.

Two sweep scenes with the VL53L5CX 8x8 zones, with the memory on and off, in dynamic mode (the
sweep's claims) and kinematic mode (its fast variant): the runs differ, and ``sweep.json``
says whether the memory ran. By default it runs with a time-of-flight model and never with the
ideal sensors.
"""

from __future__ import annotations

import json
from functools import cache
from pathlib import Path
from typing import Any

import pytest
from typer.testing import CliRunner

from springskin.bench.skinbench import run_skinbench
from springskin.cli import app
from springskin.sweep.runner import run_sweep

SEED = 1
SCENES = 2
#: What a run's result holds that the memory changes when the zones see something.
COMPARED = ("min_clearance_m", "min_sensor_distance_m", "path_rms_error_m", "chattering")


@cache
def _sweep(tmp: Path, mode: str, memory: bool | None, kind: str = "vl53l5cx-8x8") -> dict:
    out = tmp / f"{mode}-{kind}-{memory}"
    return run_sweep(
        SCENES,
        SEED,
        ["nsb-linear"],
        1,
        None,
        out,
        dynamic=mode == "dynamic",
        sensor_model=kind,
        memory=memory,
    )


@pytest.fixture(scope="module")
def tmp(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("sweep-memory")


def _values(res: dict[str, Any]) -> list[tuple]:
    return [tuple(r[k] for k in COMPARED) for r in res["results"]]


@pytest.mark.parametrize("mode", ["dynamic", "kinematic"])
def test_the_memory_switch_reaches_every_run_of_a_sweep(tmp, mode):
    on, off = _sweep(tmp, mode, True), _sweep(tmp, mode, False)
    assert on["memory"] is True and off["memory"] is False
    assert on["mode"] == mode
    assert _values(on) != _values(off), "the memory changed nothing in any scene"
    written = json.loads((tmp / f"{mode}-vl53l5cx-8x8-True" / "sweep.json").read_text())
    assert written["memory"] is True


def test_by_default_the_memory_runs_with_time_of_flight_sensors_only(tmp):
    default = _sweep(tmp, "dynamic", None)
    assert default["memory"] is True
    assert _values(default) == _values(_sweep(tmp, "dynamic", True))
    ideal = _sweep(tmp, "dynamic", True, "ideal")
    assert ideal["memory"] is False  # asked for, but the ideal sensors have no zones


def test_sweep_on_the_command_line_takes_no_memory(tmp_path):
    res = CliRunner().invoke(
        app,
        [
            "sweep",
            "--scenes",
            "1",
            "--seed",
            str(SEED),
            "--controllers",
            "nsb-linear",
            "--workers",
            "1",
            "--sensor-model",
            "vl53l5cx-4x4",
            "--no-memory",
            "--out",
            str(tmp_path),
        ],
    )
    assert res.exit_code == 0, res.output
    assert json.loads((tmp_path / "sweep.json").read_text())["memory"] is False


@pytest.mark.parametrize("mode", ["dynamic", "kinematic"])
def test_the_memory_switch_reaches_skinbench(tmp_path, mode):
    def bench(memory: bool | None, out: str) -> dict:
        return run_skinbench(
            tmp_path / out,
            scenes=1,
            workers=1,
            contestants=["nsb-linear"],
            families=["person-approach"],
            mode=mode,
            duration=3.0,
            memory=memory,
        )

    default, off = bench(None, "default"), bench(False, "off")
    assert default["memory"] == "default" and off["memory"] == "off"
    ran = {r["sensor_model"]: r["memory"] for r in default["runs"]}
    assert ran == {"ideal": False, "vl53l5cx-8x8": True}
    assert not any(r["memory"] for r in off["runs"])
    keys = ("clearance_m", "final_error_m", "chattering")

    def tof(res: dict) -> tuple:
        row = next(r for r in res["runs"] if r["sensor_model"] == "vl53l5cx-8x8")
        return tuple(row[k] for k in keys)

    assert tof(default) != tof(off), "the memory changed nothing"
    on_disk = json.loads((tmp_path / "off" / "skinbench.json").read_text())
    assert on_disk["memory"] == "off"


@pytest.mark.parametrize(("flag", "expected"), [("--memory", True), ("--no-memory", False)])
def test_bench_skinbench_on_the_command_line_passes_the_switch(
    monkeypatch, tmp_path, flag, expected
):
    import springskin.bench.skinbench as sb

    asked = {}

    def fake(out, **kw):
        asked.update(kw)
        return {"sensor_models": ["vl53l5cx-8x8"], "summary": [], "memory": "x", "wall_s": 0.0}

    monkeypatch.setattr(sb, "run_skinbench", fake)
    res = CliRunner().invoke(app, ["bench", "--skinbench", "--out", str(tmp_path), flag])
    assert res.exit_code == 0, res.output
    assert asked["memory"] is expected
    CliRunner().invoke(app, ["bench", "--skinbench", "--out", str(tmp_path)])
    assert asked["memory"] is None  # the scenes' default
