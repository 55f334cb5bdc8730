<?xml version="1.0"?>
<!--
  Two wheel-legged robot of Xin et al., IEEE Access 2019, Section IV.
  World and link frames follow ROS REP-103: x forward, y left, z up. Every joint turns about +y
  (pitch); a positive joint angle turns the child nose-down relative to its parent.
  At zero joint angles the legs hang straight down from the hips.

  wlr-studio builds both the physics and the controller's model from this file at start-up:
    masses            <inertial><mass>
    link lengths      the <origin> of the knee joint (thigh length) and the wheel joint (crus length)
    wheel radius      the wheel's <collision><cylinder radius>
    hip attachment    the <origin> of the hip joints (the paper's bP_i; z_1 = -0.1 m: the torso's bottom face)
    torso size        the torso's <collision><box size>
  The <inertia> elements are read as given; they hold the shapes' solid-body tensors (solid box,
  solid cylinders) at full precision. A scenario's [robot] override of a link's mass or length
  derives that link's tensor from its shape again.
-->
<robot name="wlr">
  <link name="torso">
    <inertial>
      <origin xyz="0 0 0"/>
      <mass value="40.0"/>
      <!-- solid box 0.3 x 0.2 x 0.2 m -->
      <inertia ixx="0.2666666666666667" iyy="0.43333333333333335" izz="0.43333333333333335" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual><geometry><box size="0.3 0.2 0.2"/></geometry></visual>
    <collision><geometry><box size="0.3 0.2 0.2"/></geometry></collision>
  </link>

  <link name="thigh_l">
    <inertial>
      <origin xyz="0 0 -0.25"/>
      <mass value="1.0"/>
      <inertia ixx="0.02105833333333333" iyy="0.02105833333333333" izz="0.00045" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual><origin xyz="0 0 -0.25"/><geometry><cylinder radius="0.03" length="0.5"/></geometry></visual>
    <collision><origin xyz="0 0 -0.25"/><geometry><cylinder radius="0.03" length="0.5"/></geometry></collision>
  </link>
  <link name="crus_l">
    <inertial>
      <origin xyz="0 0 -0.25"/>
      <mass value="1.0"/>
      <inertia ixx="0.02105833333333333" iyy="0.02105833333333333" izz="0.00045" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual><origin xyz="0 0 -0.25"/><geometry><cylinder radius="0.03" length="0.5"/></geometry></visual>
    <collision><origin xyz="0 0 -0.25"/><geometry><cylinder radius="0.03" length="0.5"/></geometry></collision>
  </link>
  <link name="wheel_l">
    <inertial>
      <origin xyz="0 0 0"/>
      <mass value="2.0"/>
      <!-- solid cylinder r 0.15 m, width 0.04 m, axis y -->
      <inertia ixx="0.011516666666666666" iyy="0.0225" izz="0.011516666666666666" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual><origin rpy="1.5707963 0 0"/><geometry><cylinder radius="0.15" length="0.04"/></geometry></visual>
    <collision><origin rpy="1.5707963 0 0"/><geometry><cylinder radius="0.15" length="0.04"/></geometry></collision>
  </link>

  <link name="thigh_r">
    <inertial>
      <origin xyz="0 0 -0.25"/>
      <mass value="1.0"/>
      <inertia ixx="0.02105833333333333" iyy="0.02105833333333333" izz="0.00045" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual><origin xyz="0 0 -0.25"/><geometry><cylinder radius="0.03" length="0.5"/></geometry></visual>
    <collision><origin xyz="0 0 -0.25"/><geometry><cylinder radius="0.03" length="0.5"/></geometry></collision>
  </link>
  <link name="crus_r">
    <inertial>
      <origin xyz="0 0 -0.25"/>
      <mass value="1.0"/>
      <inertia ixx="0.02105833333333333" iyy="0.02105833333333333" izz="0.00045" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual><origin xyz="0 0 -0.25"/><geometry><cylinder radius="0.03" length="0.5"/></geometry></visual>
    <collision><origin xyz="0 0 -0.25"/><geometry><cylinder radius="0.03" length="0.5"/></geometry></collision>
  </link>
  <link name="wheel_r">
    <inertial>
      <origin xyz="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.011516666666666666" iyy="0.0225" izz="0.011516666666666666" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual><origin rpy="1.5707963 0 0"/><geometry><cylinder radius="0.15" length="0.04"/></geometry></visual>
    <collision><origin rpy="1.5707963 0 0"/><geometry><cylinder radius="0.15" length="0.04"/></geometry></collision>
  </link>

  <joint name="hip_l" type="revolute">
    <parent link="torso"/><child link="thigh_l"/>
    <origin xyz="0 0.15 -0.1"/><axis xyz="0 1 0"/>
    <limit lower="-3.14" upper="3.14" effort="300" velocity="30"/>
  </joint>
  <joint name="knee_l" type="revolute">
    <parent link="thigh_l"/><child link="crus_l"/>
    <origin xyz="0 0 -0.5"/><axis xyz="0 1 0"/>
    <limit lower="-3.14" upper="3.14" effort="300" velocity="30"/>
  </joint>
  <joint name="wheel_l" type="continuous">
    <parent link="crus_l"/><child link="wheel_l"/>
    <origin xyz="0 0.05 -0.5"/><axis xyz="0 1 0"/>
    <limit effort="300" velocity="60"/>
  </joint>
  <joint name="hip_r" type="revolute">
    <parent link="torso"/><child link="thigh_r"/>
    <origin xyz="0 -0.15 -0.1"/><axis xyz="0 1 0"/>
    <limit lower="-3.14" upper="3.14" effort="300" velocity="30"/>
  </joint>
  <joint name="knee_r" type="revolute">
    <parent link="thigh_r"/><child link="crus_r"/>
    <origin xyz="0 0 -0.5"/><axis xyz="0 1 0"/>
    <limit lower="-3.14" upper="3.14" effort="300" velocity="30"/>
  </joint>
  <joint name="wheel_r" type="continuous">
    <parent link="crus_r"/><child link="wheel_r"/>
    <origin xyz="0 -0.05 -0.5"/><axis xyz="0 1 0"/>
    <limit effort="300" velocity="60"/>
  </joint>
</robot>
