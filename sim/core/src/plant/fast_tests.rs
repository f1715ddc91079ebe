//! The fast plant against the rigid plant: when nothing touches, the same closed-loop flight
//! agrees within 1 mm in position and 0.05 deg in attitude over 10 s, for several airframes,
//! references, controllers, wind and faults. And hover speed carries the weight exactly.

use std::path::Path;

use quadsim_controllers::Command;
use quadsim_controllers::registry::Registry;

use super::{FastPlant, Plant, PlantInput};
use crate::runner::{self, Simulation};
use crate::scenario::{self, InitialState, PlantKind, RigidPlantConfig, Scenario};

/// The tolerances.
const MAX_POSITION_ERROR_M: f64 = 1e-3;
const MAX_ATTITUDE_ERROR_DEG: f64 = 0.05;

const AIRFRAMES: [&str; 3] = ["x_quad.urdf", "cf2x.urdf", "hex.urdf"];

/// A scenario of `body` (TOML after the common header) on `airframe`, starting at z = 5 m.
fn scenario(airframe: &str, body: &str) -> Scenario {
    let text = format!(
        "duration = 10.0\nseed = 3\nairframe = \"../../urdf/{airframe}\"\n[plant]\nkind = \"rigid\"\n\
         [plant.rigid]\nstart_at_hover_speed = true\n[initial]\nposition_m = [0.0, 0.0, 5.0]\n{body}"
    );
    // Relative paths resolve against the scenario's folder: the crate's (sim/core).
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("agreement.toml");
    scenario::load_str(&text, &path, &[]).unwrap_or_else(|e| panic!("{airframe}: {e}"))
}

/// Flies `sc` on the rigid and on the fast plant in lockstep and returns the largest position
/// error (m) and attitude error (deg) between their true states over all control steps.
fn max_errors(sc: &Scenario) -> (f64, f64) {
    let mut fast_sc = sc.clone();
    fast_sc.plant.kind = PlantKind::Fast;
    let registry = Registry::default();
    let mut sims = Vec::new();
    let mut controllers = Vec::new();
    for s in [sc, &fast_sc] {
        let built = runner::build_plant(s).expect("plant");
        let c = runner::build_controller_for(s, &built.info, &registry).expect("controller");
        sims.push(Simulation::new(s, built, c.telemetry_names()).expect("simulation"));
        controllers.push(c);
    }
    assert_eq!(sims[0].airframe(), sims[1].airframe(), "same AirframeInfo");
    let (mut dp, mut da) = (0.0f64, 0.0f64);
    let mut steps = 0;
    loop {
        for (sim, c) in sims.iter_mut().zip(controllers.iter_mut()) {
            let Some(input) = sim.observe() else { continue };
            let cmd = c.update(&input).expect("controller update");
            let mut telemetry = vec![0.0; sim.telemetry_len()];
            c.write_telemetry(&mut telemetry);
            sim.apply(cmd, c.attitude_reference(), &telemetry, &mut [])
                .expect("apply");
        }
        if sims.iter().any(Simulation::is_finished) {
            break;
        }
        steps += 1;
        let (a, b) = (sims[0].state(), sims[1].state());
        let p = (0..3)
            .map(|k| (a.position_m[k] - b.position_m[k]).powi(2))
            .sum::<f64>()
            .sqrt();
        let (qa, qb) = (a.quaternion, b.quaternion);
        dp = dp.max(p);
        da = da.max(rotation_between_deg(qa, qb));
    }
    let ends: Vec<_> = sims
        .into_iter()
        .map(|sim| {
            let o = sim.finish(&mut []).expect("finish");
            (o.status, o.reason)
        })
        .collect();
    assert_eq!(steps + 1, sc.control_steps(), "the whole run was flown: {ends:?}");
    (dp, da)
}

/// The angle of the rotation from `a` to `b` (unit quaternions w, x, y, z), deg: from the
/// vector part of `a^-1 b` (accurate for small angles, unlike `acos` of the dot product).
fn rotation_between_deg(a: [f64; 4], b: [f64; 4]) -> f64 {
    let qa = nalgebra::UnitQuaternion::new_normalize(nalgebra::Quaternion::new(a[0], a[1], a[2], a[3]));
    let qb = nalgebra::UnitQuaternion::new_normalize(nalgebra::Quaternion::new(b[0], b[1], b[2], b[3]));
    let d = (qa.inverse() * qb).into_inner();
    (2.0 * d.imag().norm().atan2(d.w.abs())).to_degrees()
}

fn check(case: &str, body: &str) {
    for af in AIRFRAMES {
        let (dp, da) = max_errors(&scenario(af, body));
        eprintln!("{case} on {af}: max position error {dp:.3e} m, max attitude error {da:.3e} deg");
        assert!(
            dp <= MAX_POSITION_ERROR_M && da <= MAX_ATTITUDE_ERROR_DEG,
            "{case} on {af}: {dp:.3e} m, {da:.3e} deg"
        );
    }
}

#[test]
fn agrees_with_the_rigid_plant_on_steps_with_pid() {
    check(
        "steps/pid",
        "[reference]\ninitial = { position_m = [0.0, 0.0, 5.0], yaw_rad = 0.0 }\n\
         steps = [{ axis = \"x\", time_s = 1.0, value = 1.0 }, { axis = \"y\", time_s = 3.0, value = -1.0 }, \
         { axis = \"z\", time_s = 5.0, value = 6.0 }, { axis = \"yaw\", time_s = 6.0, value = 0.8 }]\n\
         [controller]\nkind = \"pid\"\n",
    );
}

#[test]
fn agrees_with_the_rigid_plant_on_a_figure_eight_with_geometric() {
    check(
        "figure-eight/geometric",
        "[reference.trajectory]\nkind = \"figure_eight\"\ncentre_m = [0.0, 0.0, 5.0]\n\
         half_size_m = [1.5, 0.75]\nperiod_s = 5.0\nstart_s = 1.0\n[controller]\nkind = \"geometric\"\n",
    );
}

#[test]
fn agrees_with_the_rigid_plant_in_wind() {
    check(
        "wind/pid",
        "[reference]\ninitial = { position_m = [1.0, 0.0, 5.0], yaw_rad = 0.0 }\n\
         [[wind.layers]]\nkind = \"constant\"\nvelocity_m_s = [3.0, -1.0, 0.0]\n\
         [[wind.layers]]\nkind = \"gust\"\nstart_s = 4.0\nduration_s = 2.0\npeak_m_s = [0.0, 5.0, 0.0]\n\
         [[wind.layers]]\nkind = \"dryden\"\nairspeed_m_s = 3.0\nwind_at_6m_m_s = 4.0\naltitude_m = 5.0\n\
         [controller]\nkind = \"pid\"\n",
    );
}

#[test]
fn agrees_with_the_rigid_plant_under_rotor_and_actuator_faults() {
    check(
        "faults/pid",
        "[reference]\ninitial = { position_m = [0.0, 0.0, 5.0], yaw_rad = 0.0 }\n\
         steps = [{ axis = \"x\", time_s = 2.0, value = 1.0 }]\n\
         [[faults.rotor]]\nrotor = 1\nstart_s = 3.0\neffect = { kind = \"loss_of_effectiveness\", fraction = 0.2 }\n\
         [[faults.actuator]]\nchannel = \"roll\"\nstart_s = 5.0\nsignal = { shape = \"step\", value = 0.0002 }\n\
         [[faults.actuator]]\nchannel = \"thrust\"\nstart_s = 7.0\nsignal = { shape = \"step\", value = -0.5 }\n\
         [disturbance]\nstart_s = 8.0\nangular_accel_rad_s2 = [0.5, -0.5, 0.2]\n\
         [controller]\nkind = \"pid\"\n",
    );
}

/// At hover speed, the rotors carry the weight: no acceleration beyond f64 rounding (out of
/// ground effect: cf2x's empirical model still adds 1.5e-5 of the thrust at 5 m).
#[test]
fn hover_speed_carries_the_weight() {
    for af_name in AIRFRAMES {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../urdf").join(af_name);
        let af = crate::airframe::load(&path).expect("airframe");
        let mut cfg = RigidPlantConfig::default();
        cfg.aero.ground_effect = crate::scenario::GroundEffectModel::None;
        let init = InitialState {
            position_m: [0.0, 0.0, 5.0],
            ..InitialState::default()
        };
        let g = 9.81;
        let mut plant = FastPlant::new(&af, &cfg, &init, g, 1.0 / 800.0).expect("fast plant");
        plant.force_model_mut().start_at_hover_speed(g);
        let command = Command::Wrench([af.mass_kg * g, 0.0, 0.0, 0.0]);
        let input = PlantInput {
            command: &command,
            actuator_fault: [0.0; 4],
            disturbance_rad_s2: [0.0; 3],
            wind_m_s: [0.0; 3],
            rotors: &[],
            push: Default::default(),
            battery_cells_lost: 0,
        };
        plant.step(&input, 1.0 / 800.0);
        let s = plant.state();
        // Specific force = -gravity in the body frame (upright): (0, 0, g); acceleration ~ 0.
        let accel_z = s.specific_force_m_s2[2] - g;
        let tol = 1e-9;
        assert!(
            accel_z.abs() < tol && s.specific_force_m_s2[0].abs() < tol && s.specific_force_m_s2[1].abs() < tol,
            "{af_name}: specific force {:?}",
            s.specific_force_m_s2
        );
        assert!(
            s.velocity_m_s.iter().all(|v| v.abs() < 1e-9),
            "{af_name}: {:?}",
            s.velocity_m_s
        );
        assert!(
            s.body_rate_rad_s.iter().all(|w| w.abs() < 1e-9),
            "{af_name}: {:?}",
            s.body_rate_rad_s
        );
        let thrust = plant.applied().wrench[0];
        assert!(
            (thrust - af.mass_kg * g).abs() < 1e-9 * af.mass_kg * g,
            "{af_name}: thrust {thrust} N vs weight {} N",
            af.mass_kg * g
        );
    }
}

/// A scenario with obstacles is refused on the fast plant, naming the key.
#[test]
fn obstacles_are_refused_on_the_fast_plant() {
    let text = "duration = 1.0\nairframe = \"../../urdf/x_quad.urdf\"\n[plant]\nkind = \"fast\"\n\
                [[world.obstacles]]\nname = \"wall\"\nposition_m = [2.0, 0.0, 1.0]\nshape = { kind = \"box\", size_m = [0.2, 2.0, 2.0] }\n\
                [controller]\nkind = \"pid\"\n";
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("agreement.toml");
    let e = scenario::load_str(text, &path, &[]).expect_err("refused").to_string();
    assert!(e.contains("world.obstacles") && e.contains("no contacts"), "{e}");
}

/// Open loop, with what the URDFs of `urdf/` do not exercise: a centre of mass off the base
/// link origin, an inertia with products, an initial tilt, velocity and body rates, rotor
/// speeds changing every tick (the motor lag, the rotor-acceleration reaction and the
/// gyroscopic terms) and wind. The two plants still agree to rounding over 2 s.
#[test]
fn agrees_with_the_rigid_plant_off_centre_and_tumbling() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../urdf/x_quad.urdf");
    let mut af = crate::airframe::load(&path).expect("airframe");
    af.com_m = [0.012, -0.007, 0.02];
    let i = af.inertia_kg_m2;
    af.inertia_kg_m2 = [
        [i[0][0], 0.1 * i[0][0], -0.05 * i[0][0]],
        [0.1 * i[0][0], i[1][1], 0.08 * i[1][1]],
        [-0.05 * i[0][0], 0.08 * i[1][1], i[2][2]],
    ];
    let cfg = RigidPlantConfig {
        ground: false,
        ..RigidPlantConfig::default()
    };
    let init = InitialState {
        position_m: [0.5, -0.3, 20.0],
        velocity_m_s: [1.0, 0.5, -0.2],
        euler_rad: [0.3, -0.2, 1.0],
        euler_rate_rad_s: [0.5, -1.0, 2.0],
    };
    let (g, dt) = (9.81, 1.0 / 800.0);
    let mut rigid =
        super::RigidPlant::new(&af, &cfg, &crate::world::WorldConfig::default(), &init, g, dt).expect("rigid");
    let mut fast = FastPlant::new(&af, &cfg, &init, g, dt).expect("fast");
    rigid.force_model_mut().start_at_hover_speed(g);
    fast.force_model_mut().start_at_hover_speed(g);
    let n = af.rotors.len();
    let (mut dp, mut da) = (0.0f64, 0.0f64);
    for k in 0..1600 {
        let t = k as f64 * dt;
        let w: Vec<f64> = (0..n).map(|r| 600.0 + 150.0 * (7.0 * t + r as f64).sin()).collect();
        let command = Command::RotorSpeeds(w);
        let input = PlantInput {
            command: &command,
            actuator_fault: [0.3, 0.01, -0.01, 0.005],
            disturbance_rad_s2: [0.2, 0.1, -0.3],
            wind_m_s: [2.0, -1.0, 0.5],
            rotors: &[],
            push: Default::default(),
            battery_cells_lost: 0,
        };
        rigid.step(&input, dt);
        fast.step(&input, dt);
        let (a, b) = (rigid.state(), fast.state());
        let p = (0..3)
            .map(|j| (a.position_m[j] - b.position_m[j]).powi(2))
            .sum::<f64>()
            .sqrt();
        dp = dp.max(p);
        da = da.max(rotation_between_deg(a.quaternion, b.quaternion));
        for j in 0..3 {
            assert!(
                (a.velocity_m_s[j] - b.velocity_m_s[j]).abs() < 1e-6,
                "{k}: {a:?} vs {b:?}"
            );
            assert!(
                (a.body_rate_rad_s[j] - b.body_rate_rad_s[j]).abs() < 1e-6,
                "{k}: {a:?} vs {b:?}"
            );
            assert!(
                (a.specific_force_m_s2[j] - b.specific_force_m_s2[j]).abs() < 1e-5,
                "{k}: {a:?} vs {b:?}"
            );
        }
        assert_eq!(rigid.applied(), fast.applied());
    }
    eprintln!("off-centre tumbling: max position error {dp:.3e} m, max attitude error {da:.3e} deg");
    assert!(
        dp <= MAX_POSITION_ERROR_M && da <= MAX_ATTITUDE_ERROR_DEG,
        "{dp:.3e} m, {da:.3e} deg"
    );
}
