<?xml version="1.0"?>
<!--
  hybrid-smc 4-DOF arm (config/arm4dof.urdf), in the spirit of Figure 3 of Bartolini,
  Ferrara, Punta (2000): a base yaw joint and three parallel pitch joints (shoulder, elbow,
  wrist_pitch), tool frame `tool0` at the tip.

  The kinematics, masses, inertias and limits are COPIED from the project's reference
  model shared/reference/dyn/arm4.urdf (the arm the Pinocchio and MuJoCo oracle data were
  generated on), so that those oracles check this file too. Only addition: a massless
  force/torque-sensor frame `ft_sensor` between the wrist and tool0 (its z axis along the
  tool x axis, as a flange-mounted sensor), which leaves tool0 and all dynamics unchanged.

  Masses 0.6 .. 4 kg, reach 0.85 m; every inertia tensor is positive definite and its
  principal moments satisfy the triangle inequality (checked by crates/arm tests).
-->
<robot name="arm4">
  <material name="grey"><color rgba="0.6 0.6 0.6 1"/></material>
  <link name="base_link">
    <inertial>
      <origin xyz="0.0 0.0 0.05" rpy="0 0 0"/>
      <mass value="4.0"/>
      <inertia ixx="0.012" ixy="0.0" ixz="0.0" iyy="0.012" iyz="0.0" izz="0.008"/>
    </inertial>
    <visual>
      <origin xyz="0.0 0.0 0.05" rpy="0.0 0.0 0.0"/>
      <geometry><cylinder radius="0.08" length="0.1"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0.0 0.0 0.05" rpy="0.0 0.0 0.0"/>
      <geometry><cylinder radius="0.08" length="0.1"/></geometry>
    </collision>
  </link>
  <link name="link1_turret">
    <inertial>
      <origin xyz="0.01 -0.005 0.07" rpy="0 0 0"/>
      <mass value="3.2"/>
      <inertia ixx="0.0089" ixy="0.0002" ixz="-0.0004" iyy="0.0086" iyz="0.0001" izz="0.0058"/>
    </inertial>
    <visual>
      <origin xyz="0.0 0.0 0.075" rpy="0.0 0.0 0.0"/>
      <geometry><cylinder radius="0.06" length="0.15"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0.0 0.0 0.075" rpy="0.0 0.0 0.0"/>
      <geometry><cylinder radius="0.06" length="0.15"/></geometry>
    </collision>
  </link>
  <joint name="base_yaw" type="revolute">
    <parent link="base_link"/>
    <child link="link1_turret"/>
    <origin xyz="0.0 0.0 0.1" rpy="0 0 0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit lower="-2.967" upper="2.967" effort="80.0" velocity="2.0"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>
  <link name="link2_upper_arm">
    <inertial>
      <origin xyz="0.19 0.006 0.004" rpy="0 0 0"/>
      <mass value="2.6"/>
      <inertia ixx="0.0022" ixy="0.0003" ixz="0.0006" iyy="0.0357" iyz="-0.0001" izz="0.0355"/>
    </inertial>
    <visual>
      <origin xyz="0.2 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <geometry><box size="0.4 0.07 0.07"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0.2 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <geometry><box size="0.4 0.07 0.07"/></geometry>
    </collision>
  </link>
  <joint name="shoulder" type="revolute">
    <parent link="link1_turret"/>
    <child link="link2_upper_arm"/>
    <origin xyz="0.0 0.0 0.15" rpy="0 0 0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit lower="-2.0" upper="2.0" effort="120.0" velocity="2.0"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>
  <link name="link3_forearm">
    <inertial>
      <origin xyz="0.16 -0.004 0.003" rpy="0 0 0"/>
      <mass value="1.6"/>
      <inertia ixx="0.001" ixy="-0.0002" ixz="0.0003" iyy="0.0168" iyz="5e-05" izz="0.0167"/>
    </inertial>
    <visual>
      <origin xyz="0.175 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <geometry><box size="0.35 0.06 0.06"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0.175 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <geometry><box size="0.35 0.06 0.06"/></geometry>
    </collision>
  </link>
  <joint name="elbow" type="revolute">
    <parent link="link2_upper_arm"/>
    <child link="link3_forearm"/>
    <origin xyz="0.4 0.0 0.0" rpy="0 0 0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit lower="-2.6" upper="2.6" effort="60.0" velocity="2.5"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>
  <link name="link4_wrist">
    <inertial>
      <origin xyz="0.045 0.002 -0.003" rpy="0 0 0"/>
      <mass value="0.6"/>
      <inertia ixx="0.00026" ixy="2e-05" ixz="-3e-05" iyy="0.00063" iyz="1e-05" izz="0.00062"/>
    </inertial>
    <visual>
      <origin xyz="0.05 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <geometry><box size="0.1 0.05 0.05"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0.05 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <geometry><box size="0.1 0.05 0.05"/></geometry>
    </collision>
  </link>
  <joint name="wrist_pitch" type="revolute">
    <parent link="link3_forearm"/>
    <child link="link4_wrist"/>
    <origin xyz="0.35 0.0 0.0" rpy="0 0 0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit lower="-2.2" upper="2.2" effort="15.0" velocity="3.0"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>
  <link name="ft_sensor"/>
  <joint name="ft_sensor_fixed" type="fixed">
    <parent link="link4_wrist"/>
    <child link="ft_sensor"/>
    <origin xyz="0.08 0.0 0.0" rpy="0 1.5707963267948966 0"/>
  </joint>
  <link name="tool0"/>
  <joint name="tool0_fixed" type="fixed">
    <parent link="ft_sensor"/>
    <child link="tool0"/>
    <origin xyz="0.0 0.0 0.02" rpy="0 -1.5707963267948966 0"/>
  </joint>
</robot>
