//! `quadsim.held_wrench`: the wrench the rigid plant's force model makes of rotors held at
//! given speeds, for a given motion through the air (thrust, reaction torques, aerodynamics,
//! ground effect, the rotors' gyroscopic torque; no motor lag, faults or pushes). The
//! cross-check with RotorPy (`benches/rotorpy/check.py`) compares it with RotorPy's
//! `compute_body_wrench` on the same states.

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use quadsim::plant::force_model::{AirState, ForceModel};

use crate::error::guard;
use crate::scenario_source::Source;
use crate::simulation::floats;

fn vec3(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<[f64; 3]> {
    let v = floats(obj, what)?;
    match v.as_slice() {
        [x, y, z] if v.iter().all(|c| c.is_finite()) => Ok([*x, *y, *z]),
        [_, _, _] => Err(PyValueError::new_err(format!("{what}: not finite: {v:?}"))),
        _ => Err(PyValueError::new_err(format!(
            "{what}: expected 3 numbers, got {}",
            v.len()
        ))),
    }
}

/// The body wrench `(force_n, torque_nm)` (body frame, about the centre of mass) of the airframe
/// and `[plant.rigid]` options of `scenario` (a file or a built-in name, or `toml=` text, with
/// `overrides`), with its rotors held at `rotor_speeds` (rad/s, one per rotor), body rates
/// `body_rate` (rad/s), the centre of mass's air-relative velocity `v_air_body` (m/s, body
/// frame), the world's up direction in the body frame `up_body` and the centre of mass's height
/// above z = 0 `height_m` (m; ground effect).
#[pyfunction]
#[pyo3(signature = (rotor_speeds, body_rate, v_air_body, scenario = "hover", overrides = None, *, toml = None, up_body = None, height_m = 1e9))]
#[allow(clippy::too_many_arguments)]
pub fn held_wrench(
    rotor_speeds: &Bound<'_, PyAny>,
    body_rate: &Bound<'_, PyAny>,
    v_air_body: &Bound<'_, PyAny>,
    scenario: &str,
    overrides: Option<&Bound<'_, PyAny>>,
    toml: Option<String>,
    up_body: Option<&Bound<'_, PyAny>>,
    height_m: f64,
) -> PyResult<([f64; 3], [f64; 3])> {
    guard(|| {
        let source = match toml {
            Some(text) => Source::text(text),
            None => Source::named(scenario)?,
        };
        let sc = source.load(&crate::scenario_source::overrides(overrides)?)?;
        let Some(path) = sc.airframe.as_ref() else {
            return Err(PyValueError::new_err(
                "held_wrench: the scenario names no `airframe` (a URDF file)",
            ));
        };
        let af = quadsim::airframe::load(path).map_err(|e| PyValueError::new_err(e.to_string()))?;
        let model = ForceModel::new(&af, &sc.plant.rigid, sc.vehicle.gravity_m_s2)
            .map_err(|e| PyValueError::new_err(format!("{}: {e}", path.display())))?;
        let speeds = floats(rotor_speeds, "rotor_speeds")?;
        if speeds.len() != model.rotor_count() || !speeds.iter().all(|w| w.is_finite() && *w >= 0.0) {
            return Err(PyValueError::new_err(format!(
                "rotor_speeds: expected {} finite speeds >= 0 rad/s, got {speeds:?}",
                model.rotor_count()
            )));
        }
        if !height_m.is_finite() {
            return Err(PyValueError::new_err(format!("height_m: not finite ({height_m})")));
        }
        let air = AirState {
            omega_body_rad_s: vec3(body_rate, "body_rate")?,
            v_air_body_m_s: vec3(v_air_body, "v_air_body")?,
            up_body: match up_body {
                Some(u) => vec3(u, "up_body")?,
                None => [0.0, 0.0, 1.0],
            },
            com_height_m: height_m,
        };
        let w = model.held_wrench(&speeds, &air);
        Ok((w.force_n, w.torque_nm))
    })
}
