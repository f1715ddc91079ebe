//! The steppable simulation, uniform control steps, log modes, and what a run folder records.

use std::process::Command as Process;

use quadsim::controllers::{Command, ControlInput, Controller, ControllerError};
use quadsim::runner::{RunOptions, Simulation, Status, build_plant, run};

use crate::common::{scenario, simulate, temp_dir};

fn column(log: &str, name: &str) -> Vec<f64> {
    crate::common::csv_column(log, name)
}

#[test]
fn control_steps_are_uniform_and_dt_is_the_true_interval() {
    // 400 Hz control on 800 Hz physics: every control step is two ticks.
    struct Watch(Vec<(f64, f64)>);
    impl Controller for Watch {
        fn name(&self) -> &str {
            "watch"
        }
        fn update(&mut self, i: &ControlInput<'_>) -> Result<Command, ControllerError> {
            self.0.push((i.time_s, i.dt_s));
            Ok(Command::Wrench([i.airframe.weight_n(), 0.0, 0.0, 0.0]))
        }
    }
    let sc = scenario("hover", &["duration=0.5", "plant.rigid.start_at_hover_speed=true"]);
    let mut w = Watch(Vec::new());
    let r = run(&sc, &mut w, RunOptions::default()).unwrap();
    assert_eq!(r.status, Status::Completed);
    assert_eq!(w.0.len(), 200);
    for pair in w.0.windows(2) {
        let interval = pair[1].0 - pair[0].0;
        // Times are k / 400 exactly (integer ticks), so intervals agree to rounding.
        assert!((interval - 0.0025).abs() < 1e-12, "interval {interval}");
        assert_eq!(pair[0].1, 0.0025);
    }
}

#[test]
fn a_physics_rate_that_is_not_a_multiple_of_the_control_rate_is_rejected_with_a_proposal() {
    let o = ["rates.physics_hz=1000".parse().unwrap()];
    let err = quadsim::scenario::load("hover", &o).unwrap_err().to_string();
    assert!(
        err.contains("rates.physics_hz") && err.contains("800 Hz") && err.contains("1200 Hz"),
        "{err}"
    );
}

#[test]
fn keys_the_paper_plant_ignores_are_errors() {
    for (set, key) in [
        ("airframe=urdf/cf2x.urdf", "airframe"),
        ("rates.physics_hz=800", "rates.physics_hz"),
        ("plant.rigid.ground=false", "plant.rigid"),
    ] {
        let o = [set.parse().unwrap()];
        let err = quadsim::scenario::load("paper_sensor_fault", &o)
            .unwrap_err()
            .to_string();
        assert!(err.contains(key) && err.contains("paper plant"), "{set}: {err}");
    }
    // On the rigid plant, [vehicle] constants other than gravity come from the URDF.
    let o: Vec<_> = [
        "plant.kind=\"rigid\"",
        "airframe=urdf/paper_quad.urdf",
        "vehicle.mass_kg=2.0",
    ]
    .iter()
    .map(|s| s.parse().unwrap())
    .collect();
    let err = quadsim::scenario::load("paper_sensor_fault", &o)
        .unwrap_err()
        .to_string();
    assert!(err.contains("vehicle") && err.contains("URDF"), "{err}");
}

#[test]
fn a_simulation_is_stepped_from_outside_and_matches_the_run_loop() {
    // The PID flies hover through `run`; the same controller stepped by hand gives the same log.
    let sc = scenario("hover", &["duration=1.0"]);
    let a = simulate(&sc, None);
    let registry = quadsim::controllers::registry::Registry::default();
    let built = build_plant(&sc).unwrap();
    let mut ctrl = quadsim::runner::build_controller_for(&sc, &built.info, &registry).unwrap();
    let mut sim = Simulation::new(&sc, built, ctrl.telemetry_names()).unwrap();
    let mut rec = quadsim::log::Recording::default();
    let mut telemetry = vec![0.0; sim.telemetry_len()];
    while let Some(input) = sim.observe() {
        let cmd = ctrl.update(&input).unwrap();
        ctrl.write_telemetry(&mut telemetry);
        sim.apply(cmd, ctrl.attitude_reference(), &telemetry, &mut [&mut rec])
            .unwrap();
    }
    let out = sim.finish(&mut [&mut rec]).unwrap();
    assert_eq!(out.status, Status::Completed);
    assert_eq!(rec, a.recording);
    assert_eq!(out.steps, 400);
}

#[test]
fn rotor_speed_commands_of_the_wrong_length_end_the_run_with_status_error() {
    struct Short;
    impl Controller for Short {
        fn name(&self) -> &str {
            "short"
        }
        fn update(&mut self, i: &ControlInput<'_>) -> Result<Command, ControllerError> {
            assert_eq!(i.airframe.rotor_count(), 4);
            Ok(Command::RotorSpeeds(vec![100.0; 3]))
        }
    }
    let sc = scenario("hover", &["duration=1.0"]);
    let r = run(&sc, &mut Short, RunOptions::default()).unwrap();
    assert_eq!(r.status, Status::Error);
    let reason = r.reason.unwrap();
    assert!(
        reason.contains("3 rotor speeds") && reason.contains("4 rotors"),
        "{reason}"
    );
}

#[test]
fn log_modes_keep_what_they_say_and_metrics_do_not_depend_on_them() {
    let full = scenario("hover", &["duration=2.0"]);
    let dec = scenario("hover", &["duration=2.0", "log.mode=\"decimated\"", "log.every_s=0.1"]);
    let none = scenario("hover", &["duration=2.0", "log.mode=\"summary\""]);
    let (a, b, c) = (simulate(&full, None), simulate(&dec, None), simulate(&none, None));
    assert_eq!(a.recording.len(), 800);
    assert_eq!(b.recording.len(), 20);
    assert_eq!(c.recording.len(), 0);
    // Decimated rows are the full log's every 40th row.
    for k in 0..20 {
        assert_eq!(b.recording.row(k), a.recording.row(40 * k));
    }
    assert_eq!(a.metrics.rmse.z.to_bits(), b.metrics.rmse.z.to_bits());
    assert_eq!(a.metrics.rmse.z.to_bits(), c.metrics.rmse.z.to_bits());
}

#[test]
fn a_run_folder_records_what_was_run_and_its_scenario_repeats_it_bit_for_bit() {
    let dir = temp_dir("provenance");
    let quadsim = env!("CARGO_BIN_EXE_quadsim");
    let first = dir.join("first");
    let out = Process::new(quadsim)
        .args([
            "run",
            "hover",
            "--no-plots",
            "--set",
            "duration=1.5",
            "--set",
            "seed=7",
            "--out",
        ])
        .arg(&first)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(first.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["status"], "completed");
    assert_eq!(s["seed"], 7);
    let p = &s["provenance"];
    assert_eq!(p["overrides"], serde_json::json!(["duration=1.5", "seed=7"]));
    assert!(p["airframe"]["path"].as_str().unwrap().ends_with("x_quad.urdf"));
    assert_eq!(p["airframe"]["sha256"].as_str().unwrap().len(), 64);
    assert_eq!(p["quadsim_version"], env!("CARGO_PKG_VERSION"));
    // The resolved scenario runs again (from another folder) to the same log, bit for bit.
    let again = dir.join("again");
    let out = Process::new(quadsim)
        .arg("run")
        .arg(first.join("scenario.toml"))
        .args(["--no-plots", "--out"])
        .arg(&again)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(std::fs::read(first.join("log.csv")).unwrap() == std::fs::read(again.join("log.csv")).unwrap());
}

#[test]
fn a_scenario_name_that_is_a_path_is_rejected_before_anything_is_written() {
    let dir = temp_dir("bad-name");
    let f = dir.join("evil.toml");
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/assets/scenarios/hover.toml"))
        .unwrap()
        .replace("name = \"hover\"", "name = \"../../escaped\"")
        .replace(
            "../../urdf/x_quad.urdf",
            concat!(env!("CARGO_MANIFEST_DIR"), "/urdf/x_quad.urdf"),
        );
    std::fs::write(&f, text).unwrap();
    let out = Process::new(env!("CARGO_BIN_EXE_quadsim"))
        .current_dir(&dir)
        .arg("run")
        .arg(&f)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("evil.toml") && err.contains("`name`"), "{err}");
    assert!(!dir.join("renders").exists() && !dir.parent().unwrap().join("escaped").exists());
}

#[test]
fn an_earlier_run_is_kept_until_a_new_run_completes() {
    let dir = temp_dir("previous-run");
    let quadsim = env!("CARGO_BIN_EXE_quadsim");
    let run = |set: &[&str]| {
        let mut c = Process::new(quadsim);
        c.args(["run", "hover", "--no-plots", "--out"]).arg(&dir);
        for s in set {
            c.args(["--set", s]);
        }
        c.output().unwrap()
    };
    assert!(run(&["duration=1.0"]).status.success());
    // A run that fails at build time touches nothing.
    assert_eq!(run(&["controller.kind=nope"]).status.code(), Some(2));
    assert!(dir.join("summary.json").exists() && !dir.join("previous").exists());
    // A run that crashes (a lost propeller at 0.2 s) keeps the earlier completed one in previous/.
    let out = run(&[
        "duration=3.0",
        "faults.rotor=[{rotor = 1, effect = { kind = \"failure\" }, start_s = 0.2}]",
    ]);
    assert_eq!(out.status.code(), Some(3), "{}", String::from_utf8_lossy(&out.stderr));
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["status"], "crashed");
    let prev: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("previous/summary.json")).unwrap()).unwrap();
    assert_eq!(prev["status"], "completed");
    // A completed run replaces it.
    assert!(run(&["duration=1.0"]).status.success());
    assert!(!dir.join("previous").exists());
}

/// Starts a long run, sends `kill -<signal>` once it is under way, and checks the exit code
/// (128 + the signal number), the summary (`interrupted`, its reason naming the signal) and
/// that the log reads up to where the run stopped.
#[cfg(unix)]
fn interrupt(signal: &str, code: i32, name: &str) {
    let dir = temp_dir(&format!("signal{code}"));
    let mut child = Process::new(env!("CARGO_BIN_EXE_quadsim"))
        .args([
            "run",
            "paper_sensor_fault",
            "--no-plots",
            "--set",
            "duration=3000",
            "--out",
        ])
        .arg(&dir)
        .stderr(std::process::Stdio::piped())
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap();
    // Wait until the run is under way (its running summary is written), then interrupt.
    let start = std::time::Instant::now();
    while !dir.join("log.csv").exists() && start.elapsed().as_secs() < 60 {
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    std::thread::sleep(std::time::Duration::from_millis(500));
    let running: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(running["status"], "running");
    let kill = Process::new("kill")
        .args([signal, &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(code), "{signal}");
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["status"], "interrupted");
    let reason = s["reason"].as_str().unwrap_or_default();
    assert!(reason.contains(name), "{signal}: reason {reason:?}");
    let log = std::fs::read_to_string(dir.join("log.csv")).unwrap();
    let t = column(&log, "t");
    assert!(!t.is_empty() && *t.last().unwrap() < 3000.0);
    assert!((s["simulated_s"].as_f64().unwrap() - t.last().unwrap()).abs() < 0.01);
}

#[cfg(unix)]
#[test]
fn sigint_ends_a_run_as_interrupted_with_a_readable_log() {
    interrupt("-INT", 130, "SIGINT");
}

#[cfg(unix)]
#[test]
fn sigterm_ends_a_run_with_143_and_says_so() {
    interrupt("-TERM", 143, "SIGTERM");
}
