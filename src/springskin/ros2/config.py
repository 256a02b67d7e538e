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

from pydantic import Field, PrivateAttr, ValidationError

from springskin.errors import InvalidFile
from springskin.robot.skin import read_toml, validation_error_to_invalid_file
from springskin.sim.scenario import FromFile, RobotSpec, StrictModel

__all__ = ["NodeConfig", "Topics", "load_config", "parse_config", "BASE_JOINTS"]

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


class NodeConfig(FromFile):
    """The node's whole configuration (validated)."""

    name: str = Field(default="springskin", pattern=r"^[A-Za-z][A-Za-z0-9_]*$")
    rate_hz: float = Field(default=100.0, gt=0, le=10000)
    stale_after_s: float = Field(default=0.05, gt=0)
    use_sim_time: bool = False
    base: Literal["cmd_vel", "joints"] = "cmd_vel"
    robot: RobotSpec
    topics: Topics = Topics()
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


def load_config(path: str | Path) -> NodeConfig:
    """Read and validate a node configuration TOML file."""
    p = Path(path)
    if not p.exists():
        raise InvalidFile(p, "(file)", "no such file")
    return parse_config(read_toml(p), str(p), p.parent)
