<?xml version="1.0"?>
<!--
  The three-wheeled mobile robot of Dinh et al. (paper Table 1), as simulated by twmr-sim, with a
  swivel caster in place of twmr.urdf's ball caster (everything else as in twmr.urdf).

  base_link's origin is the axle midpoint Q (the paper's reference point), x forward, y left,
  z up; Q stands one wheel radius R = 0.0635 m above the ground.
  Total mass 10.2 kg (paper: m = 10 kg; the caster adds 0.2 kg). COM 4.35 cm behind the axle.
  The swivel caster keeps the ball's mass (0.2 kg), centre of mass and contact point (0.22 m
  behind the axle), so the statics are the same; it adds a swivel, a trail and a rolling wheel.
  Motor limits (our choice, the paper gives none): 5 N·m peak torque, 30 rad/s no-load speed.
-->
<robot name="twmr_swivel">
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

  <!-- Swivel caster: a fork (0.1 kg) turning about a vertical swivel axis 0.195 m behind the
       axle, carrying a wheel r = 0.025 m, 0.02 m wide, 0.1 kg, whose contact trails the swivel
       axis by d = 0.025 m: at the zero position the wheel trails behind the axis, touching the
       ground 0.22 m behind the axle, where twmr.urdf's ball touches it. The fork's centre of mass
       sits above the wheel's, so that the caster's (−0.22, 0, −0.0335) is the ball's.
       The fork is named caster_link (the scene's default robot.caster_link): the swivel's child.
       Wheel, solid cylinder: I_yy = m r^2 / 2 = 3.125e-5, I_xx = I_zz = m (3 r^2 + w^2) / 12
       = 1.896e-5. Fork, a box 0.04 x 0.03 x 0.035 m: I = m/12 (b^2 + c^2), ... -->
  <link name="caster_link">
    <inertial>
      <origin xyz="-0.025 0 -0.025" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="1.771e-5" ixy="0" ixz="0" iyy="2.354e-5" iyz="0" izz="2.083e-5"/>
    </inertial>
    <visual>
      <!-- top plate on the swivel bearing -->
      <origin xyz="0 0 -0.003" rpy="0 0 0"/>
      <geometry><cylinder radius="0.02" length="0.006"/></geometry>
      <material name="caster_grey"/>
    </visual>
    <visual>
      <!-- the two legs of the fork, down to the axle -->
      <origin xyz="-0.0125 0.0135 -0.0205" rpy="0 0.71 0"/>
      <geometry><box size="0.006 0.003 0.038"/></geometry>
      <material name="caster_grey"/>
    </visual>
    <visual>
      <origin xyz="-0.0125 -0.0135 -0.0205" rpy="0 0.71 0"/>
      <geometry><box size="0.006 0.003 0.038"/></geometry>
      <material name="caster_grey"/>
    </visual>
  </link>
  <joint name="caster_swivel_joint" type="continuous">
    <parent link="base_link"/>
    <child link="caster_link"/>
    <origin xyz="-0.195 0 -0.0035" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>

  <link name="caster_wheel_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="1.896e-5" ixy="0" ixz="0" iyy="3.125e-5" iyz="0" izz="1.896e-5"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963 0 0"/>
      <geometry><cylinder radius="0.025" length="0.02"/></geometry>
      <material name="tyre_black"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="1.5707963 0 0"/>
      <geometry><cylinder radius="0.025" length="0.02"/></geometry>
    </collision>
  </link>
  <joint name="caster_wheel_joint" type="continuous">
    <parent link="caster_link"/>
    <child link="caster_wheel_link"/>
    <origin xyz="-0.025 0 -0.035" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
  </joint>
</robot>
