"""The robot: models, kinematics (MuJoCo-backed and DH) and the sensor skin."""

from typing import Any

from springskin.robot.kinematics import (
    DHKinematics,
    FramePose,
    Kinematics,
    MujocoKinematics,
    SensorPoints,
)
from springskin.robot.model import RobotInfo, load_model, load_spec, model_path, robot_info
from springskin.robot.skin import PRESET_NAMES, Sensor, Skin, auto_layout, load_skin, preset

__all__ = [
    "DHKinematics",
    "FramePose",
    "Kinematics",
    "MujocoKinematics",
    "SensorPoints",
    "RobotInfo",
    "load_model",
    "load_spec",
    "model_path",
    "robot_info",
    "PRESET_NAMES",
    "Sensor",
    "Skin",
    "auto_layout",
    "load_skin",
    "preset",
]


def __getattr__(name: str) -> Any:
    if name == "SensorSpec":  # the skin file's schema (pydantic), imported on use
        from springskin.robot.skin_schema import SensorSpec

        return SensorSpec
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
