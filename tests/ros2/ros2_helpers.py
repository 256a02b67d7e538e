"""The small base scene the ROS 2 tests share: case 1's robot on a short straight path."""

from __future__ import annotations

from typing import Any

BASE_SCENE: dict[str, Any] = {
    "name": "ros2-scene",
    "t_s": 0.002,
    "duration": 3.0,
    "mode": "kinematic",
    "sensor_model": {"fov_deg": 360.0, "self_sensing": False},
    "robot": [
        {
            "skin": "base8",
            "skin_params": {"rest_length": 0.9, "threshold": 0.4, "range": 1.0},
            "initial_q": [0, 0, 0, 0, 1.4, 1.0, 0.5, 0],
            "controller": "nsb-linear",
            "task": "planar",
            "path": {"points": [[0, 0], [1.5, 0]], "speed": 0.5},
        }
    ],
}
