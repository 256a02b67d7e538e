"""``springskin ros2-demo SCENARIO``: the simulator and the node as two processes over ROS 2.

The demo derives the node's configuration from the scenario's robot
(:func:`config_from_scenario`, written as ``node.toml``), starts ``springskin ros2-sim`` and
``springskin ros2 node.toml --use-sim-time`` as two processes on a ROS_DOMAIN_ID of their own
with discovery limited to this machine, waits for the simulation to end (bounded in time),
stops the node, and leaves in the output folder what the simulator wrote (``metrics.json``,
``trajectory.npz``) and both processes' logs.
"""

from __future__ import annotations

import json
import os
import random
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from springskin.ros2 import Ros2Error
from springskin.sim.scenario import Scenario

__all__ = ["config_from_scenario", "to_toml", "ros2_environment", "run_demo", "DemoResult"]


def config_from_scenario(
    scn: Scenario, rate_hz: float, *, base: str = "cmd_vel", inputs: str | None = None
) -> dict[str, Any]:
    """The node configuration that drives the scenario's (first) robot as the scenario does.

    A skin given as a file is made absolute (the configuration is written elsewhere). With a
    time-of-flight sensor model the sensors come as ``inputs`` (``zones-image`` by default,
    or ``pointcloud``) of that model, with the skin's memory as the simulator runs it
    (``robot.memory``); with the ideal model as ``sensor_msgs/Range``.
    """
    r = scn.robot[0]
    robot = r.model_dump(exclude_defaults=True, exclude={"initial_q", "initial_ik", "name"})
    robot.setdefault("model", r.model)
    robot.setdefault("skin", r.skin)
    robot["controller"] = r.controller
    robot["task"] = r.task
    if r.skin and not Path(r.skin).is_absolute() and r.skin.endswith(".toml"):
        robot["skin"] = str((scn.base_dir / r.skin).resolve())
    cfg: dict[str, Any] = {
        "name": "springskin",
        "rate_hz": float(rate_hz),
        "stale_after_s": max(0.05, 3.0 / rate_hz),
        "base": base,
        "robot": robot,
    }
    kind = scn.sensor_model.kind
    if kind != "ideal":
        # the simulated sensors start ranging with the run: until their first frame arrives
        # (at most a frame period plus the latency) they are failed readings, as in the model
        from springskin.sensing.tof import tof_spec

        first = tof_spec(kind).period_s + tof_spec(kind).latency_s
        cfg["inputs"] = {
            "kind": inputs or "zones-image",
            "model": kind,
            "startup_grace_s": round(first + 0.01, 6),
        }
        if scn.sensor_model.timeout_s is not None:
            cfg["inputs"]["timeout_s"] = scn.sensor_model.timeout_s
        # the memory as the simulator runs it: on unless the scenario says otherwise, its self
        # springs as the sensor model's self_sensing
        from springskin.sim.assembly import memory_on

        mem = robot.setdefault("memory", {})
        mem["enabled"] = memory_on(scn, r)
        if r.memory.self_springs is None:
            mem["self_springs"] = scn.sensor_model.self_sensing
    elif r.memory.enabled:
        robot.pop("memory", None)  # ranges have no zones: the node has nothing to remember
    elif inputs not in (None, "range"):
        raise Ros2Error(f"--inputs {inputs}: the ideal sensor model publishes ranges only")
    return cfg


def _value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int | float):
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list | tuple):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{k} = {_value(x)}" for k, x in v.items()) + " }"
    raise TypeError(f"cannot write {type(v).__name__} as TOML")


#: Keys below the top level that are written as tables (the others inline).
TABLES = ("path", "limits", "ranges", "memory")


def to_toml(data: dict[str, Any]) -> str:
    """A small TOML writer for configurations: scalars and lists, tables two levels deep."""
    lines: list[str] = []

    def table(prefix: str, d: dict[str, Any], depth: int) -> None:
        sub = [k for k, v in d.items() if isinstance(v, dict) and (depth == 0 or k in TABLES)]
        if prefix:
            lines.append(f"\n[{prefix}]")
        lines.extend(f"{k} = {_value(v)}" for k, v in d.items() if k not in sub)
        for k in sub:
            table(f"{prefix}.{k}" if prefix else k, d[k], depth + 1)

    table("", data, 0)
    return "\n".join(lines).lstrip() + "\n"


def ros2_environment(domain_id: int | None = None) -> dict[str, str]:
    """The environment of the two processes: their own domain, discovery on this machine only."""
    env = dict(os.environ)
    env["ROS_DOMAIN_ID"] = str(domain_id if domain_id is not None else random.randint(1, 101))
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"  # Kilted; ROS_LOCALHOST_ONLY is gone
    env.pop("ROS_LOCALHOST_ONLY", None)
    env.pop("ROS_STATIC_PEERS", None)
    env.setdefault("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")
    return env


class DemoResult(dict):
    """``metrics.json`` of the run over ROS 2, plus ``wall_time_s`` and ``out``."""


def _stop(proc: subprocess.Popen, grace_s: float = 5.0) -> None:
    if proc.poll() is not None:
        return
    proc.send_signal(signal.SIGINT)
    try:
        proc.wait(grace_s)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait(grace_s)


def read_ticks(path: Path) -> tuple[int, int] | None:
    """The ``done total`` tick count the simulator last wrote to ``path``, if readable."""
    try:
        done, total = path.read_text().split()
        return int(done), int(total)
    except (OSError, ValueError):
        return None


def wait_with_ticks(
    proc: subprocess.Popen,
    limit_s: float,
    ticks: Path,
    progress: Callable[[int, int], None] | None,
    poll_s: float = 0.5,
) -> int:
    """Wait for ``proc`` to end (at most ``limit_s``), reporting the ticks it writes to ``ticks``.

    Returns:
        The process's exit code.

    Raises:
        subprocess.TimeoutExpired: it ran longer than ``limit_s``.
    """
    t_end = time.monotonic() + limit_s
    while True:
        try:
            rc = proc.wait(min(poll_s, max(t_end - time.monotonic(), 0.0)))
        except subprocess.TimeoutExpired:
            if time.monotonic() >= t_end:
                raise
            rc = None
        count = read_ticks(ticks)
        if progress is not None and count is not None:
            progress(*count)
        if rc is not None:
            return int(rc)


def run_demo(
    scenario: str,
    scn: Scenario,
    out: Path,
    *,
    rate_hz: float = 100.0,
    duration: float | None = None,
    kinematic: bool = False,
    domain_id: int | None = None,
    timeout_s: float | None = None,
    sensor_model: str | None = None,
    inputs: str | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> DemoResult:
    """Run the scenario over ROS 2 in two processes; return the simulator's metrics.

    Args:
        scenario: the scenario's name or path (as given to ``ros2-sim``).
        scn: the loaded scenario.
        out: the output folder.
        rate_hz: the node's control rate [Hz].
        duration: override the duration [s].
        kinematic: kinematic mode.
        domain_id: the ROS_DOMAIN_ID (a random one in 1..101 when None).
        timeout_s: wall-clock bound of the whole run [s] (default: 300 s plus 10 s per
            simulated second).
        sensor_model: the sensor model ``scn`` was given (passed on to ``ros2-sim``).
        inputs: how a time-of-flight model is sent (``zones-image`` or ``pointcloud``).
        progress: called as ``progress(done_ticks, total_ticks)`` while the simulator runs
            (it writes its count to ``out/ticks``, read twice a second).

    Raises:
        Ros2Error: a process failed or the run took longer than ``timeout_s``.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    cfg_path = out / "node.toml"
    cfg_path.write_text(to_toml(config_from_scenario(scn, rate_hz, inputs=inputs)))
    env = ros2_environment(domain_id)
    dur = scn.duration if duration is None else duration
    limit = timeout_s if timeout_s is not None else 300.0 + 10.0 * dur
    exe = [sys.executable, "-m", "springskin.cli"]
    ticks = out / "ticks"
    ticks.unlink(missing_ok=True)
    sim_cmd = [*exe, "ros2-sim", scenario, "--out", str(out), "--rate", f"{rate_hz:g}"]
    sim_cmd += ["--ticks-file", str(ticks), "--config", str(cfg_path)]
    if sensor_model is not None:
        sim_cmd += ["--sensor-model", sensor_model]
    if duration is not None:
        sim_cmd += ["--duration", f"{duration:g}"]
    if kinematic:
        sim_cmd += ["--kinematic"]
    node_cmd = [*exe, "ros2", str(cfg_path), "--use-sim-time"]
    t0 = time.monotonic()
    with open(out / "node.log", "wb") as node_log, open(out / "sim.log", "wb") as sim_log:
        node = subprocess.Popen(node_cmd, env=env, stdout=node_log, stderr=subprocess.STDOUT)
        try:
            sim = subprocess.Popen(sim_cmd, env=env, stdout=sim_log, stderr=subprocess.STDOUT)
            try:
                rc = wait_with_ticks(sim, limit, ticks, progress)
            except subprocess.TimeoutExpired:
                _stop(sim)
                raise Ros2Error(f"the run over ROS 2 took longer than {limit:g} s") from None
            finally:
                _stop(sim)
        finally:
            _stop(node)
    wall = time.monotonic() - t0
    if rc != 0:
        tail = (out / "sim.log").read_text(errors="replace").strip().splitlines()[-3:]
        raise Ros2Error(f"ros2-sim failed (exit {rc}): {' / '.join(tail)} (logs in {out})")
    metrics = json.loads((out / "metrics.json").read_text())
    res = DemoResult(metrics)
    res["wall_time_s"] = wall
    res["out"] = str(out)
    return res
