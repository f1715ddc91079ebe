//! The paper's claims, on the paper plant, with margins.

use crate::common::{paper_run, scenario, simulate};
use quadsim::controllers::AirframeInfo;

/// The baseline's RMSE must exceed the proposed controller's by at least this factor on the
/// axes the paper says the proposed method wins. (Measured here: 17x to 2000x.)
const MARGIN: f64 = 3.0;

fn assert_wins(key: &str, axes: &[&str]) {
    let p = paper_run(key, "proposed").metrics.rmse.entries();
    let b = paper_run(key, "baseline").metrics.rmse.entries();
    for axis in axes {
        let i = p.iter().position(|(n, _)| n == axis).expect("axis");
        let (vp, vb) = (p[i].1, b[i].1);
        assert!(vp.is_finite() && vb.is_finite(), "{key} {axis}: {vp} {vb}");
        assert!(vb > MARGIN * vp, "{key} {axis}: baseline {vb:.3e} vs proposed {vp:.3e}");
    }
}

#[test]
fn proposed_beats_baseline_under_sensor_fault() {
    assert_wins("sensor_fault", &["roll", "yaw", "x", "y"]);
}

#[test]
fn proposed_beats_baseline_under_actuator_and_sensor_fault() {
    assert_wins("actuator_sensor_fault", &["roll", "yaw", "x", "y", "pitch"]);
}

#[test]
fn every_paper_run_completes() {
    for (s, c, r) in crate::common::paper_runs() {
        assert_eq!(r.status, quadsim::runner::Status::Completed, "{s}/{c}: {:?}", r.reason);
        assert_eq!(r.steps, 40_000, "{s}/{c}");
    }
}

/// Max |estimate - truth| over `[t0, t1]`.
fn max_error(r: &quadsim::runner::RunReport, est: &str, truth: &str, t0: f64, t1: f64) -> f64 {
    let rec = &r.recording;
    let (t, e, f) = (
        rec.column("t").unwrap(),
        rec.column(est).unwrap(),
        rec.column(truth).unwrap(),
    );
    t.iter()
        .zip(e.iter().zip(&f))
        .filter(|(t, _)| **t >= t0 && **t <= t1)
        .map(|(_, (e, f))| (e - f).abs())
        .fold(0.0, f64::max)
}

#[test]
fn observer_follows_the_injected_faults() {
    let r = paper_run("actuator_sensor_fault", "proposed");
    // Gyro p: 0.5 sin(pi t / 2) from 40 s. Once the onset transient is over (1 s), the estimate
    // stays within 5 % of the amplitude.
    let e = max_error(r, "f_s_hat_p", "fault_f_s_p", 41.0, 100.0);
    assert!(e < 0.025, "gyro p estimate error {e}");
    // Gyro r: 0.1 rad/s step at 80 s: within 5 % after 1 s.
    let e = max_error(r, "f_s_hat_r", "fault_f_s_r", 81.0, 100.0);
    assert!(e < 0.005, "gyro r estimate error {e}");
    // Pitch torque 0.2 N m from 60 s: the observer does not model d, so the estimate carries
    // a bias of about I2 d = 0.004 * 0.2 = 8e-4 N m (paper-notes); allow 2.5e-3 N m.
    let e = max_error(r, "u_a_hat_pitch", "fault_u_a_pitch", 62.0, 100.0);
    assert!(e < 2.5e-3, "pitch actuator estimate error {e}");
    // Thrust channel 2.5 + 0.135 sin(pi t / 4) m/s^2 from 80 s: within 5 % of 2.5 once settled.
    let e = max_error(r, "u_a_hat_z", "fault_u_a_z", 90.0, 100.0);
    assert!(e < 0.125, "thrust actuator estimate error {e}");
}

#[test]
fn applied_inputs_never_leave_the_saturation_limits() {
    let lim = AirframeInfo::paper().limits;
    for (s, c, r) in crate::common::paper_runs() {
        let rec = &r.recording;
        let cols: Vec<Vec<f64>> = ["U1", "U2", "U3", "U4"]
            .iter()
            .map(|n| rec.column(n).unwrap())
            .collect();
        let mut u2_saturated = false;
        let rows = (0..rec.len()).map(|k| [cols[0][k], cols[1][k], cols[2][k], cols[3][k]]);
        for (k, u) in rows.enumerate() {
            assert!(lim.contains(u), "{s}/{c} row {k}: {u:?}");
            u2_saturated |= u[1].abs() == lim.u2_max_nm;
        }
        // The limits are really exercised: the roll torque saturates during the steps.
        assert!(
            u2_saturated,
            "{s}/{c}: U2 never reached its limit, the test would prove nothing"
        );
    }
}

#[test]
fn proposed_holds_a_hover_without_fault_or_disturbance() {
    let sc = scenario(
        "paper_fault_free",
        &[
            "reference.steps=[]",
            "reference.initial.position_m=[0.0, 0.0, 1.0]",
            "initial.position_m=[0.0, 0.0, 1.0]",
            "disturbance.angular_accel_rad_s2=[0.0, 0.0, 0.0]",
            "duration=20.0",
        ],
    );
    let r = simulate(&sc, None);
    let rec = &r.recording;
    let weight = sc.vehicle.weight_n();
    let t = rec.column("t").unwrap();
    // The observer starts at zero while the vehicle is at z = 1 m (paper-notes: all observer
    // states start at zero), so the first second is a transient; from 5 s the hover holds.
    let settled: Vec<usize> = (0..t.len()).filter(|&k| t[k] >= 5.0).collect();
    for name in ["x", "y", "roll", "pitch", "yaw"] {
        let c = rec.column(name).unwrap();
        let m = settled.iter().fold(0.0f64, |a, &k| a.max(c[k].abs()));
        assert!(m < 1e-9, "{name} drifted to {m}");
    }
    let z = rec.column("z").unwrap();
    let dz = settled.iter().fold(0.0f64, |a, &k| a.max((z[k] - 1.0).abs()));
    assert!(dz < 1e-6, "altitude error {dz} m");
    // Hover thrust equals weight: on average to 1e-5 m g; the discrete-time reaching law
    // |s|^beta chatters with a 10-step period, bounded here to 0.1 % of m g.
    let u1 = rec.column("U1").unwrap();
    let mean = settled.iter().map(|&k| u1[k]).sum::<f64>() / settled.len() as f64;
    assert!((mean - weight).abs() < 1e-5 * weight, "mean U1 {mean} vs m g {weight}");
    let ripple = settled.iter().fold(0.0f64, |a, &k| a.max((u1[k] - weight).abs()));
    assert!(ripple < 1e-3 * weight, "U1 ripple {ripple} N");
}

#[test]
fn steady_thrust_balances_weight_under_disturbance() {
    // In the fault-free run, once settled, U1 cos(phi) cos(theta) = m g within 0.5 %.
    let r = paper_run("fault_free", "proposed");
    let rec = &r.recording;
    let (t, u1, phi, th) = (
        rec.column("t").unwrap(),
        rec.column("U1").unwrap(),
        rec.column("roll").unwrap(),
        rec.column("pitch").unwrap(),
    );
    let weight = AirframeInfo::paper().weight_n();
    for k in (0..t.len()).filter(|&k| t[k] > 90.0) {
        let lift = u1[k] * phi[k].cos() * th[k].cos();
        assert!(
            (lift - weight).abs() < 0.005 * weight,
            "t = {}: lift {lift} vs {weight}",
            t[k]
        );
    }
}
