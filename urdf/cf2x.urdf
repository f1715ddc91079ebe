<?xml version="1.0" ?>
<!-- quadsim's Crazyflie 2.x, X configuration, in the gym-pybullet-drones convention
     (<properties> with kf, km per RPM^2; rotor positions in the zero-mass links prop0..prop3;
     the loader's spins: prop0 and prop2 counter-clockwise, prop1 and prop3 clockwise).
     Parameters as published and used by gym-pybullet-drones (DroneModel.CF2X, MIT licence):
     mass 0.027 kg, inertia 1.4e-5, 1.4e-5, 2.17e-5 kg m^2 (Landry 2015, MIT), kf = 3.16e-10 N/RPM^2,
     km = 7.94e-12 N m/RPM^2 (Foerster 2015, ETH), arm 0.0397 m (rotors at +-0.028 m on both axes),
     thrust-to-weight 2.25, propeller radius 23.1 mm; aerodynamics as gym-pybullet-drones' cf2x.urdf:
     drag_coeff_xy = 9.1785e-7, drag_coeff_z = 10.311e-7 kg/rad (rotor drag and inflow, Foerster 2015),
     gnd_eff_coeff = 11.36859 (its empirical ground effect, after Shi et al. 2019), downwash
     coefficients (read and not used: one vehicle). The loader adds its defaults for what the
     convention has no field for: motor time constant 0.02 s (a guess; RotorPy's Crazyflie has
     0.072 s), rotor inertia 0.5 % of Izz (a guess).
     Visual: simple shapes (not the Bitcraze mesh). -->
<robot name="cf2x">
  <properties arm="0.0397" kf="3.16e-10" km="7.94e-12" thrust2weight="2.25" max_speed_kmh="30" gnd_eff_coeff="11.36859" prop_radius="0.0231348" drag_coeff_xy="9.1785e-7" drag_coeff_z="10.311e-7" dw_coeff_1="2267.18" dw_coeff_2=".16" dw_coeff_3="-.11"/>

  <link name="base_link">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <mass value="0.027"/>
      <inertia ixx="1.4e-05" ixy="0" ixz="0" iyy="1.4e-05" iyz="0" izz="2.17e-05"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0.7853982" xyz="0 0 0"/>
      <geometry><box size="0.0792 0.008 0.008"/></geometry>
      <material name="frame"><color rgba="0.3 0.3 0.3 1"/></material>
    </visual>
    <visual>
      <origin rpy="0 0 -0.7853982" xyz="0 0 0"/>
      <geometry><box size="0.0792 0.008 0.008"/></geometry>
      <material name="frame"><color rgba="0.3 0.3 0.3 1"/></material>
    </visual>
    <visual>
      <origin rpy="0 0 0" xyz="0 0 0.005"/>
      <geometry><box size="0.03 0.03 0.01"/></geometry>
      <material name="core"><color rgba="0.9 0.5 0.1 1"/></material>
    </visual>
    <collision>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.025"/></geometry>
    </collision>
  </link>

  <link name="prop0_link">
    <inertial>
      <origin rpy="0 0 0" xyz="0.028 -0.028 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0.028 -0.028 0.005"/>
      <geometry><cylinder radius="0.0231348" length="0.002"/></geometry>
      <material name="prop"><color rgba="0.2 0.2 0.2 0.6"/></material>
    </visual>
  </link>
  <joint name="prop0_joint" type="fixed">
    <parent link="base_link"/>
    <child link="prop0_link"/>
  </joint>

  <link name="prop1_link">
    <inertial>
      <origin rpy="0 0 0" xyz="-0.028 -0.028 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="-0.028 -0.028 0.005"/>
      <geometry><cylinder radius="0.0231348" length="0.002"/></geometry>
      <material name="prop"><color rgba="0.2 0.2 0.2 0.6"/></material>
    </visual>
  </link>
  <joint name="prop1_joint" type="fixed">
    <parent link="base_link"/>
    <child link="prop1_link"/>
  </joint>

  <link name="prop2_link">
    <inertial>
      <origin rpy="0 0 0" xyz="-0.028 0.028 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="-0.028 0.028 0.005"/>
      <geometry><cylinder radius="0.0231348" length="0.002"/></geometry>
      <material name="prop"><color rgba="0.2 0.2 0.2 0.6"/></material>
    </visual>
  </link>
  <joint name="prop2_joint" type="fixed">
    <parent link="base_link"/>
    <child link="prop2_link"/>
  </joint>

  <link name="prop3_link">
    <inertial>
      <origin rpy="0 0 0" xyz="0.028 0.028 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0.028 0.028 0.005"/>
      <geometry><cylinder radius="0.0231348" length="0.002"/></geometry>
      <material name="prop"><color rgba="0.2 0.2 0.2 0.6"/></material>
    </visual>
  </link>
  <joint name="prop3_joint" type="fixed">
    <parent link="base_link"/>
    <child link="prop3_link"/>
  </joint>

</robot>
