//! The airframe constants a controller gets, as a Python dict (SI units).

use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use quadsim::controllers::AirframeInfo;

/// `Simulation.airframe`: mass, inertia, rotor constants, input limits and the rotors.
pub fn airframe_dict<'py>(py: Python<'py>, a: &AirframeInfo) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("mass_kg", a.mass_kg)?;
    d.set_item("inertia_kg_m2", a.inertia_kg_m2.to_vec())?;
    d.set_item("arm_length_m", a.arm_length_m)?;
    d.set_item("gravity_m_s2", a.gravity_m_s2)?;
    d.set_item("weight_n", a.weight_n())?;
    d.set_item("rotor_count", a.rotor_count())?;
    d.set_item("motor_time_constant_s", a.motor_time_constant_s())?;
    let l = &a.limits;
    let limits = PyDict::new(py);
    limits.set_item("u1_min_n", l.u1_min_n)?;
    limits.set_item("u1_max_n", l.u1_max_n)?;
    limits.set_item("u2_max_nm", l.u2_max_nm)?;
    limits.set_item("u3_max_nm", l.u3_max_nm)?;
    limits.set_item("u4_max_nm", l.u4_max_nm)?;
    d.set_item("limits", limits)?;
    let rotors = PyList::empty(py);
    for r in &a.rotors {
        let x = PyDict::new(py);
        x.set_item("position_m", r.position_m.to_vec())?;
        x.set_item("axis", r.axis.to_vec())?;
        x.set_item("spin_sign", r.spin_sign)?;
        x.set_item("thrust_coeff_n_s2", r.thrust_coeff_n_s2)?;
        x.set_item("torque_coeff_nm_s2", r.torque_coeff_nm_s2)?;
        x.set_item("min_speed_rad_s", r.min_speed_rad_s)?;
        x.set_item("max_speed_rad_s", r.max_speed_rad_s)?;
        x.set_item("time_constant_s", r.time_constant_s)?;
        rotors.append(x)?;
    }
    d.set_item("rotors", rotors)?;
    Ok(d)
}
