//! Benchmark: one 100 s paper scenario (40,000 control steps at 400 Hz) with the proposed
//! controller on the paper plant. `cargo bench --bench paper_scenario`.
//!
//! Reports the median and the fastest of several runs, on one core (the loop is
//! single-threaded), for the loop with in-memory recording and with the CSV log as well.

use std::time::Instant;

use quadsim::controllers::registry;
use quadsim::runner::{Progress, RunOptions, run};
use quadsim::scenario::load;

fn measure(label: &str, iterations: usize, csv: Option<&std::path::Path>, record: bool) {
    let (sc, _) = load("paper_actuator_sensor_fault", &[]).expect("built-in scenario");
    let mut times = Vec::with_capacity(iterations);
    let mut steps = 0;
    for _ in 0..iterations {
        let mut c = registry::build(&sc.controller, &sc.vehicle).expect("controller");
        let t0 = Instant::now();
        let r = run(
            &sc,
            c.as_mut(),
            RunOptions {
                csv,
                progress: Progress::Quiet,
                record,
            },
        )
        .expect("run");
        times.push(t0.elapsed().as_secs_f64());
        steps = r.steps;
        std::hint::black_box(r.metrics);
    }
    times.sort_by(f64::total_cmp);
    let median = times[times.len() / 2];
    println!(
        "{label:<44} {steps} steps: median {:>7.2} ms, min {:>7.2} ms, {:>6.0} ns/step, {:>6.0}x real time",
        median * 1e3,
        times[0] * 1e3,
        median / steps as f64 * 1e9,
        100.0 / median
    );
}

fn main() {
    // `cargo test --benches` runs this with `--bench` absent: keep that quick.
    let quick = !std::env::args().any(|a| a == "--bench");
    let n = if quick { 1 } else { 21 };
    println!("paper_actuator_sensor_fault, proposed controller, paper plant, 100 s simulated");
    measure("simulation loop (metrics on the fly)", n, None, false);
    measure("simulation loop + in-memory recording", n, None, true);
    if std::env::var_os("QUADSIM_BENCH_MEMORY_ONLY").is_some() {
        return;
    }
    let dir = std::env::temp_dir().join(format!("quadsim-bench-{}", std::process::id()));
    let csv = dir.join("log.csv");
    measure("simulation loop + CSV log", n, Some(&csv), false);
    let _ = std::fs::remove_dir_all(&dir);
}
