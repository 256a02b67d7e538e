r"""SkinBench's scene families and the feasibility rule.

A family draws a scene (:class:`Draw`) from a :class:`numpy.random.Generator`;
:func:`springskin.bench.skinbench.skinbench_scene` seeds the generator from the family's name,
the scene's index and :data:`VERSION`, so a scene is the same on every machine.

Base-only families (the youBot's ``base8`` skin of case 1: rest length 0.9 m, threshold
0.4 m, range 1 m; the arm stowed; a planar task at 0.25 m/s along +x, or holding the origin):

- ``symmetric-pillar``: a pillar (radius 0.1-0.25 m) on the path's axis, head-on.
- ``clutter``: 3-4 pillars (radius 0.1-0.2 m) on and beside the path, centres 1.1 m apart
  or more.
- ``narrow-passage``: a wall across the path with a 1.4-1.8 m gap near the axis.
- ``head-on-mover``: a ball (radius 0.15 m) rolling at the holding base at 0.4-0.9 m/s, up
  to 0.3 m off its centre line.
- ``person-crossing``: a person (cylinder, radius 0.25 m) walking across the path at
  0.4-1.0 m/s from 2.5 m beside it, reaching it from 2 s before to 4 s after the robot's
  planned point passes its line (version 0.1 timed every person to meet the planned point
  exactly; under the rule below those scenes are feasible too: stopping or backing off
  when the person comes into range avoids it).
- ``pinch``: two balls rolling at the holding base from both sides at 0.3-0.6 m/s.
- ``person-approach``: a person (cylinder, radius 0.25 m, 1.7 m tall) walking at the holding
  base at 1.6 m/s (ISO/TS 15066's default approach speed of the human body) or 2.0 m/s
  (ISO 13855's walking speed), from 4 m away, from up to 60° either side of the base's
  front, on a line that passes up to 0.45 m from the base's centre (a still base is hit),
  and on for 6 m. Its skin sees farther: range :data:`PERSON_RANGE` (2.5 m), at least the
  protective separation distance :math:`S_p` of ISO/TS 15066 for the base with ideal
  sensors (1.03 m) and with the VL53L5CX in 8x8 mode at its timing (2.32 m,
  :mod:`springskin.safety`); with case 1's 1 m no sensing robot could escape a person at
  2.0 m/s, and with the 8x8 zones' timing none one at 1.6 m/s (the rule below says so).

Whole-body families (the ``full17`` skin with the sweep's arm springs: rest length 0.25 m and
threshold 0.15 m on arm links 2 and 3 and on the gripper, the base's as above; a 3-D position
task of the end effector, base and arm free, 8 DOF; :math:`\gamma_o` = 2, :math:`\gamma_g` = 2,
:math:`\epsilon` = 0.05 m, K = 100 1/m; the arm raised as in case 4, the end effector
0.38-0.48 m in front of the base centre, 0.3-0.4 m high):

- ``lowered-object``: a box or a sphere (0.05-0.09 m) lowered from 0.6 m above a point of the
  arm (forearm, wrist or gripper) at 0.12-0.25 m/s to 0.1 m below that point, then lifted
  back, while the end effector holds its point (half the scenes) or follows a 0.1-0.2 m
  segment across.
- ``bar-across-reach``: the end effector reaches 0.3-0.4 m sideways at 0.05 m/s, and a bar
  (capsule, radius 0.02-0.03 m) lies across the middle of that path at its height, pointing
  away from the base; the goal is 0.15 m or more from the bar.

Feasibility rule
----------------
A scene is **feasible** when a sufficient test finds a collision-free motion of the robot on
the known geometry (:func:`feasibility`; checked on the covering spheres of the robot's
collision geometry, :func:`springskin.sweep.scenes.robot_hull`, at every
:data:`CHECK_DT` with a margin :data:`MARGIN`):

- *scenes with moving obstacles*: the robot moves as planned (a base task: its base centre
  on the planned path, the arm stowed; a whole-body task: still in its initial
  configuration) until a moving obstacle comes within the skin's sensed range of a sensor
  (the skin's range cut to the sensor model's own, :func:`springskin.safety.sensed_range`),
  and on for the reaction time :math:`T_r` of the sensor model
  (:func:`springskin.safety.reaction_time`: the bound on the held reading's age plus a
  control period; :func:`reaction_steps`); from then on it either keeps that motion, stops,
  or translates its base (joints locked) in one of 16 horizontal directions towards
  :data:`ESCAPE_SPEED` (the base's velocity limit), changing its velocity at the base's
  acceleration (its limit over the stop measured by :func:`springskin.safety.measure_stop`,
  about 1.3 m/s², :func:`_base_acceleration`). The scene is feasible when one of these 18
  motions keeps the margin from every obstacle (moving and standing) for the whole scene.
  This asks only that a collision-free motion exists from what the skin can know, when it
  can know it (the robot need not reach its goal meanwhile; every moving obstacle leaves
  the goal before the end by construction). Feasibility is therefore per sensor model: a
  scene a robot with ideal sensors escapes may be too fast for the 8x8 zones' timing.
  (Version 0.2 let the robot act the instant a sensor could see, at full speed at once:
  there every person walking at the base at 2.0 m/s seen from 1 m was "feasible".) The
  skin's blind sectors are not modelled (between the base's sensors they close within
  about 0.25 m of the base).
- *scenes with standing obstacles only*: the goal is reachable with clearance.
  Base families, by construction: the pillar and the clutter leave gaps of 0.7 m or more
  (the base is 0.38 m wide), the passage's gap is 1.4 m or more, and the goal is free.
  ``bar-across-reach``, by a simple planner: the end effector's straight path, or a detour
  over the bar (lifted 0.12 m or 0.2 m above the path's height), solved point by point
  (every 1 cm) with damped least squares on the arm's joints, the base still, keeps the
  margin from the bar everywhere.

The rule is sufficient, not necessary: an infeasible scene may still be solvable.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from springskin.bench.scenes import box

__all__ = [
    "CHECK_DT",
    "ESCAPE_SPEED",
    "FAMILIES",
    "MARGIN",
    "PERSON_RANGE",
    "PERSON_SPEEDS",
    "SCENE_T_S",
    "VERSION",
    "WHOLE_BODY",
    "Draw",
    "feasibility",
    "obstacle_positions",
    "reaction_steps",
    "robot_dict",
]

#: The scene families' version: scenes with the same (family, index, VERSION) are the same.
VERSION = "0.3"
#: The feasibility test's time step [s].
CHECK_DT = 0.02
#: The scenes' control period [s].
SCENE_T_S = 0.005
#: The feasibility test's margin between the robot's covering spheres and an obstacle [m].
MARGIN = 0.02
#: The base's escape speed in the feasibility test: the youBot's base limit [m/s].
ESCAPE_SPEED = 0.8
#: The planned speed of the base families' paths [m/s].
BASE_PATH_SPEED = 0.25
#: The walking speeds of ``person-approach`` [m/s]: ISO/TS 15066's default approach speed of
#: a human body (1.6 m/s) and ISO 13855's walking speed (2.0 m/s).
PERSON_SPEEDS = (1.6, 2.0)
#: The base's sensors' range in ``person-approach`` [m]: at least the protective separation
#: distance S_p of ISO/TS 15066 for the youBot's base with ``ideal`` sensors (1.03 m) and with
#: the VL53L5CX in 8x8 mode at its timing (2.32 m; :mod:`springskin.safety`, docs/safety.md),
#: within the VL53L5CX's datasheet range (4 m in the dark).
PERSON_RANGE = 2.5

_ARM_STOWED = (0.0, 1.4, 1.0, 0.5, 0.0)
_ARM_RAISED = (0.0, 1.3, -1.2, 0.6, 0.0)
_ARM_PARAMS = {"gamma_o": 2.0, "gamma_g": 2.0, "K": 100.0, "eps": 0.05}
_BASE_SKIN = {"rest_length": 0.9, "threshold": 0.4, "range": 1.0}
_ARM_SPRING = {"rest_length": 0.25, "threshold": 0.15}
_ARM_SPRUNG = ("arm_link_2", "arm_link_3", "gripper")
_EE_SPEED = 0.05


@dataclass
class Draw:
    """One drawn scene.

    Attributes:
        obstacles: obstacle dicts of the scenario format.
        duration: the scene's length [s].
        whole_body: the whole-body robot (else the base-only one).
        goal_x: base families: the path's end on the x axis [m].
        hold: base families: the base holds the origin.
        q0: whole-body families: the initial configuration (8).
        ee_path: whole-body families: the end effector's path points (1 or 2, [m]).
        static_feasible: how a scene with standing obstacles only is feasible
            (``"construction"`` or ``"planner"``).
        skin_range: the base's sensors' range [m] (``person-approach``: long enough to see
            a walking person at the protective separation distance).
    """

    obstacles: list[dict[str, Any]]
    duration: float
    whole_body: bool = False
    goal_x: float = 0.0
    hold: bool = False
    q0: list[float] = field(default_factory=list)
    ee_path: list[list[float]] = field(default_factory=list)
    static_feasible: str = "construction"
    skin_range: float = 1.0


def _r(x: float) -> float:
    return round(float(x), 4)


@functools.cache
def _kinematics() -> Any:
    from springskin.robot.kinematics import MujocoKinematics

    return MujocoKinematics("youbot")


def _arm_ik(q_seed: np.ndarray, target: np.ndarray) -> tuple[np.ndarray, bool]:
    """Move the arm joints only so that the end effector reaches ``target``; and if it did."""
    from springskin.robot.ik import reach_with_arm

    return reach_with_arm(_kinematics(), np.asarray(q_seed, float), target)


def _distances(points: np.ndarray, ob: dict[str, Any]) -> np.ndarray:
    """Signed distances from points to an obstacle dict at its ``pos`` [m]."""
    import mujoco

    from springskin.sensing.geometry import point_distances
    from springskin.sim.world import GEOM_TYPES

    quat, mat = np.zeros(4), np.zeros(9)
    euler = np.deg2rad(np.asarray(ob.get("euler", (0.0, 0.0, 0.0)), float))
    mujoco.mju_euler2Quat(quat, euler, "xyz")
    mujoco.mju_quat2Mat(mat, quat)
    size = list(ob["size"]) + [0.0] * (3 - len(ob["size"]))
    res = point_distances(
        points,
        np.array([int(GEOM_TYPES[ob["type"]])]),
        np.array([size], float),
        np.asarray(ob["pos"], float)[None, :],
        mat.reshape(1, 3, 3),
    )
    return res.distance[:, 0]


# -- base families -----------------------------------------------------------------------------
def _pillar(rng: np.random.Generator) -> Draw:
    r = rng.uniform(0.1, 0.25)
    x = rng.uniform(1.4, 2.0)
    pillar = {"name": "pillar", "type": "cylinder", "size": [r, 0.5], "pos": [x, 0.0, 0.5]}
    return Draw([pillar], 30.0, goal_x=x + 1.6)


def _clutter(rng: np.random.Generator) -> Draw:
    centres: list[tuple[float, float]] = []
    k = int(rng.integers(3, 5))
    tries = 0
    while len(centres) < k:
        c = (rng.uniform(1.2, 4.0), rng.uniform(-0.6, 0.6))
        if all(np.hypot(c[0] - a, c[1] - b) >= 1.1 for a, b in centres):
            centres.append(c)
        tries += 1
        if tries % 200 == 0:  # jammed: start over
            centres.clear()
    obs = [
        {
            "name": f"p{i}",
            "type": "cylinder",
            "size": [float(rng.uniform(0.1, 0.2)), 0.5],
            "pos": [x, y, 0.5],
        }
        for i, (x, y) in enumerate(centres)
    ]
    return Draw(obs, 45.0, goal_x=5.2)


def _passage(rng: np.random.Generator) -> Draw:
    width = rng.uniform(1.4, 1.8)
    yc = rng.uniform(-0.3, 0.3)
    lo, hi = yc - width / 2, yc + width / 2
    walls = [box("wall_a", 1.8, 2.0, -4.0, lo), box("wall_b", 1.8, 2.0, hi, 4.0)]
    return Draw(walls, 30.0, goal_x=3.6)


def _ball(name: str, start: list[float], to: list[float], speed: float) -> dict:
    return {
        "name": name,
        "type": "sphere",
        "size": [0.15],
        "pos": [*start, 0.15],
        "motion": {"waypoints": [[*to, 0.15]], "speed": speed},
    }


def _mover(rng: np.random.Generator) -> Draw:
    speed = rng.uniform(0.4, 0.9)
    off = rng.uniform(-0.3, 0.3)
    return Draw([_ball("ball", [4.0, off], [-6.0, off], speed)], 10.0 / speed, hold=True)


def _person(rng: np.random.Generator) -> Draw:
    speed = rng.uniform(0.4, 1.0)
    x = rng.uniform(1.5, 2.5)
    side = 1.0 if rng.random() < 0.5 else -1.0
    # the robot's planned point crosses the person's line at x / 0.25 s; the person reaches
    # the path up to 2 s earlier or up to 4 s later
    lag = rng.uniform(-2.0, 4.0)
    t_meet = x / BASE_PATH_SPEED + lag
    start_y = 2.5
    person = {
        "name": "person",
        "type": "cylinder",
        "size": [0.25, 0.85],
        "pos": [x, -side * start_y, 0.85],
        "kind": "person",
        "motion": {
            "waypoints": [[x, side * start_y, 0.85]],
            "speed": speed,
            "start_time": _r(max(0.0, t_meet - start_y / speed)),
        },
    }
    return Draw([person], 30.0, goal_x=4.0)


def _walker(rng: np.random.Generator) -> Draw:
    """A person walking at the holding base at 1.6 or 2.0 m/s, seen from :data:`PERSON_RANGE`."""
    speed = float(rng.choice(PERSON_SPEEDS))
    bearing = rng.uniform(-math.pi / 3, math.pi / 3)  # where the person comes from
    miss = rng.uniform(-0.45, 0.45)  # the walk's signed distance from the base centre [m]
    u = np.array([-math.cos(bearing), -math.sin(bearing)])  # towards the robot
    n = np.array([-u[1], u[0]])
    start, end = miss * n - 4.0 * u, miss * n + 6.0 * u
    person = {
        "name": "person",
        "type": "cylinder",
        "size": [0.25, 0.85],
        "pos": [_r(start[0]), _r(start[1]), 0.85],
        "kind": "person",
        "motion": {
            "waypoints": [[_r(end[0]), _r(end[1]), 0.85]],
            "speed": speed,
            "start_time": 0.5,
        },
    }
    return Draw([person], _r(0.5 + 10.0 / speed + 3.0), hold=True, skin_range=PERSON_RANGE)


def _pinch(rng: np.random.Generator) -> Draw:
    s = rng.uniform(0.3, 0.6)
    x = rng.uniform(-0.2, 0.2)
    balls = [_ball("left", [x, 3.0], [x, -5.0], s), _ball("right", [x + 0.05, -3.0], [x, 5.0], s)]
    return Draw(balls, 8.0 / s, hold=True)


# -- whole-body families -----------------------------------------------------------------------
def _arm_start(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """The raised arm with its end effector at a drawn point in front of the base."""
    seed_q = np.array([0.0, 0.0, 0.0, *_ARM_RAISED])
    for _ in range(40):
        ee = np.array([_r(v) for v in rng.uniform((0.38, -0.08, 0.3), (0.48, 0.08, 0.4))])
        q0, ok = _arm_ik(seed_q, ee)
        if ok:
            return np.array([_r(v) for v in q0]), ee
    raise RuntimeError("no reachable end-effector start")  # pragma: no cover


def _lowered(rng: np.random.Generator) -> Draw:
    from springskin.sweep.scenes import robot_hull

    q0, ee0 = _arm_start(rng)
    pts = _kinematics().sensor_points(q0, robot_hull()).pos
    links = np.array(robot_hull().links)
    part = str(rng.choice(["arm_link_3", "arm_link_4", "gripper"]))
    cand = pts[links == part]
    target = cand[int(rng.integers(len(cand)))]
    size = float(rng.uniform(0.05, 0.09))
    if rng.random() < 0.5:
        shape = {"type": "sphere", "size": [_r(size)]}
    else:
        shape = {"type": "box", "size": [_r(size), _r(size), _r(size)]}
    speed = float(rng.uniform(0.12, 0.25))
    top = target + [0.0, 0.0, 0.6]
    low = target - [0.0, 0.0, 0.1]
    start = float(rng.uniform(0.5, 1.5))
    obj = {
        "name": "object",
        **shape,
        "pos": [_r(v) for v in top],
        "motion": {
            "waypoints": [[_r(v) for v in low], [_r(v) for v in top]],
            "speed": _r(speed),
            "start_time": _r(start),
        },
    }
    if rng.random() < 0.5:
        path = [ee0.tolist()]
    else:
        goal = ee0 + [0.0, float(rng.choice([-1.0, 1.0]) * rng.uniform(0.1, 0.2)), 0.0]
        path = [ee0.tolist(), [_r(v) for v in goal]]
    duration = _r(start + 1.4 / speed + 4.0)
    return Draw([obj], duration, whole_body=True, q0=q0.tolist(), ee_path=path)


def _bar(rng: np.random.Generator) -> Draw:
    q0, ee0 = _arm_start(rng)
    length = float(rng.uniform(0.3, 0.4))
    side = float(rng.choice([-1.0, 1.0]))
    start = ee0 - [0.0, side * length / 2, 0.0]
    goal = ee0 + [0.0, side * length / 2, 0.0]
    q_start, _ = _arm_ik(q0, start)
    r = float(rng.uniform(0.02, 0.03))
    half = float(rng.uniform(0.2, 0.3))
    near = float(rng.uniform(0.08, 0.15))  # the bar's near end, behind the path toward the base
    cx = ee0[0] - near + half
    bar = {
        "name": "bar",
        "type": "capsule",
        "size": [_r(r), _r(half)],
        "pos": [
            _r(cx),
            _r(ee0[1] + rng.uniform(-0.03, 0.03)),
            _r(ee0[2] + rng.uniform(-0.03, 0.03)),
        ],
        "euler": [0.0, 90.0, 0.0],
    }
    duration = _r(1.0 + length / _EE_SPEED + 6.0)
    return Draw(
        [bar],
        duration,
        whole_body=True,
        q0=[_r(v) for v in q_start],
        ee_path=[[_r(v) for v in start], [_r(v) for v in goal]],
        static_feasible="planner",
    )


FAMILIES: dict[str, Callable[[np.random.Generator], Draw]] = {
    "symmetric-pillar": _pillar,
    "clutter": _clutter,
    "narrow-passage": _passage,
    "head-on-mover": _mover,
    "person-crossing": _person,
    "pinch": _pinch,
    "person-approach": _walker,
    "lowered-object": _lowered,
    "bar-across-reach": _bar,
}
#: The families whose robot is the whole-body one.
WHOLE_BODY = ("lowered-object", "bar-across-reach")


def robot_dict(draw: Draw, params: dict[str, Any] | None) -> dict[str, Any]:
    """The whole-body robot of a drawn scene, as a scenario dict."""
    path: dict[str, Any] = {"points": draw.ee_path}
    if len(draw.ee_path) > 1:
        path["speed"] = _EE_SPEED
        path["start_time"] = 1.0
    return {
        "name": "youbot",
        "skin": "full17",
        "skin_params": dict(_BASE_SKIN),
        "skin_per_link": {link: dict(_ARM_SPRING) for link in _ARM_SPRUNG},
        "initial_q": list(draw.q0),
        "controller": "nsb-linear",
        "task": "position",
        "params": {**_ARM_PARAMS, **(params or {})},
        "path": path,
    }


# -- feasibility -------------------------------------------------------------------------------
@functools.cache
def _skins() -> dict[str, Any]:
    from springskin.robot.model import robot_info
    from springskin.robot.skin import preset

    links = robot_info("youbot").link_names
    per_link = {link: dict(_ARM_SPRING) for link in _ARM_SPRUNG}
    return {
        "base": preset("base8", links).with_params(**_BASE_SKIN),
        "arm": preset("full17", links).with_params(per_link=per_link, **_BASE_SKIN),
    }


def obstacle_positions(ob: dict[str, Any], times: np.ndarray) -> np.ndarray:
    """(T, 3) positions of an obstacle dict over ``times``."""
    from springskin.sim.trajectory import PolylineTrajectory

    p = np.asarray(ob["pos"], float)
    m = ob.get("motion")
    if m is None:
        return np.tile(p, (len(times), 1))
    traj = PolylineTrajectory(
        np.vstack([p, np.asarray(m["waypoints"], float)]),
        speed=m["speed"],
        start_time=m.get("start_time", 0.0),
    )
    return np.array([traj(float(t))[0] for t in times])


def _clearance(points: np.ndarray, radii: np.ndarray, ob: dict, shift: np.ndarray) -> np.ndarray:
    """(T,) clearance of the robot's spheres, moved by ``shift`` (T, 3), to an obstacle [m].

    The obstacle stands at its ``pos``; ``shift`` is the robot's motion relative to it.
    """
    T, P = len(shift), len(points)
    pts = (points[None, :, :] + shift[:, None, :]).reshape(-1, 3)
    d = _distances(pts, ob).reshape(T, P) - radii[None, :]
    return d.min(axis=1)


@functools.cache
def _base_acceleration() -> float:
    r"""The base's acceleration in the escape [m/s²]: its speed limit over the measured stop.

    :func:`springskin.safety.measure_stop` (dynamic mode) drives every joint at its limit
    and commands zero: the base comes from :data:`ESCAPE_SPEED` to rest within the stop's
    time :math:`T_s`, so a change of velocity :math:`\Delta v` is taken to need
    :math:`T_s \|\Delta v\| / v_{max}`.
    """
    from springskin.safety import measure_stop

    return ESCAPE_SPEED / measure_stop("youbot", skin="base8", t_s=0.001).time_s


def _ramp(v0: np.ndarray, v1: np.ndarray, t: np.ndarray, accel: float) -> np.ndarray:
    """(T, 3) displacements at times ``t`` >= 0 of a velocity going from v0 to v1 at ``accel``."""
    dv = v1 - v0
    size = float(np.linalg.norm(dv))
    if size == 0.0:
        return v0[None, :] * t[:, None]
    T = size / accel
    g = np.where(t < T, t * t / (2.0 * T), t - T / 2.0)  # the change's share, integrated [s]
    return v0[None, :] * t[:, None] + dv[None, :] * g[:, None]


def reaction_steps(sensor_model: str) -> int:
    """How many :data:`CHECK_DT` steps the robot waits, after a sensor could see, to act.

    :math:`T_r` of :func:`springskin.safety.reaction_time` (the held reading's age bound
    plus a control period of :data:`SCENE_T_S`), rounded up to the test's steps.
    """
    from springskin.safety import reaction_time

    return math.ceil(reaction_time(sensor_model, SCENE_T_S) / CHECK_DT - 1e-9)


def _escape_feasible(draw: Draw, sensor_model: str = "ideal") -> bool:
    from springskin.safety import sensed_range
    from springskin.sweep.scenes import robot_hull

    kin, hull = _kinematics(), robot_hull()
    if draw.whole_body:
        q0 = np.asarray(draw.q0, float)
        skin = _skins()["arm"]
    else:
        q0 = np.array([0.0, 0.0, 0.0, *_ARM_STOWED])
        skin = _skins()["base"]
    pts = kin.sensor_points(q0, hull).pos.copy()
    sensors = kin.sensor_points(q0, skin).pos.copy()
    skin_range = float(np.max(skin.range)) if draw.whole_body else draw.skin_range
    reach = sensed_range(sensor_model, skin_range)
    times = np.arange(0.0, draw.duration + 1e-9, CHECK_DT)
    plan = np.zeros((len(times), 3))  # the robot's planned displacement
    if not draw.whole_body and not draw.hold:
        plan[:, 0] = np.minimum(BASE_PATH_SPEED * times, draw.goal_x)
    tracks = [obstacle_positions(ob, times) for ob in draw.obstacles]
    moving = [i for i, ob in enumerate(draw.obstacles) if "motion" in ob]
    # when a sensor first could see a moving obstacle (its surface within the range)
    seen = len(times) - 1
    for i in moving:
        ob = draw.obstacles[i]
        rel = plan - (tracks[i] - tracks[i][0])
        d = _distances((sensors[None] + rel[:, None]).reshape(-1, 3), ob).reshape(len(times), -1)
        hits = np.flatnonzero(d.min(axis=1) <= reach)
        if hits.size:
            seen = min(seen, int(hits[0]))
    # the robot acts T_r later, and changes its velocity at the base's acceleration
    act = min(seen + reaction_steps(sensor_model), len(times) - 1)
    v_plan = (plan[act] - plan[act - 1]) / CHECK_DT if act > 0 else np.zeros(3)
    after = times[act:] - times[act]
    accel = _base_acceleration()

    def turn(v_new: np.ndarray) -> np.ndarray:
        moved = plan.copy()
        moved[act:] = plan[act] + _ramp(v_plan, v_new, after, accel)
        return moved

    candidates = [plan, turn(np.zeros(3))]
    for a in np.arange(16) * (2 * math.pi / 16):
        candidates.append(turn(ESCAPE_SPEED * np.array([math.cos(a), math.sin(a), 0.0])))
    for motion in candidates:
        ok = True
        for ob, track in zip(draw.obstacles, tracks, strict=True):
            rel = motion - (track - track[0])
            if _clearance(pts, hull.radii, ob, rel).min() < MARGIN:
                ok = False
                break
        if ok:
            return True
    return False


def _planner_feasible(draw: Draw) -> bool:
    """The straight path or a detour over the obstacles keeps the margin (arm IK, base still)."""
    from springskin.sweep.scenes import robot_hull

    kin, hull = _kinematics(), robot_hull()
    a, b = (np.asarray(p, float) for p in (draw.ee_path[0], draw.ee_path[-1]))
    routes = [[a, b]]
    for lift in (0.12, 0.2):
        up = np.array([0.0, 0.0, lift])
        routes.append([a, a + (b - a) * 0.2 + up, a + (b - a) * 0.8 + up, b])
    for route in routes:
        q = np.asarray(draw.q0, float)
        ok = True
        for p0, p1 in zip(route[:-1], route[1:], strict=True):
            n = max(1, math.ceil(float(np.linalg.norm(p1 - p0)) / 0.01))
            for s in np.linspace(0.0, 1.0, n + 1)[1:]:
                q, reached = _arm_ik(q, p0 + s * (p1 - p0))
                pts = kin.sensor_points(q, hull).pos
                clear = min(
                    _clearance(pts, hull.radii, ob, np.zeros((1, 3))).min() for ob in draw.obstacles
                )
                if not reached or clear < MARGIN:
                    ok = False
                    break
            if not ok:
                break
        if ok:
            return True
    return False


def feasibility(draw: Draw, sensor_model: str = "ideal") -> tuple[bool, str]:
    """Whether the rule of the module docstring finds the scene feasible, and by which test.

    Args:
        draw: the scene.
        sensor_model: what the skin senses with (its range and its reaction time; the oracle
            reading the exact geometry counts as ``ideal``).

    Returns:
        ``(feasible, how)``: ``how`` is ``"escape"`` (moving obstacles), ``"planner"`` or
        ``"construction"`` (standing obstacles only).

    Raises:
        InvalidName: an unknown sensor model.
    """
    if any("motion" in ob for ob in draw.obstacles):
        return _escape_feasible(draw, sensor_model), "escape"
    if draw.static_feasible == "planner":
        return _planner_feasible(draw), "planner"
    return True, "construction"
