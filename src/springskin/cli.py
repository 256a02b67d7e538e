"""The ``springskin`` command line: one command for every job.

Exit codes (:data:`EXIT_CODES`): 0 when the command did its job; 2 for bad input (a
:class:`springskin.SpringskinError`: one line on stderr per problem, naming the file and
field); 3 when ``run --check`` found a failed verdict. Anything else is a bug and keeps its
traceback.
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
from springskin.progress import phase
from springskin.summary import (
    COMPACT,
    compare_table,
    fit_width,
    health_table,
    side_by_side_table,
    summary_table,
    verdict_lines,
)

#: What the command line's exit codes mean (shown in ``springskin -h`` and the README).
EXIT_CODES = "Exit codes: 0 OK; 2 bad input (one line on stderr); 3 `run --check` failed."

app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    help="Reactive whole-body obstacle avoidance from distributed proximity sensing.",
    epilog=EXIT_CODES,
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


def print_table(table: Table) -> None:
    """Print a table whole, split by its columns when the console is too narrow for it."""
    for part in fit_width(table, console):
        console.print(part)


def print_summary(metrics: dict[str, Any], title: str) -> None:
    """Print a run's metrics as a table (and the skin's health when not all was ok)."""
    print_table(summary_table(metrics, title))
    health = health_table(metrics)
    if health is not None:
        print_table(health)


def print_verdicts(per: dict[str, dict[str, Any]]) -> bool:
    """Print each controller's verdict; return True when every run passed.

    A verdict is one line when it fits the console, else it breaks between its criteria
    (:func:`springskin.summary.verdict_lines`), never inside one.
    """
    from springskin.analysis.verdict import verdict

    all_ok = True
    for name, m in per.items():
        v = verdict(m)
        all_ok &= v.ok
        who = f" {name}" if len(per) > 1 else ""
        head = f"verdict{who}: {'OK' if v.ok else 'FAILED'}:"
        style = "green" if v.ok else "bold red"
        for line in verdict_lines(head, [c.text for c in v.checks], console.width, style):
            console.print(line, highlight=False, soft_wrap=True)
    return all_ok


def _ensure_kernels() -> None:
    """Compile every kernel first, once per machine, with a progress bar (see warmup)."""
    from springskin.warmup import ensure_kernels

    ensure_kernels(console)


def print_written(out: Path, asked: Path | None, default: Path) -> None:
    """Print the folder a run wrote, and why it is not the default one when it is not."""
    console.print(f"wrote {out}/ (open {out / 'report.html'})", highlight=False, soft_wrap=True)
    if asked is None and out != default:
        console.print(f"  ({default}/ holds an earlier run; --force replaces it)", highlight=False)


MODE_HELP = "'kinematic' (integrated commands) or 'dynamic' (MuJoCo's forward dynamics)."
FORCE_HELP = (
    "Replace the earlier run in the default folder; without it a new numbered folder "
    "(runs/NAME-2) is written. An explicit --out is always written as given."
)


#: ``--memory/--no-memory`` of run, compare, sweep and bench --skinbench: the skin's memory
#: of zone returns.
MemoryOption = Annotated[
    bool | None,
    typer.Option(
        help="The skin's memory of zone returns on or off.",
        show_default="on with time-of-flight sensors",
    ),
]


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
        Path | None,
        typer.Option(help="Output folder, written as given.", show_default="runs/<file stem>"),
    ] = None,
    force: Annotated[bool, typer.Option("--force", help=FORCE_HELP)] = False,
    controller: Annotated[
        str | None,
        typer.Option(help="Override every robot's controller.", show_default="the file's"),
    ] = None,
    kinematic: Annotated[
        bool, typer.Option(help="Integrate commands exactly, no dynamics (--mode kinematic).")
    ] = False,
    mode: Annotated[str | None, typer.Option(help=MODE_HELP, show_default="the file's")] = None,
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
    memory: MemoryOption = None,
    skin: Annotated[
        str | None,
        typer.Option(
            help="Every robot on this skin (preset, TOML); the file's springs stay.",
            show_default="the file's",
        ),
    ] = None,
) -> None:
    """Simulate a scenario: verdict, figures, report.

    Writes metrics.json, trajectory.npz, the figures and report.html into the output folder
    and prints a summary and a verdict line (collisions, self-collisions, joint-limit
    violations, goal reached). Runs one controller unless --compare is given or the file's
    [compare] on_run is true. The folder is runs/<file stem> (runs/case1 for case1); when that
    holds an earlier run, runs/<file stem>-2 and so on, unless --force. Exit codes: 0 OK, 2
    bad input, 3 --check found a failed verdict.
    """
    from springskin.analysis.verdict import CHECK_EXIT_CODE
    from springskin.pipeline import (
        check_controllers,
        fresh_folder,
        run_folder,
        run_scenario,
        with_mode,
    )
    from springskin.sim.assembly import with_memory, with_skin
    from springskin.sim.loading import load_checked
    from springskin.sim.variants import with_sensor_model

    # every problem of the file at once, the model's too
    scn = with_skin(with_mode(load_checked(scenario), mode, kinematic), skin)
    if controller is not None:
        check_controllers([controller])
    if sensor_model is not None or latency_margin is not None or self_mask is not None:
        scn = with_sensor_model(scn, sensor_model, latency_margin, self_mask=self_mask)
    scn = with_memory(scn, memory)
    do_compare = scn.compare.on_run if compare is None else compare
    dest = out if out is not None else fresh_folder(run_folder(scn), force)
    _ensure_kernels()
    console.print(_what_runs(scn, controller, do_compare), highlight=False)
    result = run_scenario(
        scn,
        out=dest,
        controller=controller,
        duration=duration,
        compare=do_compare,
        video=video,
        mcap=mcap,
        console=console,
    )
    print_summary(result.metrics, _summary_title(result.metrics))
    if result.compare:
        print_compare(result.compare)
    ok = print_verdicts(result.compare or {result.metrics["controller"]: result.metrics})
    print_written(result.out, out, run_folder(scn))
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


def _summary_title(m: dict[str, Any]) -> str:
    return f"metrics of {m['scenario']} · {m['controller']}"


def print_compare(per: dict[str, dict[str, Any]]) -> None:
    """Print one row per controller (fits 80 columns, split when narrower; see the verdicts)."""
    print_table(compare_table(per))


@app.command("compare")
@_friendly
def compare_cmd(
    scenario: Annotated[str, typer.Argument(help="A shipped scenario name or a TOML path.")],
    controllers: Annotated[
        str, typer.Option(help="Comma-separated controller names.")
    ] = "nsb-linear,nsb-arctan,nsb-crisp,apf",
    out: Annotated[
        Path | None,
        typer.Option(
            help="Output folder, written as given.", show_default="runs/<file stem>-compare"
        ),
    ] = None,
    force: Annotated[bool, typer.Option("--force", help=FORCE_HELP)] = False,
    kinematic: Annotated[
        bool, typer.Option(help="Integrate commands exactly (--mode kinematic).")
    ] = False,
    mode: Annotated[str | None, typer.Option(help=MODE_HELP, show_default="the file's")] = None,
    duration: Annotated[float | None, typer.Option(help="Override the duration [s].")] = None,
    memory: MemoryOption = None,
) -> None:
    """Several controllers on one scenario, side by side.

    Writes compare.json, one folder per controller, overlaid figures and report.html; a new
    numbered folder when the default one holds an earlier comparison, unless --force.
    """
    from springskin.pipeline import (
        check_controllers,
        compare_scenario,
        fresh_folder,
        run_folder,
        with_mode,
    )
    from springskin.sim.assembly import with_memory
    from springskin.sim.loading import load_checked

    names = [c.strip() for c in controllers.split(",") if c.strip()]
    scn = with_memory(with_mode(load_checked(scenario), mode, kinematic), memory)
    check_controllers(names)
    dest = out if out is not None else fresh_folder(run_folder(scn, "-compare"), force)
    _ensure_kernels()
    result = compare_scenario(scn, names, out=dest, duration=duration, console=console)
    print_compare(result.compare)
    print_verdicts(result.compare)
    print_written(result.out, out, run_folder(scn, "-compare"))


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
    """A robot's joints, limits and sensors, drawn."""
    from springskin.analysis.robot_commands import model_command

    _ensure_kernels()
    model_command(robot, skin, q, out, console, sensor_model=sensor_model)


robot_app = typer.Typer(no_args_is_help=True, help="Look at a robot file.")
app.add_typer(robot_app, name="robot")


@robot_app.command("check")
@_friendly
def robot_check(
    robot: Annotated[str, typer.Argument(help="A shipped robot or an MJCF/URDF file.")],
    write: Annotated[
        bool, typer.Option(help="Save the allowed-collision matrix as FILE.acm.toml beside it.")
    ] = False,
    joints: Annotated[
        str | None, typer.Option(help="Comma-separated joints to drive (the others locked).")
    ] = None,
    base: Annotated[str, typer.Option(help="fixed, or planar (an omnidirectional base).")] = (
        "fixed"
    ),
    package: Annotated[
        list[str] | None, typer.Option(help="NAME=DIR of a ROS package (repeatable).")
    ] = None,
    samples: Annotated[int, typer.Option(help="Poses drawn for the collision matrix.")] = 1000,
    skin: Annotated[str, typer.Option(help="Skin whose coverage is shown.")] = "auto:24",
) -> None:
    """Joints, limits, frames, repairs, the allowed-collision matrix and the skin's coverage."""
    from springskin.analysis.robot_check import robot_check_command

    pk = dict(p.split("=", 1) for p in package or [] if "=" in p)
    jn = [j.strip() for j in joints.split(",")] if joints else None
    robot_check_command(
        console, robot=robot, packages=pk, joints=jn, base=base, samples=samples, skin=skin,
        write=write,
    )  # fmt: skip


@app.command()
@_friendly
def tune(
    robot: Annotated[str, typer.Argument(help="A shipped robot or an MJCF/URDF file.")],
    skin: Annotated[str, typer.Option(help="Skin preset, TOML file or auto:N.")] = "auto:24",
    obstacle_speed: Annotated[float, typer.Option(help="Approach speed to stop [m/s].")] = 0.3,
    sensor_range: Annotated[float, typer.Option("--range", help="Sensor range f_s [m].")] = 0.5,
    rate_hz: Annotated[float, typer.Option(help="Sensor frame rate [Hz].")] = 50.0,
    latency: Annotated[float, typer.Option(help="Sensor latency [s].")] = 0.0,
    clearance: Annotated[float, typer.Option(help="Clearance to stop at [m].")] = 0.05,
) -> None:
    """Springs and gain that stop a seen approach.

    The rule (springskin.analysis.tune) is printed with its numbers, and the scenario lines.
    """
    from springskin.analysis.tune import tune_command

    tune_command(
        console, robot, skin, obstacle_speed=obstacle_speed, sensor_range=sensor_range,
        rate_hz=rate_hz, latency_s=latency, clearance=clearance,
    )  # fmt: skip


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
    sensor_model: Annotated[
        str | None,
        typer.Option(help="Place and tilt for a time-of-flight model's zones (vl53l5cx-8x8)."),
    ] = None,
    coverage: Annotated[
        bool, typer.Option("--coverage", help="Print the zones' coverage, draw the blind spots.")
    ] = False,
    skin: Annotated[
        str | None, typer.Option(help="Measure this skin (preset or TOML), lay none out.")
    ] = None,
    keep: Annotated[
        str | None, typer.Option(help="A skin whose sensors stay; N more are added.")
    ] = None,
    q: Annotated[
        str | None, typer.Option(help="Comma-separated joint values of the pose measured.")
    ] = None,
    shell: Annotated[
        float | None, typer.Option(help="Shell distance f [m] (default: the thresholds).")
    ] = None,
    obstacle: Annotated[
        float, typer.Option(help="Smallest obstacle [m]: no shell nearer than D/2 to a link.")
    ] = 0.0,
    candidates: Annotated[
        int, typer.Option(help="Candidate points of a layout for zones (fewer: faster).")
    ] = 600,
) -> None:
    """Lay N sensors over a robot: a skin TOML, or what zones see.

    With --sensor-model the sensors are placed and tilted so that the model's zones see as
    much as they can of each link's threshold shell (--keep adds them to a skin); --coverage
    prints, per link, the share of the shell seen and its widest blind region, and draws the
    blind points; --skin measures a skin instead of laying one out.
    """
    from springskin.analysis.robot_commands import skin_command

    _ensure_kernels()
    skin_command(
        robot, sensors, out, seed, (rest_length, threshold, range_), console,
        sensor_model=sensor_model, coverage=coverage or skin is not None, skin=skin, keep=keep,
        q=q, shell=shell, obstacle=obstacle, candidates=candidates,
    )  # fmt: skip


@app.command()
@_friendly
def safety(
    robot: Annotated[str, typer.Argument(help="A shipped robot or an MJCF/URDF file.")] = "youbot",
    skin: Annotated[
        str, typer.Option(help="Skin preset, TOML file or auto:N (tof87: the real-sensor one).")
    ] = "tof87",
    sensor_model: Annotated[
        str, typer.Option(help="ideal or a time-of-flight model (e.g. vl53l5cx-8x8).")
    ] = "vl53l5cx-8x8",
    t_s: Annotated[float, typer.Option(help="Control period [s].")] = 0.001,
    human_speed: Annotated[float, typer.Option(help="Human approach speed v_h [m/s].")] = 1.6,
    intrusion: Annotated[float, typer.Option(help="Intrusion distance C [m].")] = 0.0,
    robot_uncertainty: Annotated[
        float, typer.Option(help="Robot position uncertainty Z_r [m].")
    ] = 0.0,
    kinematic: Annotated[
        bool, typer.Option("--kinematic", help="Measure the stop without dynamics.")
    ] = False,
    json_out: Annotated[
        Path | None, typer.Option("--json", help="Also write the terms to this JSON file.")
    ] = None,
) -> None:
    """ISO/TS 15066's separation distance S_p."""
    from rich.table import Table

    from springskin.safety import separation_distance

    with console.status("measuring the robot's stop in the simulator"):
        sp = separation_distance(
            robot,
            skin=skin,
            sensor_model=sensor_model,
            t_s=t_s,
            human_speed=human_speed,
            intrusion=intrusion,
            robot_uncertainty=robot_uncertainty,
            mode="kinematic" if kinematic else "dynamic",
        )
    table = Table(title=f"S_p = S_h + S_r + S_s + C + Z_d + Z_r: {robot}, {sensor_model}")
    table.add_column("term")
    table.add_column("[m]", justify="right", no_wrap=True)
    table.add_column("how")
    table.add_column("from")
    for term in sp.terms:
        table.add_row(term.symbol, f"{term.value:.3f}", term.formula, term.source)
    console.print(table)
    console.print(
        f"S_p = {sp.total:.3f} m (T_r = {sp.reaction_time_s * 1e3:.1f} ms, "
        f"T_s = {sp.stop.time_s * 1e3:.0f} ms, v_r = {sp.robot_speed_m_s:.2f} m/s)",
        highlight=False,
    )
    if sp.total <= sp.sensor_range_m:
        console.print(
            f"the sensors see to {sp.sensor_range_m:.2f} m: a person approaching at "
            f"{human_speed:g} m/s is seen {sp.sensor_range_m - sp.total:.2f} m before S_p",
            highlight=False,
        )
    else:
        console.print(
            f"[bold red]S_p exceeds the sensors' range ({sp.sensor_range_m:.2f} m) by "
            f"{sp.total - sp.sensor_range_m:.2f} m[/]: a person at {human_speed:g} m/s is seen "
            "too late for the robot to stop before contact",
            highlight=False,
        )
    if json_out is not None:
        import json

        json_out.parent.mkdir(parents=True, exist_ok=True)
        json_out.write_text(json.dumps(sp.as_dict(), indent=2) + "\n")
        console.print(f"wrote {json_out}", highlight=False)


@app.command()
@_friendly
def view(
    scenario: Annotated[str, typer.Argument(help="A shipped scenario name or a TOML path.")],
) -> None:
    """MuJoCo's viewer on a scenario (a display)."""
    from springskin.sim.loading import load_checked
    from springskin.sim.world import build_world

    scn = load_checked(scenario)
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
    if per:  # a comparison: every controller's metrics side by side, then the short table
        first = next(iter(per.values()))
        title = f"metrics of {first['scenario']}, each controller"
        print_table(side_by_side_table(title, per))
        print_compare(per)
    else:
        m = json.loads(p.read_text())
        print_summary(m, _summary_title(m))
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
    sensor_model: Annotated[
        str | None,
        typer.Option(
            help="SkinBench: the sensor models the sensing contestants run on, "
            "comma-separated (ideal, vl53l1x, vl53l5cx-4x4, vl53l5cx-8x8, vl53l7cx-8x8).",
            show_default="ideal,vl53l5cx-8x8",
        ),
    ] = None,
    memory: Annotated[
        bool | None,
        typer.Option(
            help="SkinBench: the skin's memory of zone returns on or off.",
            show_default="on with time-of-flight sensors",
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
            None if sensor_model is None else [k.strip() for k in sensor_model.split(",")],
            memory,
        )
        return
    from springskin.bench import run_bench

    _ensure_kernels()
    with phase(console, "benchmarking") as p:
        res = run_bench(out, peers=peers, quick=quick, progress=lambda text: p.update(detail=text))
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
    print_table(table)
    tof = res["tof_tick"]
    ttable = Table(title="full tick, case 1's world, N = 17, by sensor model [µs]")
    ttable.add_column("sensor model")
    ttable.add_column("median / p99", justify="right")
    for label, row in tof.items():
        if isinstance(row, dict) and "p99_us" in row:  # not the target row
            ttable.add_row(label, f"{row['median_us']:.1f} / {row['p99_us']:.0f}")
    print_table(ttable)
    console.print(
        f"vl53l5cx-4x4 / ideal: {tof['ratio_4x4_to_ideal']:.2f}x "
        f"(target <= 60 µs and <= 3x: {'met' if tof['met'] else 'NOT met'})"
    )
    if "ratio_memory" in tof:
        console.print(f"vl53l5cx-4x4 with / without the memory: {tof['ratio_memory']:.2f}x")
    if "met_64" in tof:
        from springskin.bench.full import P99_64_US, ROW_64

        wall, cpu = tof[ROW_64]["p99_us"], tof[ROW_64 + " (CPU time)"]["p99_us"]
        console.print(
            f"64 sensors, 8x8 at 15 Hz, memory: p99 {wall:.0f} µs wall-clock, {cpu:.0f} µs CPU "
            f"(target < {P99_64_US:.0f} µs: {'met' if tof['met_64'] else 'NOT met'} / "
            f"{'met' if tof['met_64_cpu'] else 'NOT met'})"
        )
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
    out: Path,
    scenes: int,
    workers: int,
    ray: str | None = None,
    mode: str = "kinematic",
    sensor_models: list[str] | None = None,
    memory: bool | None = None,
) -> None:
    from springskin.bench.skinbench import MODES, VERSION, run_skinbench

    if scenes < 1:
        raise SpringskinError(f"--scenes: expected a positive number of scenes, got {scenes}")
    if workers < 1:
        raise SpringskinError(f"--workers: expected at least 1, got {workers}")
    if mode not in MODES:  # run_skinbench refuses it, in one line, before any progress
        run_skinbench(out, scenes=scenes, workers=workers, ray_address=ray, mode=mode)
    from springskin.sensing.tof import SENSOR_KINDS

    bad = [k for k in sensor_models or [] if k not in SENSOR_KINDS]
    if bad:
        raise SpringskinError(
            f"--sensor-model: expected one of {', '.join(SENSOR_KINDS)}, got {bad[0]!r}"
        )
    _ensure_kernels()
    with phase(console, "SkinBench", total=1, unit="runs") as p:
        res = run_skinbench(
            out,
            scenes=scenes,
            workers=workers,
            ray_address=ray,
            mode=mode,
            progress=p,
            sensor_models=sensor_models,
            memory=memory,
        )
    from rich import box

    short = {
        "nsb-linear+escape+closing": "nsb + options",
        "nsb-linear+escape+closing+sidestep": "nsb + options + sidestep",
        "mink (exact geometry)": "mink exact",
    }
    table = Table(
        title=f"SkinBench {VERSION}, {scenes} scene(s) per family, {mode} mode, sensors: "
        f"{', '.join(res['sensor_models'])}, memory: {res['memory']}",
        caption="coll.: collision rate, all / feasible scenes (n feasible); clear.: clearance "
        "p0 / p5 / p50 (m); goal: median time to goal (s); jerk (per s³); µs: compute per tick",
        box=box.SIMPLE_HEAD,
        collapse_padding=True,
        **COMPACT,
    )
    for col in ("contestant", "succ.", "coll.", "clear.", "goal", "jerk", "µs"):
        table.add_column(col, no_wrap=True, justify="left" if col[0] == "c" else "right")
    family = None
    several = len(res["sensor_models"])
    for r in res["summary"]:
        if r["family"] != family:
            family = r["family"]
            table.add_row(f"[bold]{family}[/]")
        tg, cf = r["time_to_goal_s"], r["collision_rate_feasible"]
        model = r["sensor_model"].replace("vl53", "").replace("-", " ")  # l5cx 8x8
        kind = "" if model == "exact" or several == 1 else f" · {model}"
        table.add_row(
            f"  {short.get(r['contestant'], r['contestant'])}{kind}",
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
    print_table(table)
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
    memory: MemoryOption = None,
    skin: Annotated[
        str | None,
        typer.Option(
            help="Every robot of every scene on this skin (preset, TOML); the scenes' springs "
            "stay.",
            show_default="base8 and full17",
        ),
    ] = None,
) -> None:
    """Every controller on many random scenes: success rates.

    Writes sweep.json and prints a summary; --replay SEED reruns one scene with its report.
    """
    from springskin.sweep import sweep_command

    _ensure_kernels()  # here, once, not in each worker process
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
        memory=memory,
        skin=skin,
    )


@app.command()
@_friendly
def warmup() -> None:
    """Compile every kernel ahead of use (once per machine).

    The same set the first command that needs kernels compiles otherwise (about 35 s on 2
    cores, once); with the kernels already cached this takes a few seconds.
    """
    from springskin.warmup import warmup_with_progress

    res = warmup_with_progress(console)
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

_register_ros2(app, _friendly, console, before_kernels=_ensure_kernels, memory_option=MemoryOption)


def main() -> None:  # pragma: no cover - the console script
    """Entry point."""
    app()


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
