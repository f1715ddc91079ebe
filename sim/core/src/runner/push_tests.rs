//! `[[pushes]]` through the whole `Simulation`: a force at the centre of mass changes the
//! velocity by its impulse over the mass, a torque about z spins the vehicle up at torque over
//! inertia, on every plant.

use super::open_loop_tests::{hover, scenario, ticks_within};

#[test]
fn a_force_changes_the_velocity_by_its_impulse_over_the_mass() {
    for plant in ["paper", "fast", "rigid"] {
        let f = hover(&scenario(
            plant,
            1.0,
            "[[pushes]]\nforce_n = [0.6, -0.3, 0.2]\nstart_s = 0.2\nduration_s = 0.5",
        ));
        let n = ticks_within(0.2, 0.7, f.dt_s);
        let v = f.state.velocity_m_s;
        for (j, force) in [0.6, -0.3, 0.2].into_iter().enumerate() {
            let expected = force * n * f.dt_s / f.info.mass_kg;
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
        let f = hover(&scenario(
            plant,
            1.0,
            "[[pushes]]\nframe = \"body\"\ntorque_nm = [0.0, 0.0, 0.004]\nstart_s = 0.1\nduration_s = 0.3",
        ));
        let n = ticks_within(0.1, 0.4, f.dt_s);
        let w = f.state.body_rate_rad_s;
        let expected = 0.004 * n * f.dt_s / f.info.inertia_kg_m2[2];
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
