<?xml version="1.0" ?>
<!-- quadsim's 0.83 kg racing quad, X configuration, in the gym-pybullet-drones convention
     (<properties> with kf, km per RPM^2; rotor positions in the zero-mass links prop0..prop3;
     the loader's spins: prop0 and prop2 counter-clockwise, prop1 and prop3 clockwise).
     Parameters of gym-pybullet-drones' racer (DroneModel.RACE, MIT licence): mass 0.830 kg,
     inertia 0.003113 kg m^2 about each axis, kf = 8.47e-9 N/RPM^2, km = 2.13e-11 N m/RPM^2,
     arm 0.109 m (rotors at +-0.077 m on both axes), thrust-to-weight 4.17, propeller radius
     127 mm. The loader adds its defaults for what the convention has no field for: motor time
     constant 0.02 s, rotor inertia 0.5 % of Izz. Visual: simple shapes. -->
<robot name="racer">
  <properties arm="0.109" kf="8.47e-09" km="2.13e-11" thrust2weight="4.17" max_speed_kmh="200" gnd_eff_coeff="0" prop_radius="0.127" drag_coeff_xy="0" drag_coeff_z="0" dw_coeff_1="0" dw_coeff_2="0" dw_coeff_3="1"/>

  <link name="base_link">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <mass value="0.83"/>
      <inertia ixx="0.003113" ixy="0" ixz="0" iyy="0.003113" iyz="0" izz="0.003113"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0.7853982" xyz="0 0 0"/>
      <geometry><box size="0.2178 0.02 0.02"/></geometry>
      <material name="frame"><color rgba="0.15 0.15 0.15 1"/></material>
    </visual>
    <visual>
      <origin rpy="0 0 -0.7853982" xyz="0 0 0"/>
      <geometry><box size="0.2178 0.02 0.02"/></geometry>
      <material name="frame"><color rgba="0.15 0.15 0.15 1"/></material>
    </visual>
    <visual>
      <origin rpy="0 0 0" xyz="0 0 0.005"/>
      <geometry><box size="0.09 0.09 0.03"/></geometry>
      <material name="core"><color rgba="0.9 0.5 0.1 1"/></material>
    </visual>
    <collision>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <geometry><cylinder radius="0.18" length="0.075"/></geometry>
    </collision>
  </link>

  <link name="prop0_link">
    <inertial>
      <origin rpy="0 0 0" xyz="0.077 -0.077 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0.077 -0.077 0.005"/>
      <geometry><cylinder radius="0.127" length="0.002"/></geometry>
      <material name="prop"><color rgba="0.2 0.2 0.2 0.6"/></material>
    </visual>
  </link>
  <joint name="prop0_joint" type="fixed">
    <parent link="base_link"/>
    <child link="prop0_link"/>
  </joint>

  <link name="prop1_link">
    <inertial>
      <origin rpy="0 0 0" xyz="-0.077 -0.077 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="-0.077 -0.077 0.005"/>
      <geometry><cylinder radius="0.127" length="0.002"/></geometry>
      <material name="prop"><color rgba="0.2 0.2 0.2 0.6"/></material>
    </visual>
  </link>
  <joint name="prop1_joint" type="fixed">
    <parent link="base_link"/>
    <child link="prop1_link"/>
  </joint>

  <link name="prop2_link">
    <inertial>
      <origin rpy="0 0 0" xyz="-0.077 0.077 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="-0.077 0.077 0.005"/>
      <geometry><cylinder radius="0.127" length="0.002"/></geometry>
      <material name="prop"><color rgba="0.2 0.2 0.2 0.6"/></material>
    </visual>
  </link>
  <joint name="prop2_joint" type="fixed">
    <parent link="base_link"/>
    <child link="prop2_link"/>
  </joint>

  <link name="prop3_link">
    <inertial>
      <origin rpy="0 0 0" xyz="0.077 0.077 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0.077 0.077 0.005"/>
      <geometry><cylinder radius="0.127" length="0.002"/></geometry>
      <material name="prop"><color rgba="0.2 0.2 0.2 0.6"/></material>
    </visual>
  </link>
  <joint name="prop3_joint" type="fixed">
    <parent link="base_link"/>
    <child link="prop3_link"/>
  </joint>

</robot>
