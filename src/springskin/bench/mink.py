r"""mink on springskin's scenes: its differential IK with collision avoidance, timed per tick.

:func:`bench_mink` builds a scenario's world (:func:`springskin.sim.world.build_world`: the
same youBot model, obstacles and tables) and runs mink on it: a ``FrameTask`` on the controlled
site (the base centre for a planar task, the end effector otherwise) following the scenario's
path, a ``ConfigurationLimit``, a ``VelocityLimit`` with the scenario's joint speed limits and
a ``CollisionAvoidanceLimit`` between every robot geom and every obstacle geom, solved with
DAQP. Each timed tick is ``mink.solve_ik(...)`` plus ``Configuration.integrate_inplace`` (that
is mink's forward kinematics, Jacobians, geometry distances, QP assembly and solve); moving the
task target and the moving obstacles happens outside the timing.

The collision limit is set up as the same velocity damper as ``qp-damper``'s. mink's variable
is the displacement :math:`\Delta q = \dot q\, t_s` and its bound is
:math:`\text{gain}\,(d - d_{min}) / t_s` on the approach per tick, so

.. math::

    \text{gain} = \frac{\xi\, t_s^2}{d_i - d_s}, \qquad d_{min} = d_s, \qquad
    \text{detection distance} = d_i

gives :math:`\dot d \ge -\xi (d - d_s)/(d_i - d_s)`, with :math:`d_i` the largest spring rest
length of the robot's skin, :math:`d_s` its largest threshold and :math:`\xi` as
in :class:`~springskin.peers.qp_damper.QPDamperController`. The frame task's gain
:math:`\gamma_g t_s` matches the path gain :math:`\gamma_g` (mink's task gain is the fraction
of the error removed per tick). mink measures exact geometry distances where springskin's
controllers read proximity sensors, so the two do not see the same distances; the benchmark
compares their cost per tick, not their behaviour.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

import numpy as np

from springskin.peers import mink_available
from springskin.peers.qp_damper import DAMPER_DEFAULTS, PeerUnavailable

__all__ = ["bench_mink", "mink_available"]


def _import_mink() -> Any:
    try:
        import mink
    except ImportError as exc:
        raise PeerUnavailable(
            "the mink benchmark", "mink", f"pip install mink; import failed: {exc}"
        ) from None
    return mink


def bench_mink(
    scene: str = "case1",
    ticks: int = 2000,
    *,
    warmup: int = 200,
    robot: int = 0,
    solver: str = "daqp",
    initial_q: Sequence[float] | None = None,
    t0: float = 0.0,
) -> dict:
    r"""Time mink's IK step on a scenario's world.

    Args:
        scene: a shipped scenario name or a scenario file.
        ticks: timed ticks (the path and moving obstacles advance by :math:`t_s` per tick).
        warmup: untimed ticks first.
        robot: which robot of the scenario (the others stand still).
        solver: the QP solver mink uses.
        initial_q: start the robot here instead of the scenario's initial configuration.
        t0: the path time [s] of the first tick (with ``initial_q``, to start mid-path).

    Returns:
        ``{"scene", "robot", "frame", "ticks", "t_s", "t0", "geom_pairs", "median_us",
        "p99_us", "mean_us", "constrained_ticks", "final_error_m", "mink_version",
        "mujoco_version", "solver"}``; times are per tick [µs]; ``constrained_ticks`` counts
        the timed ticks after which some robot-obstacle pair was within the detection distance.

    Raises:
        PeerUnavailable: mink is not installed (or does not import).
        SpringskinError: a bad scenario, robot index or tick count.
    """
    mink = _import_mink()
    import mujoco

    from springskin.control import validate as _validate
    from springskin.errors import SpringskinError
    from springskin.robot.model import DEFAULT_QDOT_MAX
    from springskin.sim.runner import Simulation
    from springskin.sim.scenario import resolve_scenario

    ticks = _validate.positive_int("ticks", ticks)
    warmup = int(_validate.nonnegative("warmup", warmup))
    scn = resolve_scenario(scene)
    if not (isinstance(robot, int) and 0 <= robot < len(scn.robot)):
        raise SpringskinError(f"robot: expected an index in [0, {len(scn.robot)}), got {robot!r}")
    t0 = float(t0)
    if initial_q is not None:
        spec = scn.robot[robot].model_copy(
            update={"initial_q": [float(v) for v in initial_q], "initial_ik": False}
        )
        scn = scn.model_copy(update={"robot": [*scn.robot[:robot], spec, *scn.robot[robot + 1 :]]})
    sim = Simulation(scn, kinematic=True)  # the world, the skins and the initial arm pose
    world, run = sim.world, sim.runs[robot]
    model, rw = world.model, run.world
    spec = rw.spec
    info = run.kin.info
    t_s = scn.t_s

    frame = rw.prefix + run.frame
    cfg = mink.Configuration(model, q=world.data.qpos.copy())
    cfg.data.mocap_pos[:] = world.data.mocap_pos
    cfg.update()
    gain = min(1.0, spec.params.get("gamma_g", 2.0) * t_s)
    if spec.task == "planar":
        task = mink.FrameTask(frame, "site", position_cost=[1.0, 1.0, 0.0], orientation_cost=0.0)
    else:
        rot = 1.0 if spec.task == "pose" else 0.0
        task = mink.FrameTask(frame, "site", position_cost=1.0, orientation_cost=rot)
    task.gain = gain

    qdot_max = (
        np.asarray(spec.limits.qdot_max, float)
        if spec.limits.qdot_max is not None
        else np.asarray(DEFAULT_QDOT_MAX[spec.model], float)
    )
    velocities = {rw.prefix + j: float(v) for j, v in zip(info.joint_names, qdot_max, strict=True)}
    xi = DAMPER_DEFAULTS["xi"]
    d_i = float(np.max(run.skin.rest_length))
    d_s = float(np.max(run.skin.threshold)) * DAMPER_DEFAULTS["d_s_fraction"]
    pairs = [([int(g) for g in rw.geoms], [int(g) for g in world.obstacle_geoms])]
    collision = mink.CollisionAvoidanceLimit(
        model,
        pairs,
        gain=xi * t_s * t_s / (d_i - d_s),
        minimum_distance_from_collisions=d_s,
        collision_detection_distance=d_i,
    )
    limits = [
        mink.ConfigurationLimit(model),
        mink.VelocityLimit(model, velocities),
        collision,
    ]

    path = run.path
    site_id = model.site(frame).id
    z_site = run.z_planar
    target = np.eye(4)
    target[:3, :3] = run.R_d

    solve_ik, integrate = mink.solve_ik, cfg.integrate_inplace
    tasks = [task]
    clock = time.perf_counter_ns
    samples = np.empty(ticks)
    x_d = np.zeros(3)
    constrained = 0
    for k in range(warmup + ticks):
        t = t0 + k * t_s
        p, _ = path(t)
        if p.shape[0] == 2:
            x_d[:] = (p[0], p[1], z_site)
        else:
            x_d[:] = p
        target[:3, 3] = x_d
        task.set_target(mink.SE3.from_matrix(target))
        for mv in world.movers:
            cfg.data.mocap_pos[mv.mocap_id] = mv.trajectory(t)[0]
        start = clock()
        v = solve_ik(cfg, tasks, t_s, solver, limits=limits)
        integrate(v, t_s)
        elapsed = clock() - start
        if k >= warmup:
            samples[k - warmup] = elapsed
            constrained += bool(np.isfinite(collision.compute_qp_inequalities(cfg, t_s).h).any())
    us = samples / 1000.0
    err = cfg.data.site_xpos[site_id] - x_d
    if spec.task == "planar":
        err = err[:2]
    return {
        "scene": scn.name,
        "robot": spec.name,
        "frame": frame,
        "ticks": ticks,
        "t_s": t_s,
        "t0": t0,
        "geom_pairs": len(collision.geom_id_pairs),
        "median_us": float(np.median(us)),
        "p99_us": float(np.percentile(us, 99)),
        "mean_us": float(us.mean()),
        "constrained_ticks": constrained,
        "final_error_m": float(np.linalg.norm(err)),
        "mink_version": _version("mink"),
        "mujoco_version": mujoco.__version__,
        "solver": solver,
    }


def _version(package: str) -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version(package)
    except PackageNotFoundError:
        return "unknown"
