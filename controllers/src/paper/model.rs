//! Model terms of the paper's eqs. (2) and (3), used by the observer and the baseline.

use crate::frames;
use crate::types::AirframeInfo;

/// Rotor speeds (rad/s) that produce the wrench `u` = [U1 (N), U2, U3, U4 (N m)] on the paper's
/// '+' airframe, by inverting eq. (2): U2 = (F4 - F2) L, U3 = (F1 - F3) L,
/// U4 = (c/b)(-F1 + F2 - F3 + F4). Negative rotor thrusts are clipped to zero.
pub fn rotor_speeds_plus(u: [f64; 4], af: &AirframeInfo) -> [f64; 4] {
    let b = af.thrust_coeff_n_s2;
    let l = af.arm_length_m;
    let yaw_thrust = u[3] * b / af.drag_coeff_nm_s2; // F2 + F4 - F1 - F3, N
    let s24 = 0.5 * (u[0] + yaw_thrust);
    let s13 = 0.5 * (u[0] - yaw_thrust);
    let f = [
        0.5 * (s13 + u[2] / l),
        0.5 * (s24 - u[1] / l),
        0.5 * (s13 - u[2] / l),
        0.5 * (s24 + u[1] / l),
    ];
    f.map(|fi| (fi.max(0.0) / b).sqrt())
}

/// The residual rotor speed Omega_m = -Omega1 + Omega2 - Omega3 + Omega4 of eq. (2), rad/s.
pub fn residual_rotor_speed(u: [f64; 4], af: &AirframeInfo) -> f64 {
    let w = rotor_speeds_plus(u, af);
    -w[0] + w[1] - w[2] + w[3]
}

/// The coupling vector g-bar of (23) (the rows 5..8 of g(X_p) in (3), with the typo
/// `c1 theta psi_dot` read as `c1 theta_dot psi_dot`).
///
/// `angles` = (phi, theta) in rad, `rates` = (z_dot m/s, phi_dot, theta_dot, psi_dot rad/s),
/// `u1_n` the applied thrust, `omega_m` from [`residual_rotor_speed`]. Returns
/// [m/s^2, rad/s^2, rad/s^2, rad/s^2].
pub fn coupling(angles: [f64; 2], rates: [f64; 4], u1_n: f64, omega_m: f64, af: &AirframeInfo) -> [f64; 4] {
    let [i1, i2, i3] = af.inertia_kg_m2;
    let ir = af.rotor_inertia_kg_m2;
    let c1 = (i2 - i3) / i1;
    let c2 = (i3 - i1) / i2;
    let c3 = (i1 - i2) / i3;
    let c4 = ir / i1;
    let c5 = ir / i2;
    let bz = frames::cos_tilt_zyx(angles[0], angles[1]);
    let [_, dphi, dtheta, dpsi] = rates;
    [
        (bz - 1.0) * u1_n / af.mass_kg,
        c1 * dtheta * dpsi + c4 * dtheta * omega_m,
        c2 * dphi * dpsi - c5 * dphi * omega_m,
        c3 * dphi * dtheta,
    ]
}

/// The input gains b-bar of (23): diag(1, 1/I1, 1/I2, 1/I3).
pub fn input_gains(af: &AirframeInfo) -> [f64; 4] {
    let [i1, i2, i3] = af.inertia_kg_m2;
    [1.0, 1.0 / i1, 1.0 / i2, 1.0 / i3]
}

/// The paper's virtual inputs u = [tau_z, U2, U3, U4] from a wrench: tau_z = U1/m - g.
pub fn virtual_inputs(wrench: [f64; 4], af: &AirframeInfo) -> [f64; 4] {
    [
        wrench[0] / af.mass_kg - af.gravity_m_s2,
        wrench[1],
        wrench[2],
        wrench[3],
    ]
}

/// The wrench from the virtual inputs: U1 = m (tau_z + g).
pub fn wrench_from_virtual(u: [f64; 4], af: &AirframeInfo) -> [f64; 4] {
    [af.mass_kg * (u[0] + af.gravity_m_s2), u[1], u[2], u[3]]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotor_speed_inversion_reproduces_the_wrench() {
        let af = AirframeInfo::paper();
        let u = [8.0, 0.05, -0.03, 0.002];
        let w = rotor_speeds_plus(u, &af);
        let f = w.map(|wi| af.thrust_coeff_n_s2 * wi * wi);
        let tau = w.map(|wi| af.drag_coeff_nm_s2 * wi * wi);
        let l = af.arm_length_m;
        let back = [
            f.iter().sum::<f64>(),
            (f[3] - f[1]) * l,
            (f[0] - f[2]) * l,
            -tau[0] + tau[1] - tau[2] + tau[3],
        ];
        for k in 0..4 {
            assert!(
                (back[k] - u[k]).abs() < 1e-12 * (1.0 + u[k].abs()),
                "{k}: {back:?} vs {u:?}"
            );
        }
    }

    #[test]
    fn hover_rotor_speed_matches_weight() {
        // m g / 4 = b w^2  ->  w = sqrt(0.74 * 9.81 / 4 / 2.9842e-5) = 246.6 rad/s
        let af = AirframeInfo::paper();
        let w = rotor_speeds_plus([af.weight_n(), 0.0, 0.0, 0.0], &af);
        let expect = (af.weight_n() / 4.0 / af.thrust_coeff_n_s2).sqrt();
        assert!((expect - 246.6).abs() < 0.1);
        for wi in w {
            assert!((wi - expect).abs() < 1e-9);
        }
        assert!(residual_rotor_speed([af.weight_n(), 0.0, 0.0, 0.0], &af).abs() < 1e-9);
    }
}
