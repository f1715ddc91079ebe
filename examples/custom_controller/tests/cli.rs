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
