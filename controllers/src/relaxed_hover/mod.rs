//! Flight after the complete loss of one rotor (`relaxed_hover`): M. W. Mueller and
//! R. D'Andrea, "Stability and control of a quadrocopter despite the complete loss of one,
//! two, or three propellers", IEEE ICRA 2014 (M&D). The failure detector's residual is the
//! angular-acceleration innovation of incremental (INDI) fault-tolerant control, S. Sun,
//! X. Wang, Q. Chu and C. de Visser, "Incremental nonlinear fault-tolerant control of a
//! quadrotor with complete loss of two opposing rotors", IEEE T-RO 37(1), 2021; it is used only
//! to decide, the control law is M&D's.
//!
//! A quadrotor on three rotors cannot hold its yaw: M&D give it up and let the vehicle spin
//! about a *primary axis* `n` fixed in the body, which the controller points up (the "relaxed
//! hover"). Before the failure this controller flies as `geometric` ([`crate::geometric`]);
//! when it detects the loss ([`detector`]: the angular-acceleration residual against the
//! commanded rotor speeds) or at the time it is told (`failed_rotor`, `failure_time_s`) it
//! switches to the relaxed-hover loops for that rotor, designed at build time for every rotor
//! it may lose:
//!
//! 1. **Equilibrium** ([`equilibrium`], M&D Sec. IV): a constant body rate `omega_bar` with
//!    constant thrusts, `n_bar = omega_bar / |omega_bar|`, solved from the mass, inertia, rotor
//!    positions, spins, `kf`, `km`, rotor inertias and speed limits: the torque balance
//!    `sum_k (r_k x f_k e_z + s_k km_k w_k^2 e_z) + h e_z x omega = omega x I omega`, the averaged
//!    thrust balance `(sum_k f_k) n_z = m g`, the least-norm thrust shape and a tilt
//!    `theta_bar = acos(n_z)`. The plant has no aerodynamic yaw damping, so the three yaw
//!    reaction torques must cancel (with `I_x = I_y`): the rotor opposite the failed one
//!    carries half the thrust, `m g / (2 cos theta_bar)`. The tilt is chosen where the thrust
//!    margin turns the spin axis fastest ([`equilibrium::Equilibrium::agility_rad_s`]).
//! 2. **Attitude** ([`schedule`], M&D Sec. V.B): LQR on the reduced attitude (the body x, y
//!    components of the desired axis), the body rates and the motor speeds, linearised about
//!    the references of the spin-up path from hover to the equilibrium, discretised at the
//!    control period, gain-scheduled on the measured spin; the inputs keep the total thrust.
//!    The yaw rate is not controlled: the reference leaves a reaction torque that spins the
//!    vehicle up below the design spin and down above it, so it settles at `r_bar`.
//! 3. **Position** ([`outer`], M&D Sec. V.A): PD on the position averaged over a revolution to
//!    a desired acceleration `a`; the desired axis is `(a + g e_z) / |a + g e_z|` and the total
//!    thrust `m |a + g e_z| / n_bar_z`. Natural frequency: a quarter of the decay rate of the
//!    attitude loop's slowest oscillating mode.
//!
//! Units: SI throughout (m, s, rad, N, N m, kg m^2); rotor numbers in settings and telemetry are
//! 1-based (the log's `w1..w4`).
//!
//! **Limits.** Four rotors with axes along body z. A relaxed hover exists only where the
//! opposite rotor can carry half the weight: `2 kf w_max^2 > m g` (the paper's airframe, with
//! 2 x 3.625 N for 7.2594 N, cannot: [`error::RelaxedHoverError::NoEquilibrium`]; with
//! `best_effort` it flies the creeping spin of [`equilibrium::creeping`], whose yaw rate never
//! settles). The design spin grows as `I_z - I_x` shrinks (an airframe with equal moments spins
//! only through the rotors' momentum: [`error::RelaxedHoverError::NoSpin`]). The vehicle is
//! assumed to be in the air when the rotor fails.

pub mod detector;
pub mod equilibrium;
pub mod error;
pub mod linalg;
pub mod model;
pub mod nominal;
pub mod outer;
pub mod schedule;

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::check;
use crate::checks;
use crate::controller::Controller;
use crate::error::ControllerError;
use crate::frames;
use crate::geometric::{FlatTarget, GeometricConfig, GeometricSe3};
use crate::types::{AirframeInfo, Command, ControlInput};

pub use error::RelaxedHoverError;

use detector::Detector;
use model::{NU, RemainingRotors, Speeds, State};
use nominal::NominalMixer;
use outer::PositionLoop;
use schedule::Schedule;

/// Registry name.
pub const NAME: &str = "relaxed_hover";

/// Default detection threshold: halfway between a healthy rotor (0) and a lost one (1).
pub const DEFAULT_DETECTION_THRESHOLD: f64 = 0.5;
/// Default arming time of the detector, in motor time constants (the motor model has
/// converged to the rotors to e^-10 by then).
const ARM_TIME_CONSTANTS: f64 = 10.0;
/// Position natural frequency as a fraction of the attitude loop's decay rate.
const POSITION_BANDWIDTH_RATIO: f64 = 0.25;
/// Largest tilt of the desired primary axis from the vertical, deg.
const MAX_AXIS_TILT_DEG: f64 = 30.0;

/// Settings of `relaxed_hover` (`[controller.relaxed_hover]`; the flight before the failure
/// reads `[controller.geometric]`). Everything left out is derived from the airframe.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(default, deny_unknown_fields)]
pub struct RelaxedHoverConfig {
    /// The rotor that will fail, 1-based (the log's w1..w4). Without it the controller detects
    /// which rotor is lost; with it only that rotor is judged (and designed for).
    pub failed_rotor: Option<usize>,
    /// With `failed_rotor`: when it fails, s. The controller switches at that time without
    /// detecting.
    pub failure_time_s: Option<f64>,
    /// Tilt of the primary axis from body z at the equilibrium, deg, in (0, 60]. Default: the
    /// tilt at which the thrust margin turns the spin axis fastest.
    pub tilt_deg: Option<f64>,
    /// Detection threshold: the estimated lost fraction of a rotor's thrust and torque that
    /// declares it failed, in (0, 1]. Default 0.5.
    pub detection_threshold: Option<f64>,
    /// Consecutive control steps the threshold must be exceeded, >= 1. Default 1.
    pub detection_steps: Option<u32>,
    /// Time from the start of the run before the detector may declare a failure, s. Default:
    /// ten motor time constants (at least ten control steps).
    pub detection_arm_s: Option<f64>,
    /// Natural frequency of the position loop after the failure, rad/s. Default: a quarter of
    /// the decay rate of the attitude loop's slowest oscillating mode.
    pub position_bandwidth_rad_s: Option<f64>,
    /// Where no relaxed hover exists (the rotor opposite the failed one cannot carry half the
    /// thrust), fly the best-effort creeping spin (`equilibrium::creeping`: that rotor at 98 %
    /// of its maximum, the yaw rate creeping up and never settling) instead of refusing to
    /// build. Default false.
    pub best_effort: Option<bool>,
}

impl RelaxedHoverConfig {
    fn validate(&self) -> Result<(), ControllerError> {
        if let Some(t) = self.failure_time_s {
            check::non_negative(format!("{NAME}.failure_time_s"), t)?;
            if self.failed_rotor.is_none() {
                return Err(check::Invalid::new(
                    format!("{NAME}.failure_time_s"),
                    "needs `failed_rotor` (which rotor fails at that time)",
                )
                .into());
            }
        }
        if let Some(t) = self.tilt_deg {
            checks::within(format!("{NAME}.tilt_deg"), t, 0.0, 60.0, true)?;
        }
        if let Some(t) = self.detection_threshold {
            checks::within(format!("{NAME}.detection_threshold"), t, 0.0, 1.0, true)?;
        }
        if self.detection_steps == Some(0) {
            return Err(check::Invalid::new(format!("{NAME}.detection_steps"), "must be at least 1, got 0").into());
        }
        if let Some(t) = self.detection_arm_s {
            check::non_negative(format!("{NAME}.detection_arm_s"), t)?;
        }
        if let Some(b) = self.position_bandwidth_rad_s {
            checks::positive_number(format!("{NAME}.position_bandwidth_rad_s"), b)?;
        }
        Ok(())
    }
}

/// What the controller flies after losing one rotor: the schedule and the position-loop tuning.
#[derive(Debug, Clone)]
pub struct Plan {
    /// The attitude loop and its design equilibrium.
    pub schedule: Schedule,
    /// Natural frequency of the position loop, rad/s.
    pub position_bandwidth_rad_s: f64,
    /// Control steps of one revolution at the design spin (the position average; not an
    /// integer in general).
    pub window: f64,
}

/// Telemetry of `relaxed_hover`, with units.
const TELEMETRY: [&str; 10] = [
    "rh_mode[1]",
    "rh_failed_rotor[1]",
    "rh_fault_estimate[1]",
    "rh_r_bar[rad/s]",
    "rh_spin_bar[rad/s]",
    "rh_tilt_bar[rad]",
    "rh_axis_error[rad]",
    "rh_thrust_along_axis[N]",
    "rh_r_ref[rad/s]",
    "rh_creep[rad/s^2]",
];

/// The relaxed-hover controller (registry name `relaxed_hover`; module docs).
#[derive(Debug, Clone)]
pub struct RelaxedHover {
    nominal: GeometricSe3,
    mixer: NominalMixer,
    plans: Vec<Option<Plan>>,
    detector: Detector,
    arm_s: f64,
    failed_rotor: Option<usize>,
    failure_time_s: Option<f64>,
    position: PositionLoop,
    /// The motor model: the speeds the rotors reach under the commands sent, rad/s.
    speeds: [f64; 4],
    /// The hover speeds the motor model starts from, rad/s.
    initial_speeds: [f64; 4],
    command: [f64; 4],
    failed: Option<usize>,
    telemetry: [f64; 10],
    attitude_ref: [f64; 3],
}

impl RelaxedHover {
    /// Builds the controller for `af` at the control period `control_dt_s` (s): the nominal
    /// `geometric` controller of `geometric`, and the relaxed-hover plans for `failed_rotor`
    /// (or for every rotor when it detects). Rejects airframes it cannot fly on four rotors
    /// (as `geometric` does), airframes that are not quadrotors with axes along body z, and a
    /// configuration for which no rotor has a relaxed hover (the error names the shortfall).
    pub fn new(
        cfg: &RelaxedHoverConfig,
        geometric: &GeometricConfig,
        af: &AirframeInfo,
        control_dt_s: f64,
    ) -> Result<Self, ControllerError> {
        cfg.validate()?;
        let nominal = GeometricSe3::new(geometric, af, control_dt_s)?;
        if af.rotors.len() != 4 {
            return Err(RelaxedHoverError::RotorCount(af.rotors.len()).into());
        }
        let mixer = NominalMixer::new(af).ok_or_else(|| ControllerError::Airframe {
            name: NAME.into(),
            quantity: "rotors".into(),
            reason: "the rotors cannot make thrust, roll, pitch and yaw torque independently".into(),
        })?;
        let only = match cfg.failed_rotor {
            Some(k) if (1..=4).contains(&k) => Some(k - 1),
            Some(k) => return Err(RelaxedHoverError::NoSuchRotor(k).into()),
            None => None,
        };
        let mut plans = Vec::with_capacity(4);
        let mut first_error = None;
        for failed in 0..4 {
            if only.is_some_and(|j| j != failed) {
                plans.push(None);
                continue;
            }
            match plan(cfg, af, failed, control_dt_s) {
                Ok(p) => plans.push(Some(p)),
                Err(e) => {
                    first_error.get_or_insert(e);
                    plans.push(None);
                }
            }
        }
        if plans.iter().all(Option::is_none) {
            return Err(first_error.map_or_else(|| RelaxedHoverError::RotorCount(4).into(), Into::into));
        }
        let capacity = plans
            .iter()
            .flatten()
            .map(|p| p.window.ceil() as usize + 1)
            .max()
            .unwrap_or(2);
        let mut speeds = [0.0; 4];
        mixer.speeds([af.weight_n(), 0.0, 0.0, 0.0], &mut speeds);
        let arm_s = cfg
            .detection_arm_s
            .unwrap_or((ARM_TIME_CONSTANTS * af.motor_time_constant_s()).max(10.0 * control_dt_s));
        Ok(Self {
            nominal,
            mixer,
            plans,
            detector: Detector::new(
                cfg.detection_threshold.unwrap_or(DEFAULT_DETECTION_THRESHOLD),
                cfg.detection_steps.unwrap_or(1),
                only,
            ),
            arm_s,
            failed_rotor: only,
            failure_time_s: cfg.failure_time_s,
            position: PositionLoop::new(1.0, MAX_AXIS_TILT_DEG.to_radians(), 1.0, capacity),
            command: speeds,
            speeds,
            initial_speeds: speeds,
            failed: None,
            telemetry: [0.0; 10],
            attitude_ref: [0.0; 3],
        })
    }

    /// The relaxed-hover plan for the loss of rotor `rotor` (0-based), if there is one.
    pub fn plan(&self, rotor: usize) -> Option<&Plan> {
        self.plans.get(rotor).and_then(Option::as_ref)
    }

    /// The rotor (0-based) the controller flies without, once it knows.
    pub fn flying_without(&self) -> Option<usize> {
        self.failed
    }

    /// Switches to the relaxed hover without `rotor` (0-based), if it has a plan for it.
    fn engage(&mut self, rotor: usize) {
        let Some(p) = self.plan(rotor) else {
            return;
        };
        let (bandwidth, window) = (p.position_bandwidth_rad_s, p.window);
        self.position.retune(bandwidth, window);
        self.failed = Some(rotor);
    }

    /// One step of the relaxed hover without `rotor`: the rotor speeds, rad/s.
    fn relaxed(&mut self, input: &ControlInput<'_>, rotor: usize) -> [f64; 4] {
        let af = input.airframe;
        let m = input.measurement;
        let mut out = self.command;
        let Some(plan) = self.plans.get(rotor).and_then(Option::as_ref) else {
            return out;
        };
        let s = &plan.schedule;
        let rotors: &RemainingRotors = s.model();
        let design = s.design();
        let r_bar = design.yaw_rate_rad_s();
        let omega = Vector3::from(m.gyro_rad_s);
        self.position.push(m.position_m, m.velocity_m_s);
        let settled = omega.z * r_bar.signum() >= outer::AVERAGING_FROM * r_bar.abs();
        let (p, v) = if settled {
            self.position.average()
        } else {
            (m.position_m, m.velocity_m_s)
        };
        let thrust = self
            .position
            .thrust_vector(p, v, input.reference, af.mass_kg, af.gravity_m_s2);
        let weight_along_axis = thrust.norm();
        let axis_world = thrust / weight_along_axis;
        let rot = frames::rotation_from_euler_zyx(m.euler_rad);
        let axis = rot.inverse() * axis_world;
        let reference = s.reference(omega.z, weight_along_axis);
        let gain = s.gain(omega.z);
        let x = State::from_column_slice(&[
            omega.x,
            omega.y,
            omega.z,
            axis.x,
            axis.y,
            self.speeds[rotors.index[0]],
            self.speeds[rotors.index[1]],
            self.speeds[rotors.index[2]],
        ]);
        let u = Speeds::from(reference.speeds_rad_s) - gain * (x - reference.state());
        for k in 0..NU {
            let i = rotors.index[k];
            // A non-finite command (a measurement that is) keeps the rotor's last one.
            if u[k].is_finite() {
                out[i] = u[k].clamp(rotors.min_speed_rad_s[k], rotors.max_speed_rad_s[k]);
            }
        }
        out[rotor] = af.rotors.get(rotor).map_or(0.0, |r| r.min_speed_rad_s);
        let tilt = design.tilt_rad();
        self.telemetry[3] = r_bar;
        self.telemetry[4] = design.spin_rate_rad_s();
        self.telemetry[5] = tilt;
        self.telemetry[6] = axis.angle(&reference.axis);
        self.telemetry[7] = weight_along_axis;
        self.telemetry[8] = reference.omega_rad_s.z;
        self.telemetry[9] = equilibrium::Equilibrium {
            omega_rad_s: reference.omega_rad_s,
            thrust_n: std::array::from_fn(|k| rotors.kf[k] * reference.speeds_rad_s[k].powi(2)),
        }
        .yaw_acceleration_rad_s2(rotors);
        // The attitude reference: the body turned (least) so that the reference axis lies along
        // the desired one, `R_ref n_ref = n_d = R n`, i.e. `R_ref = R A` with `A n_ref = n`.
        let align =
            nalgebra::Rotation3::rotation_between(&reference.axis, &axis).unwrap_or_else(nalgebra::Rotation3::identity);
        self.attitude_ref = frames::euler_zyx_from_rotation(&(rot * align));
        out
    }
}

/// The relaxed-hover plan for the loss of rotor `failed` (0-based).
fn plan(cfg: &RelaxedHoverConfig, af: &AirframeInfo, failed: usize, dt_s: f64) -> Result<Plan, RelaxedHoverError> {
    let rotors = RemainingRotors::new(af, failed)?;
    let sign = equilibrium::natural_spin_sign(af, failed);
    let design = match equilibrium::design(&rotors, sign, cfg.tilt_deg.map(f64::to_radians)) {
        Err(e @ RelaxedHoverError::NoEquilibrium { .. }) if cfg.best_effort == Some(true) => {
            equilibrium::creeping(&rotors, sign).ok_or(e)?
        }
        other => other?,
    };
    let schedule = Schedule::new(rotors, design, dt_s)?;
    let bandwidth = cfg
        .position_bandwidth_rad_s
        .unwrap_or(POSITION_BANDWIDTH_RATIO * schedule.attitude_rate_rad_s());
    let period = std::f64::consts::TAU / design.spin_rate_rad_s();
    Ok(Plan {
        position_bandwidth_rad_s: bandwidth,
        window: (period / dt_s).max(1.0),
        schedule,
    })
}

impl Controller for RelaxedHover {
    fn name(&self) -> &str {
        NAME
    }

    fn update(&mut self, input: &ControlInput<'_>) -> Result<Command, ControllerError> {
        let af = input.airframe;
        let omega = Vector3::from(input.measurement.gyro_rad_s);
        if self.failed.is_none() {
            let told = self
                .failure_time_s
                .zip(self.failed_rotor)
                .and_then(|(t, k)| (input.time_s >= t).then_some(k));
            let seen = self.detector.observe(af, omega, self.speeds, input.dt_s);
            let detected = if self.failure_time_s.is_some() {
                told
            } else {
                seen.filter(|_| input.time_s >= self.arm_s)
            };
            if let Some(k) = detected {
                self.engage(k);
            }
        }
        let command = match self.failed {
            Some(k) => self.relaxed(input, k),
            None => {
                let target = FlatTarget::of(input.reference, self.nominal.gains().feedforward);
                let wrench = self.nominal.track(input, &target);
                self.attitude_ref = self.nominal.attitude_reference().unwrap_or([0.0; 3]);
                let mut w = [0.0; 4];
                self.mixer.speeds(wrench, &mut w);
                w
            }
        };
        // The motor model: each speed follows its command with the rotor's time constant.
        for (k, r) in af.rotors.iter().enumerate().take(4) {
            let tau = r.time_constant_s;
            let alpha = if tau > 0.0 {
                1.0 - (-input.dt_s / tau).exp()
            } else {
                1.0
            };
            self.speeds[k] += alpha * (command[k] - self.speeds[k]);
        }
        self.command = command;
        self.telemetry[0] = f64::from(u8::from(self.failed.is_some()));
        self.telemetry[1] = self.failed.map_or(0.0, |k| (k + 1) as f64);
        self.telemetry[2] = self.detector.estimate();
        Ok(Command::RotorSpeeds(command.to_vec()))
    }

    fn reset(&mut self) {
        self.nominal.reset();
        self.detector.reset();
        self.position.reset();
        self.failed = None;
        self.speeds = self.initial_speeds;
        self.command = self.initial_speeds;
        self.telemetry = [0.0; 10];
        self.attitude_ref = [0.0; 3];
    }

    fn telemetry_names(&self) -> Vec<String> {
        TELEMETRY.iter().map(|s| s.to_string()).collect()
    }

    fn write_telemetry(&self, out: &mut [f64]) {
        out[..TELEMETRY.len()].copy_from_slice(&self.telemetry);
    }

    fn attitude_reference(&self) -> Option<[f64; 3]> {
        Some(self.attitude_ref)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{self, CONTROL_DT, RigidBody, SUBSTEPS, hover_at, wrench_of_speeds};

    /// One control step of a test flight: time, body, whether the controller flies without a
    /// rotor.
    struct Step {
        t: f64,
        body: RigidBody,
        relaxed: bool,
    }

    /// Hovers at 2 m on the test plant ([`testing::RigidBody`]); from `fail_s` on, rotor
    /// `lost` (0-based) makes neither thrust nor torque.
    fn fly_losing(c: &mut RelaxedHover, af: &AirframeInfo, lost: usize, fail_s: f64, duration_s: f64) -> Vec<Step> {
        let mut broken = af.clone();
        broken.rotors[lost].thrust_coeff_n_s2 = 0.0;
        broken.rotors[lost].torque_coeff_nm_s2 = 0.0;
        let reference = hover_at([0.0, 0.0, 2.0]);
        let mut body = RigidBody::at_rest([0.0, 0.0, 2.0], [0.0; 3]);
        let mut out = Vec::new();
        let steps = (duration_s / CONTROL_DT).round() as u64;
        for k in 0..steps {
            let t = k as f64 * CONTROL_DT;
            let m = body.measure();
            let input = ControlInput {
                time_s: t,
                step: k,
                dt_s: CONTROL_DT,
                measurement: &m,
                reference: &reference,
                airframe: af,
                applied_wrench: body.applied,
                cameras: &[],
            };
            let Ok(Command::RotorSpeeds(w)) = c.update(&input) else {
                panic!("t = {t}: not rotor speeds");
            };
            assert!(w.iter().all(|v| v.is_finite()), "t = {t}: {w:?}");
            out.push(Step {
                t,
                body: body.clone(),
                relaxed: c.flying_without().is_some(),
            });
            let h = CONTROL_DT / SUBSTEPS as f64;
            for s in 0..SUBSTEPS {
                let plant = if t + s as f64 * h >= fail_s { &broken } else { af };
                body.step(wrench_of_speeds(plant, &w), plant, h);
            }
        }
        out
    }

    /// On the test plant (rigid body, thrust and torque of the rotors' allocation columns, the
    /// wrench lagged by the motor time constant tau, 0.5 ms steps) the loss of each rotor of cf2x
    /// and x_quad is detected once half of it shows (the plant lags the lost wrench too: after
    /// tau ln 2, within a control step), the vehicle recovers (within 5 cm of the setpoint over
    /// the last second; the transient is harsher than on the rigid plant, whose rotor loses its
    /// thrust at once and whose lag is on the speed, so the 0.5 m bound is the integration
    /// test's), and its yaw rate settles at the design's: within the body's rotation per
    /// integration step, `Omega_bar h` (the plant's explicit Euler step).
    #[test]
    fn flies_on_after_the_loss_of_any_rotor_on_the_test_plant() {
        for (name, af) in testing::x_airframes() {
            for lost in 0..4 {
                let mut c =
                    RelaxedHover::new(&Default::default(), &Default::default(), &af, CONTROL_DT).expect("builds");
                let design = *c.plan(lost).expect("plan").schedule.design();
                let run = fly_losing(&mut c, &af, lost, 1.0, 8.0);
                let first = run.iter().find(|s| s.relaxed).expect("detected");
                assert_eq!(c.flying_without(), Some(lost), "{name}");
                let due = 1.0 + af.motor_time_constant_s() * std::f64::consts::LN_2 + CONTROL_DT;
                assert!(
                    first.t > 1.0 && first.t <= due + 1e-9,
                    "{name} {lost}: detected at {}",
                    first.t
                );
                let err_after = |t0: f64| {
                    run.iter()
                        .filter(|s| s.t >= t0)
                        .map(|s| (s.body.p - Vector3::new(0.0, 0.0, 2.0)).norm())
                        .fold(0.0, f64::max)
                };
                let (err, last) = (err_after(1.0), err_after(7.0));
                let settled: Vec<f64> = run.iter().filter(|s| s.t >= 6.0).map(|s| s.body.w.z).collect();
                let r = settled.iter().sum::<f64>() / settled.len() as f64;
                let dev = r / design.yaw_rate_rad_s() - 1.0;
                let tol = design.spin_rate_rad_s() * CONTROL_DT / SUBSTEPS as f64;
                eprintln!(
                    "{name}, rotor {} lost: max error {err:.3} m, {last:.4} m over the last second, r = {r:.3} rad/s, \
                     r_bar = {:.3} ({:+.3} %, tolerance {:.3} %)",
                    lost + 1,
                    design.yaw_rate_rad_s(),
                    100.0 * dev,
                    100.0 * tol
                );
                assert!(err < 2.0 && last < 0.05, "{name} {lost}: {err} m, {last} m");
                assert!(dev.abs() < tol, "{name} {lost}: {dev}");
            }
        }
    }

    /// Told the rotor and the time, it switches then; before, it flies as `geometric`.
    #[test]
    fn switches_when_told() {
        let af = testing::x_quad();
        let cfg = RelaxedHoverConfig {
            failed_rotor: Some(2),
            failure_time_s: Some(0.5),
            ..Default::default()
        };
        let mut c = RelaxedHover::new(&cfg, &Default::default(), &af, CONTROL_DT).expect("builds");
        assert!(c.plan(0).is_none() && c.plan(1).is_some());
        let run = fly_losing(&mut c, &af, 1, 0.5, 1.0);
        let first = run.iter().find(|s| s.relaxed).expect("switched");
        assert!((first.t - 0.5).abs() < 1e-9, "{}", first.t);
    }

    #[test]
    fn rejects_what_it_cannot_fly() {
        let af = testing::x_quad();
        let build = |cfg: RelaxedHoverConfig| {
            RelaxedHover::new(&cfg, &Default::default(), &af, CONTROL_DT)
                .expect_err("rejected")
                .to_string()
        };
        let e = build(RelaxedHoverConfig {
            failure_time_s: Some(1.0),
            ..Default::default()
        });
        assert!(
            e.contains("relaxed_hover.failure_time_s") && e.contains("failed_rotor"),
            "{e}"
        );
        let e = build(RelaxedHoverConfig {
            failed_rotor: Some(5),
            ..Default::default()
        });
        assert!(e.contains("relaxed_hover.failed_rotor"), "{e}");
        let e = build(RelaxedHoverConfig {
            tilt_deg: Some(75.0),
            ..Default::default()
        });
        assert!(e.contains("relaxed_hover.tilt_deg"), "{e}");
        // The paper's airframe: no relaxed hover, and the reason with its numbers.
        let e = RelaxedHover::new(
            &Default::default(),
            &Default::default(),
            &AirframeInfo::paper(),
            CONTROL_DT,
        )
        .expect_err("rejected")
        .to_string();
        assert!(e.contains("no relaxed hover") && e.contains("3.62500 N"), "{e}");
        // A hexarotor is not a quadrotor.
        let mut hex = testing::x_quad();
        hex.rotors.extend(hex.rotors[..2].to_vec());
        assert!(RelaxedHover::new(&Default::default(), &Default::default(), &hex, CONTROL_DT).is_err());
    }
}
