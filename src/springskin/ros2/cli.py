"""The ROS 2 commands of the command line: ``ros2``, ``ros2-sim``, ``ros2-demo``.

:func:`register` adds them to springskin's typer app; nothing here imports rclpy until a
command runs, so the rest of the command line works without the ``ros2`` extra.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import Annotated, Any

import typer
from rich.console import Console

__all__ = ["register"]


MODE_HELP = "'kinematic' (integrated commands) or 'dynamic' (MuJoCo's forward dynamics)."
FORCE_HELP = "Replace the earlier run in the default folder (else a new numbered folder)."
#: ``--memory/--no-memory``: :data:`springskin.cli.MemoryOption`, bound by :func:`register`
MemoryOption: Any = None


def register(
    app: typer.Typer,
    friendly: Callable[[Any], Any],
    console: Console,
    before_kernels: Callable[[], None] | None = None,
    memory_option: Any = None,
) -> None:
    """Add the ROS 2 commands to ``app`` (``friendly`` turns SpringskinError into one line).

    ``before_kernels`` is called before anything that runs springskin's kernels (the command
    line compiles them all there, once per machine); ``memory_option`` is the
    ``--memory/--no-memory`` option of ``run`` and ``compare``, declared once there.
    """
    prepare = before_kernels or (lambda: None)
    global MemoryOption  # the annotations below are read from this module's globals
    MemoryOption = memory_option

    @app.command("ros2")
    @friendly
    def ros2_node(
        config: Annotated[Path, typer.Argument(help="The node's TOML configuration.")],
        use_sim_time: Annotated[
            bool, typer.Option(help="Follow /clock (the simulator's time).")
        ] = False,
        robot_description: Annotated[
            Path | None,
            typer.Option(help="The robot's URDF (the robot_description) instead of robot.model."),
        ] = None,
    ) -> None:
        """The controller as a ROS 2 node.

        JointState + the skin's ranges, zone images or point clouds in, velocity commands out.
        """
        from springskin.ros2.config import load_config, with_robot_description

        cfg = load_config(config)
        if robot_description is not None:
            cfg = with_robot_description(cfg, robot_description)
        prepare()
        from springskin.ros2.node import run_node

        run_node(cfg, use_sim_time=True if use_sim_time else None)

    @app.command("ros2-watchdog")
    @friendly
    def ros2_watchdog(
        timeout: Annotated[float, typer.Option(help="Heartbeat timeout T [s].")] = 0.05,
        heartbeat: Annotated[
            str, typer.Option(help="The node's stamped commands (JointState).")
        ] = "commands_stamped",
        commands: Annotated[
            str, typer.Option(help="The forward controller's topic.")
        ] = "/forward_velocity_controller/commands",
        cmd_vel: Annotated[str, typer.Option(help="The base's Twist topic ('' : none).")] = (
            "/cmd_vel"
        ),
        joints: Annotated[
            int, typer.Option(help="Zero command length before the first heartbeat.")
        ] = 0,
        rate: Annotated[float, typer.Option(help="Check rate [Hz].")] = 100.0,
    ) -> None:
        """Robot-side watchdog: zero stale commands."""
        from springskin.ros2.watchdog import run_watchdog

        run_watchdog(
            timeout_s=timeout,
            heartbeat=heartbeat,
            commands=commands,
            cmd_vel=cmd_vel,
            n_joints=joints,
            rate_hz=rate,
        )

    @app.command("ros2-sim")
    @friendly
    def ros2_sim(
        scenario: Annotated[str, typer.Argument(help="A shipped scenario name or a TOML path.")],
        out: Annotated[
            Path | None,
            typer.Option(help="Output folder, written as given [runs/<file stem>-ros2]."),
        ] = None,
        force: Annotated[bool, typer.Option("--force", help=FORCE_HELP)] = False,
        rate: Annotated[float, typer.Option(help="The control rate of the node [Hz].")] = 100.0,
        config: Annotated[
            Path | None, typer.Option(help="A node configuration to take topic names from.")
        ] = None,
        duration: Annotated[float | None, typer.Option(help="Override the duration [s].")] = None,
        kinematic: Annotated[
            bool, typer.Option(help="Integrate commands exactly (--mode kinematic).")
        ] = False,
        mode: Annotated[str | None, typer.Option(help=MODE_HELP + " [the file's]")] = None,
        ticks_file: Annotated[
            Path | None, typer.Option(hidden=True, help="Write 'done total' ticks here.")
        ] = None,
        timeout: Annotated[
            float, typer.Option(help="Longest wait for the node's answer to one tick [s].")
        ] = 10.0,
        mcap: Annotated[bool, typer.Option(help="Also write run.mcap.")] = False,
        sensor_model: Annotated[
            str | None,
            typer.Option(help="Simulate this sensor model (ideal, vl53l5cx-8x8, ...)."),
        ] = None,
    ) -> None:
        """A scenario's world as a ROS 2 robot.

        In lockstep with the node on /clock.
        """
        from springskin.pipeline import fresh_folder, run_folder, with_mode
        from springskin.progress import phase
        from springskin.sim.scenario import resolve_scenario

        scn = with_mode(resolve_scenario(scenario), mode, kinematic)
        if sensor_model is not None:
            from springskin.sim.variants import with_sensor_model

            scn = with_sensor_model(scn, sensor_model)
        dest = out if out is not None else fresh_folder(run_folder(scn, "-ros2"), force)
        topics = inputs = None
        if config is not None:
            from springskin.ros2.config import load_config

            node_cfg = load_config(config)
            topics, inputs = node_cfg.topics, node_cfg.inputs
        from springskin.analysis.metrics import run_metrics
        from springskin.ros2 import import_rclpy

        rclpy = import_rclpy()
        from springskin.ros2.sim import SimBridge

        prepare()
        rclpy.init()
        try:
            bridge = SimBridge(
                scn,
                rate_hz=rate,
                topics=topics,
                inputs=inputs,
                duration=duration,
                timeout_s=timeout,
            )
            console.print(f"{scn.name}: waiting for the springskin node ...")
            label = f"{scn.name} over ROS 2"
            with phase(
                console, label, total=round(bridge.sim.duration / scn.t_s), unit="ticks"
            ) as ticks:

                def tick(done: int, total: int) -> None:
                    ticks(done, total)
                    if ticks_file is not None:
                        ticks_file.write_text(f"{done} {total}\n")

                rec = bridge.run(tick)
            wait_ms = 1e3 * bridge.wait_s / max(bridge.exchanges, 1)
            bridge.destroy_node()
        finally:
            rclpy.try_shutdown()
        import dataclasses

        import numpy as np

        # the controller ran in the node: its tick's time, not this side's relay; kept in the
        # recording, so that `springskin report` gives the same metrics.json again
        us = np.asarray(bridge.step_us or [np.nan])
        extra = {
            "control_step_us_median": float(np.median(us)) if bridge.step_us else None,
            "control_step_us_p99": float(np.percentile(us, 99)) if bridge.step_us else None,
            "ros2": {
                "rate_hz": rate,
                "exchanges": bridge.exchanges,
                "late_ticks": bridge.late,
                "zero_answers": bridge.zero_answers,
                "zone_frames": bridge.frames,
                "memory_points_max": bridge.memory_points_max,
                "round_trip_ms_mean": wait_ms,
            },
        }
        rec = dataclasses.replace(rec, metrics_extra=extra)
        metrics = run_metrics(rec)
        dest.mkdir(parents=True, exist_ok=True)
        (dest / "metrics.json").write_text(json.dumps(metrics, indent=2, allow_nan=False))
        rec.save(dest)  # trajectory.npz, recording.json, scenario.json
        if mcap:
            from springskin.report.mcap import write_mcap

            write_mcap(dest / "run.mcap", rec)
        from springskin.summary import fit_width, summary_table

        title = f"metrics of {scn.name} over ROS 2 · {metrics['controller']}"
        for part in fit_width(summary_table(metrics, title), console):
            console.print(part)
        console.print(
            f"{bridge.exchanges} exchanges with the node, {wait_ms:.2f} ms each on average; "
            f"wrote {dest}/"
        )

    @app.command("ros2-demo")
    @friendly
    def ros2_demo(
        scenario: Annotated[str, typer.Argument(help="A shipped scenario name or a TOML path.")],
        out: Annotated[
            Path | None,
            typer.Option(help="Output folder, written as given [runs/<file stem>-ros2-demo]."),
        ] = None,
        force: Annotated[bool, typer.Option("--force", help=FORCE_HELP)] = False,
        rate: Annotated[float, typer.Option(help="The node's control rate [Hz].")] = 100.0,
        duration: Annotated[float | None, typer.Option(help="Override the duration [s].")] = None,
        domain_id: Annotated[
            int | None, typer.Option(help="ROS_DOMAIN_ID of the two processes [random].")
        ] = None,
        compare: Annotated[
            bool, typer.Option(help="Also run the scenario in one process, side by side.")
        ] = True,
        sensor_model: Annotated[
            str | None,
            typer.Option(
                help="Simulate this sensor model; a time-of-flight one is sent as zone images."
            ),
        ] = None,
        inputs: Annotated[
            str | None,
            typer.Option(help="Send a time-of-flight model as zones-image or pointcloud."),
        ] = None,
        memory: MemoryOption = None,
    ) -> None:
        """The simulator and the node as two processes over ROS 2.

        Writes metrics.json, side by side with the run in one process.
        """
        from springskin.ros2 import import_rclpy
        from springskin.ros2.demo import run_demo
        from springskin.sim.scenario import resolve_scenario

        import_rclpy()  # fail early, with the install hint, when the extra is missing
        from springskin.pipeline import fresh_folder, run_folder, simulate_with_progress
        from springskin.progress import phase

        scn = resolve_scenario(scenario)
        if sensor_model is not None:
            from springskin.sim.variants import with_sensor_model

            scn = with_sensor_model(scn, sensor_model)
        from springskin.sim.assembly import with_memory

        # the node runs the memory as the run it is compared with: on with time-of-flight
        scn = with_memory(scn, memory)
        dest = out if out is not None else fresh_folder(run_folder(scn, "-ros2-demo"), force)
        prepare()  # both processes then load the kernels from the cache
        dur = scn.duration if duration is None else duration
        label = f"{scn.name}: simulator and node over ROS 2"
        with phase(console, label, total=round(dur / scn.t_s), unit="ticks") as ticks:
            res = run_demo(
                scenario,
                scn,
                dest,
                rate_hz=rate,
                duration=duration,
                domain_id=domain_id,
                sensor_model=sensor_model,
                inputs=inputs,
                progress=ticks,
            )
        from springskin.summary import fit_width, side_by_side_table, summary_table

        if not compare:
            table = summary_table(res, f"metrics of {scn.name} over ROS 2 · {res['controller']}")
        else:
            from springskin.analysis.metrics import run_metrics

            rec = simulate_with_progress(
                scn,
                controller=None,
                kinematic=False,
                duration=duration,
                console=console,
                label=f"{scn.name}: the same scene in one process",
            )
            with phase(console, f"{scn.name}: metrics"):
                ref = run_metrics(rec)
            (dest / "in_process_metrics.json").write_text(
                json.dumps(ref, indent=2, allow_nan=False)
            )
            runs = {"over ROS 2": res, "in one process": ref}
            table = side_by_side_table(f"metrics of {scn.name} · {res['controller']}", runs)
        for part in fit_width(table, console):
            console.print(part)
        r = res["ros2"]
        console.print(
            f"{r['exchanges']} exchanges at {r['rate_hz']:g} Hz ({r['round_trip_ms_mean']:.1f} ms "
            f"each), {res['wall_time_s']:.1f} s wall; wrote {dest}/ (metrics.json, logs)"
        )
