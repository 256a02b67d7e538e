"""Scenario files: the robots, their skins, controllers and paths, the obstacles, the sensors.

A scenario is a TOML file validated by the pydantic models below; every error names the file,
the field path and what was expected. The shipped case studies live in
``springskin/scenarios/*.toml`` and are the best examples of the format::

    name = "case1"
    story = "One robot, one obstacle"
    t_s = 0.001            # control period [s]
    duration = 20.0        # [s]
    physics_dt = 0.001     # physics timestep [s], <= t_s and dividing it
    seed = 0
    mode = "dynamic"       # or "kinematic"

    [sensor_model]         # simulated proximity sensors (range per sensor comes from the skin)
    kind = "ideal"         # or a time-of-flight model: "vl53l1x", "vl53l5cx-4x4", ...
    fov_deg = 180.0
    noise_std = 0.0
    dropout = 0.0
    self_sensing = true

    [[robot]]
    name = "youbot"
    skin = "base8"         # a preset or a path relative to this file
    initial_q = [0, 0, 0, 0, 0, 0, 0, 0]
    controller = "nsb-arctan"
    task = "planar"        # "planar" (base x, y), "position" (end effector), "pose"
    [robot.params]
    gamma_o = 1.0
    gamma_g = 2.0
    [robot.path]
    points = [[0, 0], [5, 5]]
    speed = 0.3

    [[obstacle]]
    name = "ball"
    type = "sphere"
    size = [0.15]
    pos = [2.5, 2.9, 0.15]
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field, replace
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    PrivateAttr,
    ValidationError,
    field_validator,
    model_validator,
)

from springskin.errors import InvalidFile, InvalidName, file_error, in_file_order
from springskin.robot.skin import read_toml, schema_problems

if TYPE_CHECKING:
    from springskin.control.health import HealthParams

__all__ = [
    "Scenario",
    "StrictModel",
    "FromFile",
    "RobotSpec",
    "PathSpec",
    "ObstacleSpec",
    "MotionSpec",
    "TableSpec",
    "SensorModelSpec",
    "SensorGroupSpec",
    "SensorSwitch",
    "MemorySpec",
    "CompareSpec",
    "ENTRY_LISTS",
    "FileCheck",
    "check_file",
    "load_scenario",
    "parse_scenario",
    "path_time_problems",
    "shipped_scenarios",
    "resolve_scenario",
]

Vec2 = tuple[float, float]
Vec3 = tuple[float, float, float]


class StrictModel(BaseModel):
    """A frozen model that refuses unknown fields: the base of every file springskin reads."""

    model_config = ConfigDict(extra="forbid", frozen=True)


_Strict = StrictModel


class FromFile(StrictModel):
    """A model read from a file: the file (for messages) and the folder of its relative paths.

    The loader sets both after validation; ``source`` defaults to a placeholder name.
    """

    _source: str = PrivateAttr(default="(inline)")
    _base_dir: Path = PrivateAttr(default=Path("."))

    @property
    def source(self) -> str:
        """Where the model was read from (for messages)."""
        return self._source

    @property
    def base_dir(self) -> Path:
        """Folder that relative paths in the file (skins, robot files) are resolved against."""
        return self._base_dir


def _finite(value: Any) -> Any:
    """Reject NaN and inf anywhere in a number or nested list of numbers."""
    if isinstance(value, float) and not math.isfinite(value):
        raise ValueError("expected a finite number")
    if isinstance(value, list | tuple):
        for v in value:
            _finite(v)
    return value


class MotionSpec(_Strict):
    """Motion of an obstacle along waypoints at a constant speed.

    The obstacle starts at its ``pos``, then visits the waypoints in order. ``loop`` returns to
    ``pos`` and repeats; otherwise it stops at the last waypoint.
    """

    waypoints: list[Vec3] = Field(
        min_length=1, description="points visited after ``pos``, in order, world frame [m]"
    )
    speed: float = Field(gt=0, description="constant speed along the segments [m/s]")
    loop: bool = Field(
        default=False,
        description="after the last waypoint, go back to ``pos`` and repeat; else stop there",
    )
    start_time: float = Field(default=0.0, ge=0, description="when the motion starts [s]")

    _check = field_validator("waypoints", "speed", mode="after")(_finite)


class ObstacleSpec(_Strict):
    """One primitive obstacle (MuJoCo size conventions).

    ``size``: sphere [radius]; box [half x, half y, half z]; cylinder and capsule [radius,
    half-length]; plane [half x, half y] (an infinite half-space z < 0 in its frame for sensing
    and contacts; give ``euler`` to make a wall).
    """

    name: str = Field(min_length=1, description="unique among obstacles and tables")
    type: Literal["sphere", "box", "cylinder", "capsule", "plane"] = Field(
        description="the primitive's shape"
    )
    size: list[float] = Field(
        min_length=1,
        max_length=3,
        description="MuJoCo's size convention [m]: sphere [radius]; box [half x, half y, "
        "half z] (half-extents); cylinder and capsule [radius, half-length]; plane [half x, "
        "half y]",
    )
    pos: Vec3 = Field(description="centre in the world frame [m] (z up; the floor is z = 0)")
    euler: Vec3 = Field(
        default=(0.0, 0.0, 0.0),
        description="orientation as x-y-z Euler angles [deg]; a cylinder's or capsule's axis "
        "is its local z",
    )
    rgba: tuple[float, float, float, float] = Field(
        default=(0.35, 0.55, 0.85, 1.0), description="colour, red green blue alpha in [0, 1]"
    )
    motion: MotionSpec | None = Field(
        default=None, description="make it move along waypoints (see [obstacle.motion])"
    )
    kind: Literal["obstacle", "person", "furniture", "target"] = Field(
        default="obstacle",
        description="what it is: ``target`` is the object to reach (drawn, not sensed, and "
        "touching it is no collision); the others are sensed and collided with alike and "
        "only label it in figures",
    )
    allow_start_overlap: bool = Field(
        default=False,
        description="let the obstacle overlap a robot at t = 0 (refused otherwise)",
    )

    _check = field_validator("size", "pos", "euler", mode="after")(_finite)

    @model_validator(mode="after")
    def _sizes(self) -> ObstacleSpec:
        need = {"sphere": 1, "box": 3, "cylinder": 2, "capsule": 2, "plane": 2}[self.type]
        if len(self.size) != need:
            raise ValueError(f"a {self.type} needs {need} size value(s), got {len(self.size)}")
        if any(s <= 0 for s in self.size):
            raise ValueError("sizes must be positive")
        if self.type == "plane" and self.motion is not None:
            raise ValueError("a plane cannot move")
        return self


class TableSpec(_Strict):
    """A table: a box top on four cylinder legs, standing on the floor."""

    name: str = Field(min_length=1, description="unique among obstacles and tables")
    pos: Vec2 = Field(description="centre of the top in x, y [m]")
    top: Vec2 = Field(description="top length and width (full sizes, not half) [m]")
    height: float = Field(gt=0, description="height of the top surface above the floor [m]")
    thickness: float = Field(default=0.02, gt=0, description="thickness of the top [m]")
    leg_radius: float = Field(default=0.02, gt=0, description="radius of the four legs [m]")
    yaw_deg: float = Field(default=0.0, description="rotation about the vertical [deg]")
    rgba: tuple[float, float, float, float] = Field(
        default=(0.6, 0.45, 0.3, 1.0), description="colour, red green blue alpha in [0, 1]"
    )
    allow_start_overlap: bool = Field(
        default=False,
        description="let the table overlap a robot at t = 0 (refused otherwise)",
    )

    _check = field_validator("pos", "top", "height", mode="after")(_finite)

    @model_validator(mode="after")
    def _fits(self) -> TableSpec:
        if self.thickness >= self.height:
            raise ValueError("thickness must be smaller than height")
        if min(self.top) <= 4 * self.leg_radius:
            raise ValueError("the top must be wider than its legs")
        return self


class PathSpec(_Strict):
    """The desired path of the controlled point.

    The point starts at ``points[0]`` and moves through the others along straight segments at
    ``speed`` (or taking ``durations[i]`` for segment i), then stays at the last point. One point
    is a still target. Points are 2-D (x, y) for a planar task, 3-D otherwise.
    """

    points: list[list[float]] = Field(
        min_length=1,
        description="waypoints of the controlled point, world frame [m]: [x, y] for a planar "
        "task (the base centre), [x, y, z] otherwise (the end effector)",
    )
    speed: float | None = Field(
        default=None, gt=0, description="constant speed along the segments [m/s]"
    )
    durations: list[float] | None = Field(
        default=None, description="time of each segment instead of a speed [s]"
    )
    start_time: float = Field(
        default=0.0, ge=0, description="the path waits at points[0] until then [s]"
    )
    euler_deg: Vec3 | None = Field(
        default=None,
        description="desired orientation (pose task), x-y-z Euler angles [deg]; default: the "
        "initial one",
    )

    _check = field_validator("points", "speed", "durations", mode="after")(_finite)

    @model_validator(mode="after")
    def _timing(self) -> PathSpec:
        first = len(self.points[0])
        for i, p in enumerate(self.points):
            if len(p) not in (2, 3):
                raise ValueError(
                    f"points[{i}] = {p} has {len(p)} coordinate(s); expected 2 (planar: x, y) "
                    "or 3 (x, y, z)"
                )
            if len(p) != first:
                raise ValueError(
                    f"points[{i}] = {p} has {len(p)} coordinates but points[0] has {first}; "
                    "every point needs the same number"
                )
        segs = len(self.points) - 1
        if segs and (self.speed is None) == (self.durations is None):
            raise ValueError("give exactly one of speed or durations for a path of segments")
        if self.durations is not None:
            if len(self.durations) != segs:
                raise ValueError(f"expected {segs} durations (one per segment)")
            if any(d <= 0 for d in self.durations):
                raise ValueError("durations must be positive")
        return self

    def end_time(self) -> float:
        """When the path reaches its last point: ``start_time`` plus every segment's time [s].

        A single point (a still target) ends at ``start_time``.
        """
        if self.durations is not None:
            return self.start_time + float(sum(self.durations))
        if len(self.points) < 2 or self.speed is None:
            return self.start_time
        return self.start_time + self.length() / self.speed

    def goal(self, height: float) -> tuple[float, float, float]:
        """The path's last point in 3-D [m]; a 2-D path runs at ``height`` (the planned z)."""
        p = [float(v) for v in self.points[-1]]
        return (p[0], p[1], p[2] if len(p) == 3 else float(height))

    def length(self) -> float:
        """The path's length along its segments [m]."""
        pairs = zip(self.points[:-1], self.points[1:], strict=True)
        return float(sum(math.dist(a, b) for a, b in pairs))


class SensorSwitch(_Strict):
    """Switch a sensor off while the controlled point is within ``off_within`` of a point.

    Case 5 of the thesis turns the end-effector sensor off within 5 cm of the ball.
    """

    sensor: str = Field(description="the sensor's name in the skin")
    off_within: float = Field(gt=0, description="radius around ``of`` [m]")
    of: Vec3 = Field(description="the point, world frame [m]")


class LimitsSpec(_Strict):
    """Joint velocity limits [m/s, rad/s]: the youBot's defaults unless given."""

    qdot_max: list[float] | None = Field(
        default=None,
        description="one speed limit per joint, in initial_q's order [m/s for the base's x "
        "and y, rad/s for the others]; default: the robot's (youbot: 0.8, 0.8, 1.0, then 1.5 "
        "on the arm)",
    )

    _check = field_validator("qdot_max", mode="after")(_finite)


class MemorySpec(_Strict):
    """The skin's short-term memory of zone returns and the whole-body springs it feeds."""

    enabled: bool | None = Field(
        default=None,
        description="remember zone returns and spring every collision geom from them; default: "
        "on with a time-of-flight sensor model, off with ideal sensors",
    )
    retention_s: float = Field(default=3.0, ge=0, description="forget a point unseen this long [s]")
    capacity: int = Field(default=512, ge=2, le=65536, description="the most points kept")
    merge_radius: float = Field(
        default=0.02, ge=0, description="a return this close to a point refreshes it [m]"
    )
    clear_margin: float = Field(
        default=0.02, ge=0, description="a ray clears a point it reached this far beyond [m]"
    )
    obstacle_speed: float = Field(
        default=0.0, ge=0, description="assumed obstacle speed bound: points grow with age [m/s]"
    )
    inflate_max: float = Field(default=0.1, ge=0, description="the most a point grows with age [m]")
    spread: bool = Field(
        default=False, description="give each point the radius of its zone's cone at its distance"
    )
    speed_max: float = Field(
        default=0.0,
        ge=0,
        description="tell approaching obstacles apart: the fastest closing speed a zone's "
        "returns are credited with; 0: off (see docs/memory.md) [m/s]",
    )
    speed_window_s: float = Field(
        default=0.2, ge=0, description="time between the two frames that give a closing speed [s]"
    )
    speed_band: float = Field(
        default=0.03,
        ge=0,
        description="a return is an approach when this much inside what the earlier frame saw "
        "free, plus speed_band_rel x its distance [m]",
    )
    speed_band_rel: float = Field(
        default=0.03, ge=0, description="the approach band's growth with distance [m/m]"
    )
    approach_speed: float = Field(
        default=0.3,
        ge=0,
        description="a point seen approaching grows with age at its closing speed, at least this "
        "[m/s]",
    )
    approach_max: float = Field(
        default=0.6, ge=0, description="the most an approaching point grows with age [m]"
    )
    track_radius: float = Field(
        default=0.3,
        ge=0,
        description="points within this of a return seen approaching approach too (one moving "
        "obstacle) [m]",
    )
    self_springs: bool | None = Field(
        default=None,
        description="also spring each geom from the robot's own geoms more than two jointed "
        "links away (the self-mask hides them from the skin); default: as "
        "sensor_model.self_sensing",
    )
    threshold: float | None = Field(
        default=None, ge=0, description="f of every virtual spring [m]; default: from the skin"
    )
    rest_length: float | None = Field(
        default=None, ge=0, description="r of every virtual spring [m]; default: from the skin"
    )

    @model_validator(mode="after")
    def _springs(self) -> MemorySpec:
        if (self.threshold is None) != (self.rest_length is None):
            raise ValueError("give both threshold and rest_length, or neither")
        if self.threshold is not None and self.threshold > self.rest_length:
            raise ValueError("threshold must not exceed rest_length")
        return self


class HealthSpec(_Strict):
    """The skin's health checks (:mod:`springskin.control.health`)."""

    enabled: bool = Field(
        default=False,
        description="check readings before the law: stale ages, stuck sensors, ghosts, a "
        "blind side",
    )
    max_age_s: float = Field(default=0.25, gt=0, le=100, description="older readings fail [s]")
    stuck_motion_m: float = Field(
        default=0.05,
        gt=0,
        le=10,
        description="own motion calling an unchanged reading stuck [m]",
    )
    ghost_jump_m: float = Field(
        default=0.25, gt=0, le=10, description="a reading this much nearer is held [m]"
    )
    ghost_frames: int = Field(
        default=3,
        ge=2,
        le=100,
        description="frames in a row (the jump's included) that must agree before a near jump "
        "is taken (2: a single-frame hold)",
    )
    ghost_hold_s: float = Field(
        default=0.05, gt=0, le=10, description="the longest a near jump is held [s]"
    )
    empty: bool = Field(
        default=True,
        description='check a sensor\'s "nothing seen" against what the skin saw in its cone '
        "(needs the memory)",
    )
    empty_frames: int = Field(
        default=3,
        ge=1,
        le=1000,
        description='contradicted frames in a row that fail a sensor as stuck at "nothing"',
    )
    empty_confirm_s: float = Field(
        default=0.1, gt=0, le=10, description="how recent a contradicting return must be [s]"
    )
    empty_speed: float = Field(
        default=0.5,
        gt=0,
        le=100,
        description="the obstacle speed bound of that check: a return seen e ago may have "
        "moved this times e [m/s]",
    )
    blind_after_s: float = Field(
        default=0.1, gt=0, le=1e6, description="a sensor failed this long guards its side [s]"
    )

    def params(self) -> HealthParams | None:
        """The :class:`~springskin.control.health.HealthParams`, or None when off."""
        if not self.enabled:
            return None
        from springskin.control.health import HealthParams

        return HealthParams(
            max_age_s=self.max_age_s,
            stuck_motion_m=self.stuck_motion_m,
            ghost_jump_m=self.ghost_jump_m,
            ghost_frames=self.ghost_frames,
            ghost_hold_s=self.ghost_hold_s,
            empty=self.empty,
            empty_frames=self.empty_frames,
            empty_confirm_s=self.empty_confirm_s,
            empty_speed=self.empty_speed,
            blind_after_s=self.blind_after_s,
        )


#: The fields of a sensor that ``skin_params`` and ``skin_per_link`` may override.
SkinOverride = Literal["rest_length", "threshold", "range", "enabled"]


class RobotSpec(_Strict):
    """One robot with its skin, controller and path."""

    name: str = Field(
        default="youbot",
        min_length=1,
        pattern=r"^[A-Za-z0-9_\-]+$",
        description="unique among robots; letters, digits, _ and -",
    )
    model: str = Field(
        default="youbot",
        description="the robot: a shipped one (youbot, panda, panda-mobile) or an MJCF/URDF "
        "path relative to this file",
    )
    frame: str | None = Field(
        default=None,
        description="the controlled site or body; default: the robot's end effector (its base "
        "centre for a planar task)",
    )
    packages: dict[str, str] = Field(
        default_factory=dict,
        description="ROS package name -> folder (relative to this file) for a URDF's "
        "package:// mesh URIs; ROS_PACKAGE_PATH, AMENT_PREFIX_PATH and the folders above the "
        "robot file are searched too (docs/robots.md)",
    )
    joints: list[str] | None = Field(
        default=None,
        description="the joints to drive, by name; the others are held (at 'locked', else 0); "
        "default: every joint but mimic joints",
    )
    locked: dict[str, float] = Field(
        default_factory=dict,
        description="joint -> position [m, rad] of a joint that is not driven",
    )
    base: Literal["fixed", "planar"] = Field(
        default="fixed",
        description="planar: give a fixed-base URDF an omnidirectional base (joints base_x, "
        "base_y, base_yaw)",
    )
    skin: str = Field(
        default="base8",
        description="sensor skin: a preset (base8, base_arm16, full17, tof87), a skin TOML file "
        "relative to this file, or auto:N (N sensors laid out automatically)",
    )
    skin_params: dict[SkinOverride, float | bool] = Field(
        default_factory=dict,
        description="override for every sensor: rest_length r_k [m], threshold f_k [m], "
        "range f_s [m], enabled; f_k <= r_k <= f_s must hold",
    )
    skin_per_link: dict[str, dict[SkinOverride, float | bool]] = Field(
        default_factory=dict,
        description="the same overrides per link name, applied after skin_params",
    )
    initial_q: list[float] | None = Field(
        default=None,
        description="initial joint values in the model's joint order, driven joints only "
        "(not locked or mimic ones); youbot: base_x [m], base_y [m], base_yaw [rad], "
        "arm_joint_1..5 [rad]; default: all zero",
    )
    allow_outside_limits: bool = Field(
        default=False,
        description="accept an initial_q outside the joint limits (refused otherwise)",
    )
    initial_ik: bool = Field(
        default=False,
        description="move the arm (not the base) so the controlled point starts on the path "
        "(refused when it stops farther than goal_tolerance from path.points[0])",
    )
    allow_unfinished_path: bool = Field(
        default=False,
        description="run a path that needs longer than the scenario's duration (refused "
        "otherwise); the verdict then reports the goal not reached in time",
    )
    controller: str = Field(
        default="nsb-linear",
        description="nsb-linear, nsb-arctan, nsb-crisp, apf or qp-damper (`springskin "
        "schema` lists each one's parameters)",
    )
    task: Literal["planar", "position", "pose"] = Field(
        default="position",
        description="what follows the path: planar (base centre x, y), position (end "
        "effector x, y, z), pose (end-effector position and orientation)",
    )
    params: dict[str, float | list[float]] = Field(
        default_factory=dict,
        description="controller parameters: gamma_o [1/s] (avoidance gain, default 1), "
        "gamma_g [1/s] (path gain, default 2), K [1/m] (nsb-arctan steepness, default 50), "
        "eps [m] (nsb-linear half-width, default 0.08), and each controller's own (some take "
        "a list, one value per joint)",
    )
    limits: LimitsSpec = Field(default=LimitsSpec(), description="joint speed limits")
    path: PathSpec = Field(description="the desired path of the controlled point")
    sensor_switch: list[SensorSwitch] = Field(
        default_factory=list, description="sensors switched off near a point"
    )
    memory: MemorySpec = Field(default=MemorySpec(), description="the skin's short-term memory")
    health: HealthSpec = Field(default=HealthSpec(), description="the skin's health checks")

    _check = field_validator("initial_q", "params", mode="after")(_finite)

    @model_validator(mode="after")
    def _dims(self) -> RobotSpec:
        dim = len(self.path.points[0])
        if self.task == "planar" and dim != 2:
            raise ValueError("a planar task needs 2-D path points (x, y)")
        if self.task != "planar" and dim != 3:
            raise ValueError(f"a {self.task} task needs 3-D path points (x, y, z)")
        return self


SensorKind = Literal["ideal", "vl53l1x", "vl53l5cx-4x4", "vl53l5cx-8x8", "vl53l7cx-8x8"]


class SensorGroupSpec(_Strict):
    """Sensors picked by link or name that get their own sensor model.

    The models are those of :mod:`springskin.sensing.tof`; the overrides as in
    :class:`SensorModelSpec`.
    """

    links: list[str] = Field(default_factory=list, description="links whose sensors it picks")
    sensors: list[str] = Field(default_factory=list, description="sensors it picks, by name")
    kind: SensorKind = Field(description="their time-of-flight model (or ideal)")
    rate_hz: float | None = Field(default=None, gt=0, le=10000, description="rate [Hz]")
    latency_s: float | None = Field(
        default=None, ge=0, le=10, description="measurement to reading [s]"
    )
    noise: float | None = Field(default=None, ge=0, le=1, description="noise at 0 m [m]")
    noise_rel: float | None = Field(
        default=None, ge=0, le=1, description="its growth with distance [m/m]"
    )
    dropout: float | None = Field(
        default=None, ge=0, le=1, description="probability a zone fails, per frame"
    )
    rays_per_zone: int | None = Field(
        default=None, ge=1, le=1024, description="rays cast per zone (a square)"
    )
    timeout_s: float | None = Field(
        default=None, gt=0, le=100, description="older readings fail [s]"
    )
    self_mask: bool | None = Field(default=None, description="drop rays that hit the robot")
    clock_spread: float | None = Field(
        default=None, ge=0, le=0.2, description="spread of the sensors' rates [1]"
    )
    clock_drift: float | None = Field(
        default=None, ge=0, le=0.2, description="wander of each frame period [1]"
    )
    bus_size: int | None = Field(default=None, ge=1, le=64, description="sensors sharing a bus")
    read_s: float | None = Field(
        default=None, ge=0, le=1, description="the bus's read of one result [s]"
    )
    bias: float | None = Field(default=None, ge=-1, le=1, description="range bias at 0 m [m]")
    bias_rel: float | None = Field(
        default=None, ge=-1, le=1, description="its growth, white target [m/m]"
    )
    bias_dark: float | None = Field(
        default=None, ge=-1, le=1, description="more growth towards black [m/m]"
    )
    target_reflectance: float | None = Field(
        default=None, gt=0, le=1, description="the targets' reflectance"
    )

    _check = field_validator("rate_hz", "latency_s", "noise", "timeout_s", mode="after")(_finite)

    @model_validator(mode="after")
    def _picks(self) -> SensorGroupSpec:
        if not self.links and not self.sensors:
            raise ValueError("a sensor group needs links or sensors")
        if self.rays_per_zone is not None and math.isqrt(self.rays_per_zone) ** 2 != (
            self.rays_per_zone
        ):
            raise ValueError("rays_per_zone must be a square number (1, 4, 9, 16, ...)")
        return self


FaultKind = Literal["stuck", "dead", "empty", "ghost", "sunlight", "clock", "bias"]


class FaultSpec(_Strict):
    """A sensor fault put into the simulated readings (:mod:`springskin.sensing.faults`).

    ``kind``: ``stuck`` (repeats ``value_m``, or its reading at ``start_s``), ``dead`` (no
    reading), ``empty`` (stuck at "nothing seen": no target on any zone), ``ghost`` (a near
    reading ``value_m`` that is not there, ``rate_hz`` ghosts a second, each ``frames`` frames
    in a row), ``sunlight`` (frames fail with probability ``invalid``, else get ``noise_m`` and
    ghosts with probability ``ghost`` up to ``value_m``), ``clock`` (stamps fall behind by
    ``drift`` times the time since ``start_s`` plus ``jump_s``), ``bias`` (``bias_m`` on every
    distance). It picks sensors by ``links`` or ``sensors`` (names).
    """

    kind: FaultKind = Field(description="stuck, dead, empty, ghost, sunlight, clock or bias")
    links: list[str] = Field(default_factory=list, description="links whose sensors it hits")
    sensors: list[str] = Field(default_factory=list, description="sensors it hits, by name")
    start_s: float = Field(default=0.0, ge=0, le=1e6, description="when it starts [s]")
    duration_s: float | None = Field(
        default=None, gt=0, le=1e6, description="how long it lasts; to the end when unset [s]"
    )
    value_m: float | None = Field(
        default=None,
        ge=0,
        le=100,
        description="stuck: the value (unset: its reading at start_s); ghost: its distance "
        "(0.05 unset); sunlight: the farthest ghost (0.3 unset) [m]",
    )
    rate_hz: float | None = Field(
        default=None, ge=0, le=10000, description="ghost: ghosts per second (2 unset) [1/s]"
    )
    frames: int | None = Field(
        default=None, ge=1, le=1000, description="ghost: frames in a row per ghost (1 unset)"
    )
    invalid: float | None = Field(
        default=None, ge=0, le=1, description="sunlight: probability a frame fails (0.5 unset)"
    )
    noise_m: float | None = Field(
        default=None, ge=0, le=1, description="sunlight: noise on the distances (0.05 unset) [m]"
    )
    ghost: float | None = Field(
        default=None,
        ge=0,
        le=1,
        description="sunlight: probability of a ghost per frame (0.2 unset)",
    )
    drift: float | None = Field(
        default=None,
        ge=-1,
        le=1,
        description="clock: how fast the stamps fall behind (0 unset) [s/s]",
    )
    jump_s: float | None = Field(
        default=None, ge=-10, le=10, description="clock: a step of the stamps (0 unset) [s]"
    )
    bias_m: float | None = Field(
        default=None, ge=-1, le=1, description="bias: the range offset (0 unset) [m]"
    )

    _check = field_validator("start_s", "duration_s", "value_m", mode="after")(_finite)

    @model_validator(mode="after")
    def _picks(self) -> FaultSpec:
        if not self.links and not self.sensors:
            raise ValueError("a fault needs links or sensors")
        own = {
            "stuck": {"value_m"},
            "dead": set(),
            "empty": set(),
            "ghost": {"value_m", "rate_hz", "frames"},
            "sunlight": {"value_m", "invalid", "noise_m", "ghost"},
            "clock": {"drift", "jump_s"},
            "bias": {"bias_m"},
        }[self.kind]
        params = {"value_m", "rate_hz", "frames", "invalid", "noise_m", "ghost", "drift", "jump_s"}
        stray = sorted((self.model_fields_set & (params | {"bias_m"})) - own)
        if stray:
            raise ValueError(
                f"a {self.kind} fault takes no {stray[0]} (it takes "
                f"{', '.join(sorted(own)) or 'no parameter'})"
            )
        return self


class SensorModelSpec(_Strict):
    """The simulated sensors' physics.

    ``kind``: ``ideal`` (the exact nearest point in a cone of ``fov_deg``, every tick, with
    ``noise_std`` and ``dropout``) or a time-of-flight model (:mod:`springskin.sensing.tof`)
    with the overrides ``rate_hz``, ``latency_s``, ``noise`` (σ at zero distance [m]),
    ``noise_rel`` (its growth with distance [m/m]),
    ``dropout`` (per zone and frame), ``rays_per_zone`` (a square number), ``timeout_s``,
    ``self_mask``, the clocks (``clock_spread``, ``clock_drift``), the bus (``bus_size``,
    ``read_s`` [s]) and the bias (``bias`` [m], ``bias_rel``, ``bias_dark`` [m/m],
    ``target_reflectance``); unset overrides keep the model's figures. ``group`` gives sensors
    picked by link or name their own model. ``latency_margin`` turns on the controller's
    latency-aware margin (:mod:`springskin.control.latency`) with ``margin_max`` [m] and
    ``obstacle_speed`` [m/s].
    """

    kind: SensorKind = Field(
        default="ideal",
        description="ideal (exact nearest point in a cone) or a time-of-flight model: "
        "vl53l1x, vl53l5cx-4x4, vl53l5cx-8x8, vl53l7cx-8x8",
    )
    fov_deg: float = Field(
        default=180.0,
        gt=0,
        le=360,
        description="full opening angle of each sensor's cone around its normal; 360: "
        "omnidirectional [deg]",
    )
    noise_std: float = Field(
        default=0.0, ge=0, description="standard deviation of Gaussian distance noise [m]"
    )
    dropout: float = Field(
        default=0.0, ge=0, le=1, description="probability that a reading fails, per reading"
    )
    self_sensing: bool = Field(
        default=True,
        description="sensors also see the robot's own links (beyond the two nearest in the chain)",
    )
    rate_hz: float | None = Field(
        default=None, gt=0, le=10000, description="time-of-flight: measurement rate [Hz]"
    )
    latency_s: float | None = Field(
        default=None, ge=0, le=10, description="time-of-flight: measurement to reading [s]"
    )
    noise: float | None = Field(
        default=None, ge=0, le=1, description="time-of-flight: ranging noise at 0 m [m]"
    )
    noise_rel: float | None = Field(
        default=None, ge=0, le=1, description="time-of-flight: its growth with distance [m/m]"
    )
    rays_per_zone: int | None = Field(
        default=None, ge=1, le=1024, description="time-of-flight: rays cast per zone (a square)"
    )
    timeout_s: float | None = Field(
        default=None, gt=0, le=100, description="time-of-flight: older readings fail [s]"
    )
    self_mask: bool | None = Field(
        default=None, description="time-of-flight: drop rays that hit the robot's own links"
    )
    clock_spread: float | None = Field(
        default=None, ge=0, le=0.2, description="time-of-flight: spread of the sensors' rates [1]"
    )
    clock_drift: float | None = Field(
        default=None, ge=0, le=0.2, description="time-of-flight: wander of each frame period [1]"
    )
    bus_size: int | None = Field(
        default=None, ge=1, le=64, description="time-of-flight: sensors sharing one bus"
    )
    read_s: float | None = Field(
        default=None, ge=0, le=1, description="time-of-flight: the bus's read of one result [s]"
    )
    bias: float | None = Field(
        default=None, ge=-1, le=1, description="time-of-flight: range bias at 0 m [m]"
    )
    bias_rel: float | None = Field(
        default=None, ge=-1, le=1, description="time-of-flight: its growth, white target [m/m]"
    )
    bias_dark: float | None = Field(
        default=None, ge=-1, le=1, description="time-of-flight: more growth towards black [m/m]"
    )
    target_reflectance: float | None = Field(
        default=None, gt=0, le=1, description="time-of-flight: the targets' reflectance"
    )
    group: list[SensorGroupSpec] = Field(
        default_factory=list, description="sensors picked by link or name with their own model"
    )
    faults: list[FaultSpec] = Field(
        default_factory=list, description="sensor faults put into the readings"
    )
    latency_margin: bool = Field(
        default=False, description="grow f_k and r_k with closing speed times reading age"
    )
    margin_max: float = Field(
        default=0.3, ge=0, le=5, description="largest latency-aware margin [m]"
    )
    obstacle_speed: float = Field(
        default=0.0, ge=0, le=20, description="obstacle speed the margin assumes [m/s]"
    )

    _check = field_validator("rate_hz", "latency_s", "noise", "timeout_s", mode="after")(_finite)

    @model_validator(mode="after")
    def _square(self) -> SensorModelSpec:
        if self.rays_per_zone is not None and math.isqrt(self.rays_per_zone) ** 2 != (
            self.rays_per_zone
        ):
            raise ValueError("rays_per_zone must be a square number (1, 4, 9, 16, ...)")
        return self


class CompareSpec(_Strict):
    """Controllers that ``springskin run`` also runs on the scene, for the overlay figures."""

    controllers: list[str] = Field(
        default_factory=list,
        description="controller names run on the same scene, overlaid in the figures",
    )
    on_run: bool = Field(
        default=False,
        description="also run them on a plain `springskin run` (else only with --compare)",
    )


class Scenario(FromFile):
    """A whole scenario (validated)."""

    name: str = Field(
        min_length=1,
        description="the run's name in its tables and report (its folder is named after the "
        "file: runs/<file stem>)",
    )
    story: str = Field(default="", description="one sentence: what happens in the scene")
    t_s: float = Field(default=0.001, gt=0, le=0.1, description="control period [s]")
    duration: float = Field(gt=0, le=3600, description="simulated time [s]")
    physics_dt: float | None = Field(
        default=None,
        gt=0,
        description="physics timestep, <= t_s and dividing it; default: t_s [s]",
    )
    seed: int = Field(default=0, ge=0, description="seed of the sensor noise and dropout")
    mode: Literal["dynamic", "kinematic"] = Field(
        default="dynamic",
        description="dynamic: forward dynamics with joint servos; kinematic: commands "
        "integrated exactly (faster, no dynamics)",
    )
    sensor_model: SensorModelSpec = Field(
        default=SensorModelSpec(), description="the simulated sensors' physics"
    )
    robot: list[RobotSpec] = Field(min_length=1, description="one [[robot]] table per robot")
    obstacle: list[ObstacleSpec] = Field(
        default_factory=list, description="one [[obstacle]] table per primitive"
    )
    table: list[TableSpec] = Field(default_factory=list, description="one [[table]] per table")
    floor_size: Vec2 = Field(
        default=(10.0, 10.0), description="half extents of the (visual) floor [m]"
    )
    floor_center: Vec2 = Field(default=(0.0, 0.0), description="centre of the floor [m]")
    compare: CompareSpec = Field(
        default=CompareSpec(), description="controllers compared on the same scene"
    )
    goal_tolerance: float = Field(
        default=0.02,
        gt=0,
        description="final path error under which the run's verdict counts the goal reached [m]",
    )
    figures: list[
        Literal[
            "paths", "paths3d", "energy", "base_velocity", "lambda", "error", "joints", "snapshots"
        ]
    ] = Field(
        default_factory=lambda: ["paths", "energy", "lambda", "error", "joints", "snapshots"],
        description="figures of the report: paths (top view), paths3d (end effector in 3-D), "
        "energy (eps_k per sensor), base_velocity, lambda (task combination value), error "
        "(path error), joints (q over time), snapshots (robot poses)",
    )
    _source: str = PrivateAttr(default="(scenario)")

    @model_validator(mode="after")
    def _consistent(self) -> Scenario:
        dt = self.physics_dt or self.t_s
        if dt > self.t_s * (1 + 1e-9):
            raise ValueError("physics_dt must not exceed t_s")
        ratio = self.t_s / dt
        if abs(ratio - round(ratio)) > 1e-6:
            raise ValueError("t_s must be a whole multiple of physics_dt")
        names = [r.name for r in self.robot]
        if len(set(names)) != len(names):
            raise ValueError("robot names must be unique")
        obs = [o.name for o in self.obstacle] + [t.name for t in self.table]
        if len(set(obs)) != len(obs):
            raise ValueError("obstacle and table names must be unique")
        return self

    @property
    def substeps(self) -> int:
        """Physics steps per control tick."""
        return round(self.t_s / (self.physics_dt or self.t_s))

    @property
    def steps(self) -> int:
        """Control ticks in the run."""
        return int(round(self.duration / self.t_s))


def parse_scenario(data: dict[str, Any], source: str, base_dir: Path | None = None) -> Scenario:
    """Validate a scenario given as a dict: its fields, the names it refers to, its paths' times.

    Every problem is reported at once, in the file's order (:func:`springskin.errors.
    in_file_order`). The checks that need the robot models (joint values, skins, the start)
    are :func:`springskin.sim.loading.scenario_problems`'s.

    Raises:
        InvalidFile: a field is wrong; the message names the file and the field path
            (:class:`~springskin.errors.FileErrors` for several, one line each).
    """
    check = check_file(data, source, base_dir)
    if check.scenario is None or check.problems:  # no scenario comes with its problems
        raise file_error(source, in_file_order(check.problems, data))
    return check.scenario


#: The lists of entries a scenario's checks can keep in part when some entries are wrong.
ENTRY_LISTS = ("robot", "obstacle", "table")


@dataclass(frozen=True)
class FileCheck:
    """A scenario file's own checks: its problems, and the part of it that is valid.

    Attributes:
        problems: ``(field path, message)`` pairs, in the order found.
        scenario: the whole scenario, when its fields are valid (else None).
        part: the valid part: the whole scenario, or one made of the valid top-level fields
            and the valid entries of ``robot``, ``obstacle`` and ``table`` (a robot entry
            without its wrong fields when it is valid so; the rest at their defaults); None
            when even that is not a scenario. The checks that need more than the file (the
            robot models) run on it.
        index: for each list of :data:`ENTRY_LISTS`, the file's index of each entry of
            ``part``.
        invalid: the top-level fields of the file that are wrong or missing.
        dropped: for each robot of ``part`` kept without some of its fields (those wrong,
            left at their defaults), the fields taken out.
    """

    problems: list[tuple[str, str]]
    scenario: Scenario | None
    part: Scenario | None
    index: dict[str, tuple[int, ...]] = field(default_factory=dict)
    invalid: frozenset[str] = frozenset()
    dropped: dict[int, frozenset[str]] = field(default_factory=dict)

    def in_file(self, problems: list[tuple[str, str]]) -> list[tuple[str, str]]:
        """Problems found on :attr:`part`, their entries renumbered as in the file."""
        out = []
        for path, msg in problems:
            m = re.match(r"(robot|obstacle|table)\[(\d+)\]", path)
            if m and m.group(1) in self.index and int(m.group(2)) < len(self.index[m.group(1)]):
                at = self.index[m.group(1)][int(m.group(2))]
                path = f"{m.group(1)}[{at}]{path[m.end() :]}"
            out.append((path, msg))
        return out


def check_file(data: dict[str, Any], source: str, base_dir: Path | None = None) -> FileCheck:
    """A scenario file's own checks: its fields, then the names and the paths' times.

    With wrong fields, the names and times are checked on the valid part
    (:attr:`FileCheck.part`), so one run reports them all.

    Args:
        data: the document.
        source: the file, for messages.
        base_dir: the folder its relative paths are resolved against.
    """
    if not isinstance(data, dict):
        what = f"expected a table of fields, got {type(data).__name__}"
        return FileCheck([("(top level)", what)], None, None)
    try:
        scn = Scenario(**data)
    except ValidationError as err:
        check = _valid_part(data, err, source, base_dir)
        part = check.part
        if part is None:
            return check
        found = name_problems(part)
        if "duration" not in check.invalid:
            found += path_time_problems(part)
        return replace(check, problems=check.problems + check.in_file(found))
    except TypeError as err:  # e.g. a table where a list was expected at the top level
        return FileCheck([("(top level)", str(err))], None, None)
    _place(scn, source, base_dir)
    return FileCheck(name_problems(scn) + path_time_problems(scn), scn, scn)


def _place(scn: Scenario, source: str, base_dir: Path | None) -> None:
    scn._source = source
    scn._base_dir = base_dir or Path(".")


def _valid_part(
    data: dict[str, Any], err: ValidationError, source: str, base_dir: Path | None
) -> FileCheck:
    """The schema's problems and the scenario of the valid part of ``data``."""
    problems = schema_problems(err, data, Scenario)
    bad_keys: set[str] = set()
    bad_items: dict[str, set[int]] = {k: set() for k in ENTRY_LISTS}
    for e in err.errors():
        loc = e["loc"]
        if not loc:  # t_s and physics_dt disagree, or names repeat
            bad_keys.add("physics_dt")
        elif loc[0] in ENTRY_LISTS and len(loc) > 1 and isinstance(loc[1], int):
            bad_items[str(loc[0])].add(loc[1])
        else:
            bad_keys.add(str(loc[0]))
    kept = {k: v for k, v in data.items() if k not in bad_keys}
    index: dict[str, tuple[int, ...]] = {}
    dropped: dict[int, frozenset[str]] = {}
    for k in ENTRY_LISTS:
        if not isinstance(kept.get(k), list):
            continue
        entries = []
        for j, entry in enumerate(kept[k]):
            if j in bad_items[k]:
                fixed = _without_bad_fields(entry, j, err) if k == "robot" else None
                if fixed is None:
                    continue
                entry, gone = fixed
                dropped[len(entries)] = gone
            entries.append((j, entry))
        index[k] = tuple(j for j, _ in entries)
        kept[k] = [entry for _, entry in entries]
    invalid = frozenset(bad_keys | {k for k in ("name", "duration") if k not in kept})
    kept.setdefault("name", "(invalid)")
    kept.setdefault("duration", 3600.0)  # its longest: a placeholder, no path is timed on it
    try:
        part = Scenario(**kept)
    except (ValidationError, TypeError):
        return FileCheck(problems, None, None, index, invalid)
    _place(part, source, base_dir)
    return FileCheck(problems, None, part, index, invalid, dropped)


def _without_bad_fields(
    entry: Any, j: int, err: ValidationError
) -> tuple[dict[str, Any], frozenset[str]] | None:
    """A robot entry without its wrong fields (at their defaults), if it is valid so.

    Returns:
        The entry and the fields taken out, or None when it is not valid without them (a
        required field is wrong, or the entry as a whole).
    """
    if not isinstance(entry, dict):
        return None
    bad = set()
    for e in err.errors():
        loc = e["loc"]
        if len(loc) < 2 or loc[0] != "robot" or loc[1] != j:
            continue
        if len(loc) < 3:
            return None
        bad.add(str(loc[2]))
    fixed = {key: value for key, value in entry.items() if key not in bad}
    try:
        RobotSpec(**fixed)
    except (ValidationError, TypeError):
        return None
    return fixed, frozenset(bad)


def name_problems(scn: Scenario) -> list[tuple[str, str]]:
    """Names a scenario refers to that do not exist: controllers, skins, robot models.

    Returns:
        ``(field path, message)`` pairs; each message lists the valid names and suggests the
        closest one.
    """
    from springskin.control import CONTROLLER_NAMES as controllers
    from springskin.robot.model import ROBOT_MODELS
    from springskin.robot.skin import PRESET_NAMES

    out: list[tuple[str, str]] = []

    def unknown(kind: str, name: str, valid: Any) -> str:
        return str(InvalidName(kind, name, valid))

    def is_file(name: str) -> bool:
        p = Path(name)
        return (p if p.is_absolute() else scn.base_dir / p).is_file()

    for i, r in enumerate(scn.robot):
        where = f"robot[{i}] ({r.name!r})"
        if r.controller not in controllers:
            out.append((f"{where}.controller", unknown("controller", r.controller, controllers)))
        if r.skin not in PRESET_NAMES and not r.skin.startswith("auto:") and not is_file(r.skin):
            out.append((f"{where}.skin", unknown("skin preset or file", r.skin, PRESET_NAMES)))
        if r.model not in ROBOT_MODELS and not is_file(r.model):
            if Path(r.model).suffix.lower() in (".xml", ".urdf", ".mjcf") or "/" in r.model:
                full = Path(r.model) if Path(r.model).is_absolute() else scn.base_dir / r.model
                out.append((f"{where}.model", f"no such robot file: {full}"))
            else:
                msg = unknown("robot model or file", r.model, ROBOT_MODELS)
                out.append((f"{where}.model", msg))
    for j, name in enumerate(scn.compare.controllers):
        if name not in controllers:
            out.append((f"compare.controllers[{j}]", unknown("controller", name, controllers)))
    return out


def path_time_problems(scn: Scenario) -> list[tuple[str, str]]:
    """Paths that need longer than the run lasts (unless ``allow_unfinished_path``).

    A run that ends before its path does cannot reach the goal; its verdict would judge the
    robot against a point the path had not yet reached. Such a scenario is refused, with the
    time the path needs.

    Returns:
        ``(field path, message)`` pairs.
    """
    out: list[tuple[str, str]] = []
    for i, r in enumerate(scn.robot):
        need = r.path.end_time()
        if r.allow_unfinished_path or need <= scn.duration * (1 + 1e-9):
            continue
        if r.path.durations is not None:
            how = f"its durations add up to {sum(r.path.durations):g} s"
        else:
            how = f"{r.path.length():g} m at {r.path.speed:g} m/s"
        if r.path.start_time:
            how = f"start_time {r.path.start_time:g} s + {how}"
        out.append(
            (
                f"robot[{i}] ({r.name!r}).path",
                f"the path needs {need:g} s ({how}) but duration is {scn.duration:g} s; set "
                f"duration to at least {math.ceil(need):g} (and leave time to settle), or set "
                "allow_unfinished_path = true in this [[robot]] to run it anyway (its verdict "
                "then fails: goal not reached in time)",
            )
        )
    return out


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario TOML file."""
    p = Path(path)
    return parse_scenario(read_toml(p), str(p), p.parent)


def shipped_scenarios() -> dict[str, Path]:
    """The scenarios shipped with springskin: name -> file."""
    root = resources.files("springskin.scenarios")
    files = sorted(
        (Path(str(f)) for f in root.iterdir() if str(f).endswith(".toml")), key=lambda p: p.stem
    )
    return {f.stem: f for f in files}


def resolve_scenario(name_or_path: str) -> Scenario:
    """Load a shipped scenario by name, or a scenario file by path.

    Raises:
        InvalidName: neither a shipped name nor an existing file (lists the shipped names).
    """
    shipped = shipped_scenarios()
    if name_or_path in shipped:
        return load_scenario(shipped[name_or_path])
    p = Path(name_or_path)
    if p.suffix == ".toml" or p.exists():
        if not p.exists():
            raise InvalidFile(p, "(file)", "no such file")
        return load_scenario(p)
    raise InvalidName("scenario", name_or_path, shipped)
