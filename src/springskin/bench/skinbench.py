r"""SkinBench: seeded, versioned scene families where a skin-sensing controller must lead.

Version 0.3 (:data:`VERSION`). Each scene is drawn from a family by ``(family, index)`` with
:func:`numpy.random.default_rng` seeded from both and the version, so a scene is the same on
every machine and in every version with the same :data:`VERSION`. Seven base-only families
(the youBot's base with the ``base8`` skin, planar task) and two whole-body ones (the ``full17``
skin, the end effector's 3-D position task with base and arm free): see
:mod:`springskin.scenes.families` for the families (:data:`FAMILIES`) and the **feasibility
rule** (a sufficient test that a collision-free motion exists on the known geometry: for
moving obstacles, that the robot, moving as planned until a sensor can see the obstacle, can
then keep going, stop, or translate its base at its velocity limit so as to keep a margin
for the whole scene, acting only a reaction time after a sensor could see and changing its
velocity at the base's acceleration; for standing ones, by construction or by a simple
planner). Every run records ``feasible`` for the sensor model it read.

Sensor models (:data:`DEFAULT_SENSOR_MODELS`): the contestants that read the sensors run on
each sensor model asked for (``ideal``: the exact nearest point in every direction, as the
scenes give it; a time-of-flight model of :mod:`springskin.sensing.tof` at its real timing:
unsynchronised clocks, the bus's reads, dropout and bias); by default ``ideal`` and
``vl53l5cx-8x8``. The oracle reads no sensor and runs once (its sensor model: ``exact``).

Contestants (:data:`CONTESTANTS`): ``nsb-linear`` as the thesis has it, ``nsb-linear`` with
the deadlock escape and the closing springs (``escape_gain`` 1, ``closing_gain`` 1 s), the same
with the sidestep too (``sidestep_gain`` 2, :mod:`springskin.control.sidestep`), and
``qp-damper`` on the same readings (when daqp is installed): these read the sensors only.
``mink (exact geometry)`` is the oracle: mink's differential IK with its collision limit
given every obstacle's exact geometry (:func:`_mink_run`; when mink is installed); mink
models no obstacle motion, so it sees each moving obstacle where it is at each tick.

Metrics per run (each row names its ``sensor_model``): success (final error of the controlled
point under 2 cm and no contact), collisions, the clearance (smallest exact distance over the
run, capped at 0.6 m), time to goal (from when the error to the final goal stays under 2 cm),
chattering (total variation of the joint command per second), jerk (RMS of the command's
second difference per tick divided by :math:`t_s^2`: the base's three velocities for a planar
task [m/s³, rad/s³], all eight joints for a whole-body one; the ticks where the planned path's
own velocity steps, at its start and end, are left out, :func:`_jerk`) and the compute per
tick (median). Per family, contestant and sensor model (:func:`_summary`): the success rate
and the collision rate over all scenes and over the feasible ones, the clearance p0/p5/p50
over the runs, the medians of the rest.

The runs go to a local process pool (``workers``) or, with ``ray_address``, to Ray through
the sweep's connection code (:func:`springskin.sweep.runner.connect_ray`).
"""

from __future__ import annotations

import functools
import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context
from pathlib import Path
from typing import Any

import numpy as np

from springskin.errors import SpringskinError
from springskin.scenes.families import (
    FAMILIES,
    SCENE_T_S,
    VERSION,
    WHOLE_BODY,
    Draw,
    robot_dict,
)
from springskin.scenes.feasibility import feasibility
from springskin.scenes.traps import base_scene
from springskin.sim.scenario import Scenario, parse_scenario

__all__ = [
    "CONTESTANTS",
    "DEFAULT_SENSOR_MODELS",
    "FAMILIES",
    "MODES",
    "VERSION",
    "run_skinbench",
    "scene_draw",
    "scene_feasibility",
    "skinbench_scene",
]

#: A run succeeds when it ends this close to its goal [m] with no contact.
GOAL_TOLERANCE = 0.02
#: The simulation modes a SkinBench run takes (kinematic: the benchmark's numbers).
MODES = ("kinematic", "dynamic")
#: Clearances are exact up to this distance [m] (mink's runs measure no farther).
CLEARANCE_MAX = 0.6
#: Name -> (controller, extra parameters).
CONTESTANTS: dict[str, tuple[str, dict[str, float]]] = {
    "nsb-linear": ("nsb-linear", {}),
    "nsb-linear+escape+closing": ("nsb-linear", {"escape_gain": 1.0, "closing_gain": 1.0}),
    "nsb-linear+escape+closing+sidestep": (
        "nsb-linear",
        {"escape_gain": 1.0, "closing_gain": 1.0, "sidestep_gain": 2.0},
    ),
    "qp-damper": ("qp-damper", {}),
    "mink (exact geometry)": ("mink", {}),
}
#: The sensor models a SkinBench run takes by default: ideal, and the VL53L5CX in 8x8 mode at
#: its real timing.
DEFAULT_SENSOR_MODELS = ("ideal", "vl53l5cx-8x8")
#: The sensor model of the runs that read no sensor (the oracle).
EXACT = "exact"


def _seed(family: str, index: int) -> list[int]:
    return [int.from_bytes(family.encode(), "little") % 2**32, index, int(VERSION.replace(".", ""))]


@functools.lru_cache(maxsize=64)
def scene_draw(family: str, index: int) -> Draw:
    """The drawn scene ``index`` of ``family`` (obstacles, robot start, durations).

    Raises:
        SpringskinError: an unknown family or a negative index.
    """
    if family not in FAMILIES:
        raise SpringskinError(f"family: expected one of {', '.join(FAMILIES)}, got {family!r}")
    if not (isinstance(index, int) and index >= 0):
        raise SpringskinError(f"index: expected an integer >= 0, got {index!r}")
    return FAMILIES[family](np.random.default_rng(_seed(family, index)))


@functools.lru_cache(maxsize=256)
def scene_feasibility(family: str, index: int, sensor_model: str = "ideal") -> tuple[bool, str]:
    """The feasibility rule (:func:`springskin.scenes.feasibility.feasibility`) on one scene.

    ``sensor_model``: what the skin senses with (:data:`EXACT`, the oracle's, counts as
    ``ideal``).
    """
    kind = "ideal" if sensor_model == EXACT else sensor_model
    return feasibility(scene_draw(family, index), kind)


def skinbench_scene(
    family: str,
    index: int,
    params: dict[str, Any] | None = None,
    *,
    mode: str = "kinematic",
    duration: float | None = None,
    sensor_model: str = "ideal",
    memory: bool | None = None,
    skin: str | None = None,
) -> Scenario:
    """Scene ``index`` of ``family`` with controller ``params``.

    Args:
        family: a name of :data:`FAMILIES`.
        index: the scene's index (>= 0).
        params: controller parameters added to the family's.
        mode: ``kinematic`` (the benchmark's) or ``dynamic``.
        duration: cut the scene to this length [s] (smoke runs; None: the family's).
        sensor_model: ``ideal`` (or :data:`EXACT`: the same scene) or a time-of-flight model.
        memory: the skin's memory on or off (None: the scene's default, on with
            time-of-flight sensors).
        skin: the robot on another skin (a preset such as ``tof87``, or a file;
            :func:`springskin.sim.assembly.with_skin`: the family's springs apply to its
            sensors); None: the family's (``base8`` or ``full17``).

    Raises:
        SpringskinError: an unknown family, a bad index, an unknown sensor model or skin (the
            mode is checked by :func:`run_skinbench`).
    """
    from springskin.sim.assembly import with_memory, with_skin
    from springskin.sim.variants import with_sensor_model

    scn = with_memory(_scene(family, index, params, mode, duration), memory)
    if sensor_model not in ("ideal", EXACT):
        scn = with_sensor_model(scn, sensor_model)
    return with_skin(scn, skin)


def _scene(
    family: str, index: int, params: dict[str, Any] | None, mode: str, duration: float | None
) -> Scenario:
    draw = scene_draw(family, index)
    name, story = f"{family}-{index}", f"SkinBench {VERSION}: {family} #{index}"
    length = draw.duration if duration is None else min(float(duration), draw.duration)
    cut = length < draw.duration  # a smoke run may end before the path does
    if family not in WHOLE_BODY:
        return base_scene(
            name,
            story,
            draw.obstacles,
            draw.goal_x,
            length,
            params,
            mode=mode,
            t_s=SCENE_T_S,
            hold=draw.hold,
            allow_unfinished_path=cut,
            skin_range=draw.skin_range,
        )
    data = {
        "name": name,
        "story": story,
        "t_s": SCENE_T_S,
        "duration": length,
        "physics_dt": 0.001,
        "seed": 1,
        "mode": mode,
        "figures": [],
        "sensor_model": {"fov_deg": 360.0, "self_sensing": False},
        "robot": [robot_dict(draw, params) | {"allow_unfinished_path": cut}],
        "obstacle": draw.obstacles,
    }
    return parse_scenario(data, name)


Job = tuple  # (family, index, contestant, mode, duration[, sensor model[, memory[, skin]]])


def _run(job: Job) -> dict[str, Any]:
    """One contestant on one scene.

    ``job``: ``(family, index, contestant, mode, duration[, sensor model[, memory[, skin]]])``,
    the sensor model ``ideal``, the memory and the skin the scene's default when not given.
    The row's ``memory`` says whether the skin's memory ran, its ``skin`` which skin it was.
    """
    from springskin.analysis.metrics import run_metrics
    from springskin.sim.runner import Simulation

    family, index, contestant, mode, duration = job[:5]
    sensor_model = job[5] if len(job) > 5 else "ideal"
    memory = job[6] if len(job) > 6 else None
    skin = job[7] if len(job) > 7 else None
    controller, params = CONTESTANTS[contestant]
    scn = skinbench_scene(
        family,
        index,
        params,
        mode=mode,
        duration=duration,
        sensor_model=sensor_model,
        memory=memory,
        skin=skin,
    )
    dims = 2 if scn.robot[0].task == "planar" else 3
    t0 = time.perf_counter()
    remembers = False
    if controller == "mink":
        mk = _mink_run(scn)
        err = np.linalg.norm(mk["x"] - mk["goal"], axis=1)
        t = mk["t"]
        m = {
            "collisions": mk["collisions"],
            "min_clearance_m": mk["min_clearance_m"],
            "chattering": mk["chattering"],
            "control_step_us_median": mk["step_us"],
        }
        cmd, ref = mk["cmd"], mk["x_d"]
    else:
        sim = Simulation(scn, controller=controller, kinematic=mode == "kinematic")
        remembers = sim.runs[0].ctl.memory is not None
        rec = sim.run()
        m = run_metrics(rec)
        r = rec.robots[0].rec
        err = np.linalg.norm(r["x"][:, :dims] - r["x_d"][-1, :dims], axis=1)
        t = rec.t
        cmd = r["qdot_cmd"][:, :3] if dims == 2 else r["qdot_cmd"]
        ref = r["x_d"][:, :dims]
    far = np.flatnonzero(err >= GOAL_TOLERANCE)
    if far.size == 0:
        t_goal: float | None = 0.0
    elif far[-1] + 1 < t.size:
        t_goal = float(t[far[-1] + 1])
    else:
        t_goal = None
    dt = scn.t_s
    success = bool(m["collisions"] == 0 and float(err[-1]) < GOAL_TOLERANCE)
    feasible, how = scene_feasibility(
        family, index, EXACT if controller == "mink" else sensor_model
    )
    return {
        "family": family,
        "index": index,
        "contestant": contestant,
        "sensor_model": EXACT if controller == "mink" else sensor_model,
        "memory": remembers,
        "skin": scn.robot[0].skin if skin is None else skin,
        "feasible": feasible,
        "feasible_by": how,
        "success": success,
        "collisions": int(m["collisions"]),
        "clearance_m": float(min(max(m["min_clearance_m"], 0.0), CLEARANCE_MAX)),
        "final_error_m": float(err[-1]),
        "time_to_goal_s": t_goal if success else None,
        "chattering": float(m["chattering"]),
        "jerk": _jerk(cmd, ref, dt),
        "step_us": float(m["control_step_us_median"]),
        "wall_s": time.perf_counter() - t0,
    }


def _jerk(cmd: np.ndarray, ref: np.ndarray, dt: float) -> float:
    """RMS of the command's second difference over :math:`t_s^2`, away from the path's steps.

    The planned path's own velocity steps (its start and its end, where the planned speed
    jumps) are left out with the 3 ticks either side: every controller follows them, and they
    would otherwise dominate the RMS.
    """
    if len(cmd) < 3:
        return 0.0
    jerk = np.linalg.norm(np.diff(cmd, n=2, axis=0), axis=1) / (dt * dt)
    keep = np.ones(jerk.size, bool)
    if len(ref) >= 2:
        v_ref = np.vstack([np.zeros((1, ref.shape[1])), np.diff(ref, axis=0)]) / dt  # at rest first
        steps = np.flatnonzero(np.linalg.norm(np.diff(v_ref, axis=0), axis=1) > 1e-6)
        for k in steps:
            keep[max(0, k - 3) : k + 4] = False
    return float(np.sqrt(np.mean(jerk[keep] ** 2))) if keep.any() else 0.0


def _mink_run(scn: Scenario) -> dict[str, Any]:
    """Mink on the scene with its collision limit on the exact geometry, integrated kinematically.

    The setup of :func:`springskin.bench.mink.bench_mink` (frame task on the base centre for a
    planar task, on the end effector's position for a whole-body one; configuration and
    velocity limits; the velocity damper between every robot geom and every obstacle geom
    with the skin's largest rest length and threshold), run for the scene's duration. mink
    models no obstacle motion: it sees each moving obstacle where it is at the tick (its
    damper bounds the robot's own approach only). The clearance is MuJoCo's exact distance
    between the same geom pairs, every tick.
    """
    import mujoco

    from springskin.bench.mink import _import_mink
    from springskin.peers.qp_damper import DAMPER_DEFAULTS
    from springskin.robot.model import DEFAULT_QDOT_MAX
    from springskin.sim.runner import Simulation

    mink = _import_mink()
    sim = Simulation(scn, kinematic=True)
    world, run = sim.world, sim.runs[0]
    model, rw = world.model, run.world
    spec, t_s = rw.spec, scn.t_s
    planar = spec.task == "planar"
    frame = rw.prefix + run.frame
    cfg = mink.Configuration(model, q=world.data.qpos.copy())
    cfg.data.mocap_pos[:] = world.data.mocap_pos
    cfg.update()
    if planar:
        task = mink.FrameTask(frame, "site", position_cost=[1.0, 1.0, 0.0], orientation_cost=0.0)
    else:
        task = mink.FrameTask(frame, "site", position_cost=1.0, orientation_cost=0.0)
    task.gain = min(1.0, spec.params.get("gamma_g", 2.0) * t_s)
    qdot_max = np.asarray(DEFAULT_QDOT_MAX[spec.model], float)
    names = run.kin.info.joint_names
    velocities = {rw.prefix + j: float(v) for j, v in zip(names, qdot_max, strict=True)}
    d_i = float(np.max(run.skin.rest_length))
    d_s = float(np.max(run.skin.threshold)) * DAMPER_DEFAULTS["d_s_fraction"]
    robot_geoms = [int(g) for g in rw.geoms]
    obstacle_geoms = [int(g) for g in world.obstacle_geoms]
    limits = [
        mink.ConfigurationLimit(model),
        mink.VelocityLimit(model, velocities),
        mink.CollisionAvoidanceLimit(
            model,
            [(robot_geoms, obstacle_geoms)],
            gain=DAMPER_DEFAULTS["xi"] * t_s * t_s / (d_i - d_s),
            minimum_distance_from_collisions=d_s,
            collision_detection_distance=d_i,
        ),
    ]
    site = model.site(frame).id
    dofs = np.array([model.joint(rw.prefix + j).dofadr[0] for j in names])
    T = int(round(scn.duration / t_s))
    dims = 2 if planar else 3
    cmd = np.empty((T, 3 if planar else len(dofs)))
    target = np.eye(4)
    target[:3, :3] = run.R_d
    x = np.empty((T, dims))
    x_d = np.empty((T, dims))
    clearance = np.empty(T)
    v_prev = None
    tv = 0.0
    us = np.empty(T)
    fromto = np.zeros(6)
    for k in range(T):
        t = k * t_s
        p, _ = run.path(t)
        target[:3, 3] = (p[0], p[1], run.z_planar) if p.shape[0] == 2 else p
        x_d[k] = p[:dims]
        task.set_target(mink.SE3.from_matrix(target))
        for mv in world.movers:
            cfg.data.mocap_pos[mv.mocap_id] = mv.trajectory(t)[0]
        start = time.perf_counter_ns()
        v = mink.solve_ik(cfg, [task], t_s, "daqp", limits=limits)
        cfg.integrate_inplace(v, t_s)
        us[k] = (time.perf_counter_ns() - start) / 1000.0
        v = v[dofs]
        if v_prev is not None:
            tv += float(np.abs(v - v_prev).sum())
        v_prev = v
        cmd[k] = v[: cmd.shape[1]]
        x[k] = cfg.data.site_xpos[site, :dims]
        clearance[k] = min(
            mujoco.mj_geomDistance(model, cfg.data, g, o, CLEARANCE_MAX, fromto)
            for g in robot_geoms
            for o in obstacle_geoms
        )
    touching = clearance <= 0.0
    events = int(np.count_nonzero(touching[1:] & ~touching[:-1]) + touching[0])
    goal = np.asarray(run.path(scn.duration)[0], float)
    return {
        "x": x,
        "x_d": x_d,
        "goal": goal[:dims],
        "t": np.arange(T) * t_s,
        "collisions": events,
        "min_clearance_m": float(clearance.min()),
        "chattering": tv / scn.duration,
        "step_us": float(np.median(us)),
        "cmd": cmd,
    }


def _median(values: list[float | None]) -> float | None:
    kept = [v for v in values if v is not None]
    return float(np.median(kept)) if kept else None


def _rate(flags: list[bool]) -> float | None:
    return float(np.mean(flags)) if flags else None


def _summary(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per family, contestant and sensor model: rates (all and feasible scenes), percentiles."""
    out = []
    kinds = list(dict.fromkeys(r.get("sensor_model", "ideal") for r in rows))
    for family, c, kind in ((f, c, k) for f in FAMILIES for c in CONTESTANTS for k in kinds):
        sel = [
            r
            for r in rows
            if (r["family"], r["contestant"], r.get("sensor_model", "ideal")) == (family, c, kind)
        ]
        if not sel:
            continue
        feas = [r for r in sel if r["feasible"]]
        clr = np.array([r["clearance_m"] for r in sel])
        tg = [r["time_to_goal_s"] for r in sel if r["success"]]
        out.append(
            {
                "family": family,
                "contestant": c,
                "sensor_model": kind,
                "runs": len(sel),
                "feasible_runs": len(feas),
                "success_rate": float(np.mean([r["success"] for r in sel])),
                "success_rate_feasible": _rate([r["success"] for r in feas]),
                "collision_rate": float(np.mean([r["collisions"] > 0 for r in sel])),
                "collision_rate_feasible": _rate([r["collisions"] > 0 for r in feas]),
                "clearance_p0_m": float(np.percentile(clr, 0)),
                "clearance_p5_m": float(np.percentile(clr, 5)),
                "clearance_p50_m": float(np.percentile(clr, 50)),
                "time_to_goal_s": float(np.median(tg)) if tg else None,
                "chattering": float(np.median([r["chattering"] for r in sel])),
                "jerk": _median([r["jerk"] for r in sel]),
                "step_us": float(np.median([r["step_us"] for r in sel])),
            }
        )
    return out


def _run_ray(
    address: str, jobs: list[Job], workers: int, done: Callable[[dict[str, Any]], None]
) -> dict[str, Any]:
    """The jobs as Ray tasks, through the sweep's connection (:mod:`springskin.sweep.runner`)."""
    from springskin.sweep.runner import connect_ray

    ray, owned = connect_ray(address, workers)
    try:
        cpus = int(ray.cluster_resources().get("CPU", 0))
        remote = ray.remote(num_cpus=1)(_run)
        pending = [remote.remote(j) for j in jobs]
        while pending:
            finished, pending = ray.wait(pending, num_returns=1)
            for ref in finished:
                done(ray.get(ref))
    finally:
        if owned:
            ray.shutdown()
    return {"backend": "ray", "address": address, "cluster_cpus": cpus}


def run_skinbench(
    out: Path,
    *,
    scenes: int = 10,
    workers: int = 2,
    contestants: list[str] | None = None,
    families: list[str] | None = None,
    mode: str = "kinematic",
    duration: float | None = None,
    ray_address: str | None = None,
    progress: Callable[[int, int], None] | None = None,
    sensor_models: list[str] | None = None,
    memory: bool | None = None,
    skin: str | None = None,
) -> dict[str, Any]:
    """Run every contestant on ``scenes`` scenes of every family; write skinbench.json/png.

    Args:
        out: the output folder.
        scenes: scenes per family.
        workers: processes (1: in this process); with ``ray_address="local"``, the CPUs of
            the Ray instance it starts.
        contestants: names of :data:`CONTESTANTS` (default: all whose solver is installed).
        families: names of :data:`FAMILIES` (default: all).
        mode: ``kinematic`` (the benchmark's) or ``dynamic``.
        duration: cut every scene to this length [s] (smoke runs; None: the families').
        ray_address: None for the local process pool; ``"auto"``, ``"local"`` or
            ``host:port`` to run on Ray (extra ``cluster``), as ``springskin sweep --ray``.
        progress: called with (done, total) after each run.
        sensor_models: the sensor models the sensing contestants run on (default
            :data:`DEFAULT_SENSOR_MODELS`); the oracle runs once whatever they are.
        memory: the skin's memory on or off in every run (None: the scenes' default, on with
            the time-of-flight models); each run's row says whether it ran.
        skin: every robot on this skin (:func:`skinbench_scene`; None: the families' own);
            each run's row names its skin.

    Returns:
        ``{"version", "scenes_per_family", "mode", "sensor_models", "memory", "skin",
        "backend", "runs", "summary", "wall_s"}``; ``memory``: ``"on"``, ``"off"`` or
        ``"default"``; ``skin``: the name given, or ``"family"``.

    Raises:
        SpringskinError: an unknown family, contestant, sensor model, skin or mode, or Ray
            missing or unreachable.
    """
    from springskin.peers import mink_available, qp_damper_available
    from springskin.sensing.tof import SENSOR_KINDS

    if mode not in MODES:
        raise SpringskinError(f"mode: expected {' or '.join(repr(m) for m in MODES)}, got {mode!r}")

    names = list(CONTESTANTS) if contestants is None else list(contestants)
    if contestants is None and not qp_damper_available():
        names.remove("qp-damper")
    if contestants is None and not mink_available():
        names.remove("mink (exact geometry)")
    fams = list(FAMILIES) if families is None else list(families)
    kinds = list(DEFAULT_SENSOR_MODELS if sensor_models is None else sensor_models)
    checks = (
        ("contestant", names, CONTESTANTS),
        ("family", fams, FAMILIES),
        ("sensor model", kinds, SENSOR_KINDS),
    )
    for kind, given, known in checks:
        bad = [n for n in given if n not in known]
        if bad:
            raise SpringskinError(f"{kind}: expected one of {', '.join(known)}, got {bad[0]!r}")
    if not kinds:
        raise SpringskinError("sensor model: expected at least one, got none")
    if skin is not None:
        skinbench_scene(fams[0], 0, skin=skin)  # an unknown skin fails here, before any run
    jobs: list[Job] = [
        (f, i, c, mode, duration, k, memory, skin)
        for f in fams
        for i in range(scenes)
        for c in names
        for k in (kinds[:1] if CONTESTANTS[c][0] == "mink" else kinds)
    ]
    t0 = time.perf_counter()
    rows: list[dict[str, Any]] = []

    def done(row: dict[str, Any]) -> None:
        rows.append(row)
        if progress:
            progress(len(rows), len(jobs))

    backend: dict[str, Any] = {"backend": "local", "workers": workers}
    if ray_address is not None:
        backend = _run_ray(ray_address, jobs, workers, done)
    elif workers <= 1:
        for job in jobs:
            done(_run(job))
    else:
        with ProcessPoolExecutor(workers, mp_context=get_context("spawn")) as pool:
            for row in pool.map(_run, jobs):
                done(row)
    order = {(j[0], j[1], j[2], EXACT if CONTESTANTS[j[2]][0] == "mink" else j[5]): k
             for k, j in enumerate(jobs)}  # fmt: skip
    rows.sort(key=lambda r: order[(r["family"], r["index"], r["contestant"], r["sensor_model"])])
    res = {
        "version": VERSION,
        "scenes_per_family": scenes,
        "mode": mode,
        "sensor_models": kinds,
        "memory": "default" if memory is None else "on" if memory else "off",
        "skin": "family" if skin is None else skin,
        "backend": backend,
        "runs": rows,
        "summary": _summary(rows),
        "wall_s": time.perf_counter() - t0,
    }
    out.mkdir(parents=True, exist_ok=True)
    import json

    (out / "skinbench.json").write_text(json.dumps(res, indent=1))
    _plot(res["summary"], out / "skinbench.png")
    return res


def _plot(summary: list[dict[str, Any]], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fams = list(dict.fromkeys(s["family"] for s in summary))
    cons = list(dict.fromkeys((s["contestant"], s["sensor_model"]) for s in summary))
    several = len({k for _, k in cons} - {EXACT}) > 1
    keys = ("success_rate", "collision_rate_feasible", "clearance_p0_m")
    titles = ("success rate", "collision rate, feasible scenes", "clearance p0 [m]")
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.2))
    w = 0.8 / max(len(cons), 1)
    for j, c in enumerate(cons):
        for ax, key in zip(axes, keys, strict=True):
            vals = [
                next(
                    (
                        s[key] or 0.0
                        for s in summary
                        if s["family"] == f and (s["contestant"], s["sensor_model"]) == c
                    ),
                    0,
                )
                for f in fams
            ]
            label = f"{c[0]} · {c[1]}" if several and c[1] != EXACT else c[0]
            ax.bar(np.arange(len(fams)) + j * w, vals, w, label=label)
    for ax, title in zip(axes, titles, strict=True):
        ax.set_xticks(np.arange(len(fams)) + 0.4 - w / 2, fams, rotation=30, ha="right")
        ax.set_title(title)
    handles, labels = axes[0].get_legend_handles_labels()
    ncol = min(len(cons), 4)
    fig.legend(handles, labels, loc="lower center", ncol=ncol, fontsize=9, frameon=False)
    fig.suptitle(f"SkinBench {VERSION}")
    fig.tight_layout(rect=(0.0, 0.06, 1.0, 1.0))
    fig.savefig(path, dpi=110)
    plt.close(fig)
