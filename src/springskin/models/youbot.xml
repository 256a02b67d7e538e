<!--
  KUKA youBot, 8 DOF, as the springskin thesis models it: the omnidirectional base as two slide
  joints (world x, world y) and one hinge (yaw), and the 5-DOF arm.

  Kinematics. The body frames are laid out so that the chain reproduces the thesis's
  Denavit-Hartenberg table exactly (springskin.robot.dh holds the table; tests/robot check it):
  the sites dh0 ... dh8 are the DH frames 0 ... 8. Frame 0 sits 0.098 m above the floor, with axes
  (x0, y0, z0) = (Z_w, -Y_w, X_w), so that z0 and z1 are the horizontal base axes and z2 the yaw
  axis. 0.098 m = 0.245 m (height of arm joint 2 above the floor from the body data:
  84 + 46 + 115 mm) minus d4 = 0.147 m. Joint zeros are the DH zeros: at q = 0 the arm is
  stretched horizontally forward and the last link points down (the body data's zero of arm
  joint 4 differs from the DH zero by 90 deg; the seed's limits are applied in DH coordinates).
  Positive arm joints 2-4 (q5..q7) lift the links up; arm joint 5 turns about -z as in the data.

  Dynamics. Masses from the body data. Arm-link inertias: the seed's principal moments placed on
  the body axes, the smallest along the link (a simplification: the seed's principal-axis
  orientations are not reproduced); centres of mass at the links' midpoints (estimated). Base
  parts: masses from the data, inertias computed by MuJoCo from their boxes/cylinders. The four
  wheels are welded to the base (the omnidirectional base is modelled by its three joints, as in
  the thesis). The gripper's two fingers are welded half open (the thesis's prismatic fingers
  carry 0.010 kg each and are not used by any case study).

  Collision geometry: base box 0.58 x 0.38 x 0.10 m, wheels of radius 0.05 m (from the wheel
  joints 34 mm below the base frame at 84 mm), arm links as capsules between the joint axes
  (lengths from the DH table, radii estimated from the real robot's 0.07-0.09 m link width),
  gripper palm and fingers as boxes (estimated). The robot does not touch the floor: the base
  rides on its slide joints at a fixed height.

  Actuation: position servos tracking a reference that springskin integrates from the commanded
  velocity, with velocity damping and gravity compensation routed through the actuators (like the
  youBot's joint controllers); torque limits from the body data. Gains are documented in
  springskin.sim.world and tuned there (tests/sim check tracking).
-->
<mujoco model="youbot">
  <compiler angle="radian" autolimits="true" inertiafromgeom="auto"/>
  <option timestep="0.001" integrator="implicitfast"/>

  <default>
    <default class="youbot">
      <joint damping="0.0" armature="0.01"/>
      <geom contype="1" conaffinity="1" condim="3" friction="0.6 0.005 0.0001" rgba="0.95 0.55 0.1 1"/>
      <site group="5" size="0.005"/>
      <default class="link">
        <geom type="capsule" rgba="0.95 0.55 0.1 1"/>
      </default>
      <default class="dark">
        <geom rgba="0.15 0.15 0.15 1"/>
      </default>
    </default>
  </default>

  <worldbody>
    <site name="dh0" class="youbot" pos="0 0 0.098" xyaxes="0 0 1 0 -1 0"/>
    <body name="base_x" childclass="youbot">
      <inertial pos="0 0 0" mass="0.01" diaginertia="1e-5 1e-5 1e-5"/>
      <joint name="base_x" type="slide" axis="1 0 0" limited="false"/>
      <site name="dh1" pos="0 0 0.098" xyaxes="0 0 1 1 0 0"/>
      <body name="base_y">
        <inertial pos="0 0 0" mass="0.01" diaginertia="1e-5 1e-5 1e-5"/>
        <joint name="base_y" type="slide" axis="0 1 0" limited="false"/>
        <site name="dh2" pos="0 0 0.098"/>
        <!-- base frame: 84 mm above the floor, 19.803 kg -->
        <body name="base_link" pos="0 0 0.084">
          <joint name="base_yaw" type="hinge" axis="0 0 1" limited="false"/>
          <site name="base_center" pos="0 0 0" group="4"/>
          <site name="dh3" pos="0.167 0 0.014"/>
          <!-- chassis 0.58 x 0.38 x 0.10 m (real robot's footprint; height estimated) -->
          <geom name="base_chassis" type="box" size="0.29 0.19 0.05" mass="19.803" class="dark"/>
          <body name="wheel_fl" pos="0.228 0.158 -0.034">
            <geom name="wheel_fl" type="cylinder" size="0.05 0.025" quat="0.7071068 0.7071068 0 0" mass="1.40" class="dark"/>
          </body>
          <body name="wheel_fr" pos="0.228 -0.158 -0.034">
            <geom name="wheel_fr" type="cylinder" size="0.05 0.025" quat="0.7071068 0.7071068 0 0" mass="1.40" class="dark"/>
          </body>
          <body name="wheel_bl" pos="-0.228 0.158 -0.034">
            <geom name="wheel_bl" type="cylinder" size="0.05 0.025" quat="0.7071068 0.7071068 0 0" mass="1.40" class="dark"/>
          </body>
          <body name="wheel_br" pos="-0.228 -0.158 -0.034">
            <geom name="wheel_br" type="cylinder" size="0.05 0.025" quat="0.7071068 0.7071068 0 0" mass="1.40" class="dark"/>
          </body>
          <!-- plate (-159, 0, 46) mm, 2.397 kg; its size is estimated -->
          <body name="plate" pos="-0.159 0 0.046">
            <geom name="plate" type="box" size="0.12 0.17 0.006" pos="0 0 0.006" mass="2.397" rgba="0.3 0.3 0.3 1"/>
          </body>
          <!-- arm base frame (143, 0, 46) mm, 0.961 kg; a cylinder of estimated size -->
          <body name="arm_base" pos="0.143 0 0.046">
            <geom name="arm_base" type="cylinder" size="0.06 0.03" pos="0.02 0 0.03" mass="0.961"/>
            <!-- arm joint 1: (24, 0, 115) mm from the arm base frame, vertical axis -->
          </body>
          <body name="arm_link_1" gravcomp="1" pos="0.167 0 0.161">
            <inertial pos="0.015 0 -0.04" mass="1.390" diaginertia="0.0029525 0.0060091 0.0058821"/>
            <joint name="arm_joint_1" actuatorgravcomp="true" actuatorfrcrange="-9.5 9.5" type="hinge" axis="0 0 1" range="-2.949606 2.949606"/>
            <site name="dh4" pos="0.033 0 0" xyaxes="1 0 0 0 0 1"/>
            <geom name="arm_link_1" class="link" fromto="0 0 -0.075 0 0 -0.02" size="0.05"/>
            <geom name="arm_link_1_shoulder" class="link" fromto="0.033 0.035 0 0.033 -0.035 0" size="0.04"/>
            <!-- arm joint 2: 33 mm forward of joint 1, axis horizontal (DH z4 = -y) -->
            <body name="arm_link_2" gravcomp="1" pos="0.033 0 0">
              <inertial pos="0.0775 0 0" mass="1.318" diaginertia="0.0005843 0.0031145 0.0031631"/>
              <joint name="arm_joint_2" actuatorgravcomp="true" actuatorfrcrange="-9.5 9.5" type="hinge" axis="0 -1 0" range="-1.134464 1.570796"/>
              <site name="dh5" pos="0.155 0 0" xyaxes="1 0 0 0 0 1"/>
              <geom name="arm_link_2" class="link" fromto="0.045 0 0 0.155 0 0" size="0.04"/>
              <!-- arm joint 3: 155 mm along link 2 -->
              <body name="arm_link_3" gravcomp="1" pos="0.155 0 0">
                <inertial pos="0.0675 0 0" mass="0.821" diaginertia="0.00041967 0.00172767 0.0018468"/>
                <joint name="arm_joint_3" actuatorgravcomp="true" actuatorfrcrange="-6.0 6.0" type="hinge" axis="0 -1 0" range="-2.635447 2.548181"/>
                <site name="dh6" pos="0.135 0 0" xyaxes="1 0 0 0 0 1"/>
                <geom name="arm_link_3" class="link" fromto="0.045 0 0 0.135 0 0" size="0.035"/>
                <!-- arm joint 4: 135 mm along link 3 -->
                <body name="arm_link_4" gravcomp="1" pos="0.135 0 0">
                  <inertial pos="0 0 -0.0568" mass="0.769" diaginertia="0.0006764 0.0010573 0.0006610"/>
                  <joint name="arm_joint_4" actuatorgravcomp="true" actuatorfrcrange="-2.0 2.0" type="hinge" axis="0 -1 0" range="-1.788962 1.788962"/>
                  <site name="dh7" pos="0 0 0" xyaxes="1 0 0 0 -1 0"/>
                  <geom name="arm_link_4" class="link" fromto="0 0 -0.04 0 0 -0.105" size="0.033"/>
                  <!-- arm joint 5: 113.6 mm along link 4, axis -z (DH z7 points down at q = 0) -->
                  <body name="arm_link_5" gravcomp="1" pos="0 0 -0.1136">
                    <inertial pos="0 0 -0.0165" mass="0.687" diaginertia="0.0001934 0.0001602 0.0000689"/>
                    <joint name="arm_joint_5" actuatorgravcomp="true" actuatorfrcrange="-1.0 1.0" type="hinge" axis="0 0 -1" range="-2.879793 2.879793"/>
                    <site name="dh8" pos="0 0 -0.1039" xyaxes="1 0 0 0 -1 0"/>
                    <site name="ee" pos="0 0 -0.1039" xyaxes="1 0 0 0 -1 0" group="4"/>
                    <geom name="arm_link_5" type="cylinder" size="0.03 0.02" pos="0 0 -0.03" class="dark"/>
                    <!-- gripper base: 57.16 mm from joint 5, 0.199 kg; palm and fingers estimated -->
                    <body name="gripper" gravcomp="1" pos="0 0 -0.05716">
                      <inertial pos="0 0 -0.0289" mass="0.219" diaginertia="0.0002324 0.0003629 0.0002067"/>
                      <geom name="gripper_palm" type="box" size="0.025 0.05 0.01" pos="0 0 -0.002" class="dark"/>
                      <geom name="finger_left" type="box" size="0.008 0.005 0.021" pos="0 0.025 -0.033" class="dark"/>
                      <geom name="finger_right" type="box" size="0.008 0.005 0.021" pos="0 -0.025 -0.033" class="dark"/>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <contact>
    <!-- The shoulder and the arm base touch by construction. -->
    <exclude body1="arm_base" body2="arm_link_1"/>
    <exclude body1="arm_base" body2="arm_link_2"/>
  </contact>
  <!-- Joint servos: for each joint a position actuator (ctrl = the reference springskin integrates
       from the commanded velocity, gain kp) and a velocity actuator (ctrl = the commanded velocity,
       gain kv): force = kp (q_ref - q) + kv (qdot_cmd - qdot), plus gravity compensation on the arm.
       Gains put each joint's closed loop near 4 Hz, critically damped, for the inertia it drives
       in a stretched pose; the arm's total joint torque is clamped to the body data's maximum. -->
  <actuator>
    <position name="base_x_pos" joint="base_x" kp="20000"/>
    <velocity name="base_x_vel" joint="base_x" kv="2000"/>
    <position name="base_y_pos" joint="base_y" kp="20000"/>
    <velocity name="base_y_vel" joint="base_y" kv="2000"/>
    <position name="base_yaw_pos" joint="base_yaw" kp="1000"/>
    <velocity name="base_yaw_vel" joint="base_yaw" kv="80"/>
    <position name="arm_joint_1_pos" joint="arm_joint_1" kp="300"/>
    <velocity name="arm_joint_1_vel" joint="arm_joint_1" kv="15"/>
    <position name="arm_joint_2_pos" joint="arm_joint_2" kp="300"/>
    <velocity name="arm_joint_2_vel" joint="arm_joint_2" kv="12"/>
    <position name="arm_joint_3_pos" joint="arm_joint_3" kp="100"/>
    <velocity name="arm_joint_3_vel" joint="arm_joint_3" kv="4"/>
    <position name="arm_joint_4_pos" joint="arm_joint_4" kp="20"/>
    <velocity name="arm_joint_4_vel" joint="arm_joint_4" kv="0.8"/>
    <position name="arm_joint_5_pos" joint="arm_joint_5" kp="5"/>
    <velocity name="arm_joint_5_vel" joint="arm_joint_5" kv="0.3"/>
  </actuator>
</mujoco>
