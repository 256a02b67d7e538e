r"""The feasibility rule: which scenes no controller could solve, from what the skin can know.

One rule for the sweep's random scenes (:func:`scenario_feasibility`, on a
:class:`~springskin.sim.scenario.Scenario`) and SkinBench's families (:func:`feasibility`, on
a :class:`~springskin.scenes.families.Draw`), decided from the scene's parameters before it
runs, for the sensor model the robot senses with. A scene is **feasible** when

(i) *the goal is free* (the random scenes only; SkinBench's families leave it free by
    construction): at the end time no obstacle's surface is closer to the path's last point
    than :math:`r_{goal}`, the largest rest length of the enabled sensors on the link that
    carries the controlled point (the base's springs for a planar task, the gripper's for an
    end-effector task; a sensor switched off near the goal does not count), else the springs
    would hold the robot off its goal; and
(ii) *a collision-free motion exists from what the skin can know, when it can know it*
    (checked on the covering spheres of the robot's collision geometry,
    :func:`~springskin.scenes.primitives.robot_hull`, at every :data:`CHECK_DT` with a
    margin :data:`MARGIN`):

    - *scenes with moving obstacles* (the escape test): the robot moves as planned (a
      planar task: its base centre on the planned path; an end-effector task: still in its
      initial configuration) until a moving obstacle comes within the skin's sensed range of
      a sensor (the skin's range cut to the sensor model's own,
      :func:`springskin.safety.sensed_range`), and on for the reaction time :math:`T_r` of
      the sensor model (:func:`springskin.safety.reaction_time`: the bound on the held
      reading's age plus a control period; :func:`reaction_steps`); from then on it either
      keeps that motion, stops, or translates its base (joints locked) in one of 16
      horizontal directions towards :data:`ESCAPE_SPEED` (the base's velocity limit),
      changing its velocity at the base's acceleration (its limit over the stop measured by
      :func:`springskin.safety.measure_stop`, about 1.3 m/s², :func:`_base_acceleration`).
      The scene is feasible when one of these 18 motions keeps the margin from every
      obstacle (moving and standing) for the whole scene. It asks only that a collision-free
      motion exists (the robot need not reach its goal meanwhile). Feasibility is therefore
      per sensor model: a scene a robot with ideal sensors escapes may be too fast for the
      8x8 zones' timing. (SkinBench 0.2 let the robot act the instant a sensor could see, at
      full speed at once; the sweep's rule before this one compared the fastest obstacle
      with the springs' flee speed, whatever the sensors.) The skin's blind sectors are not
      modelled (between the base's sensors they close within about 0.25 m of the base).
    - *scenes with standing obstacles only*: the goal is reachable with clearance. The
      random scenes and SkinBench's base families by construction (the standing obstacles
      start outside every threshold band and a passage apart; the pillar and the clutter
      leave gaps of 0.7 m or more, the passage's gap is 1.4 m or more); SkinBench's
      ``bar-across-reach`` by a simple planner: the end effector's straight path, or a
      detour over the bar (lifted 0.12 m or 0.2 m above the path's height), solved point by
      point (every 1 cm) with damped least squares on the arm's joints, the base still,
      keeps the margin from the bar everywhere.

The rule is sufficient, not necessary: an infeasible scene may still be solvable. The escape
test knows the youBot (its base's speed and acceleration). Infeasible scenes are still run;
the sweep and SkinBench report them apart and never count them as controller failures.

The flee speed :func:`flee_speed` (the random scenes draw their obstacles' speeds from it) is
how fast the spring task moves a lone compressed sensor away from an obstacle,

.. math:: v_{flee} = \min\left(\min_k \gamma_o \frac{r_k - \delta_k}{2},\
    \dot q_{base,max}\right)

with :math:`\delta_k` the coverage gap of sensor k (:func:`coverage_gaps`).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from springskin.errors import SpringskinError
from springskin.robot.ik import arm_start
from springskin.robot.kinematics import MujocoKinematics
from springskin.robot.model import DEFAULT_QDOT_MAX, robot_info
from springskin.robot.skin import PRESET_NAMES, Skin, load_skin, preset
from springskin.scenes.families import BASE_PATH_SPEED, SCENE_T_S, Draw
from springskin.scenes.primitives import (
    _ARM_STOWED,
    _BASE_SENSOR_Z,
    Obstacle,
    RobotHull,
    arm_ik,
    obstacle_distances,
    obstacle_positions,
    position_at,
    robot_hull,
    youbot_kinematics,
    youbot_skin,
)
from springskin.sim.scenario import Scenario
from springskin.sim.trajectory import PolylineTrajectory

__all__ = [
    "CHECK_DT",
    "ESCAPE_SPEED",
    "MARGIN",
    "Feasibility",
    "coverage_gaps",
    "feasibility",
    "flee_speed",
    "reaction_steps",
    "scenario_feasibility",
]

#: The feasibility test's time step [s].
CHECK_DT = 0.02
#: The feasibility test's margin between the robot's covering spheres and an obstacle [m].
MARGIN = 0.02
#: The base's escape speed in the feasibility test: the youBot's base limit [m/s].
ESCAPE_SPEED = 0.8


# -- the flee speed ----------------------------------------------------------------------------
def _base_speed_limit(qdot_max: np.ndarray | None = None) -> float:
    q = np.asarray(DEFAULT_QDOT_MAX["youbot"] if qdot_max is None else qdot_max, float)
    return float(min(q[0], q[1]))


def coverage_gaps(skin: Skin) -> np.ndarray:
    r"""The coverage gaps :math:`\delta_k` [m].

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
    r"""The flee speed :math:`v_{flee}` (module docstring) [m/s].

    The spring task :math:`\dot\sigma = -\gamma_o \sigma` moves a lone compressed sensor away
    from an obstacle at :math:`\dot d_k = \gamma_o (r_k - d_k) / 2`; the robot's surface
    between two sensors of a link is up to :math:`\delta_k` from the nearer one, so a contact
    can happen while sensor k still reads :math:`\delta_k`. The base's velocity limit caps it.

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


# -- (ii): the escape test and the planner -----------------------------------------------------
def _clearance(
    points: np.ndarray, radii: np.ndarray, ob: Obstacle, shift: np.ndarray
) -> np.ndarray:
    """(T,) clearance of the robot's spheres, moved by ``shift`` (T, 3), to an obstacle [m].

    The obstacle stands at its ``pos``; ``shift`` is the robot's motion relative to it.
    """
    T, P = len(shift), len(points)
    pts = (points[None, :, :] + shift[:, None, :]).reshape(-1, 3)
    d = obstacle_distances(pts, ob).reshape(T, P) - radii[None, :]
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
    plus a control period of SkinBench's :data:`~springskin.scenes.families.SCENE_T_S`),
    rounded up to the test's steps.
    """
    from springskin.safety import reaction_time

    return math.ceil(reaction_time(sensor_model, SCENE_T_S) / CHECK_DT - 1e-9)


def _escapes(
    obstacles: Sequence[Obstacle],
    times: np.ndarray,
    plan: np.ndarray,
    pts: np.ndarray,
    hull: RobotHull,
    sensors: np.ndarray,
    reach: float,
    sensor_model: str,
) -> bool:
    """The escape test of rule (ii) (module docstring).

    Args:
        obstacles: every obstacle of the scene.
        times: (T,) the test's times [s].
        plan: (T, 3) the robot's planned displacement [m].
        pts: (P, 3) the covering spheres' centres at the start [m].
        hull: the covering spheres (their radii).
        sensors: (N, 3) the sensors' positions at the start [m].
        reach: how far the sensors see [m].
        sensor_model: the sensor model (its reaction time).
    """
    tracks = [obstacle_positions(ob, times) for ob in obstacles]
    moving = [i for i, ob in enumerate(obstacles) if "motion" in ob]
    # when a sensor first could see a moving obstacle (its surface within the range)
    seen = len(times) - 1
    for i in moving:
        ob = obstacles[i]
        rel = plan - (tracks[i] - tracks[i][0])
        pos = (sensors[None] + rel[:, None]).reshape(-1, 3)
        d = obstacle_distances(pos, ob).reshape(len(times), -1)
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
        for ob, track in zip(obstacles, tracks, strict=True):
            rel = motion - (track - track[0])
            if _clearance(pts, hull.radii, ob, rel).min() < MARGIN:
                ok = False
                break
        if ok:
            return True
    return False


def _escape_feasible(draw: Draw, sensor_model: str = "ideal") -> bool:
    from springskin.safety import sensed_range

    kin, hull = youbot_kinematics(), robot_hull()
    if draw.whole_body:
        q0 = np.asarray(draw.q0, float)
        skin = youbot_skin("arm")
    else:
        q0 = np.array([0.0, 0.0, 0.0, *_ARM_STOWED])
        skin = youbot_skin("base")
    pts = kin.sensor_points(q0, hull).pos.copy()
    sensors = kin.sensor_points(q0, skin).pos.copy()
    skin_range = float(np.max(skin.range)) if draw.whole_body else draw.skin_range
    reach = sensed_range(sensor_model, skin_range)
    times = np.arange(0.0, draw.duration + 1e-9, CHECK_DT)
    plan = np.zeros((len(times), 3))  # the robot's planned displacement
    if not draw.whole_body and not draw.hold:
        plan[:, 0] = np.minimum(BASE_PATH_SPEED * times, draw.goal_x)
    return _escapes(draw.obstacles, times, plan, pts, hull, sensors, reach, sensor_model)


def _planner_feasible(draw: Draw) -> bool:
    """The straight path or a detour over the obstacles keeps the margin (arm IK, base still)."""
    kin, hull = youbot_kinematics(), robot_hull()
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
                q, reached = arm_ik(q, p0 + s * (p1 - p0))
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
    """Whether rule (ii) finds a SkinBench scene feasible, and by which test.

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


# -- a scenario: rules (i) and (ii) ------------------------------------------------------------
@dataclass(frozen=True)
class Feasibility:
    """Whether a scenario can be solved at all, by the rule of the module docstring.

    Attributes:
        feasible: rules (i) and (ii) hold.
        flee_speed_mps: :math:`v_{flee}` [m/s] (the smallest over the robots).
        max_obstacle_speed_mps: the fastest moving obstacle [m/s] (0 when none moves).
        goal_clearance_m: the smallest distance from a goal to an obstacle's surface at the
            end time [m] (inf without obstacles).
        goal_margin_m: :math:`r_{goal}` [m] of that goal's robot.
        reasons: one line per rule that fails (empty when feasible).
        test: how rule (ii) was decided: ``"escape"`` (moving obstacles) or
            ``"construction"`` (standing obstacles only).
        sensor_model: the sensor model rule (ii) judged the skin with.
    """

    feasible: bool
    flee_speed_mps: float
    max_obstacle_speed_mps: float
    goal_clearance_m: float
    goal_margin_m: float
    reasons: tuple[str, ...] = field(default_factory=tuple)
    test: str = "construction"
    sensor_model: str = "ideal"

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready fields (an infinite clearance becomes None)."""
        clear = self.goal_clearance_m
        return {
            "feasible": self.feasible,
            "infeasible_reasons": list(self.reasons),
            "feasibility_test": self.test,
            "feasibility_sensor_model": self.sensor_model,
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


def _obstacles(scn: Scenario) -> list[Obstacle]:
    """The scenario's obstacles (not its targets) as dicts, tables as boxes down to the floor."""
    out: list[Obstacle] = []
    for o in scn.obstacle:
        if o.kind == "target":
            continue
        ob: Obstacle = {"type": o.type, "size": list(o.size), "pos": list(o.pos), "euler": o.euler}
        if o.motion is not None:
            ob["motion"] = {
                "waypoints": o.motion.waypoints,
                "speed": o.motion.speed,
                "start_time": o.motion.start_time,
                "loop": o.motion.loop,
            }
        out.append(ob)
    for t in scn.table:
        # the top as a box down to the floor: conservative for a goal under the table
        out.append(
            {
                "type": "box",
                "size": [t.top[0] / 2, t.top[1] / 2, t.height / 2],
                "pos": [t.pos[0], t.pos[1], t.height / 2],
                "euler": (0.0, 0.0, t.yaw_deg),
            }
        )
    return out


def _goal_distance(obstacles: Sequence[Obstacle], goal: np.ndarray, t: float) -> float:
    """Smallest distance from ``goal`` to an obstacle's surface at time ``t`` [m]."""
    dist = math.inf
    for ob in obstacles:
        dist = min(dist, float(obstacle_distances(goal[None], ob, position_at(ob, t))[0]))
    return dist


def _escape_of(
    scn: Scenario, i: int, skin: Skin, obstacles: Sequence[Obstacle], sensor_model: str
) -> bool:
    """Rule (ii)'s escape test for robot ``i`` of a scenario with moving obstacles."""
    from springskin.safety import sensed_range

    r = scn.robot[i]
    kin: MujocoKinematics = youbot_kinematics()
    # without initial_q the robot starts where its model stands (the world's qpos0)
    q0 = np.asarray(kin.model.qpos0[: kin.info.n] if r.initial_q is None else r.initial_q, float)
    points = np.asarray(r.path.points, float)
    if r.initial_ik and r.task != "planar":
        q0 = arm_start(kin, q0, points[0], kin.info.ee_site)[0]
    hull = robot_hull()
    pts = kin.sensor_points(q0, hull).pos.copy()
    sensors = kin.sensor_points(q0, skin).pos.copy()
    reach = sensed_range(sensor_model, float(np.max(skin.range)))
    times = np.arange(0.0, scn.duration + 1e-9, CHECK_DT)
    plan = np.zeros((len(times), 3))  # the robot's planned displacement
    if r.task == "planar" and len(points) > 1:
        pts3 = np.column_stack([points[:, :2], np.zeros(len(points))])
        path = PolylineTrajectory(
            pts3,
            speed=r.path.speed,
            durations=None if r.path.durations is None else np.asarray(r.path.durations),
            start_time=r.path.start_time,
        )
        plan = np.array([path(float(t))[0] for t in times]) - pts3[0]
    return _escapes(obstacles, times, plan, pts, hull, sensors, reach, sensor_model)


def scenario_feasibility(scn: Scenario, sensor_model: str = "ideal") -> Feasibility:
    """Apply rules (i) and (ii) (module docstring) to a scenario, before running it.

    Tables count as standing obstacles. With several robots, every robot is checked and any
    rule that fails for one of them makes the scene infeasible.

    Args:
        scn: the scenario.
        sensor_model: what the skins sense with (``ideal``: the scenario's own sensors).

    Raises:
        InvalidName: an unknown sensor model.
        SpringskinError: moving obstacles about a robot the escape test does not know (not
            the youBot).
    """
    from springskin.safety import sensed_range

    sensed_range(sensor_model, 1.0)  # an unknown model is refused before any work
    reasons: list[str] = []
    obstacles = _obstacles(scn)
    speeds = [float(o.motion.speed) for o in scn.obstacle if o.motion and o.kind != "target"]
    moving = bool(speeds)
    for i, r in enumerate(scn.robot):
        if moving and r.model != "youbot":
            raise SpringskinError(
                f"{scn.source}: robot[{i}] ({r.name!r}).model: the feasibility rule's escape "
                f"test knows the youBot only, got {r.model!r}"
            )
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
        d_goal = _goal_distance(obstacles, goal, scn.duration)
        if d_goal < r_goal:
            reasons.append(
                f"(i) goal taken: an obstacle is {d_goal:.3f} m from robot {r.name!r}'s goal at "
                f"the end time, closer than r_goal = {r_goal:.3f} m"
            )
        if d_goal - r_goal < worst[0]:
            worst = (d_goal - r_goal, d_goal, r_goal)
        if moving and not _escape_of(scn, i, skin, obstacles, sensor_model):
            reasons.append(
                f"(ii) no escape: with {sensor_model} sensing, none of the escape test's 18 "
                f"motions keeps robot {r.name!r} {MARGIN} m from every obstacle"
            )
    return Feasibility(
        feasible=not reasons,
        flee_speed_mps=float(v_flee),
        max_obstacle_speed_mps=max(speeds, default=0.0),
        goal_clearance_m=float(worst[1]),
        goal_margin_m=float(worst[2]),
        reasons=tuple(reasons),
        test="escape" if moving else "construction",
        sensor_model=sensor_model,
    )
