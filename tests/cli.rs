//! The command line end to end.

use std::process::Command;

use crate::common::temp_dir;

#[test]
fn run_writes_log_and_summary() {
    let dir = temp_dir("cli-run");
    let out = Command::new(env!("CARGO_BIN_EXE_quadsim"))
        .args([
            "run",
            "paper_sensor_fault",
            "--no-plots",
            "--set",
            "duration=50",
            "--out",
        ])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let log = std::fs::read_to_string(dir.join("log.csv")).unwrap();
    let (header, _) = crate::common::parse_csv(&log, "log.csv");
    let header: Vec<&str> = header.iter().map(String::as_str).collect();
    for col in [
        "t",
        "x",
        "qw",
        "roll",
        "vx",
        "p",
        "meas_p",
        "cmd_U2",
        "U1",
        "w4",
        "f_s_hat_p",
    ] {
        assert!(header.contains(&col), "missing {col} in {header:?}");
    }
    // The header is what numpy's genfromtxt(names=True) keeps unchanged: it deletes
    // ~!@#$%^&*()-=+~\|]}[{';: /?.>,< from names and suffixes duplicates, so every name must
    // be [A-Za-z_][A-Za-z0-9_]* and unique.
    let mut seen = std::collections::HashSet::new();
    for h in &header {
        let mut chars = h.chars();
        let first_ok = chars.next().is_some_and(|c| c.is_ascii_alphabetic() || c == '_');
        assert!(first_ok && chars.all(|c| c.is_ascii_alphanumeric() || c == '_'), "{h}");
        assert!(seen.insert(*h), "duplicate column {h}");
    }
    // Units and meanings beside the log, one per column, in order.
    let cols: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("log.columns.json")).unwrap()).unwrap();
    let cols = cols["columns"].as_array().unwrap();
    assert_eq!(cols.len(), header.len());
    for (c, h) in cols.iter().zip(&header) {
        assert_eq!(c["name"], *h);
    }
    let find = |n: &str| cols.iter().find(|c| c["name"] == n).unwrap();
    assert_eq!(find("vx")["unit"], "m/s");
    assert_eq!(find("cmd_U2")["unit"], "N m");
    assert_eq!(find("f_s_hat_p")["unit"], "rad/s");
    assert!(find("meas_p")["description"].as_str().unwrap().contains("measured"));
    assert_eq!(log.lines().count(), 1 + 50 * 400);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["status"], "completed");
    assert_eq!(summary["simulated_s"], 50.0);
    assert!(summary["metrics"]["rmse"]["roll"].as_f64().unwrap() > 0.0);
}

#[test]
fn repro_writes_rmse_json_in_the_documented_layout() {
    let dir = temp_dir("cli-repro");
    let out = Command::new(env!("CARGO_BIN_EXE_quadsim"))
        .args(["repro", "--scenario", "sensor_fault", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("rmse.json")).unwrap()).unwrap();
    assert_eq!(v["window_s"], serde_json::json!([40.0, 100.0]));
    for c in ["proposed", "baseline"] {
        let run = &v["scenarios"]["sensor_fault"][c];
        for axis in ["x", "y", "z", "roll", "pitch", "yaw"] {
            assert!(run["rmse"][axis].is_number(), "{c} rmse.{axis}");
            assert!(run["rmse_full"][axis].is_number(), "{c} rmse_full.{axis}");
        }
        for k in ["f_s_roll_rate", "f_s_yaw_rate", "u_a_z", "u_a_pitch"] {
            assert!(run["fault_estimation_rmse"].get(k).is_some(), "{c} {k}");
        }
    }
    assert!(v["scenarios"]["sensor_fault"]["proposed"]["fault_estimation_rmse"]["f_s_roll_rate"].is_number());
    // The comparison: roll ratio 58 (measured) against Table 3's 0.0016 / 0.0009 = 1.8.
    assert_eq!(v["tie_band"], serde_json::json!(quadsim::tables::TIE_BAND));
    let roll = &v["comparison"]["sensor_fault"]["roll"];
    assert_eq!(roll["verdict"], "proposed", "{roll}");
    assert!(
        (roll["paper_ratio"].as_f64().unwrap() - 0.0016 / 0.0009).abs() < 1e-9,
        "{roll}"
    );
    assert_eq!(roll["off_paper"], true, "{roll}");
    let tables = std::fs::read_to_string(dir.join("tables.md")).unwrap();
    assert!(tables.contains("Table 3") && tables.contains("| roll |"), "{tables}");
    assert!(
        tables.contains("| plant | f_s roll rate [rad/s]") && tables.contains("| paper |"),
        "{tables}"
    );
    for f in [
        "fig06_tracking_sensor_fault.png",
        "fig07_inputs_sensor_fault.png",
        "fig08_sensor_fault_estimation_sensor_fault.png",
    ] {
        let len = std::fs::metadata(dir.join(f)).map(|m| m.len()).unwrap_or(0);
        assert!(len > 10_000, "{f}: {len} bytes");
    }
    assert!(String::from_utf8_lossy(&out.stdout).contains("baseline/proposed"));
}

#[test]
fn every_built_in_scenario_checks() {
    for (name, _, _) in quadsim::scenario::BUILTIN {
        let out = Command::new(env!("CARGO_BIN_EXE_quadsim"))
            .args(["check", name])
            .output()
            .unwrap();
        assert!(out.status.success(), "{name}: {}", String::from_utf8_lossy(&out.stderr));
    }
}

/// `check` names each aerodynamic term with its value and source: cf2x's rotor drag from its
/// file, a scenario override as the scenario's, the box drag of an airframe without any; and
/// `run` repeats the airframe's notes (the downwash keys it reads and does not use).
#[test]
fn check_prints_the_aerodynamics_and_where_each_term_came_from() {
    let check = |set: &[&str]| {
        let mut args = vec!["check", "hover"];
        for s in set {
            args.extend(["--set", s]);
        }
        let out = Command::new(env!("CARGO_BIN_EXE_quadsim"))
            .args(&args)
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        String::from_utf8_lossy(&out.stderr).into_owned()
    };
    let cf = check(&["airframe=urdf/cf2x.urdf"]);
    assert!(
        cf.contains("aero: rotor drag k_d = 9.1785e-7 kg/rad (airframe file)"),
        "{cf}"
    );
    assert!(
        cf.contains("aero: ground effect = empirical (coefficient 11.36859) (airframe file)"),
        "{cf}"
    );
    assert!(cf.contains("dw_coeff_1") && cf.contains("read and not used"), "{cf}");
    let over = check(&["airframe=urdf/cf2x.urdf", "plant.rigid.aero.rotor_drag_kg_rad=0.0"]);
    assert!(over.contains("aero: rotor drag k_d = 0 kg/rad (scenario)"), "{over}");
    let x = check(&[]);
    assert!(x.contains("collision box, Cd = 1: a guess"), "{x}");
    assert!(x.contains("motor: time constant 0.03 s up (airframe file)"), "{x}");
}

#[test]
fn the_flagship_flies_its_obstacle_field_without_touching_anything() {
    let sc = crate::common::scenario("obstacle_gusts", &[]);
    assert!(sc.world.obstacles.len() >= 20);
    let r = crate::common::simulate(&sc, None);
    assert_eq!(r.status, quadsim::runner::Status::Completed, "{:?}", r.reason);
    assert!(r.contacts.is_empty(), "{:?}", r.contacts);
    // It followed its waypoints: at the end it is within 0.3 m of the last one.
    let (x, y, z) = (
        *r.recording.column("x").unwrap().last().unwrap(),
        *r.recording.column("y").unwrap().last().unwrap(),
        *r.recording.column("z").unwrap().last().unwrap(),
    );
    let d = ((x - 24.0).powi(2) + y.powi(2) + (z - 1.5).powi(2)).sqrt();
    assert!(d < 0.3, "ended {d} m from the last waypoint");
}

#[test]
fn a_crash_exits_with_code_3_and_a_complete_summary() {
    let dir = temp_dir("cli-crash");
    let out = Command::new(env!("CARGO_BIN_EXE_quadsim"))
        .args(["run", "collision", "--no-plots", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(3), "{}", String::from_utf8_lossy(&out.stderr));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["status"], "crashed");
    assert!(summary["reason"].as_str().unwrap().contains("wall"));
    assert_eq!(summary["collisions"][0]["other"], "wall");
}

#[test]
fn a_repro_folder_says_it_is_complete_and_each_runs_resolved_scenario_repeats_it() {
    let dir = temp_dir("cli-repro-manifest");
    let out = Command::new(env!("CARGO_BIN_EXE_quadsim"))
        .args(["repro", "--scenario", "sensor_fault", "--no-plots", "--plant", "rigid"])
        .args(["--set", "duration=3", "--set", "metrics.window_s=[1.0, 3.0]", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let m: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("repro.json")).unwrap()).unwrap();
    assert_eq!(m["status"], "completed");
    assert_eq!(
        m["overrides"],
        serde_json::json!(["duration=3", "metrics.window_s=[1.0, 3.0]"])
    );
    assert_eq!(m["airframe"]["sha256"].as_str().map(str::len), Some(64), "{m}");
    let runs = m["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 4, "two controllers on two plants: {m}");
    for r in runs {
        // `quadsim run` of the resolved scenario writes the same log, byte for byte.
        let again = dir.join(format!(
            "again_{}_{}",
            r["controller"].as_str().unwrap(),
            r["plant"].as_str().unwrap()
        ));
        let run = Command::new(env!("CARGO_BIN_EXE_quadsim"))
            .arg("run")
            .arg(dir.join(r["resolved_scenario"].as_str().unwrap()))
            .args(["--no-plots", "--quiet", "--out"])
            .arg(&again)
            .output()
            .unwrap();
        assert!(run.status.success(), "{r}: {}", String::from_utf8_lossy(&run.stderr));
        let original = std::fs::read(dir.join(r["log"].as_str().unwrap())).unwrap();
        assert!(
            original == std::fs::read(again.join("log.csv")).unwrap(),
            "{r}: the resolved scenario does not repeat the run"
        );
    }
}

#[test]
fn scenarios_lists_every_builtin_with_its_description() {
    let out = Command::new(env!("CARGO_BIN_EXE_quadsim"))
        .arg("scenarios")
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8(out.stdout).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 2 * quadsim::scenario::BUILTIN.len(), "{text}");
    for pair in lines.chunks(2) {
        assert!(!pair[1].trim().is_empty(), "{} has a blank description", pair[0]);
    }
    // The bases the shipped campaigns fly are built-ins too.
    for name in ["rotor_loss_flight", "upset_recovery"] {
        assert!(text.lines().any(|l| l.starts_with(name)), "{name} missing:\n{text}");
    }
}
