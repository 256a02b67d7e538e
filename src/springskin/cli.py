"""The ``springskin`` command line: one command for every job.

Errors caused by the user's input (:class:`springskin.SpringskinError`) end the command with
one line on stderr and exit code 2; anything else is a bug and keeps its traceback.
"""

from __future__ import annotations

import functools
import json
import os
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Annotated, Any, TypeVar

import rich.markup
import typer
from rich.console import Console
from rich.markup import escape
from rich.table import Table

from springskin.errors import SpringskinError
from springskin.summary import COMPACT, compare_table, summary_table

app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    help="Reactive whole-body obstacle avoidance from distributed proximity sensing.",
    # help texts are plain text: "[s]" is a unit, "[compare]" a TOML table, not markup
    rich_markup_mode=None,
    context_settings={"help_option_names": ["-h", "--help"]},
)
console = Console()
err_console = Console(stderr=True)

F = TypeVar("F", bound=Callable[..., Any])


def _version(value: bool) -> None:
    if value:
        from springskin import __version__

        console.print(f"springskin {__version__}", highlight=False)
        raise typer.Exit()


@app.callback()
def _main(
    version: Annotated[
        bool,
        typer.Option(
            "--version", callback=_version, is_eager=True, help="Print the version and exit."
        ),
    ] = False,
) -> None:
    """Reactive whole-body obstacle avoidance from distributed proximity sensing."""


def _friendly(fn: F) -> F:
    """Turn a SpringskinError into one line and exit code 2."""

    @functools.wraps(fn)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return fn(*args, **kwargs)
        except SpringskinError as err:
            # several errors of a file: one line each; brackets such as "springskin[ros2]" kept
            for line in str(err).splitlines() or [""]:
                msg = rich.markup.escape(line)
                err_console.print(f"[bold red]error:[/] {msg}", highlight=False, soft_wrap=True)
            raise typer.Exit(2) from None

    return wrapper  # type: ignore[return-value]


def print_summary(metrics: dict[str, Any], title: str) -> None:
    """Print a run's metrics as a table."""
    console.print(summary_table(metrics, title))


def print_verdicts(per: dict[str, dict[str, Any]]) -> bool:
    """Print one verdict line per controller; return True when every run passed."""
    from springskin.analysis.verdict import verdict

    all_ok = True
    for name, m in per.items():
        v = verdict(m)
        all_ok &= v.ok
        colour = "green" if v.ok else "bold red"
        who = f" {name}" if len(per) > 1 else ""
        console.print(f"[{colour}]verdict{who}:[/] {v.line()}", highlight=False)
    return all_ok


@app.command("list")
@_friendly
def list_scenarios() -> None:
    """Shipped scenarios, skins, models and templates, and where.

    Every shipped file with the folder it is in: copy one next to your own files to start.
    """
    from springskin.robot.model import ROBOT_MODELS, model_path
    from springskin.robot.skin import PRESET_NAMES, preset
    from springskin.sim.scenario import load_scenario, shipped_scenarios
    from springskin.templates import TEMPLATES

    shipped = shipped_scenarios()
    table = Table(show_header=True, header_style="bold", title="scenarios", title_justify="left")
    table.add_column("scenario", no_wrap=True)
    table.add_column("story")
    for name, path in shipped.items():
        table.add_row(name, load_scenario(path).story)
    console.print(table)
    if shipped:
        console.print(f"  in {next(iter(shipped.values())).parent}", highlight=False)
    skins = Table(show_header=True, header_style="bold", title="skins", title_justify="left")
    skins.add_column("skin", no_wrap=True)
    skins.add_column("sensors", justify="right")
    skins.add_column("links")
    for name in PRESET_NAMES:
        sk = preset(name)
        skins.add_row(name, str(len(sk)), ", ".join(dict.fromkeys(sk.links)))
    console.print(skins)
    from importlib import resources

    folder = Path(str(resources.files("springskin.skins")))
    console.print(f"  in {folder}", highlight=False)
    for name in ROBOT_MODELS:
        console.print(f"robot model {name}: {model_path(name)}", highlight=False)
    console.print("templates for `springskin new NAME --template T`:", highlight=False)
    for name, what in TEMPLATES.items():
        console.print(f"  {name}: {what}", highlight=False, markup=False)


@app.command()
@_friendly
def schema(
    which: Annotated[str, typer.Argument(help="The file type: 'scenario' or 'skin'.")] = "scenario",
    markdown: Annotated[
        bool, typer.Option(help="Print the reference (docs/scenarios.md) instead.")
    ] = False,
) -> None:
    """The JSON Schema of scenario or skin files.

    For editors that validate TOML against a schema. With --markdown: the scenario reference
    (docs/scenarios.md).
    """
    from springskin.sim.reference import json_schema, scenario_reference

    if markdown:
        sys.stdout.write(scenario_reference())
        return
    sys.stdout.write(json.dumps(json_schema(which), indent=2) + "\n")


@app.command()
@_friendly
def new(
    name: Annotated[str, typer.Argument(help="The scenario's name; writes NAME.toml.")],
    template: Annotated[
        str, typer.Option(help="'base', 'arm' or 'two-robots'.", show_default=True)
    ] = "base",
    out: Annotated[
        Path | None, typer.Option(help="The file to write.", show_default="NAME.toml")
    ] = None,
) -> None:
    """Write a commented, runnable scenario to start from.

    Templates: base (a base drives past a ball), arm (the end effector goes around a ball),
    two-robots (two robots cross paths).
    """
    from springskin.templates import TEMPLATES, write_template

    path = write_template(name, template, out=out)
    console.print(f"wrote {path}: {TEMPLATES[template]}", highlight=False, markup=False)
    console.print(f"run it with: springskin run {path}", highlight=False, markup=False)


@app.command()
@_friendly
def run(
    scenario: Annotated[str, typer.Argument(help="A shipped scenario name or a TOML path.")],
    out: Annotated[
        Path | None, typer.Option(help="Output folder.", show_default="runs/<scenario>")
    ] = None,
    controller: Annotated[
        str | None,
        typer.Option(help="Override every robot's controller.", show_default="the file's"),
    ] = None,
    kinematic: Annotated[
        bool, typer.Option(help="Integrate commands exactly, no dynamics.")
    ] = False,
    duration: Annotated[
        float | None, typer.Option(help="Override the duration [s].", show_default="the file's")
    ] = None,
    compare: Annotated[
        bool | None,
        typer.Option(
            "--compare/--no-compare",
            help="Also run the file's [compare] controllers.",
            show_default="the file's compare.on_run",
        ),
    ] = None,
    check: Annotated[
        bool,
        typer.Option(
            help="Exit with code 3 when the verdict fails (collisions, self-collisions, "
            "joint-limit violations, goal missed)."
        ),
    ] = False,
    video: Annotated[bool, typer.Option(help="Also render an MP4 (extra 'video').")] = False,
    mcap: Annotated[
        bool, typer.Option(help="Also write run.mcap, ROS 2 messages (extra 'ros2').")
    ] = False,
    sensor_model: Annotated[
        str | None,
        typer.Option(
            help="Override the sensor model: ideal, vl53l1x, vl53l5cx-4x4, vl53l5cx-8x8 or "
            "vl53l7cx-8x8."
        ),
    ] = None,
    latency_margin: Annotated[
        bool | None, typer.Option(help="Turn the latency-aware margin on or off.")
    ] = None,
    self_mask: Annotated[
        bool | None, typer.Option(help="Time-of-flight sensors: the self-mask on or off.")
    ] = None,
    memory: Annotated[
        bool | None,
        typer.Option(
            help="The skin's memory of zone returns on or off.",
            show_default="on with time-of-flight sensors",
        ),
    ] = None,
) -> None:
    """Simulate a scenario: summary, verdict, figures, report.html.

    Writes metrics.json, trajectory.npz, the figures and report.html into the output folder
    and prints a summary and a verdict line (collisions, self-collisions, joint-limit
    violations, goal reached). Runs one controller unless --compare is given or the file's
    [compare] on_run is true.
    """
    from springskin.analysis.verdict import CHECK_EXIT_CODE
    from springskin.pipeline import run_scenario
    from springskin.sensing.system import with_sensor_model
    from springskin.sim.assembly import with_memory
    from springskin.sim.scenario import resolve_scenario

    scn = resolve_scenario(scenario)
    if sensor_model is not None or latency_margin is not None or self_mask is not None:
        scn = with_sensor_model(scn, sensor_model, latency_margin, self_mask=self_mask)
    scn = with_memory(scn, memory)
    do_compare = scn.compare.on_run if compare is None else compare
    console.print(_what_runs(scn, controller, do_compare), highlight=False)
    result = run_scenario(
        scn,
        out=out,
        controller=controller,
        kinematic=kinematic,
        duration=duration,
        compare=do_compare,
        video=video,
        mcap=mcap,
        console=console,
    )
    print_summary(result.metrics, f"{result.metrics['scenario']} · {result.metrics['controller']}")
    if result.compare:
        print_compare(result.compare)
    ok = print_verdicts(result.compare or {result.metrics["controller"]: result.metrics})
    console.print(f"wrote {result.out}/ (open {result.out / 'report.html'})")
    if check and not ok:
        raise typer.Exit(CHECK_EXIT_CODE)


def _what_runs(scn: Any, controller: str | None, compare: bool) -> str:
    """One line saying which controllers a run will simulate, and how to change it."""
    main = controller or ",".join(dict.fromkeys(r.controller for r in scn.robot))
    others = [c for c in scn.compare.controllers if c != main]
    if not others:
        return f"running {main}"
    if compare:
        return f"running {main}, then for comparison {', '.join(others)} (--no-compare: one)"
    return f"running {main} only (--compare also runs {', '.join(others)}, listed in the file)"


def print_compare(per: dict[str, dict[str, Any]]) -> None:
    """Print one row per controller (fits 80 columns; the verdict lines say the rest)."""
    console.print(compare_table(per))


@app.command("compare")
@_friendly
def compare_cmd(
    scenario: Annotated[str, typer.Argument(help="A shipped scenario name or a TOML path.")],
    controllers: Annotated[
        str, typer.Option(help="Comma-separated controller names.")
    ] = "nsb-linear,nsb-arctan,nsb-crisp,apf",
    out: Annotated[
        Path | None, typer.Option(help="Output folder.", show_default="runs/<scenario>-compare")
    ] = None,
    kinematic: Annotated[bool, typer.Option(help="Integrate commands exactly.")] = False,
    duration: Annotated[float | None, typer.Option(help="Override the duration [s].")] = None,
    memory: Annotated[
        bool | None,
        typer.Option(
            help="The skin's memory of zone returns on or off.",
            show_default="on with time-of-flight sensors",
        ),
    ] = None,
) -> None:
    """Several controllers on one scenario, side by side.

    Writes compare.json, one folder per controller, overlaid figures and report.html.
    """
    from springskin.pipeline import compare_scenario
    from springskin.sim.assembly import with_memory
    from springskin.sim.scenario import resolve_scenario

    names = [c.strip() for c in controllers.split(",") if c.strip()]
    scn = scenario if memory is None else with_memory(resolve_scenario(scenario), memory)
    result = compare_scenario(
        scn, names, out=out, kinematic=kinematic, duration=duration, console=console
    )
    print_compare(result.compare)
    print_verdicts(result.compare)
    console.print(f"wrote {result.out}/ (open {result.out / 'report.html'})")


@app.command()
@_friendly
def model(
    robot: Annotated[str, typer.Argument(help="A shipped robot or an MJCF/URDF file.")] = "youbot",
    skin: Annotated[
        str | None, typer.Option(help="Skin preset, TOML file or auto:N [full17 / auto:24].")
    ] = None,
    q: Annotated[
        str | None, typer.Option(help="Comma-separated joint values for the picture.")
    ] = None,
    out: Annotated[Path, typer.Option(help="Output folder.")] = Path("runs/model"),
    sensor_model: Annotated[
        str | None,
        typer.Option(help="Draw the zone cones of a time-of-flight model (e.g. vl53l5cx-4x4)."),
    ] = None,
) -> None:
    """The robot's joints and limits, and a picture with its sensors."""
    from springskin.analysis.robot_commands import model_command

    model_command(robot, skin, q, out, console, sensor_model=sensor_model)


@app.command(name="skin")
@_friendly
def skin_cmd(
    robot: Annotated[str, typer.Argument(help="A shipped robot or an MJCF/URDF file.")],
    sensors: Annotated[int, typer.Option(help="Number of sensors N.")] = 24,
    out: Annotated[Path | None, typer.Option(help="The skin TOML to write.")] = None,
    seed: Annotated[int, typer.Option(help="Seed of the layout.")] = 0,
    rest_length: Annotated[float, typer.Option(help="r_k of every spring [m].")] = 0.3,
    threshold: Annotated[float, typer.Option(help="f of every sensor [m].")] = 0.15,
    range_: Annotated[float, typer.Option("--range", help="Sensor range f_s [m].")] = 0.5,
) -> None:
    """Lay N sensors over a robot; write the skin TOML and a picture."""
    from springskin.analysis.robot_commands import skin_command

    skin_command(robot, sensors, out, seed, (rest_length, threshold, range_), console)


@app.command()
@_friendly
def view(
    scenario: Annotated[str, typer.Argument(help="A shipped scenario name or a TOML path.")],
) -> None:
    """MuJoCo's interactive viewer on a scenario (needs a display)."""
    from springskin.sim.scenario import resolve_scenario
    from springskin.sim.world import build_world

    scn = resolve_scenario(scenario)
    if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        raise SpringskinError(
            "no display here (DISPLAY is not set): the interactive viewer needs one; "
            "use `springskin run` and open report.html instead"
        )
    import mujoco.viewer

    world = build_world(scn)
    mujoco.viewer.launch(world.model, world.data)


@app.command()
@_friendly
def metrics(run_dir: Annotated[Path, typer.Argument(help="A run's output folder.")]) -> None:
    """The metrics and verdict of an earlier run.

    Every controller of a comparison (a folder with compare.json) is shown.
    """
    p, cmp = run_dir / "metrics.json", run_dir / "compare.json"
    if not p.exists() and not cmp.exists():
        raise SpringskinError(
            f"{p}: no such file (expected the output folder of `springskin run` or `compare`)"
        )
    per: dict[str, dict[str, Any]] = json.loads(cmp.read_text()) if cmp.exists() else {}
    m = json.loads(p.read_text()) if p.exists() else next(iter(per.values()))
    print_summary(m, f"{m['scenario']} · {m['controller']}")
    if per:
        print_compare(per)
    print_verdicts(per or {m["controller"]: m})


@app.command()
@_friendly
def report(
    run_dir: Annotated[Path, typer.Argument(help="A run's output folder.")],
    video: Annotated[bool, typer.Option(help="Also render replay.mp4 (extra 'video').")] = False,
) -> None:
    """Rebuild metrics, figures and report.html from a run folder.

    Reads the saved recordings (trajectory.npz, recording.json, scenario.json) of the run and
    of its comparison controllers (compare/<controller>/, or the folders of `springskin
    compare`); nothing is simulated again.
    """
    from springskin.pipeline import report_run_dir

    result = report_run_dir(run_dir, video=video, console=console)
    written = ", ".join(str(p.relative_to(result.out)) for p in result.written)
    console.print(
        f"wrote {written} in {result.out}/", highlight=False, markup=False, soft_wrap=True
    )


@app.command()
@_friendly
def bench(
    out: Annotated[Path, typer.Option(help="Output folder.")] = Path("runs/bench"),
    peers: Annotated[bool, typer.Option(help="Also time the QP peer and mink.")] = False,
    quick: Annotated[bool, typer.Option(help="A short smoke run, not for reporting.")] = False,
    skinbench: Annotated[
        bool, typer.Option(help="Run SkinBench instead (skinbench.json, skinbench.png).")
    ] = False,
    scenes: Annotated[int, typer.Option(help="SkinBench: scenes per family.")] = 10,
    workers: Annotated[int, typer.Option(help="SkinBench: worker processes.")] = 2,
    mode: Annotated[
        str,
        typer.Option(
            help="SkinBench: 'kinematic' (integrated commands) or 'dynamic' (MuJoCo's "
            "forward dynamics, the simulator's default)."
        ),
    ] = "kinematic",
    ray: Annotated[
        str | None,
        typer.Option(
            help="SkinBench on Ray: 'local', 'auto' or an address (extra 'cluster').",
            show_default="the process pool",
        ),
    ] = None,
) -> None:
    """Time the controller, kinematics, sensing and the full tick.

    Writes bench.json and bench.png; with --skinbench runs SkinBench instead.
    """
    if skinbench:
        _skinbench(
            out if out != Path("runs/bench") else Path("runs/skinbench"),
            scenes,
            workers,
            ray,
            mode,
        )
        return
    from springskin.bench import run_bench

    with console.status("benchmarking") as status:
        res = run_bench(out, peers=peers, quick=quick, progress=status.update)
    from rich import box

    table = Table(
        title=escape("median / p99 per tick [µs], N sensors"), box=box.SIMPLE_HEAD, **COMPACT
    )
    table.add_column("part · controller", no_wrap=True)
    for n in (8, 17, 100, 1000):
        table.add_column(f"N = {n}", justify="right", no_wrap=True)
    for kind, block in (
        ("controller step", res["controller"]["results"]),
        ("full tick", res["full_tick"]),
    ):
        table.add_row(f"[bold]{kind}[/]")
        for name, rows in block.items():
            cells = [
                f"{rows[n]['median_us']:.1f} / {rows[n]['p99_us']:.0f}" if n in rows else "-"
                for n in (8, 17, 100, 1000)
            ]
            table.add_row(f"  {name}", *cells)
    console.print(table)
    tof = res["tof_tick"]
    ttable = Table(title="full tick, case 1's world, N = 17, by sensor model [µs]")
    ttable.add_column("sensor model")
    ttable.add_column("median / p99", justify="right")
    for label, row in tof.items():
        if isinstance(row, dict) and "p99_us" in row:  # not the target row
            ttable.add_row(label, f"{row['median_us']:.1f} / {row['p99_us']:.0f}")
    console.print(ttable)
    console.print(
        f"vl53l5cx-4x4 / ideal: {tof['ratio_4x4_to_ideal']:.2f}x "
        f"(target <= 60 µs and <= 3x: {'met' if tof['met'] else 'NOT met'})"
    )
    if "ratio_memory" in tof:
        console.print(f"vl53l5cx-4x4 with / without the memory: {tof['ratio_memory']:.2f}x")
    sc = res["skin_controller"]
    console.print(
        f"SkinController step (kinematics + control, N = {sc['N']}, {sc['controller']}): "
        f"{sc['skin_controller']['median_us']:.1f} µs against "
        f"{sc['glue']['median_us']:.1f} µs for the earlier hand-written tick "
        f"(ratio {sc['ratio']:.2f}, taking turns)"
    )
    rt = res["realtime_factor"]
    console.print(
        f"case 1 realtime factor: {rt['case1_dynamic']:.1f}x with dynamics, "
        f"{rt['case1_kinematic']:.1f}x kinematic"
    )
    if "peers" in res:
        console.print_json(json.dumps(res["peers"], default=str))
    console.print(f"wrote {out / 'bench.json'} and {out / 'bench.png'}")


def _skinbench(
    out: Path, scenes: int, workers: int, ray: str | None = None, mode: str = "kinematic"
) -> None:
    from springskin.bench.skinbench import VERSION, run_skinbench

    if scenes < 1:
        raise SpringskinError(f"--scenes: expected a positive number of scenes, got {scenes}")
    if workers < 1:
        raise SpringskinError(f"--workers: expected at least 1, got {workers}")
    with console.status("SkinBench") as status:
        res = run_skinbench(
            out,
            scenes=scenes,
            workers=workers,
            ray_address=ray,
            mode=mode,
            progress=lambda done, total: status.update(f"SkinBench: {done}/{total} runs"),
        )
    from rich import box

    short = {"nsb-linear+escape+closing": "nsb + options", "mink (exact geometry)": "mink exact"}
    table = Table(
        title=f"SkinBench {VERSION}, {scenes} scene(s) per family, {mode} mode",
        caption="coll.: collision rate, all / feasible scenes (n feasible); clear.: clearance "
        "p0 / p5 / p50 (m); goal: median time to goal (s); jerk (per s³); µs: compute per tick",
        box=box.SIMPLE_HEAD,
        collapse_padding=True,
        **COMPACT,
    )
    for col in ("contestant", "succ.", "coll.", "clear.", "goal", "jerk", "µs"):
        table.add_column(col, no_wrap=True, justify="left" if col[0] == "c" else "right")
    family = None
    for r in res["summary"]:
        if r["family"] != family:
            family = r["family"]
            table.add_row(f"[bold]{family}[/]")
        tg, cf = r["time_to_goal_s"], r["collision_rate_feasible"]
        table.add_row(
            f"  {short.get(r['contestant'], r['contestant'])}",
            f"{r['success_rate']:.2f}",
            f"{r['collision_rate']:.2f}/{'-' if cf is None else f'{cf:.2f}'} "
            f"({r['feasible_runs']})",
            f"{r['clearance_p0_m']:.2f}/{r['clearance_p5_m']:.2f}/{r['clearance_p50_m']:.2f}",
            "-" if tg is None else f"{tg:.1f}",
            "-"
            if r["jerk"] is None
            else f"{r['jerk']:.3g}"
            if r["jerk"] < 1
            else f"{r['jerk']:.0f}",
            f"{r['step_us']:.0f}",
        )
    console.print(table)
    console.print(
        f"{res['wall_s']:.0f} s; wrote {out / 'skinbench.json'} and {out / 'skinbench.png'}"
    )


@app.command()
@_friendly
def sweep(
    scenes: Annotated[int, typer.Option(help="Number of random scenes.")] = 100,
    seed: Annotated[int, typer.Option(help="The sweep's seed.")] = 0,
    controllers: Annotated[
        str | None, typer.Option(help="Comma-separated controllers.", show_default="all")
    ] = None,
    workers: Annotated[
        int | None, typer.Option(help="Local processes.", show_default="all cores")
    ] = None,
    ray: Annotated[
        str | None, typer.Option(help="Run on Ray: 'auto' or an address (extra 'cluster').")
    ] = None,
    out: Annotated[
        Path | None, typer.Option(help="Output folder.", show_default="runs/sweep-<seed>")
    ] = None,
    replay: Annotated[
        int | None, typer.Option(help="Rerun one scene (a seed from sweep.json) alone.")
    ] = None,
    dynamic: Annotated[bool, typer.Option(help="Simulate the dynamics.")] = False,
    sensor_model: Annotated[
        str | None,
        typer.Option(
            help="Sensor model of every scene: ideal, vl53l1x, vl53l5cx-4x4, vl53l5cx-8x8 or "
            "vl53l7cx-8x8."
        ),
    ] = None,
    latency_margin: Annotated[
        bool, typer.Option(help="Turn on the controllers' latency-aware margin.")
    ] = False,
) -> None:
    """Every controller on many random scenes: success rates.

    Writes sweep.json and prints a summary; --replay SEED reruns one scene with its report.
    """
    from springskin.sweep import sweep_command

    sweep_command(
        sensor_model=sensor_model,
        latency_margin=latency_margin,
        scenes=scenes,
        seed=seed,
        controllers=controllers,
        workers=workers,
        ray=ray,
        out=out,
        replay=replay,
        dynamic=dynamic,
        console=console,
    )


@app.command()
@_friendly
def warmup() -> None:
    """Compile every kernel ahead of use (once per machine).

    The first run on a machine otherwise compiles them on the way (10 to 20 s); with the
    kernels already cached this takes a few seconds.
    """
    from springskin.warmup import warmup as run_warmup

    with console.status("warming up") as status:
        res = run_warmup(progress=status.update)
    if not res.jit:
        console.print("kernels are switched off (SPRINGSKIN_NO_JIT): nothing to compile")
        return
    console.print(
        f"kernels ready in {res.seconds:.1f} s: {res.compiled} compiled now, the rest "
        "loaded from the cache",
        highlight=False,
    )


# ROS 2: springskin ros2 / ros2-sim / ros2-demo (springskin.ros2.cli)
from springskin.ros2.cli import register as _register_ros2  # noqa: E402

_register_ros2(app, _friendly, console)


def main() -> None:  # pragma: no cover - the console script
    """Entry point."""
    app()


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
