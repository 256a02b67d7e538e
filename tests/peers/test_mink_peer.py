from __future__ import annotations

import math
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from springskin.bench.mink import bench_mink
from springskin.peers import mink_available

SRC = Path(__file__).resolve().parents[2] / "src"


@pytest.mark.skipif(not mink_available(), reason="mink is not installed")
def test_bench_mink_returns_finite_numbers():
    res = bench_mink(ticks=50, warmup=10)
    for key in ("median_us", "p99_us", "mean_us", "final_error_m"):
        assert math.isfinite(res[key]) and res[key] >= 0.0, key
    assert res["median_us"] <= res["p99_us"]
    assert res["ticks"] == 50 and res["frame"] == "youbot/base_center"
    assert res["geom_pairs"] > 0 and res["solver"] == "daqp"


def test_without_mink_the_benchmark_says_so():
    out = subprocess.run(
        [
            sys.executable,
            "-c",
            textwrap.dedent(
                """
                import sys
                sys.modules["mink"] = None  # as if not installed
                from springskin.bench.mink import bench_mink
                from springskin.errors import SpringskinError
                try:
                    bench_mink(ticks=5)
                except SpringskinError as err:
                    print(type(err).__name__, "|", err)
                """
            ),
        ],
        env={"PYTHONPATH": str(SRC), "PATH": ""},
        capture_output=True,
        text=True,
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.startswith("PeerUnavailable | the mink benchmark needs mink")
