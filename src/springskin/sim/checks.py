r"""Load-time checks of a scenario's start: refuse a run that is broken before it begins.

Two mistakes make a run meaningless from its first tick, yet it would run to its end and
report numbers that look like results:

* an obstacle (or a table) that overlaps a robot's collision geometry at t = 0: every tick
  after it counts as contact, the controller is asked to push out of a penetration it cannot
  sense, and the contact forces throw the robot about;
* an ``initial_q`` outside the robot's joint limits: the safety envelope then holds the joint
  where it is, every tick is a joint-limit violation, and the arm may start inside itself.

:func:`check_start` looks at the world as it stands at t = 0 (after ``initial_ik`` has moved
the arm) and raises one :class:`~springskin.errors.InvalidFile` listing every problem, each
with its field path. Each check has an explicit opt-out for a deliberate demonstration:
``allow_start_overlap = true`` on the obstacle or table, ``allow_outside_limits = true`` on
the robot.

An overlap is a signed distance :math:`d < -` :data:`OVERLAP_TOLERANCE_M` between a robot geom
and an obstacle geom that can collide (MuJoCo's ``contype``/``conaffinity`` bits), measured
exactly by ``mj_geomDistance``; ``target`` obstacles collide with nothing and are never
checked. A joint value is outside its limits when it passes ``q_min`` or ``q_max`` by more
than :data:`LIMIT_TOLERANCE`.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from springskin.errors import InvalidFile, file_error
from springskin.sim.scenario import Scenario
from springskin.sim.world import World

__all__ = [
    "OVERLAP_TOLERANCE_M",
    "LIMIT_TOLERANCE",
    "start_problems",
    "check_start",
    "overlap_problems",
    "limit_problems",
    "param_error",
]

#: Penetration depth below which touching at the start is not an overlap [m].
OVERLAP_TOLERANCE_M = 1e-6
#: How far a joint may pass a limit before ``initial_q`` is refused [m or rad] (a limit
#: rounded to four decimals, 1.5708 for pi/2, passes).
LIMIT_TOLERANCE = 1e-4


def _collide(m: mujoco.MjModel, a: int, b: int) -> bool:
    return bool(
        (m.geom_contype[a] & m.geom_conaffinity[b]) or (m.geom_contype[b] & m.geom_conaffinity[a])
    )


def _entry_of(scn: Scenario, geom_name: str) -> tuple[str, str, bool] | None:
    """The scenario entry a world obstacle geom comes from: (field path, name, opt-out)."""
    for i, o in enumerate(scn.obstacle):
        if o.name == geom_name:
            return f"obstacle[{i}] ({o.name!r})", o.name, o.allow_start_overlap
    for i, t in enumerate(scn.table):
        if geom_name.startswith(f"{t.name}_"):
            return f"table[{i}] ({t.name!r})", t.name, t.allow_start_overlap
    return None


def overlap_problems(scn: Scenario, world: World) -> list[tuple[str, str]]:
    """Obstacles and tables overlapping a robot at the world's current state.

    Returns:
        ``(field path, message)`` pairs, one per overlapping entry and robot (the deepest
        geom pair is named).
    """
    m, d = world.model, world.data
    fromto = np.zeros(6)
    worst: dict[tuple[str, str], tuple[float, str]] = {}
    for rw in world.robots:
        for g_obs in world.obstacle_geoms:
            g_obs = int(g_obs)
            entry = _entry_of(scn, world.geom_name(g_obs))
            if entry is None or entry[2]:
                continue
            for g_rob in rw.geoms:
                g_rob = int(g_rob)
                if not _collide(m, g_rob, g_obs):
                    continue
                dist = mujoco.mj_geomDistance(m, d, g_rob, g_obs, 0.01, fromto)
                if dist >= -OVERLAP_TOLERANCE_M:
                    continue
                key = (entry[0], rw.spec.name)
                if key not in worst or dist < worst[key][0]:
                    where = world.geom_name(g_rob).removeprefix(rw.prefix)
                    worst[key] = (dist, where)
    out = []
    for (path, robot), (dist, where) in worst.items():
        out.append(
            (
                f"{path}.pos",
                f"overlaps robot {robot!r} at t = 0 ({where}, {-dist * 100:.1f} cm "
                f"deep); move it, or set allow_start_overlap = true for a deliberate "
                f"demonstration",
            )
        )
    return out


def limit_problems(scn: Scenario, world: World) -> list[tuple[str, str]]:
    """Joint values of ``initial_q`` outside the robot's joint limits.

    Returns:
        ``(field path, message)`` pairs, one per offending joint.
    """
    out = []
    for i, (r, rw) in enumerate(zip(scn.robot, world.robots, strict=True)):
        if r.initial_q is None or r.allow_outside_limits:
            continue
        info = rw.robot.info  # the resolved robot: a shipped one or the user's file
        if len(r.initial_q) != info.n:
            continue  # the world builder reports the length
        for j, (v, lo, hi) in enumerate(zip(r.initial_q, info.q_min, info.q_max, strict=True)):
            if lo - LIMIT_TOLERANCE <= v <= hi + LIMIT_TOLERANCE:
                continue
            joint = info.joint_names[j]
            if info.joint_types[j] == "hinge":
                rng = (
                    f"[{lo:.4g}, {hi:.4g}] rad ([{math.degrees(lo):.1f}°, {math.degrees(hi):.1f}°])"
                )
                unit = " rad"
            else:
                rng, unit = f"[{lo:.4g}, {hi:.4g}] m", " m"
            out.append(
                (
                    f"robot[{i}] ({r.name!r}).initial_q[{j}]",
                    f"{v:g}{unit} is outside {joint}'s limits {rng}; give a value inside "
                    f"them, or set allow_outside_limits = true for a deliberate demonstration",
                )
            )
    return out


def param_error(source: str, where: str, err: Exception) -> InvalidFile:
    """A controller's parameter error as a file error on the parameter's own field path.

    Args:
        source: the scenario file.
        where: the field path of the robot's ``params`` table, e.g. ``robot[0].params``.
        err: what the controller factory raised (an ``InvalidParameter`` names its key).
    """
    name = getattr(err, "name", None)
    text = str(err)
    if isinstance(name, str) and text.startswith(f"{name}: "):
        return InvalidFile(source, f"{where}.{name}", text.removeprefix(f"{name}: "))
    return InvalidFile(source, where, text)


def start_problems(scn: Scenario, world: World) -> list[tuple[str, str]]:
    """Every problem of the start state: limits first (they may cause overlaps), then overlaps."""
    return limit_problems(scn, world) + overlap_problems(scn, world)


def check_start(scn: Scenario, world: World) -> None:
    """Refuse a scenario whose start is broken.

    Args:
        scn: the scenario.
        world: its world at t = 0 (after ``initial_ik``).

    Raises:
        InvalidFile: one or more problems (:class:`~springskin.errors.FileErrors` lists them
            all, one line each, with the field to change).
    """
    problems = start_problems(scn, world)
    if problems:
        raise file_error(scn.source, problems)
