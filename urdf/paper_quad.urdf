<?xml version="1.0" ?>
<!-- The paper's airframe ("Integral terminal sliding mode fault tolerant control of quadcopter
     UAV systems", Table 2 with the corrections of shared/design/paper-notes.md), '+' configuration.
     Body frame: x forward, y left, z up. Rotor order and spins: see urdf/README.md.
     Rotor 1 at -x, 2 at -y, 3 at +x, 4 at +y (L = 0.1 m) so that, with thrust along +z,
     U2 = (F4 - F2) L is the torque about +x and U3 = (F1 - F3) L the torque about +y;
     rotors 1 and 3 CCW, 2 and 4 CW so that U4 = -tau1 + tau2 - tau3 + tau4 about +z.
     max_speed = sqrt(3.625 N / 2.9842e-5 N s^2) rad/s (3.625 N per rotor). Rotor inertia: the
     paper's Jr = 6e-5 kg m^2; motor time constant 0.02 s both ways: a guess (eq. (1) has no motor
     lag). No aerodynamic coefficients: the rigid plant flies the collision box's drag (Cd = 1, a
     guess; docs/aerodynamics.md). -->
<robot name="paper_quad">
  <quadsim_rotor name="rotor1" xyz="-0.1 0 0" axis="0 0 1" spin="ccw" thrust_coeff="2.9842e-5" torque_coeff="3.2320e-7" time_constant="0.02" min_speed="0" max_speed="348.52990060516106" inertia="6e-5"/>
  <quadsim_rotor name="rotor2" xyz="0 -0.1 0" axis="0 0 1" spin="cw" thrust_coeff="2.9842e-5" torque_coeff="3.2320e-7" time_constant="0.02" min_speed="0" max_speed="348.52990060516106" inertia="6e-5"/>
  <quadsim_rotor name="rotor3" xyz="0.1 0 0" axis="0 0 1" spin="ccw" thrust_coeff="2.9842e-5" torque_coeff="3.2320e-7" time_constant="0.02" min_speed="0" max_speed="348.52990060516106" inertia="6e-5"/>
  <quadsim_rotor name="rotor4" xyz="0 0.1 0" axis="0 0 1" spin="cw" thrust_coeff="2.9842e-5" torque_coeff="3.2320e-7" time_constant="0.02" min_speed="0" max_speed="348.52990060516106" inertia="6e-5"/>

  <link name="base_link">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <mass value="0.74"/>
      <inertia ixx="0.004" ixy="0" ixz="0" iyy="0.004" iyz="0" izz="0.0084"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <geometry><box size="0.22 0.02 0.01"/></geometry>
      <material name="red"><color rgba="0.8 0.1 0.1 1"/></material>
    </visual>
    <visual>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <geometry><box size="0.02 0.22 0.01"/></geometry>
      <material name="grey"><color rgba="0.3 0.3 0.3 1"/></material>
    </visual>
    <visual>
      <origin rpy="0 0 0" xyz="0 0 0.015"/>
      <geometry><cylinder radius="0.04" length="0.03"/></geometry>
      <material name="grey"><color rgba="0.3 0.3 0.3 1"/></material>
    </visual>
    <collision>
      <origin rpy="0 0 0" xyz="0 0 0.01"/>
      <geometry><cylinder radius="0.15" length="0.05"/></geometry>
    </collision>
  </link>
</robot>
