"""A run from scenario to report: simulate, measure, save, plot, write the page.

``springskin run`` and ``springskin compare`` are thin wrappers around :func:`run_scenario` and
:func:`compare_scenario`.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

from springskin._jit import on_compile
from springskin.analysis.metrics import run_metrics
from springskin.control import controller_names
from springskin.errors import InvalidName
from springskin.sim.runner import Recording, Simulation
from springskin.sim.scenario import Scenario, resolve_scenario

__all__ = ["RunResult", "run_scenario", "compare_scenario", "simulate_with_progress"]


@dataclass
class RunResult:
    """What a run wrote.

    Attributes:
        out: the output folder.
        metrics: the main run's metrics.
        recordings: controller name -> recording (the main one first).
        compare: controller name -> metrics, when several controllers ran.
        figures: the PNG files written.
    """

    out: Path
    metrics: dict[str, Any]
    recordings: dict[str, Recording]
    compare: dict[str, dict[str, Any]] = field(default_factory=dict)
    figures: list[Path] = field(default_factory=list)


def _check_controller(name: str) -> None:
    from springskin.peers import register_peers

    register_peers()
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
    """Run one simulation with a rich progress bar."""
    if console is None:
        sim = Simulation(scn, controller=controller, kinematic=kinematic, duration=duration)
        return sim.run()
    with console.status(f"{label}: building the world"):
        sim = Simulation(scn, controller=controller, kinematic=kinematic, duration=duration)
    with Progress(
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        TextColumn("{task.completed}/{task.total} ticks"),
        TimeElapsedColumn(),
        TimeRemainingColumn(),
        console=console,
        transient=False,
    ) as progress:
        task = progress.add_task(label, total=1)
        compiling = []

        def cb(done: int, total: int) -> None:
            if compiling:  # the first tick is done: every kernel is ready
                compiling.clear()
                progress.update(task, description=label)
            progress.update(task, completed=done, total=total)

        def on_kernel(name: str) -> None:
            # The first run on a machine compiles the kernels (cached afterwards).
            compiling.append(name)
            progress.update(
                task,
                description=f"{label}: compiling kernel {len(compiling)} ({name}), "
                "once per machine",
            )

        with on_compile(on_kernel):
            return sim.run(cb)


def _write_run(out: Path, rec: Recording, metrics: dict[str, Any]) -> None:
    out.mkdir(parents=True, exist_ok=True)
    (out / "metrics.json").write_text(json.dumps(metrics, indent=2, allow_nan=False))
    rec.save(out / "trajectory.npz")


def _run_one(
    scn: Scenario,
    controller: str,
    out: Path,
    kinematic: bool,
    duration: float | None,
    console: Console | None,
) -> tuple[Recording, dict[str, Any]]:
    """Simulate the scene under one controller, write its metrics and trajectory to ``out``."""
    rec = simulate_with_progress(
        scn,
        controller=controller,
        kinematic=kinematic,
        duration=duration,
        console=console,
        label=f"{scn.name} · {controller}",
    )
    metrics = run_metrics(rec)
    _write_run(out, rec, metrics)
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
) -> RunResult:
    """Simulate a scenario and write metrics, trajectory, figures and the report.

    When ``compare`` is set and the scenario lists comparison controllers, they run too (on
    the same scene) and the figures overlay them; their data go to ``<out>/compare/<name>/``.
    With ``mcap``, the main run is also written as ``run.mcap`` (ROS 2 messages, see
    :mod:`springskin.report.mcap`).
    """
    scn = resolve_scenario(scenario) if isinstance(scenario, str) else scenario
    if controller is not None:
        _check_controller(controller)
    out = Path(out) if out is not None else Path("runs") / scn.name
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
    metrics = run_metrics(recs[main_name])
    _write_run(out, recs[main_name], metrics)
    if mcap:
        from springskin.report.mcap import write_mcap

        write_mcap(out / "run.mcap", recs[main_name].arrays(), scn)
    per: dict[str, dict[str, Any]] = {}
    if compare and scn.compare.controllers:
        per[main_name] = metrics
        for name in scn.compare.controllers:
            if name == main_name:
                continue
            _check_controller(name)
            recs[name], per[name] = _run_one(
                scn, name, out / "compare" / name, kinematic, duration, console
            )
        (out / "compare.json").write_text(json.dumps(per, indent=2, allow_nan=False))
    result = RunResult(out=out, metrics=metrics, recordings=recs, compare=per)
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
) -> RunResult:
    """Run each controller on the same scenario; write ``compare.json``, overlays, a report."""
    scn = resolve_scenario(scenario) if isinstance(scenario, str) else scenario
    if not controllers:
        _check_controller("(none given)")
    for name in controllers:
        _check_controller(name)
    out = Path(out) if out is not None else Path("runs") / f"{scn.name}-compare"
    recs: dict[str, Recording] = {}
    per: dict[str, dict[str, Any]] = {}
    for name in controllers:
        recs[name], per[name] = _run_one(scn, name, out / name, kinematic, duration, console)
    out.mkdir(parents=True, exist_ok=True)
    (out / "compare.json").write_text(json.dumps(per, indent=2, allow_nan=False))
    result = RunResult(out=out, metrics=per[controllers[0]], recordings=recs, compare=per)
    _finish(result, controllers[0], video=False, console=console)
    return result


def _finish(result: RunResult, main: str, *, video: bool, console: Console | None) -> None:
    from springskin.analysis.figures import make_figures
    from springskin.report import write_report

    result.figures = make_figures(result.recordings, main, result.out)
    if video:
        from springskin.report.video import write_video

        write_video(result.recordings[main], result.out / "replay.mp4", console=console)
    write_report(result)
