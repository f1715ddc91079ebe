//! Cascade PID controller `pid`, with gains in acceleration units scaled by the airframe.
//!
//! Every loop commands an acceleration (m/s^2 or rad/s^2). Only the last step multiplies by the
//! airframe's mass and inertia ([`AirframeInfo`]), so one set of gains flies a 27 g Crazyflie
//! and a kilogram-class quad alike. Per control step:
//!
//! 1. position: the cascade of eq. (38) for x and y,
//!    `Delta = kp_out (x_d - x) - x_dot`, `a = kp_in Delta + ki_in int(Delta) + kd_in Delta_dot`,
//!    and the altitude PID `a_z = kp (z_d - z) + ki int(z_d - z) - kd z_dot`; the horizontal
//!    acceleration is clamped to the tilt limit, `|a_h| <= (g + a_z) sin(max_tilt)`;
//! 2. thrust: `U1 = m (g + a_z) / (cos(phi) cos(theta))` (cosine product at least 0.5), clamped
//!    into `[u1_min_n, u1_max_n]`;
//! 3. attitude reference: eq. (39) ([`attitude_reference`]) with the thrust `m (g + a_z)` and
//!    the measured yaw; the yaw reference is the setpoint's;
//! 4. attitude: P on the angle errors (yaw wrapped to [-pi, pi]) gives Euler-rate setpoints,
//!    mapped to body rates and clamped to `max_rate_rad_s`;
//! 5. rate: PID on the body-rate errors gives `alpha` (rad/s^2), and the torque is
//!    `I alpha + omega x (I omega)` (I diagonal), clamped into `u2..u4_max_nm`.
//!
//! Feed-forward (`feedforward = true`, the default): with the reference velocity `v_d`,
//! acceleration `a_d` and yaw rate `r_d` of a trajectory, step 1 becomes
//! `Delta = kp_out (x_d - x) + v_d - x_dot`, `a = kp_in Delta + ki_in int(Delta) + kd_in
//! Delta_dot + a_d`, and `a_z = kp (z_d - z) + ki int(z_d - z) + kd (v_d,z - z_dot) + a_d,z`;
//! step 4 adds `r_d` to the yaw Euler-rate setpoint. The tracking error then obeys the
//! homogeneous loop (driven only by the inner loops' lag) instead of lagging the reference.
//! The reference jerk is not used. Zero derivatives (steps) leave every command bit-identical.
//!
//! The integrals use conditional anti-windup (they stop while their output is saturated in the
//! direction their error pushes); the altitude integral also stops while `|z_dot|` exceeds
//! `integral_max_speed_m_s`.

mod config;

pub use config::{AltitudePidConfig, AttitudePConfig, PidConfig, RatePidConfig};

use crate::check;
use crate::controller::Controller;
use crate::error::ControllerError;
use crate::filter::DirtyDerivative;
use crate::frames;
use crate::frames::wrap_pi;
use crate::paper::position::attitude_reference;
use crate::types::{AirframeInfo, Command, ControlInput, Reference};

/// Telemetry of the PID controller, with units.
const TELEMETRY: [&str; 12] = [
    "roll_d[rad]",
    "pitch_d[rad]",
    "yaw_d[rad]",
    "p_d[rad/s]",
    "q_d[rad/s]",
    "r_d[rad/s]",
    "a_x_cmd[m/s^2]",
    "a_y_cmd[m/s^2]",
    "a_z_cmd[m/s^2]",
    "alpha_p_cmd[rad/s^2]",
    "alpha_q_cmd[rad/s^2]",
    "alpha_r_cmd[rad/s^2]",
];

/// Smallest collective acceleration `g + a_z`, as a fraction of g: keeps the thrust of eq. (39)
/// positive however large `altitude.max_accel_m_s2` is.
const MIN_COLLECTIVE_FRACTION: f64 = 0.1;

/// Smallest `cos(phi) cos(theta)` the thrust compensation divides by.
const MIN_TILT_COSINE: f64 = 0.5;

/// `x + term` when feed-forward is on and the term is non-zero, else `x` unchanged (so that a
/// reference without derivatives gives bit-identical commands, signed zeros included).
fn plus(x: f64, feedforward: bool, term: f64) -> f64 {
    if feedforward && term != 0.0 { x + term } else { x }
}

/// Conditional anti-windup: integrate unless the output is saturated (`excess` = raw - clamped
/// output, non-zero) and the error `err` pushes further into the saturation.
fn may_integrate(excess: f64, err: f64) -> bool {
    excess == 0.0 || excess.signum() != err.signum()
}

/// Checks that an airframe can be flown by the PID controller (positive mass, inertia and
/// gravity, a non-empty thrust range).
pub fn check_airframe(af: &AirframeInfo) -> Result<(), ControllerError> {
    let fail = |reason: String| ControllerError::Failed {
        name: "pid".into(),
        reason,
    };
    let physical = check::positive("mass_kg", af.mass_kg)
        .and_then(|()| check::positive3("inertia_kg_m2", &af.inertia_kg_m2))
        .and_then(|()| check::positive("gravity_m_s2", af.gravity_m_s2));
    if physical.is_err() {
        return Err(fail(format!(
            "needs positive finite mass, inertia and gravity, got m = {} kg, I = {:?} kg m^2, g = {} m/s^2",
            af.mass_kg, af.inertia_kg_m2, af.gravity_m_s2
        )));
    }
    let l = &af.limits;
    if !(l.u1_max_n > l.u1_min_n && l.u2_max_nm >= 0.0 && l.u3_max_nm >= 0.0 && l.u4_max_nm >= 0.0) {
        return Err(fail(format!(
            "needs u1_min_n < u1_max_n and non-negative torque limits, got {l:?}"
        )));
    }
    Ok(())
}

/// The cascade PID controller (registry name `pid`).
#[derive(Debug, Clone)]
pub struct CascadePid {
    cfg: PidConfig,
    /// int(Delta) of the horizontal cascade, m.
    pos_integral: [f64; 2],
    pos_delta_rate: [DirtyDerivative; 2],
    /// int(z_d - z), m s.
    z_integral: f64,
    /// int(omega_d - omega), rad.
    rate_integral: [f64; 3],
    rate_error_rate: [DirtyDerivative; 3],
    attitude_ref: [f64; 3],
    rate_ref: [f64; 3],
    accel_cmd: [f64; 3],
    alpha_cmd: [f64; 3],
}

impl CascadePid {
    /// Builds the controller from a validated configuration.
    pub fn new(cfg: &PidConfig) -> Self {
        let p = cfg;
        let pos_dd = DirtyDerivative::new(p.position.derivative_tau_s);
        let rate_dd = DirtyDerivative::new(p.rate.derivative_tau_s);
        Self {
            cfg: p.clone(),
            pos_integral: [0.0; 2],
            pos_delta_rate: [pos_dd; 2],
            z_integral: 0.0,
            rate_integral: [0.0; 3],
            rate_error_rate: [rate_dd; 3],
            attitude_ref: [0.0; 3],
            rate_ref: [0.0; 3],
            accel_cmd: [0.0; 3],
            alpha_cmd: [0.0; 3],
        }
    }

    /// Vertical acceleration command (m/s^2) and its excess over the clamp, with the
    /// reference's vertical velocity and acceleration as feed-forward.
    fn altitude(&self, e_z: f64, vz: f64, reference: &Reference, g: f64) -> (f64, f64) {
        let a = &self.cfg.altitude;
        let ff = self.cfg.feedforward;
        let raw = a.kp * e_z + a.ki * self.z_integral - a.kd * vz;
        let raw = plus(raw, ff, a.kd * reference.velocity_m_s[2]);
        let raw = plus(raw, ff, reference.acceleration_m_s2[2]);
        let lo = (-a.max_accel_m_s2).max((MIN_COLLECTIVE_FRACTION - 1.0) * g);
        let a_z = raw.clamp(lo, a.max_accel_m_s2);
        (a_z, raw - a_z)
    }

    /// Horizontal acceleration command (x, y), m/s^2, within `a_h_max`, with the Delta of each
    /// axis and the excess of the raw command over the clamped one.
    fn horizontal(&mut self, input: &ControlInput<'_>, a_h_max: f64) -> ([f64; 2], [f64; 2], [f64; 2]) {
        let p = &self.cfg.position;
        let (m, r) = (input.measurement, input.reference);
        let mut raw = [0.0; 2];
        let mut delta = [0.0; 2];
        for k in 0..2 {
            let ff = self.cfg.feedforward;
            delta[k] = p.kp_out[k] * (r.position_m[k] - m.position_m[k]) - m.velocity_m_s[k];
            delta[k] = plus(delta[k], ff, r.velocity_m_s[k]);
            let d_delta = if p.kd_in[k] != 0.0 {
                self.pos_delta_rate[k].update(delta[k], input.dt_s)
            } else {
                0.0
            };
            raw[k] = p.kp_in[k] * delta[k] + p.ki_in[k] * self.pos_integral[k] + p.kd_in[k] * d_delta;
            raw[k] = plus(raw[k], ff, r.acceleration_m_s2[k]);
        }
        let mut acc = raw.map(|a| a.clamp(-p.max_accel_m_s2, p.max_accel_m_s2));
        let norm = acc[0].hypot(acc[1]);
        if norm > a_h_max {
            let s = a_h_max / norm;
            acc = acc.map(|a| a * s);
        }
        (acc, delta, [raw[0] - acc[0], raw[1] - acc[1]])
    }

    fn law(&mut self, input: &ControlInput<'_>) -> Result<[f64; 4], ControllerError> {
        let dt = input.dt_s;
        if !(dt.is_finite() && dt > 0.0) {
            return Err(ControllerError::Failed {
                name: "pid".into(),
                reason: format!("needs a positive control step, got dt = {dt} s"),
            });
        }
        let af = input.airframe;
        let meas = input.measurement;
        let reference = input.reference;
        let (g, mass, inertia) = (af.gravity_m_s2, af.mass_kg, af.inertia_kg_m2);
        let [phi, theta, psi] = meas.euler_rad;

        // 1. Altitude and horizontal accelerations.
        let e_z = reference.position_m[2] - meas.position_m[2];
        let vz = meas.velocity_m_s[2];
        let (a_z, z_excess) = self.altitude(e_z, vz, reference, g);
        let collective = g + a_z;
        let a_h_max = collective * self.cfg.max_tilt_deg.to_radians().sin();
        let ([a_x, a_y], delta, pos_excess) = self.horizontal(input, a_h_max);

        // 2. Thrust, compensated for the tilt.
        let thrust_ref = mass * collective;
        let cos_tilt = frames::cos_tilt_zyx(phi, theta).max(MIN_TILT_COSINE);
        let u1_raw = thrust_ref / cos_tilt;
        let u1 = u1_raw.clamp(af.limits.u1_min_n, af.limits.u1_max_n);

        // 3. Attitude reference, eq. (39).
        let (phi_d, theta_d) = attitude_reference(a_x, a_y, psi, thrust_ref, mass);
        let psi_d = reference.yaw_rad;

        // 4. Attitude P -> Euler-rate setpoints -> body-rate setpoints (Z-Y-X kinematics).
        let kp_att = self.cfg.attitude.kp;
        let e_att = [phi_d - phi, theta_d - theta, wrap_pi(psi_d - psi)];
        let [dphi, dtheta, dpsi] = std::array::from_fn(|i| kp_att[i] * e_att[i]);
        let dpsi = plus(dpsi, self.cfg.feedforward, reference.yaw_rate_rad_s);
        let body = frames::euler_rates_to_body(meas.euler_rad, [dphi, dtheta, dpsi]);
        let max_rate = self.cfg.attitude.max_rate_rad_s;
        let omega_d: [f64; 3] = std::array::from_fn(|i| body[i].clamp(-max_rate[i], max_rate[i]));

        // 5. Rate PID -> angular acceleration -> torque with the gyroscopic term.
        let rc = &self.cfg.rate;
        let w = meas.gyro_rad_s;
        let e_rate: [f64; 3] = std::array::from_fn(|i| omega_d[i] - w[i]);
        let mut alpha = [0.0; 3];
        for i in 0..3 {
            let d = if rc.kd[i] != 0.0 {
                self.rate_error_rate[i].update(e_rate[i], dt)
            } else {
                0.0
            };
            alpha[i] = rc.kp[i] * e_rate[i] + rc.ki[i] * self.rate_integral[i] + rc.kd[i] * d;
        }
        let iw = [inertia[0] * w[0], inertia[1] * w[1], inertia[2] * w[2]];
        let gyro = [
            w[1] * iw[2] - w[2] * iw[1],
            w[2] * iw[0] - w[0] * iw[2],
            w[0] * iw[1] - w[1] * iw[0],
        ];
        let torque_raw: [f64; 3] = std::array::from_fn(|i| inertia[i] * alpha[i] + gyro[i]);
        let wrench = af.limits.saturate([u1, torque_raw[0], torque_raw[1], torque_raw[2]]);

        // Integrals, with conditional anti-windup.
        for k in 0..2 {
            if may_integrate(pos_excess[k], delta[k]) {
                self.pos_integral[k] += dt * delta[k];
            }
        }
        let thrust_excess = u1_raw - u1;
        let z_blocked = !may_integrate(z_excess, e_z) || !may_integrate(thrust_excess, e_z);
        if !z_blocked && vz.abs() <= self.cfg.altitude.integral_max_speed_m_s {
            self.z_integral += dt * e_z;
        }
        for i in 0..3 {
            if may_integrate(torque_raw[i] - wrench[i + 1], e_rate[i]) {
                self.rate_integral[i] += dt * e_rate[i];
            }
        }

        self.attitude_ref = [phi_d, theta_d, psi_d];
        self.rate_ref = omega_d;
        self.accel_cmd = [a_x, a_y, a_z];
        self.alpha_cmd = alpha;
        Ok(wrench)
    }
}

impl Controller for CascadePid {
    fn name(&self) -> &str {
        "pid"
    }

    fn update(&mut self, input: &ControlInput<'_>) -> Result<Command, ControllerError> {
        Ok(Command::Wrench(self.law(input)?))
    }

    fn reset(&mut self) {
        self.pos_integral = [0.0; 2];
        self.z_integral = 0.0;
        self.rate_integral = [0.0; 3];
        for f in self.pos_delta_rate.iter_mut() {
            f.reset();
        }
        for f in self.rate_error_rate.iter_mut() {
            f.reset();
        }
        self.attitude_ref = [0.0; 3];
        self.rate_ref = [0.0; 3];
        self.accel_cmd = [0.0; 3];
        self.alpha_cmd = [0.0; 3];
    }

    fn telemetry_names(&self) -> Vec<String> {
        TELEMETRY.iter().map(|s| s.to_string()).collect()
    }

    fn write_telemetry(&self, out: &mut [f64]) {
        out[0..3].copy_from_slice(&self.attitude_ref);
        out[3..6].copy_from_slice(&self.rate_ref);
        out[6..9].copy_from_slice(&self.accel_cmd);
        out[9..12].copy_from_slice(&self.alpha_cmd);
    }

    fn attitude_reference(&self) -> Option<[f64; 3]> {
        Some(self.attitude_ref)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    // The shared test plant; its motor lag is zero on these airframes (ideal rotors), so it
    // applies each wrench exactly, as these tests assume.
    use crate::testing::{CONTROL_DT, RigidBody, SUBSTEPS, crazyflie, kilo_quad};
    use crate::types::{InputLimits, Measurement, Reference};
    use nalgebra::Vector3;

    #[derive(Debug, Clone)]
    struct Sample {
        t: f64,
        body: RigidBody,
        u: [f64; 4],
        /// The command before saturation.
        raw: [f64; 4],
    }

    fn wrench_of(c: &mut CascadePid, input: &ControlInput<'_>) -> [f64; 4] {
        let Command::Wrench(u) = c.update(input).expect("command") else {
            panic!("wrench expected")
        };
        u
    }

    /// `af` with limits no command reaches.
    fn unbounded(af: &AirframeInfo) -> AirframeInfo {
        let big = 1e12;
        AirframeInfo {
            limits: InputLimits {
                u1_min_n: -big,
                u1_max_n: big,
                u2_max_nm: big,
                u3_max_nm: big,
                u4_max_nm: big,
            },
            ..af.clone()
        }
    }

    /// Whether the command of some step exceeded the limits on input `i` (so the clamp acted).
    fn clamped(run: &[Sample], i: usize) -> bool {
        run.iter().any(|s| s.raw[i] != s.u[i])
    }

    /// Flies the default `pid` controller on `af` from `start` towards `reference` for
    /// `duration_s`; checks every command against the airframe's limits.
    fn fly(af: &AirframeInfo, start: RigidBody, reference: Reference, duration_s: f64) -> Vec<Sample> {
        fly_mismatched(af, af, start, reference, duration_s)
    }

    /// As [`fly`], with the controller told `af` while the body has the constants of `plant`.
    fn fly_mismatched(
        af: &AirframeInfo,
        plant: &AirframeInfo,
        start: RigidBody,
        reference: Reference,
        duration_s: f64,
    ) -> Vec<Sample> {
        let mut c = CascadePid::new(&PidConfig::default());
        let mut body = start;
        let steps = (duration_s / CONTROL_DT).round() as u64;
        let mut out = Vec::with_capacity(steps as usize);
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
                applied_wrench: None,
                cameras: &[],
            };
            // The same step of a copy with unbounded limits gives the unsaturated command
            // (the limits enter the law only through the final clamp and its anti-windup,
            // which acts on later steps).
            let raw = wrench_of(
                &mut c.clone(),
                &ControlInput {
                    airframe: &unbounded(af),
                    ..input
                },
            );
            let u = wrench_of(&mut c, &input);
            assert!(
                u == af.limits.saturate(raw) && u.iter().all(|v| v.is_finite()),
                "t = {t}: applied {u:?} is not the clamp of the command {raw:?}"
            );
            out.push(Sample {
                t,
                body: body.clone(),
                u,
                raw,
            });
            for _ in 0..SUBSTEPS {
                body.step(u, plant, CONTROL_DT / SUBSTEPS as f64);
            }
        }
        out
    }

    fn after(run: &[Sample], t0: f64) -> impl Iterator<Item = &Sample> {
        run.iter().filter(move |s| s.t >= t0)
    }

    fn max_after(run: &[Sample], t0: f64, f: impl Fn(&Sample) -> f64) -> f64 {
        after(run, t0).map(f).fold(0.0, f64::max)
    }

    fn airframes() -> [(&'static str, AirframeInfo); 2] {
        [("crazyflie", crazyflie()), ("1 kg quad", kilo_quad())]
    }

    fn hover_at(p: [f64; 3]) -> Reference {
        Reference {
            position_m: p,
            yaw_rad: 0.0,
            ..Default::default()
        }
    }

    /// Take-off from rest at the origin (tilted 3 deg and yawed 0.2 rad) to a 1 m hover, same
    /// gains on both airframes: settled after 8 s.
    #[test]
    fn takeoff_to_hover_settles_on_both_airframes() {
        for (name, af) in airframes() {
            let start = RigidBody::at_rest([0.0; 3], [0.05, -0.03, 0.2]);
            let run = fly(&af, start, hover_at([0.0, 0.0, 1.0]), 10.0);
            let z_err = max_after(&run, 8.0, |s| (s.body.p.z - 1.0).abs());
            let drift = max_after(&run, 8.0, |s| s.body.p.x.hypot(s.body.p.y));
            let tilt = max_after(&run, 8.0, |s| s.body.tilt().to_degrees());
            let yaw = max_after(&run, 8.0, |s| s.body.measure().euler_rad[2].abs());
            let u1 = max_after(&run, 8.0, |s| (s.u[0] / af.weight_n() - 1.0).abs());
            let overshoot = run.iter().map(|s| s.body.p.z).fold(f64::MIN, f64::max) - 1.0;
            eprintln!(
                "{name}: after 8 s |z-1| <= {z_err:.2e} m, drift <= {drift:.2e} m, tilt <= {tilt:.2e} deg, \
                 |yaw| <= {yaw:.2e} rad, |U1/mg-1| <= {u1:.2e}; z overshoot {overshoot:.3} m"
            );
            assert!(z_err < 0.01, "{name}: |z - 1| = {z_err}");
            assert!(drift < 0.01, "{name}: drift {drift}");
            assert!(tilt < 1.0, "{name}: tilt {tilt} deg");
            assert!(yaw < 0.01, "{name}: yaw {yaw}");
            assert!(u1 < 0.005, "{name}: U1/mg - 1 = {u1}");
            // The speed-gated altitude integral does not charge during the climb (ungated, the
            // same gains overshoot by 0.24 m and are still 9 mm off after 8 s).
            assert!(overshoot < 0.05, "{name}: z overshoot {overshoot}");
        }
    }

    /// Released tumbling (body rates of 20, -15 and 8 rad/s), the torque commands exceed the
    /// limits: `fly` checks at every step that the applied wrench is their clamp.
    #[test]
    fn a_tumble_drives_the_torque_commands_into_their_clamp() {
        for (name, af) in airframes() {
            let mut start = RigidBody::at_rest([0.0, 0.0, 1.0], [0.0; 3]);
            start.w = Vector3::new(20.0, -15.0, 8.0);
            let run = fly(&af, start, hover_at([0.0, 0.0, 1.0]), 1.0);
            assert!(
                clamped(&run, 1) && clamped(&run, 2),
                "{name}: the roll and pitch torques never reached their limits"
            );
        }
    }

    /// The body is 10 % heavier (mass and inertia) than the controller believes: the altitude
    /// integral removes the offset (without it, z would sag by 0.1 g / kp = 0.25 m).
    #[test]
    fn altitude_integral_removes_a_mass_error() {
        for (name, af) in airframes() {
            let mut plant = af.clone();
            plant.mass_kg *= 1.1;
            plant.inertia_kg_m2 = plant.inertia_kg_m2.map(|i| 1.1 * i);
            let start = RigidBody::at_rest([0.0; 3], [0.0; 3]);
            let run = fly_mismatched(&af, &plant, start, hover_at([0.0, 0.0, 1.0]), 14.0);
            let z_err = max_after(&run, 10.0, |s| (s.body.p.z - 1.0).abs());
            let u1 = max_after(&run, 10.0, |s| (s.u[0] / plant.weight_n() - 1.0).abs());
            eprintln!("{name}: +10 % mass: after 10 s |z-1| <= {z_err:.2e} m, |U1/(m g)-1| <= {u1:.2e}");
            assert!(z_err < 0.01, "{name}: |z - 1| = {z_err}");
        }
    }

    /// A 1 m step in x from hover is tracked within 5 cm after 6 s, overshoot below 20 %.
    #[test]
    fn x_step_at_hover_is_tracked() {
        for (name, af) in airframes() {
            let start = RigidBody::at_rest([0.0, 0.0, 1.0], [0.0; 3]);
            let run = fly(&af, start, hover_at([1.0, 0.0, 1.0]), 8.0);
            let err = max_after(&run, 6.0, |s| (s.body.p.x - 1.0).abs());
            let overshoot = run.iter().map(|s| s.body.p.x).fold(f64::MIN, f64::max) - 1.0;
            let z_dev = max_after(&run, 0.0, |s| (s.body.p.z - 1.0).abs());
            let rise = run.iter().find(|s| s.body.p.x >= 0.9).map_or(f64::NAN, |s| s.t);
            eprintln!(
                "{name}: x step: 90 % at {rise:.2} s, overshoot {:.2} %, |x-1| <= {err:.2e} m after 6 s, \
                 |z-1| <= {z_dev:.2e} m",
                100.0 * overshoot
            );
            assert!(err < 0.05, "{name}: |x - 1| = {err} after 6 s");
            assert!(overshoot < 0.2, "{name}: overshoot {overshoot}");
            assert!(z_dev < 0.05, "{name}: altitude deviation {z_dev}");
        }
    }

    /// A 0.5 rad yaw step at hover settles within 0.02 rad after 4 s.
    #[test]
    fn yaw_step_at_hover_settles() {
        for (name, af) in airframes() {
            let start = RigidBody::at_rest([0.0, 0.0, 1.0], [0.0; 3]);
            let reference = Reference {
                position_m: [0.0, 0.0, 1.0],
                yaw_rad: 0.5,
                ..Default::default()
            };
            let run = fly(&af, start, reference, 6.0);
            let yaw = |s: &Sample| s.body.measure().euler_rad[2];
            let err = max_after(&run, 4.0, |s| (yaw(s) - 0.5).abs());
            let overshoot = run.iter().map(yaw).fold(f64::MIN, f64::max) - 0.5;
            let settle = run
                .iter()
                .rev()
                .find(|s| (yaw(s) - 0.5).abs() >= 0.02)
                .map_or(0.0, |s| s.t);
            eprintln!(
                "{name}: yaw step: within 0.02 rad from {settle:.2} s, overshoot {overshoot:.3} rad, \
                 |yaw-0.5| <= {err:.2e} rad after 4 s"
            );
            assert!(err < 0.02, "{name}: |yaw - 0.5| = {err} after 4 s");
        }
    }

    /// The same state on two airframes gives the same accelerations: the command scales with the
    /// mass and the inertia, not with fixed gains in newtons.
    #[test]
    fn command_scales_with_mass_and_inertia() {
        let m = Measurement {
            position_m: [0.1, -0.2, 0.7],
            velocity_m_s: [0.05, 0.02, -0.1],
            euler_rad: [0.01, -0.02, 0.1],
            gyro_rad_s: [0.0; 3],
            accel_m_s2: [0.0; 3],
        };
        let reference = hover_at([0.0, 0.0, 1.0]);
        let per_unit = |af: &AirframeInfo| {
            let input = ControlInput {
                time_s: 0.0,
                step: 0,
                dt_s: CONTROL_DT,
                measurement: &m,
                reference: &reference,
                airframe: af,
                applied_wrench: None,
                cameras: &[],
            };
            let Ok(Command::Wrench(u)) = CascadePid::new(&PidConfig::default()).update(&input) else {
                panic!("wrench expected")
            };
            let i = af.inertia_kg_m2;
            [u[0] / af.mass_kg, u[1] / i[0], u[2] / i[1], u[3] / i[2]]
        };
        let (a, b) = (per_unit(&crazyflie()), per_unit(&kilo_quad()));
        for k in 0..4 {
            assert!(a[k] != 0.0 && (a[k] - b[k]).abs() < 1e-9 * a[k].abs(), "{a:?} {b:?}");
        }
    }

    /// However far the setpoint, the attitude reference stays within the tilt limit.
    #[test]
    fn attitude_reference_respects_the_tilt_limit() {
        let af = kilo_quad();
        let mut c = CascadePid::new(&PidConfig::default());
        for (k, target) in [[100.0, 0.0], [-50.0, 80.0], [3.0, -200.0]].into_iter().enumerate() {
            let m = Measurement {
                euler_rad: [0.0, 0.0, 0.4],
                position_m: [0.0, 0.0, 1.0],
                ..Default::default()
            };
            let reference = hover_at([target[0], target[1], 3.0]);
            let input = ControlInput {
                time_s: 0.0,
                step: k as u64,
                dt_s: CONTROL_DT,
                measurement: &m,
                reference: &reference,
                airframe: &af,
                applied_wrench: None,
                cameras: &[],
            };
            c.update(&input).expect("command");
            let [roll, pitch, _] = c.attitude_reference().expect("cascade");
            let tilt = frames::cos_tilt_zyx(roll, pitch).acos().to_degrees();
            assert!(tilt > 29.9 && tilt <= 30.0 + 1e-9, "{target:?}: tilt {tilt} deg");
        }
    }

    /// Every gain non-zero, so that every integral and filter carries state.
    fn busy_config() -> PidConfig {
        let mut cfg = PidConfig::default();
        cfg.position.ki_in = [0.3; 2];
        cfg.position.kd_in = [0.1; 2];
        cfg.rate.kd = [0.05; 3];
        cfg
    }

    fn commands(c: &mut CascadePid, steps: u64) -> Vec<Command> {
        let af = crazyflie();
        let reference = Reference {
            position_m: [1.0, -0.5, 1.0],
            yaw_rad: 0.3,
            ..Default::default()
        };
        (0..steps)
            .map(|k| {
                let t = k as f64 * CONTROL_DT;
                let m = Measurement {
                    position_m: [0.1 * t, 0.0, 0.2 * t],
                    velocity_m_s: [0.1, 0.0, 0.02],
                    euler_rad: [0.02 * (3.0 * t).sin(), -0.01, 0.1],
                    gyro_rad_s: [0.1 * (7.0 * t).sin(), 0.05, 0.02],
                    accel_m_s2: [0.0; 3],
                };
                let input = ControlInput {
                    time_s: t,
                    step: k,
                    dt_s: CONTROL_DT,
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

    /// A reference without derivatives gives bit-identical commands with or without
    /// feed-forward.
    #[test]
    fn feedforward_changes_nothing_without_derivatives() {
        let on = busy_config();
        let mut off = busy_config();
        off.feedforward = false;
        assert_eq!(
            commands(&mut CascadePid::new(&on), 400),
            commands(&mut CascadePid::new(&off), 400)
        );
    }

    /// With feed-forward the commanded acceleration is the reference's when the vehicle is on
    /// the reference (position and velocity errors zero), whatever the airframe; without, the
    /// loops brake the reference velocity.
    #[test]
    fn on_the_reference_the_command_is_the_reference_acceleration() {
        for (name, af) in airframes() {
            let reference = Reference {
                position_m: [1.0, 2.0, 1.0],
                velocity_m_s: [0.5, -0.3, 0.2],
                acceleration_m_s2: [0.4, -0.6, 0.3],
                yaw_rate_rad_s: 0.2,
                ..Default::default()
            };
            let m = Measurement {
                position_m: reference.position_m,
                velocity_m_s: reference.velocity_m_s,
                ..Default::default()
            };
            for ff in [true, false] {
                let cfg = PidConfig {
                    feedforward: ff,
                    ..PidConfig::default()
                };
                let mut c = CascadePid::new(&cfg);
                let input = ControlInput {
                    time_s: 0.0,
                    step: 0,
                    dt_s: CONTROL_DT,
                    measurement: &m,
                    reference: &reference,
                    airframe: &af,
                    applied_wrench: None,
                    cameras: &[],
                };
                c.update(&input).expect("command");
                // Without feed-forward the loops damp the reference velocity as an error.
                let (kp_in, kd_z) = (cfg.position.kp_in, cfg.altitude.kd);
                let v = reference.velocity_m_s;
                let want = if ff {
                    reference.acceleration_m_s2
                } else {
                    [-kp_in[0] * v[0], -kp_in[1] * v[1], -kd_z * v[2]]
                };
                for (got, want) in c.accel_cmd.iter().zip(want) {
                    assert!((got - want).abs() < 1e-12, "{name} ff {ff}: {:?}", c.accel_cmd);
                }
                // Yaw on target: the yaw-rate setpoint is the reference's yaw rate (level attitude).
                let r_want = if ff { 0.2 } else { 0.0 };
                assert!((c.rate_ref[2] - r_want).abs() < 1e-12, "{name}: {:?}", c.rate_ref);
            }
        }
    }

    #[test]
    fn reset_returns_to_the_initial_state() {
        for cfg in [PidConfig::default(), busy_config()] {
            let fresh = commands(&mut CascadePid::new(&cfg), 400);
            let mut used = CascadePid::new(&cfg);
            commands(&mut used, 1000);
            // Without the reset, the state carried over changes the commands.
            assert_ne!(commands(&mut used.clone(), 400), fresh);
            used.reset();
            assert_eq!(commands(&mut used, 400), fresh);
            let mut telemetry = [0.0; 12];
            used.reset();
            used.write_telemetry(&mut telemetry);
            assert_eq!(telemetry, [0.0; 12]);
        }
    }

    #[test]
    fn yaw_error_is_wrapped() {
        assert!((wrap_pi(3.0 * std::f64::consts::PI / 2.0) + std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        assert!((wrap_pi(-0.3) + 0.3).abs() < 1e-12);
        assert!((wrap_pi(6.0) - (6.0 - std::f64::consts::TAU)).abs() < 1e-12);
    }

    #[test]
    fn built_by_name_and_validated() {
        use crate::registry::{BuildContext, Params, Registry};
        let build = |p: serde_json::Value, af: &AirframeInfo| {
            let ctx = BuildContext {
                airframe: af,
                control_dt_s: CONTROL_DT,
                base_dir: std::path::Path::new("."),
            };
            Registry::default().build("pid", &Params::from_json(p).unwrap(), &ctx)
        };
        let c = build(serde_json::json!({}), &crazyflie()).expect("pid builds");
        assert_eq!(c.name(), "pid");
        assert_eq!(c.telemetry_names().len(), TELEMETRY.len());
        let err = build(
            serde_json::json!({"pid": {"rate": {"kp": [20.0, 20.0, -1.0]}}}),
            &crazyflie(),
        )
        .err()
        .expect("must fail");
        assert!(err.to_string().contains("pid.rate.kp[2]"), "{err}");
        let err = build(serde_json::json!({"pid": {"max_tilt_deg": 75.0}}), &crazyflie())
            .err()
            .expect("must fail");
        assert!(err.to_string().contains("pid.max_tilt_deg"), "{err}");
        let mut af = crazyflie();
        af.inertia_kg_m2[1] = 0.0;
        assert!(build(serde_json::json!({}), &af).is_err());
        let mut cfg = PidConfig::default();
        cfg.altitude.ki = f64::NAN;
        let err = cfg.validate().expect_err("must fail");
        assert!(err.to_string().contains("`pid.altitude.ki`"), "{err}");
    }

    /// A partial `[controller.pid.position]` table keeps the `pid` defaults for the missing
    /// keys, not the paper's position-loop defaults.
    #[test]
    fn partial_position_table_keeps_pid_defaults() {
        use serde::Deserialize;
        use serde::de::IntoDeserializer;
        use std::collections::BTreeMap;
        let inner = BTreeMap::from([("kp_out", vec![2.0, 2.0])]);
        let outer = BTreeMap::from([("position", inner)]);
        let de: serde::de::value::MapDeserializer<'_, _, serde::de::value::Error> = outer.into_deserializer();
        let cfg = PidConfig::deserialize(de).expect("deserializes");
        let expected = crate::paper::position::PositionLoopConfig {
            kp_out: [2.0, 2.0],
            ..PidConfig::default_position()
        };
        assert_eq!(cfg.position, expected);
        assert_eq!(cfg.rate, PidConfig::default().rate);

        let bad = BTreeMap::from([("position", BTreeMap::from([("kp_up", vec![2.0, 2.0])]))]);
        let de: serde::de::value::MapDeserializer<'_, _, serde::de::value::Error> = bad.into_deserializer();
        assert!(PidConfig::deserialize(de).is_err());
    }
}
