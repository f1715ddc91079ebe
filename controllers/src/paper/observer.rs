//! The adaptive sliding-mode fault observer of eqs. (6)-(9) and (14).
//!
//! Augmented state (12): `X = [z, phi, theta, psi, z_dot, phi_dot, theta_dot, psi_dot,
//! f_bar_zdot, f_bar_p, f_bar_q, f_bar_r]`, where `f_bar = f_s / tp_scale` (paper-notes: the
//! factor 150 of T_p scales the observer's fault state). Output (8): `Y = C X` with
//! `C = [I_8, T_p]`, `T_p = tp_scale [0_4x4; I_4]`, so the sensor faults sit on the four rate
//! outputs. Observer (8), switching term (9), adaptive law (14), all forward Euler at the
//! control step.

use crate::frames::wrap_pi;
use nalgebra::{SMatrix, SVector};
use serde::{Deserialize, Serialize};

use crate::paper::model;
use crate::types::AirframeInfo;

/// Adaptive sliding-mode fault observer (8), (9), (14) on the 12-state augmented system (6).
/// Defaults: the Appendix, eqs. (41), (42), and the Simulations section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(default, deny_unknown_fields)]
pub struct ObserverConfig {
    /// Observer gain L0 (12 x 8, rows), eq. (42).
    pub l0: [[f64; 8]; 12],
    /// K1 (4 x 8, rows) of the adaptive law (14), eq. (41).
    pub k1: [[f64; 8]; 4],
    /// K2 (4 x 8, rows) of the switching term (9); the paper prints K2 = K1.
    pub k2: [[f64; 8]; 4],
    /// Diagonal of the adaptation gain Gamma of (14).
    pub gamma: [f64; 4],
    /// Switching gain kappa of (9).
    pub kappa: f64,
    /// Boundary-layer constant delta of (9).
    pub delta: f64,
    /// Scale of the sensor-fault states: T_p = tp_scale [0; I4], so the observer state holds
    /// f_s / tp_scale.
    pub tp_scale: f64,
}

/// The paper's L0, eq. (42), in units of 1 (already multiplied by 1e4).
const PAPER_L0: [[f64; 8]; 12] = {
    let base: [[f64; 8]; 12] = [
        [0.0223, 0.0, 0.0, 0.0, 0.0001, 0.0, 0.0, 0.0],
        [0.0, 0.0224, 0.0, 0.0, 0.0, 0.0001, 0.0, 0.0],
        [0.0, 0.0, 0.0224, 0.0, 0.0, 0.0, 0.0001, 0.0],
        [0.0, 0.0, 0.0, 0.0224, 0.0, 0.0, 0.0, 0.0001],
        [4.2140, 0.0, 0.0, 0.0, 0.0181, 0.0, 0.0, 0.0],
        [0.0, 4.1982, 0.0, 0.0, 0.0, 0.0173, 0.0, 0.0],
        [0.0, 0.0, 4.1982, 0.0, 0.0, 0.0, 0.0173, 0.0],
        [0.0, 0.0, 0.0, 4.1994, 0.0, 0.0, 0.0, 0.0174],
        [-0.0225, 0.0, 0.0, 0.0, 0.0001, 0.0, 0.0, 0.0],
        [0.0, -0.022, 0.0, 0.0, 0.0, 0.0001, 0.0, 0.0],
        [0.0, 0.0, -0.0225, 0.0, 0.0, 0.0, 0.0001, 0.0],
        [0.0, 0.0, 0.0, -0.0225, 0.0, 0.0, 0.0, 0.0001],
    ];
    scale(base, 1e4)
};

/// The paper's K1 = K2, eq. (41), already multiplied by 1e6.
const PAPER_K1: [[f64; 8]; 4] = {
    let base: [[f64; 8]; 4] = [
        [-0.0148, 0.0, 0.0, 0.0, 0.0009, 0.0, 0.0, 0.0],
        [0.0, -3.779, 0.0, 0.0, 0.0, 0.2195, 0.0, 0.0],
        [0.0, 0.0, -3.779, 0.0, 0.0, 0.0, 0.2195, 0.0],
        [0.0, 0.0, 0.0, -1.8005, 0.0, 0.0, 0.0, 0.1045],
    ];
    scale(base, 1e6)
};

const fn scale<const R: usize>(mut m: [[f64; 8]; R], k: f64) -> [[f64; 8]; R] {
    let mut i = 0;
    while i < R {
        let mut j = 0;
        while j < 8 {
            m[i][j] *= k;
            j += 1;
        }
        i += 1;
    }
    m
}

impl Default for ObserverConfig {
    fn default() -> Self {
        Self {
            l0: PAPER_L0,
            k1: PAPER_K1,
            k2: PAPER_K1,
            gamma: [1.0, 0.0017, 0.0017, 0.0017],
            kappa: 1e-7,
            delta: 1e-3,
            tp_scale: 150.0,
        }
    }
}

type Vec12 = SVector<f64, 12>;
type Vec8 = SVector<f64, 8>;
type Vec4 = SVector<f64, 4>;

/// Estimates of the augmented state and of the additive actuator fault.
#[derive(Debug, Clone)]
pub struct FaultObserver {
    l0: SMatrix<f64, 12, 8>,
    k1: SMatrix<f64, 4, 8>,
    k2: SMatrix<f64, 4, 8>,
    gamma: Vec4,
    kappa: f64,
    delta: f64,
    tp_scale: f64,
    x_hat: Vec12,
    ua_hat: Vec4,
}

fn matrix<const R: usize>(rows: &[[f64; 8]; R]) -> SMatrix<f64, R, 8> {
    SMatrix::from_fn(|r, c| rows[r][c])
}

impl FaultObserver {
    /// An observer with all estimates at zero (paper-notes: all observer states start at zero).
    pub fn new(cfg: &ObserverConfig) -> Self {
        Self {
            l0: matrix(&cfg.l0),
            k1: matrix(&cfg.k1),
            k2: matrix(&cfg.k2),
            gamma: Vec4::from(cfg.gamma),
            kappa: cfg.kappa,
            delta: cfg.delta,
            tp_scale: cfg.tp_scale,
            x_hat: Vec12::zeros(),
            ua_hat: Vec4::zeros(),
        }
    }

    /// Output estimate `Y_hat = C X_hat`.
    fn output_estimate(&self) -> Vec8 {
        let mut y = self.x_hat.fixed_rows::<8>(0).into_owned();
        for j in 0..4 {
            y[4 + j] += self.tp_scale * self.x_hat[8 + j];
        }
        y
    }

    /// One forward-Euler step of (8) and (14).
    ///
    /// * `y`: measured outputs `[z, phi, theta, psi, z_dot, p, q, r]` (m, rad, m/s, rad/s);
    /// * `u`: the applied (saturated) virtual inputs `[tau_z (m/s^2), U2, U3, U4 (N m)]`;
    /// * `thrust_n`: the applied U1, and `omega_m` the residual rotor speed (rad/s), for g(X_hat).
    pub fn update(&mut self, y: &[f64; 8], u: [f64; 4], thrust_n: f64, omega_m: f64, af: &AirframeInfo, dt_s: f64) {
        let mut e_y = self.output_estimate() - Vec8::from(*y);
        // The yaw output the short way round: the measured yaw wraps at +-pi.
        e_y[3] = wrap_pi(e_y[3]);
        let k2e = self.k2 * e_y;
        let v = k2e * (-self.kappa / (k2e.norm() + self.delta));
        let b = model::input_gains(af);
        let x = &self.x_hat;
        let g = model::coupling([x[1], x[2]], [x[4], x[5], x[6], x[7]], thrust_n, omega_m, af);
        let mut x_dot = -(self.l0 * e_y);
        for j in 0..4 {
            // A X: the kinematic rows.
            x_dot[j] += x[4 + j];
            // B (u + u_a_hat) + g(X_hat).
            x_dot[4 + j] += b[j] * (u[j] + self.ua_hat[j]) + g[j];
        }
        // D v: the switching term enters the three angular-acceleration rows.
        for j in 1..4 {
            x_dot[4 + j] += v[j];
        }
        let ua_dot = -(self.gamma.component_mul(&(self.k1 * e_y)));
        self.x_hat += x_dot * dt_s;
        self.x_hat[3] = wrap_pi(self.x_hat[3]);
        self.ua_hat += ua_dot * dt_s;
    }

    /// Estimated sensor faults on the rate outputs `[z_dot (m/s), p, q, r (rad/s)]`
    /// (unsaturated): `tp_scale * f_bar_hat`.
    pub fn sensor_fault(&self) -> [f64; 4] {
        std::array::from_fn(|j| self.tp_scale * self.x_hat[8 + j])
    }

    /// Estimated additive actuator faults `[tau_z (m/s^2), U2, U3, U4 (N m)]` (unsaturated).
    pub fn actuator_fault(&self) -> [f64; 4] {
        self.ua_hat.into()
    }

    /// Estimated plant state `[z, phi, theta, psi, z_dot, phi_dot, theta_dot, psi_dot]`.
    pub fn state(&self) -> [f64; 8] {
        std::array::from_fn(|j| self.x_hat[j])
    }

    /// Starts the state estimate at the measured outputs `y` (the fault estimates at zero), so
    /// that a flight that does not begin at rest at the origin starts without an output error.
    /// The paper's runs start at zero, where this equals the all-zero start of paper-notes.
    pub fn start_at(&mut self, y: &[f64; 8]) {
        self.x_hat = Vec12::zeros();
        self.x_hat.fixed_rows_mut::<8>(0).copy_from_slice(y);
        self.ua_hat = Vec4::zeros();
    }

    /// Zeroes every estimate.
    pub fn reset(&mut self) {
        self.x_hat = Vec12::zeros();
        self.ua_hat = Vec4::zeros();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Closed-form plant of one channel under a constant input: the observer, fed exact
    /// measurements of a hovering vehicle with a constant actuator fault, converges to it.
    fn run_hover(ua: [f64; 4], fs: [f64; 4], seconds: f64) -> FaultObserver {
        let af = AirframeInfo::paper();
        let mut obs = FaultObserver::new(&ObserverConfig::default());
        let dt = 0.0025;
        // The vehicle is held still by the (unmodelled) rest of the loop: applied u = -u_a so
        // that u + u_a = 0 and the true state stays at zero.
        let u = ua.map(|a| -a);
        let thrust = af.mass_kg * (af.gravity_m_s2 + u[0]);
        for _ in 0..(seconds / dt) as usize {
            let y = [0.0, 0.0, 0.0, 0.0, fs[0], fs[1], fs[2], fs[3]];
            obs.update(&y, u, thrust, 0.0, &af, dt);
        }
        obs
    }

    /// A vehicle at rest 2 m up, rolled 0.5 rad and yawed past pi (-3 rad), with no fault:
    /// started at the first measurement the observer sees no output error and estimates no
    /// fault; started at zero (the paper's start) it reads the offset as faults.
    #[test]
    fn starting_at_the_measurement_reads_no_fault_from_an_offset_state() {
        let af = AirframeInfo::paper();
        let dt = 0.0025;
        // Level-equivalent hover: the roll offset is held by the model's own terms being zero
        // at zero rates; the thrust keeps the model's vertical channel at rest.
        let y = [2.0, 0.5, 0.0, -3.0, 0.0, 0.0, 0.0, 0.0];
        let thrust = af.weight_n() / crate::frames::cos_tilt_zyx(0.5, 0.0);
        let u = [thrust / af.mass_kg - af.gravity_m_s2, 0.0, 0.0, 0.0];
        let run = |start: bool| {
            let mut obs = FaultObserver::new(&ObserverConfig::default());
            if start {
                obs.start_at(&y);
            }
            for _ in 0..40 {
                obs.update(&y, u, thrust, 0.0, &af, dt);
            }
            let ua = obs.actuator_fault();
            let fs = obs.sensor_fault();
            ua.iter().chain(&fs).fold(0.0f64, |m, v| m.max(v.abs()))
        };
        assert!(run(true) < 1e-9, "{}", run(true));
        assert!(run(false) > 1e-2, "{}", run(false));
        // Across the +-pi seam the yaw output error is the short way round: a measurement of
        // +3.1 rad after an estimate of -3.1 rad is 2 pi - 6.2 = 0.083 rad away (the same
        // update as from 0 to -0.083 rad), not 6.2.
        let step = |from: f64, to: f64| {
            let mut obs = FaultObserver::new(&ObserverConfig::default());
            obs.start_at(&[0.0, 0.0, 0.0, from, 0.0, 0.0, 0.0, 0.0]);
            obs.update(
                &[0.0, 0.0, 0.0, to, 0.0, 0.0, 0.0, 0.0],
                [0.0; 4],
                af.weight_n(),
                0.0,
                &af,
                dt,
            );
            obs
        };
        let seam = step(-3.1, 3.1);
        let plain = step(0.0, 6.2 - std::f64::consts::TAU);
        let (a, b) = (seam.actuator_fault()[3], plain.actuator_fault()[3]);
        assert!((a - b).abs() <= 1e-9 * b.abs(), "{a} vs {b}");
        assert!(seam.state()[3].abs() <= std::f64::consts::PI);
    }

    /// Eq. (14) itself: after one step from an output error e_y (estimate minus measurement),
    /// u_a_hat = -Gamma K1 e_y dt, with the configured Gamma and K1 recomputed by hand here. A
    /// gain that is halved, or a K1 row that is dropped, fails this at once (the convergence
    /// tests below only see where the estimate ends).
    #[test]
    fn one_step_of_the_adaptive_law_is_minus_gamma_k1_e_dt() {
        let cfg = ObserverConfig::default();
        let af = AirframeInfo::paper();
        let dt = 0.0025;
        let y = [0.01, -0.02, 0.03, 0.015, -0.05, 0.2, -0.1, 0.05];
        let mut obs = FaultObserver::new(&cfg);
        obs.start_at(&[0.0; 8]);
        obs.update(&y, [0.0; 4], af.weight_n(), 0.0, &af, dt);
        for (j, got) in obs.actuator_fault().into_iter().enumerate() {
            // e_y = 0 - y.
            let k1e: f64 = (0..8).map(|c| cfg.k1[j][c] * -y[c]).sum();
            let expect = -cfg.gamma[j] * k1e * dt;
            assert!(expect != 0.0, "channel {j}: the test error does not reach K1");
            assert!(
                (got - expect).abs() <= 1e-12 * expect.abs(),
                "channel {j}: u_a_hat {got} after one step, eq. (14) gives {expect}"
            );
        }
    }

    #[test]
    fn converges_to_a_constant_actuator_fault() {
        let ua = [2.5, 0.05, 0.2, 0.01];
        let obs = run_hover(ua, [0.0; 4], 30.0);
        let est = obs.actuator_fault();
        for j in 0..4 {
            assert!(
                (est[j] - ua[j]).abs() < 0.01 * ua[j].abs(),
                "channel {j}: {est:?} vs {ua:?}"
            );
        }
    }

    #[test]
    fn converges_to_a_constant_gyro_fault() {
        let fs = [0.0, 0.3, -0.2, 0.1];
        let obs = run_hover([0.0; 4], fs, 30.0);
        let est = obs.sensor_fault();
        for j in 1..4 {
            assert!(
                (est[j] - fs[j]).abs() < 0.01 * fs[j].abs(),
                "channel {j}: {est:?} vs {fs:?}"
            );
        }
        // The fault must not be mistaken for an actuator fault.
        for (j, a) in obs.actuator_fault().iter().enumerate() {
            assert!(a.abs() < 1e-3, "actuator estimate {j} = {a}");
        }
    }
}
