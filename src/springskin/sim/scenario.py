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
from importlib import resources
from pathlib import Path
from typing import Any, Literal

from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    PrivateAttr,
    ValidationError,
    field_validator,
    model_validator,
)

from springskin.errors import InvalidFile, InvalidName, file_error
from springskin.robot.skin import read_toml, validation_error_to_invalid_file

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
    "load_scenario",
    "parse_scenario",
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
    retention_s: float = Field(default=2.0, ge=0, description="forget a point unseen this long [s]")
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
    skin: str = Field(
        default="base8",
        description="sensor skin: a preset (base8, base_arm16, full17), a skin TOML file "
        "relative to this file, or auto:N (N sensors laid out automatically)",
    )
    skin_params: dict[str, float | bool] = Field(
        default_factory=dict,
        description="override for every sensor: rest_length r_k [m], threshold f_k [m], "
        "range f_s [m], enabled; f_k <= r_k <= f_s must hold",
    )
    skin_per_link: dict[str, dict[str, float | bool]] = Field(
        default_factory=dict,
        description="the same overrides per link name, applied after skin_params",
    )
    initial_q: list[float] | None = Field(
        default=None,
        description="initial joint values in the model's joint order; youbot: base_x [m], "
        "base_y [m], base_yaw [rad], arm_joint_1..5 [rad]; default: all zero",
    )
    allow_outside_limits: bool = Field(
        default=False,
        description="accept an initial_q outside the joint limits (refused otherwise)",
    )
    initial_ik: bool = Field(
        default=False,
        description="move the arm (not the base) so the controlled point starts on the path",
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

    links: list[str] = Field(default_factory=list)
    sensors: list[str] = Field(default_factory=list)
    kind: SensorKind
    rate_hz: float | None = Field(default=None, gt=0, le=10000)
    latency_s: float | None = Field(default=None, ge=0, le=10)
    noise: float | None = Field(default=None, ge=0, le=1)
    noise_rel: float | None = Field(default=None, ge=0, le=1)
    dropout: float | None = Field(default=None, ge=0, le=1)
    rays_per_zone: int | None = Field(default=None, ge=1, le=1024)
    timeout_s: float | None = Field(default=None, gt=0, le=100)
    self_mask: bool | None = None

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


class SensorModelSpec(_Strict):
    """The simulated sensors' physics.

    ``kind``: ``ideal`` (the exact nearest point in a cone of ``fov_deg``, every tick, with
    ``noise_std`` and ``dropout``) or a time-of-flight model (:mod:`springskin.sensing.tof`)
    with the overrides ``rate_hz``, ``latency_s``, ``noise`` (σ at zero distance [m]),
    ``noise_rel`` (its growth with distance [m/m]),
    ``dropout`` (per zone and frame), ``rays_per_zone`` (a square number), ``timeout_s`` and
    ``self_mask``; unset overrides keep the model's datasheet figures. ``group`` gives sensors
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
    group: list[SensorGroupSpec] = Field(
        default_factory=list, description="sensors picked by link or name with their own model"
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

    name: str = Field(min_length=1, description="the run's name (output folder runs/<name>)")
    story: str = Field(default="", description="one sentence: what happens in the scene")
    t_s: float = Field(default=0.001, gt=0, le=0.1, description="control period [s]")
    duration: float = Field(gt=0, le=3600, description="simulated time [s]")
    physics_dt: float | None = Field(
        default=None,
        gt=0,
        description="physics timestep, <= t_s and dividing it; default: t_s [s]",
    )
    seed: int = Field(default=0, description="seed of the sensor noise and dropout")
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
    """Validate a scenario given as a dict.

    Raises:
        InvalidFile: a field is wrong; the message names the file and the field path.
    """
    try:
        scn = Scenario(**data)
    except ValidationError as err:
        raise validation_error_to_invalid_file(source, err, data, Scenario) from None
    except TypeError as err:  # e.g. a table where a list was expected at the top level
        raise InvalidFile(source, "(top level)", str(err)) from None
    scn._source = source
    scn._base_dir = base_dir or Path(".")
    problems = name_problems(scn)
    if problems:
        raise file_error(source, problems)
    return scn


def name_problems(scn: Scenario) -> list[tuple[str, str]]:
    """Names a scenario refers to that do not exist: controllers, skins, robot models.

    Returns:
        ``(field path, message)`` pairs; each message lists the valid names and suggests the
        closest one.
    """
    from springskin.control import controller_names
    from springskin.peers import register_peers
    from springskin.robot.model import ROBOT_MODELS
    from springskin.robot.skin import PRESET_NAMES

    register_peers()  # qp-damper is a controller name too
    controllers = controller_names()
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
