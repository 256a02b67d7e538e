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


def _fmt(v: Any, digits: int = 4) -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.{digits}g}"
    return str(v)


SUMMARY_KEYS = (
    ("collisions", "collisions"),
    ("self_collisions", "self-collisions"),
    ("min_clearance_m", "min clearance [m]"),
    ("path_rms_error_m", "path RMS error [m]"),
    ("path_max_error_m", "path max error [m]"),
    ("joint_limit_violations", "joint-limit violations"),
    ("final_error_m", "final error [m]"),
    ("return_time_s", "return time [s]"),
    ("chattering", "chattering"),
    ("control_step_us_median", "step median [µs]"),
    ("realtime_factor", "realtime factor"),
)


def print_summary(metrics: dict[str, Any], title: str) -> None:
    """Print a run's metrics as a table."""
    table = Table(title=title, show_header=True, header_style="bold")
    table.add_column("metric")
    table.add_column("value", justify="right")
    for key, label in SUMMARY_KEYS:
        table.add_row(escape(label), _fmt(metrics.get(key)))
    console.print(table)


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
) -> None:
    """Simulate a scenario: summary, verdict, figures, report.html.

    Writes metrics.json, trajectory.npz, the figures and report.html into the output folder
    and prints a summary and a verdict line (collisions, self-collisions, joint-limit
    violations, goal reached). Runs one controller unless --compare is given or the file's
    [compare] on_run is true.
    """
    from springskin.analysis.verdict import CHECK_EXIT_CODE
    from springskin.pipeline import run_scenario
    from springskin.sim.scenario import resolve_scenario

    scn = resolve_scenario(scenario)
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


#: Compact tables (no vertical rules) so that they fit 80 columns.
_COMPACT: dict[str, Any] = {"header_style": "bold", "show_edge": False, "pad_edge": False}


def print_compare(per: dict[str, dict[str, Any]]) -> None:
    """Print one row per controller (fits 80 columns; the verdict lines say the rest)."""
    from rich import box

    cols = (
        ("collisions", "hits"),
        ("joint_limit_violations", "limits"),
        ("min_clearance_m", "clear.\n[m]"),
        ("path_max_error_m", "max err\n[m]"),
        ("path_rms_error_m", "RMS\n[m]"),
        ("return_time_s", "return\n[s]"),
        ("chattering", "chatter"),
        ("control_step_us_median", "step\n[µs]"),
    )
    table = Table(title="controllers on the same scene", box=box.SIMPLE_HEAD, **_COMPACT)
    table.add_column("controller", no_wrap=True)
    for _, label in cols:
        table.add_column(escape(label), justify="right", no_wrap=True)
    for name, m in per.items():
        table.add_row(name, *(_fmt(m.get(k), 3) for k, _ in cols))
    console.print(table)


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
) -> None:
    """Several controllers on one scenario, side by side.

    Writes compare.json, one folder per controller, overlaid figures and report.html.
    """
    from springskin.pipeline import compare_scenario

    names = [c.strip() for c in controllers.split(",") if c.strip()]
    result = compare_scenario(
        scenario, names, out=out, kinematic=kinematic, duration=duration, console=console
    )
    print_compare(result.compare)
    print_verdicts(result.compare)
    console.print(f"wrote {result.out}/ (open {result.out / 'report.html'})")


@app.command()
@_friendly
def model(
    robot: Annotated[str, typer.Argument(help="Robot model name.")] = "youbot",
    skin: Annotated[str, typer.Option(help="Skin preset or TOML file.")] = "full17",
    q: Annotated[
        str | None, typer.Option(help="Comma-separated joint values for the picture.")
    ] = None,
    out: Annotated[Path, typer.Option(help="Output folder.")] = Path("runs/model"),
) -> None:
    """The robot's joints and limits, and a picture with its sensors."""
    import numpy as np

    from springskin.robot.model import robot_info
    from springskin.robot.picture import joint_limits, model_picture
    from springskin.robot.skin import PRESET_NAMES, load_skin, preset

    info = robot_info(robot)
    sk = preset(skin, info.link_names) if skin in PRESET_NAMES else None
    if sk is None:
        if not Path(skin).exists():
            from springskin.errors import InvalidName

            raise InvalidName("skin preset or file", skin, PRESET_NAMES)
        sk = load_skin(skin, info.link_names)
    qv = None
    if q is not None:
        try:
            qv = np.array([float(v) for v in q.split(",")])
        except ValueError:
            raise SpringskinError(f"--q: expected {info.n} comma-separated numbers") from None
        if qv.shape != (info.n,):
            raise SpringskinError(f"--q: expected {info.n} values, got {qv.size}")
    from rich import box

    table = Table(
        title=f"{robot}: {info.n} joints (initial_q order)", box=box.SIMPLE_HEAD, **_COMPACT
    )
    for col in ("joint", "type", "lower limit", "upper limit", "speed limit"):
        table.add_column(col, justify="left" if col in ("joint", "type") else "right")

    def limit(v: float, kind: str) -> str:
        if not np.isfinite(v):
            return "none"
        if kind == "hinge":
            return f"{v:.3f} rad ({np.degrees(v):.1f}°)"
        return f"{v:.3f} m"

    for name, kind, lo, hi, vmax in joint_limits(robot):
        speed = f"{vmax:g} {'rad/s' if kind == 'hinge' else 'm/s'}"
        table.add_row(name, kind, limit(lo, kind), limit(hi, kind), speed)
    console.print(table)
    out.mkdir(parents=True, exist_ok=True)
    png = model_picture(robot, sk, qv, out=out / f"{robot}_{sk.name}.png")
    console.print(f"skin {sk.name}: {len(sk)} sensors on {', '.join(sorted(set(sk.links)))}")
    console.print(f"wrote {png}")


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
def bench(
    out: Annotated[Path, typer.Option(help="Output folder.")] = Path("runs/bench"),
    peers: Annotated[bool, typer.Option(help="Also time the QP peer and mink.")] = False,
    quick: Annotated[bool, typer.Option(help="A short smoke run, not for reporting.")] = False,
) -> None:
    """Time the controller, kinematics, sensing and the full tick.

    Writes bench.json and bench.png.
    """
    from springskin.bench import run_bench

    with console.status("benchmarking") as status:
        res = run_bench(out, peers=peers, quick=quick, progress=status.update)
    from rich import box

    table = Table(
        title=escape("median / p99 per tick [µs], N sensors"), box=box.SIMPLE_HEAD, **_COMPACT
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
    rt = res["realtime_factor"]
    console.print(
        f"case 1 realtime factor: {rt['case1_dynamic']:.1f}x with dynamics, "
        f"{rt['case1_kinematic']:.1f}x kinematic"
    )
    if "peers" in res:
        console.print_json(json.dumps(res["peers"], default=str))
    console.print(f"wrote {out / 'bench.json'} and {out / 'bench.png'}")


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
) -> None:
    """Every controller on many random scenes: success rates.

    Writes sweep.json and prints a summary; --replay SEED reruns one scene with its report.
    """
    from springskin.sweep import sweep_command

    sweep_command(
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
