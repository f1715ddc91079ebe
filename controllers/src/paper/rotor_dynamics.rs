//! The yaw actuator of real rotors: motor lag and the reaction to the rotors' angular
//! acceleration.
//!
//! A yaw torque is made by changing rotor speeds. Linearised about hover (speed w0 per rotor),
//! a speed change dw gives the drag torque `spin c 2 w0 dw` and the reaction to the rotor's
//! acceleration `spin I_r dw'`, and the motor follows its command with the lag `tau`:
//!
//! ```text
//! U4_total(s) / U4_commanded(s) = (1 + T_r s) / (1 + tau s),   T_r = I_r / (2 c w0)
//! ```
//!
//! where U4_commanded is the drag torque the mixer is asked for. For small fast propellers T_r
//! is tens of times tau (the `racer` anchor: T_r = 2.5 s, tau = 20 ms), so a yaw law designed
//! for an ideal actuator sees its high-frequency gain multiplied by T_r / tau and chatters.
//! [`YawCompensator`] pre-filters the yaw torque with the inverse `(1 + tau s) / (1 + T_r s)`
//! (proper and stable when T_r >= tau), so the rotors deliver the torque the law asks for, and
//! reconstructs the total applied yaw torque (drag + reaction) for the observer from the
//! plant's reported drag torque. An ideal motor (tau = 0, as on the paper plant, which applies
//! U4 directly) needs no compensation.

use crate::types::AirframeInfo;

/// The yaw actuator's time constants, s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct YawActuator {
    /// Motor time constant tau, s.
    pub motor_lag_s: f64,
    /// Reaction time constant T_r = I_r / (2 c w0), s (mean over the rotors).
    pub reaction_s: f64,
}

impl YawActuator {
    /// The yaw actuator of `af` linearised at hover, or None when the motors are ideal
    /// (time constant 0), the airframe has no rotors, or a coefficient is not positive.
    pub fn of(af: &AirframeInfo) -> Option<Self> {
        Self::at_hover(af).filter(|a| a.motor_lag_s > 0.0)
    }

    /// [`YawActuator::of`] also for ideal motors (a time constant of 0): None only without
    /// rotors or with a coefficient that is not positive.
    pub fn at_hover(af: &AirframeInfo) -> Option<Self> {
        let tau = af.motor_time_constant_s();
        let n = af.rotor_count();
        if !(tau >= 0.0 && tau.is_finite()) || n == 0 {
            return None;
        }
        let share = af.weight_n() / n as f64;
        let mut sum = 0.0;
        for r in &af.rotors {
            let w0 = (share / r.thrust_coeff_n_s2).sqrt();
            let t = r.inertia_kg_m2 / (2.0 * r.torque_coeff_nm_s2 * w0);
            if !(t.is_finite() && t >= 0.0) {
                return None;
            }
            sum += t;
        }
        Some(Self {
            motor_lag_s: tau,
            reaction_s: sum / n as f64,
        })
    }
}

/// The inverse pre-filter of the yaw actuator and the reconstruction of the applied yaw
/// torque (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct YawCompensator {
    actuator: YawActuator,
    /// Low-pass state of the pre-filter, N m.
    low_pass: Option<f64>,
    /// The drag torque the plant reported for the previous interval, N m.
    last_drag: Option<f64>,
}

impl YawCompensator {
    /// A compensator at rest.
    pub fn new(actuator: YawActuator) -> Self {
        Self {
            actuator,
            low_pass: None,
            last_drag: None,
        }
    }

    /// The actuator model.
    pub fn actuator(&self) -> YawActuator {
        self.actuator
    }

    /// The drag torque to command (N m) so that the rotors deliver `desired_nm`:
    /// `(1 + tau s) / (1 + T_r s)` as `tau/T_r u + (1 - tau/T_r) lowpass_{T_r}(u)`, the low-pass
    /// exact for a held input over `dt_s`. With T_r <= tau the actuator is lag-dominated and the
    /// torque passes unchanged.
    pub fn command(&mut self, desired_nm: f64, dt_s: f64) -> f64 {
        let YawActuator {
            motor_lag_s: tau,
            reaction_s: tr,
        } = self.actuator;
        if tr <= tau {
            return desired_nm;
        }
        let z = *self.low_pass.get_or_insert(desired_nm);
        let out = tau / tr * desired_nm + (1.0 - tau / tr) * z;
        self.low_pass = Some(z + (1.0 - (-dt_s / tr).exp()) * (desired_nm - z));
        out
    }

    /// The total yaw torque (drag + rotor reaction, N m) over the last interval, from the drag
    /// torque the plant reports: `U4 + T_r dU4/dt` (backward difference over `dt_s`).
    pub fn applied(&mut self, drag_nm: f64, dt_s: f64) -> f64 {
        let prev = self.last_drag.replace(drag_nm).unwrap_or(drag_nm);
        drag_nm + self.actuator.reaction_s * (drag_nm - prev) / dt_s
    }

    /// Back to rest.
    pub fn reset(&mut self) {
        self.low_pass = None;
        self.last_drag = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The linearised actuator `(1 + T_r s) / (1 + tau s)` behind the pre-filter delivers a
    /// torque step within the discretisation error once the filter's start-up has passed.
    #[test]
    fn prefilter_inverts_the_actuator() {
        let act = YawActuator {
            motor_lag_s: 0.02,
            reaction_s: 2.0,
        };
        let dt = 0.0025;
        let mut c = YawCompensator::new(act);
        let _ = c.command(0.0, dt);
        // Actuator state: the lagged drag torque x, x' = (u - x) / tau; output x + T_r x'.
        let mut x = 0.0;
        let mut worst_late: f64 = 0.0;
        for k in 0..4000 {
            let u = c.command(1.0, dt);
            let a = (-dt / act.motor_lag_s).exp();
            let x_new = u + (x - u) * a;
            let out = x_new + act.reaction_s * (x_new - x) / dt;
            x = x_new;
            if k > 40 {
                worst_late = worst_late.max((out - 1.0).abs());
            }
        }
        // Without the filter the first sample overshoots by T_r / tau = 100; with it the error
        // after 0.1 s is below 5 % (the filter and the actuator are discretised differently).
        assert!(worst_late < 0.05, "{worst_late}");
    }

    #[test]
    fn ideal_motors_need_no_compensation() {
        assert!(YawActuator::of(&AirframeInfo::paper()).is_none());
        let mut af = AirframeInfo::paper();
        for r in &mut af.rotors {
            r.time_constant_s = 0.02;
        }
        let a = YawActuator::of(&af).expect("real motors");
        // Paper rotors: I_r / (2 c w0) = 6e-5 / (2 3.232e-7 246.6) = 0.376 s.
        assert!((a.reaction_s - 0.3764).abs() < 1e-3, "{a:?}");
    }
}
