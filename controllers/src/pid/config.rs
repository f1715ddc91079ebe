//! Settings of the cascade PID controller `pid` (`[controller.pid]`).

use serde::{Deserialize, Deserializer, Serialize};

use crate::check;
use crate::check::Invalid;
use crate::checks::{non_negative_number, positive_number};
use crate::error::ControllerError;
use crate::paper::position::PositionLoopConfig;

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

impl PidConfig {
    /// Checks the `pid` gains (every gain non-negative and finite, limits and filter time
    /// constants positive). Keys in errors are relative to `controller.`.
    pub fn validate(&self) -> Result<(), ControllerError> {
        let p = &self.position;
        check::each("pid.position.kp_out", &p.kp_out, non_negative_number)?;
        check::each("pid.position.kp_in", &p.kp_in, non_negative_number)?;
        check::each("pid.position.ki_in", &p.ki_in, non_negative_number)?;
        check::each("pid.position.kd_in", &p.kd_in, non_negative_number)?;
        positive_number("pid.position.derivative_tau_s", p.derivative_tau_s)?;
        positive_number("pid.position.max_accel_m_s2", p.max_accel_m_s2)?;
        positive_number("pid.max_tilt_deg", self.max_tilt_deg)?;
        if self.max_tilt_deg > 60.0 {
            return Err(Invalid::new(
                "pid.max_tilt_deg",
                format!(
                    "must be at most 60 (the thrust tilt compensation stops there), got {}",
                    self.max_tilt_deg
                ),
            )
            .into());
        }
        let a = &self.altitude;
        non_negative_number("pid.altitude.kp", a.kp)?;
        non_negative_number("pid.altitude.ki", a.ki)?;
        non_negative_number("pid.altitude.kd", a.kd)?;
        positive_number("pid.altitude.max_accel_m_s2", a.max_accel_m_s2)?;
        non_negative_number("pid.altitude.integral_max_speed_m_s", a.integral_max_speed_m_s)?;
        check::each("pid.attitude.kp", &self.attitude.kp, non_negative_number)?;
        check::each(
            "pid.attitude.max_rate_rad_s",
            &self.attitude.max_rate_rad_s,
            positive_number,
        )?;
        let r = &self.rate;
        check::each("pid.rate.kp", &r.kp, non_negative_number)?;
        check::each("pid.rate.ki", &r.ki, non_negative_number)?;
        check::each("pid.rate.kd", &r.kd, non_negative_number)?;
        positive_number("pid.rate.derivative_tau_s", r.derivative_tau_s)?;
        Ok(())
    }
}
