"""The command line: outputs of a run, one-line errors, list, model, bench."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from springskin.cli import app

runner = CliRunner()

SCENE = """
name = "cli-scene"
story = "A short straight drive past a ball."
t_s = 0.01
duration = 6.0
mode = "kinematic"
figures = ["paths", "energy", "base_velocity", "lambda", "error", "joints", "snapshots"]
[sensor_model]
fov_deg = 360.0
self_sensing = false
[[robot]]
skin = "base8"
skin_params = { rest_length = 0.9, threshold = 0.4, range = 1.0 }
initial_q = [0, 0, 0, 0, 1.4, 1.0, 0.5, 0]
controller = "nsb-linear"
task = "planar"
[robot.path]
points = [[0, 0], [1.5, 0]]
speed = 0.3
[[obstacle]]
name = "ball"
type = "sphere"
size = [0.15]
pos = [0.8, 0.5, 0.15]
[compare]
controllers = ["nsb-linear", "nsb-crisp"]
"""

DESIGN_KEYS = {
    "scenario", "controller", "duration_s", "steps", "collisions", "self_collisions",
    "min_clearance_m", "min_sensor_distance_m", "path_rms_error_m", "path_max_error_m",
    "final_error_m", "return_time_s", "chattering", "max_joint_speed",
    "joint_limit_violations", "control_step_us_median", "control_step_us_p99",
    "realtime_factor",
}  # fmt: skip


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("cli")
    scn = root / "scene.toml"
    scn.write_text(SCENE)
    out = root / "out"
    res = runner.invoke(app, ["run", str(scn), "--out", str(out), "--compare"])
    assert res.exit_code == 0, res.output
    assert "min clearance [m]" in res.output
    assert "running nsb-linear, then for comparison nsb-crisp" in res.output
    assert "verdict nsb-crisp: " in res.output and "no collisions" in res.output
    return out


def test_run_writes_metrics_with_the_design_keys(run_dir: Path) -> None:
    m = json.loads((run_dir / "metrics.json").read_text())
    assert DESIGN_KEYS <= set(m)
    assert m["scenario"] == "cli-scene"
    assert m["steps"] == 600
    assert m["collisions"] == 0


def test_run_writes_named_signals_figures_and_report(run_dir: Path) -> None:
    npz = np.load(run_dir / "trajectory.npz")
    for key in ("t", "youbot/q", "youbot/qdot_cmd", "youbot/qdot", "youbot/x", "youbot/x_d",
                "youbot/distance", "youbot/energy", "youbot/sigma", "youbot/lam",
                "youbot/active", "youbot/ctrl_us", "obstacle_pos"):  # fmt: skip
        assert key in npz.files, key
    assert npz["youbot/q"].shape == (600, 8)
    for fig in ("paths", "energy", "base_velocity", "lambda", "error", "joints", "snapshots"):
        png = run_dir / f"{fig}.png"
        assert png.stat().st_size > 10_000, fig
    assert (run_dir / "report.html").exists()
    compare = json.loads((run_dir / "compare.json").read_text())
    assert set(compare) == {"nsb-linear", "nsb-crisp"}


def test_metrics_command_prints_an_earlier_run(run_dir: Path) -> None:
    res = runner.invoke(app, ["metrics", str(run_dir)])
    assert res.exit_code == 0
    assert "cli-scene" in res.output
    assert "joint-limit violations" in res.output
    for name in ("nsb-linear", "nsb-crisp"):  # every controller of the comparison
        assert f"verdict {name}: " in res.output


def test_run_without_compare_runs_one_controller_and_says_so(tmp_path: Path) -> None:
    scn = tmp_path / "scene.toml"
    short = SCENE.replace("duration = 6.0", "duration = 0.5")  # ends before its path: allowed
    scn.write_text(
        short.replace('task = "planar"', 'task = "planar"\nallow_unfinished_path = true')
    )
    res = runner.invoke(app, ["run", str(scn), "--out", str(tmp_path / "out")])
    assert res.exit_code == 0, res.output
    assert "running nsb-linear only (--compare also runs nsb-crisp" in res.output
    assert not (tmp_path / "out" / "compare.json").exists()


def test_run_check_exits_3_when_the_run_went_badly(tmp_path: Path) -> None:
    scn = tmp_path / "scene.toml"
    # the ball deliberately starts on the base: the run collides
    bad = SCENE.replace("duration = 6.0", "duration = 1.0").replace(
        "pos = [0.8, 0.5, 0.15]", "pos = [0.2, 0.0, 0.15]\nallow_start_overlap = true"
    )
    bad = bad.replace('task = "planar"', 'task = "planar"\nallow_unfinished_path = true')
    scn.write_text(bad)
    out = str(tmp_path / "out")
    res = runner.invoke(app, ["run", str(scn), "--out", out, "--no-compare", "--check"])
    assert res.exit_code == 3, res.output
    assert "verdict: FAILED:" in res.output and "collision" in res.output
    plain = runner.invoke(app, ["run", str(scn), "--out", out, "--no-compare"])
    assert plain.exit_code == 0, plain.output  # without --check the verdict only informs


def test_an_overlapping_obstacle_is_refused_at_load(tmp_path: Path) -> None:
    scn = tmp_path / "scene.toml"
    scn.write_text(SCENE.replace("pos = [0.8, 0.5, 0.15]", "pos = [0.2, 0.0, 0.15]"))
    res = runner.invoke(app, ["run", str(scn)])
    assert res.exit_code == 2, res.output
    assert "obstacle[0] ('ball').pos: overlaps robot 'youbot' at t = 0" in res.output


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["run", "case99"], "unknown scenario 'case99'"),
        (["run", "nowhere.toml"], "no such file"),
        (["run", "case1", "--controller", "magic"], "unknown controller 'magic'; valid:"),
        (["compare", "case1", "--controllers", "nsb-linear,wat"], "unknown controller 'wat'"),
        (["model", "youbot", "--skin", "fur"], "unknown skin preset or file 'fur'"),
        (["model", "robby"], "unknown robot model 'robby'"),
        (["model", "youbot", "--q", "1,2"], "expected 8 values"),
        (["metrics", "/nonexistent"], "no such file"),
    ],
)
def test_bad_input_gives_one_line_and_exit_code_2(args: list[str], needle: str) -> None:
    res = runner.invoke(app, args)
    assert res.exit_code == 2, res.output
    assert needle in res.output
    assert "Traceback" not in res.output


def test_malformed_scenario_file_names_file_and_field(tmp_path: Path) -> None:
    p = tmp_path / "bad.toml"
    p.write_text(SCENE.replace("speed = 0.3", "speed = -0.3"))
    res = runner.invoke(app, ["run", str(p)])
    assert res.exit_code == 2
    assert str(p) in res.output.replace("\n", "")
    assert "robot[0].path.speed" in res.output


def test_list_shows_every_case_with_its_story() -> None:
    res = runner.invoke(app, ["list"])
    assert res.exit_code == 0
    for name in ("case1", "case2", "case3", "case4", "case5", "case5-table", "case5-free"):
        assert name in res.output
    out = res.output.replace("\n", " ")
    assert "full17" in out and "youbot.xml" in out and "two-robots" in out
    assert str(Path("springskin") / "scenarios") in out  # where the files are


def test_model_prints_joints_and_writes_a_picture(tmp_path: Path) -> None:
    res = runner.invoke(app, ["model", "youbot", "--skin", "base8", "--out", str(tmp_path)])
    assert res.exit_code == 0, res.output
    assert "arm_joint_5" in res.output and "-165.0°" in res.output
    assert "-2.880 rad (-165.0°)" in res.output  # radians first, degrees beside
    assert "1.5 rad/s" in res.output and "0.8 m/s" in res.output  # speed limits
    assert (tmp_path / "youbot_base8.png").stat().st_size > 20_000


def test_view_without_display_says_so(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    res = runner.invoke(app, ["view", "case1"])
    assert res.exit_code == 2
    assert "no display" in res.output


def test_version_and_short_help() -> None:
    from springskin import __version__

    res = runner.invoke(app, ["--version"])
    assert res.exit_code == 0 and res.output.strip() == f"springskin {__version__}"
    res = runner.invoke(app, ["-h"], terminal_width=80)
    assert res.exit_code == 0 and "Commands:" in res.output
    commands = res.output.split("Commands:")[1].splitlines()
    assert len(commands) > 8 and not any(line.endswith("...") for line in commands)


@pytest.mark.parametrize("command", ["run", "compare", "sweep", "bench", "model", "new", "report"])
def test_help_texts_show_defaults_and_no_stray_gaps(command: str) -> None:
    res = runner.invoke(app, [command, "-h"], terminal_width=80)
    assert res.exit_code == 0, res.output
    text = " ".join(res.output.split())
    assert " ." not in text and "[]" not in text and "( )" not in text
    if command in ("run", "compare", "sweep"):
        assert "[default: (runs/" in text
    if command == "run":
        assert "[s]" in text and "[compare]" in text


def test_compare_table_fits_80_columns(monkeypatch: pytest.MonkeyPatch) -> None:
    import io

    from rich.console import Console

    from springskin import cli

    buf = io.StringIO()
    monkeypatch.setattr(cli, "console", Console(file=buf, width=80))
    m = {"collisions": 13, "joint_limit_violations": 29907, "min_clearance_m": -0.18071,
         "path_max_error_m": 2.4071, "path_rms_error_m": 1.3992, "return_time_s": 12.345,
         "chattering": 54.2612, "control_step_us_median": 33.456}  # fmt: skip
    names = ["nsb-linear", "nsb-arctan", "nsb-crisp", "apf", "qp-damper"]
    cli.print_compare({n: m for n in names})
    text = buf.getvalue()
    assert all(len(line) <= 80 for line in text.splitlines())
    assert "…" not in text
    for needle in (*names, "29907", "-0.181", "limits", "hits"):
        assert needle in text
