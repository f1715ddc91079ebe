<?xml version="1.0" ?>
<!-- RotorPy's Crazyflie (rotorpy 3.0.0 from PyPI, rotorpy/vehicles/crazyflie_params.py), in
     quadsim's airframe format, for the term-by-term cross-check tools/rotorpy_check.py.
     Every number as that file gives it:
       mass 0.03 kg; Ixx = Iyy = 1.43e-5, Izz = 2.89e-5 kg m^2, products 0; centre of mass at the
       origin; arm d = 0.043 m, rotors at d (+-0.70710678118, +-0.70710678118, 0):
         r1 (+x,+y), r2 (+x,-y), r3 (-x,-y), r4 (-x,+y);
       rotor_directions [1, -1, 1, -1]: RotorPy's yaw torque is rotor_dir k_m w^2 along +z body,
         so +1 exerts +z on the body = quadsim "cw" (urdf/README.md), -1 = "ccw";
       k_eta = 2.3e-8 N/(rad/s)^2, k_m = 7.8e-10 N m/(rad/s)^2 (Forster 2015);
       k_d = 10.2506e-7 kg/rad (rotor drag), k_z = 7.553e-7 kg/rad (induced inflow),
       k_h = 0 (translational lift), k_flap = 0 (flapping); c_Dx = c_Dy = c_Dz = 0 (no body drag);
       tau_m = 0.072 s (motor response time; Eschmann et al. 2024), one constant both ways;
       rotor speed 0..2500 rad/s.
     RotorPy models no rotor inertia (no gyroscopic or rotor-acceleration term): 0 here. RotorPy
     has no ground effect: none named here. The propeller radius 23.1 mm (gym-pybullet-drones'
     cf2x) is given so that a scenario can turn ground effect on. The collision box is
     quadsim-only: it spans the rotor discs. -->
<robot name="rotorpy_cf">
  <quadsim_rotor name="r1" xyz="0.030405591590740 0.030405591590740 0" spin="cw" thrust_coeff="2.3e-8" torque_coeff="7.8e-10" time_constant="0.072" min_speed="0" max_speed="2500" inertia="0" radius="0.0231348"/>
  <quadsim_rotor name="r2" xyz="0.030405591590740 -0.030405591590740 0" spin="ccw" thrust_coeff="2.3e-8" torque_coeff="7.8e-10" time_constant="0.072" min_speed="0" max_speed="2500" inertia="0" radius="0.0231348"/>
  <quadsim_rotor name="r3" xyz="-0.030405591590740 -0.030405591590740 0" spin="cw" thrust_coeff="2.3e-8" torque_coeff="7.8e-10" time_constant="0.072" min_speed="0" max_speed="2500" inertia="0" radius="0.0231348"/>
  <quadsim_rotor name="r4" xyz="-0.030405591590740 0.030405591590740 0" spin="ccw" thrust_coeff="2.3e-8" torque_coeff="7.8e-10" time_constant="0.072" min_speed="0" max_speed="2500" inertia="0" radius="0.0231348"/>
  <quadsim_aero body_drag="0 0 0" rotor_drag="10.2506e-7" induced_inflow="7.553e-7" translational_lift="0" flapping="0"/>

  <link name="base_link">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <mass value="0.03"/>
      <inertia ixx="1.43e-5" ixy="0" ixz="0" iyy="1.43e-5" iyz="0" izz="2.89e-5"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0.7853982" xyz="0 0 0"/>
      <geometry><box size="0.086 0.006 0.004"/></geometry>
      <material name="black"><color rgba="0.1 0.1 0.1 1"/></material>
    </visual>
    <visual>
      <origin rpy="0 0 -0.7853982" xyz="0 0 0"/>
      <geometry><box size="0.086 0.006 0.004"/></geometry>
      <material name="black"><color rgba="0.1 0.1 0.1 1"/></material>
    </visual>
    <visual>
      <origin rpy="0 0 0" xyz="0 0 0.006"/>
      <geometry><box size="0.03 0.03 0.01"/></geometry>
      <material name="blue"><color rgba="0.2 0.4 0.9 1"/></material>
    </visual>
    <collision>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <geometry><box size="0.107 0.107 0.02"/></geometry>
    </collision>
  </link>
</robot>
