r"""SkinBench: seeded, versioned scene families where a skin-sensing controller must lead.

A first version (:data:`VERSION`). Every scene is the youBot's base (the ``base8`` skin of case
1, sensing range 1 m, omnidirectional sensors; planar task at 0.25 m/s, or holding its place),
drawn from a family by ``(family, index)`` with :func:`numpy.random.default_rng` seeded from
both, so a scene is the same on every machine and in every version with the same
:data:`VERSION`. Families (:data:`FAMILIES`):

- ``symmetric-pillar``: a pillar (radius 0.1-0.25 m) on the path's axis, head-on.
- ``clutter``: 3-4 pillars scattered on and beside the path (centres 1.1 m apart or more).
- ``narrow-passage``: a wall across the path with a 1.4-1.8 m gap near the axis.
- ``head-on-mover``: a ball rolling at the holding base at 0.4-0.9 m/s, up to 0.3 m off its
  centre line.
- ``person-crossing``: a person (cylinder, radius 0.25 m) walking across the path at
  0.5-1.0 m/s, timed to reach it with the robot.
- ``pinch``: two balls rolling at the holding base from both sides at 0.3-0.6 m/s.

Contestants (:data:`CONTESTANTS`): ``nsb-linear`` as the thesis has it, ``nsb-linear`` with
the deadlock escape and the closing springs (``escape_gain`` 1, ``closing_gain`` 1 s), and
``qp-damper`` on the same readings (when daqp is installed): these read the sensors only.
``mink (exact geometry)`` is the oracle: mink's differential IK with its collision limit
given every obstacle's exact geometry (:func:`_mink_run`; when mink is installed).

Metrics per run: success (final error under 2 cm and no contact), collisions, the clearance
(smallest exact distance over the run), time to goal (from when the error to the final goal
stays under 2 cm), chattering (total variation of the command per second), jerk (RMS of the
command's second difference per tick, divided by :math:`t_s^2`, [m/s³]) and the compute per
tick (median). Per family and contestant: the success rate, the collision rate, the clearance
p0/p5/p50 over the runs, the medians of the rest.

Feasibility is not checked (a person walking into the base may leave no way out). **Not in
this version:** the whole-body families (an object lowered onto the arm), ``--ray``.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context
from pathlib import Path
from typing import Any

import numpy as np

from springskin.bench.scenes import base_scene, box
from springskin.sim.scenario import Scenario

__all__ = ["CONTESTANTS", "FAMILIES", "VERSION", "run_skinbench", "skinbench_scene"]

#: The scene families' version: scenes with the same (family, index, VERSION) are the same.
VERSION = "0.1"
#: A run succeeds when it ends this close to its goal [m] with no contact.
GOAL_TOLERANCE = 0.02
#: Clearances are exact up to this distance [m] (mink's runs measure no farther).
CLEARANCE_MAX = 0.6
#: Name -> (controller, extra parameters).
CONTESTANTS: dict[str, tuple[str, dict[str, float]]] = {
    "nsb-linear": ("nsb-linear", {}),
    "nsb-linear+escape+closing": ("nsb-linear", {"escape_gain": 1.0, "closing_gain": 1.0}),
    "qp-damper": ("qp-damper", {}),
    "mink (exact geometry)": ("mink", {}),
}


def _pillar(rng: np.random.Generator) -> tuple[list[dict], float, float, bool]:
    r = rng.uniform(0.1, 0.25)
    x = rng.uniform(1.4, 2.0)
    pillar = {"name": "pillar", "type": "cylinder", "size": [r, 0.5], "pos": [x, 0.0, 0.5]}
    return [pillar], x + 1.6, 30.0, False


def _clutter(rng: np.random.Generator) -> tuple[list[dict], float, float, bool]:
    centres: list[tuple[float, float]] = []
    k = int(rng.integers(3, 5))
    while len(centres) < k:
        c = (rng.uniform(1.2, 4.0), rng.uniform(-0.6, 0.6))
        if all(np.hypot(c[0] - a, c[1] - b) >= 1.1 for a, b in centres):
            centres.append(c)
    obs = [
        {
            "name": f"p{i}",
            "type": "cylinder",
            "size": [float(rng.uniform(0.1, 0.2)), 0.5],
            "pos": [x, y, 0.5],
        }
        for i, (x, y) in enumerate(centres)
    ]
    return obs, 5.2, 45.0, False


def _passage(rng: np.random.Generator) -> tuple[list[dict], float, float, bool]:
    width = rng.uniform(1.4, 1.8)
    yc = rng.uniform(-0.3, 0.3)
    lo, hi = yc - width / 2, yc + width / 2
    walls = [box("wall_a", 1.8, 2.0, -4.0, lo), box("wall_b", 1.8, 2.0, hi, 4.0)]
    return walls, 3.6, 30.0, False


def _ball(name: str, start: list[float], to: list[float], speed: float) -> dict:
    return {
        "name": name,
        "type": "sphere",
        "size": [0.15],
        "pos": [*start, 0.15],
        "motion": {"waypoints": [[*to, 0.15]], "speed": speed},
    }


def _mover(rng: np.random.Generator) -> tuple[list[dict], float, float, bool]:
    speed = rng.uniform(0.4, 0.9)
    off = rng.uniform(-0.3, 0.3)
    return [_ball("ball", [4.0, off], [-6.0, off], speed)], 0.0, 10.0 / speed, True


def _person(rng: np.random.Generator) -> tuple[list[dict], float, float, bool]:
    speed = rng.uniform(0.5, 1.0)
    x = rng.uniform(1.5, 2.5)
    side = 1.0 if rng.random() < 0.5 else -1.0
    y0 = -side * speed * x / 0.25  # reaches the path when the planned point does
    person = {
        "name": "person",
        "type": "cylinder",
        "size": [0.25, 0.85],
        "pos": [x, y0, 0.85],
        "kind": "person",
        "motion": {"waypoints": [[x, -y0, 0.85]], "speed": speed},
    }
    return [person], 4.0, 30.0, False


def _pinch(rng: np.random.Generator) -> tuple[list[dict], float, float, bool]:
    s = rng.uniform(0.3, 0.6)
    x = rng.uniform(-0.2, 0.2)
    return (
        [_ball("left", [x, 3.0], [x, -5.0], s), _ball("right", [x + 0.05, -3.0], [x, 5.0], s)],
        0.0,
        8.0 / s,
        True,
    )


FAMILIES: dict[str, Callable[[np.random.Generator], tuple[list[dict], float, float, bool]]] = {
    "symmetric-pillar": _pillar,
    "clutter": _clutter,
    "narrow-passage": _passage,
    "head-on-mover": _mover,
    "person-crossing": _person,
    "pinch": _pinch,
}


def skinbench_scene(family: str, index: int, params: dict[str, Any] | None = None) -> Scenario:
    """Scene ``index`` of ``family`` (kinematic mode), with controller ``params``."""
    seed = [int.from_bytes(family.encode(), "little") % 2**32, index, int(VERSION.replace(".", ""))]
    obstacles, goal_x, duration, hold = FAMILIES[family](np.random.default_rng(seed))
    return base_scene(
        f"{family}-{index}",
        f"SkinBench {VERSION}: {family} #{index}",
        obstacles,
        goal_x,
        duration,
        params,
        mode="kinematic",
        t_s=0.005,
        hold=hold,
    )


def _run(job: tuple[str, int, str]) -> dict[str, Any]:
    from springskin.analysis.metrics import run_metrics
    from springskin.sim.runner import simulate

    family, index, contestant = job
    controller, params = CONTESTANTS[contestant]
    scn = skinbench_scene(family, index, params)
    t0 = time.perf_counter()
    if controller == "mink":
        mk = _mink_run(scn)
        err = np.linalg.norm(mk["xy"] - mk["goal"], axis=1)
        t = mk["t"]
        m = {
            "collisions": mk["collisions"],
            "min_clearance_m": mk["min_clearance_m"],
            "chattering": mk["chattering"],
            "control_step_us_median": mk["step_us"],
        }
        cmd = mk["cmd"]
    else:
        rec = simulate(scn, controller=controller, kinematic=True)
        m = run_metrics(rec)
        r = rec.robots[0].rec
        err = np.linalg.norm(r["x"][:, :2] - r["x_d"][-1, :2], axis=1)
        t = rec.t
        cmd = r["qdot_cmd"][:, :3]
    far = np.flatnonzero(err >= GOAL_TOLERANCE)
    if far.size == 0:
        t_goal: float | None = 0.0
    elif far[-1] + 1 < t.size:
        t_goal = float(t[far[-1] + 1])
    else:
        t_goal = None
    dt = scn.t_s
    success = bool(m["collisions"] == 0 and float(err[-1]) < GOAL_TOLERANCE)
    jerk = np.diff(cmd, n=2, axis=0) / (dt * dt)
    return {
        "family": family,
        "index": index,
        "contestant": contestant,
        "success": success,
        "collisions": int(m["collisions"]),
        "clearance_m": float(min(max(m["min_clearance_m"], 0.0), CLEARANCE_MAX)),
        "final_error_m": float(err[-1]),
        "time_to_goal_s": t_goal if success else None,
        "chattering": float(m["chattering"]),
        "jerk": float(np.sqrt(np.mean(np.sum(jerk * jerk, axis=1)))) if jerk.size else 0.0,
        "step_us": float(m["control_step_us_median"]),
        "wall_s": time.perf_counter() - t0,
    }


def _mink_run(scn: Scenario) -> dict[str, Any]:
    """Mink on the scene with its collision limit on the exact geometry, integrated kinematically.

    The setup of :func:`springskin.bench.mink.bench_mink` (frame task, configuration and
    velocity limits, the velocity damper between every robot geom and every obstacle geom
    with the skin's largest rest length and threshold), run for the scene's duration; the
    clearance is MuJoCo's exact distance between the same geom pairs, every tick.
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
    frame = rw.prefix + run.frame
    cfg = mink.Configuration(model, q=world.data.qpos.copy())
    cfg.data.mocap_pos[:] = world.data.mocap_pos
    cfg.update()
    task = mink.FrameTask(frame, "site", position_cost=[1.0, 1.0, 0.0], orientation_cost=0.0)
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
    cmd = np.empty((int(round(scn.duration / t_s)), 3))
    target = np.eye(4)
    target[:3, :3] = run.R_d
    T = int(round(scn.duration / t_s))
    xy = np.empty((T, 2))
    clearance = np.empty(T)
    v_prev = None
    tv = 0.0
    us = np.empty(T)
    fromto = np.zeros(6)
    for k in range(T):
        t = k * t_s
        p, _ = run.path(t)
        target[:3, 3] = (p[0], p[1], run.z_planar)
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
        cmd[k] = v[:3]
        xy[k] = cfg.data.site_xpos[site, :2]
        clearance[k] = min(
            mujoco.mj_geomDistance(model, cfg.data, g, o, CLEARANCE_MAX, fromto)
            for g in robot_geoms
            for o in obstacle_geoms
        )
    touching = clearance <= 0.0
    events = int(np.count_nonzero(touching[1:] & ~touching[:-1]) + touching[0])
    return {
        "xy": xy,
        "goal": np.asarray(run.path(scn.duration)[0][:2], float),
        "t": np.arange(T) * t_s,
        "collisions": events,
        "min_clearance_m": float(clearance.min()),
        "chattering": tv / scn.duration,
        "step_us": float(np.median(us)),
        "cmd": cmd,
    }


def _register() -> None:
    from springskin.peers import register_peers

    register_peers()  # qp-damper becomes a controller name (a no-op when it is one)


def _median(values: list[float | None]) -> float | None:
    kept = [v for v in values if v is not None]
    return float(np.median(kept)) if kept else None


def _summary(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    out = []
    for family in FAMILIES:
        for c in CONTESTANTS:
            sel = [r for r in rows if r["family"] == family and r["contestant"] == c]
            if not sel:
                continue
            clr = np.array([r["clearance_m"] for r in sel])
            tg = [r["time_to_goal_s"] for r in sel if r["success"]]
            out.append(
                {
                    "family": family,
                    "contestant": c,
                    "runs": len(sel),
                    "success_rate": float(np.mean([r["success"] for r in sel])),
                    "collision_rate": float(np.mean([r["collisions"] > 0 for r in sel])),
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


def run_skinbench(
    out: Path,
    *,
    scenes: int = 4,
    workers: int = 2,
    contestants: list[str] | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> dict[str, Any]:
    """Run every contestant on ``scenes`` scenes of every family; write skinbench.json/png.

    Args:
        out: the output folder.
        scenes: scenes per family.
        workers: processes (1: in this process).
        contestants: names of :data:`CONTESTANTS` (default: all whose solver is installed).
        progress: called with (done, total) after each run.

    Returns:
        ``{"version", "scenes_per_family", "runs", "summary", "wall_s"}``.
    """
    from springskin.peers import mink_available, qp_damper_available

    names = list(CONTESTANTS) if contestants is None else contestants
    if contestants is None and not qp_damper_available():
        names.remove("qp-damper")
    if contestants is None and not mink_available():
        names.remove("mink (exact geometry)")
    jobs = [(f, i, c) for f in FAMILIES for i in range(scenes) for c in names]
    t0 = time.perf_counter()
    rows: list[dict[str, Any]] = []
    if workers <= 1:
        _register()
        for job in jobs:
            rows.append(_run(job))
            if progress:
                progress(len(rows), len(jobs))
    else:
        with ProcessPoolExecutor(
            workers, mp_context=get_context("spawn"), initializer=_register
        ) as pool:
            for row in pool.map(_run, jobs):
                rows.append(row)
                if progress:
                    progress(len(rows), len(jobs))
    res = {
        "version": VERSION,
        "scenes_per_family": scenes,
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

    fams = list(FAMILIES)
    cons = list(dict.fromkeys(s["contestant"] for s in summary))
    fig, axes = plt.subplots(1, 2, figsize=(11, 3.8))
    w = 0.8 / max(len(cons), 1)
    for j, c in enumerate(cons):
        for ax, key in zip(axes, ("success_rate", "clearance_p0_m"), strict=True):
            vals = [
                next((s[key] for s in summary if s["family"] == f and s["contestant"] == c), 0)
                for f in fams
            ]
            ax.bar(np.arange(len(fams)) + j * w, vals, w, label=c)
    for ax, title in zip(axes, ("success rate", "clearance p0 [m]"), strict=True):
        ax.set_xticks(np.arange(len(fams)) + 0.4 - w / 2, fams, rotation=25, ha="right")
        ax.set_title(title)
    axes[0].legend(fontsize=8)
    fig.suptitle(f"SkinBench {VERSION}")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
