//! Typed configuration of every controller. Defaults are the paper's values (its Simulations
//! section and Appendix), with the gaps filled as `paper-notes.md` decides.
//!
//! Arrays of four are per channel, in the order altitude z, roll, pitch, yaw.

use serde::{Deserialize, Deserializer, Serialize};

use crate::error::ControllerError;

/// Configuration of the controller of a scenario (`[controller]` in a scenario file).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ControllerConfig {
    /// Registry name of the controller to fly: `proposed`, `baseline` or `pid`.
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
    /// The airframe-scaled cascade PID controller `pid` (its own position gains; it does not
    /// read `position`, `reference` or `surface`).
    pub pid: PidConfig,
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
            pid: PidConfig::default(),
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
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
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
    /// Feed the reference's velocity (into Delta) and acceleration (into the command) forward
    /// when the reference provides them (trajectories, linear waypoints); steps have none, so
    /// the paper's runs are the same either way.
    pub feedforward: bool,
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
            feedforward: true,
        }
    }
}

/// How the derivatives of the attitude reference of eq. (39) are formed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(default, deny_unknown_fields)]
pub struct ReferenceFilterConfig {
    /// Time constant of the first-order dirty derivative of phi_d and theta_d, s
    /// (paper-notes: 0.05 s; 0.01 s causes a limit cycle).
    pub tau_s: f64,
    /// Also feed the second derivative of phi_d, theta_d forward (a dirty derivative of the
    /// first). Off by default: the paper's (32) has x_ddot_d, but for steps it is zero.
    pub feedforward_accel: bool,
    /// What eq. (39) does when the applied thrust U1 it divides by falls below
    /// `thrust_floor_fraction * m g` (paper-notes: the paper does not say; dividing by U1 = 0
    /// sends the references to +-90 deg, and 0/0 gives NaN).
    pub low_thrust: LowThrust,
    /// The thrust floor of eq. (39) as a fraction of the weight m g, in (0, 1]. Default 0.5:
    /// below half the weight the vehicle is not in the near-hover flight that (39) inverts.
    pub thrust_floor_fraction: f64,
    /// Tilt limit of the roll and pitch references, deg, in (0, 90): the asin arguments of
    /// (39) are clipped to +-sin(max_tilt) instead of +-1, so a reference is never +-90 deg.
    pub max_tilt_deg: f64,
}

/// Eq. (39) below the thrust floor (see [`ReferenceFilterConfig::low_thrust`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
pub enum LowThrust {
    /// Divide by `max(U1, thrust_floor_fraction m g)`: the tilt that the floor thrust would
    /// need (bounded, continuous in U1).
    Floor,
    /// Keep the last roll and pitch references computed with U1 at or above the floor (level
    /// before the first one).
    Hold,
}

impl Default for ReferenceFilterConfig {
    fn default() -> Self {
        Self {
            tau_s: 0.05,
            feedforward_accel: false,
            low_thrust: LowThrust::Floor,
            thrust_floor_fraction: 0.5,
            max_tilt_deg: 60.0,
        }
    }
}

/// Sliding surface (27): `s = e_dot + k1 e + k2 int(|e|^(q/p) sgn e)`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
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
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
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
    /// On rotors with a motor lag, pre-filter the yaw torque with the inverse of the yaw
    /// actuator (motor lag and rotor-acceleration reaction, module `rotor_dynamics`) and give
    /// the observer the total applied yaw torque. No effect with ideal motors (paper plant).
    pub compensate_rotor_dynamics: bool,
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
            compensate_rotor_dynamics: true,
            fs_limit: [5.0, 5.0, 5.0, 0.25],
            ua_limit: [6.5, 0.32, 0.32, 0.15],
            rbf: RbfConfig::default(),
            observer: ObserverConfig::default(),
        }
    }
}

/// Gaussian RBF network (31) with adaptation (33); paper-notes fills the missing values.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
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

/// Baseline ITSMC (the paper's "compared method", ref. 33, as defined in paper-notes): the
/// surface (27), a single reaching law `lambda s + h2 |s|^beta sgn(s)`, a nominal equivalent
/// control on the measured signals; no RBF, no fault estimation, no compensation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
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

/// The cascade PID controller `pid` (module [`crate::pid`]). Every gain is in acceleration units
/// (the loops command m/s^2 and rad/s^2); the controller multiplies by the airframe's mass and
/// inertia, so one set of gains flies airframes from 27 g to several kilograms.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(default, deny_unknown_fields)]
pub struct PidConfig {
    /// Horizontal cascade of eq. (38) for x and y, commanding m/s^2. Keys left out of a
    /// `[controller.pid.position]` table take the `pid` defaults (kp_out = 1 1/s,
    /// kp_in = 2.5 1/s, ki_in = kd_in = 0, derivative_tau_s = 0.05 s, max_accel_m_s2 = 20),
    /// not the paper's of `[controller.position]`.
    #[serde(deserialize_with = "deserialize_pid_position")]
    pub position: PositionLoopConfig,
    /// Tilt limit, deg, in (0, 60]: the horizontal acceleration is clamped to
    /// `|a_h| <= (g + a_z) sin(max_tilt)`, which keeps the attitude reference of eq. (39)
    /// within this tilt (the vehicle then accelerates by at most `(g + a_z) tan(max_tilt)`).
    pub max_tilt_deg: f64,
    /// Altitude PID.
    pub altitude: AltitudePidConfig,
    /// Attitude P loop (angle errors -> body-rate setpoints).
    pub attitude: AttitudePConfig,
    /// Body-rate PID loop (rate errors -> angular-acceleration command).
    pub rate: RatePidConfig,
    /// Use the reference's derivatives (a trajectory's velocity, acceleration and yaw rate) as
    /// feed-forward (module [`crate::pid`]). Without derivatives (steps) it changes nothing.
    pub feedforward: bool,
}

impl PidConfig {
    /// The `pid` controller's default position cascade: `x_ddot_c = 2.5 (1 (x_d - x) - x_dot)`,
    /// i.e. `s^2 + 2.5 s + 2.5` (natural frequency 1.6 rad/s, damping 0.79).
    pub fn default_position() -> PositionLoopConfig {
        PositionLoopConfig {
            kp_out: [1.0; 2],
            kp_in: [2.5; 2],
            ki_in: [0.0; 2],
            kd_in: [0.0; 2],
            derivative_tau_s: 0.05,
            max_accel_m_s2: 20.0,
            feedforward: true,
        }
    }
}

impl Default for PidConfig {
    fn default() -> Self {
        Self {
            position: Self::default_position(),
            max_tilt_deg: 30.0,
            altitude: AltitudePidConfig::default(),
            attitude: AttitudePConfig::default(),
            rate: RatePidConfig::default(),
            feedforward: true,
        }
    }
}

/// A `[controller.pid.position]` table: the fields of [`PositionLoopConfig`], with the `pid`
/// defaults for the missing ones.
#[derive(Deserialize)]
#[serde(default = "pid_position_patch", deny_unknown_fields)]
struct PidPositionPatch {
    kp_out: [f64; 2],
    kp_in: [f64; 2],
    ki_in: [f64; 2],
    kd_in: [f64; 2],
    derivative_tau_s: f64,
    max_accel_m_s2: f64,
    feedforward: bool,
}

fn pid_position_patch() -> PidPositionPatch {
    let p = PidConfig::default_position();
    PidPositionPatch {
        kp_out: p.kp_out,
        kp_in: p.kp_in,
        ki_in: p.ki_in,
        kd_in: p.kd_in,
        derivative_tau_s: p.derivative_tau_s,
        max_accel_m_s2: p.max_accel_m_s2,
        feedforward: p.feedforward,
    }
}

/// Reads `pid.position` so that missing keys fall back to [`PidConfig::default_position`]
/// rather than to the paper's [`PositionLoopConfig::default`].
fn deserialize_pid_position<'de, D: Deserializer<'de>>(d: D) -> Result<PositionLoopConfig, D::Error> {
    let p = PidPositionPatch::deserialize(d)?;
    Ok(PositionLoopConfig {
        kp_out: p.kp_out,
        kp_in: p.kp_in,
        ki_in: p.ki_in,
        kd_in: p.kd_in,
        derivative_tau_s: p.derivative_tau_s,
        max_accel_m_s2: p.max_accel_m_s2,
        feedforward: p.feedforward,
    })
}

/// Altitude PID in acceleration units: `a_z = kp (z_d - z) + ki int(z_d - z) - kd z_dot`.
///
/// Anti-windup: the integral stops while `a_z` or U1 is saturated in the direction the error
/// pushes, and while `|z_dot| > integral_max_speed_m_s` (so a climb to a new altitude does not
/// charge it; it only integrates the steady offset near hover).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(default, deny_unknown_fields)]
pub struct AltitudePidConfig {
    /// Proportional gain, 1/s^2.
    pub kp: f64,
    /// Integral gain, 1/s^3.
    pub ki: f64,
    /// Derivative gain on the measured vertical velocity, 1/s.
    pub kd: f64,
    /// Symmetric limit of the commanded vertical acceleration, m/s^2 (the collective
    /// `g + a_z` is also kept at or above 0.1 g).
    pub max_accel_m_s2: f64,
    /// The integral only runs while `|z_dot|` is at most this, m/s.
    pub integral_max_speed_m_s: f64,
}

impl Default for AltitudePidConfig {
    fn default() -> Self {
        Self {
            kp: 4.0,
            ki: 1.5,
            kd: 3.5,
            max_accel_m_s2: 5.0,
            integral_max_speed_m_s: 0.1,
        }
    }
}

/// Attitude P loop: Euler-angle errors (yaw error wrapped to [-pi, pi]) times `kp` give Euler-rate
/// setpoints, mapped to body rates and clamped.
///
/// Defaults: 7 1/s on roll and pitch (with the 20 1/s rate loop, `s^2 + 20 s + 140`: damping
/// 0.85); 2 1/s on yaw (with the 4 1/s yaw-rate loop, `s^2 + 4 s + 8`: damping 0.71).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(default, deny_unknown_fields)]
pub struct AttitudePConfig {
    /// Proportional gains (roll, pitch, yaw), 1/s.
    pub kp: [f64; 3],
    /// Limits of the body-rate setpoints (p, q, r), rad/s.
    pub max_rate_rad_s: [f64; 3],
}

impl Default for AttitudePConfig {
    fn default() -> Self {
        Self {
            kp: [7.0, 7.0, 2.0],
            max_rate_rad_s: [6.0, 6.0, 3.0],
        }
    }
}

/// Body-rate PID: `alpha = kp e + ki int(e) + kd e_dot` on the rate errors `e = omega_d - omega`,
/// rad/s^2; the torque is `I alpha + omega x (I omega)`. The integral stops while the torque is
/// saturated in the direction the error pushes.
///
/// The yaw-rate gain is lower than roll and pitch on purpose: on a real rotor (and the rigid
/// plant) a yaw torque is made by changing rotor speeds, and the reaction to the rotors'
/// angular acceleration (`I_rotor w_dot`) adds to the drag torque. For small, fast propellers
/// (the `racer` anchor: drag/thrust ratio 2.5 mm, motor lag 20 ms) it multiplies the yaw
/// actuator's gain above a few rad/s by tens, and a yaw-rate kp of 8 1/s or more already
/// oscillates and starves the thrust there; 4 1/s flies every anchor airframe.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(default, deny_unknown_fields)]
pub struct RatePidConfig {
    /// Proportional gains (p, q, r), 1/s.
    pub kp: [f64; 3],
    /// Integral gains (p, q, r), 1/s^2.
    pub ki: [f64; 3],
    /// Derivative gains (p, q, r), dimensionless.
    pub kd: [f64; 3],
    /// Time constant of the dirty derivative of the rate errors, s.
    pub derivative_tau_s: f64,
}

impl Default for RatePidConfig {
    fn default() -> Self {
        Self {
            kp: [20.0, 20.0, 4.0],
            ki: [2.0, 2.0, 0.2],
            kd: [0.0; 3],
            derivative_tau_s: 0.01,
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

fn check_scalar(key: &str, v: f64, positive: bool) -> Result<(), ControllerError> {
    if !v.is_finite() || v < 0.0 || (positive && v == 0.0) {
        let what = if positive { "positive" } else { "non-negative" };
        return Err(invalid(key, format!("must be a {what} finite number, got {v}")));
    }
    Ok(())
}

impl PidConfig {
    /// Checks the `pid` gains (every gain non-negative and finite, limits and filter time
    /// constants positive). Keys in errors are relative to `controller.`.
    pub fn validate(&self) -> Result<(), ControllerError> {
        let p = &self.position;
        check_non_negative("pid.position.kp_out", &p.kp_out)?;
        check_non_negative("pid.position.kp_in", &p.kp_in)?;
        check_non_negative("pid.position.ki_in", &p.ki_in)?;
        check_non_negative("pid.position.kd_in", &p.kd_in)?;
        check_scalar("pid.position.derivative_tau_s", p.derivative_tau_s, true)?;
        check_scalar("pid.position.max_accel_m_s2", p.max_accel_m_s2, true)?;
        check_scalar("pid.max_tilt_deg", self.max_tilt_deg, true)?;
        if self.max_tilt_deg > 60.0 {
            return Err(invalid(
                "pid.max_tilt_deg",
                format!(
                    "must be at most 60 (the thrust tilt compensation stops there), got {}",
                    self.max_tilt_deg
                ),
            ));
        }
        let a = &self.altitude;
        check_scalar("pid.altitude.kp", a.kp, false)?;
        check_scalar("pid.altitude.ki", a.ki, false)?;
        check_scalar("pid.altitude.kd", a.kd, false)?;
        check_scalar("pid.altitude.max_accel_m_s2", a.max_accel_m_s2, true)?;
        check_scalar("pid.altitude.integral_max_speed_m_s", a.integral_max_speed_m_s, false)?;
        check_non_negative("pid.attitude.kp", &self.attitude.kp)?;
        check_positive("pid.attitude.max_rate_rad_s", &self.attitude.max_rate_rad_s)?;
        let r = &self.rate;
        check_non_negative("pid.rate.kp", &r.kp)?;
        check_non_negative("pid.rate.ki", &r.ki)?;
        check_non_negative("pid.rate.kd", &r.kd)?;
        check_scalar("pid.rate.derivative_tau_s", r.derivative_tau_s, true)?;
        Ok(())
    }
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
        let f = self.reference.thrust_floor_fraction;
        if !(f > 0.0 && f <= 1.0) {
            return Err(invalid(
                "reference.thrust_floor_fraction",
                format!("must be in (0, 1] (a fraction of m g), got {f}"),
            ));
        }
        let t = self.reference.max_tilt_deg;
        if !(t > 0.0 && t < 90.0) {
            return Err(invalid(
                "reference.max_tilt_deg",
                format!("must be in (0, 90) deg, got {t}"),
            ));
        }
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
        self.pid.validate()
    }
}
