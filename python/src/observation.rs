//! What `Simulation.observe()` returns: the controller's view as a dict of numpy arrays (SI
//! units, radians), and the privileged truth beside it.

use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use quadsim::controllers::{CameraFrame, ControlInput, frames};
use quadsim::runner::Simulation;

/// A float64 array of `v`.
pub fn array<'py>(py: Python<'py>, v: &[f64]) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, v)
}

/// The rotation matrix (body to world, row-major 3 x 3) of a quaternion (w, x, y, z).
fn rotation_rows(q: [f64; 4]) -> [f64; 9] {
    let r = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q[0], q[1], q[2], q[3]))
        .to_rotation_matrix();
    let m = r.matrix();
    [
        m[(0, 0)],
        m[(0, 1)],
        m[(0, 2)],
        m[(1, 0)],
        m[(1, 1)],
        m[(1, 2)],
        m[(2, 0)],
        m[(2, 1)],
        m[(2, 2)],
    ]
}

fn matrix<'py>(py: Python<'py>, q: [f64; 4]) -> PyResult<Bound<'py, PyAny>> {
    Ok(array(py, &rotation_rows(q)).reshape([3, 3])?.into_any())
}

/// The controller's view of one control instant: what a built-in controller's `update` gets.
pub fn controller_view<'py>(py: Python<'py>, input: &ControlInput<'_>) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("time_s", input.time_s)?;
    d.set_item("step", input.step)?;
    d.set_item("dt_s", input.dt_s)?;
    let m = input.measurement;
    let meas = PyDict::new(py);
    meas.set_item("position_m", array(py, &m.position_m))?;
    meas.set_item("velocity_m_s", array(py, &m.velocity_m_s))?;
    meas.set_item("euler_rad", array(py, &m.euler_rad))?;
    meas.set_item("gyro_rad_s", array(py, &m.gyro_rad_s))?;
    meas.set_item("accel_m_s2", array(py, &m.accel_m_s2))?;
    let q = frames::quat_to_wxyz(&frames::quat_from_euler_zyx(m.euler_rad));
    meas.set_item("quaternion", array(py, &q))?;
    meas.set_item("rotation_matrix", matrix(py, q)?)?;
    d.set_item("measurement", meas)?;
    let r = input.reference;
    let reference = PyDict::new(py);
    reference.set_item("position_m", array(py, &r.position_m))?;
    reference.set_item("yaw_rad", r.yaw_rad)?;
    reference.set_item("velocity_m_s", array(py, &r.velocity_m_s))?;
    reference.set_item("acceleration_m_s2", array(py, &r.acceleration_m_s2))?;
    reference.set_item("jerk_m_s3", array(py, &r.jerk_m_s3))?;
    reference.set_item("yaw_rate_rad_s", r.yaw_rate_rad_s)?;
    d.set_item("reference", reference)?;
    match input.applied_wrench {
        Some(w) => d.set_item("applied_wrench", array(py, &w))?,
        None => d.set_item("applied_wrench", py.None())?,
    }
    let cameras = PyDict::new(py);
    for f in input.cameras {
        cameras.set_item(&f.name, camera_view(py, f)?)?;
    }
    d.set_item("cameras", cameras)?;
    Ok(d)
}

/// One camera's latest frame: when it was taken, its pinhole and mount, and its images as
/// arrays of rows (`rgb` uint8 (H, W, 3), `depth_m` float32 (H, W), `segmentation` uint16
/// (H, W)), each only when the camera records it.
fn camera_view<'py>(py: Python<'py>, f: &CameraFrame) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("index", f.index)?;
    d.set_item("time_s", f.time_s)?;
    d.set_item("width", f.width)?;
    d.set_item("height", f.height)?;
    d.set_item("intrinsics_px", array(py, &f.intrinsics_px))?;
    d.set_item("mount_xyz_m", array(py, &f.mount.0))?;
    d.set_item("mount_wxyz", array(py, &f.mount.1))?;
    let (h, w) = (f.height as usize, f.width as usize);
    if !f.rgb.is_empty() {
        d.set_item("rgb", PyArray1::from_slice(py, &f.rgb).reshape([h, w, 3])?)?;
    }
    if !f.depth_m.is_empty() {
        d.set_item("depth_m", PyArray1::from_slice(py, &f.depth_m).reshape([h, w])?)?;
    }
    if !f.segmentation.is_empty() {
        d.set_item(
            "segmentation",
            PyArray1::from_slice(py, &f.segmentation).reshape([h, w])?,
        )?;
    }
    Ok(d)
}

/// The true state and the true faults at this control instant, which a controller never sees.
pub fn privileged<'py>(py: Python<'py>, sim: &Simulation<'_>) -> PyResult<Bound<'py, PyAny>> {
    let s = sim.state();
    let state = PyDict::new(py);
    state.set_item("position_m", array(py, &s.position_m))?;
    state.set_item("velocity_m_s", array(py, &s.velocity_m_s))?;
    state.set_item("euler_rad", array(py, &s.euler_rad))?;
    state.set_item("euler_rate_rad_s", array(py, &s.euler_rate_rad_s))?;
    state.set_item("body_rate_rad_s", array(py, &s.body_rate_rad_s))?;
    state.set_item("quaternion", array(py, &s.quaternion))?;
    state.set_item("rotation_matrix", matrix(py, s.quaternion)?)?;
    state.set_item("specific_force_m_s2", array(py, &s.specific_force_m_s2))?;
    let (sensor, actuator, rotors) = sim.true_faults();
    let faults = PyDict::new(py);
    faults.set_item("sensor", array(py, &sensor))?;
    faults.set_item("actuator", array(py, &actuator))?;
    let effectiveness: Vec<f64> = if rotors.is_empty() {
        vec![1.0; sim.airframe().rotor_count()]
    } else {
        rotors.iter().map(|r| r.effectiveness).collect()
    };
    faults.set_item("rotor_effectiveness", array(py, &effectiveness))?;
    let privileged = PyDict::new(py);
    privileged.set_item("state", state)?;
    privileged.set_item("faults", faults)?;
    Ok(privileged.into_any())
}
