//! Typed configuration of every controller. Defaults are the paper's values (its Simulations
//! section and Appendix), with the gaps filled as `paper-notes.md` decides.
//!
//! Arrays of four are per channel, in the order altitude z, roll, pitch, yaw.

use serde::{Deserialize, Serialize};

use crate::error::ControllerError;

/// Configuration of the controller of a scenario (`[controller]` in a scenario file).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ControllerConfig {
    /// Registry name of the controller to fly: `proposed` or `baseline`.
    pub kind: String,
    /// Cascade position loop, eq. (38).
    pub position: PositionLoopConfig,
    /// Derivatives of the attitude reference.
    pub reference: ReferenceFilterConfig,
    /// Integral terminal sliding surface, eq. (27); shared by `proposed` and `baseline`.
    pub surface: SurfaceConfig,
    /// The proposed fault-tolerant controller, eq. (32).
    pub proposed: ProposedConfig,
    /// The baseline ITSMC.
    pub baseline: BaselineConfig,
}

impl Default for ControllerConfig {
    fn default() -> Self {
        Self {
            kind: "proposed".to_string(),
            position: PositionLoopConfig::default(),
            reference: ReferenceFilterConfig::default(),
            surface: SurfaceConfig::default(),
            proposed: ProposedConfig::default(),
            baseline: BaselineConfig::default(),
        }
    }
}

/// Cascade PID of eq. (38), for x and y:
/// `Delta = kp_out (x_d - x) - x_dot`, `x_ddot_c = kp_in Delta + ki_in int(Delta) + kd_in Delta_dot`.
///
/// The paper gives only k_p = 2.5 and k_d = 7 (paper-notes: the PD law
/// `x_ddot_c = 2.5 (x_d - x) - 7 x_dot`); the defaults kp_out = 2.5/7, kp_in = 7, ki = kd = 0
/// are exactly that law written in the cascade form.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PositionLoopConfig {
    /// Outer proportional gains (x, y), 1/s.
    pub kp_out: [f64; 2],
    /// Inner proportional gains (x, y), 1/s.
    pub kp_in: [f64; 2],
    /// Inner integral gains (x, y), 1/s^2.
    pub ki_in: [f64; 2],
    /// Inner derivative gains (x, y), dimensionless.
    pub kd_in: [f64; 2],
    /// Time constant of the dirty derivative of Delta, s.
    pub derivative_tau_s: f64,
    /// Limit on the commanded horizontal acceleration per axis, m/s^2.
    pub max_accel_m_s2: f64,
}

impl Default for PositionLoopConfig {
    fn default() -> Self {
        Self {
            kp_out: [2.5 / 7.0; 2],
            kp_in: [7.0; 2],
            ki_in: [0.0; 2],
            kd_in: [0.0; 2],
            derivative_tau_s: 0.05,
            max_accel_m_s2: 20.0,
        }
    }
}

/// How the derivatives of the attitude reference of eq. (39) are formed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ReferenceFilterConfig {
    /// Time constant of the first-order dirty derivative of phi_d and theta_d, s
    /// (paper-notes: 0.05 s; 0.01 s causes a limit cycle).
    pub tau_s: f64,
    /// Also feed the second derivative of phi_d, theta_d forward (a dirty derivative of the
    /// first). Off by default: the paper's (32) has x_ddot_d, but for steps it is zero.
    pub feedforward_accel: bool,
}

impl Default for ReferenceFilterConfig {
    fn default() -> Self {
        Self {
            tau_s: 0.05,
            feedforward_accel: false,
        }
    }
}

/// Sliding surface (27): `s = e_dot + k1 e + k2 int(|e|^(q/p) sgn e)`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SurfaceConfig {
    /// k1 per channel, 1/s.
    pub k1: [f64; 4],
    /// k2 per channel.
    pub k2: [f64; 4],
    /// Numerator q of the terminal exponent (odd, q < p).
    pub q: u32,
    /// Denominator p of the terminal exponent (odd).
    pub p: u32,
}

impl Default for SurfaceConfig {
    fn default() -> Self {
        Self {
            k1: [25.0; 4],
            k2: [0.1; 4],
            q: 3,
            p: 15,
        }
    }
}

/// The proposed controller, eq. (32), with its RBF network (30)-(33) and observer (8)-(14).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ProposedConfig {
    /// Linear reaching gain lambda per channel (paper-notes: 1).
    pub lambda: [f64; 4],
    /// Gain h1 of the |s|^alpha reaching term.
    pub h1: [f64; 4],
    /// Exponent alpha > 1.
    pub alpha: f64,
    /// Gain h2 of the |s|^beta reaching term.
    pub h2: [f64; 4],
    /// Exponent 0 < beta < 1.
    pub beta: f64,
    /// Subtract the estimated gyro fault from the measured rates (26).
    pub compensate_sensor_faults: bool,
    /// Subtract the estimated actuator fault in (32).
    pub compensate_actuator_faults: bool,
    /// Saturation of the sensor-fault estimates used by the control law, per rate output
    /// (z_dot in m/s, then p, q, r in rad/s). The paper bounds p, q by 5 and r by 0.25; the
    /// z_dot bound is ours.
    pub fs_limit: [f64; 4],
    /// Saturation of the actuator-fault estimates used by the control law (tau_z in m/s^2,
    /// U2..U4 in N m).
    pub ua_limit: [f64; 4],
    /// RBF network.
    pub rbf: RbfConfig,
    /// Fault observer.
    pub observer: ObserverConfig,
}

impl Default for ProposedConfig {
    fn default() -> Self {
        Self {
            lambda: [1.0; 4],
            h1: [1.0; 4],
            alpha: 1.2,
            h2: [10.0; 4],
            beta: 0.6,
            compensate_sensor_faults: true,
            compensate_actuator_faults: true,
            fs_limit: [5.0, 5.0, 5.0, 0.25],
            ua_limit: [6.5, 0.32, 0.32, 0.15],
            rbf: RbfConfig::default(),
            observer: ObserverConfig::default(),
        }
    }
}

/// Gaussian RBF network (31) with adaptation (33); paper-notes fills the missing values.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RbfConfig {
    /// Centres c_j; node j sits at r_j = (c_j, c_j) in the (e, e_dot) plane.
    pub centers: Vec<f64>,
    /// Width sigma_j^2 (same for every node).
    pub sigma_sq: f64,
    /// Adaptation gain gamma_i per channel.
    pub gamma: [f64; 4],
}

impl Default for RbfConfig {
    fn default() -> Self {
        Self {
            centers: vec![-1.0, -0.5, 0.0, 0.5, 1.0],
            sigma_sq: 7.5,
            gamma: [2.0; 4],
        }
    }
}

/// Adaptive sliding-mode fault observer (8), (9), (14) on the 12-state augmented system (6).
/// Defaults: the Appendix, eqs. (41), (42), and the Simulations section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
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

/// Baseline ITSMC (the paper's "compared method", ref. 33, as defined in paper-notes): the
/// surface (27), a single reaching law `lambda s + h2 |s|^beta sgn(s)`, a nominal equivalent
/// control on the measured signals; no RBF, no fault estimation, no compensation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BaselineConfig {
    /// Linear reaching gain lambda per channel.
    pub lambda: [f64; 4],
    /// Gain h2 of the |s|^beta reaching term.
    pub h2: [f64; 4],
    /// Exponent 0 < beta < 1.
    pub beta: f64,
}

impl Default for BaselineConfig {
    fn default() -> Self {
        Self {
            lambda: [1.0; 4],
            h2: [10.0; 4],
            beta: 0.6,
        }
    }
}

fn invalid(key: &str, reason: impl Into<String>) -> ControllerError {
    ControllerError::InvalidConfig {
        key: key.to_string(),
        reason: reason.into(),
    }
}

fn check_positive(key: &str, values: &[f64]) -> Result<(), ControllerError> {
    for (i, v) in values.iter().enumerate() {
        if !v.is_finite() || *v <= 0.0 {
            return Err(invalid(
                &format!("{key}[{i}]"),
                format!("must be a positive finite number, got {v}"),
            ));
        }
    }
    Ok(())
}

fn check_non_negative(key: &str, values: &[f64]) -> Result<(), ControllerError> {
    for (i, v) in values.iter().enumerate() {
        if !v.is_finite() || *v < 0.0 {
            return Err(invalid(
                &format!("{key}[{i}]"),
                format!("must be a non-negative finite number, got {v}"),
            ));
        }
    }
    Ok(())
}

fn check_finite(key: &str, values: &[f64]) -> Result<(), ControllerError> {
    for (i, v) in values.iter().enumerate() {
        if !v.is_finite() {
            return Err(invalid(&format!("{key}[{i}]"), format!("must be finite, got {v}")));
        }
    }
    Ok(())
}

impl ControllerConfig {
    /// Checks every gain against the conditions the paper states (positivity, odd q < p,
    /// alpha > 1, 0 < beta < 1). Keys in errors are relative to `controller.`.
    pub fn validate(&self) -> Result<(), ControllerError> {
        let p = &self.position;
        check_non_negative("position.kp_out", &p.kp_out)?;
        check_non_negative("position.kp_in", &p.kp_in)?;
        check_non_negative("position.ki_in", &p.ki_in)?;
        check_non_negative("position.kd_in", &p.kd_in)?;
        check_positive("position.derivative_tau_s", &[p.derivative_tau_s])?;
        check_positive("position.max_accel_m_s2", &[p.max_accel_m_s2])?;
        check_positive("reference.tau_s", &[self.reference.tau_s])?;
        let s = &self.surface;
        check_positive("surface.k1", &s.k1)?;
        check_positive("surface.k2", &s.k2)?;
        if s.q.is_multiple_of(2) || s.p.is_multiple_of(2) {
            return Err(invalid(
                "surface.q",
                format!("q = {} and p = {} must both be odd", s.q, s.p),
            ));
        }
        if s.q == 0 || s.q >= s.p {
            return Err(invalid(
                "surface.q",
                format!("need 0 < q < p, got q = {}, p = {}", s.q, s.p),
            ));
        }
        let c = &self.proposed;
        check_positive("proposed.lambda", &c.lambda)?;
        check_positive("proposed.h1", &c.h1)?;
        check_positive("proposed.h2", &c.h2)?;
        if !(c.alpha > 1.0 && c.alpha.is_finite()) {
            return Err(invalid("proposed.alpha", format!("must be > 1, got {}", c.alpha)));
        }
        if !(c.beta > 0.0 && c.beta < 1.0) {
            return Err(invalid("proposed.beta", format!("must be in (0, 1), got {}", c.beta)));
        }
        check_non_negative("proposed.fs_limit", &c.fs_limit)?;
        check_non_negative("proposed.ua_limit", &c.ua_limit)?;
        if c.rbf.centers.is_empty() {
            return Err(invalid("proposed.rbf.centers", "needs at least one centre"));
        }
        check_finite("proposed.rbf.centers", &c.rbf.centers)?;
        check_positive("proposed.rbf.sigma_sq", &[c.rbf.sigma_sq])?;
        check_non_negative("proposed.rbf.gamma", &c.rbf.gamma)?;
        let o = &c.observer;
        for (name, rows) in [("proposed.observer.l0", &o.l0[..])] {
            for (r, row) in rows.iter().enumerate() {
                check_finite(&format!("{name}[{r}]"), row)?;
            }
        }
        for (name, rows) in [("proposed.observer.k1", &o.k1), ("proposed.observer.k2", &o.k2)] {
            for (r, row) in rows.iter().enumerate() {
                check_finite(&format!("{name}[{r}]"), row)?;
            }
        }
        check_non_negative("proposed.observer.gamma", &o.gamma)?;
        check_non_negative("proposed.observer.kappa", &[o.kappa])?;
        check_positive("proposed.observer.delta", &[o.delta])?;
        check_positive("proposed.observer.tp_scale", &[o.tp_scale])?;
        let b = &self.baseline;
        check_positive("baseline.lambda", &b.lambda)?;
        check_positive("baseline.h2", &b.h2)?;
        if !(b.beta > 0.0 && b.beta < 1.0) {
            return Err(invalid("baseline.beta", format!("must be in (0, 1), got {}", b.beta)));
        }
        Ok(())
    }
}
