<?xml version="1.0" ?>
<!-- AdaptiveQuadBench's quadrotor (arXiv 2510.03471), in quadsim's airframe format.
     Source: github.com/Dz298/AdaptiveQuadBench, commit d4c273861aa0ce6750818af0b1b63a2a40408e52
     (2025-11-06, "sync dist"; read from the fork mirrors nswang1994/ and valmik/AdaptiveQuadBench,
     which contain that upstream commit unchanged), file quad_param/quadrotor.py; dynamics in its
     rotorpy submodule github.com/Dz298/rotorpy commit 07e6e2c57d55fc563ac55f9c44153c2769f0ae73,
     file rotorpy/vehicles/multirotor.py.
     Every number, with its line in quad_param/quadrotor.py:
       mass 0.826 kg (l.7); Ixx 0.0047, Iyy 0.005, Izz 0.0074 kg m^2, Ixy = Iyz = Ixz = 0 (l.8-13);
       com (0,0,0) (l.15); arm d = 0.166 m (l.3, l.14);
       rotor positions d*(sin 45, cos 45, 0) etc. (l.29-34) = (+-0.1173797, +-0.1173797, 0) m:
         r1 front-left (+x,+y), r2 front-right (+x,-y), r3 back-right (-x,-y), r4 back-left (-x,+y);
       rotor_directions [1,-1,1,-1] (l.36). rotorpy applies the yaw torque
         M_yaw = rotor_dir * k_m w^2 * (+z body) (multirotor.py l.342), so dir +1 exerts +z on the
         body = quadsim "cw" (README: a cw rotor exerts +km w^2 axis); dir -1 = "ccw".
         => r1 cw, r2 ccw, r3 cw, r4 ccw.
       thrust coefficient k_eta = 7.64e-6 N/(rad/s)^2 (l.55);
       torque coefficient k_m = 7.64e-6 * 0.0140 = 1.0696e-7 N m/(rad/s)^2 (l.56);
       motor time constant tau_m = 0.005 s (l.62; first-order lag, multirotor.py l.261);
       rotor_speed_min 0, rotor_speed_max 1000 rad/s (l.63-64; clip of the command, multirotor.py
         l.221, and of the noisy speed state, l.241) => 7.64 N per rotor, thrust/weight 3.77,
         hover speed sqrt(0.826*9.81/(4*7.64e-6)) = 514.9 rad/s.
       rotor inertia: rotorpy models none (no gyroscopic or rotor-acceleration term in
         multirotor.py _s_dot_fn / compute_body_wrench), so 0 here.
     Aerodynamics (<quadsim_aero> below, multirotor.py l.331 and quadrotor.py l.50-59):
       - rotor drag ("H force") H_i = -w_i * diag(k_d, k_d, k_z) * v_air,i with
         k_d = 1.19e-4, k_z = 2.32e-4 kg/rad (l.57-58), active because Multirotor(aero=True) by
         default (l.61). This is the only path by which AQB's wind acts.
       - parasitic drag: c_Dx = c_Dy = c_Dz = 0 (l.50-52) => none. cd1x/cd1y/cd1z = 0.62
         (l.42-44) are NOT used: the rotorpy fork only reads keys 'cd1_x' etc. (multirotor.py
         l.125), which quadrotor.py lacks.
       - k_flap = 0 (l.59): no flapping moment; no translational lift.
     Not representable in this format (must be set, or is missing, on the quadsim side):
       - motor_noise_std 50 rad/s (l.65): Gaussian noise added to the rotor-speed state after every
         0.01 s step (multirotor.py l.240).
       - no ground: AQB flies in free space from (0,0,0) with rotors at rest.
     The collision box and visuals are quadsim-only (AQB has none; rotor_radius 0.10 m, l.28, is
     for drawing only): box spans the rotor discs, 2*(0.1173797+0.10) = 0.4355 m. -->
<robot name="aqb_quad">
  <quadsim_aero body_drag="0 0 0" rotor_drag="1.19e-4" induced_inflow="2.32e-4" translational_lift="0" flapping="0"/>
  <quadsim_rotor name="r1_front_left" xyz="0.1173797 0.1173797 0" axis="0 0 1" spin="cw" thrust_coeff="7.64e-6" torque_coeff="1.0696e-7" time_constant="0.005" min_speed="0" max_speed="1000" inertia="0"/>
  <quadsim_rotor name="r2_front_right" xyz="0.1173797 -0.1173797 0" axis="0 0 1" spin="ccw" thrust_coeff="7.64e-6" torque_coeff="1.0696e-7" time_constant="0.005" min_speed="0" max_speed="1000" inertia="0"/>
  <quadsim_rotor name="r3_back_right" xyz="-0.1173797 -0.1173797 0" axis="0 0 1" spin="cw" thrust_coeff="7.64e-6" torque_coeff="1.0696e-7" time_constant="0.005" min_speed="0" max_speed="1000" inertia="0"/>
  <quadsim_rotor name="r4_back_left" xyz="-0.1173797 0.1173797 0" axis="0 0 1" spin="ccw" thrust_coeff="7.64e-6" torque_coeff="1.0696e-7" time_constant="0.005" min_speed="0" max_speed="1000" inertia="0"/>

  <link name="base_link">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <mass value="0.826"/>
      <inertia ixx="0.0047" ixy="0" ixz="0" iyy="0.005" iyz="0" izz="0.0074"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0.7853982" xyz="0 0 0"/>
      <geometry><box size="0.332 0.02 0.012"/></geometry>
      <material name="black"><color rgba="0.1 0.1 0.1 1"/></material>
    </visual>
    <visual>
      <origin rpy="0 0 -0.7853982" xyz="0 0 0"/>
      <geometry><box size="0.332 0.02 0.012"/></geometry>
      <material name="black"><color rgba="0.1 0.1 0.1 1"/></material>
    </visual>
    <visual>
      <origin rpy="0 0 0" xyz="0 0 0.02"/>
      <geometry><box size="0.1 0.07 0.04"/></geometry>
      <material name="blue"><color rgba="0.2 0.4 0.9 1"/></material>
    </visual>
    <collision>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <geometry><box size="0.4355 0.4355 0.05"/></geometry>
    </collision>
  </link>
</robot>
