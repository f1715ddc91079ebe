<?xml version="1.0" ?>
<!-- quadsim's own 1.6 kg hexarotor (plausible values of an F550-class frame, not a measured
     vehicle). Body frame: x forward, y left, z up. Six rotors at 0.275 m from the centre at
     30, 90, ..., 330 deg from +x (r1 at 30 deg, counter-clockwise seen from above), spins alternating: r1, r3, r5 counter-clockwise, r2, r4, r6 clockwise.
     kf = 6e-6 N s^2, km = 9.6e-8 N m s^2 (km/kf = 0.016 m), max speed 979.4 rad/s
     (thrust/weight 2.2), rotor inertia 2.5e-5 kg m^2, motor time constant 0.03 s;
     inertia 0.022, 0.022, 0.040 kg m^2. -->
<robot name="hex">
  <quadsim_rotor name="r1" xyz="0.2381570 0.1375000 0" axis="0 0 1" spin="ccw" thrust_coeff="6e-06" torque_coeff="9.6e-08" time_constant="0.03" min_speed="0" max_speed="979.3876" inertia="2.5e-05"/>
  <quadsim_rotor name="r2" xyz="0.0000000 0.2750000 0" axis="0 0 1" spin="cw" thrust_coeff="6e-06" torque_coeff="9.6e-08" time_constant="0.03" min_speed="0" max_speed="979.3876" inertia="2.5e-05"/>
  <quadsim_rotor name="r3" xyz="-0.2381570 0.1375000 0" axis="0 0 1" spin="ccw" thrust_coeff="6e-06" torque_coeff="9.6e-08" time_constant="0.03" min_speed="0" max_speed="979.3876" inertia="2.5e-05"/>
  <quadsim_rotor name="r4" xyz="-0.2381570 -0.1375000 0" axis="0 0 1" spin="cw" thrust_coeff="6e-06" torque_coeff="9.6e-08" time_constant="0.03" min_speed="0" max_speed="979.3876" inertia="2.5e-05"/>
  <quadsim_rotor name="r5" xyz="-0.0000000 -0.2750000 0" axis="0 0 1" spin="ccw" thrust_coeff="6e-06" torque_coeff="9.6e-08" time_constant="0.03" min_speed="0" max_speed="979.3876" inertia="2.5e-05"/>
  <quadsim_rotor name="r6" xyz="0.2381570 -0.1375000 0" axis="0 0 1" spin="cw" thrust_coeff="6e-06" torque_coeff="9.6e-08" time_constant="0.03" min_speed="0" max_speed="979.3876" inertia="2.5e-05"/>

  <link name="base_link">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <mass value="1.6"/>
      <inertia ixx="0.022" ixy="0" ixz="0" iyy="0.022" iyz="0" izz="0.040"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0.5235988" xyz="0.1190785 0.0687500 0"/>
      <geometry><box size="0.275 0.02 0.012"/></geometry>
      <material name="black"><color rgba="0.1 0.1 0.1 1"/></material>
    </visual>
    <visual>
      <origin rpy="0 0 1.5707963" xyz="0.0000000 0.1375000 0"/>
      <geometry><box size="0.275 0.02 0.012"/></geometry>
      <material name="black"><color rgba="0.1 0.1 0.1 1"/></material>
    </visual>
    <visual>
      <origin rpy="0 0 2.6179939" xyz="-0.1190785 0.0687500 0"/>
      <geometry><box size="0.275 0.02 0.012"/></geometry>
      <material name="black"><color rgba="0.1 0.1 0.1 1"/></material>
    </visual>
    <visual>
      <origin rpy="0 0 3.6651914" xyz="-0.1190785 -0.0687500 0"/>
      <geometry><box size="0.275 0.02 0.012"/></geometry>
      <material name="black"><color rgba="0.1 0.1 0.1 1"/></material>
    </visual>
    <visual>
      <origin rpy="0 0 4.7123890" xyz="-0.0000000 -0.1375000 0"/>
      <geometry><box size="0.275 0.02 0.012"/></geometry>
      <material name="black"><color rgba="0.1 0.1 0.1 1"/></material>
    </visual>
    <visual>
      <origin rpy="0 0 5.7595865" xyz="0.1190785 -0.0687500 0"/>
      <geometry><box size="0.275 0.02 0.012"/></geometry>
      <material name="black"><color rgba="0.1 0.1 0.1 1"/></material>
    </visual>
    <visual>
      <origin rpy="0 0 0" xyz="0 0 0.02"/>
      <geometry><cylinder radius="0.08" length="0.04"/></geometry>
      <material name="orange"><color rgba="0.9 0.5 0.1 1"/></material>
    </visual>
    <collision>
      <origin rpy="0 0 0" xyz="0 0 0.01"/>
      <geometry><cylinder radius="0.3" length="0.06"/></geometry>
    </collision>
  </link>
</robot>
