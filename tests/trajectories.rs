//! Trajectory tracking with feed-forward (issue 10 item 11): the `pid` controller follows the
//! figure eight and a minimum-snap trajectory on x_quad and cf2x, and the feed-forward cuts
//! the tracking error.
//!
//! Bounds from the loop: the `pid` position loop is `e'' + kp_in e' + kp_in kp_out e = d` per
//! axis (defaults kp_in = 2.5 1/s, kp_out = 1 1/s: natural frequency 1.58 rad/s). With the
//! reference velocity and acceleration fed forward, the only drive `d` left is the lag of the
//! inner loops behind the commanded acceleration, `d ~ tau_i j_d` with the reference jerk `j_d`
//! and `tau_i = 1 / kp_att + 1 / kp_rate + tau_motor` (attitude P, rate P, motor time constant).
//! A sinusoid of frequency w then leaves an error of amplitude
//! `tau_i |j| / |kp_in kp_out - w^2 + i kp_in w|`; without feed-forward the error is the
//! reference times `|s (s + kp_in)| / |s^2 + kp_in s + kp_in kp_out|` at `s = i w`.

use quadsim::controllers::config::PidConfig;
use quadsim::runner::build_plant;
use quadsim::scenario::Scenario;

use crate::common::{airframe_path, scenario, simulate};

const AIRFRAMES: [&str; 2] = ["urdf/x_quad.urdf", "urdf/cf2x.urdf"];

/// 3-D position RMSE over the scenario's metric window, m.
fn position_rmse(sc: &Scenario) -> f64 {
    let r = simulate(sc, None);
    assert_eq!(format!("{:?}", r.status), "Completed", "{:?}", r.reason);
    let e = r.metrics.rmse;
    (e.x * e.x + e.y * e.y + e.z * e.z).sqrt()
}

/// The inner-loop lag tau_i of the default `pid` on this scenario's airframe, s.
fn inner_lag_s(sc: &Scenario) -> f64 {
    let p = PidConfig::default();
    let motor = build_plant(sc).expect("plant").info.motor_time_constant_s();
    1.0 / p.attitude.kp[0] + 1.0 / p.rate.kp[0] + motor
}

/// |kp_in kp_out - w^2 + i kp_in w| of the default `pid` position loop.
fn loop_modulus(w: f64) -> f64 {
    let p = PidConfig::default_position();
    let (ki, ko) = (p.kp_in[0], p.kp_out[0]);
    (ki * ko - w * w).hypot(ki * w)
}

/// RMSE with and without feed-forward of a scenario on an airframe.
fn with_and_without(label: &str, name: &str, airframe: &str, set: &[&str]) -> (Scenario, f64, f64) {
    let af = format!("airframe={}", airframe_path(airframe).display());
    let mut on: Vec<&str> = vec![&af];
    on.extend_from_slice(set);
    let sc = scenario(name, &on);
    let mut off = on.clone();
    off.push("controller.pid.feedforward=false");
    let sc_off = scenario(name, &off);
    let (a, b) = (position_rmse(&sc), position_rmse(&sc_off));
    eprintln!("{label} on {airframe}: position RMSE {a:.4} m with feed-forward, {b:.4} m without");
    (sc, a, b)
}

#[test]
fn figure_eight_is_tracked_and_feedforward_cuts_the_error() {
    // The scenario's lemniscate: a_x = 1.5 m at w, a_y = 0.75 m at 2 w, w = 2 pi / 10 s.
    let w = std::f64::consts::TAU / 10.0;
    let axes = [(1.5, w), (0.75, 2.0 * w)];
    for airframe in AIRFRAMES {
        let (sc, ff, no_ff) = with_and_without("figure_eight", "figure_eight", airframe, &[]);
        let tau = inner_lag_s(&sc);
        // Lag-driven error with feed-forward, RMS of the two sinusoids (amplitude / sqrt 2).
        let lag: f64 = axes
            .iter()
            .map(|&(a, w)| (tau * a * w.powi(3) / loop_modulus(w)).powi(2) / 2.0)
            .sum::<f64>()
            .sqrt();
        // The loop's own lag without feed-forward.
        let plain: f64 = axes
            .iter()
            .map(|&(a, w)| (a * (w * w.hypot(2.5)) / loop_modulus(w)).powi(2) / 2.0)
            .sum::<f64>()
            .sqrt();
        eprintln!("  predicted: {lag:.4} m (inner-loop lag {tau:.3} s) with, {plain:.4} m without");
        assert!(
            ff < 2.0 * lag,
            "{airframe}: RMSE {ff} m with feed-forward above 2 x {lag} m"
        );
        assert!(
            (no_ff - plain).abs() < 0.25 * plain,
            "{airframe}: RMSE {no_ff} m without feed-forward, the linear loop predicts {plain} m"
        );
        assert!(ff < no_ff / 4.0, "{airframe}: feed-forward {ff} m vs {no_ff} m without");
    }
}

/// A closed minimum-snap tour of a 2 m square with a 0.5 m climb, 3 s per side.
const MIN_SNAP: [&str; 3] = [
    "reference.trajectory={ kind = \"min_snap\", waypoints = [\
     { time_s = 4.0, position_m = [0.0, 0.0, 1.5] }, { time_s = 7.0, position_m = [2.0, 0.0, 1.5] }, \
     { time_s = 10.0, position_m = [2.0, 2.0, 2.0] }, { time_s = 13.0, position_m = [0.0, 2.0, 1.5] }, \
     { time_s = 16.0, position_m = [0.0, 0.0, 1.5] }] }",
    "duration=20.0",
    "metrics.window_s=[4.0, 20.0]",
];

#[test]
fn min_snap_is_tracked_and_feedforward_cuts_the_error() {
    for airframe in AIRFRAMES {
        let (sc, ff, no_ff) = with_and_without("min_snap", "figure_eight", airframe, &MIN_SNAP);
        // Largest reference jerk along the trajectory.
        let mut sched = sc.reference.schedule();
        let jerk = (0..=8000)
            .map(|i| {
                let r = sched.advance(i as f64 * 0.0025);
                r.jerk_m_s3.iter().map(|j| j * j).sum::<f64>().sqrt()
            })
            .fold(0.0, f64::max);
        // The error stays below the loop's static response to the largest lag drive,
        // tau_i |j|max / (kp_in kp_out), with a factor 2 for the overshoot of the loop.
        let bound = 2.0 * inner_lag_s(&sc) * jerk / loop_modulus(0.0);
        eprintln!("  max jerk {jerk:.3} m/s^3, bound {bound:.4} m");
        assert!(ff < bound, "{airframe}: RMSE {ff} m with feed-forward above {bound} m");
        assert!(ff < no_ff / 3.0, "{airframe}: feed-forward {ff} m vs {no_ff} m without");
    }
}

/// RotorPy 3.0.0's `SE3Control` on its Crazyflie, stock gains, true state, aerodynamics off:
/// 3-D position RMSE over laps 2 and 3, m (`benches/reference/rotorpy_se3.py`, run on
/// 2026-12-24: figure eight 0.0293, circle 0.0070; with RotorPy's rotor drag on: 0.0187 and
/// 0.0303).
const ROTORPY_SE3_RMSE_M: [(&str, f64); 2] = [("figure_eight", 0.0293), ("circle", 0.0070)];

/// 3-D position RMSE of `name` flown by `set` on `airframe`, m.
/// The rotor aerodynamics an airframe file gives (cf2x's rotor drag) are off, as in the
/// RotorPy figures (aerodynamics off).
fn rmse_of(name: &str, airframe: &str, set: &[&str]) -> f64 {
    let af = format!("airframe={}", airframe_path(airframe).display());
    let mut all: Vec<&str> = vec![
        &af,
        "plant.rigid.aero.rotor_drag_kg_rad=0.0",
        "plant.rigid.aero.induced_inflow_kg_rad=0.0",
    ];
    all.extend_from_slice(set);
    position_rmse(&scenario(name, &all))
}

/// `geometric` feeds the trajectory forward (velocity, acceleration, and the body rates from the
/// jerk): on the figure eight and the 2 m circle at 1 m/s it tracks within 2x of RotorPy's SE(3)
/// controller on the same trajectory (it does far better: the feedback gains are the
/// airframe's, the drive left is the attitude loop's lag behind the snap), and at least 20x
/// better than with the feed-forward off (the loop's own lag, 0.5-0.9 m). The Python example
/// `controllers/examples/se3.py` is the same law over protocol version 2 (quaternion and
/// setpoint derivatives): its RMSE equals the built-in's to rounding.
#[test]
fn geometric_and_the_python_se3_example_track_with_feed_forward() {
    let se3 = r#"controller.external.command=["python3", "controllers/examples/se3.py"]"#;
    for (name, reference) in ROTORPY_SE3_RMSE_M {
        for airframe in AIRFRAMES {
            let on = rmse_of(name, airframe, &["controller.kind=geometric"]);
            let off = rmse_of(
                name,
                airframe,
                &["controller.kind=geometric", "controller.geometric.feedforward=false"],
            );
            eprintln!("{name} on {airframe}: geometric {on:.4} m with feed-forward, {off:.4} m without");
            assert!(
                on < 2.0 * reference,
                "{name} {airframe}: {on} m vs RotorPy {reference} m"
            );
            assert!(
                on < off / 20.0,
                "{name} {airframe}: {on} m vs {off} m without feed-forward"
            );
            if airframe == AIRFRAMES[0] {
                let py = rmse_of(name, airframe, &["controller.kind=external", se3]);
                eprintln!("  se3.py: {py:.6} m");
                assert!((py - on).abs() < 1e-9, "{name}: se3.py {py} m vs geometric {on} m");
            }
        }
    }
}
