"""springskin on ROS 2: a node around the controller, and the simulator as a ROS 2 robot.

* :mod:`springskin.ros2.config`: the node's TOML configuration (validated like the scenarios).
* :mod:`springskin.ros2.tick`: the controller tick the node runs (kinematics, tick input,
  controller step), in one small adapter.
* :mod:`springskin.ros2.node`: ``springskin ros2 CONFIG``, the rclpy node.
* :mod:`springskin.ros2.sim`: ``springskin ros2-sim SCENARIO``, the MuJoCo world publishing what
  a robot's drivers publish and obeying the command topics.
* :mod:`springskin.ros2.demo`: ``springskin ros2-demo``, both as two processes.

The ROS 2 Python client comes from the package index (the ``ros-rclpy`` wheels of ROS 2
Kilted, extra ``ros2``), with no ROS installation. Two things the wheels need are handled
here or by the wheels themselves:

* the shared libraries: the ``ros-wheels-bootstrapper`` wheel (a dependency of ``ros-rclpy``)
  puts them on ``LD_LIBRARY_PATH`` when Python starts (it re-runs the interpreter once with
  the variable set), so any ``python`` or ``springskin`` of the environment imports rclpy;
* the middleware: :func:`prepare_environment` selects ``rmw_fastrtps_cpp`` (the wheel the
  ``ros2`` extra installs) unless ``RMW_IMPLEMENTATION`` says otherwise.

Only this package imports rclpy; ``springskin.control`` stays numpy-only.
"""

from __future__ import annotations

import os
from types import ModuleType

from springskin.errors import SpringskinError

__all__ = ["Ros2Error", "Ros2Unavailable", "prepare_environment", "import_rclpy"]

#: The middleware whose wheel the ``ros2`` extra installs.
DEFAULT_RMW = "rmw_fastrtps_cpp"


class Ros2Error(SpringskinError):
    """Something on the ROS 2 side went wrong in a way the user can act on."""


class Ros2Unavailable(Ros2Error):
    """rclpy (or a message package) cannot be imported."""

    def __init__(self, detail: str) -> None:
        super().__init__(
            f"ROS 2 is not available here ({detail}); install the extra: "
            "pip install 'springskin[ros2]' (ROS 2 Kilted wheels, Python 3.11)"
        )


def prepare_environment() -> None:
    """Default the ROS 2 middleware to the one the ``ros2`` extra installs."""
    os.environ.setdefault("RMW_IMPLEMENTATION", DEFAULT_RMW)


def import_rclpy() -> ModuleType:
    """Import rclpy after :func:`prepare_environment`.

    Raises:
        Ros2Unavailable: the wheels are missing or their libraries cannot be loaded.
    """
    prepare_environment()
    try:
        import rclpy
    except ImportError as err:
        raise Ros2Unavailable(str(err).splitlines()[0]) from None
    return rclpy
