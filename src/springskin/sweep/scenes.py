r"""Random scenes for the sweep, and the rule that calls a scene infeasible.

One integer decides a scene: :func:`generate_scene` draws everything from
``numpy.random.default_rng(seed)``, so ``springskin sweep --replay SEED`` rebuilds exactly the
scene that scene seed stands for. Scene ``i`` of a sweep with seed ``S`` has the scene seed
:func:`scene_seed` ``(S, i) = S * 100000 + i``.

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
:func:`robot_hull`) at its initial configuration: standing obstacles start outside every
sensor's threshold band :math:`f_k + \epsilon` (the robot starts free), stand a passage for
the robot apart from one another (base scenes), and leave the goal free; moving ones head for
a point of the path (base) or of the arm (arm) at a random time, at a speed drawn uniformly in
[0.1, :data:`SPEED_OVER_FLEE`] (base) or [0.5, :data:`SPEED_OVER_FLEE`] (arm) times the flee
speed defined below, and end their motion away from the goal, except that with probability
:data:`PARK_PROBABILITY` the first one parks on the goal.

Infeasibility rule
------------------
Some scenes cannot be solved by any reactive controller; :func:`feasibility` finds them from
the scene's parameters alone, before running it. A scene is **infeasible** if

(i) *the goal is taken*: at the end time some obstacle's surface is closer to the path's last
    point than :math:`r_{goal}`, the largest rest length of the enabled sensors on the link
    that carries the controlled point (the base's springs for a planar task, the gripper's for
    an end-effector task; a sensor switched off near the goal does not count): the springs
    would hold the robot off its goal; or
(ii) *an obstacle outruns the robot*: some moving obstacle is faster than the flee speed

    .. math:: v_{flee} = \min\left(\min_k \gamma_o \frac{r_k - \delta_k}{2},\
        \dot q_{base,max}\right)

    The spring task :math:`\dot\sigma = -\gamma_o \sigma` moves a lone compressed sensor away
    from an obstacle at :math:`\dot d_k = \gamma_o (r_k - d_k) / 2`. The robot's surface
    between two sensors of a link is up to :math:`\delta_k` (half the distance from sensor k
    to its nearest neighbour on the same link; 0 for a sensor alone on its link) from the
    nearer one, so a contact can happen while sensor k still reads :math:`\delta_k`; the
    sensor holds that distance against an obstacle approaching at v only if
    :math:`v \le \gamma_o (r_k - \delta_k) / 2`. The base's velocity limit caps it (the base
    can carry every sensor away at that speed).

Infeasible scenes are still run; the sweep reports them in their own category and never counts
them as controller failures.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from springskin.errors import SpringskinError
from springskin.robot.ik import reach_with_arm
from springskin.robot.kinematics import MujocoKinematics
from springskin.robot.model import DEFAULT_QDOT_MAX, robot_info
from springskin.robot.skin import PRESET_NAMES, Skin, load_skin, preset
from springskin.sensing.geometry import point_distances
from springskin.sim.scenario import Scenario, parse_scenario
from springskin.sim.trajectory import PolylineTrajectory
from springskin.sim.world import GEOM_TYPES

__all__ = [
    "DROPOUT",
    "NOISE_STD",
    "PARK_PROBABILITY",
    "QUIET_END",
    "SETTLE",
    "SCENE_KINDS",
    "SCENE_STRIDE",
    "SPEED_OVER_FLEE",
    "T_S",
    "Feasibility",
    "RobotHull",
    "feasibility",
    "coverage_gaps",
    "flee_speed",
    "generate_scene",
    "generate_scene_data",
    "robot_hull",
    "scene_info",
    "scene_seed",
    "scene_toml",
]

#: Control period of every sweep scene [s].
T_S = 0.01
#: Scene seeds of one sweep are ``seed * SCENE_STRIDE + index``.
SCENE_STRIDE = 100_000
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

# The stowed arm of case 1 and the raised arm of case 4 (joints after the base's x, y, yaw).
_ARM_STOWED = (0.0, 1.4, 1.0, 0.5, 0.0)
_ARM_RAISED = (0.0, 1.3, -1.2, 0.6, 0.0)
_BASE_SENSOR_Z = 0.084  # height of the youBot's base centre and base sensors [m]
_BASE_PARAMS = {"gamma_o": 1.0, "gamma_g": 2.0, "K": 100.0, "eps": 0.08}
_ARM_PARAMS = {"gamma_o": 2.0, "gamma_g": 2.0, "K": 100.0, "eps": 0.05}
_BASE_SKIN = {"rest_length": 0.9, "threshold": 0.4, "range": 1.0}
_ARM_SPRING = {"rest_length": 0.25, "threshold": 0.15}
_ARM_SPRUNG = ("arm_link_2", "arm_link_3", "gripper")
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


def scene_seed(sweep_seed: int, index: int) -> int:
    """The seed of scene ``index`` of a sweep with seed ``sweep_seed``.

    Raises:
        SpringskinError: a negative seed, or an index outside [0, :data:`SCENE_STRIDE`).
    """
    if sweep_seed < 0:
        raise SpringskinError(f"the sweep seed must be >= 0, got {sweep_seed}")
    if not 0 <= index < SCENE_STRIDE:
        raise SpringskinError(f"a sweep holds at most {SCENE_STRIDE} scenes, got index {index}")
    return sweep_seed * SCENE_STRIDE + index


# -- the robot's geometry ----------------------------------------------------------------------
@dataclass(frozen=True)
class RobotHull:
    """Spheres that cover a robot's collision geometry, fixed to its links.

    It has the fields of a skin, so :meth:`MujocoKinematics.sensor_points` places the centres.

    Attributes:
        links: the link of each sphere.
        positions: (P, 3) centres in the link frames [m].
        normals: (P, 3) unused (unit z).
        radii: (P,) radii [m].
    """

    links: tuple[str, ...]
    positions: np.ndarray
    normals: np.ndarray
    radii: np.ndarray


def _geom_points(kind: int, size: np.ndarray) -> tuple[np.ndarray, float]:
    """Centres (in the geom frame) and radius of spheres covering one primitive."""
    if kind == mujoco.mjtGeom.mjGEOM_SPHERE:
        return np.zeros((1, 3)), float(size[0])
    if kind in (mujoco.mjtGeom.mjGEOM_CAPSULE, mujoco.mjtGeom.mjGEOM_CYLINDER):
        r, h = float(size[0]), float(size[1])
        n = max(1, math.ceil(2 * h / r))
        z = np.linspace(-h + h / n, h - h / n, n)
        pts = np.zeros((n, 3))
        pts[:, 2] = z
        extra = r + h / n if kind == mujoco.mjtGeom.mjGEOM_CAPSULE else math.hypot(r, h / n)
        return pts, extra
    if kind == mujoco.mjtGeom.mjGEOM_BOX:
        counts = np.clip(np.round(size[:3] / 0.05), 1, 6).astype(int)
        half = size[:3] / counts
        axes = [
            np.linspace(-s + c, s - c, k) for s, c, k in zip(size[:3], half, counts, strict=True)
        ]
        grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
        return grid, float(np.linalg.norm(half))
    # other primitives: their bounding sphere
    return np.zeros((1, 3)), float(np.linalg.norm(size[:3]))


@functools.cache
def robot_hull(robot: str = "youbot") -> RobotHull:
    """The covering spheres of a shipped robot's colliding geoms (its base too)."""
    m = MujocoKinematics(robot).model
    links, pos, radii = [], [], []
    for g in range(m.ngeom):
        body = int(m.geom_bodyid[g])
        if body == 0 or (m.geom_contype[g] == 0 and m.geom_conaffinity[g] == 0):
            continue
        pts, r = _geom_points(int(m.geom_type[g]), m.geom_size[g])
        mat = np.zeros(9)
        mujoco.mju_quat2Mat(mat, m.geom_quat[g])
        pts = pts @ mat.reshape(3, 3).T + m.geom_pos[g]
        links += [m.body(body).name] * len(pts)
        pos.append(pts)
        radii += [r] * len(pts)
    positions = np.vstack(pos)
    normals = np.tile([0.0, 0.0, 1.0], (len(positions), 1))
    return RobotHull(tuple(links), positions, normals, np.array(radii))


@functools.cache
def _kinematics() -> MujocoKinematics:
    return MujocoKinematics("youbot")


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
        return float((_distances(self.hull, ob, pos) - self.radii).min())

    def band(self, ob: dict[str, Any], eps: float, pos: np.ndarray | None = None) -> float:
        """Smallest d_k - (f_k + eps) over the sensors for an obstacle (> 0: outside) [m]."""
        return float((_distances(self.sensors, ob, pos) - self.threshold - eps).min())


def _pose(q: np.ndarray, skin: Skin) -> _Pose:
    kin, hull = _kinematics(), robot_hull()
    pts = kin.sensor_points(q, hull).pos.copy()
    sp = kin.sensor_points(q, skin).pos.copy()
    return _Pose(q, pts, hull.radii, np.array(hull.links), sp, np.array(skin.links), skin.threshold)


@functools.cache
def _skin(kind: str) -> Skin:
    links = robot_info("youbot").link_names
    if kind == "base":
        return preset("base8", links).with_params(**_BASE_SKIN)
    per_link = {link: dict(_ARM_SPRING) for link in _ARM_SPRUNG}
    return preset("full17", links).with_params(per_link=per_link, **_BASE_SKIN)


def _arm_ik(q_seed: np.ndarray, target: np.ndarray) -> tuple[np.ndarray, bool]:
    """Move the arm joints only so that the end effector reaches ``target``; and if it did."""
    return reach_with_arm(_kinematics(), q_seed, target, iterations=300)


# -- obstacles ---------------------------------------------------------------------------------
def _r(x: float) -> float:
    """Round a drawn number so that scene files stay readable (0.1 mm is below every tol)."""
    return round(float(x), 4)


def _rotation(euler_deg: Any) -> np.ndarray:
    q = np.zeros(4)
    mujoco.mju_euler2Quat(q, np.deg2rad(np.asarray(euler_deg, float)), "xyz")
    mat = np.zeros(9)
    mujoco.mju_quat2Mat(mat, q)
    return mat.reshape(3, 3)


def _size3(kind: str, size: list[float]) -> list[float]:
    if kind == "plane":
        return [size[0], size[1], 0.05]
    return list(size) + [0.0] * (3 - len(size))


def _distances(points: np.ndarray, ob: dict[str, Any], pos: np.ndarray | None = None) -> np.ndarray:
    """Signed distances from points to an obstacle (at ``pos`` if given) [m]."""
    res = point_distances(
        points,
        np.array([int(GEOM_TYPES[ob["type"]])]),
        np.array([_size3(ob["type"], ob["size"])], float),
        np.asarray(ob["pos"] if pos is None else pos, float)[None, :],
        _rotation(ob.get("euler", (0.0, 0.0, 0.0)))[None],
    )
    return res.distance[:, 0]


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
    name: str, kind: str, size: list[float], pos: np.ndarray, euler: Any
) -> dict[str, Any]:
    return {
        "name": name,
        "type": kind,
        "size": [_r(s) for s in size],
        "pos": [_r(p) for p in pos],
        "euler": [_r(e) for e in euler],
        "rgba": list(_COLOURS[kind]),
    }


def _with_motion(
    ob: dict[str, Any], end: np.ndarray, speed: float, start_time: float
) -> dict[str, Any]:
    ob["motion"] = {
        "waypoints": [[_r(p) for p in end]],
        "speed": _r(speed),
        "start_time": _r(start_time),
    }
    return ob


def _position_at(ob: dict[str, Any], t: float) -> np.ndarray:
    """Where an obstacle dict is at time t (its rounded numbers, as the simulation has them)."""
    p = np.asarray(ob["pos"], float)
    m = ob.get("motion")
    if m is None:
        return p
    traj = PolylineTrajectory(
        np.vstack([p, np.asarray(m["waypoints"], float)]),
        speed=m["speed"],
        start_time=m["start_time"],
    )
    return traj(t)[0]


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
    points = np.array([[_r(x) for x in p] for p in pts])
    speed = _r(speed)
    goal = np.array([points[-1, 0], points[-1, 1], _BASE_SENSOR_Z])
    q0 = np.array([0.0, 0.0, _r(yaw), *_ARM_STOWED])
    skin = _skin("base")
    pose = _pose(q0, skin)
    eps = _BASE_PARAMS["eps"]
    r_goal = float(skin.rest_length.max())
    v_flee = flee_speed(skin, _BASE_PARAMS["gamma_o"])

    def goal_free(ob: dict[str, Any], at: np.ndarray | None = None) -> bool:
        return float(_distances(goal[None], ob, at)[0]) >= r_goal + _BAND_SLACK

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
            start = target - lead * u
            end = np.array([goal[0], goal[1], half_h]) if park else target + rng.uniform(1.5, 4) * u
            ob = _with_motion(
                _obstacle(f"mover{j}", kind, size, start, euler),
                end,
                v,
                max(0.0, t_cross - lead / v),
            )
            if pose.band(ob, eps) < 2 * _BAND_SLACK:
                continue
            late = (_position_at(ob, t) for t in (duration - SETTLE, duration))
            if park or all(goal_free(ob, at) for at in late):
                obstacles.append(ob)
                break
    robot = {
        "name": "youbot",
        "skin": "base8",
        "skin_params": dict(_BASE_SKIN),
        "initial_q": [float(x) for x in q0],
        "controller": "nsb-linear",
        "task": "planar",
        "params": dict(_BASE_PARAMS),
        "path": {"points": points.tolist(), "speed": speed},
    }
    return {"duration": _r(duration), "robot": [robot], "obstacle": obstacles}


def _arm_scene(rng: np.random.Generator, parking: bool) -> dict[str, Any]:
    yaw = _r(rng.uniform(-math.pi, math.pi))
    duration = rng.uniform(6.0, 7.5)
    seed_q = np.array([0.0, 0.0, yaw, *_ARM_RAISED])
    for _ in range(_MAX_TRIES):
        local = rng.uniform((0.35, -0.12, 0.25), (0.5, 0.12, 0.45))
        ee0 = np.array([_r(x) for x in _rot_z(yaw, local)])
        q0, ok = _arm_ik(seed_q, ee0)
        if ok:
            break
    else:  # pragma: no cover - the region above is reachable
        raise SpringskinError("no reachable end-effector start found")
    q0 = np.array([_r(x) for x in q0])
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
        goal = np.array([_r(x) for x in goal])
        path = {
            "points": [ee0.tolist(), goal.tolist()],
            "durations": [_r(rng.uniform(2.0, 3.5))],
            "start_time": _r(rng.uniform(0.0, 0.5)),
        }
    skin = _skin("arm")
    pose = _pose(q0, skin)
    eps = _ARM_PARAMS["eps"]
    r_goal = _ARM_SPRING["rest_length"]
    v_flee = flee_speed(skin, _ARM_PARAMS["gamma_o"])
    arm_points = pose.hull[np.isin(pose.hull_links, ("arm_link_2", "arm_link_3", "arm_link_4"))]

    def goal_free(ob: dict[str, Any], at: np.ndarray | None = None) -> bool:
        return float(_distances(goal[None], ob, at)[0]) >= r_goal + _BAND_SLACK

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
            start = target - lead * u
            end = goal.copy() if park else target + rng.uniform(0.8, 1.5) * u
            ob = _with_motion(
                _obstacle(f"mover{j}", kind, size, start, euler),
                end,
                v,
                max(0.0, t_cross - lead / v),
            )
            if float(end[2]) <= _bounding(ob) or pose.clearance(ob) < _MOVER_START:
                continue
            late = [_position_at(ob, t) for t in (duration - SETTLE, duration)]
            if park or all(free(ob, at) and goal_free(ob, at) for at in late):
                obstacles.append(ob)
                break
    robot = {
        "name": "youbot",
        "skin": "full17",
        "skin_params": dict(_BASE_SKIN),
        "skin_per_link": {link: dict(_ARM_SPRING) for link in _ARM_SPRUNG},
        "initial_q": [float(x) for x in q0],
        "controller": "nsb-linear",
        "task": "position",
        "params": dict(_ARM_PARAMS),
        "path": path,
    }
    return {"duration": _r(duration), "robot": [robot], "obstacle": obstacles}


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


# -- feasibility -------------------------------------------------------------------------------
def _base_speed_limit(qdot_max: np.ndarray | None = None) -> float:
    q = np.asarray(DEFAULT_QDOT_MAX["youbot"] if qdot_max is None else qdot_max, float)
    return float(min(q[0], q[1]))


def coverage_gaps(skin: Skin) -> np.ndarray:
    r"""The coverage gaps :math:`\delta_k` of rule (ii) [m].

    Returns:
        (N,) per sensor, half the distance to its nearest enabled neighbour on the same link
        (0 for a sensor alone on its link).
    """
    pos = np.asarray(skin.positions, float)
    links = np.array(skin.links)
    on = np.asarray(skin.enabled, bool)
    gaps = np.zeros(len(pos))
    for k in range(len(pos)):
        same = (links == links[k]) & on
        same[k] = False
        if same.any():
            gaps[k] = 0.5 * float(np.linalg.norm(pos[same] - pos[k], axis=1).min())
    return gaps


def flee_speed(skin: Skin, gamma_o: float, qdot_max: np.ndarray | None = None) -> float:
    r"""The flee speed :math:`v_{flee}` of rule (ii) (module docstring) [m/s].

    Args:
        skin: the robot's skin (with its scenario's spring parameters).
        gamma_o: the avoidance gain [1/s].
        qdot_max: joint velocity limits (the youBot's when None); the first two are the
            base's x and y.
    """
    on = np.asarray(skin.enabled, bool)
    if not on.any():
        return 0.0
    rest = np.asarray(skin.rest_length, float)
    per = gamma_o * np.maximum(rest - coverage_gaps(skin), 0.0) / 2.0
    return float(min(per[on].min(), _base_speed_limit(qdot_max)))


@dataclass(frozen=True)
class Feasibility:
    """Whether a scene can be solved at all, by the rule of the module docstring.

    Attributes:
        feasible: no rule applies.
        flee_speed_mps: :math:`v_{flee}` [m/s] (the smallest over the robots).
        max_obstacle_speed_mps: the fastest moving obstacle [m/s] (0 when none moves).
        goal_clearance_m: the smallest distance from a goal to an obstacle's surface at the
            end time [m] (inf without obstacles).
        goal_margin_m: :math:`r_{goal}` [m] of that goal's robot.
        reasons: one line per rule that applies (empty when feasible).
    """

    feasible: bool
    flee_speed_mps: float
    max_obstacle_speed_mps: float
    goal_clearance_m: float
    goal_margin_m: float
    reasons: tuple[str, ...] = field(default_factory=tuple)

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready fields (an infinite clearance becomes None)."""
        clear = self.goal_clearance_m
        return {
            "feasible": self.feasible,
            "infeasible_reasons": list(self.reasons),
            "flee_speed_mps": round(self.flee_speed_mps, 6),
            "max_obstacle_speed_mps": round(self.max_obstacle_speed_mps, 6),
            "goal_clearance_m": round(clear, 6) if math.isfinite(clear) else None,
            "goal_margin_m": round(self.goal_margin_m, 6),
        }


def _robot_skin(scn: Scenario, i: int) -> Skin:
    r = scn.robot[i]
    links = robot_info(r.model).link_names
    if r.skin in PRESET_NAMES:
        skin = preset(r.skin, links)
    else:
        p = Path(r.skin)
        skin = load_skin(p if p.is_absolute() else scn.base_dir / p, links)
    if r.skin_params or r.skin_per_link:
        skin = skin.with_params(per_link=r.skin_per_link, **r.skin_params)
    return skin


def _goal_distance(scn: Scenario, goal: np.ndarray) -> float:
    """Smallest distance from ``goal`` to an obstacle's surface at the end time [m]."""
    dist = math.inf
    for o in scn.obstacle:
        if o.kind == "target":
            continue
        ob = {"type": o.type, "size": list(o.size), "pos": list(o.pos), "euler": o.euler}
        p = np.asarray(o.pos, float)
        if o.motion is not None:
            m = o.motion
            traj = PolylineTrajectory(
                np.vstack([p, np.asarray(m.waypoints, float)]),
                speed=m.speed,
                start_time=m.start_time,
                loop=m.loop,
            )
            p = traj(scn.duration)[0]
        dist = min(dist, float(_distances(goal[None], ob, p)[0]))
    for t in scn.table:
        # the top as a box down to the floor: conservative for a goal under the table
        ob = {
            "type": "box",
            "size": [t.top[0] / 2, t.top[1] / 2, t.height / 2],
            "pos": [t.pos[0], t.pos[1], t.height / 2],
            "euler": (0.0, 0.0, t.yaw_deg),
        }
        dist = min(dist, float(_distances(goal[None], ob)[0]))
    return dist


def feasibility(scn: Scenario) -> Feasibility:
    """Apply the infeasibility rule (module docstring) to a scenario, before running it.

    Tables count as standing obstacles for rule (i). With several robots, every robot is
    checked and any rule that applies to one of them makes the scene infeasible.
    """
    reasons: list[str] = []
    speeds = [float(o.motion.speed) for o in scn.obstacle if o.motion and o.kind != "target"]
    fastest = max(speeds, default=0.0)
    v_flee, worst = math.inf, (math.inf, math.inf, 0.0)
    for i, r in enumerate(scn.robot):
        skin = _robot_skin(scn, i)
        qmax = None if r.limits.qdot_max is None else np.asarray(r.limits.qdot_max, float)
        v_flee = min(v_flee, flee_speed(skin, float(r.params.get("gamma_o", 1.0)), qmax))
        goal = np.asarray(r.path.points[-1], float)
        if goal.shape[0] == 2:
            goal = np.array([goal[0], goal[1], _BASE_SENSOR_Z])
        frame_link = "base_link" if r.task == "planar" else "gripper"
        on = np.asarray(skin.enabled, bool) & (np.array(skin.links) == frame_link)
        for sw in r.sensor_switch:  # sensors switched off at the goal do not hold it off
            if sw.sensor in skin.names and np.linalg.norm(goal - np.asarray(sw.of)) < sw.off_within:
                on[skin.names.index(sw.sensor)] = False
        r_goal = float(np.asarray(skin.rest_length)[on].max()) if on.any() else 0.0
        d_goal = _goal_distance(scn, goal)
        if d_goal < r_goal:
            reasons.append(
                f"(i) goal taken: an obstacle is {d_goal:.3f} m from robot {r.name!r}'s goal at "
                f"the end time, closer than r_goal = {r_goal:.3f} m"
            )
        if d_goal - r_goal < worst[0]:
            worst = (d_goal - r_goal, d_goal, r_goal)
    if fastest > v_flee:
        reasons.append(
            f"(ii) outrun: an obstacle moves at {fastest:.3f} m/s, faster than the flee speed "
            f"{v_flee:.3f} m/s"
        )
    return Feasibility(
        feasible=not reasons,
        flee_speed_mps=float(v_flee),
        max_obstacle_speed_mps=fastest,
        goal_clearance_m=float(worst[1]),
        goal_margin_m=float(worst[2]),
        reasons=tuple(reasons),
    )


def scene_info(seed: int, scn: Scenario | None = None) -> dict[str, Any]:
    """What the sweep records about a scene: seed, kind, noise, obstacles, feasibility."""
    scn = generate_scene(seed) if scn is None else scn
    kind = "base" if scn.robot[0].task == "planar" else "arm"
    sm = scn.sensor_model
    return {
        "seed": seed,
        "kind": kind,
        "noisy": bool(sm.noise_std > 0 or sm.dropout > 0),
        "noise_std_m": sm.noise_std,
        "dropout": sm.dropout,
        "duration_s": scn.duration,
        "steps": scn.steps,
        "obstacles": len(scn.obstacle),
        "moving_obstacles": sum(1 for o in scn.obstacle if o.motion is not None),
        **feasibility(scn).as_dict(),
    }


# -- TOML --------------------------------------------------------------------------------------
def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, int):
        return str(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, list | tuple):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{k} = {_toml_value(x)}" for k, x in v.items()) + " }"
    raise TypeError(f"cannot write a {type(v).__name__} to TOML")


def _inline(v: Any) -> bool:
    """Scalars, lists of scalars or lists, and small flat dicts are written inline."""
    if isinstance(v, dict):
        return bool(v) and len(v) <= 4 and not any(isinstance(x, dict | list) for x in v.values())
    if isinstance(v, list):
        return not any(isinstance(x, dict) for x in v)
    return True


def _toml_table(data: dict[str, Any], prefix: str, out: list[str]) -> None:
    for k, v in data.items():
        if _inline(v):
            out.append(f"{k} = {_toml_value(v)}")
    for k, v in data.items():
        if _inline(v):
            continue
        name = f"{prefix}{k}"
        if isinstance(v, dict):
            out.append(f"\n[{name}]")
            _toml_table(v, f"{name}.", out)
        else:
            for item in v:
                out.append(f"\n[[{name}]]")
                _toml_table(item, f"{name}.", out)


def scene_toml(data: dict[str, Any]) -> str:
    """A scenario dict (as :func:`generate_scene_data` makes it) as a TOML scenario file."""
    out = [f"# springskin sweep scene {data.get('seed', '?')}: {data.get('story', '')}"]
    _toml_table(data, "", out)
    return "\n".join(out) + "\n"
