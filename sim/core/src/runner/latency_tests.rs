//! `[latency]` through the whole `Simulation`: the command the rotors get and the measurement
//! the controller sees are the ones of the stated number of control steps before.

use quadsim_controllers::Command;

use super::{Simulation, build_plant};
use crate::scenario::{Scenario, load_str};

fn scenario(plant: &str, latency: &str) -> Scenario {
    let (airframe, rigid) = if plant == "paper" {
        (String::new(), "")
    } else {
        (
            format!("airframe = \"{}/../../urdf/x_quad.urdf\"\n", env!("CARGO_MANIFEST_DIR")),
            "[plant.rigid]\nstart_at_hover_speed = true\n",
        )
    };
    let text = format!(
        "duration = 0.25\n{airframe}[plant]\nkind = \"{plant}\"\n{rigid}[initial]\nposition_m = [0.0, 0.0, 2.0]\n\
         [controller]\nkind = \"pid\"\n[latency]\n{latency}\n"
    );
    load_str(&text, "latency.toml".as_ref(), &[]).expect("scenario")
}

/// One control step: the true position before it, the measured position the controller saw
/// (m), and the mean wrench applied over the interval before it.
type Step = ([f64; 3], [f64; 3], Option<[f64; 4]>);

/// Flies `sc` open loop with a collective thrust that changes every step (weight plus k mN at
/// step k); returns per step the true position before it, the measured position the
/// controller saw, and the mean wrench applied over the interval before it.
fn fly(sc: &Scenario) -> Vec<Step> {
    let built = build_plant(sc).expect("plant");
    let weight = built.info.mass_kg * built.info.gravity_m_s2;
    let mut sim = Simulation::new(sc, built, Vec::new()).expect("simulation");
    let mut out = Vec::new();
    let mut k = 0.0;
    loop {
        let truth = sim.state().position_m;
        let Some(input) = sim.observe() else { break };
        out.push((truth, input.measurement.position_m, input.applied_wrench));
        sim.apply(Command::Wrench([weight + 1e-3 * k, 0.0, 0.0, 0.0]), None, &[], &mut [])
            .expect("apply");
        k += 1.0;
    }
    out
}

#[test]
fn the_rotors_get_the_command_of_command_steps_before() {
    for plant in ["paper", "fast"] {
        let base = fly(&scenario(plant, ""));
        for d in [1usize, 4] {
            let late = fly(&scenario(plant, &format!("command_steps = {d}")));
            assert_eq!(late.len(), base.len());
            // The plant's response to a wrench is the same whenever it comes: the thrust
            // applied over interval k with the delay is the one applied over interval k - d
            // without it (and the first command's before that). On the fast plant the rotors
            // lag, but they start at the hover speed the first command (the weight) holds, so
            // the extra intervals of it change nothing there either: to rounding.
            for k in (d + 1)..base.len() {
                let (a, b) = (late[k].2.unwrap()[0], base[k - d].2.unwrap()[0]);
                let tol = 1e-9 * b.abs();
                assert!((a - b).abs() <= tol, "{plant}, d = {d}, step {k}: {a} vs {b}");
            }
            // Before the first command arrives, the rotors fly the first command.
            let first = base[1].2.unwrap()[0];
            for (k, s) in late.iter().enumerate().take(d + 1).skip(1) {
                let a = s.2.unwrap()[0];
                assert!(
                    (a - first).abs() <= 1e-9 * first,
                    "{plant}, d = {d}, step {k}: {a} vs first {first}"
                );
            }
        }
    }
}

#[test]
fn the_controller_sees_the_measurement_of_measurement_steps_before() {
    let d = 3;
    let steps = fly(&scenario("paper", &format!("measurement_steps = {d}")));
    for (k, s) in steps.iter().enumerate() {
        // Perfect sensors: the reading is the truth of then.
        assert_eq!(s.1, steps[k.saturating_sub(d)].0, "step {k}");
    }
    assert_ne!(steps[d + 5].1, steps[d + 5].0, "the vehicle moves: the delay shows");
}

#[test]
fn jitter_repeats_with_the_seed_and_changes_with_it() {
    let run = |seed: u64| {
        let mut sc = scenario("paper", "command_steps = 1\njitter_steps = 3");
        sc.seed = seed;
        fly(&sc).into_iter().map(|s| s.2).collect::<Vec<_>>()
    };
    assert_eq!(run(1), run(1));
    assert_ne!(run(1), run(2));
}
