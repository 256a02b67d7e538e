"""The examples run, and do what they say: the real-robot loop avoids, its watchdog stops."""

from __future__ import annotations

import contextlib
import importlib.util
import io
import re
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
    assert {p.stem for p in EXAMPLES.glob("*.py")} == {"minimal", "own_law", "real_robot_loop"}


@pytest.fixture(scope="module")
def minimal() -> tuple[dict, str]:
    """The minimal example run once: its names at the end, and what it printed."""
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        names = runpy.run_path(str(EXAMPLES / "minimal.py"), run_name="__main__")
    return names, out.getvalue()


def test_the_minimal_example_of_the_readme_runs(minimal: tuple[dict, str]) -> None:
    _, out = minimal
    assert "SkinController(robot='youbot'" in out and "hand is" in out
    readme = (EXAMPLES.parent / "README.md").read_text()
    code = (EXAMPLES / "minimal.py").read_text().split('"""', 2)[2]
    body = [line for line in code.strip().splitlines()[:-2] if line.strip()]
    assert len(body) < 15
    for line in body:  # the README shows exactly this code
        assert line in readme, line


def test_the_minimal_example_ends_where_it_says_and_prints_it(minimal: tuple[dict, str]) -> None:
    names, out = minimal
    last = out.strip().splitlines()[-1]
    ctl, goal, error = names["ctl"], names["goal"], names["error"]
    said = re.fullmatch(r"after (\S+) s the hand is (\S+) mm from the goal .*", last)
    assert said, last
    seconds, printed_mm = float(said.group(1)), float(said.group(2))
    # the printed error is the hand's distance to the goal where the loop left it
    ctl.prepare(names["q"])
    assert error == pytest.approx(np.linalg.norm(ctl.frame_pose.pos - goal.pos))
    assert printed_mm == pytest.approx(error * 1e3, abs=0.005)
    # and it is what the docstring says: the start's 0.34 m times e^(-γ_g t), under 1 mm
    ctl.prepare(np.zeros(ctl.n))
    start = np.linalg.norm(ctl.frame_pose.pos - goal.pos)
    assert start == pytest.approx(0.34, abs=0.005)
    ticks = int(re.search(r"for _ in range\((\d+)\)", (EXAMPLES / "minimal.py").read_text())[1])
    assert seconds == pytest.approx(ticks * ctl.dt)  # "after 3 s" is the loop's length
    decay = np.exp(-ctl.params.gains.gamma_g * seconds)
    assert error == pytest.approx(start * decay, rel=0.05) and error < 1e-3


def test_the_examples_use_the_public_api_only() -> None:
    import springskin

    for path in EXAMPLES.glob("*.py"):
        text = path.read_text()
        imports = re.findall(
            r"^\s*(?:from|import) (springskin[\w.]*)(?: import ([\w, ]+))?", text, re.M
        )
        assert imports, path.name
        for module, names in imports:
            assert module == "springskin", f"{path.name} imports {module}"
            for name in (n.strip() for n in names.split(",")):
                assert name in springskin.__all__, f"{path.name} imports {name}"


@pytest.fixture(scope="module")
def own_law() -> ModuleType:
    return _load("own_law")


def test_the_own_law_keeps_off_the_ball_the_path_alone_runs_into(own_law: ModuleType) -> None:
    closest, error, fastest = own_law.run(own_law.DampedRepulsion())
    alone, alone_error, _ = own_law.run(own_law.PathOnly())
    assert alone < 0.0 and alone_error < 0.005  # the path alone goes through the ball
    assert closest > 0.05  # the law keeps 5 cm and more
    assert error > 0.05  # ... and the ball holds the hand off its goal, as the docstring says
    assert fastest <= 1.0 + 1e-9  # every command within the joint speed limits


def test_the_own_law_example_prints_what_it_measured(own_law: ModuleType) -> None:
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        runpy.run_path(str(EXAMPLES / "own_law.py"), run_name="__main__")
    lines = out.getvalue().strip().splitlines()
    closest = own_law.run(own_law.DampedRepulsion())[0]
    assert lines[0].startswith(f"damped repulsion: closest to the ball {closest * 100:.1f} cm")
    assert lines[1].startswith("path alone: closest to the ball -")


def test_the_loop_reaches_its_goal_past_the_ball(loop: ModuleType) -> None:
    out = loop.main(["--seconds", "3", "--free-run"])
    assert out["ticks"] == 3000 and out["watchdog_stops"] == 0
    assert 0.0 < out["min_distance_m"] < 0.25  # a spring was compressed, nothing touched
    assert out["final_error_m"] < 0.02
    assert out["tick_median_us"] > 0 and out["tick_p99_us"] >= out["tick_median_us"]


def test_losing_the_sensors_near_the_ball_stops_the_robot_once(
    loop: ModuleType, capsys: pytest.CaptureFixture
) -> None:
    out = loop.main(["--seconds", "1.5", "--free-run", "--sensor-loss-at", "0.6"])
    printed = capsys.readouterr().out
    # one stop (an event), from the timeout after the last reading to the end of the run
    assert out["watchdog_stops"] == 1
    assert out["last_reading_s"] < 0.6
    assert out["stopped_s"] == pytest.approx(1.5 - (out["last_reading_s"] + 0.1), abs=2e-3)
    assert out["final_error_m"] > 0.1  # it stopped on the way
    assert "watchdog stops (times the robot was held still" in printed
    assert f"): 1, stopped for {out['stopped_s']:.3f} s in all" in printed
    assert f"final error (the hand's distance to its goal): {out['final_error_m']:.3f} m" in printed


def test_the_watchdog(loop: ModuleType) -> None:
    dog = loop.Watchdog(timeout=0.1)
    r = loop.Readings(np.array([0.2, np.inf]), np.eye(3)[:2], np.array([True, True]), stamp=0.0)
    d, valid, stop = dog.check(r, now=0.05)
    assert valid.all() and not stop and d[0] == 0.2
    d, valid, stop = dog.check(r, now=0.2)  # stale: failed, but no spring was compressed
    assert not valid.any() and np.isnan(d).all() and not stop
    dog.update(True)
    assert dog.check(r, now=0.2)[2] and dog.stops == 1
    assert dog.check(r, now=0.3)[2] and dog.stops == 1  # the same stop goes on
    assert dog.stopped_ticks == 2
    assert not dog.check(r, now=0.05)[2]  # fresh readings again: no stop
    assert dog.stops == 1 and dog.stopped_ticks == 2
    assert dog.check(r, now=0.4)[2] and dog.stops == 2  # stale again: a second stop
    assert dog.stopped_ticks == 3
