//! The paper's claims, on the paper plant, with margins.

use crate::common::{paper_run, scenario, simulate};
use quadsim::controllers::{AirframeInfo, Command, ControlInput, Controller, ControllerError};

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

/// Commands a wrench swinging to twice each limit (U1 from -1x to 2x its maximum) at 20 Hz.
struct Overdrive(AirframeInfo);

impl Controller for Overdrive {
    fn name(&self) -> &str {
        "overdrive"
    }
    fn update(&mut self, input: &ControlInput<'_>) -> Result<Command, ControllerError> {
        let l = self.0.limits;
        let s = (2.0 * std::f64::consts::PI * 20.0 * input.time_s).sin();
        let c = (2.0 * std::f64::consts::PI * 20.0 * input.time_s).cos();
        Ok(Command::Wrench([
            l.u1_max_n * (0.5 + 1.5 * s),
            2.0 * l.u2_max_nm * c,
            -2.0 * l.u3_max_nm * s,
            1.2 * l.u4_max_nm * c,
        ]))
    }
}

fn rows(rec: &quadsim::log::Recording, names: [&str; 4]) -> Vec<[f64; 4]> {
    let cols: Vec<Vec<f64>> = names.iter().map(|n| rec.column(n).unwrap()).collect();
    (0..rec.len()).map(|k| std::array::from_fn(|i| cols[i][k])).collect()
}

#[test]
fn the_paper_plant_applies_the_clamp_of_the_command() {
    // A command beyond every limit on both sides: the applied wrench is its clamp, row by row,
    // and equals it where it is inside the limits.
    let sc = scenario(
        "paper_fault_free",
        &["disturbance.angular_accel_rad_s2=[0.0, 0.0, 0.0]", "duration=0.25"],
    );
    let lim = sc.vehicle.limits;
    let r = crate::common::run_with(&sc, &mut Overdrive(AirframeInfo::paper()));
    let (cmd, applied) = (
        rows(&r.recording, ["cmd_U1", "cmd_U2", "cmd_U3", "cmd_U4"]),
        rows(&r.recording, ["U1", "U2", "U3", "U4"]),
    );
    let (mut below, mut above, mut inside) = ([false; 4], [false; 4], [false; 4]);
    let low = [lim.u1_min_n, -lim.u2_max_nm, -lim.u3_max_nm, -lim.u4_max_nm];
    let high = [lim.u1_max_n, lim.u2_max_nm, lim.u3_max_nm, lim.u4_max_nm];
    for (k, (c, u)) in cmd.iter().zip(&applied).enumerate() {
        assert_eq!(*u, lim.saturate(*c), "row {k}: applied vs the clamp of {c:?}");
        for i in 0..4 {
            below[i] |= c[i] < low[i];
            above[i] |= c[i] > high[i];
            inside[i] |= c[i] > low[i] && c[i] < high[i];
        }
    }
    assert!(
        [below, above, inside].iter().all(|v| v.iter().all(|b| *b)),
        "not every side of every limit exercised: {below:?} {above:?} {inside:?}"
    );
    // The dynamics get the clamped thrust, not only the log: the thrust of row k acts until
    // row k + 1, so (vz[k+1] - vz[k]) / dt = U1 cos(roll) cos(pitch) / m - g up to the attitude
    // change within the step (measured 0.02 m/s^2; the unclamped command would differ by up
    // to U1_max / m = 19.6 m/s^2): 0.1 m/s^2.
    let col = |n: &str| r.recording.column(n).unwrap();
    let (vz, roll, pitch) = (col("vz"), col("roll"), col("pitch"));
    let (m, g, dt) = (sc.vehicle.mass_kg, sc.vehicle.gravity_m_s2, 1.0 / sc.rates.control_hz);
    for k in 0..vz.len() - 1 {
        let dv = (vz[k + 1] - vz[k]) / dt;
        let a = applied[k][0] * roll[k].cos() * pitch[k].cos() / m - g;
        assert!(
            (dv - a).abs() < 0.1,
            "row {k}: vertical acceleration {dv}, clamped thrust gives {a}"
        );
    }
}

#[test]
fn the_paper_runs_apply_what_the_controllers_command_and_reach_the_roll_limit() {
    // The controllers saturate their own commands (their unit tests check that the command
    // is the clamp of the unsaturated law); here the plant applies them unchanged, and the
    // roll torque reaches its limit during the steps, so the clamp is exercised in the paper's
    // own runs.
    let lim = AirframeInfo::paper().limits;
    for (s, c, r) in crate::common::paper_runs() {
        let cmd = rows(&r.recording, ["cmd_U1", "cmd_U2", "cmd_U3", "cmd_U4"]);
        let applied = rows(&r.recording, ["U1", "U2", "U3", "U4"]);
        let mut u2_saturated = false;
        for (k, (c_k, u)) in cmd.iter().zip(&applied).enumerate() {
            assert_eq!(*u, lim.saturate(*c_k), "{s}/{c} row {k}");
            u2_saturated |= u[1].abs() == lim.u2_max_nm;
        }
        assert!(u2_saturated, "{s}/{c}: U2 never reached its limit");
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

/// Value of `col` at the last row before `t_s`.
fn value_before(r: &quadsim::runner::RunReport, col: &str, t_s: f64) -> f64 {
    let t = r.recording.column("t").unwrap();
    let k = t.iter().rposition(|x| *x < t_s).expect("row");
    r.recording.column(col).unwrap()[k]
}

#[test]
fn the_baseline_settles_every_fault_free_step() {
    // Steps z = 1 m at 5 s, x = 1 m at 10 s, y = 1 m at 20 s, yaw = 5 deg at 30 s: 15 s after
    // its step each axis is inside the usual 2 % settling band and stays there to the end
    // (the disturbance d acts all along). Measured: the position loop (38) is slow, 97.5 % at
    // 10 s after a step, 99.6 % at 15 s.
    let r = paper_run("fault_free", "baseline");
    let yaw = 5f64.to_radians();
    for (col, target, step_s) in [("z", 1.0, 5.0), ("x", 1.0, 10.0), ("y", 1.0, 20.0), ("yaw", yaw, 30.0)] {
        let before = value_before(r, col, step_s);
        assert!(
            before.abs() < 0.02 * target,
            "baseline {col} = {before} before its step"
        );
        for t in [step_s + 15.0, 70.0, 100.0] {
            let v = value_before(r, col, t);
            assert!(
                (v - target).abs() < 0.02 * target,
                "baseline {col} = {v} at {t} s, step to {target}"
            );
        }
    }
}

#[test]
fn both_controllers_track_the_fault_free_steps_about_equally() {
    // README: "in the fault-free case both controllers are about equal". Stated band: from
    // 15 s on (after the z step's transient) their positions differ by less than 0.5 % of the
    // 1 m steps and their yaw by less than 10 % of the 5 deg step (measured 5.6 %: the yaw laws
    // differ during the yaw step's transient); over [40, 100] s their RMSEs
    // agree within 10 % on x and y (the largest errors, 2e-6 and 8e-5 m) and both are below
    // 1e-4 of the step size on every axis.
    let (p, b) = (paper_run("fault_free", "proposed"), paper_run("fault_free", "baseline"));
    let t = p.recording.column("t").unwrap();
    for (col, band) in [("x", 5e-3), ("y", 5e-3), ("z", 5e-3), ("yaw", 0.1 * 5f64.to_radians())] {
        let (a, c) = (p.recording.column(col).unwrap(), b.recording.column(col).unwrap());
        let worst = (0..t.len())
            .filter(|&k| t[k] >= 15.0)
            .map(|k| (a[k] - c[k]).abs())
            .fold(0.0, f64::max);
        assert!(worst < band, "{col}: the controllers differ by {worst} after 15 s");
    }
    let (rp, rb) = (p.metrics.rmse, b.metrics.rmse);
    for (vp, vb, axis) in [(rp.x, rb.x, "x"), (rp.y, rb.y, "y")] {
        assert!(
            (vb / vp - 1.0).abs() < 0.1,
            "{axis}: baseline {vb:.3e} vs proposed {vp:.3e}"
        );
    }
    let steps = [1.0, 1.0, 1.0, 5f64.to_radians(), 5f64.to_radians(), 5f64.to_radians()];
    for (((axis, vp), (_, vb)), step) in rp.entries().into_iter().zip(rb.entries()).zip(steps) {
        assert!(
            vp < 1e-4 * step && vb < 1e-4 * step,
            "{axis}: proposed {vp:.3e}, baseline {vb:.3e}"
        );
    }
}
