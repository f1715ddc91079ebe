//! Limits that an airframe puts on the default gains of the alternative controllers.

use crate::paper::rotor_dynamics::YawActuator;
use crate::types::{Actuation, AirframeInfo};

/// Phase margin the default yaw-rate gains keep, rad (45 deg).
pub const YAW_PHASE_MARGIN_RAD: f64 = std::f64::consts::FRAC_PI_4;

/// Delay of a sampled rate loop, in control steps: half a step of zero-order hold and one step
/// from the measurement to the command that acts on it.
const LOOP_DELAY_STEPS: f64 = 1.5;

/// The largest yaw-rate gain `k = K / J_z` (1/s; torque `J_z k` per rad/s of yaw-rate error)
/// that keeps the phase margin [`YAW_PHASE_MARGIN_RAD`] of the yaw-rate loop, sampled at
/// `control_dt_s`.
///
/// Yaw torque is made by changing rotor speeds. The drag torque follows the motor lag `tau`,
/// and accelerating a rotor reacts on the body with `-I_r dw/dt` along its spin, the same
/// sign as the change of its drag reaction: the actuator is `A(s) = (1 + T_r s) / (1 + tau s)`
/// with `T_r = I_r / (2 c w0)` ([`crate::paper::rotor_dynamics`]), a zero in the left half
/// plane. The loop `L(s) = k A(s) e^(-s d) / s` with the delay `d = 1.5 dt` crosses over at the
/// first `w` where its phase `-pi/2 + atan(w T_r) - atan(w tau) - w d` reaches
/// `-pi + margin`; the gain is `k = w / |A(j w)|`. Where T_r > tau the actuator multiplies
/// fast yaw commands by up to `T_r / tau`, which is what bounds the gain (the racer: T_r / tau
/// of about 125). Where the wrench acts as commanded ([`Actuation::Box`], the paper plant) or
/// the airframe has no rotors, `A = 1`. Not finite or not positive `control_dt_s`: infinity.
pub fn yaw_rate_gain_limit_1_s(af: &AirframeInfo, control_dt_s: f64) -> f64 {
    if !(control_dt_s.is_finite() && control_dt_s > 0.0) {
        return f64::INFINITY;
    }
    let (tau, tr) = match (af.actuation, YawActuator::at_hover(af)) {
        (Actuation::Rotors, Some(a)) => (a.motor_lag_s, a.reaction_s),
        _ => (0.0, 0.0),
    };
    let d = LOOP_DELAY_STEPS * control_dt_s;
    let excess =
        |w: f64| std::f64::consts::FRAC_PI_2 - YAW_PHASE_MARGIN_RAD + (w * tr).atan() - (w * tau).atan() - w * d;
    // The phase excess is positive at w -> 0 and falls below zero by w = 4 / d: find its first
    // zero on a logarithmic grid, then bisect.
    let (mut lo, mut hi) = (1e-6 / d, 1e-6 / d);
    let top = 4.0 / d;
    while hi < top && excess(hi) > 0.0 {
        lo = hi;
        hi = (hi * 1.05).min(top);
    }
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if excess(mid) > 0.0 { lo = mid } else { hi = mid }
    }
    let w = 0.5 * (lo + hi);
    let gain = ((1.0 + (w * tr).powi(2)) / (1.0 + (w * tau).powi(2))).sqrt();
    w / gain
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing;

    /// The phase of the yaw-rate loop at the limit gain's crossover is -pi + margin, with
    /// |L| = 1 there: the margin holds exactly at the returned gain.
    fn check_margin(af: &AirframeInfo, dt: f64) -> f64 {
        let k = yaw_rate_gain_limit_1_s(af, dt);
        let a = YawActuator::at_hover(af).unwrap();
        let (tau, tr, d) = (a.motor_lag_s, a.reaction_s, 1.5 * dt);
        let mag = |w: f64| k * ((1.0 + (w * tr).powi(2)) / (1.0 + (w * tau).powi(2))).sqrt() / w;
        // Crossover by bisection on |L| = 1 (|L| falls with w for these actuators).
        let (mut lo, mut hi) = (1e-3f64, 1e6f64);
        for _ in 0..200 {
            let mid = (lo * hi).sqrt();
            if mag(mid) > 1.0 { lo = mid } else { hi = mid }
        }
        let wc = lo;
        let phase = -std::f64::consts::FRAC_PI_2 + (wc * tr).atan() - (wc * tau).atan() - wc * d;
        assert!(
            (phase + std::f64::consts::PI - YAW_PHASE_MARGIN_RAD).abs() < 1e-6,
            "phase margin {} deg",
            (phase + std::f64::consts::PI).to_degrees()
        );
        k
    }

    /// racer.urdf: km = 1.94e-9 N m s^2, I_r = 1.5565e-5 kg m^2, 0.83 kg on four rotors with
    /// kf = 7.72e-7: w0 = 1621 rad/s, T_r = I_r / (2 km w0) = 2.47 s against tau = 0.02 s.
    /// Fast yaw commands are amplified about 120 times, so the gain stays near 2.1 1/s at
    /// 400 Hz; cf2x (T_r = 0.049 s) allows about 87 1/s.
    #[test]
    fn the_limit_keeps_45_degrees_of_phase_margin() {
        let mut racer = testing::x_quad();
        racer.actuation = Actuation::Rotors;
        racer.mass_kg = 0.83;
        for r in racer.rotors.iter_mut() {
            r.thrust_coeff_n_s2 = 7.7237e-7;
            r.torque_coeff_nm_s2 = 1.9423e-9;
            r.inertia_kg_m2 = 1.5565e-5;
            r.time_constant_s = 0.02;
        }
        let k = check_margin(&racer, 0.0025);
        assert!((1.8..2.5).contains(&k), "{k}");
        // cf2x.urdf: kf = 3.16e-10, km = 7.94e-12 per RPM^2, 27 g, I_r = 0.5 % of Izz.
        let per_rpm2 = (60.0 / std::f64::consts::TAU).powi(2);
        let mut cf = racer.clone();
        cf.mass_kg = 0.027;
        for r in cf.rotors.iter_mut() {
            r.thrust_coeff_n_s2 = 3.16e-10 * per_rpm2;
            r.torque_coeff_nm_s2 = 7.94e-12 * per_rpm2;
            r.inertia_kg_m2 = 0.005 * 2.17e-5;
        }
        let k = check_margin(&cf, 0.0025);
        assert!((70.0..100.0).contains(&k), "{k}");
        // A faster loop allows more.
        assert!(yaw_rate_gain_limit_1_s(&cf, 0.001) > k);
    }

    #[test]
    fn a_box_actuator_is_bounded_by_the_delay_alone() {
        // A = 1: phase -pi/2 - w d = -3 pi / 4 at w = pi / (4 d), and k = w.
        let dt = 0.0025;
        let k = yaw_rate_gain_limit_1_s(&AirframeInfo::paper(), dt);
        let expect = std::f64::consts::FRAC_PI_4 / (1.5 * dt);
        assert!((k - expect).abs() < 1e-6 * expect, "{k} vs {expect}");
        assert_eq!(yaw_rate_gain_limit_1_s(&AirframeInfo::paper(), 0.0), f64::INFINITY);
    }
}
