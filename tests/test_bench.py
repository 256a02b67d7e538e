"""`springskin bench --quick` runs every part and writes what it says (no timing asserted)."""

from __future__ import annotations

import json
import math

from typer.testing import CliRunner

from springskin.bench.full import P99_64_US, ROW_64
from springskin.cli import app


def _numbers(tree):
    if isinstance(tree, dict):
        for v in tree.values():
            yield from _numbers(v)
    elif isinstance(tree, float):
        yield tree


def test_quick_bench_writes_every_part(tmp_path):
    """Through the command line, so that its tables are printed from what the bench returns."""
    result = CliRunner().invoke(app, ["bench", "--quick", "--out", str(tmp_path)])
    assert result.exit_code == 0, result.output
    assert "full tick" in result.output and "vl53l5cx-4x4 / ideal" in result.output
    saved = res = json.loads((tmp_path / "bench.json").read_text())
    assert (tmp_path / "bench.png").stat().st_size > 10_000
    assert set(saved) >= {"environment", "controller", "kinematics", "sensing", "full_tick"}
    assert saved["environment"]["numba"]
    for name, rows in res["full_tick"].items():
        assert set(rows) == {"8", "17", "100", "1000"}, name
        assert all(row["median_us"] > 0 for row in rows.values())
    assert res["kinematics"]["tick"]["17"]["numpy"]["median_us"] > 0
    assert res["controller"]["kernel_vs_numpy"]["17"]["speedup"] > 0
    assert res["sensing"]["read_n17"]["kernel"]["median_us"] > 0
    sc = saved["skin_controller"]
    assert sc["N"] == 17 and sc["skin_controller"]["median_us"] > 0 and sc["glue"]["median_us"] > 0
    assert math.isclose(sc["ratio"], sc["skin_controller"]["median_us"] / sc["glue"]["median_us"])
    rt = res["realtime_factor"]
    assert {"case1_dynamic", "case1_kinematic"} <= set(rt)
    assert all(v > 0 for v in rt.values())
    assert all(math.isfinite(v) for v in _numbers(saved["controller"]))
    tof = res["tof_tick"]
    assert tof["vl53l5cx-4x4"] == tof["vl53l5cx-4x4"] | {"sensors": 17, "memory": False}
    for label in (ROW_64, ROW_64 + " (CPU time)"):  # 64 sensors with the memory, two clocks
        assert tof[label]["sensors"] == 64 and tof[label]["memory"] is True, label
        assert 0 < tof[label]["median_us"] <= tof[label]["p99_us"]
    assert tof["vl53l5cx-8x8, N = 64"]["memory"] is False
    assert tof["met_64"] == (tof[ROW_64]["p99_us"] < P99_64_US)
    assert "64 sensors, 8x8 at 15 Hz, memory: p99" in result.output
