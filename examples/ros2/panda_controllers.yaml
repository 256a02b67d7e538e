# ros2_control controllers for springskin's node (examples/ros2/panda_tof.toml): the node
# publishes std_msgs/Float64MultiArray on /forward_velocity_controller/commands with the
# arm's seven joint velocities [rad/s] in this order, and reads /joint_states, which the
# joint_state_broadcaster publishes. A forward controller holds its last command: run
# springskin ros2-watchdog beside it (the launch file does).
controller_manager:
  ros__parameters:
    update_rate: 200  # [Hz], the node's rate_hz

    joint_state_broadcaster:
      type: joint_state_broadcaster/JointStateBroadcaster

    forward_velocity_controller:
      type: forward_command_controller/ForwardCommandController

forward_velocity_controller:
  ros__parameters:
    joints:
      - joint1
      - joint2
      - joint3
      - joint4
      - joint5
      - joint6
      - joint7
    interface_name: velocity
