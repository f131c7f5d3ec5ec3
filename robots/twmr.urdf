<?xml version="1.0"?>
<!--
  The three-wheeled mobile robot of Dinh et al. (paper Table 1), as simulated by twmr-sim.

  base_link's origin is the axle midpoint Q (the paper's reference point), x forward, y left,
  z up; Q stands one wheel radius R = 0.0635 m above the ground.
  Total mass 10.2 kg (paper: m = 10 kg; the caster adds 0.2 kg). COM 4.35 cm behind the axle.
  Motor limits (our choice, the paper gives none): 5 N·m peak torque, 30 rad/s no-load speed.
-->
<robot name="twmr">
  <material name="chassis_blue"><color rgba="0.20 0.40 0.80 1.0"/></material>
  <material name="tyre_black"><color rgba="0.12 0.12 0.12 1.0"/></material>
  <material name="caster_grey"><color rgba="0.65 0.65 0.65 1.0"/></material>

  <link name="base_link">
    <inertial>
      <!-- chassis box 0.30 x 0.16 x 0.08 m, 8 kg, centre 0.10 m above the ground -->
      <origin xyz="-0.05 0 0.0365" rpy="0 0 0"/>
      <mass value="8.0"/>
      <!-- box inertia: m/12 (b^2 + c^2), ... -->
      <inertia ixx="0.021333" ixy="0" ixz="0" iyy="0.064267" iyz="0" izz="0.077067"/>
    </inertial>
    <visual>
      <origin xyz="-0.05 0 0.0365" rpy="0 0 0"/>
      <geometry><box size="0.30 0.16 0.08"/></geometry>
      <material name="chassis_blue"/>
    </visual>
    <collision>
      <origin xyz="-0.05 0 0.0365" rpy="0 0 0"/>
      <geometry><box size="0.30 0.16 0.08"/></geometry>
    </collision>
  </link>

  <!-- Wheels: cylinder R = 0.0635 m, width 0.025 m, 1 kg; cylinder axis along the link's y.
       Solid cylinder: I_wy = m R^2 / 2 = 0.0020161; I_wx = I_wz = m (3 R^2 + w^2) / 12 = 0.0010602. -->
  <link name="wheel_left_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.0010602" ixy="0" ixz="0" iyy="0.0020161" iyz="0" izz="0.0010602"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963 0 0"/>
      <geometry><cylinder radius="0.0635" length="0.025"/></geometry>
      <material name="tyre_black"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="1.5707963 0 0"/>
      <geometry><cylinder radius="0.0635" length="0.025"/></geometry>
    </collision>
  </link>
  <joint name="wheel_left_joint" type="continuous">
    <parent link="base_link"/>
    <child link="wheel_left_link"/>
    <origin xyz="0 0.1 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit effort="5.0" velocity="30.0"/>
  </joint>

  <link name="wheel_right_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.0010602" ixy="0" ixz="0" iyy="0.0020161" iyz="0" izz="0.0010602"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963 0 0"/>
      <geometry><cylinder radius="0.0635" length="0.025"/></geometry>
      <material name="tyre_black"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="1.5707963 0 0"/>
      <geometry><cylinder radius="0.0635" length="0.025"/></geometry>
    </collision>
  </link>
  <joint name="wheel_right_joint" type="continuous">
    <parent link="base_link"/>
    <child link="wheel_right_link"/>
    <origin xyz="0 -0.1 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit effort="5.0" velocity="30.0"/>
  </joint>

  <!-- Passive caster: a ball r = 0.03 m, 0.2 kg, touching the ground 0.22 m behind the axle. -->
  <link name="caster_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.2"/>
      <inertia ixx="0.000072" ixy="0" ixz="0" iyy="0.000072" iyz="0" izz="0.000072"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.03"/></geometry>
      <material name="caster_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.03"/></geometry>
    </collision>
  </link>
  <joint name="caster_joint" type="fixed">
    <parent link="base_link"/>
    <child link="caster_link"/>
    <origin xyz="-0.22 0 -0.0335" rpy="0 0 0"/>
  </joint>
</robot>
