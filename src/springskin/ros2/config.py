"""The node's configuration: a TOML file validated like the scenarios.

Every error names the file, the field and what was expected. An example for the youBot with
ros2_control (its controller yaml beside it) is ``examples/ros2/youbot.toml``::

    name = "youbot-skin"
    rate_hz = 100.0          # control loop [Hz]; the controller's dt is 1 / rate_hz
    stale_after_s = 0.05     # older joint states or readings: zero command and a warning
    base = "cmd_vel"         # base joints commanded as a Twist on topics.cmd_vel ("joints":
                             # in the commands array with the others)

    [robot]                  # as a scenario's [[robot]]: model, skin, controller, task, ...
    model = "youbot"
    skin = "base8"
    skin_params = { rest_length = 0.9, threshold = 0.4, range = 1.0 }
    controller = "nsb-arctan"
    task = "planar"
    params = { gamma_o = 1.0, gamma_g = 2.0, K = 20.0 }
    [robot.health]           # the skin's health checks, as a scenario's (off by default)
    enabled = true
    [robot.path]             # the path to follow until a target pose arrives
    points = [[0.5, 0.5], [4.5, 5.3]]
    speed = 0.25

    [topics]
    joint_states = "/joint_states"
    range_prefix = "/skin/"  # sensor_msgs/Range on <prefix><sensor name>
    target = "/target_pose"
    odom = "/odom"           # the base's pose (nav_msgs/Odometry); "" : base joints in joint_states
    commands = "/forward_velocity_controller/commands"
    cmd_vel = "/cmd_vel"
    diagnostics = "/diagnostics"
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Literal

from pydantic import Field, PrivateAttr, ValidationError, model_validator

from springskin.errors import InvalidFile
from springskin.robot.skin import read_toml, validation_error_to_invalid_file
from springskin.sim.scenario import FromFile, RobotSpec, StrictModel

__all__ = [
    "NodeConfig",
    "SensorInput",
    "Inputs",
    "Topics",
    "load_config",
    "parse_config",
    "with_robot_description",
    "BASE_JOINTS",
    "INPUT_KINDS",
]

#: The planar base's virtual joints (x, y, yaw in the world or odometry frame).
BASE_JOINTS = ("base_x", "base_y", "base_yaw")


class Topics(StrictModel):
    """Topic names (absolute, or relative to the node's namespace)."""

    joint_states: str = "/joint_states"
    range_prefix: str = "/skin/"
    ranges: dict[str, str] = Field(
        default_factory=dict, description="per-sensor topic overrides: sensor name -> topic"
    )
    target: str = "/target_pose"
    odom: str = Field(
        default="", description="nav_msgs/Odometry for the base's pose ('' : joint states)"
    )
    commands: str = "/forward_velocity_controller/commands"
    cmd_vel: str = "/cmd_vel"
    diagnostics: str = "/diagnostics"

    def range_topic(self, sensor: str) -> str:
        """The Range topic of one sensor."""
        return self.ranges.get(sensor, f"{self.range_prefix}{sensor}")


#: What a sensor's driver publishes.
INPUT_KINDS = ("range", "zones-image", "pointcloud")
_SUFFIX = {"range": "", "zones-image": "/image", "pointcloud": "/points"}


class SensorInput(StrictModel):
    """How one sensor's driver publishes it (``[inputs]`` and ``[inputs.sensors.NAME]``).

    ``kind``: ``range`` (``sensor_msgs/Range``, REP 117), ``zones-image`` (``sensor_msgs/Image``
    ``16UC1``, millimetres per zone) or ``pointcloud`` (``sensor_msgs/PointCloud2``, x, y, z
    per zone). ``topic`` may hold ``{name}`` (the sensor's name); empty: ``range_prefix`` +
    name (+ ``/image`` or ``/points``). ``frame``: the ``header.frame_id`` expected (may hold
    ``{name}``; empty: any). The zones of an image come from ``model``'s grid
    (:func:`springskin.sensing.tof.tof_spec`, ``zones`` and ``fov_deg`` override it) or, with
    ``layout = "camera_info"``, from the ``sensor_msgs/CameraInfo`` on ``camera_info``
    (default: the image topic's folder + ``/camera_info``).
    """

    kind: Literal["range", "zones-image", "pointcloud"] = "range"
    topic: str = ""
    frame: str = ""
    model: str = Field(default="vl53l5cx-8x8", description="time-of-flight model of the zones")
    zones: tuple[int, int] | None = None
    fov_deg: float | None = Field(default=None, gt=0, lt=180)
    layout: Literal["model", "camera_info"] = "model"
    camera_info: str = ""
    qos: Literal["sensor_data", "reliable"] = Field(
        default="sensor_data", description="sensor_data: best effort, depth 5 (SensorDataQoS)"
    )
    zero_mm: Literal["invalid", "no-target"] = Field(
        default="invalid", description="what a 0 mm zone means"
    )
    max_range: float | None = Field(
        default=None, gt=0, description="farther is nothing seen [m]; default: the model's"
    )
    timeout_s: float | None = Field(
        default=None,
        gt=0,
        description="older readings fail [s]; default: stale_after_s for a range, the model's "
        "timeout (latency + 2 frame periods) for zones",
    )

    @model_validator(mode="after")
    def _model_known(self) -> SensorInput:
        from springskin.errors import SpringskinError
        from springskin.sensing.tof import tof_spec

        if self.kind != "range":
            try:
                tof_spec(self.model, zones=self.zones, fov_deg=self.fov_deg)
            except SpringskinError as err:
                raise ValueError(str(err).replace("sensor_model.", "")) from None
        return self

    def topic_of(self, sensor: str, topics: Topics) -> str:
        """The sensor's topic."""
        if self.topic:
            return self.topic.format(name=sensor)
        if self.kind == "range":
            return topics.range_topic(sensor)
        return f"{topics.range_prefix}{sensor}{_SUFFIX[self.kind]}"

    def camera_info_of(self, sensor: str, topics: Topics) -> str:
        """The sensor's CameraInfo topic (``layout = "camera_info"``)."""
        if self.camera_info:
            return self.camera_info.format(name=sensor)
        return self.topic_of(sensor, topics).rsplit("/", 1)[0] + "/camera_info"

    def frame_of(self, sensor: str) -> str:
        """The expected ``frame_id`` ('' : any)."""
        return self.frame.format(name=sensor)

    def timeout_or(self, stale_after_s: float) -> float:
        """Older readings fail [s]."""
        if self.timeout_s is not None:
            return self.timeout_s
        if self.kind == "range":
            return stale_after_s
        from springskin.sensing.tof import tof_spec

        return tof_spec(self.model, zones=self.zones, fov_deg=self.fov_deg).timeout

    def n_zones(self) -> int:
        """The zones of the sensor model (1 for a range)."""
        if self.kind == "range":
            return 1
        from springskin.sensing.tof import tof_spec

        return tof_spec(self.model, zones=self.zones, fov_deg=self.fov_deg).n_zones

    def max_range_or(self) -> float:
        """Farther is nothing seen [m] (a Range message carries its own ``max_range``)."""
        if self.max_range is not None or self.kind == "range":
            return self.max_range if self.max_range is not None else float("inf")
        from springskin.sensing.tof import tof_spec

        return tof_spec(self.model).range


class Inputs(SensorInput):
    """The sensors' inputs: defaults for every sensor, and per-sensor overrides."""

    sensors: dict[str, dict[str, Any]] = Field(
        default_factory=dict, description="sensor name -> fields of SensorInput that differ"
    )
    future_tolerance_s: float = Field(
        default=0.005, ge=0, description="readings stamped further ahead than this fail [s]"
    )
    startup_grace_s: float = Field(
        default=0.0,
        ge=0,
        description="for this long after the first joint state a sensor without a reading yet "
        "is a failed reading, not a zero command (as the simulator's models start) [s]",
    )

    @model_validator(mode="after")
    def _overrides_valid(self) -> Inputs:
        for name in self.sensors:
            try:
                self.of(name)
            except ValidationError as err:
                e = err.errors()[0]
                where = ".".join(str(x) for x in e["loc"])
                raise ValueError(f"sensors.{name}.{where}: {e['msg']}") from None
        return self

    def of(self, sensor: str) -> SensorInput:
        """The input of one sensor: the defaults with its overrides."""
        extra = {"sensors", "future_tolerance_s", "startup_grace_s"}
        base = self.model_dump(exclude=extra, exclude_unset=True)
        return SensorInput(**{**base, **self.sensors.get(sensor, {})})


class NodeConfig(FromFile):
    """The node's whole configuration (validated)."""

    name: str = Field(default="springskin", pattern=r"^[A-Za-z][A-Za-z0-9_]*$")
    rate_hz: float = Field(default=100.0, gt=0, le=10000)
    stale_after_s: float = Field(default=0.05, gt=0)
    use_sim_time: bool = False
    base: Literal["cmd_vel", "joints"] = "cmd_vel"
    robot: RobotSpec
    topics: Topics = Topics()
    inputs: Inputs = Inputs()
    heartbeat: str = Field(
        default="commands_stamped",
        description="sensor_msgs/JointState with the commanded velocities, stamped: the "
        "robot side's watchdog reads it ('' : none)",
    )
    loop: Literal["timer", "events", "thread"] = Field(
        default="timer",
        description="timer: an rclpy timer in the single-threaded executor (follows /clock); "
        "events: the timer in rclpy's events executor (wall clock); thread: a loop thread of "
        "its own at absolute deadlines of the wall clock",
    )
    diagnostics_hz: float | None = Field(
        default=None,
        gt=0,
        description="the node's status this often (at once on a fault); None: every tick "
        "(what ros2-sim's lockstep reads)",
    )
    sensor_diagnostics_hz: float = Field(
        default=1.0, gt=0, description="one status per sensor this often (at once on a fault)"
    )
    _source: str = PrivateAttr(default="(config)")

    @property
    def dt(self) -> float:
        """The control period [s]."""
        return 1.0 / self.rate_hz


def parse_config(data: dict[str, Any], source: str, base_dir: Path | None = None) -> NodeConfig:
    """Validate a configuration given as a dict.

    Raises:
        InvalidFile: a field is wrong; the message names the file and the field path.
    """
    try:
        cfg = NodeConfig(**data)
    except ValidationError as err:
        raise validation_error_to_invalid_file(source, err, data) from None
    except TypeError as err:
        raise InvalidFile(source, "(top level)", str(err)) from None
    cfg._source = source
    cfg._base_dir = base_dir or Path(".")
    return cfg


def with_robot_description(cfg: NodeConfig, urdf: str | Path) -> NodeConfig:
    """The configuration with the robot's URDF file (its ``robot_description``) as the model.

    Raises:
        InvalidFile: no such file.
    """
    p = Path(urdf)
    if not p.is_file():
        raise InvalidFile(p, "(file)", "no such file (the robot's URDF)")
    new = cfg.model_copy(update={"robot": cfg.robot.model_copy(update={"model": str(p.resolve())})})
    new._source, new._base_dir = cfg.source, cfg.base_dir
    return new


def load_config(path: str | Path) -> NodeConfig:
    """Read and validate a node configuration TOML file."""
    p = Path(path)
    if not p.exists():
        raise InvalidFile(p, "(file)", "no such file")
    return parse_config(read_toml(p), str(p), p.parent)
