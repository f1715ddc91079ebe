//! Recovery after a fault, defined once for the main job's `metrics.md`, `quadsim compare` and
//! campaigns.
//!
//! For each fault onset (faults of zero magnitude have none; faults that start at the same
//! instant share one), on the position error norm e(t) = |p_ref(t) - p(t)| of the log:
//! - the **pre-fault error** is the largest e over the `metrics.pre_fault_s` before the onset
//!   (0 when the onset is at the start);
//! - the **band** is pre-fault error + `metrics.recovery_band_m`;
//! - the **span** runs from the onset to the next later onset, or to the end of the log;
//! - the **peak deviation** is the largest e over the span;
//! - the **recovery time** is the time from the onset until e is back within the band and stays
//!   there to the end of the span: 0 when it never left it; none when it is outside the band at
//!   the end of the span (not recovered before the next fault, or by the end of the run, or the
//!   run ended early: a crash).

use serde::Serialize;

use crate::log::Recording;
use crate::scenario::Scenario;

/// Recovery after one fault onset.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FaultRecovery {
    /// The fault (`u_a roll`, `gyro_p, u_a thrust`, `rotor 1`, ...).
    pub fault: String,
    /// Its onset, s.
    pub onset_s: f64,
    /// Largest position error over the pre-fault time before the onset, m.
    pub pre_fault_m: f64,
    /// Largest position error from the onset to the next onset (or the end), m.
    pub peak_deviation_m: f64,
    /// Time from the onset until the error is back within the band for good, s (None: not
    /// recovered within the span).
    pub recovery_s: Option<f64>,
}

/// The position error norm |p_ref - p| of every row of `log`, with the rows' times (None
/// without the position or reference columns).
pub fn position_errors(log: &Recording) -> Option<(Vec<f64>, Vec<f64>)> {
    let t = log.column("t")?;
    let cols: Vec<Vec<f64>> = ["x", "y", "z", "ref_x", "ref_y", "ref_z"]
        .iter()
        .map(|c| log.column(c))
        .collect::<Option<_>>()?;
    let e = (0..t.len())
        .map(|k| {
            (0..3)
                .map(|i| (cols[i + 3][k] - cols[i][k]).powi(2))
                .sum::<f64>()
                .sqrt()
        })
        .collect();
    Some((t, e))
}

/// The recoveries of a run of `sc` from its recording (empty without fault onsets, or without
/// a recording).
pub fn of_run(sc: &Scenario, log: &Recording) -> Vec<FaultRecovery> {
    let onsets: Vec<(String, f64)> = crate::plots::fault_onsets(&sc.faults)
        .into_iter()
        .map(|o| (o.label, o.t_s))
        .collect();
    match position_errors(log) {
        Some((t, e)) => recoveries(&t, &e, &onsets, sc.metrics.recovery_band_m, sc.metrics.pre_fault_s),
        None => Vec::new(),
    }
}

/// The recovery after each of `onsets` (label, onset time; in any order, returned in time
/// order) of the error `e` sampled at times `t` (s, increasing), with the band `band_m` above
/// the largest error over the `pre_fault_s` before each onset.
pub fn recoveries(t: &[f64], e: &[f64], onsets: &[(String, f64)], band_m: f64, pre_fault_s: f64) -> Vec<FaultRecovery> {
    let mut sorted: Vec<&(String, f64)> = onsets.iter().collect();
    sorted.sort_by(|a, b| a.1.total_cmp(&b.1));
    sorted
        .iter()
        .enumerate()
        .map(|(i, (label, onset))| {
            // Until the next fault that starts later (simultaneous onsets share a span).
            let end = sorted[i + 1..]
                .iter()
                .map(|n| n.1)
                .find(|&o| o > *onset)
                .unwrap_or(f64::INFINITY);
            let rows = |lo: f64, hi: f64| (0..t.len()).filter(move |&k| t[k] >= lo && t[k] < hi);
            let pre_fault_m = rows(onset - pre_fault_s, *onset).map(|k| e[k]).fold(0.0, f64::max);
            let band = pre_fault_m + band_m;
            let span: Vec<usize> = rows(*onset, end).collect();
            let peak_deviation_m = span.iter().map(|&k| e[k]).fold(0.0, f64::max);
            let recovery_s = match span.iter().rev().find(|&&k| e[k] > band) {
                None => Some(0.0),
                Some(&k) if span.last() == Some(&k) => None,
                Some(&k) => Some(t[k + 1] - onset),
            };
            FaultRecovery {
                fault: label.clone(),
                onset_s: *onset,
                pre_fault_m,
                peak_deviation_m,
                recovery_s,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn series(f: impl Fn(f64) -> f64) -> (Vec<f64>, Vec<f64>) {
        let t: Vec<f64> = (0..=1000).map(|k| k as f64 * 0.01).collect();
        let e = t.iter().map(|&t| f(t)).collect();
        (t, e)
    }

    /// An error of 0.05 m before a fault at 2 s, then 0.5 m decaying at 0.3 m/s: back within
    /// the band (0.05 + 0.1 m) after 0.35 / 0.3 = 7/6 s (to the sample, 0.01 s), peak 0.5 m.
    #[test]
    fn recovery_is_the_time_the_error_is_back_within_the_band_above_the_pre_fault_error() {
        let (t, e) = series(|t| {
            if (2.0..3.5).contains(&t) {
                0.5 - 0.3 * (t - 2.0)
            } else {
                0.05
            }
        });
        let r = recoveries(&t, &e, &[("f".into(), 2.0)], 0.1, 1.0);
        assert_eq!(r.len(), 1);
        assert!((r[0].pre_fault_m - 0.05).abs() < 1e-12, "{r:?}");
        assert!((r[0].peak_deviation_m - 0.5).abs() < 1e-12, "{r:?}");
        assert!((r[0].recovery_s.unwrap() - 7.0 / 6.0).abs() <= 0.01, "{r:?}");
        // A stricter band (0.01 m) needs the decay to reach 0.06 m: 0.44 / 0.3 s.
        let strict = recoveries(&t, &e, &[("f".into(), 2.0)], 0.01, 1.0);
        assert!((strict[0].recovery_s.unwrap() - 0.44 / 0.3).abs() <= 0.01, "{strict:?}");
        // Still out of the band at the end of the log: not recovered.
        let (t, e) = series(|t| if t >= 2.0 { 0.5 } else { 0.05 });
        assert_eq!(recoveries(&t, &e, &[("f".into(), 2.0)], 0.1, 1.0)[0].recovery_s, None);
        // Never left the band: recovered at once.
        let (t, e) = series(|_| 0.05);
        assert_eq!(
            recoveries(&t, &e, &[("f".into(), 2.0)], 0.1, 1.0)[0].recovery_s,
            Some(0.0)
        );
    }

    /// Spans end at the next later onset; the pre-fault error of the second fault is what the
    /// first left.
    #[test]
    fn each_fault_has_its_span_and_its_own_pre_fault_error() {
        let (t, e) = series(|t| match t {
            t if t < 2.0 => 0.0,
            t if t < 2.5 => 0.4,
            t if t < 5.0 => 0.2,
            t if t < 5.5 => 0.9,
            _ => 0.2,
        });
        let r = recoveries(&t, &e, &[("b".into(), 5.0), ("a".into(), 2.0)], 0.1, 1.0);
        assert_eq!((r[0].fault.as_str(), r[1].fault.as_str()), ("a", "b"));
        // a: the error settles at 0.2, outside 0 + 0.1 until the next fault: not recovered.
        assert_eq!(r[0].recovery_s, None);
        assert!((r[0].peak_deviation_m - 0.4).abs() < 1e-12);
        // b: its pre-fault error is 0.2; back at 0.2 (within 0.3) from 5.5 s.
        assert!((r[1].pre_fault_m - 0.2).abs() < 1e-12);
        assert!((r[1].recovery_s.unwrap() - 0.5).abs() < 1e-9, "{r:?}");
    }
}
