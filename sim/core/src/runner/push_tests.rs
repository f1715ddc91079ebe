//! `[[pushes]]` through the whole `Simulation`: a force at the centre of mass changes the
//! velocity by its impulse over the mass, a torque about z spins the vehicle up at torque over
//! inertia, on every plant.

use quadsim_controllers::Command;

use super::{Simulation, build_plant};
use crate::scenario::{Scenario, load_str};

fn scenario(plant: &str, push: &str) -> Scenario {
    let (airframe, rigid) = if plant == "paper" {
        (String::new(), "")
    } else {
        (
            format!("airframe = \"{}/../../urdf/x_quad.urdf\"\n", env!("CARGO_MANIFEST_DIR")),
            "[plant.rigid]\nstart_at_hover_speed = true\ndrag_coefficient = 0.0\n",
        )
    };
    let text = format!(
        "duration = 1.0\n{airframe}[plant]\nkind = \"{plant}\"\n{rigid}[initial]\nposition_m = [0.0, 0.0, 5.0]\n\
         [controller]\nkind = \"pid\"\n[[pushes]]\n{push}\n"
    );
    load_str(&text, "push.toml".as_ref(), &[]).expect("scenario")
}

/// Flies `sc` open loop at the hover wrench; returns the final velocity (m/s), body rates
/// (rad/s), the mass (kg), the inertia diagonal (kg m^2) and the physics step (s).
fn fly(sc: &Scenario) -> ([f64; 3], [f64; 3], f64, [f64; 3], f64) {
    let built = build_plant(sc).expect("plant");
    let info = built.info.clone();
    let dt = 1.0 / built.physics_hz;
    let hover = [info.mass_kg * info.gravity_m_s2, 0.0, 0.0, 0.0];
    let mut sim = Simulation::new(sc, built, Vec::new()).expect("simulation");
    while sim.observe().is_some() {
        sim.apply(Command::Wrench(hover), None, &[], &mut []).expect("apply");
    }
    let s = sim.state();
    (s.velocity_m_s, s.body_rate_rad_s, info.mass_kg, info.inertia_kg_m2, dt)
}

/// Physics ticks `n dt` inside [start, start + duration).
fn ticks(start: f64, duration: f64, dt: f64, total: usize) -> f64 {
    (0..total)
        .filter(|&n| {
            let t = n as f64 / (1.0 / dt);
            t >= start && t < start + duration
        })
        .count() as f64
}

#[test]
fn a_force_changes_the_velocity_by_its_impulse_over_the_mass() {
    for plant in ["paper", "fast", "rigid"] {
        let (v, _, m, _, dt) = fly(&scenario(
            plant,
            "force_n = [0.6, -0.3, 0.2]\nstart_s = 0.2\nduration_s = 0.5",
        ));
        let n = ticks(0.2, 0.5, dt, (1.0 / dt).round() as usize);
        for (j, f) in [0.6, -0.3, 0.2].into_iter().enumerate() {
            let expected = f * n * dt / m;
            assert!(
                (v[j] - expected).abs() <= 1e-9 + 1e-6 * expected.abs(),
                "{plant}: v[{j}] = {} m/s, impulse / mass = {expected} m/s",
                v[j]
            );
        }
    }
}

#[test]
fn a_torque_about_z_spins_the_vehicle_up_at_torque_over_inertia() {
    for plant in ["paper", "fast", "rigid"] {
        let (_, w, _, i, dt) = fly(&scenario(
            plant,
            "frame = \"body\"\ntorque_nm = [0.0, 0.0, 0.004]\nstart_s = 0.1\nduration_s = 0.3",
        ));
        let n = ticks(0.1, 0.3, dt, (1.0 / dt).round() as usize);
        let expected = 0.004 * n * dt / i[2];
        assert!(
            (w[2] - expected).abs() <= 1e-6 * expected,
            "{plant}: r = {} rad/s, torque x time / Iz = {expected} rad/s",
            w[2]
        );
        assert!(
            w[0].abs() < 1e-9 && w[1].abs() < 1e-9,
            "{plant}: no roll or pitch: {w:?}"
        );
    }
}
