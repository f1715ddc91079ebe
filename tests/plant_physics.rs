//! The rigid plant driven directly (`RigidPlant::new` + `Plant::step`), one physics tick at a
//! time: rotor gyroscopics, the reaction to rotor acceleration, the drag torque with motor lag,
//! the motors' first-order response and speed limits, and a vehicle placed below the ground.
//! Each claim is checked on every airframe of `urdf/` and `../shared/anchors/urdf/`.

use quadsim::airframe::{Airframe, Spin, load};
use quadsim::controllers::Command;
use quadsim::plant::{Plant, PlantInput, RigidPlant};
use quadsim::scenario::{BodyDragModel, InitialState, RigidPlantConfig};
use quadsim::world::WorldConfig;

use crate::common::airframes;

/// Physics tick, s (the scenarios' default 1 kHz).
const DT: f64 = 1e-3;

fn airframe(path: &std::path::Path) -> Airframe {
    load(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// No ground, no drag: only the rotors' thrust, torque and inertia act on the body (and
/// gravity `g`); the rotor aerodynamics an airframe file gives (cf2x's rotor drag) are off.
fn free_plant(af: &Airframe, init: &InitialState, g: f64) -> RigidPlant {
    let mut cfg = RigidPlantConfig {
        ground: false,
        drag_coefficient: 0.0,
        ..Default::default()
    };
    cfg.aero.body_drag = BodyDragModel::None;
    cfg.aero.rotor_drag_kg_rad = Some(0.0);
    cfg.aero.induced_inflow_kg_rad = Some(0.0);
    RigidPlant::new(af, &cfg, &WorldConfig::default(), init, g, DT).expect("plant builds")
}

fn at_rest() -> InitialState {
    InitialState {
        position_m: [0.0, 0.0, 10.0],
        velocity_m_s: [0.0; 3],
        euler_rad: [0.0; 3],
        euler_rate_rad_s: [0.0; 3],
    }
}

fn step(plant: &mut RigidPlant, cmd: &Command) {
    let input = PlantInput {
        command: cmd,
        actuator_fault: [0.0; 4],
        disturbance_rad_s2: [0.0; 3],
        wind_m_s: [0.0; 3],
        rotors: &[],
        push: Default::default(),
        battery_cells_lost: 0,
    };
    plant.step(&input, DT);
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// `I^-1 v` for the airframe's (symmetric) inertia tensor, kg m^2.
fn inertia_solve(i: &[[f64; 3]; 3], v: [f64; 3]) -> [f64; 3] {
    let m = nalgebra::Matrix3::from_fn(|r, c| i[r][c]);
    let x = m.lu().solve(&nalgebra::Vector3::from(v)).expect("invertible inertia");
    [x[0], x[1], x[2]]
}

/// Rotor angular momentum `sum I_r spin w axis` in the body frame, N m s.
fn rotor_momentum(af: &Airframe, speeds: &[f64]) -> [f64; 3] {
    let mut h = [0.0; 3];
    for (r, w) in af.rotors.iter().zip(speeds) {
        for (hj, a) in h.iter_mut().zip(r.axis) {
            *hj += r.inertia_kg_m2 * r.spin.rotation_sign() * w * a;
        }
    }
    h
}

/// Body rate after `n` ticks of `cmd`.
fn body_rate_after(plant: &mut RigidPlant, cmd: &Command, n: usize) -> [f64; 3] {
    for _ in 0..n {
        step(plant, cmd);
    }
    plant.state().body_rate_rad_s
}

fn diff(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn norm(a: [f64; 3]) -> f64 {
    a.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// Body rate after `t_s` of Euler's equations `I omega_dot = h x omega - omega x I omega`
/// (constant rotor momentum `h`), by RK4 with 10 us steps: the reference solution.
fn euler_equations(i: &[[f64; 3]; 3], h: [f64; 3], omega0: [f64; 3], t_s: f64) -> [f64; 3] {
    let f = |w: [f64; 3]| {
        let iw: [f64; 3] = std::array::from_fn(|r| (0..3).map(|c| i[r][c] * w[c]).sum());
        inertia_solve(i, diff(cross(h, w), cross(w, iw)))
    };
    let n = (t_s / 1e-5).round() as usize;
    let dt = t_s / n as f64;
    let mut w = omega0;
    let add = |a: [f64; 3], b: [f64; 3], s: f64| -> [f64; 3] { std::array::from_fn(|k| a[k] + s * b[k]) };
    for _ in 0..n {
        let k1 = f(w);
        let k2 = f(add(w, k1, dt / 2.0));
        let k3 = f(add(w, k2, dt / 2.0));
        let k4 = f(add(w, k3, dt));
        w = std::array::from_fn(|k| w[k] + dt / 6.0 * (k1[k] + 2.0 * k2[k] + 2.0 * k3[k] + k4[k]));
    }
    w
}

#[test]
fn spinning_rotors_under_a_body_rate_give_the_gyroscopic_torque_h_cross_omega() {
    // With the body (plus rotors) free of external torques, d/dt (I omega + h) = 0 in the
    // inertial frame, i.e. I omega_dot = h x omega - h_dot - omega x I omega in the body frame.
    // The rotors turn at constant speed (h_dot = 0) and only the counter-clockwise ones carry
    // inertia, so h != 0 while their drag torques still balance. A twin plant with massless
    // rotors feels every other torque (thrust moments, drag, the body's own omega x I omega);
    // the difference of the two is the rotors' gyroscopic effect, compared with the same
    // difference of the exact solutions of Euler's equations. h is chosen to precess the body
    // rate by about 1 rad in 0.25 s (Omega = |h| / I = 4 rad/s): a sign error reverses the
    // precession, a missing term leaves none. rapier's first-order step errs by about
    // N (Omega dt)^2 = 0.4 % of the change: 2 % is allowed.
    for path in airframes() {
        let rel = path.display();
        let mut af = airframe(&path);
        let w = af.hover_speed_rad_s();
        let inertia = af.inertia_kg_m2;
        let i_min = (0..3).map(|k| inertia[k][k]).fold(f64::INFINITY, f64::min);
        let n_ccw = af.rotors.iter().filter(|r| r.spin == Spin::Ccw).count() as f64;
        let (precession_rad_s, t) = (4.0, 0.25);
        let i_rotor = precession_rad_s * i_min / (n_ccw * w);
        let mut massless = af.clone();
        for (r, m) in af.rotors.iter_mut().zip(massless.rotors.iter_mut()) {
            r.inertia_kg_m2 = if r.spin == Spin::Ccw { i_rotor } else { 0.0 };
            m.inertia_kg_m2 = 0.0;
        }
        let speeds = vec![w; af.rotors.len()];
        let h = rotor_momentum(&af, &speeds);
        // A roll-and-pitch rate (at zero attitude body rates equal Euler rates).
        let omega0 = [1.0, -0.5, 0.0];
        let init = InitialState {
            euler_rate_rad_s: omega0,
            ..at_rest()
        };
        let cmd = Command::RotorSpeeds(speeds.clone());
        let n = (t / DT).round() as usize;
        let mut with = free_plant(&af, &init, 0.0);
        with.force_model_mut().set_rotor_speeds(&speeds);
        let mut without = free_plant(&massless, &init, 0.0);
        without.force_model_mut().set_rotor_speeds(&speeds);
        let gyro = diff(
            body_rate_after(&mut with, &cmd, n),
            body_rate_after(&mut without, &cmd, n),
        );
        let expect = diff(
            euler_equations(&inertia, h, omega0, t),
            euler_equations(&inertia, [0.0; 3], omega0, t),
        );
        let err = norm(diff(gyro, expect));
        assert!(
            norm(expect) > 0.5 && err < 0.02 * norm(expect),
            "{rel}: gyroscopic rate change {gyro:?}, expected from h x omega {expect:?}"
        );
    }
}

#[test]
fn accelerating_rotors_spin_the_body_the_other_way_by_their_momentum() {
    // Angular momentum is conserved: rotors spun up from rest to w leave the body with
    // I omega = -h(w). Only the counter-clockwise rotors spin (their drag torque is the same
    // in a twin plant with massless rotors, which is subtracted); after 10 time constants.
    for path in airframes() {
        let rel = path.display();
        let af = airframe(&path);
        let mut massless = af.clone();
        for r in &mut massless.rotors {
            r.inertia_kg_m2 = 0.0;
        }
        let tau = af.rotors.iter().map(|r| r.time_constant_s).fold(0.0, f64::max);
        let w = 0.8
            * af.rotors
                .iter()
                .map(|r| r.max_speed_rad_s)
                .fold(f64::INFINITY, f64::min);
        let speeds: Vec<f64> = af
            .rotors
            .iter()
            .map(|r| if r.spin == Spin::Ccw { w } else { 0.0 })
            .collect();
        let cmd = Command::RotorSpeeds(speeds);
        let n = ((10.0 * tau).max(0.01) / DT).round() as usize;
        let mut with = free_plant(&af, &at_rest(), 0.0);
        let mut without = free_plant(&massless, &at_rest(), 0.0);
        let reaction = diff(
            body_rate_after(&mut with, &cmd, n),
            body_rate_after(&mut without, &cmd, n),
        );
        let reached = with.applied().rotor_speeds_rad_s.clone();
        let h = rotor_momentum(&af, &reached);
        let expect = inertia_solve(&af.inertia_kg_m2, h).map(|x| -x);
        let err = norm(diff(reaction, expect));
        assert!(
            norm(expect) > 1e-3 && err < 1e-3 * norm(expect),
            "{rel}: body rate from the rotors' spin-up {reaction:?}, expected -I^-1 h = {expect:?}"
        );
    }
}

#[test]
fn motors_follow_a_step_with_the_urdf_time_constant_and_stop_at_their_speed_limits() {
    for path in airframes() {
        let rel = path.display();
        let af = airframe(&path);
        let n_rotors = af.rotors.len();
        let w_max = af
            .rotors
            .iter()
            .map(|r| r.max_speed_rad_s)
            .fold(f64::INFINITY, f64::min);
        let target = 0.5 * w_max;
        let mut plant = free_plant(&af, &at_rest(), 9.81);
        let cmd = Command::RotorSpeeds(vec![target; n_rotors]);
        let tau_max = af.rotors.iter().map(|r| r.time_constant_s).fold(0.0, f64::max);
        let ticks = ((5.0 * tau_max) / DT).ceil() as usize;
        for k in 1..=ticks {
            step(&mut plant, &cmd);
            let t = k as f64 * DT;
            for (r, w) in af.rotors.iter().zip(&plant.applied().rotor_speeds_rad_s) {
                // w(t) = w_c (1 - exp(-t / tau)), exactly at the ticks for a held command.
                let expect = target * (1.0 - (-t / r.time_constant_s).exp());
                assert!(
                    (w - expect).abs() < 1e-9 * target,
                    "{rel} {}: w({t}) = {w}, first-order lag with tau = {} s gives {expect}",
                    r.name,
                    r.time_constant_s
                );
            }
        }
        // Above the limit: the motor settles at its maximum and never passes it.
        let cmd = Command::RotorSpeeds(vec![3.0 * w_max; n_rotors]);
        for _ in 0..((20.0 * tau_max) / DT).ceil() as usize {
            step(&mut plant, &cmd);
            for (r, w) in af.rotors.iter().zip(&plant.applied().rotor_speeds_rad_s) {
                assert!(*w <= r.max_speed_rad_s, "{rel} {}: {w} above its maximum", r.name);
            }
        }
        for (r, w) in af.rotors.iter().zip(&plant.applied().rotor_speeds_rad_s) {
            assert!(
                (w - r.max_speed_rad_s).abs() < 1e-6 * r.max_speed_rad_s,
                "{rel} {}: settled at {w}, maximum {}",
                r.name,
                r.max_speed_rad_s
            );
        }
        // A wrench far beyond the airframe's authority is mixed within the limits.
        let cmd = Command::Wrench([1e6, 1e3, -1e3, 1e3]);
        step(&mut plant, &cmd);
        for (r, w) in af.rotors.iter().zip(&plant.applied().rotor_speeds_rad_s) {
            assert!(
                *w >= r.min_speed_rad_s && *w <= r.max_speed_rad_s,
                "{rel} {}: {w}",
                r.name
            );
        }
    }
}

#[test]
fn x_quad_time_constant_and_minimum_speed_are_those_of_the_file() {
    // The time constant is read from the URDF (0.03 s): at t = tau the motor is at 1 - 1/e.
    let af = airframe(&crate::common::airframe_path("urdf/x_quad.urdf"));
    assert!(af.rotors.iter().all(|r| r.time_constant_s == 0.03));
    let mut plant = free_plant(&af, &at_rest(), 9.81);
    let cmd = Command::RotorSpeeds(vec![600.0; 4]);
    for _ in 0..30 {
        step(&mut plant, &cmd);
    }
    let w = plant.applied().rotor_speeds_rad_s[0];
    assert!((w / 600.0 - (1.0 - (-1.0f64).exp())).abs() < 1e-9, "w(tau) = {w}");
    // A minimum speed holds the motor up even when commanded to stop.
    let mut slow = af.clone();
    for r in &mut slow.rotors {
        r.min_speed_rad_s = 150.0;
    }
    let mut plant = free_plant(&slow, &at_rest(), 9.81);
    plant.force_model_mut().set_rotor_speeds(&[400.0; 4]);
    let stop = Command::RotorSpeeds(vec![-50.0; 4]);
    for _ in 0..300 {
        step(&mut plant, &stop);
        assert!(plant.applied().rotor_speeds_rad_s.iter().all(|w| *w >= 150.0));
    }
    // It relaxes from 400 towards the minimum with the same lag: 150 + 250 exp(-0.3 / 0.03).
    let w = plant.applied().rotor_speeds_rad_s[0];
    let expect = 150.0 + 250.0 * (-10.0f64).exp();
    assert!(
        (w - expect).abs() < 1e-9,
        "w = {w}, lag towards the minimum gives {expect}"
    );
}

#[test]
fn a_stronger_drag_torque_on_one_rotor_yaws_against_its_spin_through_the_motor_lag() {
    // x_quad rotor 1 (front_right) spins counter-clockwise, so its reaction torque points
    // along -z. Doubling its torque coefficient, with all four rotors commanded from rest to
    // the hover speed W, leaves the net torque -km w(t)^2 on z (the rotors' momenta and their
    // accelerations cancel pairwise). With w_k = W (1 - exp(-k dt / tau)) after tick k, the
    // yaw rate after n ticks is -(km / Izz) dt sum w_k^2. Without the motor lag it would be
    // 29 % larger over these 0.2 s; with the wrong Izz 0.018 it would be 17 % smaller.
    let mut af = airframe(&crate::common::airframe_path("urdf/x_quad.urdf"));
    let izz = af.inertia_kg_m2[2][2];
    assert_eq!(izz, 0.0149, "x_quad.urdf izz");
    let km = af.rotors[0].torque_coeff_nm_s2;
    af.rotors[0].torque_coeff_nm_s2 = 2.0 * km;
    let tau = af.rotors[0].time_constant_s;
    let w = (9.81 / 4.0 / af.rotors[0].thrust_coeff_n_s2).sqrt();
    let mut plant = free_plant(&af, &at_rest(), 9.81);
    let cmd = Command::RotorSpeeds(vec![w; 4]);
    let n = 200;
    let r = body_rate_after(&mut plant, &cmd, n)[2];
    let sum: f64 = (1..=n)
        .map(|k| (w * (1.0 - (-(k as f64) * DT / tau).exp())).powi(2))
        .sum();
    let expect = -km / izz * DT * sum;
    assert!(r < 0.0, "yaw rate {r} should be negative");
    // The rapier step integrates a constant torque about a principal axis exactly.
    assert!((r - expect).abs() < 1e-3 * expect.abs(), "yaw rate {r} vs {expect}");
}

#[test]
fn a_vehicle_placed_below_the_ground_is_lifted_to_rest_on_it() {
    // Lifted: the lowest point of its collision shapes is at z = 0, and it is then at rest
    // there (rotors off): it does not sink, fall through or jump. The same vehicle dropped
    // from 5 cm above comes to rest at the same height.
    for path in airframes() {
        let rel = path.display();
        let af = airframe(&path);
        let cfg = RigidPlantConfig {
            drag_coefficient: 0.0,
            ..Default::default()
        };
        let place = |z: f64| {
            let init = InitialState {
                position_m: [0.0, 0.0, z],
                ..at_rest()
            };
            RigidPlant::new(&af, &cfg, &WorldConfig::default(), &init, 9.81, DT).unwrap()
        };
        let mut buried = place(-1.0);
        let lifted = buried.state().position_m[2];
        assert!(lifted > -0.5 && lifted < 0.5, "{rel}: lifted to z = {lifted}");
        let off = Command::RotorSpeeds(vec![0.0; af.rotors.len()]);
        for _ in 0..500 {
            step(&mut buried, &off);
        }
        let rest = buried.state().position_m[2];
        // Contact solvers let bodies settle into each other by about a millimetre.
        assert!(
            (rest - lifted).abs() < 2e-3,
            "{rel}: lifted to {lifted}, then moved to {rest}"
        );
        assert!(buried.new_contacts().is_empty(), "{rel}: resting is not a collision");
        let mut dropped = place(lifted + 0.05);
        for _ in 0..1000 {
            step(&mut dropped, &off);
        }
        let dropped_rest = dropped.state().position_m[2];
        assert!(
            (dropped_rest - rest).abs() < 2e-3,
            "{rel}: rest after a drop {dropped_rest}, after lifting {rest}"
        );
    }
    // x_quad: its collision box's bottom is 0.02 m below the base link.
    let af = airframe(&crate::common::airframe_path("urdf/x_quad.urdf"));
    let init = InitialState {
        position_m: [0.0, 0.0, -0.3],
        ..at_rest()
    };
    let plant = RigidPlant::new(
        &af,
        &RigidPlantConfig::default(),
        &WorldConfig::default(),
        &init,
        9.81,
        DT,
    )
    .unwrap();
    assert!((plant.state().position_m[2] - 0.02).abs() < 1e-9);
}

#[test]
fn the_applied_wrench_is_that_of_the_rotor_speeds_on_a_healthy_airframe() {
    // Rotor 1 of x_quad at half effectiveness, all four at the hover speed W of the healthy
    // vehicle: the reported wrench is the healthy one, U1 = 4 kf W^2 = m g (README: rotor
    // health is not in it, the observer estimates it), while the body feels 3.5 kf W^2 and
    // the rotor-1 roll/pitch moment it lost.
    let af = airframe(&crate::common::airframe_path("urdf/x_quad.urdf"));
    let kf = af.rotors[0].thrust_coeff_n_s2;
    let w = (9.81 / 4.0 / kf).sqrt();
    let mut plant = free_plant(&af, &at_rest(), 9.81);
    plant.force_model_mut().set_rotor_speeds(&[w; 4]);
    let cmd = Command::RotorSpeeds(vec![w; 4]);
    let mut health = vec![quadsim::faults::RotorCondition::default(); 4];
    health[0].effectiveness = 0.5;
    let input = PlantInput {
        command: &cmd,
        actuator_fault: [0.0; 4],
        disturbance_rad_s2: [0.0; 3],
        wind_m_s: [0.0; 3],
        rotors: &health,
        push: Default::default(),
        battery_cells_lost: 0,
    };
    plant.step(&input, DT);
    let u = plant.applied().wrench;
    assert!((u[0] - 9.81).abs() < 1e-9, "applied U1 {u:?}");
    assert!(u[1].abs() < 1e-9 && u[2].abs() < 1e-9, "applied torques {u:?}");
    let thrust = 3.5 * kf * w * w;
    let f = plant.state().specific_force_m_s2[2];
    assert!(
        (f - thrust / af.mass_kg).abs() < 1e-6,
        "specific force {f}, expected {}",
        thrust / af.mass_kg
    );
    // Rotor 1 at r = (x, y) lost dF = 0.5 kf W^2 of its thrust r x F = (y F, -x F, 0): the body
    // is left with (-y dF, x dF) about x and y (both positive for the front-right rotor).
    let rate = plant.state().body_rate_rad_s;
    let lost = 0.5 * kf * w * w;
    let arm = af.rotors[0].position_m;
    let (i_xx, i_yy) = (af.inertia_kg_m2[0][0], af.inertia_kg_m2[1][1]);
    let expect = [-arm[1] * lost / i_xx * DT, arm[0] * lost / i_yy * DT];
    assert!(
        (rate[0] - expect[0]).abs() < 1e-3 * expect[0].abs() && (rate[1] - expect[1]).abs() < 1e-3 * expect[1].abs(),
        "body rates {rate:?}, expected {expect:?} after one tick"
    );
}

/// x_quad with every rotor axis tilted by `tilt_rad` about its arm (alternately inward and
/// outward, as on fully actuated or yaw-enhanced frames), ideal motors (time constant 0) and
/// massless rotors (inertia 0), so that one tick from rest shows the rotors' wrench alone.
fn tilted_x_quad(tilt_rad: f64) -> Airframe {
    let text = std::fs::read_to_string(crate::common::airframe_path("urdf/x_quad.urdf")).unwrap();
    let mut out = String::new();
    for line in text.lines() {
        if !line.contains("<quadsim_rotor ") {
            out.push_str(line);
            out.push('\n');
            continue;
        }
        let xyz: Vec<f64> = line
            .split("xyz=\"")
            .nth(1)
            .unwrap()
            .split('"')
            .next()
            .unwrap()
            .split_whitespace()
            .map(|v| v.parse().unwrap())
            .collect();
        // The tangential direction of the arm and the tilt about the arm, alternating.
        let arm = (xyz[0].hypot(xyz[1]), xyz[1].atan2(xyz[0]));
        let index = out.matches("<quadsim_rotor ").count();
        let s = if index.is_multiple_of(2) { 1.0 } else { -1.0 };
        let axis = [
            -arm.1.sin() * s * tilt_rad.sin(),
            arm.1.cos() * s * tilt_rad.sin(),
            tilt_rad.cos(),
        ];
        let line = line
            .replace(
                "axis=\"0 0 1\"",
                &format!("axis=\"{} {} {}\"", axis[0], axis[1], axis[2]),
            )
            .replace("time_constant=\"0.03\"", "time_constant=\"0\"")
            .replace("inertia=\"3e-5\"", "inertia=\"0\"");
        assert!(
            line.contains("time_constant=\"0\"") && line.contains(&format!("{}", axis[2])),
            "{line}"
        );
        out.push_str(&line);
        out.push('\n');
    }
    let dir = crate::common::temp_dir("tilted-x-quad");
    let path = dir.join("tilted_x_quad.urdf");
    std::fs::write(&path, out).unwrap();
    airframe(&path)
}

/// The mixer (wrench command -> rotor speeds) and the physics agree on a frame whose rotors are
/// not vertical (this test found that the first tick of a run applied its forces about the
/// colliders' centre instead of the centre of mass, before rapier's first mass update): a commanded wrench [U1, tau_x, tau_y, tau_z] within the rotors' authority
/// gives, one tick later from rest, the body-z specific force U1 / m and the body rates
/// I^-1 tau dt (each rotor's thrust along its own axis, with the moment of that tilted force
/// about the centre of mass, 1 cm below the hubs, and its drag reaction along the axis). The
/// tilted thrusts also push sideways, which no wrench describes: that force is checked too.
#[test]
fn a_commanded_wrench_is_what_the_body_feels_on_a_frame_with_tilted_rotors() {
    for tilt_deg in [0.0f64, 10.0, 20.0] {
        let af = tilted_x_quad(tilt_deg.to_radians());
        assert!(
            af.rotors
                .iter()
                .all(|r| (r.axis[2] - tilt_deg.to_radians().cos()).abs() < 1e-9)
        );
        let u = [1.2 * af.mass_kg * 9.81, 0.05, -0.04, 0.01];
        let mut plant = free_plant(&af, &at_rest(), 9.81);
        step(&mut plant, &Command::Wrench(u));
        let speeds = plant.applied().rotor_speeds_rad_s.clone();
        assert!(
            speeds
                .iter()
                .zip(&af.rotors)
                .all(|(w, r)| *w > 0.0 && *w < r.max_speed_rad_s),
            "{tilt_deg} deg: the test wrench saturates a rotor: {speeds:?}"
        );
        let s = plant.state();
        let f = s.specific_force_m_s2;
        assert!(
            (f[2] * af.mass_kg - u[0]).abs() < 1e-6 * u[0],
            "{tilt_deg} deg: body-z force {} N, commanded {} N",
            f[2] * af.mass_kg,
            u[0]
        );
        let i = af.inertia_kg_m2;
        eprintln!(
            "{tilt_deg} deg: commanded {u:?}, applied (allocation of the speeds) {:?}, physics torque {:?}",
            plant.applied().wrench,
            (0..3).map(|k| s.body_rate_rad_s[k] * i[k][k] / DT).collect::<Vec<_>>()
        );
        for k in 0..3 {
            let expect = u[k + 1] / i[k][k] * DT;
            let got = s.body_rate_rad_s[k];
            assert!(
                (got - expect).abs() < 1e-4 * expect.abs(),
                "{tilt_deg} deg: body rate {k} {got} rad/s after one tick, commanded torque gives {expect}"
            );
        }
        // The sideways force: sum of kf w^2 times each axis's horizontal part.
        let side: Vec<f64> = (0..2)
            .map(|k| {
                af.rotors
                    .iter()
                    .zip(&speeds)
                    .map(|(r, w)| r.thrust_coeff_n_s2 * w * w * r.axis[k])
                    .sum()
            })
            .collect();
        // 2e-5 of U1: the specific force is reported in the body frame after the tick, in which
        // the body has turned by about |I^-1 tau| dt^2 = 6e-6 rad.
        for k in 0..2 {
            assert!(
                (f[k] * af.mass_kg - side[k]).abs() < 2e-5 * u[0],
                "{tilt_deg} deg: side force {k}: {} N, rotors give {} N",
                f[k] * af.mass_kg,
                side[k]
            );
        }
    }
}
