"""Run a sweep: every controller on every scene, on a local process pool or a Ray cluster.

The unit of work is one scene seed with the list of controllers to run on it
(:func:`run_scene`): the worker rebuilds the scene from its seed, runs each controller in
kinematic mode (or with dynamics) and returns one small dict of metrics per controller;
recordings never leave the worker. Both back ends run this same function and the results are
sorted by (scene seed, controller), so a sweep gives the same ``sweep.json`` on one core, on
all cores and on a cluster; only the fields under ``timing`` differ between runs.

Local runs use a :class:`concurrent.futures.ProcessPoolExecutor` with ``workers`` processes
(all cores by default; ``spawn`` start method, so nothing is forked mid-progress-bar). With a
Ray address (``"auto"`` for the cluster this machine belongs to, ``"local"`` to start one here,
or ``host:port``) the scenes become Ray tasks; ``ray`` is the optional extra ``cluster``
(``pip install springskin[cluster]``), and every node needs springskin installed.
"""

from __future__ import annotations

import json
import os
import socket
import time
from collections.abc import Callable, Iterable
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from multiprocessing import get_context
from pathlib import Path
from typing import Any

from rich.console import Console

from springskin.errors import InvalidName, SpringskinError
from springskin.progress import phase
from springskin.scenes.random_scenes import generate_scene, generate_scene_data
from springskin.sweep.report import SUCCESS_TOLERANCE_M, print_summary, summarize
from springskin.sweep.scenes import scene_info, scene_seed

__all__ = [
    "RAY_EXTRA",
    "RESULT_KEYS",
    "TIMING_KEYS",
    "available_controllers",
    "connect_ray",
    "replay_scene",
    "run_scene",
    "run_sweep",
    "scene_result",
    "sweep_command",
]

#: The metrics kept per (scene, controller), taken from ``metrics.json`` of the run.
RESULT_KEYS = (
    "collisions",
    "self_collisions",
    "min_clearance_m",
    "min_sensor_distance_m",
    "path_rms_error_m",
    "path_max_error_m",
    "final_error_m",
    "return_time_s",
    "chattering",
    "max_joint_speed",
    "joint_limit_violations",
)
#: Timing fields (they differ from run to run; kept apart so results compare equal).
TIMING_KEYS = ("control_step_us_median", "control_step_us_p99", "realtime_factor")

#: The extra that holds Ray.
RAY_EXTRA = "cluster"


def available_controllers() -> list[str]:
    """Every controller name (:data:`springskin.control.registry.CONTROLLER_NAMES`)."""
    from springskin.control import CONTROLLER_NAMES

    return list(CONTROLLER_NAMES)


def scene_result(seed: int, controller: str, metrics: dict[str, Any]) -> dict[str, Any]:
    """The sweep's record of one run, from its ``metrics.json`` dict.

    ``success``: no collision with an obstacle, no self-collision, and a final path error
    below :data:`~springskin.sweep.report.SUCCESS_TOLERANCE_M`.
    """
    out: dict[str, Any] = {"seed": seed, "controller": controller}
    for key in RESULT_KEYS:
        out[key] = metrics.get(key)
    events = metrics.get("collision_events") or []
    out["first_collision_t_s"] = events[0]["t_s"] if events else None
    out["success"] = bool(
        out["collisions"] == 0
        and out["self_collisions"] == 0
        and out["final_error_m"] is not None
        and out["final_error_m"] < SUCCESS_TOLERANCE_M
    )
    out["error"] = None
    return out


def run_scene(
    seed: int,
    controllers: list[str],
    dynamic: bool = False,
    sensor_model: str | None = None,
    latency_margin: bool = False,
    memory: bool | None = None,
    skin: str | None = None,
) -> dict[str, Any]:
    """Run the controllers on one scene; the unit of work of both back ends.

    Args:
        seed: the scene seed.
        controllers: controller names.
        dynamic: simulate the dynamics instead of the kinematic mode.
        sensor_model: the sensor model of the scene (None: the scene's own, ideal).
        latency_margin: turn on the latency-aware margin.
        memory: the skin's memory on or off (None: the scene's default, on with
            time-of-flight sensors).
        skin: every robot on this skin (a preset or a file; the scene's springs stay, see
            :func:`~springskin.sim.assembly.with_skin`); None keeps the scene's own.

    Returns:
        ``scene``: the scene's record (:func:`~springskin.sweep.scenes.scene_info`);
        ``results``: per controller its result (:func:`scene_result`; with an ``error``
        message instead of metrics when the run raised a SpringskinError); ``timing``: per
        controller its timing fields.
    """
    from springskin.analysis.metrics import run_metrics
    from springskin.sim.runner import Simulation

    scn = generate_scene(seed, dynamic=dynamic)
    info = scene_info(seed, scn, sensor_model or "ideal")
    if sensor_model is not None or latency_margin:
        from springskin.sim.variants import with_sensor_model

        scn = with_sensor_model(scn, sensor_model, latency_margin or None)
    if skin is not None:
        from springskin.sim.assembly import with_skin

        scn = with_skin(scn, skin)
    out: dict[str, Any] = {"scene": info, "results": [], "timing": []}
    for name in controllers:
        t0 = time.perf_counter()
        try:
            rec = Simulation(scn, controller=name, kinematic=not dynamic, memory=memory).run()
        except SpringskinError as err:
            res = scene_result(seed, name, {})
            res["success"] = False
            res["error"] = str(err)
            out["results"].append(res)
            out["timing"].append({"seed": seed, "controller": name, "run_wall_s": None})
            continue
        metrics = run_metrics(rec)
        timing = {"seed": seed, "controller": name}
        timing.update({key: metrics.get(key) for key in TIMING_KEYS})
        timing["run_wall_s"] = time.perf_counter() - t0
        out["results"].append(scene_result(seed, name, metrics))
        out["timing"].append(timing)
    return out


def _usable_by_default() -> list[str]:
    """Every controller name, less ``qp-damper`` when its solver is not installed."""
    names = available_controllers()
    try:
        from springskin.peers import qp_damper_available
    except ImportError:
        return names
    return [n for n in names if n != "qp-damper" or qp_damper_available()]


def _check_controllers(controllers: Iterable[str] | None) -> list[str]:
    known = available_controllers()
    if controllers is None:
        return _usable_by_default()
    names = list(dict.fromkeys(controllers))
    if not names:
        raise InvalidName("controller", "(none given)", known)
    for name in names:
        if name not in known:
            raise InvalidName("controller", name, known)
    return names


Done = Callable[[dict[str, Any]], None]


def _run_local(
    seeds: list[int],
    controllers: list[str],
    dynamic: bool,
    workers: int,
    done: Done,
    extra: tuple = (),
) -> None:
    if workers == 1:
        for s in seeds:
            done(run_scene(s, controllers, dynamic, *extra))
        return
    with ProcessPoolExecutor(max_workers=workers, mp_context=get_context("spawn")) as pool:
        # at most a few scenes queued per worker, so that memory stays flat for huge sweeps
        todo = iter(seeds)
        pending = set()
        for s in todo:
            pending.add(pool.submit(run_scene, s, controllers, dynamic, *extra))
            if len(pending) >= 4 * workers:
                break
        while pending:
            finished, pending = wait(pending, return_when=FIRST_COMPLETED)
            for fut in finished:
                done(fut.result())
                nxt = next(todo, None)
                if nxt is not None:
                    pending.add(pool.submit(run_scene, nxt, controllers, dynamic, *extra))


def _import_ray() -> Any:
    try:
        import ray
    except ImportError:
        raise SpringskinError(
            f"--ray needs the 'ray' package: pip install 'springskin[{RAY_EXTRA}]'"
        ) from None
    return ray


def _reachable(address: str, timeout: float = 5.0) -> None:
    """Fail fast on a ``host:port`` nobody listens on (Ray would wait for it indefinitely)."""
    host, _, port = address.removeprefix("ray://").rpartition(":")
    if not host or not port.isdigit():
        return  # not host:port; Ray reports what it makes of it
    try:
        socket.create_connection((host, int(port)), timeout=timeout).close()
    except OSError as err:
        raise SpringskinError(f"--ray {address}: nothing answers there ({err})") from None


def connect_ray(address: str, workers: int | None) -> tuple[Any, bool]:
    """Join (or, for ``local``, start) a Ray cluster; returns ray and whether we started it."""
    ray = _import_ray()
    if ray.is_initialized():
        return ray, False
    try:
        if address == "local":
            ray.init(num_cpus=workers, include_dashboard=False, log_to_driver=False)
        else:
            if address != "auto":
                _reachable(address)
            ray.init(address=address, log_to_driver=False)
    except (ConnectionError, RuntimeError, ValueError) as err:
        raise SpringskinError(f"--ray {address}: cannot reach a Ray cluster ({err})") from None
    return ray, True


def _run_ray(
    ray: Any,
    seeds: list[int],
    controllers: list[str],
    dynamic: bool,
    done: Done,
    extra: tuple = (),
) -> int:
    """Run the scenes as Ray tasks; returns the cluster's CPU count."""
    cpus = int(ray.cluster_resources().get("CPU", 0))
    remote = ray.remote(num_cpus=1)(run_scene)
    pending = [remote.remote(s, controllers, dynamic, *extra) for s in seeds]
    while pending:
        finished, pending = ray.wait(pending, num_returns=1)
        for ref in finished:
            done(ray.get(ref))
    return cpus


def run_sweep(
    scenes: int,
    seed: int,
    controllers: list[str] | None,
    workers: int | None,
    ray_address: str | None,
    out: Path,
    dynamic: bool = False,
    console: Console | None = None,
    sensor_model: str | None = None,
    latency_margin: bool = False,
    memory: bool | None = None,
    skin: str | None = None,
) -> dict[str, Any]:
    """Run every controller on ``scenes`` random scenes; write ``out/sweep.json``.

    The local pool starts its workers with ``spawn``: a script that calls this with more than
    one worker needs the usual ``if __name__ == "__main__":`` guard.

    Args:
        scenes: number of scenes (scene i has the seed ``seed * 100000 + i``).
        seed: the sweep's seed (>= 0).
        controllers: controller names; when None, every one (``qp-damper`` when
            :mod:`springskin.peers` and its solver are installed).
        workers: local worker processes (all cores when None; 1 runs in this process).
            With Ray and ``ray_address == "local"``, the CPUs of the local Ray instance.
        ray_address: None for a local pool; ``"auto"``, ``"local"`` or ``host:port`` for
            Ray.
        out: output folder.
        dynamic: simulate the dynamics instead of the kinematic mode.
        console: where the progress bar and the summary go (quiet when None).
        sensor_model: the sensor model of every scene (None: the scenes' own, ideal).
        latency_margin: turn on the controllers' latency-aware margin.
        memory: the skin's memory on or off (None: the scenes' default, on with
            time-of-flight sensors); ``sweep.json`` says under ``memory`` whether it ran.
        skin: every robot of every scene on this skin (a preset or a skin file; the scenes'
            springs stay); None keeps the scenes' own (``base8`` and ``full17``).
            ``sweep.json`` has it under ``skin``. The feasibility rule still judges the
            scene as drawn, on its own skin.

    Returns:
        The content of ``sweep.json`` (see :mod:`springskin.sweep.report`).

    Raises:
        SpringskinError: no scenes, a bad seed or worker count, an unknown controller, an
            unknown skin, or ``ray`` missing or its cluster unreachable when asked for.
    """
    if scenes < 1:
        raise SpringskinError(f"--scenes must be >= 1, got {scenes}")
    if workers is not None and workers < 1:
        raise SpringskinError(f"--workers must be >= 1, got {workers}")
    names = _check_controllers(controllers)
    if sensor_model is not None:
        from springskin.sensing.tof import SENSOR_KINDS

        if sensor_model not in SENSOR_KINDS:
            raise SpringskinError(
                f"--sensor-model: unknown sensor model {sensor_model!r}; valid: "
                f"{', '.join(SENSOR_KINDS)}"
            )
    seeds = [scene_seed(seed, i) for i in range(scenes)]
    skin = _check_skin(seeds[0], dynamic, skin)
    extra = (sensor_model, bool(latency_margin), memory, skin)
    memory_runs = _memory_runs(seeds[0], dynamic, sensor_model, memory)
    ray, owned = connect_ray(ray_address, workers) if ray_address is not None else (None, False)
    n_workers = workers or os.cpu_count() or 1
    infos: list[dict[str, Any]] = []
    results: list[dict[str, Any]] = []
    timing: list[dict[str, Any]] = []
    where = f"Ray {ray_address}" if ray_address else f"{n_workers} worker(s)"
    ticker = phase(console, f"sweep · {where}", total=scenes * len(names), unit="runs")

    def done(scene: dict[str, Any]) -> None:
        infos.append(scene["scene"])
        results.extend(scene["results"])
        timing.extend(scene["timing"])
        bar(len(results))

    load0 = _load()
    wall0 = time.perf_counter()
    try:
        with ticker as bar:
            if ray_address is None:
                backend = {"backend": "local", "workers": n_workers}
                _run_local(seeds, names, dynamic, n_workers, done, extra)
            else:
                cpus = _run_ray(ray, seeds, names, dynamic, done, extra)
                backend = {"backend": "ray", "address": ray_address, "cluster_cpus": cpus}
    finally:
        if owned:
            ray.shutdown()
    wall = time.perf_counter() - wall0
    meta = {
        "seed": seed,
        "scenes": scenes,
        "controllers": names,
        "mode": "dynamic" if dynamic else "kinematic",
        "sensor_model": sensor_model or "ideal",
        "latency_margin": bool(latency_margin),
        "memory": memory_runs,
        "skin": skin,
    }
    run_info = {
        **backend,
        "wall_time_s": wall,
        "cpu_count": os.cpu_count(),
        "load_average_start": load0,
        "load_average_end": _load(),
    }
    summary = summarize(meta, infos, results, timing, run_info)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "sweep.json").write_text(json.dumps(summary, indent=1, allow_nan=False))
    if console is not None:
        print_summary(summary, console)
        console.print(f"wrote {out / 'sweep.json'}")
    return summary


def _check_skin(seed: int, dynamic: bool, skin: str | None) -> str | None:
    """The skin as the workers take it: a file as an absolute path, None kept.

    Raises:
        InvalidName: neither a preset, nor an existing file, nor ``auto:N`` (checked here, on
            the first scene, so that a bad name fails before any worker starts).
    """
    if skin is None:
        return None
    from springskin.sim.assembly import with_skin

    scn = with_skin(generate_scene(seed, dynamic=dynamic), skin)
    return scn.robot[0].skin


def _memory_runs(seed: int, dynamic: bool, sensor_model: str | None, memory: bool | None) -> bool:
    """Whether the skin's memory runs in a sweep's scenes (on, off or the scene's default).

    The memory remembers zone returns: with the ideal sensors it never runs, asked for or not.
    """
    from springskin.sim.assembly import memory_on
    from springskin.sim.variants import with_sensor_model

    scn = with_sensor_model(generate_scene(seed, dynamic=dynamic), sensor_model)
    return scn.sensor_model.kind != "ideal" and all(memory_on(scn, r, memory) for r in scn.robot)


def _load() -> list[float] | None:
    try:
        return [round(x, 2) for x in os.getloadavg()]
    except OSError:  # pragma: no cover - platforms without a load average
        return None


def replay_scene(
    seed: int,
    controllers: list[str] | None,
    out: Path,
    console: Console | None = None,
    dynamic: bool = False,
    sensor_model: str | None = None,
    latency_margin: bool = False,
    memory: bool | None = None,
    skin: str | None = None,
) -> dict[str, Any]:
    """Run one scene of a sweep alone, through the normal pipeline (figures, report).

    Writes ``out/scene.toml`` (the scene as a scenario file, for ``springskin run``),
    ``out/<controller>/`` (what ``springskin run`` writes) and ``out/replay.json`` (the scene's
    record and each controller's result, as in ``sweep.json``).

    Args:
        seed: the scene seed (as listed in ``sweep.json``).
        controllers: controller names; all of them when None.
        out: output folder.
        console: progress bars and tables (quiet when None).
        dynamic: simulate the dynamics.
        sensor_model: the sensor model (None: the scene's own, ideal).
        latency_margin: turn on the latency-aware margin.
        memory: the skin's memory on or off (None: the scene's default).
        skin: every robot on this skin (None: the scene's own).

    Returns:
        The content of ``replay.json``.
    """
    from springskin.pipeline import run_scenario
    from springskin.sweep.scenes import scene_toml

    names = _check_controllers(controllers)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    data = generate_scene_data(seed, dynamic=dynamic)
    (out / "scene.toml").write_text(scene_toml(data))
    scn = generate_scene(seed, dynamic=dynamic)
    if sensor_model is not None or latency_margin:
        from springskin.sim.variants import with_sensor_model

        scn = with_sensor_model(scn, sensor_model, latency_margin or None)
    from springskin.sim.assembly import with_memory, with_skin

    info = scene_info(seed, scn, sensor_model or "ideal")  # on the scene's own skin, as the sweep
    scn = with_memory(with_skin(scn, skin), memory)
    results = []
    for name in names:
        run = run_scenario(
            scn,
            out=out / name,
            controller=name,
            kinematic=not dynamic,
            compare=False,
            console=console,
        )
        results.append(scene_result(seed, name, run.metrics))
    replay = {"scene": info, "results": results}
    (out / "replay.json").write_text(json.dumps(replay, indent=1, allow_nan=False))
    if console is not None:
        from springskin.sweep.report import print_replay

        print_replay(replay, console)
        console.print(f"wrote {out}/ (open {out / names[0] / 'report.html'})")
    return replay


def sweep_command(
    *,
    scenes: int = 100,
    seed: int = 0,
    controllers: str | None = None,
    workers: int | None = None,
    ray: str | None = None,
    out: Path | None = None,
    replay: int | None = None,
    dynamic: bool = False,
    console: Console | None = None,
    sensor_model: str | None = None,
    latency_margin: bool = False,
    memory: bool | None = None,
    skin: str | None = None,
) -> dict[str, Any]:
    """The body of ``springskin sweep``: a sweep, or with ``replay`` one scene alone.

    Args:
        scenes: number of random scenes.
        seed: the sweep's seed (scene i has the seed ``seed * 100000 + i``).
        controllers: comma-separated controller names; all of them when None.
        workers: local worker processes (all cores when None).
        ray: None for the local pool; ``auto``, ``local`` or ``host:port`` for Ray.
        out: output folder (``runs/sweep-<seed>`` or ``runs/sweep-replay-<scene seed>``).
        replay: a scene seed from ``sweep.json``: run that scene alone through the normal
            pipeline (figures, report) instead of a sweep.
        dynamic: simulate the dynamics instead of the kinematic mode.
        console: progress bars and tables.
        sensor_model: the sensor model of every scene (None: ideal).
        latency_margin: turn on the controllers' latency-aware margin.
        memory: the skin's memory on or off (None: the scenes' default, on with
            time-of-flight sensors).
        skin: every robot of every scene on this skin (None: the scenes' own).

    Returns:
        The content of ``sweep.json`` (or of ``replay.json``).
    """
    names = None
    if controllers is not None:
        names = [c.strip() for c in controllers.split(",") if c.strip()]
    if replay is not None:
        where = Path(out) if out is not None else Path("runs") / f"sweep-replay-{replay}"
        return replay_scene(
            replay,
            names,
            where,
            console=console,
            dynamic=dynamic,
            sensor_model=sensor_model,
            latency_margin=latency_margin,
            memory=memory,
            skin=skin,
        )
    where = Path(out) if out is not None else Path("runs") / f"sweep-{seed}"
    return run_sweep(
        scenes,
        seed,
        names,
        workers,
        ray,
        where,
        dynamic=dynamic,
        console=console,
        sensor_model=sensor_model,
        latency_margin=latency_margin,
        memory=memory,
        skin=skin,
    )
