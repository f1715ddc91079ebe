//! The aerodynamic terms and motor options of the force model, each against its formula.

use std::path::Path;

use super::aero::{CHEESEMAN_BENNETT_MIN_HEIGHT_OVER_RADIUS, GroundModel};
use super::force_model::{AirState, ForceModel};
use crate::airframe::{self, Airframe};
use crate::scenario::{BodyDragModel, GroundEffectModel, RigidPlantConfig};

const G: f64 = 9.81;

fn shipped(name: &str) -> Airframe {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../urdf").join(name);
    airframe::load(&path).unwrap_or_else(|e| panic!("{e}"))
}

fn hover_speeds(m: &ForceModel) -> Vec<f64> {
    let mut w = vec![0.0; m.rotor_count()];
    m.mixer().mix([m.mass_kg() * G, 0.0, 0.0, 0.0], &mut w);
    w
}

fn upright(height_m: f64) -> AirState {
    AirState {
        up_body: [0.0, 0.0, 1.0],
        com_height_m: height_m,
        ..AirState::default()
    }
}

/// Ground effect raises the hover thrust by the model's amount at 0.1 m (gym-pybullet-drones'
/// fit on cf2x: 3.8 %; Cheeseman-Bennett on x_quad with a 0.12 m propeller) and by less than
/// 0.1 % at 1 m; none when switched off or with no ground.
#[test]
fn ground_effect_raises_thrust_near_the_floor_only() {
    let cf = shipped("cf2x.urdf");
    let r = cf.rotors[0].radius_m.expect("cf2x gives prop_radius");
    let m = ForceModel::new(&cf, &RigidPlantConfig::default(), G).unwrap();
    let w = hover_speeds(&m);
    let free = m.held_wrench(&w, &upright(1e6)).force_n[2];
    let at = |h: f64| m.held_wrench(&w, &upright(h)).force_n[2] / free;
    let x = r / (4.0 * 0.1);
    let expected = 1.0 + 11.36859 * x * x;
    assert!((at(0.1) - expected).abs() < 1e-12, "{} vs {expected}", at(0.1));
    assert!(at(0.1) > 1.037 && at(0.1) < 1.039, "the issue's 3.8 %: {}", at(0.1));
    assert!(at(1.0) - 1.0 < 1e-3 && at(1.0) > 1.0, "{}", at(1.0));
    // Clipped at gym-pybullet-drones' GND_EFF_H_CLIP: at most 4/15 more.
    assert!((at(1e-4) - (1.0 + 4.0 / 15.0)).abs() < 1e-12, "{}", at(1e-4));

    let x_quad = shipped("x_quad.urdf");
    let mut cfg = RigidPlantConfig::default();
    cfg.aero.ground_effect = GroundEffectModel::CheesemanBennett;
    cfg.aero.rotor_radius_m = Some(0.12);
    let m = ForceModel::new(&x_quad, &cfg, G).unwrap();
    let w = hover_speeds(&m);
    let free = m.held_wrench(&w, &upright(1e6)).force_n[2];
    // The hubs sit at the rotor height above the centre of mass.
    let hub_z = x_quad.rotors[0].position_m[2] - x_quad.com_m[2];
    for h in [0.1, 0.3, 1.0] {
        let x = 0.12 / (4.0 * (h + hub_z).max(CHEESEMAN_BENNETT_MIN_HEIGHT_OVER_RADIUS * 0.12));
        let got = m.held_wrench(&w, &upright(h)).force_n[2] / free;
        assert!((got - 1.0 / (1.0 - x * x)).abs() < 1e-12, "h {h}: {got}");
    }
    assert!(m.held_wrench(&w, &upright(1.0)).force_n[2] / free - 1.0 < 1e-3);

    cfg.aero.ground_effect = GroundEffectModel::None;
    let m = ForceModel::new(&x_quad, &cfg, G).unwrap();
    assert!((m.held_wrench(&w, &upright(0.1)).force_n[2] - free).abs() < 1e-12 * free);
    let no_ground = RigidPlantConfig {
        ground: false,
        ..RigidPlantConfig::default()
    };
    let m = ForceModel::new(&cf, &no_ground, G).unwrap();
    let w = hover_speeds(&m);
    assert_eq!(
        m.held_wrench(&w, &upright(0.1)).force_n[2],
        m.held_wrench(&w, &upright(1e6)).force_n[2]
    );
}

/// The Cheeseman-Bennett ratio is finite and at most 4/3 down to the floor; none below it.
#[test]
fn ground_models_are_bounded() {
    for h in [0.0, 1e-9, 0.01, 0.05] {
        let cb = GroundModel::CheesemanBennett.thrust_ratio(0.1, h);
        assert!((1.0..=4.0 / 3.0 + 1e-15).contains(&cb), "{h}: {cb}");
    }
    assert_eq!(GroundModel::CheesemanBennett.thrust_ratio(0.1, -0.5), 1.0);
    assert_eq!(GroundModel::Empirical { coeff: 11.0 }.thrust_ratio(0.1, f64::NAN), 1.0);
}

/// Rotor drag opposes the airspeed in the rotor plane, `sum_i k_d w_i v` at hover speeds, and
/// induced inflow the axial airspeed (`k_z`): the H-force of RotorPy's model.
#[test]
fn rotor_drag_and_inflow_oppose_the_airspeed() {
    let cf = shipped("cf2x.urdf");
    let m = ForceModel::new(&cf, &RigidPlantConfig::default(), G).unwrap();
    let w = hover_speeds(&m);
    let sum_w: f64 = w.iter().sum();
    let air = |v: [f64; 3]| AirState {
        v_air_body_m_s: v,
        ..upright(1e6)
    };
    let still = m.held_wrench(&w, &air([0.0; 3]));
    let side = m.held_wrench(&w, &air([3.0, 0.0, 0.0]));
    let expected = -9.1785e-7 * sum_w * 3.0;
    assert!(
        (side.force_n[0] - expected).abs() < 1e-15,
        "{} vs {expected}",
        side.force_n[0]
    );
    // No body drag: the file gives aerodynamics (rotor drag), none for the body.
    assert_eq!(m.aero().body_drag_n_s2_m2, [0.0; 3]);
    let climb = m.held_wrench(&w, &air([0.0, 0.0, 2.0]));
    let lost = still.force_n[2] - climb.force_n[2];
    assert!((lost - 10.311e-7 * sum_w * 2.0).abs() < 1e-15, "{lost}");
    // 3 m/s: the 7.5 % of the weight with RotorPy's constants; gym's cf2x constants here.
    let share = -side.force_n[0] / (cf.mass_kg * G);
    assert!((0.05..0.1).contains(&share), "{share}");
}

/// An airframe without aerodynamics keeps the collision box's drag (`-c |v_j| v_j` per axis);
/// `body_drag = "none"` removes it; coefficients give RotorPy's `-|v| c v`.
#[test]
fn body_drag_models() {
    let x_quad = shipped("x_quad.urdf");
    let cfg = RigidPlantConfig::default();
    let m = ForceModel::new(&x_quad, &cfg, G).unwrap();
    assert!(m.aero().box_drag && m.aero().body_drag_n_s2_m2.iter().all(|c| *c > 0.0));
    let w = vec![0.0; m.rotor_count()];
    let v = [2.0, -1.0, 0.5];
    let air = AirState {
        v_air_body_m_s: v,
        ..upright(1e6)
    };
    let f = m.held_wrench(&w, &air).force_n;
    for j in 0..3 {
        let c = m.aero().body_drag_n_s2_m2[j];
        assert!((f[j] + c * v[j].abs() * v[j]).abs() < 1e-15, "{j}");
    }
    let mut none = cfg.clone();
    none.aero.body_drag = BodyDragModel::None;
    let m = ForceModel::new(&x_quad, &none, G).unwrap();
    assert_eq!(m.held_wrench(&w, &air).force_n, [0.0; 3]);
    let mut coeffs = cfg;
    coeffs.aero.body_drag_n_s2_m2 = Some([0.1, 0.2, 0.3]);
    let m = ForceModel::new(&x_quad, &coeffs, G).unwrap();
    let f = m.held_wrench(&w, &air).force_n;
    let speed = (4.0f64 + 1.0 + 0.25).sqrt();
    for (j, c) in [0.1, 0.2, 0.3].iter().enumerate() {
        assert!((f[j] + c * speed * v[j]).abs() < 1e-15, "{j}");
    }
}

/// Blade flapping: a forward airspeed gives a moment about body y of `+sum_i k_flap w_i v_x`
/// (`-k_flap w (v x e3)` with `v x e3 = (v_y, -v_x, 0)`, RotorPy's sign: nose up);
/// translational lift adds `k_h |v_p|^2` per rotor.
#[test]
fn flapping_and_translational_lift() {
    let x_quad = shipped("x_quad.urdf");
    let mut cfg = RigidPlantConfig::default();
    cfg.aero.body_drag = BodyDragModel::None;
    cfg.aero.flapping_kg_m_rad = Some(1e-4);
    cfg.aero.translational_lift_kg_m = Some(2e-3);
    let m = ForceModel::new(&x_quad, &cfg, G).unwrap();
    let w = hover_speeds(&m);
    let sum_w: f64 = w.iter().sum();
    let air = AirState {
        v_air_body_m_s: [4.0, 0.0, 0.0],
        ..upright(1e6)
    };
    let still = m.held_wrench(&w, &upright(1e6));
    let fwd = m.held_wrench(&w, &air);
    let flap_y = 1e-4 * sum_w * 4.0;
    let lift = 4.0 * 2e-3 * 16.0;
    assert!((fwd.force_n[2] - still.force_n[2] - lift).abs() < 1e-12);
    // The lift acts at the hubs: symmetric about the centre of mass, no moment from it.
    assert!(
        (fwd.torque_nm[1] - still.torque_nm[1] - flap_y).abs() < 1e-12,
        "{:?}",
        fwd.torque_nm
    );
}

/// The spin-up and spin-down time constants are distinct: after one tick towards a higher and
/// a lower command, each speed moved by `1 - exp(-dt / tau)` of the step with its own tau;
/// `lag = false` reaches the command in the tick; `rotor_inertia = false` zeroes the inertia
/// the controller is told about.
#[test]
fn motor_lag_up_and_down() {
    use crate::plant::PlantInput;
    use quadsim_controllers::Command;
    let x_quad = shipped("x_quad.urdf");
    let mut cfg = RigidPlantConfig::default();
    cfg.motor.time_constant_up_s = Some(0.0125);
    cfg.motor.time_constant_down_s = Some(0.025);
    let mut m = ForceModel::new(&x_quad, &cfg, G).unwrap();
    let n = m.rotor_count();
    let dt = 1.0 / 800.0;
    let start = 500.0;
    m.set_rotor_speeds(&vec![start; n]);
    let mut target = vec![start; n];
    target[0] = 700.0;
    target[1] = 300.0;
    let cmd = Command::RotorSpeeds(target.clone());
    m.command(&cmd);
    let input = PlantInput {
        command: &cmd,
        actuator_fault: [0.0; 4],
        disturbance_rad_s2: [0.0; 3],
        wind_m_s: [0.0; 3],
        rotors: &[],
        push: Default::default(),
        battery_cells_lost: 0,
    };
    m.body_wrench(&input, &upright(1e6), dt);
    let mut applied = m.initial_applied();
    m.record(&mut applied);
    let w = &applied.rotor_speeds_rad_s;
    let up = start + (1.0 - (-dt / 0.0125f64).exp()) * 200.0;
    let down = start - (1.0 - (-dt / 0.025f64).exp()) * 200.0;
    assert!((w[0] - up).abs() < 1e-9, "{} vs {up}", w[0]);
    assert!((w[1] - down).abs() < 1e-9, "{} vs {down}", w[1]);

    cfg.motor.lag = false;
    cfg.motor.rotor_inertia = false;
    let mut m = ForceModel::new(&x_quad, &cfg, G).unwrap();
    assert_eq!(m.info().rotor_inertia_kg_m2, 0.0);
    assert!(m.info().rotors.iter().all(|r| r.time_constant_s == 0.0));
    m.set_rotor_speeds(&vec![start; n]);
    m.command(&cmd);
    m.body_wrench(&input, &upright(1e6), dt);
    m.record(&mut applied);
    assert_eq!(applied.rotor_speeds_rad_s[0], 700.0);
    assert_eq!(applied.rotor_speeds_rad_s[1], 300.0);
}
