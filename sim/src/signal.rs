//! Time signals that shape faults and disturbances.

use serde::{Deserialize, Serialize};

/// The shape of a scheduled signal. Time arguments are simulation time t (s), as in the paper's
/// eq. (40) (`0.5 sin(pi t / 2)` for t > 40 s), except for `ramp`, which starts at the onset.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "shape", rename_all = "snake_case", deny_unknown_fields)]
pub enum Signal {
    /// A constant value from the onset.
    Step {
        /// Value (unit of the channel).
        value: f64,
    },
    /// `slope (t - onset)`.
    Ramp {
        /// Slope (unit of the channel per second).
        slope_per_s: f64,
    },
    /// `offset + amplitude sin(2 pi frequency t + phase)`.
    Sine {
        /// Constant part.
        #[serde(default)]
        offset: f64,
        /// Amplitude.
        amplitude: f64,
        /// Frequency, Hz.
        frequency_hz: f64,
        /// Phase, rad.
        #[serde(default)]
        phase_rad: f64,
    },
}

impl Signal {
    /// Value at time `t_s` for a signal whose onset is `onset_s`.
    pub fn value(&self, t_s: f64, onset_s: f64) -> f64 {
        match *self {
            Signal::Step { value } => value,
            Signal::Ramp { slope_per_s } => slope_per_s * (t_s - onset_s),
            Signal::Sine {
                offset,
                amplitude,
                frequency_hz,
                phase_rad,
            } => offset + amplitude * (std::f64::consts::TAU * frequency_hz * t_s + phase_rad).sin(),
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
}
