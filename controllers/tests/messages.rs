//! The error messages of rejected settings, byte for byte: `messages.txt` holds what the
//! built-in controllers said before their checks moved onto `quadsim_controllers::check`, but
//! for one line changed on purpose since: an empty `open_loop.file` is named as that key, not
//! read as the scenario's folder (issue 19).

use std::path::Path;

use quadsim_controllers::AirframeInfo;
use quadsim_controllers::registry::{BuildContext, Params, Registry};
use serde_json::{Value, json};

fn message(kind: &str, params: Value, af: &AirframeInfo, dt: f64) -> String {
    let ctx = BuildContext {
        airframe: af,
        control_dt_s: dt,
        base_dir: Path::new("/nonexistent-quadsim-dir"),
    };
    let p = Params::from_json(params).expect("a table");
    match Registry::default().build(kind, &p, &ctx) {
        Ok(_) => format!("{kind}: accepted"),
        Err(e) => format!("{kind}: {e}"),
    }
}

fn messages() -> Vec<String> {
    let paper = AirframeInfo::paper();
    let dt = 0.0025;
    let mut out = Vec::new();
    let cases: Vec<(&str, Value)> = vec![
        ("proposed", json!({ "position": { "kp_out": [-1.0, 0.0] } })),
        ("proposed", json!({ "position": { "kd_in": [0.0, -2.0] } })),
        ("proposed", json!({ "position": { "derivative_tau_s": 0.0 } })),
        ("proposed", json!({ "position": { "max_accel_m_s2": -1.0 } })),
        ("proposed", json!({ "reference": { "tau_s": 0.0 } })),
        ("proposed", json!({ "reference": { "thrust_floor_fraction": 2.0 } })),
        ("proposed", json!({ "reference": { "max_tilt_deg": 90.0 } })),
        ("proposed", json!({ "surface": { "k1": [25.0, 0.0, 25.0, 25.0] } })),
        ("proposed", json!({ "surface": { "k2": [0.1, 0.1, 0.1, -0.1] } })),
        ("proposed", json!({ "surface": { "q": 4 } })),
        ("proposed", json!({ "surface": { "q": 17 } })),
        ("proposed", json!({ "proposed": { "lambda": [0.0, 1.0, 1.0, 1.0] } })),
        ("proposed", json!({ "proposed": { "h1": [1.0, -1.0, 1.0, 1.0] } })),
        ("proposed", json!({ "proposed": { "h2": [1.0, 1.0, 0.0, 1.0] } })),
        ("proposed", json!({ "proposed": { "alpha": 1.0 } })),
        ("proposed", json!({ "proposed": { "beta": 1.0 } })),
        ("proposed", json!({ "proposed": { "fs_limit": [1.0, 1.0, 1.0, -1.0] } })),
        ("proposed", json!({ "proposed": { "ua_limit": [-1.0, 1.0, 1.0, 1.0] } })),
        ("proposed", json!({ "proposed": { "rbf": { "centers": [] } } })),
        ("proposed", json!({ "proposed": { "rbf": { "sigma_sq": 0.0 } } })),
        (
            "proposed",
            json!({ "proposed": { "rbf": { "gamma": [1.0, -1.0, 1.0, 1.0] } } }),
        ),
        (
            "proposed",
            json!({ "proposed": { "observer": { "gamma": [1.0, -1.0, 1.0, 1.0] } } }),
        ),
        ("proposed", json!({ "proposed": { "observer": { "kappa": -1.0 } } })),
        ("proposed", json!({ "proposed": { "observer": { "delta": 0.0 } } })),
        ("proposed", json!({ "proposed": { "observer": { "tp_scale": 0.0 } } })),
        (
            "proposed",
            json!({ "design": { "observer": { "bandwidth_rad_s": 0.0 } } }),
        ),
        (
            "proposed",
            json!({ "design": { "surface_bandwidth_rad_s": [0.0, 25.0, 25.0, 25.0] } }),
        ),
        ("baseline", json!({ "baseline": { "lambda": [0.0, 1.0, 1.0, 1.0] } })),
        ("baseline", json!({ "baseline": { "h2": [1.0, 1.0, 1.0, -1.0] } })),
        ("baseline", json!({ "baseline": { "beta": 0.0 } })),
        ("pid", json!({ "pid": { "position": { "kp_out": [1.0, -1.0] } } })),
        ("pid", json!({ "pid": { "position": { "ki_in": [-1.0, 0.0] } } })),
        ("pid", json!({ "pid": { "position": { "derivative_tau_s": 0.0 } } })),
        ("pid", json!({ "pid": { "position": { "max_accel_m_s2": -1.0 } } })),
        ("pid", json!({ "pid": { "max_tilt_deg": 0.0 } })),
        ("pid", json!({ "pid": { "max_tilt_deg": 61.0 } })),
        ("pid", json!({ "pid": { "altitude": { "kp": -1.0 } } })),
        ("pid", json!({ "pid": { "altitude": { "ki": -1.0 } } })),
        ("pid", json!({ "pid": { "altitude": { "max_accel_m_s2": 0.0 } } })),
        (
            "pid",
            json!({ "pid": { "altitude": { "integral_max_speed_m_s": -1.0 } } }),
        ),
        ("pid", json!({ "pid": { "attitude": { "kp": [1.0, 1.0, -1.0] } } })),
        (
            "pid",
            json!({ "pid": { "attitude": { "max_rate_rad_s": [1.0, 0.0, 1.0] } } }),
        ),
        ("pid", json!({ "pid": { "rate": { "kp": [-1.0, 1.0, 1.0] } } })),
        ("pid", json!({ "pid": { "rate": { "ki": [1.0, -1.0, 1.0] } } })),
        ("pid", json!({ "pid": { "rate": { "kd": [1.0, 1.0, -1.0] } } })),
        ("pid", json!({ "pid": { "rate": { "derivative_tau_s": 0.0 } } })),
        ("px4", json!({ "px4": { "mpc_xy_p": 0.0 } })),
        ("px4", json!({ "px4": { "mpc_z_vel_max_dn": -1.0 } })),
        ("px4", json!({ "px4": { "mpc_xy_vel_i_acc": -1.0 } })),
        ("px4", json!({ "px4": { "mpc_tiltmax_air": 90.0 } })),
        ("px4", json!({ "px4": { "mpc_thr_max": 0.0 } })),
        ("px4", json!({ "px4": { "mpc_thr_min": 0.95 } })),
        ("px4", json!({ "px4": { "mpc_thr_hover": 0.0 } })),
        ("px4", json!({ "px4": { "mc_yaw_weight": 0.0 } })),
        ("px4", json!({ "px4": { "mc_att_p": [1.0, 0.0, 1.0] } })),
        ("px4", json!({ "px4": { "mc_rate_max": [1.0, 1.0, -1.0] } })),
        ("px4", json!({ "px4": { "mc_rate_k": [0.0, 1.0, 1.0] } })),
        ("px4", json!({ "px4": { "mc_rate_i": [1.0, -1.0, 1.0] } })),
        ("px4", json!({ "px4": { "mc_rate_int_lim": [1.0, 1.0, -1.0] } })),
        ("geometric", json!({ "geometric": { "k_x_1_s2": [1.0, 0.0, 1.0] } })),
        ("geometric", json!({ "geometric": { "k_omega_1_s": [1.0, 1.0, -1.0] } })),
        ("geometric", json!({ "geometric": { "max_tilt_deg": 90.0 } })),
        ("external", json!({ "external": { "command": [] } })),
        (
            "external",
            json!({ "external": { "command": ["x"], "timeout_s": 0.0 } }),
        ),
        (
            "external",
            json!({ "external": { "command": ["x"], "startup_timeout_s": 4000.0 } }),
        ),
        ("open_loop", json!({ "open_loop": { "file": "" } })),
        ("open_loop", json!({ "open_loop": { "file": "missing.csv" } })),
    ];
    for (kind, params) in cases {
        out.push(message(kind, params, &paper, dt));
    }
    // What the airframe and the control step must offer.
    let mut weightless = paper.clone();
    weightless.mass_kg = 0.0;
    let mut weak = paper.clone();
    weak.limits.u1_max_n = 0.5 * paper.weight_n();
    let mut no_yaw = paper.clone();
    no_yaw.limits.u4_max_nm = 0.0;
    for af in [&weightless, &weak, &no_yaw] {
        for kind in ["proposed", "pid", "px4", "geometric"] {
            out.push(message(kind, json!({}), af, dt));
        }
    }
    for kind in ["proposed", "px4", "geometric", "external"] {
        out.push(message(kind, json!({ "external": { "command": ["x"] } }), &paper, 0.0));
    }
    out
}

#[test]
fn rejected_settings_say_what_they_always_said() {
    let got = messages().join("\n") + "\n";
    if let Ok(path) = std::env::var("QUADSIM_WRITE_MESSAGES") {
        std::fs::write(path, &got).unwrap();
    }
    let want = include_str!("messages.txt");
    assert_eq!(got, want);
}
