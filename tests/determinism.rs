//! Runs are deterministic, bit for bit.

use crate::common::{scenario, simulate, temp_dir};

#[test]
fn two_runs_give_bit_identical_csvs() {
    let dir = temp_dir("determinism");
    let sc = scenario("paper_actuator_sensor_fault", &[]);
    let (a, b) = (dir.join("a.csv"), dir.join("b.csv"));
    simulate(&sc, Some(&a));
    simulate(&sc, Some(&b));
    let (ta, tb) = (std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    assert!(ta.len() > 1_000_000, "log too small: {}", ta.len());
    assert!(ta == tb, "logs differ");
    // And the CSV holds what the recording holds: 40,000 rows plus a header.
    assert_eq!(ta.iter().filter(|&&c| c == b'\n').count(), 40_001);
}

/// The flagship shortened to 10 s (past the first gust at 5 s), with noisy, biased sensors on
/// top of its gusts and Dryden turbulence.
const NOISY_FLAGSHIP: [&str; 6] = [
    "duration=10.0",
    "sensors.gyro={ noise_density = 0.005, bias = [0.01, -0.01, 0.005], bias_random_walk = 1e-4 }",
    "sensors.accel={ noise_density = 0.05, bias = [0.0, 0.0, 0.0], bias_random_walk = 1e-3 }",
    "sensors.attitude={ std = [0.002, 0.002, 0.004] }",
    "sensors.position={ std = [0.02, 0.02, 0.03], rate_hz = 50.0 }",
    "sensors.velocity={ std = [0.05, 0.05, 0.05], rate_hz = 50.0 }",
];

#[test]
fn the_flagship_with_turbulence_and_sensor_noise_is_bit_identical_for_a_seed() {
    let dir = temp_dir("determinism-flagship");
    let sc = scenario("obstacle_gusts", &NOISY_FLAGSHIP);
    assert!(sc.wind.layers.len() >= 2, "the flagship has gusts and turbulence");
    let (a, b) = (dir.join("a.csv"), dir.join("b.csv"));
    let run = simulate(&sc, Some(&a));
    simulate(&sc, Some(&b));
    assert!(
        std::fs::read(&a).unwrap() == std::fs::read(&b).unwrap(),
        "same seed, different logs"
    );
    // The randomness is really in the run: the gyro reads noise, and another seed changes it.
    let (p, meas) = (
        run.recording.column("p").unwrap(),
        run.recording.column("meas_p").unwrap(),
    );
    let noisy = p.iter().zip(&meas).filter(|(t, m)| (*t - *m).abs() > 1e-6).count();
    assert!(noisy > p.len() / 2, "gyro noise on {noisy} of {} rows", p.len());
    let mut set = NOISY_FLAGSHIP.to_vec();
    set.push("seed=2");
    let c = dir.join("c.csv");
    simulate(&scenario("obstacle_gusts", &set), Some(&c));
    assert!(
        std::fs::read(&a).unwrap() != std::fs::read(&c).unwrap(),
        "the seed changes nothing"
    );
}

#[test]
fn the_main_jobs_parallel_runs_are_deterministic_and_match_a_run_alone() {
    // The main job flies both controllers in two threads (quadsim::flagship::fly_both). Twice,
    // and against each controller flown alone, the logs are byte-identical.
    let dir = temp_dir("determinism-main-job");
    let set: Vec<quadsim::scenario::Override> = ["duration=6.0"].iter().map(|s| s.parse().unwrap()).collect();
    let first = quadsim::flagship::fly_both(&crate::common::session(), &dir.join("1"), &set).expect("main job");
    quadsim::flagship::fly_both(&crate::common::session(), &dir.join("2"), &set).expect("main job");
    assert_eq!(first.flights.len(), 2);
    for c in quadsim::flagship::CONTROLLERS {
        let log = |run: &str| std::fs::read(dir.join(run).join(c).join("log.csv")).unwrap();
        assert!(log("1").len() > 100_000, "{c}: log too small");
        assert!(log("1") == log("2"), "{c}: the two main jobs differ");
        let alone = dir.join(format!("{c}_alone.csv"));
        let sc = scenario(
            quadsim::flagship::SCENARIO,
            &["duration=6.0", &format!("controller.kind={c}")],
        );
        simulate(&sc, Some(&alone));
        assert!(
            log("1") == std::fs::read(&alone).unwrap(),
            "{c}: differs from a run alone"
        );
        // Each flight's folder is a run folder: its resolved scenario repeats it, and its
        // summary names what was run.
        let resolved = dir.join("1").join(c).join("scenario.toml");
        let again = dir.join(format!("{c}_resolved.csv"));
        simulate(&scenario(resolved.to_str().unwrap(), &[]), Some(&again));
        assert!(
            log("1") == std::fs::read(&again).unwrap(),
            "{c}: scenario.toml does not repeat the flight"
        );
        let summary: serde_json::Value =
            serde_json::from_slice(&std::fs::read(dir.join("1").join(c).join("summary.json")).unwrap()).unwrap();
        assert_eq!(summary["status"], "completed", "{c}");
        assert_eq!(
            summary["provenance"]["scenario_source"],
            quadsim::flagship::SCENARIO,
            "{c}"
        );
        let overrides = summary["provenance"]["overrides"].as_array().unwrap();
        assert!(overrides.iter().any(|o| o == "duration=6.0"), "{c}: {overrides:?}");
    }
    for f in &first.files {
        assert!(f.is_file(), "{} not written", f.display());
    }
}
