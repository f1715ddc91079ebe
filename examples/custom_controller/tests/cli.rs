//! The downstream binary flies a scenario that names its own controller.

use std::path::PathBuf;
use std::process::Command;

fn scenario() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("hover_pd.toml")
}

fn out_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("quadsim-example-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn the_plugin_controller_hovers_at_the_reference() {
    let dir = out_dir("hover");
    let out = Command::new(env!("CARGO_BIN_EXE_custom-quadsim"))
        .arg("run")
        .arg(scenario())
        .args(["--no-plots", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["status"], "completed");
    assert_eq!(s["controller"], "pd_hover");
    // From the ground to 1 m with a 1.5 rad/s, 0.9-damped loop: settled (2 % band) in about
    // 4 / (0.9 * 1.5) = 3 s, so the RMSE over [6, 10] s is well under 5 cm in every axis.
    for axis in ["x", "y", "z"] {
        let e = s["metrics"]["rmse"][axis].as_f64().unwrap();
        assert!(e < 0.05, "{axis} RMSE {e} m");
    }
    assert!(s["metrics"]["rmse"]["z"].as_f64().unwrap() > 0.0);
}

#[test]
fn a_wrong_plugin_parameter_names_file_and_key() {
    let out = Command::new(env!("CARGO_BIN_EXE_custom-quadsim"))
        .arg("check")
        .arg(scenario())
        .args(["--set", "controller.pd_hover.dampin=0.5"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("hover_pd.toml") && err.contains("controller.pd_hover") && err.contains("dampin"),
        "{err}"
    );
    let out = Command::new(env!("CARGO_BIN_EXE_custom-quadsim"))
        .arg("check")
        .arg(scenario())
        .args(["--set", "controller.pd_hover.damping=-1"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("controller.pd_hover.damping"), "{err}");
}

#[test]
fn the_plugin_is_listed_beside_the_builtins() {
    let out = Command::new(env!("CARGO_BIN_EXE_custom-quadsim"))
        .arg("controllers")
        .output()
        .unwrap();
    let list = String::from_utf8_lossy(&out.stdout);
    assert!(list.contains("pd_hover") && list.contains("proposed"), "{list}");
}

/// Runs `custom-quadsim` with `args`; returns (exit code, stdout, stderr).
fn custom(args: &[&std::ffi::OsStr]) -> (Option<i32>, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_custom-quadsim"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn json(path: &std::path::Path) -> serde_json::Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap()
}

#[test]
fn the_plugin_is_compared_with_a_builtin() {
    let dir = out_dir("compare");
    let (code, _, err) = custom(&[
        "compare".as_ref(),
        scenario().as_os_str(),
        "--controllers".as_ref(),
        "pid,pd_hover".as_ref(),
        "--set".as_ref(),
        "duration=8".as_ref(),
        "--out".as_ref(),
        dir.as_os_str(),
    ]);
    assert_eq!(code, Some(0), "{err}");
    let c = json(&dir.join("compare.json"));
    let entries = c["entries"].as_array().unwrap();
    let names: Vec<&str> = entries.iter().map(|e| e["controller"].as_str().unwrap()).collect();
    assert!(names.contains(&"pd_hover") && names.contains(&"pid"), "{c}");
    for e in entries {
        assert_eq!(e["status"], "completed", "{e}");
    }
    assert_eq!(json(&dir.join("pd_hover/summary.json"))["controller"], "pd_hover");
}

/// A campaign over the plugin's scenario: `pd_hover` and `pid` on two yaw references.
fn campaign_file(dir: &std::path::Path) -> PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    let file = dir.join("plugin.toml");
    let text = format!(
        "seed = 7\nscenario = {:?}\nset = [\"duration=4\", \"metrics.window_s=[2.0, 4.0]\"]\n\
         controllers = [\"pid\", \"pd_hover\"]\n[[axes]]\nkey = \"reference.initial.yaw_rad\"\n\
         grid = [0.0, 0.3]\n",
        scenario().display().to_string()
    );
    std::fs::write(&file, text).unwrap();
    file
}

#[test]
fn the_plugin_flies_a_campaign_and_its_dry_run() {
    let dir = out_dir("campaign");
    let file = campaign_file(&dir);
    let (code, table, err) = custom(&["campaign".as_ref(), file.as_os_str(), "--dry-run".as_ref()]);
    assert_eq!(code, Some(0), "{err}");
    assert!(table.contains("pd_hover"), "{table}");
    let out = dir.join("out");
    let (code, _, err) = custom(&[
        "campaign".as_ref(),
        file.as_os_str(),
        "--jobs".as_ref(),
        "1".as_ref(),
        "--out".as_ref(),
        out.as_os_str(),
    ]);
    assert_eq!(code, Some(0), "{err}");
    let results = std::fs::read_to_string(out.join("results.csv")).unwrap();
    let rows: Vec<&str> = results.lines().skip(1).collect();
    assert_eq!(rows.len(), 4, "2 cases x 2 controllers: {results}");
    let plugin: Vec<&&str> = rows.iter().filter(|r| r.contains(",pd_hover,")).collect();
    assert_eq!(plugin.len(), 2, "{results}");
    for r in plugin {
        assert!(r.contains(",completed,"), "{r}");
    }
}

#[test]
fn the_main_job_flies_the_plugin_beside_a_builtin() {
    let dir = out_dir("main");
    let (code, table, err) = custom(&[
        "--controllers".as_ref(),
        "pid,pd_hover".as_ref(),
        "--set".as_ref(),
        "duration=3".as_ref(),
        "--out".as_ref(),
        dir.as_os_str(),
    ]);
    assert_eq!(code, Some(0), "{err}");
    assert!(table.contains("| pd_hover |") && table.contains("| pid |"), "{table}");
    assert_eq!(json(&dir.join("pd_hover/summary.json"))["controller"], "pd_hover");
    assert!(
        std::fs::read_to_string(dir.join("metrics.md"))
            .unwrap()
            .contains("pid vs pd_hover")
    );
    // An unknown name is refused before anything flies.
    let (code, _, err) = custom(&[
        "--controllers".as_ref(),
        "pid,nope".as_ref(),
        "--out".as_ref(),
        dir.join("x").as_os_str(),
    ]);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("--controllers pid,nope: unknown controller `nope`"),
        "{err}"
    );
    assert!(err.contains("pd_hover") && !err.contains("--set"), "{err}");
}
