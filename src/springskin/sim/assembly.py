"""World assembly: a scenario's robots made ready to run, validated when the world is built.

For each robot of the world: its skin (preset, file or ``auto:N``, with the scenario's spring
parameters), its :class:`springskin.SkinController` (controller, typed parameters, limits from
the model or the scenario), the desired path, the sensor switches and the simulated sensors.
Every error names the scenario file and the field.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import mujoco
import numpy as np

from springskin.control import Controller, Limits
from springskin.controller import SkinController, Target
from springskin.errors import InvalidFile, InvalidName, SpringskinError
from springskin.robot.ik import arm_start, reach_gap
from springskin.robot.kinematics import MujocoKinematics
from springskin.robot.resolve import resolve_robot
from springskin.robot.skin import Skin
from springskin.robot.skin_source import resolve_skin
from springskin.sim.checks import param_error
from springskin.sim.params_record import controller_health, controller_params
from springskin.sim.recorder import CollisionEvent, RobotRecording, SkinRecord
from springskin.sim.scenario import MemorySpec, RobotSpec, Scenario
from springskin.sim.sensors import make_sensors, warn_self_seen_at_rest
from springskin.sim.trajectory import PolylineTrajectory
from springskin.sim.world import RobotInWorld, World

if TYPE_CHECKING:
    from springskin.control.latency import LatencyMargin
    from springskin.control.memory import MemoryParams
    from springskin.sensing.tof import ToFSpec
    from springskin.sim.sensors import SensorSystem

__all__ = [
    "JointSlices",
    "RobotRun",
    "ik_miss",
    "make_memory",
    "make_run",
    "make_sensors",
    "memory_on",
    "memory_params",
    "with_memory",
    "with_skin",
    "inherited_link",
    "robot_skin",
    "scenario_skin",
]


@dataclass(frozen=True)
class JointSlices:
    """Where a robot's joints sit in MjData: slices when evenly spaced (views), else indices."""

    qpos: slice | np.ndarray
    dof: slice | np.ndarray
    act_pos: slice | np.ndarray
    act_vel: slice | np.ndarray

    @staticmethod
    def _one(idx: np.ndarray) -> slice | np.ndarray:
        idx = np.asarray(idx, int)
        if len(idx) == 1:
            return slice(int(idx[0]), int(idx[0]) + 1)
        if len(idx) > 1:
            step = int(idx[1] - idx[0])
            if step > 0 and np.array_equal(idx, idx[0] + step * np.arange(len(idx))):
                return slice(int(idx[0]), int(idx[-1]) + 1, step)
        return idx

    def views(self, d: mujoco.MjData) -> tuple[np.ndarray, ...]:
        """Writable views of the robot's qpos, qvel and servo controls in ``d``.

        Raises:
            SpringskinError: the robot's joints or actuators are not evenly spaced in MjData
                (the world builder attaches each robot as one block, so they are).
        """
        parts = ((d.qpos, self.qpos), (d.qvel, self.dof), (d.ctrl, self.act_pos))
        parts += ((d.ctrl, self.act_vel),)
        if not all(isinstance(idx, slice) for _, idx in parts):
            raise SpringskinError("robot joints and actuators must be evenly spaced in MjData")
        return tuple(arr[idx] for arr, idx in parts)

    @classmethod
    def of(cls, rw: RobotInWorld) -> JointSlices:
        """The slices of a robot in its world."""
        one = cls._one
        return cls(one(rw.qpos_adr), one(rw.dof_adr), one(rw.act_pos), one(rw.act_vel))


@dataclass
class RobotRun:
    """One robot's run-time pieces and its recorded signals.

    ``ctl`` is the robot's :class:`springskin.SkinController` (its kinematics, skin and
    controller; the loop calls its ``prepare`` and ``step``). ``range_cut`` holds the
    per-sensor ranges when they differ (the simulated sensors see up to the largest; farther
    readings are cut to "nothing seen"), None when all are equal. ``log`` collects one tuple
    per tick during a run (references to that tick's fresh arrays); the run turns it into the
    arrays of ``rec`` at its end. ``slices`` locates the robot's joints in the world's MjData
    during a run.
    """

    world: RobotInWorld
    ctl: SkinController
    path: PolylineTrajectory
    sensors: SensorSystem
    switches: list[tuple[int, float, np.ndarray]]
    R_d: np.ndarray
    z_planar: float
    rec: dict[str, np.ndarray] = field(default_factory=dict)
    events: list[CollisionEvent] = field(default_factory=list)
    q_ref: np.ndarray = field(default_factory=lambda: np.zeros(0))
    qdot_cmd: np.ndarray = field(default_factory=lambda: np.zeros(0))
    range_cut: np.ndarray | None = None
    log: list[tuple] = field(default_factory=list)
    slices: JointSlices | None = None
    target: Target = field(default_factory=lambda: Target(np.zeros(3)))
    margin: LatencyMargin | None = None  # when on

    @property
    def name(self) -> str:
        """The robot's name."""
        return self.world.spec.name

    @property
    def skin(self) -> Skin:
        """The robot's sensor skin."""
        return self.ctl.skin

    @property
    def kin(self) -> MujocoKinematics:
        """The controller's own kinematics (on the robot model alone)."""
        return self.ctl.kin

    @property
    def controller(self) -> Controller:
        """The control law (the registry's controller inside :attr:`ctl`); assignable."""
        return self.ctl.controller

    @controller.setter
    def controller(self, value: Controller) -> None:
        self.ctl.use_controller(value)

    @property
    def frame(self) -> str:
        """The controlled frame."""
        return self.ctl.frame

    def goal_gap(self, goal_tolerance: float) -> float | None:
        """:func:`reach_gap` from the final pose when the goal was missed, else None [m]."""
        x = self.rec.get("x")
        if x is None or len(x) == 0:
            return None
        planar = self.world.spec.task == "planar"
        goal = np.asarray(self.world.spec.path.goal(self.rec["x_d"][-1][2]))
        k = 2 if planar else 3
        if np.linalg.norm(x[-1][:k] - goal[:k]) <= goal_tolerance:
            return None
        return reach_gap(self.kin, self.rec["q"][-1], goal, self.frame, planar=planar)

    def recording(self, controller: str, goal_tolerance: float = 0.0) -> RobotRecording:
        """This robot's part of the run's :class:`~springskin.sim.recorder.Recording`.

        Plain data read from the live pieces once, at the end of the run; the signal arrays
        are the run's own (not copied).

        Args:
            controller: the name of the controller that drove the robot.
            goal_tolerance: the final error under which the goal counts as reached [m]; past
                it, the recording says how far the goal lies outside the robot's reach.
        """
        rw = self.world
        skin = self.skin
        info = self.kin.info
        axes = getattr(self.sensors, "axes", None)  # [sensor-model hook] time-of-flight zones
        return RobotRecording(
            name=self.name,
            index=int(rw.index),
            controller=controller,
            task=str(rw.spec.task),
            frame=str(self.frame),
            model=str(rw.spec.model),
            joint_names=tuple(str(j) for j in info.joint_names),
            joint_types=tuple(str(j) for j in info.joint_types),
            q_min=np.array(rw.q_min, float),
            q_max=np.array(rw.q_max, float),
            link_names=tuple(str(lk) for lk in info.link_names),
            bodies={str(k): int(v) for k, v in rw.bodies.items()},
            qpos_adr=np.array(rw.qpos_adr, int),
            skin=SkinRecord(
                name=str(skin.name),
                names=tuple(str(s) for s in skin.names),
                links=tuple(str(lk) for lk in skin.links),
                rest_length=np.array(skin.rest_length, float),
                threshold=np.array(skin.threshold, float),
                range=np.array(skin.range, float),
                enabled=np.array(skin.enabled, bool),
                positions=np.array(skin.positions, float).reshape(-1, 3),
                normals=np.array(skin.normals, float).reshape(-1, 3),
            ),
            params=json.loads(json.dumps(controller_params(self.ctl))),
            rec=dict(self.rec),
            events=tuple(self.events),
            zone_axes=None if axes is None else np.array(axes, float),
            reach_gap_m=self.goal_gap(goal_tolerance),
            health=controller_health(self.ctl),
        )


def ik_miss(where: str, point: np.ndarray, miss: float, tolerance: float) -> tuple[str, str] | None:
    """The problem of an ``initial_ik`` that stops farther than ``tolerance`` from its point.

    Args:
        where: the robot's field path, e.g. ``robot[0] ('youbot')``.
        point: ``path.points[0]`` [m].
        miss: how far the arm stops from it [m].
        tolerance: the scenario's ``goal_tolerance`` [m].
    """
    if miss <= tolerance:
        return None
    shown = "[" + ", ".join(f"{x:g}" for x in point) + "]"
    return (
        f"{where}.initial_ik",
        f"the arm cannot reach path.points[0] = {shown}: it stops {miss:.3g} m from it "
        f"(goal_tolerance is {tolerance:g} m); move the point within reach or set initial_q",
    )


def robot_skin(
    r: RobotSpec,
    links: tuple[str, ...],
    *,
    base_dir: Path,
    source: str,
    i: int = 0,
    model: mujoco.MjModel | None = None,
    seed: int = 0,
    sensor_model: str | None = None,
) -> Skin:
    """A robot's skin: a preset, a file (relative to ``base_dir``) or ``auto:N``, with overrides.

    The overrides are the scenario's ``skin_params`` and ``skin_per_link``.

    Args:
        r: the robot's scenario entry.
        links: the robot's links with geometry.
        base_dir: folder relative paths are resolved against.
        source: the scenario file, for messages.
        i: the robot's index in the scenario, for messages.
        model: the robot's compiled model (for ``auto:N``; resolved from ``r.model`` when
            None).
        seed: the automatic layout's seed.
        sensor_model: the scenario's sensor model (a time-of-flight one lays ``auto:N`` out
            for its zones).

    Raises:
        InvalidName: neither a preset, nor an existing file, nor ``auto:N``.
        InvalidFile: a malformed ``auto:N`` or skin file, or skin parameters that do not apply
            (names ``source`` and the field).
    """
    if model is None and parse_auto_safe(r.skin):
        model = resolve_robot(r.model, base_dir=base_dir).model
    try:
        skin = resolve_skin(
            r.skin, model, links, base_dir=base_dir, seed=seed, zones=zones_of(sensor_model)
        )
    except (InvalidFile, InvalidName):
        raise
    except SpringskinError as err:
        raise InvalidFile(source, f"robot[{i}].skin", str(err)) from None
    if r.skin_params or r.skin_per_link:
        try:
            skin = skin.with_params(per_link=r.skin_per_link, **r.skin_params)
        except SpringskinError as err:
            raise InvalidFile(source, f"robot[{i}].skin_params", str(err)) from None
    return skin


def zones_of(kind: str | None) -> ToFSpec | None:
    """The time-of-flight model ``auto:N`` is laid out for (None for ideal sensors)."""
    if kind is None or kind == "ideal":
        return None
    from springskin.sensing.tof import tof_spec

    return tof_spec(kind)


def parse_auto_safe(spec: str) -> bool:
    """Whether a skin field asks for an automatic layout (``auto`` or ``auto:...``)."""
    return spec == "auto" or spec.startswith("auto:")


def scenario_skin(scn: Scenario, i: int, links: tuple[str, ...]) -> Skin:
    """The skin of the scenario's robot ``i`` (see :func:`robot_skin`)."""
    return robot_skin(
        scn.robot[i], links, base_dir=scn.base_dir, source=scn.source, i=i,
        seed=scn.seed * 1009 + i, sensor_model=scn.sensor_model.kind,
    )  # fmt: skip


def make_run(
    scn: Scenario,
    world: World,
    rw: RobotInWorld,
    controller: str | None = None,
    memory: bool | None = None,
) -> RobotRun:
    """One robot made ready: its SkinController, path, sensors and switches, validated.

    Args:
        scn: the scenario.
        world: the compiled world (its initial configuration may be moved by ``initial_ik``).
        rw: the robot in the world.
        controller: override the robot's controller by this name.
        memory: turn the skin's memory on or off; None: the robot's ``memory.enabled``.

    Raises:
        InvalidName: an unknown controller.
        InvalidFile: a bad skin, parameter, limit or sensor switch, or an ``initial_ik`` that
            cannot reach the path's first point (names the field).
    """
    r, i = rw.spec, rw.index
    rm = rw.robot
    info = rm.info
    skin = robot_skin(
        r,
        info.link_names,
        base_dir=scn.base_dir,
        source=scn.source,
        i=i,
        model=rm.model,
        seed=scn.seed * 1009 + i,
        sensor_model=scn.sensor_model.kind,
    )
    qdot_max = (
        np.asarray(r.limits.qdot_max, float) if r.limits.qdot_max is not None else rm.qdot_max
    )
    if qdot_max.shape != (info.n,):
        raise InvalidFile(scn.source, f"robot[{i}].limits.qdot_max", f"expected {info.n} values")
    name = controller or r.controller
    try:
        ctl = SkinController(
            rm,
            skin,
            name,
            params=r.params,
            task=r.task,
            limits=Limits(qdot_max=qdot_max, q_min=info.q_min, q_max=info.q_max),
            dt=scn.t_s,
            health=r.health.params(),
        )
    except InvalidName as err:
        if err.kind == "controller":
            raise
        raise InvalidFile(scn.source, f"robot[{i}]", str(err)) from None
    except SpringskinError as err:
        raise param_error(scn.source, f"robot[{i}] ({r.name!r}).params", err) from None
    kin, frame = ctl.kin, ctl.frame
    q0 = world.data.qpos[rw.qpos_adr].copy()
    pts = np.asarray(r.path.points, float)
    if r.initial_ik and r.task != "planar":
        q0, miss = arm_start(kin, q0, pts[0], frame)
        missed = ik_miss(f"robot[{i}] ({r.name!r})", pts[0], miss, scn.goal_tolerance)
        if missed is not None:
            raise InvalidFile(scn.source, *missed)
        world.data.qpos[rw.qpos_adr] = q0
        world.data.ctrl[rw.act_pos] = q0
        mujoco.mj_forward(world.model, world.data)
    fp = kin.frame_pose(q0, frame)
    if pts.shape[1] == 2:  # a planar path runs at the controlled point's initial height
        pts = np.column_stack([pts, np.full(len(pts), fp.pos[2])])
    path = PolylineTrajectory(
        pts,
        speed=r.path.speed,
        durations=None if r.path.durations is None else np.asarray(r.path.durations),
        start_time=r.path.start_time,
    )
    if r.path.euler_deg is not None:
        quat = np.zeros(4)
        mujoco.mju_euler2Quat(quat, np.deg2rad(np.asarray(r.path.euler_deg)), "xyz")
        R_d = np.zeros(9)
        mujoco.mju_quat2Mat(R_d, quat)
        R_d = R_d.reshape(3, 3)
    else:
        R_d = fp.R.copy()
    ctl.hold_orientation(R_d)
    sensors = make_sensors(scn, world, rw, skin)
    make_memory(scn, r, i, ctl, sensors, memory)
    switches = []
    for j, sw in enumerate(r.sensor_switch):
        if sw.sensor not in skin.names:
            raise InvalidFile(
                scn.source,
                f"robot[{i}].sensor_switch[{j}].sensor",
                f"unknown sensor {sw.sensor!r}; valid: {', '.join(skin.names)}",
            )
        switches.append((skin.names.index(sw.sensor), sw.off_within, np.asarray(sw.of)))
    rng = np.asarray(skin.range, float)
    margin = None
    if scn.sensor_model.latency_margin:  # [sensor-model hook] the latency-aware margin
        from springskin.control.latency import LatencyMargin

        margin = LatencyMargin(scn.sensor_model.margin_max, scn.sensor_model.obstacle_speed)
    warn_self_seen_at_rest(world, rw, ctl, sensors, skin, q0)
    return RobotRun(
        margin=margin,
        range_cut=None if np.all(rng == rng.max()) else rng,
        world=rw,
        ctl=ctl,
        path=path,
        sensors=sensors,
        switches=switches,
        R_d=R_d,
        z_planar=float(fp.pos[2]),
    )


def memory_on(scn: Scenario, r: RobotSpec, override: bool | None = None) -> bool:
    """Whether a robot's memory runs.

    The override when given, else the robot's ``memory.enabled``, else whether any of its
    sensors is a time-of-flight model.
    """
    if override is not None:
        return bool(override)
    if r.memory.enabled is not None:
        return bool(r.memory.enabled)
    sm = scn.sensor_model
    kinds = [sm.kind] + [g.kind for g in (getattr(sm, "group", None) or [])]
    return any(k != "ideal" for k in kinds)


def with_memory(scn: Scenario, on: bool | None) -> Scenario:
    """A copy of a scenario with every robot's memory turned on or off (None: unchanged)."""
    if on is None:
        return scn
    robots = [
        r.model_copy(update={"memory": r.memory.model_copy(update={"enabled": bool(on)})})
        for r in scn.robot
    ]
    return scn.model_copy(update={"robot": robots})


def with_skin(scn: Scenario, skin: str | None) -> Scenario:
    """A copy of a scenario with every robot on another skin (None: unchanged).

    The robots' ``skin_params``, ``skin_per_link`` and sensor switches stay, so the case's
    springs apply to the new skin's sensors (a switched sensor must be in it). A link that the
    scenario's own skin leaves bare and its ``skin_per_link`` does not name takes the springs
    of the nearest link it names along the chain towards the tip (the youBot's wrist those of
    the gripper, its shoulder those of arm link 2), else towards the base, else the common
    ``skin_params`` (:func:`inherited_link`). A skin file that exists from the working folder
    is taken from there, not from the scenario's folder.

    Raises:
        InvalidName: neither a preset, nor an existing file, nor ``auto:N``.
    """
    if skin is None:
        return scn
    from springskin.robot.skin import PRESET_NAMES

    p = Path(skin)
    if skin not in PRESET_NAMES and not parse_auto_safe(skin):
        if not p.is_file():
            raise InvalidName("skin preset or file", skin, PRESET_NAMES + ("auto:N",))
        skin = str(p.resolve())
    robots = []
    for i, r in enumerate(scn.robot):
        rm = resolve_robot(r.model, base_dir=scn.base_dir)
        links = rm.info.link_names
        seed = scn.seed * 1009 + i
        kind = scn.sensor_model.kind
        old = resolve_skin(r.skin, rm.model, links, base_dir=scn.base_dir, seed=seed)
        new = resolve_skin(skin, rm.model, links, seed=seed, zones=zones_of(kind))
        per_link = {k: dict(v) for k, v in (r.skin_per_link or {}).items()}
        named = set(per_link)
        for link in dict.fromkeys(new.links):
            if link in named or link in old.links:
                continue
            src = inherited_link(rm.model, link, named)
            if src is not None:
                per_link[link] = dict(per_link[src])
        robots.append(r.model_copy(update={"skin": skin, "skin_per_link": per_link}))
    return scn.model_copy(update={"robot": robots})


def inherited_link(model: mujoco.MjModel, link: str, named: set[str]) -> str | None:
    """The link of ``named`` whose springs a bare ``link`` takes, None for the common ones.

    The nearest one among its descendants (breadth first, in body order), else the nearest
    among its ancestors.
    """
    bid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, link)
    if bid < 0:
        return None
    frontier = [bid]
    while frontier:
        children = [
            b for b in range(model.nbody) if b != 0 and int(model.body_parentid[b]) in frontier
        ]
        for b in children:
            if model.body(b).name in named:
                return model.body(b).name
        frontier = [b for b in children if b not in frontier]
    b = int(model.body_parentid[bid])
    while b > 0:
        if model.body(b).name in named:
            return model.body(b).name
        b = int(model.body_parentid[b])
    return None


def make_memory(
    scn: Scenario,
    r: RobotSpec,
    i: int,
    ctl: SkinController,
    sensors: SensorSystem,
    override: bool | None,
) -> None:
    """Give a robot's controller its memory when it runs (zone sensors only).

    Raises:
        InvalidFile: bad memory parameters (names ``robot[i].memory``).
    """
    if not memory_on(scn, r, override):
        return
    geometry = sensors.memory_geometry()
    if geometry is None:  # ideal sensors: no zones to remember
        return
    from springskin.control.memory import SkinMemory

    axes, clear, spread, reach, empty = geometry
    reach = np.minimum(reach, np.asarray(ctl.skin.range, float))
    empty = np.minimum(empty, reach)
    spec = r.memory
    try:
        params, springs = memory_params(spec)
        memory = SkinMemory(axes, clear, spread, reach, params, empty_reach=empty)
        own = scn.sensor_model.self_sensing if spec.self_springs is None else spec.self_springs
        ctl.use_memory(memory, springs, self_springs=bool(own))
    except SpringskinError as err:
        raise InvalidFile(scn.source, f"robot[{i}].memory", str(err)) from None


def memory_params(spec: MemorySpec) -> tuple[MemoryParams, tuple[float, float] | None]:
    """The :class:`~springskin.control.memory.MemoryParams` of a ``[robot.memory]`` section.

    Returns:
        ``(params, springs)``: the parameters, and ``(threshold, rest_length)`` [m] of every
        virtual spring (None: from the skin).

    Raises:
        InvalidParameter: a bad parameter.
    """
    from springskin.control.memory import MemoryParams

    params = MemoryParams(
        retention_s=spec.retention_s,
        capacity=spec.capacity,
        merge_radius=spec.merge_radius,
        clear_margin=spec.clear_margin,
        obstacle_speed=spec.obstacle_speed,
        inflate_max=spec.inflate_max,
        spread=spec.spread,
        speed_max=spec.speed_max,
        speed_window_s=spec.speed_window_s,
        speed_band=spec.speed_band,
        speed_band_rel=spec.speed_band_rel,
        approach_speed=spec.approach_speed,
        approach_max=spec.approach_max,
        track_radius=spec.track_radius,
    )
    springs = None if spec.threshold is None else (spec.threshold, spec.rest_length)
    return params, springs
