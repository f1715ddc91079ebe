//! `quadsim::metrics` against RMSE computed by hand on small synthetic logs: the window and
//! its inclusive edges, the full-run RMSE, fault-estimation windows from the fault's onset,
//! NaN and missing columns, and the window clipped to a shortened run.

use quadsim::metrics::{MetricsAccumulator, effective_window};
use quadsim::scenario::Scenario;

use crate::common::scenario;

/// Columns of the synthetic logs (units in brackets, as the runner writes them).
const COLUMNS: [&str; 13] = [
    "t[s]",
    "x[m]",
    "y[m]",
    "z[m]",
    "roll[rad]",
    "pitch[rad]",
    "yaw[rad]",
    "ref_x[m]",
    "ref_y[m]",
    "ref_z[m]",
    "ref_roll[rad]",
    "ref_pitch[rad]",
    "ref_yaw[rad]",
];

fn columns(extra: &[&str]) -> Vec<String> {
    COLUMNS.iter().chain(extra).map(|s| s.to_string()).collect()
}

/// A 10 s scenario with the metric window [2, 6] s.
fn ten_seconds(set: &[&str]) -> Scenario {
    let mut all = vec!["duration=10.0", "metrics.window_s=[2.0, 6.0]"];
    all.extend_from_slice(set);
    scenario("paper_fault_free", &all)
}

/// One row: x lags its reference by `ex`, yaw by `eyaw`; the other axes track exactly.
fn row(t: f64, ex: f64, eyaw: f64) -> Vec<f64> {
    vec![
        t,
        1.0 - ex,
        2.0,
        3.0,
        0.1,
        0.2,
        0.3 - eyaw,
        1.0,
        2.0,
        3.0,
        0.1,
        0.2,
        0.3,
    ]
}

#[test]
fn rmse_over_the_window_includes_both_edges_and_nothing_outside() {
    let sc = ten_seconds(&[]);
    let mut m = MetricsAccumulator::new(&columns(&[]), &sc);
    // Rows every second at t = 0..=10; x error = t (so each row is identifiable), yaw error
    // -t / 10.
    for k in 0..=10 {
        let t = k as f64;
        m.push(&row(t, t, -t / 10.0));
    }
    let r = m.finish();
    assert_eq!(r.window_s, [2.0, 6.0]);
    // Window rows t = 2, 3, 4, 5, 6: sqrt((4 + 9 + 16 + 25 + 36) / 5) = sqrt(18).
    assert!((r.rmse.x - 18f64.sqrt()).abs() < 1e-12, "{:?}", r.rmse);
    assert!((r.rmse.yaw - 0.18f64.sqrt()).abs() < 1e-12, "{:?}", r.rmse);
    for v in [r.rmse.y, r.rmse.z, r.rmse.roll, r.rmse.pitch] {
        assert!(v.abs() < 1e-15, "{:?}", r.rmse);
    }
    // Whole run t = 0..=10: sum k^2 = 385 over 11 rows.
    assert!(
        (r.rmse_full.x - (385.0f64 / 11.0).sqrt()).abs() < 1e-12,
        "{:?}",
        r.rmse_full
    );
    // No estimates logged: no fault-estimation metric.
    assert_eq!(r.fault_estimation_rmse.f_s_roll_rate, None);
    assert_eq!(r.fault_estimation_rmse.u_a_pitch, None);
}

#[test]
fn a_nan_inside_the_window_poisons_the_rmse_and_one_outside_does_not() {
    let sc = ten_seconds(&[]);
    let mut inside = MetricsAccumulator::new(&columns(&[]), &sc);
    let mut outside = MetricsAccumulator::new(&columns(&[]), &sc);
    for k in 0..=10 {
        let t = k as f64;
        inside.push(&row(t, if k == 4 { f64::NAN } else { 0.5 }, 0.0));
        outside.push(&row(t, if k == 8 { f64::NAN } else { 0.5 }, 0.0));
    }
    let (a, b) = (inside.finish(), outside.finish());
    assert!(a.rmse.x.is_nan(), "a NaN error must not be skipped: {:?}", a.rmse);
    assert!(a.rmse_full.x.is_nan());
    assert!((b.rmse.x - 0.5).abs() < 1e-15, "{:?}", b.rmse);
    assert!(b.rmse_full.x.is_nan());
    assert_eq!(a.rmse.yaw, 0.0);
}

#[test]
fn fault_estimation_rmse_runs_from_the_fault_onset_or_over_the_window() {
    // A gyro-p fault from t = 7 s: its estimate is scored over [7, 10]; the yaw-rate channel
    // has no fault and is scored over the metric window [2, 6].
    let sc = ten_seconds(&[
        "faults.sensor=[{ channel = \"gyro_p\", start_s = 7.0, signal = { shape = \"step\", value = 0.1 } }]",
    ]);
    let extra = [
        "f_s_hat_p[rad/s]",
        "fault_f_s_p[rad/s]",
        "f_s_hat_r[rad/s]",
        "fault_f_s_r[rad/s]",
    ];
    let mut m = MetricsAccumulator::new(&columns(&extra), &sc);
    for k in 0..=10 {
        let t = k as f64;
        let mut r = row(t, 0.0, 0.0);
        let fault = if t > 7.0 { 0.1 } else { 0.0 };
        // The estimate is off by 0.01 t on p and by 0.02 on r.
        r.extend([fault + 0.01 * t, fault, 0.02, 0.0]);
        m.push(&r);
    }
    let e = m.finish().fault_estimation_rmse;
    // p: t = 7, 8, 9, 10 -> 0.01 sqrt((49 + 64 + 81 + 100) / 4).
    let p = 0.01 * (294.0f64 / 4.0).sqrt();
    assert!((e.f_s_roll_rate.unwrap() - p).abs() < 1e-12, "{e:?} vs {p}");
    assert!((e.f_s_yaw_rate.unwrap() - 0.02).abs() < 1e-12, "{e:?}");
    assert_eq!(e.u_a_z, None);
}

#[test]
fn a_missing_axis_is_nan_and_a_window_past_the_end_becomes_the_whole_run() {
    assert_eq!(effective_window([40.0, 100.0], 100.0), [40.0, 100.0]);
    assert_eq!(effective_window([40.0, 100.0], 60.0), [40.0, 60.0]);
    assert_eq!(effective_window([40.0, 100.0], 30.0), [0.0, 30.0]);
    // A 5 s run of a scenario whose window is [40, 100]: scored over [0, 5].
    let sc = scenario("paper_fault_free", &["duration=5.0"]);
    let cols: Vec<String> = columns(&[]).into_iter().filter(|c| c != "yaw[rad]").collect();
    let mut m = MetricsAccumulator::new(&cols, &sc);
    for k in 0..=5 {
        let mut r = row(k as f64, 0.2, 0.0);
        r.remove(6);
        m.push(&r);
    }
    let r = m.finish();
    assert_eq!(r.window_s, [0.0, 5.0]);
    assert!((r.rmse.x - 0.2).abs() < 1e-15, "{:?}", r.rmse);
    assert!(r.rmse.yaw.is_nan(), "no yaw column: {:?}", r.rmse);
}

#[test]
fn the_runs_rmse_equals_the_rmse_recomputed_from_its_recording() {
    // The metrics of a real run (on the fly, one row at a time) against a plain recomputation
    // from the recorded columns over the same window.
    let sc = scenario("paper_sensor_fault", &["duration=50.0"]);
    let r = crate::common::simulate(&sc, None);
    let rec = &r.recording;
    let t = rec.column("t").unwrap();
    for (axis, value) in r.metrics.rmse.entries() {
        let (a, b) = (rec.column(&format!("ref_{axis}")).unwrap(), rec.column(axis).unwrap());
        let e: Vec<f64> = (0..t.len())
            .filter(|&k| t[k] >= 40.0 && t[k] <= 50.0)
            .map(|k| a[k] - b[k])
            .collect();
        let expect = (e.iter().map(|x| x * x).sum::<f64>() / e.len() as f64).sqrt();
        assert!(e.len() == 4000 || e.len() == 4001, "{axis}: {} rows", e.len());
        assert!(
            (value - expect).abs() <= 1e-12 * expect.max(1e-300),
            "{axis}: {value} vs {expect}"
        );
    }
}
