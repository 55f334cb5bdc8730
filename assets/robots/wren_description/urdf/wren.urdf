<?xml version="1.0"?>
<!-- wren: a wheel biped of wlr-studio's in the style of a CAD export (not a robot anyone
     built). Written by scripts/make-wren.py; edit that, not this. -->
<robot name="wren">
  <material name="shell"><color rgba="0.20 0.33 0.55 1"/></material>
  <material name="aluminium"><color rgba="0.78 0.79 0.81 1"/></material>
  <material name="rubber"><color rgba="0.08 0.08 0.09 1"/></material>
  <material name="motor"><color rgba="0.25 0.26 0.28 1"/></material>
  <material name="accent"><color rgba="0.95 0.55 0.10 1"/></material>
  <link name="base_link">
    <inertial><origin xyz="0.01 0 0.04" rpy="0 0.1 0"/><mass value="4.2"/>
      <inertia ixx="0.021" ixy="0.0004" ixz="-0.0011" iyy="0.018" iyz="0.0002" izz="0.026"/></inertial>
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><mesh filename="package://wren_description/meshes/base_link.STL"/></geometry><material name="shell"/></visual>
    <collision><origin xyz="0 0 0.05"/><geometry><box size="0.22 0.2 0.12"/></geometry></collision>
  </link>
  <link name="battery">
    <inertial><origin xyz="-0.02 0 0.02" rpy="0 0 0"/><mass value="0.9"/>
      <inertia ixx="0.0009" ixy="0" ixz="0" iyy="0.0012" iyz="0" izz="0.0015"/></inertial>
    <visual><origin xyz="-0.02 0 0.02" rpy="0 0 0"/><geometry><mesh filename="package://wren_description/meshes/battery.STL"/></geometry><material name="motor"/></visual>
  </link>
  <joint name="battery_fix" type="fixed"><parent link="base_link"/><child link="battery"/><origin xyz="0 0 0.1" rpy="0 0 0"/></joint>
  <link name="lid">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.2"/>
      <inertia ixx="0.00014" ixy="0" ixz="0" iyy="0.00017" iyz="0" izz="0.0003"/></inertial>
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><mesh filename="package://wren_description/meshes/lid.STL"/></geometry><material name="accent"/></visual>
  </link>
  <joint name="lid_fix" type="fixed"><parent link="base_link"/><child link="lid"/><origin xyz="0 0 0.116" rpy="0 0 0"/></joint>
  <link name="camera_link">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.08"/>
      <inertia ixx="2e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="2e-05"/></inertial>
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><mesh filename="package://wren_description/meshes/camera.STL"/></geometry><material name="motor"/></visual>
  </link>
  <joint name="camera_link_fix" type="fixed"><parent link="base_link"/><child link="camera_link"/><origin xyz="0.115 0 0.06" rpy="0 0 0"/></joint>
  <link name="imu_board">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.01"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="2e-06"/></inertial>
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><mesh filename="../meshes/imu_board.stl"/></geometry><material name="accent"/></visual>
  </link>
  <joint name="imu_fix" type="fixed"><parent link="lid"/><child link="imu_board"/><origin xyz="0.03 0 0.008"/></joint>
  <link name="base_footprint"/>
  <joint name="footprint_fix" type="fixed"><parent link="base_link"/><child link="base_footprint"/><origin xyz="0 0 -0.3"/></joint>
  <link name="hip_motor_l">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.3"/>
      <inertia ixx="0.00012" ixy="0" ixz="0" iyy="0.00012" iyz="0" izz="0.0002"/></inertial>
    <visual><origin xyz="0 0 -0.095" rpy="0 0 0"/><geometry><mesh filename="package://wren_description/meshes/hip_motor.STL"/></geometry><material name="motor"/></visual>
  </link>
  <joint name="hip_motor_l_fix" type="fixed"><parent link="base_link"/><child link="hip_motor_l"/><origin xyz="0 0.12 -0.03" rpy="-1.5707963267948966 0 0"/></joint>
  <link name="thigh_l">
    <inertial><origin xyz="0.05 0.09 0.01" rpy="0 0 0"/><mass value="0.45"/>
      <inertia ixx="0.0011" ixy="0.0002" ixz="0" iyy="0.0006" iyz="0" izz="0.0014"/></inertial>
    <visual><origin xyz="0 0 -0.075" rpy="0 0 0"/><geometry><mesh filename="package://wren_description/meshes/thigh.STL"/></geometry><material name="aluminium"/></visual>
  </link>
  <link name="knee_motor_l">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.2"/>
      <inertia ixx="6e-05" ixy="0" ixz="0" iyy="6e-05" iyz="0" izz="0.0001"/></inertial>
    <visual><origin xyz="0 0 -0.060" rpy="0 0 0"/><geometry><mesh filename="package://wren_description/meshes/knee_motor.STL"/></geometry><material name="motor"/></visual>
  </link>
  <joint name="knee_motor_l_fix" type="fixed"><parent link="thigh_l"/><child link="knee_motor_l"/><origin xyz="0.12 0.16 0"/></joint>
  <link name="calf_l">
    <inertial><origin xyz="-0.07 0.07 -0.005" rpy="0 0 0"/><mass value="0.3"/>
      <inertia ixx="0.0007" ixy="-0.0001" ixz="0" iyy="0.0004" iyz="0" izz="0.0009"/></inertial>
    <visual><origin xyz="0 0 -0.045" rpy="0 0 0"/><geometry><mesh filename="package://wren_description/meshes/calf.STL"/></geometry><material name="aluminium"/></visual>
  </link>
  <link name="wheel_l">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.35"/>
      <inertia ixx="0.0004" ixy="0" ixz="0" iyy="0.0004" iyz="0" izz="0.0007"/></inertial>
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><mesh filename="package://wren_description/meshes/hub.STL"/></geometry><material name="accent"/></visual>
    <collision><geometry><cylinder radius="0.06" length="0.03"/></geometry></collision>
  </link>
  <link name="tire_l">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.15"/>
      <inertia ixx="0.0002" ixy="0" ixz="0" iyy="0.0002" iyz="0" izz="0.0005"/></inertial>
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><mesh filename="package://wren_description/meshes/tire.STL"/></geometry><material name="rubber"/></visual>
    <collision><geometry><cylinder radius="0.08" length="0.035"/></geometry></collision>
  </link>
  <joint name="l_hip_joint" type="revolute"><parent link="base_link"/><child link="thigh_l"/>
    <origin xyz="0 0.12 -0.03" rpy="-1.5707963267948966 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-1.2" upper="0.8" effort="12" velocity="20"/></joint>
  <joint name="l_knee_joint" type="revolute"><parent link="thigh_l"/><child link="calf_l"/>
    <origin xyz="0.12 0.16 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.5" upper="0.2" effort="12" velocity="20"/></joint>
  <joint name="l_wheel_joint" type="revolute"><parent link="calf_l"/><child link="wheel_l"/>
    <origin xyz="-0.12 0.16 0"/><axis xyz="0 0 1"/>
    <limit lower="0" upper="0" effort="3" velocity="40"/></joint>
  <joint name="l_tire_fix" type="fixed"><parent link="wheel_l"/><child link="tire_l"/></joint>
  <link name="hip_motor_r">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.3"/>
      <inertia ixx="0.00012" ixy="0" ixz="0" iyy="0.00012" iyz="0" izz="0.0002"/></inertial>
    <visual><origin xyz="0 0 0.095" rpy="0 0 0"/><geometry><mesh filename="package://wren_description/meshes/hip_motor.STL"/></geometry><material name="motor"/></visual>
  </link>
  <joint name="hip_motor_r_fix" type="fixed"><parent link="base_link"/><child link="hip_motor_r"/><origin xyz="0 -0.12 -0.03" rpy="-1.5707963267948966 0 0"/></joint>
  <link name="thigh_r">
    <inertial><origin xyz="0.05 0.09 -0.01" rpy="0 0 0"/><mass value="0.45"/>
      <inertia ixx="0.0011" ixy="0.0002" ixz="0" iyy="0.0006" iyz="0" izz="0.0014"/></inertial>
    <visual><origin xyz="0 0 0.075" rpy="0 0 0"/><geometry><mesh filename="package://wren_description/meshes/thigh.STL"/></geometry><material name="aluminium"/></visual>
  </link>
  <link name="knee_motor_r">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.2"/>
      <inertia ixx="6e-05" ixy="0" ixz="0" iyy="6e-05" iyz="0" izz="0.0001"/></inertial>
    <visual><origin xyz="0 0 0.060" rpy="0 0 0"/><geometry><mesh filename="package://wren_description/meshes/knee_motor.STL"/></geometry><material name="motor"/></visual>
  </link>
  <joint name="knee_motor_r_fix" type="fixed"><parent link="thigh_r"/><child link="knee_motor_r"/><origin xyz="0.12 0.16 0"/></joint>
  <link name="calf_r">
    <inertial><origin xyz="-0.07 0.07 0.005" rpy="0 0 0"/><mass value="0.3"/>
      <inertia ixx="0.0007" ixy="-0.0001" ixz="0" iyy="0.0004" iyz="0" izz="0.0009"/></inertial>
    <visual><origin xyz="0 0 0.045" rpy="0 0 0"/><geometry><mesh filename="package://wren_description/meshes/calf.STL"/></geometry><material name="aluminium"/></visual>
  </link>
  <link name="wheel_r">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.35"/>
      <inertia ixx="0.0004" ixy="0" ixz="0" iyy="0.0004" iyz="0" izz="0.0007"/></inertial>
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><mesh filename="package://wren_description/meshes/hub.STL"/></geometry><material name="accent"/></visual>
    <collision><geometry><cylinder radius="0.06" length="0.03"/></geometry></collision>
  </link>
  <link name="tire_r">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.15"/>
      <inertia ixx="0.0002" ixy="0" ixz="0" iyy="0.0002" iyz="0" izz="0.0005"/></inertial>
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><mesh filename="package://wren_description/meshes/tire.STL"/></geometry><material name="rubber"/></visual>
    <collision><geometry><cylinder radius="0.08" length="0.035"/></geometry></collision>
  </link>
  <joint name="r_hip_joint" type="revolute"><parent link="base_link"/><child link="thigh_r"/>
    <origin xyz="0 -0.12 -0.03" rpy="-1.5707963267948966 0 0"/><axis xyz="0 0 -1"/>
    <limit lower="-0.8" upper="1.2" effort="12" velocity="20"/></joint>
  <joint name="r_knee_joint" type="revolute"><parent link="thigh_r"/><child link="calf_r"/>
    <origin xyz="0.12 0.16 0"/><axis xyz="0 0 -1"/>
    <limit lower="-0.2" upper="2.5" effort="12" velocity="20"/></joint>
  <joint name="r_wheel_joint" type="revolute"><parent link="calf_r"/><child link="wheel_r"/>
    <origin xyz="-0.12 0.16 0"/><axis xyz="0 0 -1"/>
    <limit lower="0" upper="0" effort="3" velocity="40"/></joint>
  <joint name="r_tire_fix" type="fixed"><parent link="wheel_r"/><child link="tire_r"/></joint>
</robot>
