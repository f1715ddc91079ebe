//! `relaxed_hover` on the shipped `rotor_failure` scenario: rotor 1 fails completely at 3 s in
//! a hover at 2 m, the run extended to 13 s, the controller left to detect the failure (no
//! `failed_rotor`). It must not crash, hold the position within 0.5 m for the 10 s after the
//! failure, and spin at the yaw rate its equilibrium predicts.

use quadsim::controllers::geometric::GeometricConfig;
use quadsim::controllers::relaxed_hover::{RelaxedHover, RelaxedHoverConfig, equilibrium};
use quadsim::runner::{RunReport, Status, build_plant};

use crate::common::{airframe_path, scenario, simulate};

/// The failure's onset and the end of the run, s.
const FAILURE_S: f64 = 3.0;
const END_S: f64 = 13.0;
/// The mean yaw rate is taken over the last seconds of the run, s.
const SETTLED_S: f64 = 3.0;

/// Column `col` over `t0 <= t <= t1`.
fn window(r: &RunReport, col: &str, t0: f64, t1: f64) -> Vec<f64> {
    let t = r.recording.column("t").expect("t");
    let c = r.recording.column(col).unwrap_or_else(|| panic!("no column {col}"));
    t.iter()
        .zip(c)
        .filter(|(t, _)| **t >= t0 && **t <= t1)
        .map(|(_, v)| v)
        .collect()
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

/// What one run of `rotor_failure` with `relaxed_hover` on `airframe` showed, and what the
/// controller's design predicted for it.
struct Flight {
    report: RunReport,
    /// The largest distance from the setpoint from the failure to the end, m.
    max_error_m: f64,
    /// When the controller switched, s, and to which rotor (1-based).
    detected_s: f64,
    detected_rotor: f64,
    /// The mean body yaw rate over the last [`SETTLED_S`], rad/s.
    r_measured: f64,
    /// The design equilibrium's body yaw rate and spin rate, rad/s (the controller's telemetry).
    r_bar: f64,
    spin_bar: f64,
    /// The equilibrium at the design tilt on a plant that holds the torque over its physics
    /// tick (`equilibrium::solve_held`), rad/s.
    r_held: f64,
    control_dt_s: f64,
    physics_dt_s: f64,
}

fn fly(airframe: &str, extra: &[&str]) -> Flight {
    let af = format!("airframe={}", airframe_path(airframe).display());
    let mut set = vec!["duration=13.0", "controller.kind=relaxed_hover", af.as_str()];
    set.extend_from_slice(extra);
    let sc = scenario("rotor_failure", &set);
    let report = simulate(&sc, None);
    let built = build_plant(&sc).expect("plant");
    let dt = 1.0 / sc.rates.control_hz;
    let cfg = RelaxedHoverConfig {
        best_effort: Some(extra.iter().any(|s| s.contains("best_effort=true"))),
        ..Default::default()
    };
    let c = RelaxedHover::new(&cfg, &GeometricConfig::default(), &built.info, dt).expect("builds");
    let plan = c.plan(0).expect("a plan for the loss of rotor 1");
    // (A best-effort design is no equilibrium, and has no held one: NaN.)
    let design = *plan.schedule.design();
    let r_held = equilibrium::solve_held(
        plan.schedule.model(),
        design.tilt_rad(),
        design.yaw_rate_rad_s().signum(),
        Some(&design),
        1.0 / built.physics_hz,
    )
    .map_or(f64::NAN, |e| e.yaw_rate_rad_s());
    let t = report.recording.column("t").expect("t");
    let mode = report.recording.column("rh_mode").expect("rh_mode");
    let switch = mode.iter().position(|m| *m > 0.0).expect("the controller switched");
    let (x, y, z) = (
        window(&report, "x", FAILURE_S, END_S),
        window(&report, "y", FAILURE_S, END_S),
        window(&report, "z", FAILURE_S, END_S),
    );
    let max_error_m = (0..x.len())
        .map(|i| (x[i] * x[i] + y[i] * y[i] + (z[i] - 2.0).powi(2)).sqrt())
        .fold(0.0, f64::max);
    let last = |col: &str| *report.recording.column(col).expect(col).last().expect("rows");
    let (r_bar, spin_bar) = (last("rh_r_bar"), last("rh_spin_bar"));
    Flight {
        max_error_m,
        detected_s: t[switch],
        detected_rotor: report.recording.column("rh_failed_rotor").expect("rotor")[switch],
        r_measured: mean(&window(&report, "r", END_S - SETTLED_S, END_S)),
        r_bar,
        spin_bar,
        r_held,
        control_dt_s: dt,
        physics_dt_s: 1.0 / built.physics_hz,
        report,
    }
}

/// The common assertions: completed, detected rotor 1 within two control steps of the onset
/// (the first reading after it shows the whole loss), within 0.5 m of the setpoint, and the
/// yaw rate settled where the design predicts.
///
/// The yaw-rate tolerance: the plant holds each physics tick's torque fixed in the world while
/// the body turns by `Omega_bar dt_phys` (0.031 rad on x_quad at 800 Hz, 0.082 rad on cf2x).
/// To first order the held torque lags by half a tick, a spurious `-(dt_phys / 2) omega x tau`
/// that moves the equilibrium at the design tilt from `r_bar` to `r_held` (solved by the
/// controller's own solver: +1.9 % on x_quad, +0.14 % on cf2x). The attitude loop holds the
/// axis with a finite stiffness, so the tilt gives a little under that torque as well: the
/// measured deviation must have the sign of `r_held - r_bar` and at most twice its size.
/// [`the_yaw_rate_converges_to_the_design_as_the_tick_shrinks`] shows that it vanishes with
/// the tick.
fn assert_flies(name: &str, f: &Flight) {
    eprintln!(
        "{name}: {:?}, detected rotor {} at {:.4} s, max error {:.3} m, r = {:.3} rad/s over the last {SETTLED_S} s, \
         design r_bar = {:.3} ({:+.2} %), held-tick prediction {:.3} ({:+.2} %)",
        f.report.status,
        f.detected_rotor,
        f.detected_s,
        f.max_error_m,
        f.r_measured,
        f.r_bar,
        100.0 * (f.r_measured / f.r_bar - 1.0),
        f.r_held,
        100.0 * (f.r_held / f.r_bar - 1.0),
    );
    assert_eq!(f.report.status, Status::Completed, "{name}: {:?}", f.report.reason);
    assert_eq!(f.detected_rotor, 1.0, "{name}");
    assert!(
        f.detected_s > FAILURE_S && f.detected_s <= FAILURE_S + 2.0 * f.control_dt_s + 1e-9,
        "{name}: detected at {} s",
        f.detected_s
    );
    assert!(f.max_error_m < 0.5, "{name}: {} m from the setpoint", f.max_error_m);
    let (deviation, held) = (f.r_measured - f.r_bar, f.r_held - f.r_bar);
    assert!(
        deviation * held > 0.0 && deviation.abs() <= 2.0 * held.abs(),
        "{name}: r - r_bar = {deviation} rad/s, the held-torque prediction {held} rad/s (rotation per tick {} rad)",
        f.spin_bar * f.physics_dt_s
    );
}

#[test]
fn x_quad_flies_on_after_losing_a_rotor() {
    assert_flies("x_quad", &fly("urdf/x_quad.urdf", &[]));
}

#[test]
fn cf2x_flies_on_after_losing_a_rotor() {
    // The design's model has no aerodynamics: against it, the plant without cf2x's rotor drag.
    let bare = [
        "plant.rigid.aero.rotor_drag_kg_rad=0.0",
        "plant.rigid.aero.induced_inflow_kg_rad=0.0",
    ];
    assert_flies("cf2x without rotor drag", &fly("urdf/cf2x.urdf", &bare));
    // With it (gym-pybullet-drones' coefficients), the H-force at the hubs, `-k_d w (Omega x r)`,
    // damps the spin: the vehicle still holds within 0.5 m, spinning slower than the design.
    let f = fly("urdf/cf2x.urdf", &[]);
    eprintln!(
        "cf2x with rotor drag: r = {:.3} rad/s, design {:.3}",
        f.r_measured, f.r_bar
    );
    assert_eq!(f.report.status, Status::Completed, "{:?}", f.report.reason);
    assert!(f.max_error_m < 0.5, "{} m", f.max_error_m);
    assert!(f.r_measured.abs() < f.r_bar.abs(), "{} vs {}", f.r_measured, f.r_bar);
}

/// At eight times the physics rate the plant's tick effect is eight times smaller: the measured
/// yaw rate moves towards the design value accordingly (its deviation shrinks at least four
/// times) and lies within 0.5 % of it: the design equilibrium is what the continuous plant
/// settles at.
#[test]
fn the_yaw_rate_converges_to_the_design_as_the_tick_shrinks() {
    let coarse = fly("urdf/x_quad.urdf", &[]);
    let fine = fly("urdf/x_quad.urdf", &["rates.physics_hz=6400.0"]);
    assert_flies("x_quad at 6400 Hz", &fine);
    let (d_coarse, d_fine) = (coarse.r_measured - coarse.r_bar, fine.r_measured - fine.r_bar);
    eprintln!(
        "x_quad: r - r_bar = {d_coarse:.4} rad/s at 800 Hz, {d_fine:.4} rad/s at 6400 Hz ({:+.3} %)",
        100.0 * d_fine / fine.r_bar
    );
    assert!(d_fine.abs() <= d_coarse.abs() / 4.0, "{d_coarse} -> {d_fine}");
    assert!(d_fine.abs() < 0.005 * fine.r_bar, "{d_fine}");
}

/// The least-squares slope of `v` against `t`.
fn slope(t: &[f64], v: &[f64]) -> f64 {
    let (mt, mv) = (mean(t), mean(v));
    let num: f64 = t.iter().zip(v).map(|(t, v)| (t - mt) * (v - mv)).sum();
    let den: f64 = t.iter().map(|t| (t - mt) * (t - mt)).sum();
    num / den
}

/// The paper's airframe has no relaxed hover: with the reaction torques balanced, the rotor
/// opposite the failed one must carry half the weight, 7.2594 / 2 = 3.6297 N (more when
/// tilted), and it makes at most 3.625 N. The controller refuses to build and says so.
#[test]
fn the_paper_airframe_is_refused_with_the_shortfall() {
    let af = format!("airframe={}", airframe_path("urdf/paper_quad.urdf").display());
    let sc = scenario("rotor_failure", &["controller.kind=relaxed_hover", &af]);
    let built = build_plant(&sc).expect("plant");
    let err = RelaxedHover::new(
        &RelaxedHoverConfig::default(),
        &GeometricConfig::default(),
        &built.info,
        1.0 / sc.rates.control_hz,
    )
    .expect_err("no relaxed hover")
    .to_string();
    eprintln!("paper_quad: {err}");
    assert!(
        err.contains("rotor 3 must make 3.63") && err.contains("its maximum is 3.62500 N"),
        "{err}"
    );
}

/// With `best_effort` the paper's airframe flies the creeping spin instead: the opposite rotor
/// at 98 % of its maximum, its reaction torque short of the other two's, so the yaw rate keeps
/// creeping up (it cannot settle). It does not crash, and the creep is the one the controller
/// predicts from its reference (telemetry `rh_creep`) within a factor of two: the plant's tick
/// adds to it as it does to the balanced spin (+30 % at this spin: `-(dt/2) (omega x tau)_z / I_z`
/// with `p = 3.8 rad/s` and the opposite rotor's 0.355 N m). The 0.5 m bound is not met: during
/// the spin-up the two rotors beside the failed one lift at most 2 x 3.625 N = 7.25 N of the
/// 7.2594 N weight while the opposite one must stay near zero, so it sinks.
#[test]
fn the_paper_airframe_creeps_with_best_effort() {
    let f = fly("urdf/paper_quad.urdf", &["controller.relaxed_hover.best_effort=true"]);
    let (t0, t1) = (END_S - SETTLED_S, END_S);
    let measured = slope(&window(&f.report, "t", t0, t1), &window(&f.report, "r", t0, t1));
    let predicted = mean(&window(&f.report, "rh_creep", t0, t1));
    eprintln!(
        "paper_quad, best effort: {:?}, max error {:.3} m, r = {:.2} rad/s over the last {SETTLED_S} s (design spin \
         {:.2}), creeping at {measured:.3} rad/s^2, predicted {predicted:.3} rad/s^2",
        f.report.status, f.max_error_m, f.r_measured, f.r_bar
    );
    assert_eq!(f.report.status, Status::Completed, "{:?}", f.report.reason);
    assert!(
        predicted > 0.0 && measured > 0.5 * predicted && measured < 2.0 * predicted,
        "{measured} vs {predicted}"
    );
}
