//! `[mismatch]` through the whole `Simulation`: the controller is told the nominal airframe,
//! the plant flies the scaled one, and the wrench it is sent is allocated with the nominal
//! model, so a heavier vehicle or weaker rotors sink at the rate the mismatch predicts.

use super::build_plant;
use super::open_loop_tests::{hover, scenario as on};
use crate::scenario::{Scenario, load_str};

fn scenario(plant: &str, mismatch: &str) -> Scenario {
    on(plant, 1.0, &format!("[mismatch]\n{mismatch}"))
}

/// Flies 1 s open loop at the wrench the controller believes is hover; returns the vertical
/// velocity at the end (m/s), the mass the controller was told (kg), and the mean motor time
/// constant (s).
fn sink(sc: &Scenario) -> (f64, f64, f64) {
    let f = hover(sc);
    let rotors = &f.info.rotors;
    let tau = rotors.iter().map(|r| r.time_constant_s).sum::<f64>() / rotors.len() as f64;
    (f.state.velocity_m_s[2], f.info.mass_kg, tau)
}

#[test]
fn a_heavier_or_weaker_vehicle_sinks_at_the_predicted_rate() {
    for plant in ["fast", "rigid"] {
        let (v0, m0, tau) = sink(&scenario(plant, ""));
        assert!(v0.abs() < 1e-6, "{plant}: nominal hover holds, v = {v0}");
        // Thrust T = m_nominal g (allocated with the nominal rotors) on a vehicle of weight
        // W = s_m m g whose rotors make s_kf times the nominal thrust at a speed: the
        // acceleration is g (s_kf / s_m - 1). The rotors start at the flown hover speed and
        // reach the commanded speed through their first-order lag, so the velocity after t
        // is that acceleration over t - tau (to a per cent: the lag acts on the speed, the
        // thrust goes as its square).
        for (mismatch, s_m, s_kf) in [
            ("mass_scale = 1.2", 1.2, 1.0),
            ("thrust_coefficient_scale = 0.8", 1.0, 0.8),
            ("mass_scale = 0.9\nthrust_coefficient_scale = 1.1", 0.9, 1.1),
        ] {
            let (v, m, _) = sink(&scenario(plant, mismatch));
            assert_eq!(m, m0, "{plant}, {mismatch}: the controller is told the nominal mass");
            let g = 9.81;
            let predicted = g * (s_kf / s_m - 1.0) * (1.0 - tau);
            let err = (v - predicted).abs() / predicted.abs();
            assert!(
                err < 0.01,
                "{plant}, {mismatch}: v = {v} m/s, predicted {predicted} m/s ({:.1} %)",
                100.0 * err
            );
        }
    }
}

#[test]
fn the_paper_plant_scales_mass_and_inertia_and_refuses_rotor_scales() {
    let text = "duration = 1.0\n[controller]\nkind = \"pid\"\n[mismatch]\nmass_scale = 1.25\n";
    let sc = load_str(text, "m.toml".as_ref(), &[]).expect("scenario");
    let built = build_plant(&sc).expect("plant");
    assert_eq!(
        built.info.mass_kg, sc.vehicle.mass_kg,
        "the controller is told the nominal mass"
    );
    let text = "duration = 1.0\n[controller]\nkind = \"pid\"\n[mismatch]\nmotor_time_constant_scale = 2.0\n";
    let e = load_str(text, "m.toml".as_ref(), &[]).unwrap_err().to_string();
    assert!(
        e.contains("mismatch.motor_time_constant_scale") && e.contains("paper plant"),
        "{e}"
    );
}
