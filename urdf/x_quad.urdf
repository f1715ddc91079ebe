<?xml version="1.0" ?>
<!-- quadsim's own 1 kg X-configuration quad (plausible values, not a measured vehicle).
     Body frame: x forward, y left, z up. Rotors at 0.25 m from the centre on the diagonals
     (0.25 / sqrt 2 = 0.1767767 m per axis): 1 front-right, 2 front-left, 3 back-left,
     4 back-right; 1 and 3 CCW, 2 and 4 CW. kf = 8.5e-6 N s^2, km = 1.36e-7 N m s^2
     (km/kf = 0.016 m), max speed 900 rad/s (6.885 N per rotor, thrust/weight 2.8),
     rotor inertia 3e-5 kg m^2, motor time constant 0.03 s. -->
<robot name="x_quad">
  <quadsim_rotor name="front_right" xyz="0.1767767 -0.1767767 0" axis="0 0 1" spin="ccw" thrust_coeff="8.5e-6" torque_coeff="1.36e-7" time_constant="0.03" min_speed="0" max_speed="900" inertia="3e-5"/>
  <quadsim_rotor name="front_left" xyz="0.1767767 0.1767767 0" axis="0 0 1" spin="cw" thrust_coeff="8.5e-6" torque_coeff="1.36e-7" time_constant="0.03" min_speed="0" max_speed="900" inertia="3e-5"/>
  <quadsim_rotor name="back_left" xyz="-0.1767767 0.1767767 0" axis="0 0 1" spin="ccw" thrust_coeff="8.5e-6" torque_coeff="1.36e-7" time_constant="0.03" min_speed="0" max_speed="900" inertia="3e-5"/>
  <quadsim_rotor name="back_right" xyz="-0.1767767 -0.1767767 0" axis="0 0 1" spin="cw" thrust_coeff="8.5e-6" torque_coeff="1.36e-7" time_constant="0.03" min_speed="0" max_speed="900" inertia="3e-5"/>

  <link name="base_link">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 -0.01"/>
      <mass value="1.0"/>
      <inertia ixx="0.0082" ixy="0" ixz="0" iyy="0.0082" iyz="0" izz="0.0149"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0.7853982" xyz="0 0 0"/>
      <geometry><box size="0.5 0.025 0.012"/></geometry>
      <material name="black"><color rgba="0.1 0.1 0.1 1"/></material>
    </visual>
    <visual>
      <origin rpy="0 0 -0.7853982" xyz="0 0 0"/>
      <geometry><box size="0.5 0.025 0.012"/></geometry>
      <material name="black"><color rgba="0.1 0.1 0.1 1"/></material>
    </visual>
    <visual>
      <origin rpy="0 0 0" xyz="0 0 0.02"/>
      <geometry><box size="0.12 0.08 0.04"/></geometry>
      <material name="orange"><color rgba="0.9 0.5 0.1 1"/></material>
    </visual>
    <collision>
      <origin rpy="0 0 0" xyz="0 0 0.01"/>
      <geometry><box size="0.5 0.5 0.06"/></geometry>
    </collision>
  </link>
</robot>
