r"""Run metrics (``metrics.json``), computed from a :class:`~springskin.sim.recorder.Recording`.

They read the recording's plain data only (its signals, skins, joint limits and collision
events), so ``springskin report DIR`` recomputes them from a run's folder.

Keys (SI units; the names carry the unit):

* ``collisions``: robot-obstacle and robot-robot contact events (a pair of geoms that starts
  touching); ``self_collisions``: contacts between one robot's own links.
* ``min_clearance_m``: the smallest exact distance between the robot's geometry and any
  obstacle or other robot over the run (negative: penetration depth).
* ``min_self_clearance_m``: the smallest exact distance between two of the robot's own links
  that could collide (not on one rigid body, not parent and child), sampled at the replay's
  frame rate (30 Hz).
* ``min_sensor_distance_m``: the smallest reading of any sensor.
* ``path_rms_error_m``, ``path_max_error_m``: RMS and maximum of ``||x - x_d||`` (the
  controlled point's position against the planned path; x, y only for a planar task).
* ``final_error_m``: at the end, the distance from the controlled point to the *goal*, the
  path's last point (x, y only for a planar task) — not to the planned point of that moment,
  which for a path longer than the run is a point on the way.
* ``path_end_s``: when the path reaches its last point (a run shorter than that cannot reach
  the goal in time; the verdict says so).
* ``reach_gap_m``: when the goal was missed, how far it lies outside the robot's reach from
  the final pose, obstacles ignored (0: within reach); null when the goal was reached.
* ``final_lambda``: the task combination value at the last tick; ``final_compressed``: the
  sensors whose springs were compressed then (what holds the robot off its goal).
* ``sensor_health`` (with the skin's health checks only, ``[robot.health]``): the sensors
  that were not ok during the run, each with its state at the end and its counts
  (:mod:`springskin.control.health`); with several robots each entry names its robot.
* ``return_time_s``: time from the end of the avoidance until the path error stays below
  :data:`RETURN_TOLERANCE_M` for the rest of the run; null if it never returns. The end of the
  avoidance is the last tick at which some enabled sensor read closer than its threshold
  (:math:`\min_k (d_k - f_k) < 0`, where every task combination function gives the avoidance
  at least half the weight): a geometric criterion, the same for every controller on the same
  scene. With no such tick, the time is counted from the start.
* ``chattering``: :func:`springskin.control.chattering` of the commanded joint velocity
  (total variation per second) [m/s^2 and rad/s^2 summed].
* ``max_joint_speed``: the largest commanded joint speed [m/s or rad/s].
* ``joint_limit_violations``: ticks at which some joint was beyond its limit by more than
  :data:`LIMIT_TOLERANCE` (1 mrad or 1 mm); ``joint_limit_depth``: the deepest excursion past
  a limit over the run [rad or m] (0 when none), ``joint_limit_joint``: that joint's name
  (null when none), ``joint_limit_unit``: ``rad`` or ``m``. In dynamic mode a joint held at
  its limit rests a fraction of that past it (MuJoCo's joint limits are soft constraints:
  about 1e-4 rad on the youBot's arm joint 2 under its own weight), which is no violation.
* ``control_step_us_median``, ``control_step_us_p99``: the controller step's wall time [µs].
* ``goal_tolerance_m``: the scenario's ``goal_tolerance``, read by the verdict
  (:mod:`springskin.analysis.verdict`).
* ``realtime_factor``: simulated time over wall-clock time of the whole loop (the compiled
  kernels are loaded by one untimed tick before it starts).

A recording's ``metrics_extra`` (what was measured outside its loop: ``springskin ros2-sim``
puts the node's step times and a ``ros2`` entry there) goes over these keys.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from springskin.control import chattering
from springskin.sim.recorder import Recording, RobotRecording

__all__ = ["RETURN_TOLERANCE_M", "LIMIT_TOLERANCE", "robot_metrics", "run_metrics", "WORST"]

RETURN_TOLERANCE_M = 0.01
#: How far past a joint limit counts as a violation [rad or m].
LIMIT_TOLERANCE = 1e-3

#: How the top-level value is taken from the robots' values: the worst case.
WORST: dict[str, str] = {
    "collisions": "sum",
    "self_collisions": "sum",
    "min_clearance_m": "min",
    "min_self_clearance_m": "min",
    "min_sensor_distance_m": "min",
    "path_rms_error_m": "max",
    "path_max_error_m": "max",
    "final_error_m": "max",
    "path_end_s": "max",
    "reach_gap_m": "max",
    "return_time_s": "max_or_null",
    "chattering": "max",
    "max_joint_speed": "max",
    "joint_limit_violations": "sum",
    "joint_limit_depth": "max",
    "control_step_us_median": "max",
    "control_step_us_p99": "max",
}


def _f(x: float) -> float | None:
    return None if x is None or not np.isfinite(x) else float(x)


def path_error(rec: dict[str, np.ndarray], planar: bool) -> np.ndarray:
    """Per-tick distance between the controlled point and the planned path point [m]."""
    e = rec["x"] - rec["x_d"]
    if planar:
        e = e[:, :2]
    return np.linalg.norm(e, axis=1)


def avoidance_end(t: np.ndarray, margin: np.ndarray) -> float:
    """Last time at which ``margin`` (min_k d_k - f_k) was negative; ``t[0]`` if never [s]."""
    active = np.flatnonzero(margin < 0)
    return float(t[active[-1]]) if len(active) else float(t[0])


def return_time(t: np.ndarray, margin: np.ndarray, err: np.ndarray, tol: float) -> float | None:
    """Time from the end of avoidance until the error stays under ``tol`` [s]; None if never."""
    ok = err < tol
    if not ok[-1]:
        return None
    bad = np.flatnonzero(~ok)
    settle = float(t[bad[-1] + 1]) if len(bad) else float(t[0])
    return max(0.0, settle - avoidance_end(t, margin))


def threshold_margin(rec: dict[str, np.ndarray], threshold: np.ndarray) -> np.ndarray:
    """Per tick, min over enabled sensors of d_k - f_k (inf where nothing is seen) [m]."""
    d = np.where(np.isfinite(rec["distance"]) & rec["enabled"], rec["distance"], np.inf)
    return np.min(d - threshold[None, :], axis=1)


def robot_metrics(recording: Recording, run: RobotRecording) -> dict[str, Any]:
    """The metrics of one robot of a recording."""
    rec = run.rec
    t = recording.t
    planar = run.task == "planar"
    err = path_error(rec, planar)
    dist = rec["distance"]
    finite = dist[np.isfinite(dist)]
    q = rec["q"]
    lo, hi = run.q_min, run.q_max
    tol = LIMIT_TOLERANCE
    viol = int(np.count_nonzero(np.any((q < lo - tol) | (q > hi + tol), axis=1)))
    past = np.maximum(lo - q, q - hi).clip(min=0.0) if len(q) else np.zeros((0, len(lo)))
    depth = past.max(axis=0) if len(past) else np.zeros(len(lo))
    worst = int(np.argmax(depth)) if depth.size and depth.max() > 0 else None
    spec = recording.scenario.robot[run.index]
    goal = np.asarray(spec.path.goal(rec["x_d"][-1][2]))  # a 2-D path at x_d's height
    k = 2 if planar else 3
    final = float(np.linalg.norm(rec["x"][-1][:k] - goal[:k]))
    compressed = rec["active"][-1] if len(rec["active"]) else np.zeros(0, bool)
    dt = recording.scenario.t_s
    return {
        "name": run.name,
        "controller": run.controller,
        "collisions": sum(1 for e in run.events if e.kind != "self"),
        "self_collisions": sum(1 for e in run.events if e.kind == "self"),
        "collision_events": [
            {"t_s": e.t, "kind": e.kind, "robot_geom": e.geom1, "other_geom": e.geom2}
            for e in run.events[:50]
        ],
        "collision_events_total": len(run.events),  # all of them are in recording.json
        "min_clearance_m": _f(np.nanmin(rec["clearance"])),
        "min_self_clearance_m": _f(np.min(rec["self_clearance"], initial=np.inf)),
        "min_sensor_distance_m": _f(finite.min()) if finite.size else None,
        "path_rms_error_m": float(np.sqrt(np.mean(err**2))),
        "path_max_error_m": float(err.max()),
        "final_error_m": final,
        "path_end_s": float(spec.path.end_time()),
        "reach_gap_m": None if run.reach_gap_m is None else float(run.reach_gap_m),
        "final_lambda": float(rec["lam"][-1]) if len(rec["lam"]) else None,
        "final_compressed": [n for n, c in zip(run.skin.names, compressed, strict=True) if c],
        "return_time_s": return_time(
            t, threshold_margin(rec, np.asarray(run.skin.threshold)), err, RETURN_TOLERANCE_M
        ),
        "chattering": float(chattering(rec["qdot_cmd"], dt)),
        "max_joint_speed": float(np.abs(rec["qdot_cmd"]).max()),
        "joint_limit_violations": viol,
        "joint_limit_depth": float(depth.max()) if worst is not None else 0.0,
        "joint_limit_joint": None if worst is None else run.joint_names[worst],
        "joint_limit_unit": None
        if worst is None
        else ("m" if run.joint_types[worst] == "slide" else "rad"),
        "control_step_us_median": float(np.median(rec["ctrl_us"])),
        "control_step_us_p99": float(np.percentile(rec["ctrl_us"], 99)),
    } | ({} if run.health is None else {"sensor_health": _unhealthy(run.health, len(t))})


def _unhealthy(health: Any, ticks: int) -> list[dict[str, Any]]:
    """The sensors whose health was not ok during the run.

    Stuck (at a value or at "nothing seen"), blind, stale or ghost-held at some tick, not ok
    at the end, or failed in more than 1 % of the ticks (a sensor fails until its first
    reading, and a zone sensor's frame fails now and then: those alone are not listed).
    """
    counts = ("stuck_ticks", "empty_ticks", "ghost_frames", "blind_ticks", "stale_ticks")
    return [
        dict(h)
        for h in health
        if h["state"] != "ok"
        or any(h.get(c, 0) for c in counts)
        or h["failed_ticks"] > 0.01 * ticks
    ]


def _worst(values: list[Any], how: str) -> Any:
    if how == "max_or_null":
        return None if any(v is None for v in values) else max(values)
    vals = [v for v in values if v is not None]
    if not vals:
        return None
    return {"sum": sum, "min": min, "max": max}[how](vals)


def run_metrics(recording: Recording) -> dict[str, Any]:
    """``metrics.json`` of a recording: the worst case on top, and per robot when several."""
    per = [robot_metrics(recording, r) for r in recording.robots]
    scn = recording.scenario
    duration = float(len(recording.t) * scn.t_s)
    out: dict[str, Any] = {
        "scenario": scn.name,
        "controller": ",".join(dict.fromkeys(recording.controller_names)),
        "duration_s": duration,
        "steps": int(len(recording.t)),
        "goal_tolerance_m": float(scn.goal_tolerance),
    }
    for key, how in WORST.items():
        out[key] = _worst([p[key] for p in per], how)
    out["realtime_factor"] = duration / max(recording.wall_time_s, 1e-9)
    out.update(recording.metrics_extra)  # measured outside the loop (ros2-sim's node)
    deepest = max(per, key=lambda p: p["joint_limit_depth"])
    out["joint_limit_joint"] = deepest["joint_limit_joint"]
    out["joint_limit_unit"] = deepest["joint_limit_unit"]
    farthest = max(per, key=lambda p: p["final_error_m"])
    out["final_lambda"] = farthest["final_lambda"]
    out["final_compressed"] = farthest["final_compressed"]
    if any("sensor_health" in p for p in per):  # with the health checks only
        out["sensor_health"] = [
            {**h, "robot": p["name"]} if len(per) > 1 else h
            for p in per
            for h in p.get("sensor_health", [])
        ]
    if len(per) > 1:
        out["robots"] = per
        out["goal_robot"] = farthest["name"]
    else:
        out["collision_events"] = per[0]["collision_events"]
        out["collision_events_total"] = per[0]["collision_events_total"]
    return out
