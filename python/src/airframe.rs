//! The airframe as Python sees it: exactly the `hello` an external controller gets (so that a
//! controller written for the protocol reads the same dict), with a few derived constants.

use pyo3::prelude::*;
use quadsim::controllers::AirframeInfo;
use quadsim::controllers::external::protocol;

/// The `hello` message of the external-controller protocol for this airframe and control
/// period, as a Python dict (`json.loads` of the very line the simulator would send).
pub fn hello<'py>(py: Python<'py>, a: &AirframeInfo, control_dt_s: f64) -> PyResult<Bound<'py, PyAny>> {
    let line = protocol::hello(a, control_dt_s, &serde_json::Map::new());
    let text = String::from_utf8_lossy(&line).into_owned();
    py.import("json")?.call_method1("loads", (text,))
}

/// `Simulation.airframe`: the hello's `airframe` with `weight_n`, `rotor_count` and
/// `motor_time_constant_s` added.
pub fn airframe_dict<'py>(py: Python<'py>, a: &AirframeInfo, control_dt_s: f64) -> PyResult<Bound<'py, PyAny>> {
    let d = hello(py, a, control_dt_s)?.get_item("airframe")?;
    d.set_item("weight_n", a.weight_n())?;
    d.set_item("rotor_count", a.rotor_count())?;
    d.set_item("motor_time_constant_s", a.motor_time_constant_s())?;
    Ok(d)
}
