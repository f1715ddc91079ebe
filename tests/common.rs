//! Helpers shared by the integration tests.

use std::path::PathBuf;
use std::sync::OnceLock;

use quadsim::controllers::registry::Registry;
use quadsim::runner::{Progress, RunOptions, RunReport, build_controller_for, build_plant, run_on};
use quadsim::scenario::{Override, Scenario, load};

/// Loads a built-in scenario with `key=value` overrides.
pub fn scenario(name: &str, set: &[&str]) -> Scenario {
    let o: Vec<Override> = set.iter().map(|s| s.parse().expect("override")).collect();
    load(name, &o).expect("scenario loads").0
}

/// Runs a scenario in memory (optionally writing a CSV).
pub fn simulate(sc: &Scenario, csv: Option<&std::path::Path>) -> RunReport {
    let built = build_plant(sc).expect("plant builds");
    let mut c = build_controller_for(sc, &built.info, &Registry::default()).expect("controller builds");
    run_on(
        sc,
        built,
        c.as_mut(),
        RunOptions {
            csv,
            progress: Progress::Quiet,
            record: true,
            cancel: None,
        },
        &mut [],
    )
    .expect("run")
}

/// The six runs of the paper reproduction, computed once per test binary.
pub fn paper_runs() -> &'static Vec<(String, String, RunReport)> {
    static RUNS: OnceLock<Vec<(String, String, RunReport)>> = OnceLock::new();
    RUNS.get_or_init(|| {
        let mut out = Vec::new();
        for (key, file, _) in quadsim::repro::PAPER_SCENARIOS {
            for c in quadsim::repro::CONTROLLERS {
                let sc = scenario(file, &[&format!("controller.kind={c}")]);
                out.push((key.to_string(), c.to_string(), simulate(&sc, None)));
            }
        }
        out
    })
}

/// The report of one paper run.
pub fn paper_run(scenario: &str, controller: &str) -> &'static RunReport {
    &paper_runs()
        .iter()
        .find(|(s, c, _)| s == scenario && c == controller)
        .expect("run exists")
        .2
}

/// A fresh temporary folder for one test.
pub fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("quadsim-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}
