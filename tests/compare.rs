//! `quadsim compare` end to end.

use std::process::Command;

use crate::common::temp_dir;

#[test]
fn compare_ranks_the_proposed_controller_above_the_baseline_on_the_papers_fault_scenario() {
    let dir = temp_dir("compare-paper");
    let out = Command::new(env!("CARGO_BIN_EXE_quadsim"))
        .args([
            "compare",
            "paper_actuator_sensor_fault",
            "--controllers",
            "baseline,proposed,pid",
            "--out",
        ])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let c: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("compare.json")).unwrap()).unwrap();
    let entries = c["entries"].as_array().unwrap();
    assert_eq!(entries.len(), 3);
    let rank = |name: &str| {
        entries.iter().find(|e| e["controller"] == name).unwrap()["rank"]
            .as_u64()
            .unwrap()
    };
    assert!(rank("proposed") < rank("baseline"));
    // Ranks follow the position RMSE.
    let rmse: Vec<f64> = entries
        .iter()
        .map(|e| e["scores"]["position_rmse_m"].as_f64().unwrap())
        .collect();
    assert!(rmse.windows(2).all(|w| w[0] <= w[1]), "{rmse:?}");
    // The pitch fault at 60 s: the proposed controller stays within 1 cm, the baseline drifts
    // (its x RMSE is about 0.9 m) and never comes back within 10 cm.
    let rec = |name: &str| {
        let e = entries.iter().find(|e| e["controller"] == name).unwrap();
        e["scores"]["recoveries"]
            .as_array()
            .unwrap()
            .iter()
            .find(|r| r["onset_s"] == 60.0)
            .unwrap()
            .clone()
    };
    assert!(rec("proposed")["peak_deviation_m"].as_f64().unwrap() < 0.01);
    assert!(rec("baseline")["peak_deviation_m"].as_f64().unwrap() > 0.5);
    assert!(rec("baseline")["recovery_s"].is_null());
    for f in [
        "compare.md",
        "tracking.png",
        "inputs.png",
        "proposed/log.csv",
        "baseline/summary.json",
    ] {
        assert!(dir.join(f).exists(), "{f}");
    }
}

#[test]
fn compare_rejects_unknown_and_repeated_controllers() {
    for list in ["proposed,nope", "pid,pid", "a,b,c,d,e,f,g"] {
        let out = Command::new(env!("CARGO_BIN_EXE_quadsim"))
            .args(["compare", "hover", "--controllers", list, "--out"])
            .arg(temp_dir("compare-bad"))
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{list}");
        assert!(String::from_utf8_lossy(&out.stderr).contains("--controllers"), "{list}");
    }
}

/// A recovery band that is not a positive length is an error naming the option (`--band-m`,
/// or its old name `--tolerance-m`), not `--controllers`; nothing is flown or written.
#[test]
fn compare_rejects_a_bad_recovery_band_naming_the_option() {
    for (option, value) in [
        ("--band-m", "-1"),
        ("--tolerance-m", "-1"),
        ("--band-m", "0"),
        ("--band-m", "nan"),
    ] {
        let dir = temp_dir("compare-band");
        let out = Command::new(env!("CARGO_BIN_EXE_quadsim"))
            .args(["compare", "hover", "--controllers", "pid", option, value, "--out"])
            .arg(&dir)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{option} {value}: {err}");
        assert!(
            err.contains("--band-m") && !err.contains("--controllers"),
            "{option} {value}: {err}"
        );
        assert!(!dir.join("compare.md").exists());
    }
}

#[test]
fn compare_reports_every_controllers_outcome_on_the_flagship_crashes_included() {
    let dir = temp_dir("compare-flagship");
    let out = Command::new(env!("CARGO_BIN_EXE_quadsim"))
        .args([
            "compare",
            "obstacle_gusts",
            "--controllers",
            "proposed,baseline,pid,geometric,px4",
            "--out",
        ])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let c: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("compare.json")).unwrap()).unwrap();
    let entries = c["entries"].as_array().unwrap();
    assert_eq!(entries.len(), 5);
    for e in entries {
        let status = e["status"].as_str().unwrap();
        // Every run that did not complete says why, and ranks after every completed one.
        if status != "completed" {
            assert!(e["reason"].as_str().is_some_and(|r| !r.is_empty()), "{e}");
        }
        // Saturation is not inferred from the rigid plant's lagging rotor speeds.
        assert!(e["scores"]["saturated_fraction"].is_null(), "{e}");
    }
    let ranks_ok = entries
        .windows(2)
        .all(|w| !(w[0]["status"] != "completed" && w[1]["status"] == "completed"));
    assert!(ranks_ok, "a run that did not complete ranks above one that did");
    // The flagship's roll-torque fault at 21 s: the proposed controller flies on.
    let proposed = entries.iter().find(|e| e["controller"] == "proposed").unwrap();
    assert_eq!(proposed["status"], "completed");
    let md = std::fs::read_to_string(dir.join("compare.md")).unwrap();
    for name in ["proposed", "baseline", "pid", "geometric", "px4"] {
        assert!(md.contains(name), "{name} missing from compare.md");
    }
}

/// Two Python controllers and a built-in one in one call (`external:LABEL=COMMAND`): each is
/// labelled as given in the table, the JSON and its folder; a plain `external` takes its child's
/// `ready.name`. Then `compare --runs` of the same folders ranks them with the same numbers.
#[test]
fn compare_flies_several_external_controllers_and_ranks_run_folders() {
    let dir = temp_dir("compare-external");
    let out = Command::new(env!("CARGO_BIN_EXE_quadsim"))
        .args([
            "compare",
            "hover",
            "--set",
            "duration=3",
            "--set",
            "metrics.window_s=[1.0, 3.0]",
            "--set",
            r#"controller.external.command=["python3", "assets/controllers/hover.py"]"#,
            "--controllers",
            "pid,external:se3=controllers/examples/se3.py,external:pid_py=assets/controllers/pid.py,external",
            "--out",
        ])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let read = |p: &std::path::Path| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(p.join("compare.json")).unwrap()).unwrap()
    };
    let c = read(&dir);
    let mut labels: Vec<&str> = c["entries"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["controller"].as_str().unwrap())
        .collect();
    labels.sort_unstable();
    assert_eq!(labels, ["hover.py", "pid", "pid_py", "se3"]);
    for l in &labels {
        assert!(dir.join(l).join("log.csv").exists(), "{l}");
        assert_eq!(
            c["entries"]
                .as_array()
                .unwrap()
                .iter()
                .find(|e| e["controller"] == *l)
                .unwrap()["status"],
            "completed"
        );
    }
    // The run folder of se3.py names it as its child does.
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("se3/summary.json")).unwrap()).unwrap();
    assert_eq!(summary["controller"], "se3.py");

    let ranked = temp_dir("compare-runs");
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_quadsim"));
    cmd.args(["compare", "--runs"]);
    for l in ["pid", "se3", "pid_py", "hover.py"] {
        cmd.arg(dir.join(l));
    }
    let out = cmd.arg("--out").arg(&ranked).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let r = read(&ranked);
    let rows = |v: &serde_json::Value| -> Vec<(u64, f64)> {
        v["entries"]
            .as_array()
            .unwrap()
            .iter()
            .map(|e| {
                (
                    e["rank"].as_u64().unwrap(),
                    e["scores"]["position_rmse_m"].as_f64().unwrap(),
                )
            })
            .collect()
    };
    assert_eq!(
        rows(&r),
        rows(&c),
        "ranking the folders gives the live comparison's table"
    );
    for f in ["compare.md", "tracking.png", "inputs.png"] {
        assert!(ranked.join(f).exists(), "{f}");
    }
}

/// `compare --runs` refuses folders of different scenarios and a folder that is not a run,
/// naming them.
#[test]
fn compare_runs_refuses_mixed_scenarios_and_missing_files() {
    let root = temp_dir("compare-runs-bad");
    for (name, scenario) in [("a", "hover"), ("b", "step_response")] {
        let out = Command::new(env!("CARGO_BIN_EXE_quadsim"))
            .args(["run", scenario, "--set", "duration=0.5", "--no-plots", "--out"])
            .arg(root.join(name))
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    }
    let run = |dirs: &[&str]| {
        let mut cmd = Command::new(env!("CARGO_BIN_EXE_quadsim"));
        cmd.args(["compare", "--runs"]);
        for d in dirs {
            cmd.arg(root.join(d));
        }
        cmd.arg("--out").arg(root.join("out")).output().unwrap()
    };
    let out = run(&["a", "b"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("only runs of one scenario"), "{err}");
    let out = run(&["a", "missing"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("missing") && err.contains("summary.json"), "{err}");
    assert!(!root.join("out/compare.md").exists());
}
