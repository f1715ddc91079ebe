//! Airframe-derived controller gains on the simulator side: the report of `quadsim gains AIRFRAME.urdf [--control-hz HZ]
//! [--out FILE]` ([`gains_report`]): the observer gains L0, K1, K2, Gamma for the airframe and
//! their certificate (`quadsim_controllers::synthesis`).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use quadsim_controllers::design::{self, DesignParams};
use quadsim_controllers::{AirframeInfo, ItsmcConfig, model, synthesis};

use crate::error::{Error, ScenarioError, SimError};
use crate::runner;
use crate::scenario::{self, Override, Scenario};

/// The constants the rigid plant gives a controller for the URDF at `urdf` (limits from its
/// mixer), flown at `control_hz`.
pub fn rigid_airframe_info(urdf: &Path, control_hz: f64) -> Result<AirframeInfo, Error> {
    let sc = rigid_scenario(urdf, control_hz)?;
    Ok(runner::build_plant(&sc)?.info)
}

fn rigid_scenario(urdf: &Path, control_hz: f64) -> Result<Scenario, Error> {
    let set = [
        "plant.kind=rigid".to_string(),
        "plant.rigid.ground=false".to_string(),
        format!("rates.control_hz={control_hz}"),
        // Physics at an integer multiple of the control rate, at least 1 kHz.
        format!(
            "rates.physics_hz={}",
            control_hz * (1000.0 / control_hz).ceil().max(1.0)
        ),
        format!("airframe={}", urdf.display()),
    ];
    let o: Vec<Override> = set.iter().map(|s| s.parse()).collect::<Result<_, _>>()?;
    // The airframe is the user's file, the scenario around it is not: an airframe error names
    // the airframe, never the built-in scenario it was loaded into.
    scenario::load("hover", &o).map(|(sc, _)| sc).map_err(|e| match e {
        ScenarioError::Key { key, reason, .. } if key == "airframe" => Error::Option {
            option: format!("airframe {}", urdf.display()),
            reason,
        },
        e => e.into(),
    })
}

fn matrix_text(out: &mut String, name: &str, rows: &[[f64; 8]]) {
    let _ = writeln!(out, "{name} ({} x 8, rows):", rows.len());
    for r in rows {
        let cells: Vec<String> = r.iter().map(|v| format!("{v:>13.6e}")).collect();
        let _ = writeln!(out, "  [{}]", cells.join(", "));
    }
}

/// `quadsim gains`: computes the observer gains for the airframe `urdf` at `control_hz`
/// (default 400 in the CLI) and returns the report with its certificate; writes it to `out`
/// too when given. A certificate that fails is an error (its text in the reason).
pub fn gains_report(urdf: &Path, control_hz: f64, out: Option<&Path>) -> Result<String, Error> {
    if !(control_hz.is_finite() && control_hz > 0.0) {
        return Err(Error::from(SimError::Controller {
            path: urdf.to_path_buf(),
            source: quadsim_controllers::ControllerError::InvalidConfig {
                key: "control_hz".to_string(),
                reason: format!("must be a positive rate, got {control_hz}"),
            },
        }));
    }
    let info = rigid_airframe_info(urdf, control_hz)?;
    let dt = 1.0 / control_hz;
    let start = Instant::now();
    let wrap = |source| SimError::Controller {
        path: urdf.to_path_buf(),
        source,
    };
    let cfg = ItsmcConfig::for_airframe(&info, dt, &DesignParams::default()).map_err(wrap)?;
    let elapsed = start.elapsed();
    let authority = design::axis_authority(&info).map_err(wrap)?;
    let o = &cfg.proposed.observer;
    let b = model::input_gains(&info);
    let cert = synthesis::certify(o, b, dt);
    let stored = *o == quadsim_controllers::config::ObserverConfig::default();
    let mut s = String::new();
    let _ = writeln!(s, "airframe: {}", urdf.display());
    let _ = writeln!(
        s,
        "mass {} kg, inertia {:?} kg m^2, {} rotors, motor time constant {} s",
        info.mass_kg,
        info.inertia_kg_m2,
        info.rotor_count(),
        info.motor_time_constant_s()
    );
    let _ = writeln!(
        s,
        "axis authority: z {:.4} m/s^2, roll {:.4}, pitch {:.4}, yaw {:.4} rad/s^2",
        authority[0], authority[1], authority[2], authority[3]
    );
    let hover = design::hover_torque_authority(&info);
    let _ = writeln!(
        s,
        "hover torque authority (rotor thrusts adding up to m g): roll {:.6}, pitch {:.6}, yaw {:.6} N m",
        hover[0], hover[1], hover[2]
    );
    let _ = writeln!(s, "control step: {dt} s ({control_hz} Hz)");
    let _ = writeln!(
        s,
        "observer gains: {} (in {:.3} ms)",
        if stored {
            "the paper's appendix, eqs. (41), (42) (stored for this airframe and step)"
        } else {
            "synthesised: discrete Riccati equation of the augmented error dynamics (controllers::synthesis)"
        },
        elapsed.as_secs_f64() * 1e3
    );
    let _ = writeln!(s, "surface k1: {:?} 1/s", cfg.surface.k1);
    let _ = writeln!(s, "actuator-fault estimate limits: {:?}", cfg.proposed.ua_limit);
    s.push_str(&quadsim_controllers::envelope::Envelope::of(&cfg, &info).report());
    matrix_text(&mut s, "L0", &o.l0);
    matrix_text(&mut s, "K1", &o.k1);
    matrix_text(&mut s, "K2", &o.k2);
    let _ = writeln!(s, "Gamma: {:?}", o.gamma);
    let _ = writeln!(s, "tp_scale: {}, kappa: {}, delta: {}", o.tp_scale, o.kappa, o.delta);
    s.push_str(&cert.report());
    if let Some(p) = out {
        std::fs::write(p, &s).map_err(|source| SimError::Output {
            path: PathBuf::from(p),
            source,
        })?;
    }
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn anchor(name: &str) -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../shared/anchors/urdf/{name}.urdf"))
    }

    #[test]
    fn every_airframe_gets_a_passing_certificate() {
        let mut files = vec![
            Path::new(env!("CARGO_MANIFEST_DIR")).join("urdf/paper_quad.urdf"),
            Path::new(env!("CARGO_MANIFEST_DIR")).join("urdf/x_quad.urdf"),
        ];
        for f in ["cf2x", "racer", "hex"] {
            files.push(Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("urdf/{f}.urdf")));
        }
        files.extend(["cf2x", "cf2p", "racer", "hb"].map(anchor).into_iter().filter(|p| {
            let here = p.is_file();
            if !here {
                eprintln!(
                    "skipped: {} is not present (the public anchors are an extra check)",
                    p.display()
                );
            }
            here
        }));
        for f in files {
            for hz in [400.0, 250.0] {
                let text = gains_report(&f, hz, None).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
                assert!(text.contains("certificate: PASS"), "{text}");
            }
        }
    }

    #[test]
    fn bad_rate_and_missing_file_are_errors() {
        let f = Path::new(env!("CARGO_MANIFEST_DIR")).join("urdf/cf2x.urdf");
        assert!(
            gains_report(&f, 0.0, None)
                .unwrap_err()
                .to_string()
                .contains("control_hz")
        );
        for bad in ["/nonexistent/x.urdf", "/dev/zero", "/"] {
            let err = gains_report(Path::new(bad), 400.0, None).unwrap_err().to_string();
            assert!(err.contains(bad), "{err}");
            assert!(!err.contains("hover.toml"), "names a file the user never gave: {err}");
        }
    }
}
