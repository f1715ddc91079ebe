//! Benchmarks of whole scenarios, one core (the loop is single-threaded). Run with
//! `cargo bench --bench paper_scenario`.
//!
//! 1. One 100 s paper scenario (40,000 control steps at 400 Hz) with the proposed controller on
//!    the paper plant: the loop alone, with in-memory recording, and with the CSV log.
//! 2. `step_response.toml` on the rigid plant (rapier), 100 s at 800 Hz physics and 400 Hz
//!    control with the CSV log.
//! 3. `obstacle_gusts.toml`: the same rates with 22 obstacles, turbulence, faults and the log.
//!
//! Reports the median and the fastest of several runs.

use std::path::Path;
use std::time::Instant;

use quadsim::controllers::registry::Registry;
use quadsim::runner::{RunOptions, build_controller_for, build_plant, run_on};
use quadsim::scenario::load;

fn measure(label: &str, scenario: &str, iterations: usize, csv: Option<&Path>, record: bool) {
    let (sc, _) = load(scenario, &[]).expect("built-in scenario");
    let registry = Registry::default();
    let mut times = Vec::with_capacity(iterations);
    let mut steps = 0;
    for _ in 0..iterations {
        let built = build_plant(&sc).expect("plant");
        let mut c = build_controller_for(&sc, &built.info, &registry).expect("controller");
        let t0 = Instant::now();
        let r = run_on(
            &sc,
            built,
            c.as_mut(),
            RunOptions {
                csv,
                record,
                cancel: None,
            },
            &mut [],
        )
        .expect("run");
        times.push(t0.elapsed().as_secs_f64());
        steps = r.steps;
        std::hint::black_box(r.metrics);
    }
    times.sort_by(f64::total_cmp);
    let median = times[times.len() / 2];
    println!(
        "{label:<52} {steps} control steps: median {:>8.2} ms, min {:>8.2} ms, {:>6.0}x real time",
        median * 1e3,
        times[0] * 1e3,
        sc.duration / median
    );
}

fn main() {
    // `cargo test --benches` runs this without `--bench`: keep that quick.
    let quick = !std::env::args().any(|a| a == "--bench");
    let n = if quick { 1 } else { 21 };
    let dir = std::env::temp_dir().join(format!("quadsim-bench-{}", std::process::id()));
    let csv = dir.join("log.csv");
    let paper = "paper_actuator_sensor_fault";
    println!("{paper}: proposed controller, paper plant, 100 s");
    measure("  loop (metrics on the fly)", paper, n, None, false);
    if std::env::var_os("QUADSIM_BENCH_MEMORY_ONLY").is_some() {
        return;
    }
    measure("  loop + in-memory recording", paper, n, None, true);
    measure("  loop + CSV log", paper, n, Some(&csv), false);
    println!("step_response: PID, rigid plant (rapier), paper airframe, 800 Hz physics, 400 Hz control, 100 s");
    measure("  loop (metrics on the fly)", "step_response", n.min(5), None, false);
    measure("  loop + CSV log", "step_response", n.min(5), Some(&csv), false);
    println!("obstacle_gusts: proposed, rigid plant, 22 obstacles, gusts, Dryden, faults, 45 s");
    measure("  loop (metrics on the fly)", "obstacle_gusts", n.min(5), None, false);
    measure("  loop + CSV log", "obstacle_gusts", n.min(5), Some(&csv), false);
    let _ = std::fs::remove_dir_all(&dir);
}
