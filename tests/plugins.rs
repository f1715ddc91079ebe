//! The alternative controllers (`geometric`, `px4`, `external` with the Python reference client)
//! fly `hover.toml` on the rigid plant with every airframe of `urdf/` and the shared anchors,
//! built from the plant's own `AirframeInfo` (until the registry builds them by name).

use quadsim::controllers::external::{ExternalConfig, ExternalController};
use quadsim::controllers::geometric::{GeometricConfig, GeometricSe3};
use quadsim::controllers::px4::{Px4Cascade, Px4Config};
use quadsim::controllers::{AirframeInfo, Controller, ControllerError};
use quadsim::runner::{RunOptions, RunReport, Status, build_plant, run};

use crate::common::scenario;

/// Every airframe users fly: the project's `urdf/` and the shared anchors' airframes
/// (`architrave.urdf` and `box.urdf` there are obstacles, not vehicles).
fn airframes() -> Vec<String> {
    let root = env!("CARGO_MANIFEST_DIR");
    let mut out: Vec<String> = std::fs::read_dir(format!("{root}/urdf"))
        .expect("urdf/")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "urdf"))
        .map(|p| p.display().to_string())
        .collect();
    out.sort();
    out.extend(
        crate::common::ANCHOR_AIRFRAMES
            .iter()
            .filter_map(|a| crate::common::anchor(a))
            .map(|p| p.display().to_string()),
    );
    out
}

type Make = fn(&AirframeInfo, f64) -> Result<Box<dyn Controller>, ControllerError>;

fn geometric(af: &AirframeInfo, dt: f64) -> Result<Box<dyn Controller>, ControllerError> {
    Ok(Box::new(GeometricSe3::new(&GeometricConfig::default(), af, dt)?))
}

fn px4(af: &AirframeInfo, dt: f64) -> Result<Box<dyn Controller>, ControllerError> {
    Ok(Box::new(Px4Cascade::new(&Px4Config::default(), af, dt)?))
}

fn hover_py(af: &AirframeInfo, dt: f64) -> Result<Box<dyn Controller>, ControllerError> {
    let cfg = ExternalConfig {
        command: vec![
            "python3".into(),
            format!("{}/assets/controllers/hover.py", env!("CARGO_MANIFEST_DIR")),
        ],
        ..Default::default()
    };
    Ok(Box::new(ExternalController::new(&cfg, af, dt)?))
}

/// Flies `hover.toml` (take-off from the ground to a 1 m hover, 10 s) on `airframe`.
fn hover(airframe: &str, make: Make) -> Result<RunReport, ControllerError> {
    let sc = scenario("hover", &[&format!("airframe={airframe}")]);
    let info = build_plant(&sc).expect("plant builds").info;
    let mut c = make(&info, 1.0 / sc.rates.control_hz)?;
    let opts = RunOptions {
        csv: None,
        record: true,
        cancel: None,
    };
    Ok(run(&sc, c.as_mut(), opts).expect("run"))
}

/// Largest |column - target| over t >= t0.
fn max_dev(r: &RunReport, col: &str, target: f64, t0: f64) -> f64 {
    let t = r.recording.column("t").expect("t");
    let c = r.recording.column(col).expect(col);
    t.iter()
        .zip(c)
        .filter(|(t, _)| **t >= t0)
        .map(|(_, v)| (v - target).abs())
        .fold(0.0, f64::max)
}

/// Each controller takes off and holds 1 m: completed, and from 6 s on within 3 cm of the
/// setpoint in z and in x and y (the scale of the rigid plant's settling with ground take-off;
/// the controllers' own step tolerances are tested against the test plant in their crate).
fn flies_every_airframe(name: &str, make: Make) {
    let mut failures = Vec::new();
    for af in airframes() {
        let short = af.rsplit('/').next().unwrap_or(&af).to_string();
        match hover(&af, make) {
            Ok(r) => {
                let dz = max_dev(&r, "z", 1.0, 6.0);
                let dxy = max_dev(&r, "x", 0.0, 6.0).max(max_dev(&r, "y", 0.0, 6.0));
                eprintln!(
                    "{name} on {short}: {:?} {:?}, |z-1| <= {dz:.4} m, |xy| <= {dxy:.4} m after 6 s",
                    r.status, r.reason
                );
                if r.status != Status::Completed || dz > 0.03 || dxy > 0.03 {
                    failures.push(format!("{short}: {:?} {:?} dz {dz} dxy {dxy}", r.status, r.reason));
                }
            }
            Err(e) => {
                eprintln!("{name} on {short}: rejected: {e}");
                failures.push(format!("{short}: rejected: {e}"));
            }
        }
    }
    assert!(failures.is_empty(), "{name}: {failures:#?}");
}

#[test]
fn geometric_flies_every_airframe() {
    flies_every_airframe("geometric", geometric);
}

#[test]
fn px4_flies_every_airframe() {
    flies_every_airframe("px4", px4);
}

#[test]
fn python_reference_client_flies_every_airframe() {
    flies_every_airframe("hover.py", hover_py);
}
