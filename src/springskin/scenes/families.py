r"""SkinBench's scene families.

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

Which scenes are feasible says :mod:`springskin.scenes.feasibility`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from springskin.scenes.primitives import (
    _ARM_PARAMS,
    _ARM_RAISED,
    _ARM_SPRING,
    _ARM_SPRUNG,
    _BASE_SKIN,
    Obstacle,
    box,
    robot_hull,
    youbot_kinematics,
)
from springskin.scenes.primitives import arm_ik as _arm_ik
from springskin.scenes.primitives import rounded as _r

__all__ = [
    "BASE_PATH_SPEED",
    "FAMILIES",
    "PERSON_RANGE",
    "PERSON_SPEEDS",
    "SCENE_T_S",
    "VERSION",
    "WHOLE_BODY",
    "Draw",
    "robot_dict",
]

#: The scene families' version: scenes with the same (family, index, VERSION) are the same.
VERSION = "0.3"
#: The scenes' control period [s].
SCENE_T_S = 0.005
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

_EE_SPEED = 0.05  # the whole-body families' end-effector path speed [m/s]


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

    obstacles: list[Obstacle]
    duration: float
    whole_body: bool = False
    goal_x: float = 0.0
    hold: bool = False
    q0: list[float] = field(default_factory=list)
    ee_path: list[list[float]] = field(default_factory=list)
    static_feasible: str = "construction"
    skin_range: float = 1.0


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
    q0, ee0 = _arm_start(rng)
    pts = youbot_kinematics().sensor_points(q0, robot_hull()).pos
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
