//! Geometric tracking controller on SE(3) (`geometric`): T. Lee, M. Leok and N. H. McClamroch,
//! "Geometric tracking control of a quadrotor UAV on SE(3)", IEEE CDC 2010, eqs. (15)-(21),
//! written for this crate's Z-up world and body frames (thrust along +b3).
//!
//! Per control step, with `R` the body-to-world rotation and `Omega` the body rates:
//!
//! 1. `e_x = x - x_d`, `e_v = v - v_d`,
//!    `A = -k_x e_x - k_v e_v + g e3 + a_d` (per unit mass, m/s^2); `A_z` is kept at least
//!    `MIN_COLLECTIVE_FRACTION g` and the horizontal part within `A_z tan(max_tilt)` (a practical
//!    saturation the paper does not have);
//! 2. thrust `f = m A . R e3`, clamped into `[u1_min_n, u1_max_n]`;
//! 3. desired attitude `b3d = A / |A|`, `b2d = b3d x b1c / |b3d x b1c|` with
//!    `b1c = (cos psi_d, sin psi_d, 0)`, `b1d = b2d x b3d`, `R_d = [b1d b2d b3d]`;
//! 4. desired body rates `Omega_d` from the reference jerk `j_d` and yaw rate (differential
//!    flatness, D. Mellinger and V. Kumar, ICRA 2011): with `A = (f / m) b3d`,
//!    `d b3d / dt = (Omega_d,y b1d - Omega_d,x b2d)`, so `Omega_d,x = -j_d . b2d / |A|`,
//!    `Omega_d,y = j_d . b1d / |A|`; `Omega_d,z = -b1d . d b2d / dt`, the derivative of the
//!    construction of step 3 with `d b1c / dt = psi_d' (-sin psi_d, cos psi_d, 0)`;
//! 5. `e_R = vee(R_d^T R - R^T R_d) / 2`, `e_Omega = Omega - R^T R_d Omega_d`;
//! 6. `M = J (-k_R e_R - k_Omega e_Omega) + Omega x J Omega - J (hat(Omega) R^T R_d Omega_d -
//!    R^T R_d Omega_dot_d)`, clamped into the torque limits.
//!
//! The gains are per unit mass and per unit inertia (`k_x = K_x / m`, `k_R = K_R / J`, ...), per
//! axis for the attitude (a diagonal `K_R`, as is usual for airframes whose yaw authority is far
//! below their roll authority), so that the defaults can be derived from the airframe (see
//! [`GeometricGains::resolve`]).
//!
//! **Feed-forward** (`feedforward = true`, the default). [`Controller::update`] passes the
//! reference's velocity, acceleration, jerk and yaw rate (a trajectory's derivatives; zero for a
//! setpoint, which then leaves every command bit-identical) as `v_d`, `a_d`, and through step 4
//! `Omega_d`. `Omega_dot_d` would need the snap, which [`crate::Reference`] does not carry: it
//! is zero. The jerk is the reference's own, so `Omega_d` ignores the derivative of the feedback
//! part of `A` (as Mellinger and Kumar do).

use nalgebra::{Matrix3, Rotation3, Vector3};
use serde::{Deserialize, Serialize};

use crate::authority;
use crate::check;
use crate::checks;
use crate::controller::Controller;
use crate::error::ControllerError;
use crate::frames;
use crate::types::{AirframeInfo, Command, ControlInput, Reference};

/// Registry name.
pub const NAME: &str = "geometric";

/// Smallest vertical component of `A`, as a fraction of g (keeps `b3d` pointing up).
const MIN_COLLECTIVE_FRACTION: f64 = 0.2;
/// Attitude error |e_R| at which the default attitude gain uses the whole torque authority:
/// `sin(30 deg)`, the error of a 30 degree tilt step.
const FULL_AUTHORITY_ERROR: f64 = 0.5;
/// The attitude natural frequency is at most `1 / (MOTOR_LAG_FACTOR tau)` for a motor time
/// constant tau (keeps the motor lag's phase loss near 15 degrees at the crossover).
const MOTOR_LAG_FACTOR: f64 = 4.0;
/// The attitude natural frequency is at most `1 / (SAMPLING_FACTOR dt)` for a control period dt.
const SAMPLING_FACTOR: f64 = 10.0;
/// Position natural frequency as a fraction of the slowest roll/pitch natural frequency
/// (time-scale separation of the cascade).
const POSITION_BANDWIDTH_RATIO: f64 = 0.25;
/// Upper bound of the default tilt limit, deg (PX4's MPC_TILTMAX_AIR default).
const MAX_TILT_CAP_DEG: f64 = 45.0;

/// Settings of `geometric` (`[controller.geometric]`). Every gain left out is derived from the
/// airframe by [`GeometricGains::resolve`].
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(default, deny_unknown_fields)]
pub struct GeometricConfig {
    /// Position gain k_x = K_x / m, 1/s^2 (x, y, z).
    pub k_x_1_s2: Option<[f64; 3]>,
    /// Velocity gain k_v = K_v / m, 1/s (x, y, z).
    pub k_v_1_s: Option<[f64; 3]>,
    /// Attitude gain k_R = K_R / J about body x, y, z, 1/s^2.
    pub k_r_1_s2: Option<[f64; 3]>,
    /// Angular-rate gain k_Omega = K_Omega / J about body x, y, z, 1/s.
    pub k_omega_1_s: Option<[f64; 3]>,
    /// Largest tilt of the desired thrust direction, deg.
    pub max_tilt_deg: Option<f64>,
    /// Use the reference's velocity, acceleration, jerk and yaw rate as feed-forward (module
    /// docs). Default true; without derivatives (setpoints) it changes nothing.
    pub feedforward: Option<bool>,
    /// Desired body rates from the reference's jerk (step 4; default true). False: the jerk is
    /// not used, `Omega_d` comes from the yaw rate alone (zero for a fixed heading), as in
    /// RotorPy's `SE3Control` (`w_des = [0, 0, yaw_dot]`); with a fixed heading the law is then
    /// RotorPy's.
    pub rate_feedforward: Option<bool>,
}

/// The gains `geometric` flies with, after the defaults are derived.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GeometricGains {
    /// k_x, 1/s^2.
    pub k_x: [f64; 3],
    /// k_v, 1/s.
    pub k_v: [f64; 3],
    /// k_R, 1/s^2.
    pub k_r: [f64; 3],
    /// k_Omega, 1/s.
    pub k_omega: [f64; 3],
    /// Tilt limit, rad.
    pub max_tilt_rad: f64,
    /// Feed-forward of the reference's derivatives.
    pub feedforward: bool,
    /// Desired body rates from the reference's jerk.
    pub rate_feedforward: bool,
}

impl GeometricGains {
    /// Fills the gains left out of `cfg` from the airframe and the control period:
    ///
    /// - attitude, per axis i: a critically damped loop `k_R = wn_i^2`, `k_Omega = 2 wn_i` whose
    ///   natural frequency `wn_i = min(sqrt(alpha_i / 0.5), 1 / (4 tau), 1 / (10 dt))` is set by the
    ///   angular-acceleration authority `alpha_i = limit_i / J_i` (a 30 degree error uses it all),
    ///   the motor time constant tau (`AirframeInfo::motor_time_constant_s`, ignored when 0) and the
    ///   control period dt; for yaw also `2 wn_z` within the yaw-rate gain limit of the rotors'
    ///   yaw actuator (`authority::yaw_rate_gain_limit_1_s`: rotor inertia amplifies fast yaw
    ///   commands; 45 deg of phase margin with the sampling delay);
    /// - position: critically damped, `k_x = wn_p^2`, `k_v = 2 wn_p`, `wn_p = 0.25 min(wn_roll,
    ///   wn_pitch)`;
    /// - tilt limit `min(45 deg, acos(1.1 m g / u1_max_n))`: full thrust still lifts 1.1 times the
    ///   weight at the limit.
    pub fn resolve(cfg: &GeometricConfig, af: &AirframeInfo, control_dt_s: f64) -> Result<Self, ControllerError> {
        if let Some(v) = &cfg.k_x_1_s2 {
            check::each("geometric.k_x_1_s2", v, checks::positive_number)?;
        }
        if let Some(v) = &cfg.k_v_1_s {
            check::each("geometric.k_v_1_s", v, checks::positive_number)?;
        }
        if let Some(v) = &cfg.k_r_1_s2 {
            check::each("geometric.k_r_1_s2", v, checks::positive_number)?;
        }
        if let Some(v) = &cfg.k_omega_1_s {
            check::each("geometric.k_omega_1_s", v, checks::positive_number)?;
        }
        if let Some(t) = cfg.max_tilt_deg {
            checks::within("geometric.max_tilt_deg", t, 0.0, 80.0, true)?;
        }
        let l = &af.limits;
        let torque_limit = [l.u2_max_nm, l.u3_max_nm, l.u4_max_nm];
        let tau = af.motor_time_constant_s();
        let mut wn_att: [f64; 3] = std::array::from_fn(|i| {
            let alpha = torque_limit[i] / af.inertia_kg_m2[i];
            let mut wn = (alpha / FULL_AUTHORITY_ERROR)
                .sqrt()
                .min(1.0 / (SAMPLING_FACTOR * control_dt_s));
            if tau > 0.0 {
                wn = wn.min(1.0 / (MOTOR_LAG_FACTOR * tau));
            }
            wn
        });
        // Yaw: k_Omega_z = 2 wn_z within the yaw actuator's gain limit.
        let yaw_limit = authority::yaw_rate_gain_limit_1_s(af, control_dt_s);
        wn_att[2] = wn_att[2].min(yaw_limit / 2.0);
        let wn_pos = POSITION_BANDWIDTH_RATIO * wn_att[0].min(wn_att[1]);
        let default_tilt = (MIN_THRUST_MARGIN * af.weight_n() / l.u1_max_n)
            .clamp(-1.0, 1.0)
            .acos()
            .min(MAX_TILT_CAP_DEG.to_radians());
        Ok(Self {
            k_x: cfg.k_x_1_s2.unwrap_or([wn_pos * wn_pos; 3]),
            k_v: cfg.k_v_1_s.unwrap_or([2.0 * wn_pos; 3]),
            k_r: cfg.k_r_1_s2.unwrap_or(wn_att.map(|w| w * w)),
            k_omega: cfg.k_omega_1_s.unwrap_or(wn_att.map(|w| 2.0 * w)),
            max_tilt_rad: cfg.max_tilt_deg.map_or(default_tilt, f64::to_radians),
            feedforward: cfg.feedforward.unwrap_or(true),
            rate_feedforward: cfg.rate_feedforward.unwrap_or(true),
        })
    }
}

/// Thrust margin of the default tilt limit.
const MIN_THRUST_MARGIN: f64 = checks::MIN_THRUST_TO_WEIGHT;

/// A point of the desired trajectory (the flat output of the quadrotor).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct FlatTarget {
    /// Position, m.
    pub position_m: [f64; 3],
    /// Velocity, m/s.
    pub velocity_m_s: [f64; 3],
    /// Acceleration, m/s^2.
    pub acceleration_m_s2: [f64; 3],
    /// Jerk, m/s^3.
    pub jerk_m_s3: [f64; 3],
    /// Heading, rad.
    pub yaw_rad: f64,
    /// Heading rate, rad/s.
    pub yaw_rate_rad_s: f64,
}

impl FlatTarget {
    /// The reference with its derivatives (`feedforward`) or position and yaw only.
    pub fn of(r: &Reference, feedforward: bool) -> Self {
        if feedforward {
            Self::from(r)
        } else {
            Self {
                position_m: r.position_m,
                yaw_rad: r.yaw_rad,
                ..Self::default()
            }
        }
    }
}

impl From<&Reference> for FlatTarget {
    /// The reference with every derivative it carries.
    fn from(r: &Reference) -> Self {
        Self {
            position_m: r.position_m,
            velocity_m_s: r.velocity_m_s,
            acceleration_m_s2: r.acceleration_m_s2,
            jerk_m_s3: r.jerk_m_s3,
            yaw_rad: r.yaw_rad,
            yaw_rate_rad_s: r.yaw_rate_rad_s,
        }
    }
}

/// Telemetry of `geometric`, with units.
const TELEMETRY: [&str; 9] = [
    "roll_d[rad]",
    "pitch_d[rad]",
    "yaw_d[rad]",
    "e_R_x[1]",
    "e_R_y[1]",
    "e_R_z[1]",
    "e_Omega_x[rad/s]",
    "e_Omega_y[rad/s]",
    "e_Omega_z[rad/s]",
];

/// The geometric SE(3) tracking controller (registry name `geometric`).
#[derive(Debug, Clone)]
pub struct GeometricSe3 {
    gains: GeometricGains,
    attitude_ref: [f64; 3],
    e_r: [f64; 3],
    e_omega: [f64; 3],
}

/// The desired body rates `Omega_d` (rad/s, in the desired body frame) of step 4 for the
/// desired acceleration `a` (gravity included, m/s^2), the heading vector `b1c` and the desired
/// axes, or `None` when the target has no jerk and no yaw rate.
fn desired_rates(
    target: &FlatTarget,
    a: &Vector3<f64>,
    b1c: &Vector3<f64>,
    [b1d, b2d, b3d]: [Vector3<f64>; 3],
) -> Option<Vector3<f64>> {
    if target.jerk_m_s3 == [0.0; 3] && target.yaw_rate_rad_s == 0.0 {
        return None;
    }
    let jerk = Vector3::from(target.jerk_m_s3);
    let a_norm = a.norm();
    let (p, q) = (-jerk.dot(&b2d) / a_norm, jerk.dot(&b1d) / a_norm);
    // d b3d / dt, then d (b3d x b1c) / dt; Omega_z = -b1d . d b2d / dt = -b1d . c' / |c|.
    let b3d_dot = q * b1d - p * b2d;
    let psi = target.yaw_rad;
    let b1c_dot = target.yaw_rate_rad_s * Vector3::new(-psi.sin(), psi.cos(), 0.0);
    let c = b3d.cross(b1c);
    let c_dot = b3d_dot.cross(b1c) + b3d.cross(&b1c_dot);
    let r = -b1d.dot(&c_dot) / c.norm();
    Some(Vector3::new(p, q, r))
}

/// `vee` of a skew-symmetric matrix.
fn vee(m: &Matrix3<f64>) -> Vector3<f64> {
    Vector3::new(m[(2, 1)], m[(0, 2)], m[(1, 0)])
}

impl GeometricSe3 {
    /// Builds the controller for `af` at the control period `control_dt_s` (s); rejects an
    /// airframe without positive mass and inertia, positive torque limits and a thrust-to-weight
    /// ratio of at least 1.1.
    pub fn new(cfg: &GeometricConfig, af: &AirframeInfo, control_dt_s: f64) -> Result<Self, ControllerError> {
        checks::rigid_airframe(NAME, af)?;
        checks::control_dt(NAME, control_dt_s)?;
        Ok(Self {
            gains: GeometricGains::resolve(cfg, af, control_dt_s)?,
            attitude_ref: [0.0; 3],
            e_r: [0.0; 3],
            e_omega: [0.0; 3],
        })
    }

    /// The gains in use.
    pub fn gains(&self) -> &GeometricGains {
        &self.gains
    }

    /// The wrench [U1 (N), U2, U3, U4 (N m)] that tracks `target` (with its velocity and
    /// acceleration feed-forward), within the airframe's limits.
    pub fn track(&mut self, input: &ControlInput<'_>, target: &FlatTarget) -> [f64; 4] {
        let af = input.airframe;
        let m = input.measurement;
        let k = &self.gains;
        let g = af.gravity_m_s2;
        let r = frames::rotation_from_euler_zyx(m.euler_rad);
        let omega = Vector3::from(m.gyro_rad_s);

        // 1. Desired acceleration, with the tilt saturation.
        let mut a: Vector3<f64> = Vector3::from_fn(|i, _| {
            let e_x = m.position_m[i] - target.position_m[i];
            let e_v = m.velocity_m_s[i] - target.velocity_m_s[i];
            -k.k_x[i] * e_x - k.k_v[i] * e_v + target.acceleration_m_s2[i]
        });
        a.z = (a.z + g).max(MIN_COLLECTIVE_FRACTION * g);
        let a_h_max = a.z * k.max_tilt_rad.tan();
        let a_h = a.x.hypot(a.y);
        if a_h > a_h_max {
            a.x *= a_h_max / a_h;
            a.y *= a_h_max / a_h;
        }

        // 2. Thrust along the current body z.
        let b3 = r * Vector3::z();
        let thrust = af.mass_kg * a.dot(&b3);

        // 3. Desired attitude.
        let b3d = a.normalize();
        let b1c = Vector3::new(target.yaw_rad.cos(), target.yaw_rad.sin(), 0.0);
        let b2d = b3d.cross(&b1c).normalize();
        let b1d = b2d.cross(&b3d);
        let rd = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[b1d, b2d, b3d]));

        // 4. Desired body rates (zero for a setpoint: the rest is then bit-identical to the
        // controller without them).
        let omega_d = desired_rates(target, &a, &b1c, [b1d, b2d, b3d]);

        // 5. Errors on SO(3).
        let rm = r.matrix();
        let rdm = rd.matrix();
        let e_r = 0.5 * vee(&(rdm.transpose() * rm - rm.transpose() * rdm));
        let (e_omega, omega_d_body) = match omega_d {
            Some(w) => {
                let w_body = rm.transpose() * rdm * w;
                (omega - w_body, Some(w_body))
            }
            None => (omega, None),
        };

        // 6. Moment (Omega_dot_d = 0).
        let j = Vector3::from(af.inertia_kg_m2);
        let mut gyro = omega.cross(&j.component_mul(&omega));
        if let Some(w_body) = omega_d_body {
            gyro -= j.component_mul(&omega.cross(&w_body));
        }
        let torque: [f64; 3] =
            std::array::from_fn(|i| j[i] * (-k.k_r[i] * e_r[i] - k.k_omega[i] * e_omega[i]) + gyro[i]);

        self.attitude_ref = frames::euler_zyx_from_rotation(&rd);
        self.e_r = e_r.into();
        self.e_omega = e_omega.into();
        af.limits.saturate([thrust, torque[0], torque[1], torque[2]])
    }
}

impl Controller for GeometricSe3 {
    fn name(&self) -> &str {
        NAME
    }

    fn update(&mut self, input: &ControlInput<'_>) -> Result<Command, ControllerError> {
        let mut target = FlatTarget::of(input.reference, self.gains.feedforward);
        if !self.gains.rate_feedforward {
            target.jerk_m_s3 = [0.0; 3];
        }
        Ok(Command::Wrench(self.track(input, &target)))
    }

    fn reset(&mut self) {
        self.attitude_ref = [0.0; 3];
        self.e_r = [0.0; 3];
        self.e_omega = [0.0; 3];
    }

    fn telemetry_names(&self) -> Vec<String> {
        TELEMETRY.iter().map(|s| s.to_string()).collect()
    }

    fn write_telemetry(&self, out: &mut [f64]) {
        out[0..3].copy_from_slice(&self.attitude_ref);
        out[3..6].copy_from_slice(&self.e_r);
        out[6..9].copy_from_slice(&self.e_omega);
    }

    fn attitude_reference(&self) -> Option<[f64; 3]> {
        Some(self.attitude_ref)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{CONTROL_DT, RigidBody, Sample, fly, fly_with, hover_at, max_after, x_airframes};

    fn controller(af: &AirframeInfo) -> GeometricSe3 {
        GeometricSe3::new(&GeometricConfig::default(), af, CONTROL_DT).expect("builds")
    }

    /// A 1 m step in x from hover on cf2x and x_quad. The loop is critically damped, so it has
    /// settled within 2 cm after 10 / wn_p (a linear critically damped loop is within
    /// (1 + 10) e^-10 = 5e-4 of the step by then; the tilt saturation and the motor lag slow
    /// it a little), and overshoots less than 5 %.
    #[test]
    fn tracks_a_one_metre_step() {
        for (name, af) in x_airframes() {
            let mut c = controller(&af);
            let wn_p = c.gains().k_x[0].sqrt();
            let t_settle = 10.0 / wn_p;
            let start = RigidBody::at_rest([0.0, 0.0, 1.0], [0.0; 3]);
            let run = fly(&mut c, &af, start, hover_at([1.0, 0.0, 1.0]), t_settle + 2.0);
            let err = max_after(&run, t_settle, |s| {
                (s.body.p - nalgebra::Vector3::new(1.0, 0.0, 1.0)).norm()
            });
            let overshoot = run.iter().map(|s| s.body.p.x).fold(f64::MIN, f64::max) - 1.0;
            let z_dev = max_after(&run, 0.0, |s| (s.body.p.z - 1.0).abs());
            eprintln!(
                "{name}: wn_p = {wn_p:.2} rad/s, |p - p_d| <= {err:.2e} m after {t_settle:.2} s, overshoot {:.2} %, \
                 |z - 1| <= {z_dev:.3} m",
                100.0 * overshoot
            );
            assert!(err < 0.02, "{name}: error {err} m after {t_settle} s");
            assert!(overshoot < 0.05, "{name}: overshoot {overshoot}");
            assert!(z_dev < 0.05, "{name}: altitude deviation {z_dev}");
        }
    }

    /// The flat target of [`crate::testing::figure_eight`].
    fn figure_eight(t: f64) -> FlatTarget {
        FlatTarget::from(&crate::testing::figure_eight(t))
    }

    /// The largest steady-state distance between the figure-eight and the linear loop
    /// `x'' = -k_x (x - r) - k_v x'` that follows it (no feed-forward), m.
    fn predicted_lag_error(k_x: f64, k_v: f64, w: f64) -> f64 {
        // |H| and arg H of H(j w') = (-w'^2 + j k_v w') / (k_x - w'^2 + j k_v w').
        let h = |wf: f64| {
            let (nr, ni) = (-wf * wf, k_v * wf);
            let (dr, di) = (k_x - wf * wf, k_v * wf);
            (
                (nr * nr + ni * ni).sqrt() / (dr * dr + di * di).sqrt(),
                ni.atan2(nr) - di.atan2(dr),
            )
        };
        let ((gx, px), (gy, py)) = (h(w), h(2.0 * w));
        (0..4000)
            .map(|i| {
                let t = 8.0 * i as f64 / 4000.0;
                (gx * (w * t + px).sin()).hypot(0.5 * gy * (2.0 * w * t + py).sin())
            })
            .fold(0.0, f64::max)
    }

    /// A controller that passes the full flat target to [`GeometricSe3::track`].
    struct WithFeedForward(GeometricSe3);

    impl Controller for WithFeedForward {
        fn name(&self) -> &str {
            "geometric+ff"
        }
        fn update(&mut self, input: &ControlInput<'_>) -> Result<Command, ControllerError> {
            Ok(Command::Wrench(self.0.track(input, &figure_eight(input.time_s))))
        }
    }

    fn tracking_error(run: &[Sample], t0: f64) -> f64 {
        max_after(run, t0, |s| {
            let p = figure_eight(s.t).position_m;
            (s.body.p - nalgebra::Vector3::from(p)).norm()
        })
    }

    /// With velocity and acceleration feed-forward the figure-eight is tracked up to the lag
    /// of the attitude loop: the thrust direction lags by about `2 / wn_R + tau` (critically
    /// damped attitude loop plus motor), so the acceleration is off by at most jerk_max times
    /// that lag and the position by that over k_x. Asserted after one period.
    ///
    /// Without feed-forward (the `Controller::update` path, the reference being position only)
    /// the loop `x'' = -k_x (x - r) - k_v x'` follows a sinusoid of frequency w with the error
    /// error transfer function `E / R = (s^2 + k_v s) / (s^2 + k_v s + k_x)`; the measured
    /// largest error stays within 15 % of that linear prediction (the rest is the attitude lag).
    #[test]
    fn tracks_a_figure_eight() {
        let w = std::f64::consts::TAU / 8.0;
        let start_at = || {
            let mut b = RigidBody::at_rest(figure_eight(0.0).position_m, [0.0; 3]);
            b.v = nalgebra::Vector3::from(figure_eight(0.0).velocity_m_s);
            b
        };
        for (name, af) in x_airframes() {
            let c = controller(&af);
            let k = *c.gains();
            let lag = 2.0 / k.k_r[0].sqrt() + af.motor_time_constant_s();
            let jerk_max = (w.powi(3)).hypot(0.5 * (2.0 * w).powi(3));
            let bound_ff = jerk_max * lag / k.k_x[0] + 0.01;
            let mut ff = WithFeedForward(c.clone());
            let run = fly_with(
                &mut ff,
                &af,
                &af,
                start_at(),
                |t| hover_at(figure_eight(t).position_m),
                16.0,
            );
            let err_ff = tracking_error(&run, 8.0);

            let mut plain = c;
            let run = fly_with(
                &mut plain,
                &af,
                &af,
                start_at(),
                |t| hover_at(figure_eight(t).position_m),
                24.0,
            );
            let err_plain = tracking_error(&run, 16.0);
            let predicted = predicted_lag_error(k.k_x[0], k.k_v[0], w);
            eprintln!(
                "{name}: figure-eight, feed-forward: max error {err_ff:.3} m (bound {bound_ff:.3}); \
                 position only: {err_plain:.3} m (linear prediction {predicted:.3} m)"
            );
            assert!(
                err_ff < bound_ff,
                "{name}: {err_ff} m with feed-forward, bound {bound_ff} m"
            );
            assert!(
                (err_plain - predicted).abs() < 0.15 * predicted,
                "{name}: {err_plain} m without feed-forward, predicted {predicted} m"
            );
        }
    }

    /// `Controller::update` feeds the reference's derivatives forward: a reference that carries
    /// them flies bit for bit as `track` with the full flat target, and `feedforward = false`
    /// flies as a reference without them.
    #[test]
    fn update_feeds_the_reference_forward() {
        let af = crate::testing::cf2x();
        let start = RigidBody::at_rest(figure_eight(0.0).position_m, [0.0; 3]);
        let full = |t: f64| crate::testing::figure_eight(t);
        let mut ff = WithFeedForward(controller(&af));
        let by_track = fly_with(&mut ff, &af, &af, start.clone(), |t| hover_at(full(t).position_m), 4.0);
        let by_update = fly_with(&mut controller(&af), &af, &af, start.clone(), full, 4.0);
        let off = GeometricConfig {
            feedforward: Some(false),
            ..Default::default()
        };
        let mut c_off = GeometricSe3::new(&off, &af, CONTROL_DT).expect("builds");
        let without = fly_with(&mut c_off, &af, &af, start.clone(), full, 4.0);
        let plain = fly_with(
            &mut controller(&af),
            &af,
            &af,
            start,
            |t| hover_at(full(t).position_m),
            4.0,
        );
        let path = |r: &[Sample]| r.iter().map(|s| s.body.p).collect::<Vec<_>>();
        assert_eq!(path(&by_track), path(&by_update));
        assert_eq!(path(&without), path(&plain));
        assert_ne!(path(&by_update), path(&plain));
    }

    /// The defaults follow the airframe: slower motors give a slower attitude loop, and the
    /// per-unit gains make the command scale with mass and inertia.
    #[test]
    fn defaults_derive_from_the_airframe() {
        let mut af = crate::testing::x_quad();
        let g = GeometricGains::resolve(&GeometricConfig::default(), &af, CONTROL_DT).expect("gains");
        assert!((g.k_r[0].sqrt() - 1.0 / (4.0 * 0.03)).abs() < 1e-9, "{g:?}");
        for r in af.rotors.iter_mut() {
            r.time_constant_s = 0.06;
        }
        let slow = GeometricGains::resolve(&GeometricConfig::default(), &af, CONTROL_DT).expect("gains");
        assert!((slow.k_r[0] / g.k_r[0] - 0.25).abs() < 1e-9 && slow.k_x[0] < g.k_x[0]);
        assert!(g.max_tilt_rad <= 45f64.to_radians() + 1e-12);
    }

    #[test]
    fn rejects_what_it_cannot_fly() {
        let mut af = crate::testing::cf2x();
        af.limits.u1_max_n = af.weight_n();
        let err = GeometricSe3::new(&GeometricConfig::default(), &af, CONTROL_DT).expect_err("rejected");
        assert!(err.to_string().contains("limits.u1_max_n"), "{err}");
        let af = crate::testing::cf2x();
        let cfg = GeometricConfig {
            k_r_1_s2: Some([1.0, -1.0, 1.0]),
            ..Default::default()
        };
        let err = GeometricSe3::new(&cfg, &af, CONTROL_DT).expect_err("rejected");
        assert!(err.to_string().contains("geometric.k_r_1_s2[1]"), "{err}");
        assert!(GeometricSe3::new(&GeometricConfig::default(), &af, 0.0).is_err());
    }
}
