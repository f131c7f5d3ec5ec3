//! A TurtleBot3 Burger as its stock URDF describes it (the same links, joints, origins, masses
//! and collision shapes; primitive visuals in place of its STL meshes), written with or
//! without the `${namespace}` placeholder that the upstream file's ROS 2 versions put before
//! every name.

/// The URDF with every link and joint name prefixed by `prefix` (`""` or `"${namespace}"`).
pub fn burger_urdf(prefix: &str) -> String {
    let p = prefix;
    let wheel = |side: &str, y: f64| {
        format!(
            r#"
  <joint name="{p}wheel_{side}_joint" type="continuous">
    <parent link="{p}base_link"/>
    <child link="{p}wheel_{side}_link"/>
    <origin xyz="0.0 {y} 0.023" rpy="-1.57 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <link name="{p}wheel_{side}_link">
    <visual>
      <geometry><cylinder length="0.018" radius="0.033"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <geometry><cylinder length="0.018" radius="0.033"/></geometry>
    </collision>
    <inertial>
      <mass value="2.8498940e-02"/>
      <inertia ixx="1.1175580e-05" ixy="0" ixz="0" iyy="1.1192413e-05" iyz="0" izz="2.0712558e-05"/>
    </inertial>
  </link>"#
        )
    };
    format!(
        r#"<?xml version="1.0"?>
<robot name="turtlebot3_burger">
  <material name="dark"><color rgba="0.3 0.3 0.3 1.0"/></material>
  <link name="{p}base_footprint"/>
  <joint name="{p}base_joint" type="fixed">
    <parent link="{p}base_footprint"/>
    <child link="{p}base_link"/>
    <origin xyz="0.0 0.0 0.010" rpy="0 0 0"/>
  </joint>
  <link name="{p}base_link">
    <visual>
      <origin xyz="-0.032 0 0.070" rpy="0 0 0"/>
      <geometry><box size="0.140 0.140 0.143"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="-0.032 0 0.070" rpy="0 0 0"/>
      <geometry><box size="0.140 0.140 0.143"/></geometry>
    </collision>
    <inertial>
      <mass value="8.2573504e-01"/>
      <inertia ixx="2.2124416e-03" ixy="-1.2294101e-05" ixz="3.4938785e-05" iyy="2.1193702e-03" iyz="-5.0120904e-06" izz="2.0064271e-03"/>
    </inertial>
  </link>{left}{right}
  <joint name="{p}caster_back_joint" type="fixed">
    <parent link="{p}base_link"/>
    <child link="{p}caster_back_link"/>
    <origin xyz="-0.081 0 -0.004" rpy="-1.57 0 0"/>
  </joint>
  <link name="{p}caster_back_link">
    <collision>
      <origin xyz="0 0.001 0" rpy="0 0 0"/>
      <geometry><box size="0.030 0.009 0.020"/></geometry>
    </collision>
    <inertial>
      <mass value="0.005"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
  </link>
  <joint name="{p}imu_joint" type="fixed">
    <parent link="{p}base_link"/>
    <child link="{p}imu_link"/>
    <origin xyz="-0.032 0 0.068" rpy="0 0 0"/>
  </joint>
  <link name="{p}imu_link"/>
  <joint name="{p}scan_joint" type="fixed">
    <parent link="{p}base_link"/>
    <child link="{p}base_scan"/>
    <origin xyz="-0.032 0 0.172" rpy="0 0 0"/>
  </joint>
  <link name="{p}base_scan">
    <collision>
      <origin xyz="0.015 0 -0.0065" rpy="0 0 0"/>
      <geometry><cylinder length="0.0315" radius="0.055"/></geometry>
    </collision>
    <inertial>
      <mass value="0.114"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
  </link>
</robot>
"#,
        left = wheel("left", 0.08),
        right = wheel("right", -0.08),
    )
}

/// The Burger's link names, as the URDF without placeholders has them.
pub const BURGER_LINKS: [&str; 7] = [
    "base_footprint",
    "base_link",
    "wheel_left_link",
    "wheel_right_link",
    "caster_back_link",
    "imu_link",
    "base_scan",
];
