# ros2_control controllers for springskin's node (examples/ros2/youbot.toml): the node
# publishes std_msgs/Float64MultiArray on /forward_velocity_controller/commands with the
# arm's five joint velocities [rad/s] in this order, and reads /joint_states, which the
# joint_state_broadcaster publishes (the base's pose joins it as base_x, base_y, base_yaw).
controller_manager:
  ros__parameters:
    update_rate: 100  # [Hz], the node's rate_hz

    joint_state_broadcaster:
      type: joint_state_broadcaster/JointStateBroadcaster

    forward_velocity_controller:
      type: forward_command_controller/ForwardCommandController

forward_velocity_controller:
  ros__parameters:
    joints:
      - arm_joint_1
      - arm_joint_2
      - arm_joint_3
      - arm_joint_4
      - arm_joint_5
    interface_name: velocity
