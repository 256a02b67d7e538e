"""A run from scenario to report: simulate, measure, save, plot, write the page.

``springskin run`` and ``springskin compare`` are thin wrappers around :func:`run_scenario` and
:func:`compare_scenario`; ``springskin report DIR`` around :func:`report_run_dir`, which
rebuilds a run's metrics, figures and report from its folder alone (the saved
:class:`~springskin.sim.recorder.Recording` of every controller that ran).

A run's folder is named after the scenario's file (:func:`run_folder`: ``runs/<file stem>/``,
so ``runs/case1/`` for the shipped case 1) and never replaces an earlier run silently: when
that folder holds files already, the run goes to the first free ``runs/<stem>-2/``,
``runs/<stem>-3/``, ... unless ``force`` is set. A folder given explicitly (``out``) is used
as given. In it: ``metrics.json``, the recording (``trajectory.npz``,
``recording.json``, ``scenario.json``), the figures (PNG), ``report.html`` with
``replay_still.png``, and, when comparison controllers ran, ``compare.json`` and
``compare/<controller>/`` (each with its metrics and recording). ``springskin compare`` writes
``compare.json``, the figures and the report at the top and one folder per controller.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from rich.console import Console

from springskin._jit import on_compile
from springskin.analysis.metrics import run_metrics
from springskin.control import controller_names
from springskin.errors import InvalidName, InvalidParameter, NotARun
from springskin.progress import phase
from springskin.sim.loading import load_checked
from springskin.sim.recorder import RECORDING_NAME, TRAJECTORY_NAME, Recording
from springskin.sim.runner import Simulation
from springskin.sim.scenario import Scenario

__all__ = [
    "MODES",
    "RunResult",
    "check_controllers",
    "compare_scenario",
    "fresh_folder",
    "run_folder",
    "with_mode",
    "report_run_dir",
    "run_scenario",
    "simulate_with_progress",
]


@dataclass
class RunResult:
    """What a run wrote.

    Attributes:
        out: the output folder.
        metrics: the main run's metrics.
        recordings: controller name -> recording (the main one first).
        compare: controller name -> metrics, when several controllers ran.
        figures: the PNG figures written.
        written: every file written, in the order written.
    """

    out: Path
    metrics: dict[str, Any]
    recordings: dict[str, Recording]
    compare: dict[str, dict[str, Any]] = field(default_factory=dict)
    figures: list[Path] = field(default_factory=list)
    written: list[Path] = field(default_factory=list)


#: The simulation modes (a scenario's ``mode``, the command line's ``--mode``).
MODES = ("dynamic", "kinematic")


def with_mode(scn: Scenario, mode: str | None, kinematic: bool = False) -> Scenario:
    """The scenario in the mode asked for: ``mode`` or ``kinematic``, else the file's own.

    Raises:
        InvalidName: ``mode`` is neither ``kinematic`` nor ``dynamic``.
        InvalidParameter: ``kinematic`` is set together with ``mode="dynamic"``.
    """
    if mode is not None and mode not in MODES:
        raise InvalidName("mode", mode, MODES)
    if kinematic and mode == "dynamic":
        raise InvalidParameter(
            "--mode", "one mode, got both --kinematic and --mode dynamic (drop one)"
        )
    want = "kinematic" if kinematic else mode
    if want is None or want == scn.mode:
        return scn
    return scn.model_copy(update={"mode": want})


def run_folder(scn: Scenario, suffix: str = "") -> Path:
    """The default folder of a scenario's run: ``runs/<file stem><suffix>``.

    The file's stem, not the scenario's ``name``, so that copies of one file (which keep its
    ``name``) get folders of their own; a scenario built in code uses its ``name``.
    """
    src = Path(scn.source)
    stem = src.stem if src.suffix == ".toml" else scn.name
    return Path("runs") / f"{stem}{suffix}"


def fresh_folder(folder: Path, force: bool = False) -> Path:
    """``folder`` when it is empty or absent, else the first free ``folder-N`` (or ``force``).

    N counts from 2: ``runs/myscene/``, then ``runs/myscene-2/``, ``runs/myscene-3/``. With
    ``force`` the earlier run in ``folder`` is removed, so that none of its files (a
    comparison's ``compare/``, a video) is left beside the new run's.

    Raises:
        NotARun: ``force`` and ``folder`` holds files but no run's (they are left alone).
    """
    folder = Path(folder)
    if not _holds_files(folder):
        return folder
    if force:
        if not any((folder / name).exists() for name in RUN_MARKERS):
            raise NotARun(
                folder, "holds files but no run's, so --force leaves them; pick another --out"
            )
        import shutil

        shutil.rmtree(folder)
        return folder
    n = 2
    while _holds_files(folder.with_name(f"{folder.name}-{n}")):
        n += 1
    return folder.with_name(f"{folder.name}-{n}")


#: Files that make a folder a run's (of ``springskin run`` or ``springskin compare``).
RUN_MARKERS = ("metrics.json", "compare.json", RECORDING_NAME)


def _holds_files(folder: Path) -> bool:
    return folder.exists() and (not folder.is_dir() or any(folder.iterdir()))


def check_controllers(names: list[str]) -> None:
    """Refuse unknown controller names (and an empty list) before anything runs.

    Raises:
        InvalidName: a name is not a controller's (the message lists the valid ones).
    """
    if not names:
        _check_controller("(none given)")
    for name in names:
        _check_controller(name)


def _check_controller(name: str) -> None:
    names = controller_names()
    if name not in names:
        raise InvalidName("controller", name, names)


def simulate_with_progress(
    scn: Scenario,
    *,
    controller: str | None,
    kinematic: bool,
    duration: float | None,
    console: Console | None,
    label: str,
) -> Recording:
    """Run one simulation, its ticks shown on ``console`` (see :mod:`springskin.progress`)."""
    with phase(console, f"{label}: building the world"):
        sim = Simulation(scn, controller=controller, kinematic=kinematic, duration=duration)
    with phase(console, label, total=round(sim.duration / scn.t_s), unit="ticks") as ticks:
        compiling: list[str] = []

        def cb(done: int, total: int) -> None:
            if compiling:  # the first tick is done: every kernel is ready
                compiling.clear()
                ticks.update(detail="")
            ticks(done, total)

        def on_kernel(name: str) -> None:
            # a kernel that `springskin warmup` did not compile (cached afterwards)
            compiling.append(name)
            ticks.update(detail=f"compiling kernel {len(compiling)} ({name})")

        with on_compile(on_kernel):
            return sim.run(cb)


def _metrics(rec: Recording, console: Console | None, label: str) -> dict[str, Any]:
    """A run's metrics, the phase shown on ``console``."""
    with phase(console, f"{label}: metrics"):
        return run_metrics(rec)


def _write_run(
    out: Path, rec: Recording, metrics: dict[str, Any], console: Console | None
) -> list[Path]:
    out.mkdir(parents=True, exist_ok=True)
    with phase(console, f"saving the recording in {out}/"):
        return [_write_metrics(out, metrics), *rec.save(out)]


def _write_metrics(out: Path, metrics: dict[str, Any]) -> Path:
    path = out / "metrics.json"
    path.write_text(json.dumps(metrics, indent=2, allow_nan=False))
    return path


def _write_compare(out: Path, per: dict[str, dict[str, Any]]) -> Path:
    path = out / "compare.json"
    path.write_text(json.dumps(per, indent=2, allow_nan=False))
    return path


def _run_one(
    scn: Scenario,
    controller: str,
    out: Path,
    kinematic: bool,
    duration: float | None,
    console: Console | None,
    written: list[Path],
) -> tuple[Recording, dict[str, Any]]:
    """Simulate the scene under one controller, write its metrics and trajectory to ``out``.

    The files written are appended to ``written``.
    """
    rec = simulate_with_progress(
        scn,
        controller=controller,
        kinematic=kinematic,
        duration=duration,
        console=console,
        label=f"{scn.name} · {controller}",
    )
    metrics = _metrics(rec, console, f"{scn.name} · {controller}")
    written += _write_run(out, rec, metrics, console)
    return rec, metrics


def run_scenario(
    scenario: str | Scenario,
    *,
    out: Path | None = None,
    controller: str | None = None,
    kinematic: bool = False,
    duration: float | None = None,
    compare: bool = True,
    video: bool = False,
    mcap: bool = False,
    console: Console | None = None,
    force: bool = False,
) -> RunResult:
    """Simulate a scenario and write metrics, trajectory, figures and the report.

    When ``compare`` is set and the scenario lists comparison controllers, they run too (on
    the same scene) and the figures overlay them; their data go to ``<out>/compare/<name>/``.
    With ``mcap``, the main run is also written as ``run.mcap`` (ROS 2 messages, see
    :mod:`springskin.report.mcap`). Without ``out`` the run goes to :func:`run_folder`, or to
    a numbered folder beside it when that holds an earlier run and ``force`` is not set.
    """
    scn = load_checked(scenario) if isinstance(scenario, str) else scenario
    if controller is not None:
        _check_controller(controller)
    out = Path(out) if out is not None else fresh_folder(run_folder(scn), force)
    main_name = controller or ",".join(dict.fromkeys(r.controller for r in scn.robot))
    recs: dict[str, Recording] = {}
    recs[main_name] = simulate_with_progress(
        scn,
        controller=controller,
        kinematic=kinematic,
        duration=duration,
        console=console,
        label=f"{scn.name} · {main_name}",
    )
    metrics = _metrics(recs[main_name], console, f"{scn.name} · {main_name}")
    written = _write_run(out, recs[main_name], metrics, console)
    if mcap:
        from springskin.report.mcap import write_mcap

        with phase(console, "run.mcap"):
            write_mcap(out / "run.mcap", recs[main_name])
        written.append(out / "run.mcap")
    per: dict[str, dict[str, Any]] = {}
    if compare and scn.compare.controllers:
        per[main_name] = metrics
        for name in scn.compare.controllers:
            if name == main_name:
                continue
            _check_controller(name)
            recs[name], per[name] = _run_one(
                scn, name, out / "compare" / name, kinematic, duration, console, written
            )
        written.append(_write_compare(out, per))
    result = RunResult(out=out, metrics=metrics, recordings=recs, compare=per, written=written)
    _finish(result, main_name, video=video, console=console)
    return result


def compare_scenario(
    scenario: str | Scenario,
    controllers: list[str],
    *,
    out: Path | None = None,
    kinematic: bool = False,
    duration: float | None = None,
    console: Console | None = None,
    force: bool = False,
) -> RunResult:
    """Run each controller on the same scenario; write ``compare.json``, overlays, a report.

    Without ``out``: ``runs/<file stem>-compare``, numbered as :func:`run_scenario` does.
    """
    scn = load_checked(scenario) if isinstance(scenario, str) else scenario
    check_controllers(controllers)
    out = Path(out) if out is not None else fresh_folder(run_folder(scn, "-compare"), force)
    recs: dict[str, Recording] = {}
    per: dict[str, dict[str, Any]] = {}
    written: list[Path] = []
    for name in controllers:
        recs[name], per[name] = _run_one(
            scn, name, out / name, kinematic, duration, console, written
        )
    out.mkdir(parents=True, exist_ok=True)
    written.append(_write_compare(out, per))
    result = RunResult(
        out=out, metrics=per[controllers[0]], recordings=recs, compare=per, written=written
    )
    _finish(result, controllers[0], video=False, console=console)
    return result


def _finish(result: RunResult, main: str, *, video: bool, console: Console | None) -> None:
    """Write the figures, the video (when asked) and the report; add them to ``written``."""
    from springskin.analysis.figures import make_figures
    from springskin.report import write_report

    n = len(result.recordings[main].scenario.figures)
    with phase(console, f"figures ({n})"):
        result.figures = make_figures(result.recordings, main, result.out)
    result.written += result.figures
    if video:
        from springskin.report.video import write_video

        path = result.out / "replay.mp4"
        if console is not None and console.is_terminal:  # the video's own bar, by frame
            write_video(result.recordings[main], path, console=console)
        else:
            with phase(console, "video"):
                write_video(result.recordings[main], path)
        result.written.append(path)
    with phase(console, "report.html"):
        report = write_report(
            result.out,
            result.recordings,
            result.metrics,
            compare=result.compare,
            figures=result.figures,
        )
    result.written += report.written


def _compared(folder: Path) -> list[str]:
    """The controllers of ``folder/compare.json``, in its order (the main one first)."""
    path = folder / "compare.json"
    try:
        per = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as err:
        raise NotARun(path, f"not readable JSON: {err}") from None
    if not isinstance(per, dict) or not per:
        raise NotARun(path, "no controller in it")
    return [str(k) for k in per]


def report_run_dir(
    folder: Path, *, video: bool = False, console: Console | None = None
) -> RunResult:
    """Rebuild ``metrics.json``, the figures and ``report.html`` of a run from its folder.

    Reads only the saved recordings: the folder's own (``springskin run``) and those of
    ``compare/<controller>/`` for the scenario's comparison controllers (in the scenario's
    order), or, for a folder of ``springskin compare``, the ``<controller>/`` folders that
    ``compare.json`` lists (its keys; its metrics are computed again). The outputs equal those
    the run wrote (the report's "written" time aside).

    Args:
        folder: the run's output folder.
        video: also render ``replay.mp4`` (extra ``video``).
        console: where the video's progress goes.

    Raises:
        NotARun: the folder is missing, is not a run's folder, or lacks a file (named).
    """
    folder = Path(folder)
    if not folder.is_dir():
        raise NotARun(folder, "no such folder")
    has_compare = (folder / "compare.json").is_file()
    if (folder / RECORDING_NAME).is_file() or (folder / TRAJECTORY_NAME).is_file():
        # springskin run: the main run here, the scenario's comparison controllers in compare/
        main_dir = folder
        main = Recording.load(folder)
        main_name = ",".join(dict.fromkeys(main.controller_names))
        names = [n for n in main.scenario.compare.controllers if n != main_name]
        subs = {n: folder / "compare" / n for n in names if (folder / "compare" / n).is_dir()}
        has_compare = has_compare or bool(subs)
    else:
        # springskin compare: one folder per controller, in compare.json's order
        if not has_compare:
            raise NotARun(
                folder, f"no {RECORDING_NAME}, and no compare.json listing a comparison's runs"
            )
        names = _compared(folder)
        main_name, main_dir = names[0], folder / names[0]
        main = Recording.load(main_dir)
        subs = {n: folder / n for n in names[1:]}
    recs: dict[str, Recording] = {main_name: main}
    with phase(console, "reading the recordings", total=len(subs) + 1, unit="runs") as p:
        p(1)
        for i, (name, sub) in enumerate(subs.items()):
            recs[name] = Recording.load(sub)
            p(i + 2)
    with phase(console, f"metrics of {len(recs)} run(s)", total=len(recs), unit="runs") as p:
        per = {}
        for i, (name, rec) in enumerate(recs.items()):
            per[name] = run_metrics(rec)
            p(i + 1)
    written = [_write_metrics(main_dir, per[main_name])]
    for name, sub in subs.items():
        written.append(_write_metrics(sub, per[name]))
    if has_compare:
        written.append(_write_compare(folder, per))
    result = RunResult(
        out=folder,
        metrics=per[main_name],
        recordings=recs,
        compare=per if has_compare else {},
        written=written,
    )
    _finish(result, main_name, video=video, console=console)
    return result
