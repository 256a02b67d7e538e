"""The command line's output: progress off a terminal, run folders, --mode, exit codes, widths.

The CLI tests run through typer's CliRunner, whose output is not a terminal: what it shows is
what ``springskin run case1 | cat`` shows. Widths are tested by handing the command line a
console of 80 and of 60 columns.
"""

from __future__ import annotations

import io
import json
from pathlib import Path

import pytest
from rich.console import Console
from typer.testing import CliRunner

from springskin import cli
from springskin.analysis.verdict import Check, Verdict
from springskin.cli import app

runner = CliRunner()

SCENE = """
name = "shared-name"
story = "A short drive past a ball."
t_s = 0.01
duration = 0.3
mode = "dynamic"
figures = ["paths"]
[sensor_model]
fov_deg = 360.0
self_sensing = false
[[robot]]
skin = "base8"
skin_params = { rest_length = 0.9, threshold = 0.4, range = 1.0 }
initial_q = [0, 0, 0, 0, 1.4, 1.0, 0.5, 0]
controller = "nsb-linear"
task = "planar"
allow_unfinished_path = true  # a short run: it ends before the path does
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


@pytest.fixture
def scene(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """``myscene.toml`` in a fresh working folder (runs/ is written there)."""
    monkeypatch.chdir(tmp_path)
    path = tmp_path / "myscene.toml"
    path.write_text(SCENE)
    return path


def _ok(args: list[str]) -> str:
    res = runner.invoke(app, args)
    assert res.exit_code == 0, res.output
    return res.output


def _mode_of(folder: Path) -> str:
    return json.loads((folder / "recording.json").read_text())["mode"]


# -- run folders ----------------------------------------------------------------------------


def test_run_folders_are_named_after_the_file_and_never_overwritten(scene: Path) -> None:
    first = _ok(["run", "myscene.toml", "--no-compare"])
    assert "wrote runs/myscene/" in first  # the file's stem, not its name "shared-name"
    assert not Path("runs/shared-name").exists()
    stamp = (Path("runs/myscene") / "metrics.json").read_text()
    second = _ok(["run", "myscene.toml", "--no-compare"])
    assert "wrote runs/myscene-2/" in second
    assert "runs/myscene/ holds an earlier run; --force replaces it" in second
    assert (Path("runs/myscene") / "metrics.json").read_text() == stamp  # untouched
    third = _ok(["run", "myscene.toml", "--no-compare"])
    assert "wrote runs/myscene-3/" in third
    _ok(["run", "myscene.toml", "--compare", "--out", "runs/myscene"])  # with compare/
    forced = _ok(["run", "myscene.toml", "--no-compare", "--force"])
    assert "wrote runs/myscene/" in forced and "holds an earlier run" not in forced
    assert not Path("runs/myscene-4").exists()
    assert not Path("runs/myscene/compare").exists()  # nothing of the run it replaced
    # a copy of the file (same name inside) gets a folder of its own
    Path("copy.toml").write_text(SCENE)
    assert "wrote runs/copy/" in _ok(["run", "copy.toml", "--no-compare"])
    # an explicit --out is written as given, an earlier run there or not
    _ok(["run", "myscene.toml", "--no-compare", "--out", "runs/myscene"])
    assert not Path("runs/myscene-4").exists()


def test_force_leaves_a_folder_that_holds_no_run_alone(scene: Path) -> None:
    Path("runs/myscene").mkdir(parents=True)
    Path("runs/myscene/notes.txt").write_text("mine")
    res = runner.invoke(app, ["run", "myscene.toml", "--force"])
    assert res.exit_code == 2, res.output
    assert "runs/myscene: not a springskin run folder (holds files but no run's" in res.output
    assert Path("runs/myscene/notes.txt").read_text() == "mine"


def test_compare_folders_are_numbered_too(scene: Path) -> None:
    args = ["compare", "myscene.toml", "--controllers", "nsb-linear,apf"]
    assert "wrote runs/myscene-compare/" in _ok(args)
    again = _ok(args)
    assert "wrote runs/myscene-compare-2/" in again
    assert set(json.loads(Path("runs/myscene-compare-2/compare.json").read_text())) == {
        "nsb-linear",
        "apf",
    }


def test_a_shipped_scenario_keeps_its_folder_name() -> None:
    from springskin.pipeline import run_folder
    from springskin.sim.scenario import resolve_scenario

    assert run_folder(resolve_scenario("case1")) == Path("runs/case1")
    assert run_folder(resolve_scenario("case5-table"), "-compare") == Path(
        "runs/case5-table-compare"
    )


# -- --mode ---------------------------------------------------------------------------------


def test_mode_is_accepted_beside_kinematic(scene: Path) -> None:
    _ok(["run", "myscene.toml", "--no-compare", "--mode", "kinematic", "--out", "k"])
    assert _mode_of(Path("k")) == "kinematic"
    _ok(["run", "myscene.toml", "--no-compare", "--kinematic", "--out", "k2"])
    assert _mode_of(Path("k2")) == "kinematic"
    _ok(["run", "myscene.toml", "--no-compare", "--out", "d"])
    assert _mode_of(Path("d")) == "dynamic"  # the file's own
    kinematic_file = Path("kin.toml")
    kinematic_file.write_text(SCENE.replace('mode = "dynamic"', 'mode = "kinematic"'))
    _ok(["run", "kin.toml", "--no-compare", "--mode", "dynamic", "--out", "d2"])
    assert _mode_of(Path("d2")) == "dynamic"  # overrides the file's
    _ok(["compare", "myscene.toml", "--controllers", "apf", "--mode", "kinematic", "--out", "c"])
    assert _mode_of(Path("c") / "apf") == "kinematic"


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--mode", "wobbly"], "unknown mode 'wobbly'"),
        (["--mode", "dynamic", "--kinematic"], "--mode: expected one mode"),
    ],
)
def test_a_bad_mode_is_one_line_and_exit_code_2(scene: Path, args: list[str], needle: str) -> None:
    res = runner.invoke(app, ["run", "myscene.toml", *args])
    assert res.exit_code == 2, res.output
    assert needle in res.output and "Traceback" not in res.output
    assert not Path("runs").exists()  # refused before anything ran


@pytest.mark.parametrize("command", ["run", "compare", "ros2-sim"])
def test_every_command_with_kinematic_offers_mode(command: str) -> None:
    text = runner.invoke(app, [command, "-h"], terminal_width=100).output
    assert "--kinematic" in text and "--mode" in text


# -- exit codes -----------------------------------------------------------------------------


def test_exit_codes_are_in_the_help() -> None:
    text = " ".join(runner.invoke(app, ["-h"], terminal_width=80).output.split())
    assert "Exit codes: 0 OK; 2 bad input" in text and "3 `run --check` failed" in text
    run_help = " ".join(runner.invoke(app, ["run", "-h"], terminal_width=80).output.split())
    assert "Exit codes: 0 OK, 2 bad input, 3 --check" in run_help


# -- progress -------------------------------------------------------------------------------


def test_every_phase_of_a_run_shows_progress_off_a_terminal(scene: Path) -> None:
    out = _ok(["run", "myscene.toml", "--compare"])
    lines = out.splitlines()
    for label in (
        "shared-name · nsb-linear",
        "shared-name · nsb-crisp",
        "shared-name · nsb-linear: metrics",
        "figures (1)",
        "report.html",
    ):
        assert f"{label} ..." in lines, label  # said when it starts
        assert any(line.startswith(f"{label}: done") for line in lines), label  # and ends
    assert any("30/30 ticks" in line for line in lines)


def test_report_shows_its_phases(scene: Path) -> None:
    _ok(["run", "myscene.toml", "--compare"])
    out = _ok(["report", "runs/myscene"])
    for label in ("reading the recordings", "metrics of 2 run(s)", "figures (1)", "report.html"):
        assert f"{label} ..." in out and f"{label}: done" in out, label


def test_a_long_phase_says_where_it_is_at_each_quarter() -> None:
    from springskin.progress import phase

    buf = io.StringIO()
    con = Console(file=buf, force_terminal=False, width=80)
    with phase(con, "ticking", total=100, unit="ticks") as p:
        for k in range(1, 101):
            p(k)
    lines = buf.getvalue().splitlines()
    assert lines[0] == "ticking ..."
    assert [line.split(",")[0] for line in lines[1:4]] == [
        "ticking: 25/100 ticks (25 %)",
        "ticking: 50/100 ticks (50 %)",
        "ticking: 75/100 ticks (75 %)",
    ]
    assert lines[4].startswith("ticking: done, 100/100 ticks, ") and len(lines) == 5
    buf.truncate(0)
    buf.seek(0)
    with phase(con, "jump", total=10) as p:
        p(10)  # every quarter passed at once: said once, at the end
    assert len(buf.getvalue().splitlines()) == 2


def test_a_phase_on_a_terminal_is_a_rich_bar() -> None:
    from springskin.progress import phase

    buf = io.StringIO()
    con = Console(file=buf, force_terminal=True, width=80)
    with phase(con, "ticking", total=4, unit="ticks") as p:
        p(4)
    text = buf.getvalue()
    assert "ticking" in text and "4/4" in text and "━" in text
    assert "ticking ..." not in text  # not the plain lines


def test_without_a_console_nothing_is_shown(capsys: pytest.CaptureFixture[str]) -> None:
    from springskin.progress import phase

    with phase(None, "quiet", total=3) as p:
        p(3)
    assert capsys.readouterr().out == ""


def test_ros2_demo_reports_the_simulators_ticks(tmp_path: Path) -> None:
    import subprocess
    import sys

    from springskin.ros2.demo import read_ticks, wait_with_ticks

    ticks = tmp_path / "ticks"
    assert read_ticks(ticks) is None
    script = (
        "import pathlib, time\n"
        f"p = pathlib.Path({str(ticks)!r})\n"
        "for k in (100, 200, 300):\n"
        "    p.write_text(f'{k} 300')\n"
        "    time.sleep(0.3)\n"
    )
    seen: list[tuple[int, int]] = []
    proc = subprocess.Popen([sys.executable, "-c", script])
    rc = wait_with_ticks(proc, 60.0, ticks, lambda d, t: seen.append((d, t)), poll_s=0.05)
    assert rc == 0
    assert seen[-1] == (300, 300) and len(set(seen)) >= 2  # counts while it ran, then the end


# -- one compile ----------------------------------------------------------------------------


def test_the_first_command_compiles_every_kernel_once_and_says_so_once(
    scene: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import springskin.warmup as warmup_module
    from springskin.warmup import WarmupResult

    calls: list[str] = []

    def fake_warmup(progress=None, stage=None) -> WarmupResult:  # noqa: ANN001
        calls.append("warmup")
        for i in range(3):
            progress(f"stage {i}")
            stage(i + 1, 3)
        return WarmupResult(10, 10, 0.1, True)

    ready = iter([False])
    monkeypatch.setattr(warmup_module, "kernels_ready", lambda: next(ready, True))
    monkeypatch.setattr(warmup_module, "warmup", fake_warmup)
    monkeypatch.setattr(warmup_module, "stage_count", lambda: 3)
    out = _ok(["run", "myscene.toml", "--compare"])
    assert calls == ["warmup"]  # the whole set, before the first of two simulations
    assert out.count("compiling springskin's kernels") == 1
    assert out.index("compiling the kernels: done") < out.index("shared-name · nsb-linear ...")
    again = _ok(["run", "myscene.toml", "--no-compare"])  # ready now: nothing compiled
    assert calls == ["warmup"] and "compiling" not in again


def test_warmup_command_compiles_the_same_set_with_a_bar(monkeypatch: pytest.MonkeyPatch) -> None:
    import springskin.warmup as warmup_module
    from springskin.warmup import WarmupResult

    calls: list[str] = []

    def fake_warmup(progress=None, stage=None) -> WarmupResult:  # noqa: ANN001
        calls.append("warmup")
        stage(1, 1)
        return WarmupResult(10, 4, 0.1, True)

    monkeypatch.setattr(warmup_module, "warmup", fake_warmup)
    monkeypatch.setattr(warmup_module, "stage_count", lambda: 1)
    out = _ok(["warmup"])
    assert calls == ["warmup"] and "compiling the kernels: done, 1/1 stages" in out
    assert "4 compiled now" in out


# -- widths ---------------------------------------------------------------------------------

LONG_CHECKS = (
    Check("collisions", False, "3 collisions"),
    Check("self_collisions", True, "no self-collisions"),
    Check("joint_limit_violations", True, "no joint-limit violations"),
    Check("time_to_goal_s", False, "goal not reached in time: the path needs 120 s"),
    Check("final_error_m", False, "goal missed by 44.3 cm: outside reach by 0.31 m"),
)


def _console(monkeypatch: pytest.MonkeyPatch, width: int) -> io.StringIO:
    buf = io.StringIO()
    monkeypatch.setattr(cli, "console", Console(file=buf, width=width, force_terminal=False))
    return buf


@pytest.mark.parametrize("width", [80, 60, 40])
def test_a_verdict_breaks_between_its_criteria_never_inside_one(
    monkeypatch: pytest.MonkeyPatch, width: int
) -> None:
    import springskin.analysis.verdict as verdict_module

    buf = _console(monkeypatch, width)
    monkeypatch.setattr(verdict_module, "verdict", lambda m: Verdict(LONG_CHECKS))
    assert cli.print_verdicts({"nsb-linear": {}, "a-longer-controller-name": {}}) is False
    lines = buf.getvalue().splitlines()
    assert lines[0].startswith("verdict nsb-linear: FAILED:")
    for check in LONG_CHECKS:
        if len(check.text) + 3 <= width:  # one that fits a line is never broken
            assert sum(check.text in line for line in lines) == 2, (check.text, lines)
    # only a head longer than the line may stick out; a criterion that long is broken
    heads = ("verdict nsb-linear: FAILED:", "verdict a-longer-controller-name: FAILED:")
    assert all(len(line) <= width or line.startswith(heads) for line in lines), lines
    joined = " ".join(line.strip() for line in lines)
    assert ", ".join(c.text for c in LONG_CHECKS) in joined  # in order, commas between


def test_a_verdict_that_fits_is_one_line(monkeypatch: pytest.MonkeyPatch) -> None:
    buf = _console(monkeypatch, 120)
    m = {"collisions": 0, "self_collisions": 0, "joint_limit_violations": 0, "final_error_m": 0}
    cli.print_verdicts({"apf": m})
    assert buf.getvalue().count("\n") == 1


COMPARE = {
    "collisions": 13,
    "joint_limit_violations": 29907,
    "min_clearance_m": -0.18071,
    "path_max_error_m": 2.4071,
    "path_rms_error_m": 1.3992,
    "return_time_s": 12.345,
    "chattering": 54.2612,
    "control_step_us_median": 33.456,
}


@pytest.mark.parametrize("width", [80, 60])
def test_the_compare_table_is_whole_at_80_and_60_columns(
    monkeypatch: pytest.MonkeyPatch, width: int
) -> None:
    buf = _console(monkeypatch, width)
    names = ["nsb-linear", "nsb-arctan", "nsb-crisp", "apf", "qp-damper"]
    cli.print_compare({n: COMPARE for n in names})
    text = buf.getvalue()
    assert "…" not in text
    assert all(len(line) <= width for line in text.splitlines())
    for needle in (*names, "29907", "-0.181", "2.41", "1.4", "12.3", "54.3", "33.5", "hits"):
        assert needle in text, needle
    parts = text.count("controllers on the same scene")
    assert parts == (1 if width == 80 else 2)  # split by columns, each part titled


@pytest.mark.parametrize("width", [80, 60])
def test_metrics_of_a_comparison_labels_every_table(
    scene: Path, monkeypatch: pytest.MonkeyPatch, width: int
) -> None:
    _ok(["compare", "myscene.toml", "--controllers", "nsb-linear,nsb-crisp"])
    buf = _console(monkeypatch, width)
    _ok(["metrics", "runs/myscene-compare"])
    lines = buf.getvalue().splitlines()
    assert lines[0].startswith("metrics of shared-name, each controller")
    header = next(line for line in lines if "metric " in line)
    assert "nsb-linear" in header and "nsb-crisp" in header  # not an anonymous "value"
    assert any(line.startswith("controllers on the same scene") for line in lines)
    assert "…" not in buf.getvalue()
    assert all(len(line) <= width for line in lines)
