//! What a comparison measures on one run's log: deviation, recovery after each fault onset
//! ([`crate::recovery`]'s definition), control effort and saturation, from the recorded rows.

use serde::Serialize;

use crate::log::Recording;
use crate::recovery::{self, FaultRecovery};

/// The scores of one run over a window.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Scores {
    /// RMS of the position error norm |p_ref - p| over the window, m.
    pub position_rmse_m: f64,
    /// Largest position error norm over the window, m.
    pub max_deviation_m: f64,
    /// RMS over the window of the applied torque norm |(U2, U3, U4)|, N m.
    pub torque_rms_nm: f64,
    /// RMS over the window of the applied thrust minus its mean, N.
    pub thrust_std_n: f64,
    /// Fraction of control steps in the window whose applied wrench differs from the command
    /// (a limit cut it); `None` for rotor-speed commands, and on the rigid plant, whose
    /// applied wrench follows the lagging rotor speeds.
    pub saturated_fraction: Option<f64>,
    /// Recovery after each fault onset (in time order).
    pub recoveries: Vec<FaultRecovery>,
}

fn rms(values: impl Iterator<Item = f64>) -> f64 {
    let (sum, n) = values.fold((0.0, 0usize), |(s, n), v| (s + v * v, n + 1));
    if n == 0 { f64::NAN } else { (sum / n as f64).sqrt() }
}

/// True when the applied component differs from the commanded one by more than rounding.
fn cut(cmd: f64, applied: f64) -> bool {
    (cmd - applied).abs() > 1e-9 * cmd.abs().max(applied.abs()).max(1e-12)
}

/// How recovery is measured: the band above the pre-fault error, m, and the time before an
/// onset that sets the pre-fault error, s (`metrics.recovery_band_m`, `metrics.pre_fault_s`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RecoveryBand {
    /// Band above the pre-fault error, m.
    pub band_m: f64,
    /// Time before the onset over which the pre-fault error is taken, s.
    pub pre_fault_s: f64,
}

/// Scores `log` over `window_s`; `onsets` are the faults (label, onset) to time recoveries
/// after, with `band`. A log without the position columns scores NaN.
pub fn score(log: &Recording, window_s: [f64; 2], onsets: &[(String, f64)], band: RecoveryBand) -> Scores {
    let Some((t, e)) = recovery::position_errors(log) else {
        return Scores {
            position_rmse_m: f64::NAN,
            max_deviation_m: f64::NAN,
            torque_rms_nm: f64::NAN,
            thrust_std_n: f64::NAN,
            saturated_fraction: None,
            recoveries: Vec::new(),
        };
    };
    let inside: Vec<usize> = (0..t.len())
        .filter(|&k| t[k] >= window_s[0] && t[k] <= window_s[1])
        .collect();
    let col = |n: &str| log.column(n).unwrap_or_else(|| vec![f64::NAN; t.len()]);
    let (u1, u2, u3, u4) = (col("U1"), col("U2"), col("U3"), col("U4"));
    let cmd: Vec<Vec<f64>> = ["cmd_U1", "cmd_U2", "cmd_U3", "cmd_U4"]
        .iter()
        .map(|n| col(n))
        .collect();
    let applied = [&u1, &u2, &u3, &u4];
    let mean_u1 = inside.iter().map(|&k| u1[k]).sum::<f64>() / inside.len().max(1) as f64;
    let wrench_cmd = inside.iter().all(|&k| cmd[0][k].is_finite());
    let saturated = inside
        .iter()
        .filter(|&&k| (0..4).any(|i| cut(cmd[i][k], applied[i][k])))
        .count();
    let recoveries = recovery::recoveries(&t, &e, onsets, band.band_m, band.pre_fault_s);
    Scores {
        position_rmse_m: rms(inside.iter().map(|&k| e[k])),
        max_deviation_m: inside.iter().map(|&k| e[k]).fold(0.0, f64::max),
        torque_rms_nm: rms(inside
            .iter()
            .map(|&k| (u2[k] * u2[k] + u3[k] * u3[k] + u4[k] * u4[k]).sqrt())),
        thrust_std_n: rms(inside.iter().map(|&k| u1[k] - mean_u1)),
        saturated_fraction: wrench_cmd.then(|| saturated as f64 / inside.len().max(1) as f64),
        recoveries,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A log where the position error is `e(t)` along x, the reference at 0.
    fn log(samples: &[(f64, f64)], cmd_u1: f64, u1: f64) -> Recording {
        let cols = [
            "t", "x", "y", "z", "ref_x", "ref_y", "ref_z", "cmd_U1", "cmd_U2", "cmd_U3", "cmd_U4", "U1", "U2", "U3",
            "U4",
        ];
        let mut r = Recording::new(cols.iter().map(|c| c.to_string()).collect());
        for &(t, e) in samples {
            r.push(&[t, -e, 0.0, 0.0, 0.0, 0.0, 0.0, cmd_u1, 0.0, 0.0, 0.1, u1, 0.0, 0.0, 0.1]);
        }
        r
    }

    fn band(band_m: f64) -> RecoveryBand {
        RecoveryBand {
            band_m,
            pre_fault_s: 1.0,
        }
    }

    #[test]
    fn recovery_is_the_time_the_error_is_back_within_the_band_for_good() {
        // Error 0 until 1 s, 0.5 m from 1 s to 2 s, back to 0.05 m from 2 s.
        let samples: Vec<(f64, f64)> = (0..400)
            .map(|k| {
                let t = k as f64 * 0.01;
                (
                    t,
                    if (1.0..2.0).contains(&t) {
                        0.5
                    } else if t >= 2.0 {
                        0.05
                    } else {
                        0.0
                    },
                )
            })
            .collect();
        let s = score(&log(&samples, 10.0, 10.0), [0.0, 4.0], &[("f".into(), 1.0)], band(0.1));
        let r = &s.recoveries[0];
        assert!((r.recovery_s.unwrap() - 1.0).abs() < 1e-9, "{r:?}");
        assert_eq!(r.peak_deviation_m, 0.5);
        assert_eq!(s.max_deviation_m, 0.5);
        // RMS of the error: 100 samples at 0.5, 200 at 0.05, 100 at 0 (of 400).
        let expected = ((100.0 * 0.25 + 200.0 * 0.0025) / 400.0f64).sqrt();
        assert!((s.position_rmse_m - expected).abs() < 1e-12);
        assert_eq!(s.saturated_fraction, Some(0.0));
        // Never back: None. Never out: 0.
        let s = score(&log(&samples, 10.0, 10.0), [0.0, 4.0], &[("f".into(), 1.0)], band(0.01));
        assert_eq!(s.recoveries[0].recovery_s, None);
        let s = score(&log(&samples, 10.0, 10.0), [0.0, 4.0], &[("f".into(), 1.0)], band(1.0));
        assert_eq!(s.recoveries[0].recovery_s, Some(0.0));
    }

    #[test]
    fn a_cut_command_counts_as_saturated() {
        let samples: Vec<(f64, f64)> = (0..10).map(|k| (k as f64, 0.0)).collect();
        let s = score(&log(&samples, 12.0, 10.0), [0.0, 9.0], &[], band(0.1));
        assert_eq!(s.saturated_fraction, Some(1.0));
        let s = score(&log(&samples, f64::NAN, 10.0), [0.0, 9.0], &[], band(0.1));
        assert_eq!(s.saturated_fraction, None);
    }
}
