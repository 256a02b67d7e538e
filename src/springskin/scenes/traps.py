r"""Small scenes where the thesis's law is known to fail: a local minimum or a fast obstacle.

Each function returns a :class:`~springskin.sim.scenario.Scenario` for the youBot's base
(the ``base8`` skin of case 1: rest length 0.9 m, threshold 0.4 m, omnidirectional sensors,
``nsb-linear`` with :math:`\epsilon = 0.08` m) on a straight path along +x at 0.25 m/s.
``params`` are merged into the robot's ``[robot.params]`` (``escape_gain``,
``closing_gain``, ...). The tests, ``benchmarks/study_escape.py`` and
``benchmarks/study_closing.py`` run them.
"""

from __future__ import annotations

from typing import Any

from springskin.scenes.primitives import _ARM_STOWED, box
from springskin.sim.scenario import Scenario, parse_scenario

__all__ = [
    "PATH_SPEED",
    "base_scene",
    "mover_scene",
    "pillar_scene",
    "u_trap_scene",
    "wall_gap_scene",
]

#: The planned speed of every scene's path [m/s].
PATH_SPEED = 0.25


def base_scene(
    name: str,
    story: str,
    obstacles: list[dict],
    goal_x: float,
    duration: float,
    params: dict[str, Any] | None,
    *,
    mode: str = "dynamic",
    t_s: float = 0.005,
    path_speed: float = PATH_SPEED,
    hold: bool = False,
    allow_unfinished_path: bool = False,
    skin_range: float = 1.0,
) -> Scenario:
    """The base on a path from the origin to ``(goal_x, 0)`` (``hold``: staying at the origin).

    ``allow_unfinished_path`` lets a run shorter than the path be built (a smoke run);
    ``skin_range`` is the sensors' range [m] (case 1's 1 m by default).
    """
    points = [[0.0, 0.0], [goal_x, 0.0]] if not hold else [[0.0, 0.0], [1e-6, 0.0]]
    data = {
        "name": name,
        "story": story,
        "t_s": t_s,
        "duration": duration,
        "physics_dt": 0.001,
        "seed": 1,
        "mode": mode,
        "figures": [],
        "sensor_model": {"fov_deg": 360.0, "self_sensing": False},
        "robot": [
            {
                "name": "youbot",
                "skin": "base8",
                "skin_params": {"rest_length": 0.9, "threshold": 0.4, "range": skin_range},
                "initial_q": [0.0, 0.0, 0.0, *_ARM_STOWED],
                "controller": "nsb-linear",
                "task": "planar",
                "params": {"gamma_o": 1.0, "gamma_g": 2.0, "eps": 0.08, **(params or {})},
                "path": {"points": points, "speed": path_speed},
                "allow_unfinished_path": allow_unfinished_path,
            }
        ],
        "obstacle": obstacles,
    }
    return parse_scenario(data, name)


def pillar_scene(params: dict[str, Any] | None = None, *, mode: str = "dynamic") -> Scenario:
    """A pillar (cylinder, radius 0.15 m) on the path's axis, head-on; the goal 1.6 m behind it."""
    pillar = {"name": "pillar", "type": "cylinder", "size": [0.15, 0.5], "pos": [1.6, 0.0, 0.5]}
    return base_scene(
        "pillar", "A pillar stands on the path, head-on.", [pillar], 3.2, 22.0, params, mode=mode
    )


def wall_gap_scene(
    params: dict[str, Any] | None = None, *, gap: str = "right", mode: str = "kinematic"
) -> Scenario:
    """A wall across the path (x = 1.8-2.0 m) with a 1.4 m gap off the axis; goal at x = 3.6 m.

    ``gap="right"``: the gap is at y = -2.0 to -0.6 m, on the side the escape takes head-on
    (the wall runs on to y = -4 m and 4 m). ``gap="left"``: at y = 0.2 to 1.6 m; on the
    right the wall ends at y = -3 m.
    """
    if gap == "right":
        walls = [box("wall_a", 1.8, 2.0, -4.0, -2.0), box("wall_b", 1.8, 2.0, -0.6, 4.0)]
    else:
        walls = [box("wall_a", 1.8, 2.0, -3.0, 0.2), box("wall_b", 1.8, 2.0, 1.6, 4.0)]
    return base_scene(
        f"wall-gap-{gap}",
        "A wall across the path with a gap off its axis.",
        walls,
        3.6,
        40.0,
        params,
        mode=mode,
    )


def u_trap_scene(params: dict[str, Any] | None = None, *, mode: str = "kinematic") -> Scenario:
    """A U (inner 1.2 m deep, 2.4 m wide) open toward the robot, the goal behind its bottom."""
    walls = [
        box("bottom", 2.0, 2.2, -1.4, 1.4),
        box("left", 0.8, 2.2, 1.2, 1.4),
        box("right", 0.8, 2.2, -1.4, -1.2),
    ]
    return base_scene(
        "u-trap", "The path runs into a U-shaped trap.", walls, 4.0, 40.0, params, mode=mode
    )


def mover_scene(
    speed: float,
    params: dict[str, Any] | None = None,
    *,
    offset: float = 0.0,
    mode: str = "kinematic",
) -> Scenario:
    """A ball (radius 0.15 m) rolls head-on at the base, which holds its place at the origin.

    Args:
        speed: the ball's speed [m/s], from x = 4 m toward -x, passing ``offset`` [m] beside
            the base's centre line.
        params: controller parameters.
        offset: lateral offset of the ball's line [m].
        mode: ``dynamic`` or ``kinematic``.
    """
    ball = {
        "name": "ball",
        "type": "sphere",
        "size": [0.15],
        "pos": [4.0, offset, 0.15],
        "motion": {"waypoints": [[-6.0, offset, 0.15]], "speed": speed},
    }
    duration = 10.0 / speed
    return base_scene(
        f"mover-{speed:g}",
        "A ball rolls at the base.",
        [ball],
        0.0,
        duration,
        params,
        mode=mode,
        t_s=0.002,
        hold=True,
    )
