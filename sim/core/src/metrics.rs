//! Tracking and fault-estimation metrics of a run.
//!
//! RMSE (not defined in the paper; paper-notes): error = reference - TRUE state over the
//! metric window, with the controller's roll/pitch references of eq. (39) as the attitude
//! reference; also over the whole run. Fault-estimation errors compare the controller's
//! estimates with the injected faults from each fault's onset to the end of the run (over the
//! metric window when the channel has no fault).

use serde::{Deserialize, Serialize};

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

/// RMSE of the fault estimates on every channel the observer estimates (None when the
/// controller estimates no faults). The paper's tables use the roll-rate and yaw-rate gyro
/// faults and the thrust and pitch actuator faults.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct FaultEstimationErrors {
    /// Roll-rate gyro fault, rad/s.
    pub f_s_roll_rate: Option<f64>,
    /// Pitch-rate gyro fault, rad/s.
    pub f_s_pitch_rate: Option<f64>,
    /// Yaw-rate gyro fault, rad/s.
    pub f_s_yaw_rate: Option<f64>,
    /// Thrust-channel actuator fault, m/s^2.
    pub u_a_z: Option<f64>,
    /// Roll-torque actuator fault, N m.
    pub u_a_roll: Option<f64>,
    /// Pitch-torque actuator fault, N m.
    pub u_a_pitch: Option<f64>,
    /// Yaw-torque actuator fault, N m.
    pub u_a_yaw: Option<f64>,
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

/// Accumulates sum of squares of `a - b` over a time window, for many column pairs in one
/// pass over the rows (the recording is row-major and large: one pass, not one per metric).
struct Accumulator {
    a: usize,
    b: usize,
    t0: f64,
    t1: f64,
    sum: f64,
    n: usize,
}

impl Accumulator {
    fn value(&self) -> Option<f64> {
        (self.n > 0).then(|| (self.sum / self.n as f64).sqrt())
    }
}

/// Metrics computed on the fly, one logged row at a time (no second pass over the log).
pub struct MetricsAccumulator {
    time: Option<usize>,
    acc: Vec<Option<Accumulator>>,
    window_s: [f64; 2],
}

impl std::fmt::Debug for MetricsAccumulator {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MetricsAccumulator")
            .field("window_s", &self.window_s)
            .finish_non_exhaustive()
    }
}

impl MetricsAccumulator {
    /// An accumulator for rows with these `columns` of a run of `scenario`.
    pub fn new(columns: &[String], scenario: &Scenario) -> Self {
        let index = |name: &str| {
            columns
                .iter()
                .position(|c| c == name || crate::log::base_name(c) == name)
        };
        let end = scenario.duration;
        let [w0, w1] = effective_window(scenario.metrics.window_s, end);
        let faults = &scenario.faults;
        let window = |onset: Option<f64>| onset.map_or((w0, w1), |o| (o, end));
        let estimates = [
            (
                "f_s_hat_p",
                "fault_f_s_p",
                window(faults.sensor_onset(SensorChannel::GyroP)),
            ),
            (
                "f_s_hat_r",
                "fault_f_s_r",
                window(faults.sensor_onset(SensorChannel::GyroR)),
            ),
            (
                "u_a_hat_z",
                "fault_u_a_z",
                window(faults.actuator_onset(InputChannel::Thrust)),
            ),
            (
                "u_a_hat_pitch",
                "fault_u_a_pitch",
                window(faults.actuator_onset(InputChannel::Pitch)),
            ),
            (
                "f_s_hat_q",
                "fault_f_s_q",
                window(faults.sensor_onset(SensorChannel::GyroQ)),
            ),
            (
                "u_a_hat_roll",
                "fault_u_a_roll",
                window(faults.actuator_onset(InputChannel::Roll)),
            ),
            (
                "u_a_hat_yaw",
                "fault_u_a_yaw",
                window(faults.actuator_onset(InputChannel::Yaw)),
            ),
        ];
        let acc = AXES
            .iter()
            .map(|(r, s)| (*r, *s, w0, w1))
            .chain(AXES.iter().map(|(r, s)| (*r, *s, 0.0, end)))
            .chain(estimates.iter().map(|(e, t, (t0, t1))| (*e, *t, *t0, *t1)))
            .map(|(a, b, t0, t1)| {
                Some(Accumulator {
                    a: index(a)?,
                    b: index(b)?,
                    t0,
                    t1,
                    sum: 0.0,
                    n: 0,
                })
            })
            .collect();
        Self {
            time: index("t"),
            acc,
            window_s: [w0, w1],
        }
    }

    /// Adds one logged row.
    pub fn push(&mut self, row: &[f64]) {
        let Some(t) = self.time else { return };
        let time = row[t];
        for m in self.acc.iter_mut().flatten() {
            if time >= m.t0 && time <= m.t1 {
                let e = row[m.a] - row[m.b];
                m.sum += e * e;
                m.n += 1;
            }
        }
    }

    /// The metrics of the rows pushed so far.
    pub fn finish(&self) -> Metrics {
        let v: Vec<Option<f64>> = self
            .acc
            .iter()
            .map(|m| m.as_ref().and_then(Accumulator::value))
            .collect();
        Metrics {
            window_s: self.window_s,
            rmse: axis_errors(&v[0..6]),
            rmse_full: axis_errors(&v[6..12]),
            fault_estimation_rmse: FaultEstimationErrors {
                f_s_roll_rate: v[12],
                f_s_yaw_rate: v[13],
                u_a_z: v[14],
                u_a_pitch: v[15],
                f_s_pitch_rate: v[16],
                u_a_roll: v[17],
                u_a_yaw: v[18],
            },
        }
    }
}

/// (reference, state) column pairs of the tracked axes, in [`AxisErrors`] order.
const AXES: [(&str, &str); 6] = [
    ("ref_x", "x"),
    ("ref_y", "y"),
    ("ref_z", "z"),
    ("ref_roll", "roll"),
    ("ref_pitch", "pitch"),
    ("ref_yaw", "yaw"),
];

fn axis_errors(v: &[Option<f64>]) -> AxisErrors {
    let f = |i: usize| v[i].unwrap_or(f64::NAN);
    AxisErrors {
        x: f(0),
        y: f(1),
        z: f(2),
        roll: f(3),
        pitch: f(4),
        yaw: f(5),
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
