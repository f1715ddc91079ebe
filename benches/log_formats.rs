//! What a log format costs: the whole process `quadsim run SCENARIO --no-plots` (the release
//! binary Cargo builds beside this bench), per `log.format`, and the files' sizes. Run with
//! `cargo bench --bench log_formats` (both cores, as a user runs it; say the load with the
//! figure: the machines are shared).
//!
//! Scenarios: the paper's 100 s actuator + sensor fault run (paper plant, 40,000 rows of 97
//! columns) and `obstacle_gusts` (rigid plant, 45 s, 22 obstacles). Formats: CSV, MCAP (f32,
//! the default), MCAP f64, CSV + MCAP, Parquet. Each is run `QUADSIM_BENCH_RUNS` times (default 7), the formats
//! interleaved so that a change of load hits them alike; the median wall time and the median
//! CPU time (user + system of the child) are printed as a Markdown table.

use std::path::Path;
use std::process::Command;
use std::time::Instant;

#[path = "support/mod.rs"]
mod support;
use support::{children_cpu_s, median};

fn size(p: &Path) -> Option<u64> {
    std::fs::metadata(p).ok().map(|m| m.len())
}

fn main() {
    let bin = env!("CARGO_BIN_EXE_quadsim");
    let runs = support::runs();
    let out = support::scratch("logs");
    let formats: [(&str, &[&str]); 5] = [
        ("csv", &["log.format=\"csv\""]),
        ("mcap (f32)", &["log.format=\"mcap\""]),
        ("mcap (f64)", &["log.format=\"mcap\"", "log.mcap.precision=\"f64\""]),
        ("csv + mcap", &["log.format=[\"csv\",\"mcap\"]"]),
        ("parquet", &["log.format=\"parquet\""]),
    ];
    println!("load average at start: {}", support::load_average());
    println!(
        "| scenario | log.format | wall (median of {runs}) | CPU | log.csv | log.mcap | log.parquet | of the csv |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    for scenario in ["paper_actuator_sensor_fault", "obstacle_gusts"] {
        let mut wall = vec![Vec::new(); formats.len()];
        let mut cpu = vec![Vec::new(); formats.len()];
        let mut sizes = vec![(None, None, None); formats.len()];
        for _ in 0..runs {
            for (k, (_, sets)) in formats.iter().enumerate() {
                let _ = std::fs::remove_dir_all(&out);
                let mut cmd = Command::new(bin);
                cmd.args(["run", scenario, "--no-plots", "--quiet", "--out"]).arg(&out);
                for s in *sets {
                    cmd.args(["--set", s]);
                }
                let c0 = children_cpu_s();
                let t0 = Instant::now();
                let status = cmd.output().expect("quadsim runs").status;
                wall[k].push(t0.elapsed().as_secs_f64());
                cpu[k].push(children_cpu_s() - c0);
                assert!(status.success(), "{scenario} {sets:?}: {status}");
                sizes[k] = (
                    size(&out.join("log.csv")),
                    size(&out.join("log.mcap")),
                    size(&out.join("log.parquet")),
                );
            }
        }
        let csv_size = sizes[0].0.unwrap_or(0) as f64;
        for (k, (name, _)) in formats.iter().enumerate() {
            let mb = |b: Option<u64>| b.map_or("-".to_string(), |b| format!("{:.1} MB", b as f64 / 1e6));
            let ratio = sizes[k]
                .1
                .map_or("-".to_string(), |b| format!("{:.3}", b as f64 / csv_size));
            println!(
                "| {scenario} | {name} | {:.3} s | {:.3} s | {} | {} | {ratio} |",
                median(&mut wall[k]),
                median(&mut cpu[k]),
                mb(sizes[k].0),
                mb(sizes[k].1),
            );
        }
    }
    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    println!(
        "load average at end: {}",
        load.split_whitespace().take(3).collect::<Vec<_>>().join(" ")
    );
    let _ = std::fs::remove_dir_all(&out);
}
