r"""The sweep's random scenes: one seed, one scene.

One integer decides a scene: :func:`generate_scene` draws everything from
``numpy.random.default_rng(seed)``, so ``springskin sweep --replay SEED`` rebuilds exactly the
scene that scene seed stands for. Scene ``i`` of a sweep with seed ``S`` has the scene seed
:func:`springskin.sweep.scenes.scene_seed` ``(S, i) = S * 100000 + i``.

Two kinds of scene, drawn with equal probability:

* ``base``: the youBot with the ``base8`` skin (:math:`r_k` = 0.9 m, f = 0.4 m, range 1 m) and
  the arm stowed as in case 1; a planar path for the base centre through 2 or 3 waypoints
  (1-2.5 m in all, at 0.3-0.5 m/s); 1 to 4 obstacles (sphere, box, cylinder or capsule,
  standing on the floor) near the path, each moving with probability 0.4.
  :math:`\gamma_o` = 1, :math:`\gamma_g` = 2 (case 1), :math:`\epsilon` = 0.08 m.
* ``arm``: the ``full17`` skin with smaller springs on the arm (:math:`r_k` = 0.25 m,
  f = 0.15 m on arm links 2 and 3 and on the gripper, as case 4 has on links 2 and 3; the
  base's as above); the end effector holds a point in front of the base or follows one
  straight segment of 0.1-0.25 m; 1 or 2 obstacles (any of the four kinds, at arm height)
  near the arm, each moving with probability 0.5. :math:`\gamma_g` = 2,
  :math:`\epsilon` = 0.05 m (case 4) and :math:`\gamma_o` = 2, so that the arm's short
  springs flee at up to 0.22 m/s (0.11 m/s with :math:`\gamma_o` = 1: nothing that moves
  fast enough to pass the arm and leave within a scene would be feasible).

Both kinds use K = 100 1/m for the arctan function: with a gentler slope it leaves the path
task a share of the weight even deep inside the threshold (5 % at 0.3 m inside it for case 1's
K = 20, 2 % for case 4's K = 50), enough for a ring of converging obstacles to push through.

Every scene is kinematic (dynamics optional) at :data:`T_S` = 0.01 s (the rate of thesis
case 5) and lasts 6-8.5 s: the path ends at least 3 s before the end, moving obstacles cross it
(or the arm) at least :data:`QUIET_END` before the end and are out of the way :data:`SETTLE`
before it, so that the robot has time to return. Sensors are omnidirectional
(``fov_deg = 360``) and do not see the robot itself, as in the shipped cases. Half the scenes
(a seeded draw) have noisy sensors, :data:`NOISE_STD` = 1 cm and :data:`DROPOUT` = 5 %; the
others exact ones.

Obstacles are placed against the robot's collision geometry (covered by spheres, see
:func:`~springskin.scenes.primitives.robot_hull`) at its initial configuration: standing
obstacles start outside every sensor's threshold band :math:`f_k + \epsilon` (the robot starts
free), stand a passage for the robot apart from one another (base scenes), and leave the goal
free; moving ones head for a point of the path (base) or of the arm (arm) at a random time, at a
speed drawn uniformly in [0.1, :data:`SPEED_OVER_FLEE`] (base) or [0.5, :data:`SPEED_OVER_FLEE`]
(arm) times the flee speed (:func:`~springskin.scenes.feasibility.flee_speed`), and end their
motion away from the goal, except that with probability :data:`PARK_PROBABILITY` the first one
parks on the goal.

Which of them no controller could solve says :mod:`springskin.scenes.feasibility`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from springskin.errors import SpringskinError
from springskin.robot.skin import Skin
from springskin.scenes.feasibility import flee_speed
from springskin.scenes.primitives import (
    _ARM_PARAMS,
    _ARM_RAISED,
    _ARM_SPRING,
    _ARM_SPRUNG,
    _ARM_STOWED,
    _BASE_SENSOR_Z,
    _BASE_SKIN,
    Obstacle,
    arm_ik,
    obstacle_distances,
    position_at,
    robot_hull,
    rounded,
    youbot_kinematics,
    youbot_skin,
)
from springskin.sim.scenario import Scenario, parse_scenario

__all__ = [
    "DROPOUT",
    "NOISE_STD",
    "PARK_PROBABILITY",
    "QUIET_END",
    "SETTLE",
    "SCENE_KINDS",
    "SPEED_OVER_FLEE",
    "T_S",
    "generate_scene",
    "generate_scene_data",
]

#: Control period of every sweep scene [s].
T_S = 0.01
#: Sensor noise of the noisy scenes [m].
NOISE_STD = 0.01
#: Dropout probability of the noisy scenes.
DROPOUT = 0.05
#: The fastest moving obstacles move at this multiple of the flee speed.
SPEED_OVER_FLEE = 1.1
#: Moving obstacles cross the path or the arm at least this long before the end [s].
QUIET_END = 3.5
#: ... and are out of every threshold band (arm) or away from the goal this long before it [s].
SETTLE = 1.5
#: Probability that the first moving obstacle of a scene ends its motion on the goal.
PARK_PROBABILITY = 0.05
#: The two kinds of scene.
SCENE_KINDS = ("base", "arm")

#: The base scenes' controller parameters (case 1's, with K = 100 1/m).
_BASE_PARAMS = {"gamma_o": 1.0, "gamma_g": 2.0, "K": 100.0, "eps": 0.08}
# Placement margins [m]: beyond a threshold band (f + eps) by this much at the start; the gap
# between standing obstacles of a base scene (the base's width and both sides' thresholds).
_BAND_SLACK = 0.05
_PASSAGE = 1.0
_ARM_NEAR = 0.45  # a standing obstacle of an arm scene is at most this far from the robot
_MAX_TRIES = 40
_MOVER_START = 0.3  # smallest clearance to an arm scene's robot at the start [m]
_SHAPES = ("sphere", "box", "cylinder", "capsule")
_COLOURS = {
    "sphere": (0.85, 0.2, 0.2, 1.0),
    "box": (0.35, 0.55, 0.85, 1.0),
    "cylinder": (0.3, 0.7, 0.4, 1.0),
    "capsule": (0.85, 0.6, 0.15, 1.0),
}


@dataclass
class _Pose:
    """The robot at its initial configuration: covering spheres and sensor positions."""

    q: np.ndarray
    hull: np.ndarray
    radii: np.ndarray
    hull_links: np.ndarray
    sensors: np.ndarray
    sensor_links: np.ndarray
    threshold: np.ndarray

    def clearance(self, ob: dict[str, Any], pos: np.ndarray | None = None) -> float:
        """Distance between the robot's covering spheres and an obstacle [m]."""
        return float((obstacle_distances(self.hull, ob, pos) - self.radii).min())

    def band(self, ob: dict[str, Any], eps: float, pos: np.ndarray | None = None) -> float:
        """Smallest d_k - (f_k + eps) over the sensors for an obstacle (> 0: outside) [m]."""
        return float((obstacle_distances(self.sensors, ob, pos) - self.threshold - eps).min())


def _pose(q: np.ndarray, skin: Skin) -> _Pose:
    kin, hull = youbot_kinematics(), robot_hull()
    pts = kin.sensor_points(q, hull).pos.copy()
    sp = kin.sensor_points(q, skin).pos.copy()
    return _Pose(q, pts, hull.radii, np.array(hull.links), sp, np.array(skin.links), skin.threshold)


def _shape(rng: np.random.Generator, scale: float) -> tuple[str, list[float], float]:
    """A random primitive: its type, MuJoCo size and half-height when upright [m]."""
    kind = str(rng.choice(_SHAPES))
    if kind == "sphere":
        r = rng.uniform(0.08, 0.25) * scale
        return kind, [r], r
    if kind == "box":
        hx, hy = rng.uniform(0.05, 0.22, 2) * scale
        hz = rng.uniform(0.1, 0.4) * scale
        return kind, [hx, hy, hz], hz
    if kind == "cylinder":
        r, h = rng.uniform(0.05, 0.2) * scale, rng.uniform(0.1, 0.45) * scale
        return kind, [r, h], h
    r, h = rng.uniform(0.05, 0.15) * scale, rng.uniform(0.1, 0.3) * scale
    return kind, [r, h], h + r


def _obstacle(
    name: str, kind: str, size: list[float], pos: np.ndarray, euler: Sequence[float] | np.ndarray
) -> Obstacle:
    return {
        "name": name,
        "type": kind,
        "size": [rounded(s) for s in size],
        "pos": [rounded(p) for p in pos],
        "euler": [rounded(e) for e in euler],
        "rgba": list(_COLOURS[kind]),
    }


def _with_motion(
    ob: dict[str, Any], end: np.ndarray, speed: float, start_time: float
) -> dict[str, Any]:
    ob["motion"] = {
        "waypoints": [[rounded(p) for p in end]],
        "speed": rounded(speed),
        "start_time": rounded(start_time),
    }
    return ob


def _polyline_point(points: np.ndarray, s: float) -> tuple[np.ndarray, float]:
    """The point at arc length ``s`` along a polyline, and that arc length."""
    seg = np.diff(points, axis=0)
    lengths = np.linalg.norm(seg, axis=1)
    s = float(np.clip(s, 0.0, lengths.sum()))
    rest = s
    for p, d, length in zip(points[:-1], seg, lengths, strict=True):
        if rest <= length:
            return p + d * (rest / max(length, 1e-12)), s
        rest -= length
    return points[-1].copy(), s


def _unit(rng: np.random.Generator, elevation: float = 0.0) -> np.ndarray:
    phi, el = rng.uniform(-math.pi, math.pi), rng.uniform(-elevation, elevation)
    return np.array([math.cos(phi) * math.cos(el), math.sin(phi) * math.cos(el), math.sin(el)])


def _rot_z(yaw: float, v: np.ndarray) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([c * v[0] - s * v[1], s * v[0] + c * v[1], v[2]])


# -- scenes ------------------------------------------------------------------------------------
def _base_scene(rng: np.random.Generator, parking: bool) -> dict[str, Any]:
    yaw = rng.uniform(-math.pi, math.pi)
    speed = rng.uniform(0.3, 0.5)
    path_time = rng.uniform(3.5, 5.0)
    duration = path_time + rng.uniform(3.0, 3.5)
    length = speed * path_time
    n_seg = int(rng.integers(1, 3))
    heading = rng.uniform(-math.pi, math.pi)
    split = rng.uniform(0.35, 0.65) if n_seg == 2 else 1.0
    pts = [np.zeros(2)]
    for k in range(n_seg):
        if k:
            heading += rng.uniform(-0.5 * math.pi, 0.5 * math.pi)
        seg = length * (split if k == 0 else 1.0 - split)
        pts.append(pts[-1] + seg * np.array([math.cos(heading), math.sin(heading)]))
    points = np.array([[rounded(x) for x in p] for p in pts])
    speed = rounded(speed)
    goal = np.array([points[-1, 0], points[-1, 1], _BASE_SENSOR_Z])
    q0 = np.array([0.0, 0.0, rounded(yaw), *_ARM_STOWED])
    skin = youbot_skin("base")
    pose = _pose(q0, skin)
    eps = _BASE_PARAMS["eps"]
    r_goal = float(skin.rest_length.max())
    v_flee = flee_speed(skin, _BASE_PARAMS["gamma_o"])

    def goal_free(ob: dict[str, Any], at: np.ndarray | None = None) -> bool:
        return float(obstacle_distances(goal[None], ob, at)[0]) >= r_goal + _BAND_SLACK

    obstacles: list[dict[str, Any]] = []
    statics: list[tuple[np.ndarray, float]] = []
    for j in range(int(rng.integers(1, 5))):
        kind, size, half_h = _shape(rng, 1.0)
        hr = math.hypot(size[0], size[1]) if kind == "box" else size[0]
        euler = (0.0, 0.0, rng.uniform(-180.0, 180.0))
        if rng.random() >= 0.4:  # standing
            for _ in range(_MAX_TRIES):
                c, _s = _polyline_point(points, rng.uniform(0.0, 1.0) * length)
                pos = np.array([*(c + rng.uniform(-0.5, 0.5, 2)), half_h])
                ob = _obstacle(f"obstacle{j}", kind, size, pos, euler)
                apart = all(
                    float(np.linalg.norm(pos[:2] - p[:2])) - hr - h >= _PASSAGE for p, h in statics
                )
                if apart and goal_free(ob) and pose.band(ob, eps) >= _BAND_SLACK:
                    obstacles.append(ob)
                    statics.append((pos, hr))
                    break
            continue
        v = rng.uniform(0.1, SPEED_OVER_FLEE) * v_flee
        park = parking and not any("motion" in o for o in obstacles)
        for _ in range(_MAX_TRIES):
            c, s = _polyline_point(points, rng.uniform(0.2, 1.0) * length)
            t_cross = float(np.clip(s / speed + rng.uniform(-1.0, 1.0), 1.0, duration - QUIET_END))
            u = _unit(rng)
            target = np.array([*(c + rng.uniform(-0.1, 0.1, 2)), half_h])
            lead = max(v * t_cross, 1.0)
            end = np.array([goal[0], goal[1], half_h]) if park else target + rng.uniform(1.5, 4) * u
            ob = _crossing(_obstacle(f"mover{j}", kind, size, target - lead * u, euler), end, v,
                           t_cross, lead)  # fmt: skip
            if pose.band(ob, eps) < 2 * _BAND_SLACK:
                continue
            late = (position_at(ob, t) for t in (duration - SETTLE, duration))
            if park or all(goal_free(ob, at) for at in late):
                obstacles.append(ob)
                break
    path = {"points": points.tolist(), "speed": speed}
    return _scene(duration, "base8", None, q0, "planar", _BASE_PARAMS, path, obstacles)


def _arm_scene(rng: np.random.Generator, parking: bool) -> dict[str, Any]:
    yaw = rounded(rng.uniform(-math.pi, math.pi))
    duration = rng.uniform(6.0, 7.5)
    seed_q = np.array([0.0, 0.0, yaw, *_ARM_RAISED])
    for _ in range(_MAX_TRIES):
        local = rng.uniform((0.35, -0.12, 0.25), (0.5, 0.12, 0.45))
        ee0 = np.array([rounded(x) for x in _rot_z(yaw, local)])
        q0, ok = arm_ik(seed_q, ee0, iterations=300)
        if ok:
            break
    else:  # pragma: no cover - the region above is reachable
        raise SpringskinError("no reachable end-effector start found")
    q0 = np.array([rounded(x) for x in q0])
    path: dict[str, Any]
    if rng.random() < 0.5:
        goal = ee0
        path = {"points": [ee0.tolist()]}
    else:
        d = rng.normal(size=3)
        d[2] *= 0.5
        d /= np.linalg.norm(d)
        goal = ee0 + rng.uniform(0.1, 0.25) * d
        goal[2] = float(np.clip(goal[2], 0.2, 0.5))
        goal = np.array([rounded(x) for x in goal])
        path = {
            "points": [ee0.tolist(), goal.tolist()],
            "durations": [rounded(rng.uniform(2.0, 3.5))],
            "start_time": rounded(rng.uniform(0.0, 0.5)),
        }
    skin = youbot_skin("arm")
    pose = _pose(q0, skin)
    eps = _ARM_PARAMS["eps"]
    r_goal = _ARM_SPRING["rest_length"]
    v_flee = flee_speed(skin, _ARM_PARAMS["gamma_o"])
    arm_points = pose.hull[np.isin(pose.hull_links, ("arm_link_2", "arm_link_3", "arm_link_4"))]

    def goal_free(ob: dict[str, Any], at: np.ndarray | None = None) -> bool:
        return float(obstacle_distances(goal[None], ob, at)[0]) >= r_goal + _BAND_SLACK

    def free(ob: dict[str, Any], at: np.ndarray | None = None) -> bool:
        above = float(np.asarray(ob["pos"] if at is None else at)[2]) > _bounding(ob)
        return above and pose.band(ob, eps, at) >= _BAND_SLACK

    obstacles: list[dict[str, Any]] = []
    for j in range(int(rng.integers(1, 3))):
        kind, size, _h = _shape(rng, 0.4)
        euler = rng.uniform(-180.0, 180.0, 3)
        if rng.random() >= 0.5:  # standing, near the arm but out of every threshold band
            for _ in range(4 * _MAX_TRIES):
                local = rng.uniform((-0.2, -0.7, 0.2), (1.0, 0.7, 1.0))
                ob = _obstacle(f"obstacle{j}", kind, size, _rot_z(yaw, local), euler)
                if free(ob) and goal_free(ob) and pose.clearance(ob) < _ARM_NEAR:
                    obstacles.append(ob)
                    break
            continue
        v = rng.uniform(0.5, SPEED_OVER_FLEE) * v_flee
        park = parking and not any("motion" in o for o in obstacles)
        for _ in range(4 * _MAX_TRIES):
            target = arm_points[int(rng.integers(len(arm_points)))] + rng.uniform(-0.04, 0.04, 3)
            u = _unit(rng, 0.3)
            t_cross = rng.uniform(1.0, duration - QUIET_END - 0.5)
            lead = max(v * t_cross, rng.uniform(0.5, 0.8))
            end = goal.copy() if park else target + rng.uniform(0.8, 1.5) * u
            ob = _crossing(_obstacle(f"mover{j}", kind, size, target - lead * u, euler), end, v,
                           t_cross, lead)  # fmt: skip
            if float(end[2]) <= _bounding(ob) or pose.clearance(ob) < _MOVER_START:
                continue
            late = [position_at(ob, t) for t in (duration - SETTLE, duration)]
            if park or all(free(ob, at) and goal_free(ob, at) for at in late):
                obstacles.append(ob)
                break
    per_link = {link: dict(_ARM_SPRING) for link in _ARM_SPRUNG}
    return _scene(duration, "full17", per_link, q0, "position", _ARM_PARAMS, path, obstacles)


def _scene(
    duration: float,
    skin: str,
    per_link: dict[str, Any] | None,
    q0: np.ndarray,
    task: str,
    params: dict[str, Any],
    path: dict[str, Any],
    obstacles: list[dict[str, Any]],
) -> dict[str, Any]:
    """A scene's data: the youBot on ``skin`` with nsb-linear, its path and the obstacles."""
    robot: dict[str, Any] = {"name": "youbot", "skin": skin, "skin_params": dict(_BASE_SKIN)}
    if per_link is not None:
        robot["skin_per_link"] = per_link
    robot |= {
        "initial_q": [float(x) for x in q0],
        "controller": "nsb-linear",
        "task": task,
        "params": dict(params),
        "path": path,
    }
    return {"duration": rounded(duration), "robot": [robot], "obstacle": obstacles}


def _crossing(
    ob: dict[str, Any], end: np.ndarray, v: float, t_cross: float, lead: float
) -> dict[str, Any]:
    """``ob``, placed ``lead`` before the point it crosses, moving on to ``end`` at ``v``.

    It starts so as to reach that point at ``t_cross`` (at once when the lead is longer).
    """
    return _with_motion(ob, end, v, max(0.0, t_cross - lead / v))


def _bounding(ob: dict[str, Any]) -> float:
    """Radius of a sphere about an obstacle's centre that holds it [m]."""
    s = ob["size"]
    if ob["type"] == "sphere":
        return s[0]
    if ob["type"] == "box":
        return math.sqrt(sum(x * x for x in s))
    if ob["type"] == "cylinder":
        return math.hypot(s[0], s[1])
    return s[0] + s[1]


def generate_scene_data(seed: int, *, dynamic: bool = False) -> dict[str, Any]:
    """The scene of a scene seed as a scenario dict (see the module docstring).

    Args:
        seed: the scene seed (>= 0).
        dynamic: simulate the dynamics (physics at 2 ms) instead of the kinematic mode.

    Returns:
        A dict that :func:`springskin.sim.scenario.parse_scenario` accepts.

    Raises:
        SpringskinError: a negative seed.
    """
    if seed < 0:
        raise SpringskinError(f"a scene seed must be >= 0, got {seed}")
    rng = np.random.default_rng(seed)
    kind = SCENE_KINDS[int(rng.integers(0, 2))]
    noisy = bool(rng.random() < 0.5)
    parking = bool(rng.random() < PARK_PROBABILITY)
    make = _base_scene if kind == "base" else _arm_scene
    body = make(rng, parking)
    while not body["obstacle"]:  # every scene has an obstacle
        body = make(rng, parking)
    n_moving = sum(1 for o in body["obstacle"] if "motion" in o)
    sensors = f"noisy sensors ({NOISE_STD} m, {DROPOUT:.0%} dropout)" if noisy else "exact sensors"
    figures = ["paths", "energy", "lambda", "error", "joints", "snapshots"]
    figures.insert(0, "paths3d") if kind == "arm" else figures.insert(2, "base_velocity")
    return {
        "name": f"sweep-{seed}",
        "story": f"Random {kind} scene: {len(body['obstacle'])} obstacle(s), {n_moving} moving; "
        + sensors,
        "t_s": T_S,
        "duration": body["duration"],
        "physics_dt": 0.002 if dynamic else T_S,
        "seed": seed,
        "mode": "dynamic" if dynamic else "kinematic",
        "sensor_model": {
            "fov_deg": 360.0,
            "noise_std": NOISE_STD if noisy else 0.0,
            "dropout": DROPOUT if noisy else 0.0,
            "self_sensing": False,
        },
        "figures": figures,
        "robot": body["robot"],
        "obstacle": body["obstacle"],
    }


def generate_scene(seed: int, *, dynamic: bool = False) -> Scenario:
    """The validated scenario of a scene seed (see :func:`generate_scene_data`)."""
    return parse_scenario(generate_scene_data(seed, dynamic=dynamic), f"sweep scene {seed}")
