//! The proposed integral terminal sliding mode fault-tolerant controller, eq. (32).

use serde::{Deserialize, Serialize};

use crate::allocation::OutputStage;
use crate::controller::Controller;
use crate::error::ControllerError;
use crate::frames::wrap_pi;
use crate::paper::ItsmcConfig;
use crate::paper::model;
use crate::paper::observer::{FaultObserver, ObserverConfig};
use crate::paper::position::OuterLoop;
use crate::paper::rbf::{RbfConfig, RbfNetwork};
use crate::paper::rotor_dynamics::{YawActuator, YawCompensator};
use crate::paper::surface::{TerminalSurface, sig_pow_pair};
use crate::types::{Command, ControlInput, Measurement};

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
    /// Saturate the wrench against the rotors' speeds with roll/pitch torque first, then
    /// thrust, then yaw ([`crate::allocation`]); false: the paper's box clamp only.
    pub attitude_priority: bool,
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
            attitude_priority: true,
        }
    }
}

/// Telemetry of the proposed controller, with units.
const TELEMETRY: [&str; 16] = [
    "f_s_hat_zdot[m/s]",
    "f_s_hat_p[rad/s]",
    "f_s_hat_q[rad/s]",
    "f_s_hat_r[rad/s]",
    "u_a_hat_z[m/s^2]",
    "u_a_hat_roll[N m]",
    "u_a_hat_pitch[N m]",
    "u_a_hat_yaw[N m]",
    "s_z[m/s]",
    "s_roll[rad/s]",
    "s_pitch[rad/s]",
    "s_yaw[rad/s]",
    "rbf_z[m/s^2]",
    "rbf_roll[rad/s^2]",
    "rbf_pitch[rad/s^2]",
    "rbf_yaw[rad/s^2]",
];

/// Channel values (z, phi, theta, psi) and measured rates (z_dot, p, q, r) of a measurement.
pub(crate) fn channels(m: &Measurement) -> ([f64; 4], [f64; 4]) {
    (
        [m.position_m[2], m.euler_rad[0], m.euler_rad[1], m.euler_rad[2]],
        [m.velocity_m_s[2], m.gyro_rad_s[0], m.gyro_rad_s[1], m.gyro_rad_s[2]],
    )
}

fn clamp_sym(v: [f64; 4], limit: [f64; 4]) -> [f64; 4] {
    std::array::from_fn(|i| v[i].clamp(-limit[i], limit[i]))
}

/// Observer-based ITSMC with RBF approximation, double reaching law, fault compensation and
/// input saturation.
#[derive(Debug, Clone)]
pub struct ProposedFtc {
    cfg: ProposedConfig,
    outer: OuterLoop,
    surface: TerminalSurface,
    rbf: RbfNetwork,
    observer: FaultObserver,
    /// The outputs measured at the previous step, for the observer update of that interval.
    last_outputs: Option<[f64; 8]>,
    s: [f64; 4],
    rbf_out: [f64; 4],
    attitude_ref: [f64; 3],
    /// The yaw pre-filter, made at the first step from the airframe (None: ideal motors or
    /// compensation off); the outer None means not decided yet.
    yaw: Option<Option<YawCompensator>>,
    /// The saturated wrench the law asked for at the last step (before the yaw pre-filter).
    last_desired: Option<[f64; 4]>,
    output: OutputStage,
}

impl ProposedFtc {
    /// Builds the controller from a validated configuration.
    pub fn new(cfg: &ItsmcConfig) -> Self {
        Self {
            cfg: cfg.proposed.clone(),
            outer: OuterLoop::new(&cfg.position, &cfg.reference),
            surface: TerminalSurface::new(&cfg.surface),
            rbf: RbfNetwork::new(&cfg.proposed.rbf),
            observer: FaultObserver::new(&cfg.proposed.observer),
            last_outputs: None,
            s: [0.0; 4],
            rbf_out: [0.0; 4],
            attitude_ref: [0.0; 3],
            yaw: None,
            last_desired: None,
            output: OutputStage::default(),
        }
    }

    /// The fault observer (for inspection).
    pub fn observer(&self) -> &FaultObserver {
        &self.observer
    }

    fn law(&mut self, input: &ControlInput<'_>) -> [f64; 4] {
        let af = input.airframe;
        let dt = input.dt_s;
        let meas = input.measurement;
        // The wrench applied over the last interval: the plant's when it reports one, else the
        // saturated command (identical on the paper plant).
        let compensate = self.cfg.compensate_rotor_dynamics;
        let yaw = self
            .yaw
            .get_or_insert_with(|| YawActuator::of(af).filter(|_| compensate).map(YawCompensator::new));
        let applied = match (input.applied_wrench, yaw.as_mut()) {
            // The plant reports the drag torque; add the rotors' reaction.
            (Some(mut w), Some(c)) => {
                w[3] = c.applied(w[3], dt);
                Some(w)
            }
            (Some(w), None) => Some(w),
            (None, _) => self.last_desired,
        };
        // Observer step (8), (14) over the last interval, with its measurement and applied
        // input: the estimates below are those "of the previous step" (paper-notes' order).
        if self.last_outputs.is_none() {
            let (x1, rates) = channels(meas);
            self.observer
                .start_at(&[x1[0], x1[1], x1[2], x1[3], rates[0], rates[1], rates[2], rates[3]]);
        }
        if let (Some(y), Some(u)) = (self.last_outputs, applied) {
            let omega_m = self.output.residual_rotor_speed_rad_s(af, u);
            self.observer
                .update(&y, model::virtual_inputs(u, af), u[0], omega_m, af, dt);
        }
        // U1(0) = m g (paper-notes).
        let last_thrust = applied.map_or(af.weight_n(), |w| w[0]);
        let r = self.outer.update(meas, input.reference, last_thrust, af, dt);
        self.attitude_ref = [r.value[1], r.value[2], r.value[3]];

        // Estimates of the previous step, saturated to the stated fault ranges.
        let fs = if self.cfg.compensate_sensor_faults {
            clamp_sym(self.observer.sensor_fault(), self.cfg.fs_limit)
        } else {
            [0.0; 4]
        };
        let ua = if self.cfg.compensate_actuator_faults {
            clamp_sym(self.observer.actuator_fault(), self.cfg.ua_limit)
        } else {
            [0.0; 4]
        };

        let (x1, rates) = channels(meas);
        let mut e: [f64; 4] = std::array::from_fn(|i| r.value[i] - x1[i]);
        // The yaw error the short way round (the measured yaw wraps at +-pi).
        e[3] = wrap_pi(e[3]);
        // (26): the corrected rate is the measured rate minus the estimated sensor fault.
        let e_dot: [f64; 4] = std::array::from_fn(|i| r.rate[i] - (rates[i] - fs[i]));
        let sv = self.surface.evaluate(e, e_dot);
        let b = model::input_gains(af);
        let (k1, k2) = (self.surface.k1(), self.surface.k2());
        let mut u = [0.0; 4];
        for i in 0..4 {
            let s = sv.s[i];
            self.rbf_out[i] = self.rbf.evaluate(i, e[i], e_dot[i]);
            let (s_alpha, s_beta) = sig_pow_pair(s, self.cfg.alpha, self.cfg.beta);
            let reach = self.cfg.lambda[i] * s + self.cfg.h1[i] * s_alpha + self.cfg.h2[i] * s_beta;
            // (32), with k1 (x_dot_d - x_dot_1) + k1 f_s_hat = k1 e_dot.
            u[i] =
                (r.accel[i] - self.rbf_out[i] - b[i] * ua[i] + k1[i] * e_dot[i] + k2[i] * sv.e_pow[i] + reach) / b[i];
        }
        self.s = sv.s;

        // The box clamp, the yaw pre-filter on the law's yaw torque, then the output stage
        // once (the pre-filter sees what the law asked for, not what the rotors had left).
        let desired = af.limits.saturate(model::wrench_from_virtual(u, af));
        let mut wrench = desired;
        if let Some(Some(c)) = self.yaw.as_mut() {
            wrench[3] = c.command(desired[3], dt);
        }
        let wrench = self.output.saturate(af, self.cfg.attitude_priority, wrench);
        self.last_desired = Some(desired);
        self.last_outputs = Some([x1[0], x1[1], x1[2], x1[3], rates[0], rates[1], rates[2], rates[3]]);
        for i in 0..4 {
            self.rbf.adapt(i, sv.s[i], dt);
        }
        self.surface.integrate(&sv, dt);
        wrench
    }
}

impl Controller for ProposedFtc {
    fn name(&self) -> &str {
        "proposed"
    }

    fn update(&mut self, input: &ControlInput<'_>) -> Result<Command, ControllerError> {
        Ok(Command::Wrench(self.law(input)))
    }

    fn reset(&mut self) {
        self.outer.reset();
        self.surface.reset();
        self.rbf.reset();
        self.observer.reset();
        self.last_outputs = None;
        self.s = [0.0; 4];
        self.rbf_out = [0.0; 4];
        self.attitude_ref = [0.0; 3];
        self.yaw = None;
        self.last_desired = None;
        self.output.reset();
    }

    fn telemetry_names(&self) -> Vec<String> {
        TELEMETRY.iter().map(|s| s.to_string()).collect()
    }

    fn write_telemetry(&self, out: &mut [f64]) {
        out[0..4].copy_from_slice(&self.observer.sensor_fault());
        out[4..8].copy_from_slice(&self.observer.actuator_fault());
        out[8..12].copy_from_slice(&self.s);
        out[12..16].copy_from_slice(&self.rbf_out);
    }

    fn attitude_reference(&self) -> Option<[f64; 3]> {
        Some(self.attitude_ref)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::types::{AirframeInfo, InputLimits, Reference};

    fn commands(c: &mut ProposedFtc, steps: u64) -> Vec<Command> {
        let af = AirframeInfo::paper();
        let reference = Reference {
            position_m: [1.0, -0.5, 1.0],
            yaw_rad: 0.1,
            ..Default::default()
        };
        (0..steps)
            .map(|k| {
                let t = k as f64 / 400.0;
                let m = Measurement {
                    position_m: [0.1 * t, 0.0, 0.2 * t],
                    gyro_rad_s: [0.01 * (7.0 * t).sin(), 0.0, 0.02],
                    ..Default::default()
                };
                let input = ControlInput {
                    time_s: t,
                    step: k,
                    dt_s: 0.0025,
                    measurement: &m,
                    reference: &reference,
                    airframe: &af,
                    applied_wrench: None,
                    cameras: &[],
                };
                c.update(&input).expect("command")
            })
            .collect()
    }

    #[test]
    fn reset_returns_to_the_initial_state() {
        let cfg = ItsmcConfig::default();
        let fresh = commands(&mut ProposedFtc::new(&cfg), 400);
        let mut used = ProposedFtc::new(&cfg);
        commands(&mut used, 1000);
        used.reset();
        assert_eq!(commands(&mut used, 400), fresh);
    }

    fn wrench_of(c: &mut ProposedFtc, input: &ControlInput<'_>) -> [f64; 4] {
        let Command::Wrench(u) = c.update(input).expect("command") else {
            panic!("wrench expected")
        };
        u
    }

    #[test]
    fn the_applied_command_is_the_clamp_of_the_unsaturated_one() {
        // Each step, a copy of the controller with unbounded limits gives the command before
        // saturation (the limits enter the law only in its final clamp); the controller's own
        // command must be exactly its clamp, and the clamp must act in some steps.
        let af = AirframeInfo::paper();
        let lim = af.limits;
        let big = 1e12;
        let open = AirframeInfo {
            limits: InputLimits {
                u1_min_n: -big,
                u1_max_n: big,
                u2_max_nm: big,
                u3_max_nm: big,
                u4_max_nm: big,
            },
            ..af.clone()
        };
        let reference = Reference {
            position_m: [1.0, -0.5, 1.0],
            yaw_rad: 0.1,
            ..Default::default()
        };
        let mut c = ProposedFtc::new(&ItsmcConfig::default());
        let mut clamped = [false; 4];
        for k in 0..2000u64 {
            let t = k as f64 / 400.0;
            let m = Measurement {
                position_m: [0.1 * t, 0.0, 0.2 * t],
                gyro_rad_s: [0.01 * (7.0 * t).sin(), 0.0, 0.02],
                ..Default::default()
            };
            let input = ControlInput {
                time_s: t,
                step: k,
                dt_s: 0.0025,
                measurement: &m,
                reference: &reference,
                airframe: &af,
                applied_wrench: None,
                cameras: &[],
            };
            let raw = wrench_of(
                &mut c.clone(),
                &ControlInput {
                    airframe: &open,
                    ..input
                },
            );
            let u = wrench_of(&mut c, &input);
            assert_eq!(u, lim.saturate(raw), "step {k}: applied vs the clamp of {raw:?}");
            for (i, hit) in clamped.iter_mut().enumerate() {
                *hit |= raw[i] != u[i];
            }
        }
        // The thrust and the roll/pitch torques are driven into their limits.
        assert!(clamped[0] && clamped[1] && clamped[2], "clamped inputs: {clamped:?}");
    }
}
