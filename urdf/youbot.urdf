<?xml version="1.0"?>
<!--
  youBot-like mobile manipulator in primitive shapes (coopenv).

  Base: planar, three virtual joints (prismatic x, prismatic y, revolute yaw) standing in for the
  mecanum wheels; the root link "world" is fixed at the floor origin, so the base joint values are
  the base's world pose (x, y, yaw).
  Arm: five revolute joints with the link offsets of the ROS youbot_description, expressed with the
  straight-up "candle" pose as zero (as in the Webots model), so the limits are Webots' candle-zero
  limits. Axes: joint 1 and 5 about +z, joints 2-4 about +y (positive leans the arm forward), which
  flips the sign of joints 1 and 5 relative to the ROS axes (0 0 -1).
  Masses and inertias: ROS link values (base inertia: a 22 kg box of the footprint, the ROS value
  being implausible). The CoM offsets are the ROS ones in the re-oriented link frames.
  Damping: pybullet applies joint damping explicitly, which is stable only while damping * dt / I
  stays below about one. The ROS values (1.0 on joints 1-4) meet that at 240 Hz; the ROS value on
  joint 5 (0.5) does not (wrist inertia about its axis ~2e-4 kg m^2), so joint 5 uses 0.02.
  Joint friction is not modelled (pybullet ignores URDF friction in torque control).
  Gripper: palm fixed to link 5, fingers fixed (rigid grasp; drawn as visuals of the palm, their mass
  lumped into it; the wheels likewise are visuals of the base: fixed links cost a multibody step), and the massless link "ee_link" at
  the grasp point between the fingertips: 0.085 m beyond joint 5, 0.215 m beyond the joint 4 axis.
-->
<robot name="youbot">
  <material name="orange"><color rgba="1.0 0.55 0.0 1.0"/></material>
  <material name="dark"><color rgba="0.2 0.2 0.2 1.0"/></material>
  <material name="grey"><color rgba="0.6 0.6 0.6 1.0"/></material>

  <link name="world">
    <inertial><mass value="0"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>
  </link>

  <!-- virtual planar base joints; the base origin is 0.0815 m above the floor -->
  <joint name="base_x" type="prismatic">
    <parent link="world"/><child link="base_x_link"/>
    <origin xyz="0 0 0.0815" rpy="0 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-100" upper="100" effort="200" velocity="0.8"/>
    <dynamics damping="5.0"/>
  </joint>
  <link name="base_x_link">
    <inertial><mass value="0"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>
  </link>
  <joint name="base_y" type="prismatic">
    <parent link="base_x_link"/><child link="base_y_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-100" upper="100" effort="200" velocity="0.8"/>
    <dynamics damping="5.0"/>
  </joint>
  <link name="base_y_link">
    <inertial><mass value="0"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>
  </link>
  <joint name="base_yaw" type="continuous">
    <parent link="base_y_link"/><child link="base_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit effort="60" velocity="1.5"/>
    <dynamics damping="2.0"/>
  </joint>
  <link name="base_link">
    <inertial><origin xyz="0 0 0"/><mass value="22.0"/>
      <inertia ixx="0.26" ixy="0" ixz="0" iyy="0.62" iyz="0" izz="0.83"/></inertial>
    <visual><geometry><box size="0.570 0.360 0.100"/></geometry><material name="dark"/></visual>
    <collision><geometry><box size="0.570 0.360 0.100"/></geometry></collision>
    <!-- wheels: visual only (the virtual joints move the base) -->
    <visual><origin xyz="0.228 0.158 -0.034" rpy="1.5708 0 0"/><geometry><cylinder radius="0.0475" length="0.05"/></geometry><material name="grey"/></visual>
    <visual><origin xyz="0.228 -0.158 -0.034" rpy="1.5708 0 0"/><geometry><cylinder radius="0.0475" length="0.05"/></geometry><material name="grey"/></visual>
    <visual><origin xyz="-0.228 0.158 -0.034" rpy="1.5708 0 0"/><geometry><cylinder radius="0.0475" length="0.05"/></geometry><material name="grey"/></visual>
    <visual><origin xyz="-0.228 -0.158 -0.034" rpy="1.5708 0 0"/><geometry><cylinder radius="0.0475" length="0.05"/></geometry><material name="grey"/></visual>
  </link>

  <!-- arm -->
  <joint name="arm_mount" type="fixed">
    <parent link="base_link"/><child link="arm_link_0"/>
    <origin xyz="0.143 0 0.046" rpy="0 0 0"/>
  </joint>
  <link name="arm_link_0">
    <inertial><origin xyz="0 0 0.03"/><mass value="0.961"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
    <visual><origin xyz="0.0 0 0.03"/><geometry><box size="0.16 0.16 0.06"/></geometry><material name="orange"/></visual>
    <collision><origin xyz="0.0 0 0.03"/><geometry><box size="0.16 0.16 0.06"/></geometry></collision>
  </link>

  <joint name="arm_joint_1" type="revolute">
    <parent link="arm_link_0"/><child link="arm_link_1"/>
    <origin xyz="0.024 0 0.096" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.9496" upper="2.9496" effort="9.5" velocity="1.5708"/>
    <dynamics damping="1.0"/>
  </joint>
  <link name="arm_link_1">
    <inertial><origin xyz="0.0149 0.0021 0.0021"/><mass value="1.390"/>
      <inertia ixx="0.00295" ixy="0" ixz="0" iyy="0.00601" iyz="0" izz="0.00588"/></inertial>
    <visual><origin xyz="0.0 0 -0.03"/><geometry><cylinder radius="0.07" length="0.07"/></geometry><material name="orange"/></visual>
    <collision><origin xyz="0.0 0 -0.03"/><geometry><cylinder radius="0.07" length="0.07"/></geometry></collision>
  </link>

  <joint name="arm_joint_2" type="revolute">
    <parent link="arm_link_1"/><child link="arm_link_2"/>
    <origin xyz="0.033 0 0.019" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-1.1345" upper="1.5708" effort="9.5" velocity="1.5708"/>
    <dynamics damping="1.0"/>
  </joint>
  <link name="arm_link_2">
    <inertial><origin xyz="0.0105 -0.0307 0.0860"/><mass value="1.318"/>
      <inertia ixx="0.00311" ixy="0" ixz="0" iyy="0.00058" iyz="0" izz="0.00316"/></inertial>
    <visual><origin xyz="0 -0.02 0.0775"/><geometry><box size="0.06 0.06 0.20"/></geometry><material name="orange"/></visual>
    <collision><origin xyz="0 -0.02 0.0775"/><geometry><box size="0.06 0.06 0.20"/></geometry></collision>
  </link>

  <joint name="arm_joint_3" type="revolute">
    <parent link="arm_link_2"/><child link="arm_link_3"/>
    <origin xyz="0 0 0.155" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2.6354" upper="2.5482" effort="6.0" velocity="1.5708"/>
    <dynamics damping="1.0"/>
  </joint>
  <link name="arm_link_3">
    <inertial><origin xyz="0.0001 0.0207 0.0711"/><mass value="0.821"/>
      <inertia ixx="0.00173" ixy="0" ixz="0" iyy="0.00042" iyz="0" izz="0.00185"/></inertial>
    <visual><origin xyz="0 0.02 0.0675"/><geometry><box size="0.05 0.05 0.17"/></geometry><material name="orange"/></visual>
    <collision><origin xyz="0 0.02 0.0675"/><geometry><box size="0.05 0.05 0.17"/></geometry></collision>
  </link>

  <joint name="arm_joint_4" type="revolute">
    <parent link="arm_link_3"/><child link="arm_link_4"/>
    <origin xyz="0 0 0.135" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-1.7802" upper="1.7802" effort="2.0" velocity="1.5708"/>
    <dynamics damping="1.0"/>
  </joint>
  <link name="arm_link_4">
    <inertial><origin xyz="0.0001 -0.020 0.0502"/><mass value="0.769"/>
      <inertia ixx="0.00068" ixy="0" ixz="0" iyy="0.00106" iyz="0" izz="0.00066"/></inertial>
    <visual><origin xyz="0 -0.015 0.06"/><geometry><box size="0.05 0.06 0.11"/></geometry><material name="orange"/></visual>
    <collision><origin xyz="0 -0.015 0.06"/><geometry><box size="0.05 0.06 0.11"/></geometry></collision>
  </link>

  <joint name="arm_joint_5" type="revolute">
    <parent link="arm_link_4"/><child link="arm_link_5"/>
    <origin xyz="-0.002 0 0.130" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.9234" upper="2.9234" effort="1.0" velocity="1.5708"/>
    <dynamics damping="0.02"/>
  </joint>
  <link name="arm_link_5">
    <inertial><origin xyz="0 0.0012 -0.0168"/><mass value="0.687"/>
      <inertia ixx="0.00019" ixy="0" ixz="0" iyy="0.00016" iyz="0" izz="0.00007"/></inertial>
    <visual><origin xyz="0 0 0.0"/><geometry><cylinder radius="0.027" length="0.04"/></geometry><material name="dark"/></visual>
    <collision><origin xyz="0 0 0.0"/><geometry><cylinder radius="0.027" length="0.04"/></geometry></collision>
  </link>

  <!-- gripper: palm and fingers fixed (rigid grasp) -->
  <joint name="gripper_palm_joint" type="fixed">
    <parent link="arm_link_5"/><child link="gripper_palm_link"/>
    <origin xyz="0 0 0.025" rpy="0 0 0"/>
  </joint>
  <link name="gripper_palm_link">
    <!-- palm 0.1 kg and two fixed fingers 0.01 kg each, lumped -->
    <inertial><origin xyz="0 0 0.006"/><mass value="0.12"/>
      <inertia ixx="0.00011" ixy="0" ixz="0" iyy="0.00003" iyz="0" izz="0.00010"/></inertial>
    <visual><geometry><box size="0.03 0.10 0.03"/></geometry><material name="dark"/></visual>
    <visual><origin xyz="0.004 0.0195 0.046"/><geometry><box size="0.014 0.019 0.045"/></geometry><material name="grey"/></visual>
    <visual><origin xyz="0.004 -0.0195 0.046"/><geometry><box size="0.014 0.019 0.045"/></geometry><material name="grey"/></visual>
    <collision><geometry><box size="0.03 0.10 0.03"/></geometry></collision>
  </link>
  <joint name="ee_joint" type="fixed">
    <parent link="gripper_palm_link"/><child link="ee_link"/>
    <origin xyz="0 0 0.06" rpy="0 0 0"/>
  </joint>
  <link name="ee_link">
    <inertial><mass value="0"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>
  </link>
</robot>
