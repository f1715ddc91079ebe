//! Time shapes of faults.

use serde::{Deserialize, Serialize};

/// The shape of a scheduled fault. Time arguments of `sine` are simulation time t (s), as in
/// the paper's eq. (40) (`0.5 sin(pi t / 2)` for t > 40 s); `ramp` and `drift` start at the
/// onset. `stuck`, `scale`, `dropout` and `delay` transform the channel instead of adding to
/// it (sensor faults only).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(tag = "shape", rename_all = "snake_case", deny_unknown_fields)]
pub enum Signal {
    /// Adds a constant from the onset.
    Step {
        /// Value (unit of the channel).
        value: f64,
    },
    /// Adds a value growing linearly from 0 at the onset to `value` after `duration_s`, then
    /// holding.
    Ramp {
        /// Final value (unit of the channel).
        value: f64,
        /// Time to reach it, s.
        duration_s: f64,
    },
    /// Adds `offset + amplitude sin(2 pi frequency t + phase)`.
    Sine {
        /// Constant part (unit of the channel).
        #[serde(default)]
        offset: f64,
        /// Amplitude (unit of the channel).
        amplitude: f64,
        /// Frequency, Hz.
        frequency_hz: f64,
        /// Phase, rad.
        #[serde(default)]
        phase_rad: f64,
    },
    /// Adds `rate (t - onset)`, without bound (a drifting sensor).
    Drift {
        /// Rate, unit of the channel per second.
        rate_per_s: f64,
    },
    /// The channel freezes: at `value`, or at its reading at the onset when no value is given.
    Stuck {
        /// Frozen value (unit of the channel).
        #[serde(default)]
        value: Option<f64>,
    },
    /// The channel is multiplied by `factor` (a scale-factor error).
    Scale {
        /// Factor, dimensionless.
        factor: f64,
    },
    /// Readings are lost: at each control step, with probability `probability`, the channel
    /// keeps the reading it last delivered instead of a new one (1: it freezes at its last
    /// reading before the onset). The draws are seeded from the run's seed, one stream per
    /// fault.
    Dropout {
        /// Chance that a reading is lost, dimensionless, in [0, 1].
        probability: f64,
    },
    /// The channel reads its value of `steps` control steps before (a lagging sensor, a stale
    /// estimate), counted through the onset.
    Delay {
        /// Age of the reading, control steps.
        steps: u32,
    },
}

impl Signal {
    /// True for the shapes that add to the channel (step, ramp, sine, drift).
    pub fn is_additive(&self) -> bool {
        !matches!(
            self,
            Signal::Stuck { .. } | Signal::Scale { .. } | Signal::Dropout { .. } | Signal::Delay { .. }
        )
    }

    /// True when the signal changes nothing (a zero step, ramp, sine or drift, a scale of 1):
    /// the no-fault point of a study, flown like any fault but left out of fault onsets and
    /// recovery tables.
    pub fn is_null(&self) -> bool {
        match *self {
            Signal::Step { value } | Signal::Ramp { value, .. } => value == 0.0,
            Signal::Sine { offset, amplitude, .. } => offset == 0.0 && amplitude == 0.0,
            Signal::Drift { rate_per_s } => rate_per_s == 0.0,
            Signal::Scale { factor } => factor == 1.0,
            Signal::Dropout { probability } => probability == 0.0,
            Signal::Delay { steps } => steps == 0,
            Signal::Stuck { .. } => false,
        }
    }

    /// The additive value at `t_s` of a signal whose onset is `onset_s` (0 for stuck, scale).
    pub fn value(&self, t_s: f64, onset_s: f64) -> f64 {
        match *self {
            Signal::Step { value } => value,
            Signal::Ramp { value, duration_s } => value * ((t_s - onset_s) / duration_s).clamp(0.0, 1.0),
            Signal::Sine {
                offset,
                amplitude,
                frequency_hz,
                phase_rad,
            } => offset + amplitude * (std::f64::consts::TAU * frequency_hz * t_s + phase_rad).sin(),
            Signal::Drift { rate_per_s } => rate_per_s * (t_s - onset_s),
            Signal::Stuck { .. } | Signal::Scale { .. } | Signal::Dropout { .. } | Signal::Delay { .. } => 0.0,
        }
    }

    /// Applies the fault to a reading `x`; `held` keeps a stuck channel's frozen value.
    /// `dropout` and `delay` need a history and draws: [`crate::faults::SensorFaults`] applies
    /// them (here they pass `x` through).
    pub fn apply(&self, x: f64, t_s: f64, onset_s: f64, held: &mut Option<f64>) -> f64 {
        match *self {
            Signal::Stuck { value } => *held.get_or_insert(value.unwrap_or(x)),
            Signal::Scale { factor } => x * factor,
            Signal::Dropout { .. } | Signal::Delay { .. } => x,
            _ => x + self.value(t_s, onset_s),
        }
    }

    /// Checks the shape's parameters (keys below the signal, e.g. `duration_s`).
    pub fn validate(&self) -> crate::check::Checked {
        match *self {
            Signal::Ramp { duration_s, .. } => crate::check::positive("duration_s", duration_s),
            Signal::Sine { frequency_hz, .. } => crate::check::non_negative("frequency_hz", frequency_hz),
            Signal::Dropout { probability } => crate::check::in_range("probability", probability, 0.0, 1.0),
            Signal::Delay { steps } if steps > crate::limits::MAX_LATENCY_STEPS => Err(crate::check::Invalid::new(
                "steps",
                format!(
                    "{steps} control steps: at most {} (MAX_LATENCY_STEPS)",
                    crate::limits::MAX_LATENCY_STEPS
                ),
            )),
            _ => Ok(()),
        }
    }
}

/// A signal active on `(start_s, end_s]` (the paper's faults start "for t > 40 s").
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Window {
    /// Onset, s; the signal is zero up to and including it.
    pub start_s: f64,
    /// End, s (none: to the end of the run).
    #[serde(default)]
    pub end_s: Option<f64>,
}

impl Window {
    /// True when `t_s` lies in `(start_s, end_s]`.
    pub fn contains(&self, t_s: f64) -> bool {
        t_s > self.start_s && self.end_s.is_none_or(|e| t_s <= e)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_sensor_fault_shape() {
        // f_sx = 0.5 sin(pi t / 2): frequency 0.25 Hz.
        let s = Signal::Sine {
            offset: 0.0,
            amplitude: 0.5,
            frequency_hz: 0.25,
            phase_rad: 0.0,
        };
        assert!((s.value(41.0, 40.0) - 0.5 * (std::f64::consts::PI * 41.0 / 2.0).sin()).abs() < 1e-12);
        let w = Window {
            start_s: 40.0,
            end_s: None,
        };
        assert!(!w.contains(40.0) && w.contains(40.0025));
    }

    #[test]
    fn ramp_drift_stuck_scale() {
        let ramp = Signal::Ramp {
            value: 2.0,
            duration_s: 4.0,
        };
        assert_eq!(ramp.value(11.0, 10.0), 0.5);
        assert_eq!(ramp.value(20.0, 10.0), 2.0);
        let drift = Signal::Drift { rate_per_s: 0.1 };
        assert!((drift.value(30.0, 10.0) - 2.0).abs() < 1e-12);
        let mut held = None;
        let stuck = Signal::Stuck { value: None };
        assert_eq!(stuck.apply(3.0, 10.1, 10.0, &mut held), 3.0);
        assert_eq!(stuck.apply(7.0, 10.2, 10.0, &mut held), 3.0);
        let scale = Signal::Scale { factor: 0.5 };
        assert_eq!(scale.apply(3.0, 1.0, 0.0, &mut None), 1.5);
        assert!(!scale.is_additive() && drift.is_additive());
        assert!(
            Signal::Ramp {
                value: 1.0,
                duration_s: 0.0
            }
            .validate()
            .is_err()
        );
    }
}
