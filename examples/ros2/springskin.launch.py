"""springskin on a ros2_control robot: ``ros2 launch examples/ros2/springskin.launch.py``.

Starts, on a machine with ROS 2 (``ros2 launch``, ``robot_state_publisher``,
``controller_manager`` and ``ros2_controllers`` installed):

* ``robot_state_publisher`` with the robot's URDF as ``robot_description``;
* ``ros2_control_node`` (the controller manager) with the same ``robot_description`` and the
  controllers YAML, and the spawners of ``joint_state_broadcaster`` and
  ``forward_velocity_controller``;
* ``springskin ros2 CONFIG --robot-description URDF``: the node, on the same URDF;
* ``springskin ros2-watchdog``: zeroes the forward controller when the node's heartbeat
  (``/commands_stamped``) is older than ``watchdog_timeout`` (a forward controller holds its
  last command for ever).

Arguments (``name:=value``): ``urdf`` (the robot's URDF file; it must carry its
``<ros2_control>`` hardware), ``config`` (springskin's node configuration, default
``panda_tof.toml`` beside this file), ``controllers`` (default ``panda_controllers.yaml``
beside it), ``watchdog_timeout`` [s] (default 0.05), ``joints`` (the forward controller's
joint count, for a zero command before the first heartbeat; default 7).

Without ROS 2 installed (springskin's wheels only), the same two springskin processes are::

    springskin ros2 examples/ros2/panda_tof.toml --robot-description robot.urdf
    springskin ros2-watchdog --timeout 0.05 --joints 7

beside the robot's own controller manager.
"""

from pathlib import Path

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, ExecuteProcess
from launch.substitutions import Command, LaunchConfiguration
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue

HERE = Path(__file__).resolve().parent


def generate_launch_description() -> LaunchDescription:
    """The launch description (see the module docstring)."""
    urdf = LaunchConfiguration("urdf")
    config = LaunchConfiguration("config")
    controllers = LaunchConfiguration("controllers")
    timeout = LaunchConfiguration("watchdog_timeout")
    joints = LaunchConfiguration("joints")
    description = {"robot_description": ParameterValue(Command(["cat ", urdf]), value_type=str)}
    return LaunchDescription(
        [
            DeclareLaunchArgument("urdf", description="the robot's URDF (with <ros2_control>)"),
            DeclareLaunchArgument("config", default_value=str(HERE / "panda_tof.toml")),
            DeclareLaunchArgument(
                "controllers", default_value=str(HERE / "panda_controllers.yaml")
            ),
            DeclareLaunchArgument("watchdog_timeout", default_value="0.05"),
            DeclareLaunchArgument("joints", default_value="7"),
            Node(
                package="robot_state_publisher",
                executable="robot_state_publisher",
                parameters=[description],
            ),
            Node(
                package="controller_manager",
                executable="ros2_control_node",
                parameters=[description, controllers],
                output="screen",
            ),
            Node(
                package="controller_manager",
                executable="spawner",
                arguments=["joint_state_broadcaster"],
            ),
            Node(
                package="controller_manager",
                executable="spawner",
                arguments=["forward_velocity_controller"],
            ),
            ExecuteProcess(
                cmd=["springskin", "ros2", config, "--robot-description", urdf],
                output="screen",
            ),
            ExecuteProcess(
                cmd=["springskin", "ros2-watchdog", "--timeout", timeout, "--joints", joints],
                output="screen",
            ),
        ]
    )
