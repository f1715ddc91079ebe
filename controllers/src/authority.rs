//! Limits that an airframe puts on the default gains of the alternative controllers.

use crate::types::AirframeInfo;

/// The largest yaw-rate gain `k = K / J_z` (1/s; torque `J_z k` per rad/s of yaw-rate error)
/// that the yaw channel tolerates when yaw torque comes from rotor drag and the rotors have
/// inertia; `f64::INFINITY` when no rotor has inertia.
///
/// Yaw torque is made by speeding some rotors up and others down by `delta`: the drag torque
/// changes by `sum 2 km w_h delta`, but accelerating the rotors reacts on the body with
/// `-sum I_r d(delta)/dt`. The yaw torque per unit speed difference is thus
/// `(D - R s)` with `D = sum 2 km_i w_h,i`, `R = sum I_r,i`: a right-half-plane zero at
/// `z0 = D / R`. Above `z0` (and below the motor bandwidth) a rate loop `tau = -J_z k omega`
/// has the loop gain `-k / z0`, so it is unstable for `k > z0`. Returned: `z0`, with `w_h,i` the
/// hover speed `sqrt(m g / (n kf_i))`. Callers keep their gain at half of it or less.
pub fn yaw_rate_gain_limit_1_s(af: &AirframeInfo) -> f64 {
    let n = af.rotor_count() as f64;
    let (mut d, mut r) = (0.0, 0.0);
    for rotor in &af.rotors {
        let w_h = (af.weight_n() / (n * rotor.thrust_coeff_n_s2)).sqrt();
        d += 2.0 * rotor.torque_coeff_nm_s2 * w_h;
        r += rotor.inertia_kg_m2;
    }
    if r > 0.0 && d.is_finite() { d / r } else { f64::INFINITY }
}

/// Fraction of [`yaw_rate_gain_limit_1_s`] the default yaw-rate gains stay within (gain
/// margin 2).
pub const YAW_RATE_GAIN_MARGIN: f64 = 0.5;

#[cfg(test)]
mod tests {
    use super::*;

    /// racer.urdf (shared anchors): km = 1.94e-9 N m s^2, I_r = 1.5565e-5 kg m^2, 0.83 kg on
    /// four rotors with kf = 7.72e-7: w_h = 1621 rad/s and z0 = 2 km w_h / I_r = 0.40 1/s.
    #[test]
    fn racer_yaw_limit() {
        let mut af = crate::testing::x_quad();
        af.mass_kg = 0.83;
        for r in af.rotors.iter_mut() {
            r.thrust_coeff_n_s2 = 7.7237e-7;
            r.torque_coeff_nm_s2 = 1.9423e-9;
            r.inertia_kg_m2 = 1.5565e-5;
        }
        let w_h = (0.83f64 * 9.81 / 4.0 / 7.7237e-7).sqrt();
        let z0 = yaw_rate_gain_limit_1_s(&af);
        assert!((z0 - 2.0 * 1.9423e-9 * w_h / 1.5565e-5).abs() < 1e-12, "{z0}");
        assert!((z0 - 0.40).abs() < 0.01, "{z0}");
        for r in af.rotors.iter_mut() {
            r.inertia_kg_m2 = 0.0;
        }
        assert_eq!(yaw_rate_gain_limit_1_s(&af), f64::INFINITY);
    }
}
