//! Helpers shared by the integration tests.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use quadsim::controllers::registry::Registry;
use quadsim::controllers::{Command, ControlInput, Controller, ControllerError};
use quadsim::runner::{RunOptions, RunReport, build_controller_for, build_plant, run, run_on};
use quadsim::scenario::{Override, Scenario, load};
use quadsim::session::Session;

/// The built-in controllers, built once per test process.
pub fn registry() -> &'static Registry {
    static REGISTRY: OnceLock<Registry> = OnceLock::new();
    REGISTRY.get_or_init(Registry::default)
}

/// A quiet session with the built-in controllers and no cancel flag.
pub fn session() -> Session<'static> {
    Session::new(registry())
}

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

/// A fresh temporary folder for one test. The folders of a test run stay for inspection until
/// the next run, whose first call removes those of processes that have ended (some tests
/// write hundreds of MB).
pub fn temp_dir(name: &str) -> PathBuf {
    static SWEEP: std::sync::Once = std::sync::Once::new();
    SWEEP.call_once(remove_folders_of_ended_runs);
    let d = std::env::temp_dir().join(format!("quadsim-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

/// Removes `quadsim-test-<pid>-*` folders whose process is gone (Linux: no `/proc/<pid>`).
fn remove_folders_of_ended_runs() {
    if !Path::new("/proc/self").exists() {
        return;
    }
    let Ok(entries) = std::fs::read_dir(std::env::temp_dir()) else {
        return;
    };
    for e in entries.flatten() {
        let name = e.file_name();
        let Some(pid) = name
            .to_str()
            .and_then(|n| n.strip_prefix("quadsim-test-"))
            .and_then(|rest| rest.split('-').next())
            .and_then(|pid| pid.parse::<u32>().ok())
        else {
            continue;
        };
        if pid != std::process::id() && !Path::new(&format!("/proc/{pid}")).exists() {
            let _ = std::fs::remove_dir_all(e.path());
        }
    }
}

/// The project's own airframe files (`urdf/`): the paper's '+' quad, an X quad, the Crazyflie
/// and the racer (gym-pybullet-drones convention) and a hexarotor.
pub const OWN_AIRFRAMES: [&str; 5] = [
    "urdf/x_quad.urdf",
    "urdf/paper_quad.urdf",
    "urdf/cf2x.urdf",
    "urdf/racer.urdf",
    "urdf/hex.urdf",
];

/// The public anchors flown as an extra check when `../shared/anchors/urdf/` is present.
pub const ANCHOR_AIRFRAMES: [&str; 4] = ["cf2x", "cf2p", "racer", "hb"];

/// Every airframe a user flies: the project's own files and the public anchors that are
/// present (each missing one says it is skipped).
pub fn airframes() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = OWN_AIRFRAMES.iter().map(|f| airframe_path(f)).collect();
    v.extend(ANCHOR_AIRFRAMES.iter().filter_map(|n| anchor(n)));
    v
}

/// A public airframe of `../shared/anchors/urdf/` (`name` without `.urdf`), or None with a
/// line on stderr saying the check is skipped: the anchors sit outside the repository and a
/// plain clone has none.
pub fn anchor(name: &str) -> Option<PathBuf> {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("../shared/anchors/urdf/{name}.urdf"));
    if p.is_file() {
        Some(p)
    } else {
        eprintln!(
            "skipped: {} is not present (the public anchors are an extra check)",
            p.display()
        );
        None
    }
}

/// A path relative to the repository root made absolute.
pub fn airframe_path(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(rel)
}

/// Holds fixed rotor speeds (rad/s).
pub struct FixedSpeeds(pub Vec<f64>);

impl Controller for FixedSpeeds {
    fn name(&self) -> &str {
        "fixed_speeds"
    }
    fn update(&mut self, _: &ControlInput<'_>) -> Result<Command, ControllerError> {
        Ok(Command::RotorSpeeds(self.0.clone()))
    }
}

/// Runs a scenario with a given controller in memory.
pub fn run_with(sc: &Scenario, c: &mut dyn Controller) -> RunReport {
    run(
        sc,
        c,
        RunOptions {
            csv: None,
            record: true,
            cancel: None,
        },
    )
    .expect("run")
}

/// x_quad.urdf's hover speed at g = 9.81 m/s^2 (1 kg, four rotors of kf = 8.5e-6 N s^2), rad/s.
pub fn x_quad_hover_speed() -> f64 {
    (9.81 / 4.0 / 8.5e-6f64).sqrt()
}

/// A CSV text read with a real CSV parser (the `csv` crate: quoting, embedded commas): its
/// header and rows, every row as wide as the header (a ragged row is a test failure, naming
/// `what`).
pub fn parse_csv(text: &str, what: &str) -> (Vec<String>, Vec<Vec<String>>) {
    let mut reader = csv::ReaderBuilder::new().flexible(false).from_reader(text.as_bytes());
    let header = reader
        .headers()
        .unwrap_or_else(|e| panic!("{what}: header: {e}"))
        .iter()
        .map(String::from)
        .collect();
    let rows = reader
        .records()
        .enumerate()
        .map(|(i, r)| {
            r.unwrap_or_else(|e| panic!("{what}: row {}: {e}", i + 1))
                .iter()
                .map(String::from)
                .collect()
        })
        .collect();
    (header, rows)
}

/// [`parse_csv`] of a file.
pub fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    parse_csv(&text, &path.display().to_string())
}

/// Column `name` of a CSV text as numbers.
pub fn csv_column(text: &str, name: &str) -> Vec<f64> {
    let (header, rows) = parse_csv(text, name);
    let i = header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name}"));
    rows.iter()
        .map(|r| r[i].parse().unwrap_or_else(|e| panic!("{name}: `{}`: {e}", r[i])))
        .collect()
}

#[cfg(any(feature = "mcap", feature = "render"))]
/// Flies `sc` into the run folder `dir` (a fleet when it has `[[vehicles]]`).
pub fn fly(sc: &Scenario, dir: &Path) {
    let job = quadsim::session::Job {
        scenario: sc,
        source: "test",
        overrides: &[],
        dir,
        record: false,
    };
    if sc.vehicles.is_empty() {
        session().run_job(&job, &mut []).expect("run");
    } else {
        quadsim::fleet_run::run_fleet_job(&session(), &job).expect("fleet");
    }
}
