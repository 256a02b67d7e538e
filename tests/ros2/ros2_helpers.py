"""The small base scene the ROS 2 tests share: case 1's robot on a short straight path."""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager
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


@contextmanager
def rclpy_context(offset: int) -> Iterator[Any]:
    """An rclpy context of the test's own, on a domain of its own (offset), localhost only.

    The ROS environment variables are restored afterwards.
    """
    env = {
        "ROS_DOMAIN_ID": str(150 + (os.getpid() + offset) % 50),
        "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST",
    }
    old = {k: os.environ.get(k) for k in env}
    os.environ.update(env)
    import rclpy

    c = rclpy.Context()
    rclpy.init(context=c)
    try:
        yield c
    finally:
        rclpy.try_shutdown(context=c)
        for k, v in old.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
