"""The examples run, and do what they say: the real-robot loop avoids, its watchdog stops."""

from __future__ import annotations

import importlib.util
import runpy
import sys
from pathlib import Path
from types import ModuleType

import numpy as np
import pytest

EXAMPLES = Path(__file__).parent.parent / "examples"


def _load(name: str) -> ModuleType:
    spec = importlib.util.spec_from_file_location(f"example_{name}", EXAMPLES / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod  # dataclasses look their module up
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def loop() -> ModuleType:
    return _load("real_robot_loop")


def test_every_example_is_tested() -> None:
    assert {p.stem for p in EXAMPLES.glob("*.py")} == {"minimal", "real_robot_loop"}


def test_the_minimal_example_of_the_readme_runs(capsys: pytest.CaptureFixture) -> None:
    runpy.run_path(str(EXAMPLES / "minimal.py"), run_name="__main__")
    out = capsys.readouterr().out
    assert "SkinController(robot='youbot'" in out and "hand at" in out
    readme = (EXAMPLES.parent / "README.md").read_text()
    code = (EXAMPLES / "minimal.py").read_text().split('"""', 2)[2]
    body = [line for line in code.strip().splitlines()[:-2] if line.strip()]
    assert len(body) < 15
    for line in body:  # the README shows exactly this code
        assert line in readme, line


def test_the_loop_reaches_its_goal_past_the_ball(loop: ModuleType) -> None:
    out = loop.main(["--seconds", "3", "--free-run"])
    assert out["ticks"] == 3000 and out["watchdog_stops"] == 0
    assert 0.0 < out["min_distance_m"] < 0.25  # a spring was compressed, nothing touched
    assert out["final_error_m"] < 0.02
    assert out["tick_median_us"] > 0 and out["tick_p99_us"] >= out["tick_median_us"]


def test_losing_the_sensors_near_the_ball_stops_the_robot(loop: ModuleType) -> None:
    out = loop.main(["--seconds", "1.5", "--free-run", "--sensor-loss-at", "0.6"])
    assert out["watchdog_stops"] > 0
    assert out["final_error_m"] > 0.1  # it stopped on the way


def test_the_watchdog(loop: ModuleType) -> None:
    dog = loop.Watchdog(timeout=0.1)
    r = loop.Readings(np.array([0.2, np.inf]), np.eye(3)[:2], np.array([True, True]), stamp=0.0)
    d, valid, stop = dog.check(r, now=0.05)
    assert valid.all() and not stop and d[0] == 0.2
    d, valid, stop = dog.check(r, now=0.2)  # stale: failed, but no spring was compressed
    assert not valid.any() and np.isnan(d).all() and not stop
    dog.update(True)
    assert dog.check(r, now=0.2)[2] and dog.stops == 1
    assert not dog.check(r, now=0.05)[2]  # fresh readings again: no stop
