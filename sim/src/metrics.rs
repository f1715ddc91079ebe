//! Tracking and fault-estimation metrics of a run.
//!
//! RMSE (not defined in the paper; paper-notes): error = reference - TRUE state over the
//! metric window, with the controller's roll/pitch references of eq. (39) as the attitude
//! reference; also over the whole run. Fault-estimation errors compare the controller's
//! estimates with the injected faults from each fault's onset to the end of the run (over the
//! metric window when the channel has no fault).

use serde::{Deserialize, Serialize};

use crate::log::Recording;
use crate::scenario::{InputChannel, Scenario, SensorChannel};

/// One value per tracked axis (m for x, y, z; rad for roll, pitch, yaw).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct AxisErrors {
    /// x, m.
    pub x: f64,
    /// y, m.
    pub y: f64,
    /// z, m.
    pub z: f64,
    /// roll, rad.
    pub roll: f64,
    /// pitch, rad.
    pub pitch: f64,
    /// yaw, rad.
    pub yaw: f64,
}

impl AxisErrors {
    /// (name, value) pairs in table order.
    pub fn entries(&self) -> [(&'static str, f64); 6] {
        [
            ("x", self.x),
            ("y", self.y),
            ("z", self.z),
            ("roll", self.roll),
            ("pitch", self.pitch),
            ("yaw", self.yaw),
        ]
    }
}

/// RMSE of the fault estimates (None when the controller estimates no faults).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct FaultEstimationErrors {
    /// Roll-rate gyro fault, rad/s.
    pub f_s_roll_rate: Option<f64>,
    /// Yaw-rate gyro fault, rad/s.
    pub f_s_yaw_rate: Option<f64>,
    /// Thrust-channel actuator fault, m/s^2.
    pub u_a_z: Option<f64>,
    /// Pitch-torque actuator fault, N m.
    pub u_a_pitch: Option<f64>,
}

/// All metrics of one run.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    /// Window of `rmse`, s.
    pub window_s: [f64; 2],
    /// Tracking RMSE over the window.
    pub rmse: AxisErrors,
    /// Tracking RMSE over the whole run.
    pub rmse_full: AxisErrors,
    /// Fault-estimation RMSE.
    pub fault_estimation_rmse: FaultEstimationErrors,
}

/// RMSE of `a - b` over the rows whose time lies in `[t0, t1]`; None if a column is missing.
fn rmse(rec: &Recording, a: &str, b: &str, t0: f64, t1: f64) -> Option<f64> {
    let (t, ia, ib) = (rec.index("t")?, rec.index(a)?, rec.index(b)?);
    let (mut sum, mut n) = (0.0, 0usize);
    for k in 0..rec.len() {
        let row = rec.row(k);
        if row[t] >= t0 && row[t] <= t1 {
            let e = row[ia] - row[ib];
            sum += e * e;
            n += 1;
        }
    }
    (n > 0).then(|| (sum / n as f64).sqrt())
}

fn axis_errors(rec: &Recording, t0: f64, t1: f64) -> AxisErrors {
    let f = |r: &str, s: &str| rmse(rec, r, s, t0, t1).unwrap_or(f64::NAN);
    AxisErrors {
        x: f("ref_x", "x"),
        y: f("ref_y", "y"),
        z: f("ref_z", "z"),
        roll: f("ref_roll", "roll"),
        pitch: f("ref_pitch", "pitch"),
        yaw: f("ref_yaw", "yaw"),
    }
}

/// The metric window clipped to a run of `duration_s`; the whole run when the window starts
/// after its end (a scenario shortened with `--set duration=...`).
pub fn effective_window(window_s: [f64; 2], duration_s: f64) -> [f64; 2] {
    if window_s[0] >= duration_s {
        [0.0, duration_s]
    } else {
        [window_s[0], window_s[1].min(duration_s)]
    }
}

/// Computes the metrics of a recorded run of `scenario`.
pub fn compute(rec: &Recording, scenario: &Scenario) -> Metrics {
    let end = scenario.duration;
    let [w0, w1] = effective_window(scenario.metrics.window_s, end);
    let faults = &scenario.faults;
    let est = |truth: &str, estimate: &str, onset: Option<f64>| {
        let (t0, t1) = onset.map_or((w0, w1), |o| (o, end));
        rmse(rec, estimate, truth, t0, t1)
    };
    Metrics {
        window_s: [w0, w1],
        rmse: axis_errors(rec, w0, w1),
        rmse_full: axis_errors(rec, 0.0, end),
        fault_estimation_rmse: FaultEstimationErrors {
            f_s_roll_rate: est("fault_f_s_p", "f_s_hat_p", faults.sensor_onset(SensorChannel::GyroP)),
            f_s_yaw_rate: est("fault_f_s_r", "f_s_hat_r", faults.sensor_onset(SensorChannel::GyroR)),
            u_a_z: est("fault_u_a_z", "u_a_hat_z", faults.actuator_onset(InputChannel::Thrust)),
            u_a_pitch: est(
                "fault_u_a_pitch",
                "u_a_hat_pitch",
                faults.actuator_onset(InputChannel::Pitch),
            ),
        },
    }
}
