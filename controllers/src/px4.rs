//! A PX4-style multicopter cascade (`px4`), after PX4-Autopilot's `mc_pos_control`
//! (`PositionControl.cpp`, `ControlMath.cpp`), `mc_att_control` (`AttitudeControl.cpp`) and
//! `mc_rate_control` (`RateControl.cpp`), written for this crate's Z-up world (PX4 is NED).
//!
//! Per control step:
//!
//! 1. position P: `v_sp = MPC_XY_P / MPC_Z_P (p_sp - p)`, the horizontal speed limited to
//!    `MPC_XY_VEL_MAX`, the vertical to `[-MPC_Z_VEL_MAX_DN, MPC_Z_VEL_MAX_UP]`;
//! 2. velocity PID (gains in m/s^2 per m/s, the `*_ACC` parameters):
//!    `a_sp = P (v_sp - v) + int - D v_dot` (`v_dot` a dirty derivative of the measured velocity,
//!    PX4's 5 Hz `MPC_VELD_LP`);
//! 3. acceleration to thrust vector: `b_z = (a_x, a_y, g) / |.|` tilted at most
//!    `MPC_TILTMAX_AIR`, collective `(a_z + g) hover / g / b_z.z`, so `T_sp = b_z collective`
//!    (normalised thrust, 1 = `limits.u1_max_n`); vertical thrust clamped into
//!    `[MPC_THR_MIN, MPC_THR_MAX]`, horizontal to `sqrt(MPC_THR_MAX^2 - T_z^2)`; vertical
//!    anti-windup stops the integral while the thrust is clamped, horizontal tracking anti-windup
//!    with gain `2 / MPC_XY_VEL_P_ACC`;
//! 4. attitude setpoint from the thrust direction and the reference yaw (`bodyzToAttitude`);
//! 5. quaternion P attitude control with yaw de-prioritisation: the reduced attitude turning the
//!    current thrust axis onto the desired one first, then only `MC_YAW_WEIGHT` of the remaining
//!    yaw rotation; `omega_sp = 2 sign(q_e.w) vec(q_e) * (MC_ROLL_P, MC_PITCH_P, MC_YAW_P /
//!    MC_YAW_WEIGHT)`, limited to `MC_*RATE_MAX`;
//! 6. rate PID: `tau_norm = P e + int - D omega_dot` with PX4's integral factor
//!    `max(0, 1 - (e / 400 deg/s)^2)`, the integral limited to `MC_*R_INT_LIM` and stopped in
//!    the direction of a saturated output; PX4 has no gyroscopic term.
//!
//! **Yaw and rotor inertia.** When the rotors have inertia, accelerating them adds its reaction
//! to the change of drag torque (same sign), so fast yaw commands are amplified up to
//! `T_r / tau` times (`authority::yaw_rate_gain_limit_1_s`: the gain that keeps 45 deg of
//! phase margin with the sampling delay); if PX4's yaw-rate gain
//! `MC_YAWRATE_K MC_YAWRATE_P u4_max / J_z` exceeds that limit on an airframe, the yaw-rate PID
//! is scaled down to it and the yaw attitude gain kept at a quarter of the resulting rate gain
//! (this binds for `racer`, not for `cf2x`).
//!
//! **Scaling by the airframe.** PX4's thrust and torque setpoints are normalised; here thrust 1
//! is `limits.u1_max_n` and torque 1 about axis i is the airframe's torque limit
//! `limits.u{2,3,4}_max_nm`. The hover thrust `MPC_THR_HOVER` defaults to `m g / u1_max_n`
//! (what PX4's hover-thrust estimator converges to). Velocity and position gains are in
//! acceleration units and need no scaling.
//!
//! **Defaults** are PX4's: `MPC_*` from `src/modules/mc_pos_control/
//! multicopter_position_control_gain_params.yaml` and `..._limits_params.yaml`, `MC_*RATE_*`
//! from `src/modules/mc_rate_control/mc_rate_control_params.yaml`, `MC_ROLL_P = MC_PITCH_P = 6.5`
//! and `MC_YAW_P = 2.8` from `src/modules/mc_att_control/mc_att_control_params.c` (newer PX4
//! lowers MC_ROLL_P to 4.0 together with an attitude reference model, `MC_REF_W_N`, that this
//! cascade does not have), `MC_YAW_WEIGHT = 0.4` from `mc_att_control_params.yaml`. Not
//! modelled: the attitude reference model, the 2 Hz yaw-torque low-pass (`MC_YAW_TQ_CUTOFF`),
//! the rate feed-forward (`MC_*RATE_FF`, default 0), airmode and the control allocator.
//!
//! **Trajectory feed-forward** (`feedforward = true`, the default), as PX4's position
//! controller takes a trajectory setpoint: the reference velocity is added to the position
//! loop's velocity setpoint before its limits (`_vel_sp += vel_sp_position`), the reference
//! acceleration to the velocity loop's output (`_acc_sp += acc_sp_velocity`), and the reference
//! yaw rate, as the world z axis in the body frame times `yawspeed`, to the rate setpoint before
//! its limits (`AttitudeControl::update`). PX4 does not feed the jerk forward; neither does
//! this. Zero derivatives (setpoints) leave every command bit-identical. The rate
//! D term's gyro-derivative filter uses 30 Hz (PX4's `IMU_DGYRO_CUTOFF` default as we know it,
//! not read from the stored source).

use nalgebra::{Quaternion, Rotation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use crate::authority;
use crate::check;
use crate::checks;
use crate::controller::Controller;
use crate::error::ControllerError;
use crate::filter::DirtyDerivative;
use crate::frames;
use crate::types::{AirframeInfo, Command, ControlInput};

/// Registry name.
pub const NAME: &str = "px4";

/// Cut-off of the velocity-derivative filter, Hz (PX4 `MPC_VELD_LP`).
const VEL_DERIVATIVE_CUTOFF_HZ: f64 = 5.0;
/// Cut-off of the gyro-derivative filter, Hz (PX4 `IMU_DGYRO_CUTOFF`).
const GYRO_DERIVATIVE_CUTOFF_HZ: f64 = 30.0;
/// Rate error at which PX4's integral factor reaches zero, deg/s (`RateControl.cpp`).
const I_FACTOR_RATE_DEG_S: f64 = 400.0;

/// Settings of `px4` (`[controller.px4]`), named after PX4's parameters (lower case). Defaults
/// are PX4's (module documentation); `mpc_thr_hover` defaults to the airframe's `m g / u1_max_n`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(default, deny_unknown_fields)]
pub struct Px4Config {
    /// MPC_XY_P: horizontal position gain, (m/s)/m.
    pub mpc_xy_p: f64,
    /// MPC_Z_P: vertical position gain, (m/s)/m.
    pub mpc_z_p: f64,
    /// MPC_XY_VEL_P_ACC, (m/s^2)/(m/s).
    pub mpc_xy_vel_p_acc: f64,
    /// MPC_XY_VEL_I_ACC, (m/s^2)/m.
    pub mpc_xy_vel_i_acc: f64,
    /// MPC_XY_VEL_D_ACC, (m/s^2)/(m/s^2).
    pub mpc_xy_vel_d_acc: f64,
    /// MPC_Z_VEL_P_ACC, (m/s^2)/(m/s).
    pub mpc_z_vel_p_acc: f64,
    /// MPC_Z_VEL_I_ACC, (m/s^2)/m.
    pub mpc_z_vel_i_acc: f64,
    /// MPC_Z_VEL_D_ACC, (m/s^2)/(m/s^2).
    pub mpc_z_vel_d_acc: f64,
    /// MPC_XY_VEL_MAX, m/s.
    pub mpc_xy_vel_max: f64,
    /// MPC_Z_VEL_MAX_UP, m/s.
    pub mpc_z_vel_max_up: f64,
    /// MPC_Z_VEL_MAX_DN, m/s.
    pub mpc_z_vel_max_dn: f64,
    /// MPC_TILTMAX_AIR, deg.
    pub mpc_tiltmax_air: f64,
    /// MPC_THR_MIN, normalised (1 = `limits.u1_max_n`).
    pub mpc_thr_min: f64,
    /// MPC_THR_MAX, normalised.
    pub mpc_thr_max: f64,
    /// MPC_THR_HOVER, normalised; default `m g / u1_max_n`.
    pub mpc_thr_hover: Option<f64>,
    /// MC_ROLL_P, MC_PITCH_P, MC_YAW_P: attitude gains, (rad/s)/rad.
    pub mc_att_p: [f64; 3],
    /// MC_YAW_WEIGHT, in (0, 1].
    pub mc_yaw_weight: f64,
    /// MC_ROLLRATE_MAX, MC_PITCHRATE_MAX, MC_YAWRATE_MAX, deg/s.
    pub mc_rate_max: [f64; 3],
    /// MC_ROLLRATE_P, MC_PITCHRATE_P, MC_YAWRATE_P: normalised torque per rad/s.
    pub mc_rate_p: [f64; 3],
    /// MC_ROLLRATE_I, MC_PITCHRATE_I, MC_YAWRATE_I: normalised torque per rad.
    pub mc_rate_i: [f64; 3],
    /// MC_ROLLRATE_D, MC_PITCHRATE_D, MC_YAWRATE_D: normalised torque per rad/s^2.
    pub mc_rate_d: [f64; 3],
    /// MC_RR_INT_LIM, MC_PR_INT_LIM, MC_YR_INT_LIM: integral limits, normalised torque.
    pub mc_rate_int_lim: [f64; 3],
    /// MC_ROLLRATE_K, MC_PITCHRATE_K, MC_YAWRATE_K: overall rate-loop gains.
    pub mc_rate_k: [f64; 3],
    /// Feed the reference's velocity, acceleration and yaw rate forward (module docs).
    pub feedforward: bool,
}

impl Default for Px4Config {
    fn default() -> Self {
        Self {
            mpc_xy_p: 0.95,
            mpc_z_p: 1.0,
            mpc_xy_vel_p_acc: 1.8,
            mpc_xy_vel_i_acc: 0.4,
            mpc_xy_vel_d_acc: 0.2,
            mpc_z_vel_p_acc: 4.0,
            mpc_z_vel_i_acc: 2.0,
            mpc_z_vel_d_acc: 0.0,
            mpc_xy_vel_max: 12.0,
            mpc_z_vel_max_up: 3.0,
            mpc_z_vel_max_dn: 1.5,
            mpc_tiltmax_air: 45.0,
            mpc_thr_min: 0.12,
            mpc_thr_max: 1.0,
            mpc_thr_hover: None,
            mc_att_p: [6.5, 6.5, 2.8],
            mc_yaw_weight: 0.4,
            mc_rate_max: [220.0, 220.0, 200.0],
            mc_rate_p: [0.15, 0.15, 0.2],
            mc_rate_i: [0.2, 0.2, 0.1],
            mc_rate_d: [0.003, 0.003, 0.0],
            mc_rate_int_lim: [0.3, 0.3, 0.3],
            mc_rate_k: [1.0; 3],
            feedforward: true,
        }
    }
}

impl Px4Config {
    /// Checks every setting; keys in errors are relative to `controller.`.
    pub fn validate(&self) -> Result<(), ControllerError> {
        let positive = [
            ("px4.mpc_xy_p", self.mpc_xy_p),
            ("px4.mpc_z_p", self.mpc_z_p),
            ("px4.mpc_xy_vel_p_acc", self.mpc_xy_vel_p_acc),
            ("px4.mpc_z_vel_p_acc", self.mpc_z_vel_p_acc),
            ("px4.mpc_xy_vel_max", self.mpc_xy_vel_max),
            ("px4.mpc_z_vel_max_up", self.mpc_z_vel_max_up),
            ("px4.mpc_z_vel_max_dn", self.mpc_z_vel_max_dn),
        ];
        for (key, v) in positive {
            checks::positive_number(key, v)?;
        }
        let non_negative = [
            ("px4.mpc_xy_vel_i_acc", self.mpc_xy_vel_i_acc),
            ("px4.mpc_xy_vel_d_acc", self.mpc_xy_vel_d_acc),
            ("px4.mpc_z_vel_i_acc", self.mpc_z_vel_i_acc),
            ("px4.mpc_z_vel_d_acc", self.mpc_z_vel_d_acc),
        ];
        for (key, v) in non_negative {
            checks::within(key, v, 0.0, f64::MAX, false)?;
        }
        checks::within("px4.mpc_tiltmax_air", self.mpc_tiltmax_air, 0.0, 89.0, true)?;
        checks::within("px4.mpc_thr_max", self.mpc_thr_max, 0.0, 1.0, true)?;
        checks::within("px4.mpc_thr_min", self.mpc_thr_min, 0.0, self.mpc_thr_max, false)?;
        if let Some(h) = self.mpc_thr_hover {
            checks::within("px4.mpc_thr_hover", h, self.mpc_thr_min, self.mpc_thr_max, true)?;
        }
        checks::within("px4.mc_yaw_weight", self.mc_yaw_weight, 0.0, 1.0, true)?;
        check::each("px4.mc_att_p", &self.mc_att_p, checks::positive_number)?;
        check::each("px4.mc_rate_max", &self.mc_rate_max, checks::positive_number)?;
        check::each("px4.mc_rate_p", &self.mc_rate_p, checks::positive_number)?;
        check::each("px4.mc_rate_k", &self.mc_rate_k, checks::positive_number)?;
        check::each("px4.mc_rate_i", &self.mc_rate_i, checks::non_negative_number)?;
        check::each("px4.mc_rate_d", &self.mc_rate_d, checks::non_negative_number)?;
        check::each(
            "px4.mc_rate_int_lim",
            &self.mc_rate_int_lim,
            checks::non_negative_number,
        )?;
        Ok(())
    }
}

/// `v + d`, per component, leaving a component bit-identical where `d` is zero.
fn plus(v: Vector3<f64>, d: [f64; 3]) -> Vector3<f64> {
    Vector3::from_fn(|k, _| if d[k] != 0.0 { v[k] + d[k] } else { v[k] })
}

/// Telemetry of `px4`, with units.
const TELEMETRY: [&str; 12] = [
    "thr_sp_x[1]",
    "thr_sp_y[1]",
    "thr_sp_z[1]",
    "roll_d[rad]",
    "pitch_d[rad]",
    "yaw_d[rad]",
    "p_sp[rad/s]",
    "q_sp[rad/s]",
    "r_sp[rad/s]",
    "tau_x_norm[1]",
    "tau_y_norm[1]",
    "tau_z_norm[1]",
];

/// The PX4-style cascade (registry name `px4`).
#[derive(Debug, Clone)]
pub struct Px4Cascade {
    cfg: Px4Config,
    /// Hover thrust, normalised.
    hover: f64,
    /// Scale of the yaw-rate PID gains (1 unless the yaw actuator's gain limit binds).
    yaw_rate_scale: f64,
    /// Effective yaw attitude gain `MC_YAW_P / MC_YAW_WEIGHT`, capped, (rad/s)/rad.
    yaw_att_gain: f64,
    /// Velocity integral, m/s^2.
    vel_int: [f64; 3],
    vel_rate: [DirtyDerivative; 3],
    /// Rate integral, normalised torque.
    rate_int: [f64; 3],
    gyro_rate: [DirtyDerivative; 3],
    /// Saturation of the last torque output, per axis: +1, -1 or 0.
    saturated: [f64; 3],
    thr_sp: [f64; 3],
    attitude_ref: [f64; 3],
    rate_sp: [f64; 3],
    torque_norm: [f64; 3],
}

/// The quaternion with non-negative real part among `q` and `-q`.
fn canonical(q: Quaternion<f64>) -> Quaternion<f64> {
    if q.w < 0.0 { -q } else { q }
}

/// PX4's `bodyzToAttitude`: the attitude whose z axis is `body_z` with heading `yaw` (Z-up).
fn body_z_to_attitude(body_z: Vector3<f64>, yaw: f64) -> UnitQuaternion<f64> {
    let z = if body_z.norm_squared() < f64::EPSILON {
        Vector3::z()
    } else {
        body_z.normalize()
    };
    let y_c = Vector3::new(-yaw.sin(), yaw.cos(), 0.0);
    let mut x = y_c.cross(&z);
    if z.z < 0.0 {
        x = -x;
    }
    if z.z.abs() < 1e-6 {
        x = Vector3::z();
    }
    let x = x.normalize();
    let y = z.cross(&x);
    let m = nalgebra::Matrix3::from_columns(&[x, y, z]);
    UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(m))
}

/// Limits the angle between `v` (unit) and the z axis to `max_tilt` rad (PX4 `limitTilt`).
fn limit_tilt(v: Vector3<f64>, max_tilt: f64) -> Vector3<f64> {
    let tilt = frames::tilt_of_axis(&v);
    if tilt <= max_tilt {
        return v;
    }
    let h = Vector3::new(v.x, v.y, 0.0);
    let hn = h.norm();
    if hn < 1e-12 {
        return Vector3::z();
    }
    h / hn * max_tilt.sin() + Vector3::z() * max_tilt.cos()
}

impl Px4Cascade {
    /// Builds the cascade for `af` at the control period `control_dt_s` (s); rejects an airframe
    /// without positive mass, inertia and torque limits, a thrust-to-weight ratio below 1.1, or
    /// whose hover thrust is not within `[mpc_thr_min, mpc_thr_max]`.
    pub fn new(cfg: &Px4Config, af: &AirframeInfo, control_dt_s: f64) -> Result<Self, ControllerError> {
        checks::rigid_airframe(NAME, af)?;
        checks::control_dt(NAME, control_dt_s)?;
        cfg.validate()?;
        let hover = cfg.mpc_thr_hover.unwrap_or(af.weight_n() / af.limits.u1_max_n);
        if !(hover > cfg.mpc_thr_min && hover < cfg.mpc_thr_max) {
            return Err(ControllerError::Airframe {
                name: NAME.into(),
                quantity: "limits.u1_max_n".into(),
                reason: format!(
                    "gives a hover thrust of {hover:.3} (m g / u1_max_n), outside (mpc_thr_min, mpc_thr_max) = \
                     ({}, {})",
                    cfg.mpc_thr_min, cfg.mpc_thr_max
                ),
            });
        }
        // Yaw: PX4's yaw-rate gain, in 1/s, is MC_YAWRATE_K MC_YAWRATE_P u4_max / J_z; keep it
        // within the limit of the rotors' yaw actuator, and the yaw attitude loop a quarter of it.
        let yaw_k = cfg.mc_rate_k[2] * cfg.mc_rate_p[2] * af.limits.u4_max_nm / af.inertia_kg_m2[2];
        let yaw_limit = authority::yaw_rate_gain_limit_1_s(af, control_dt_s);
        let yaw_rate_scale = (yaw_limit / yaw_k).min(1.0);
        let yaw_att_gain = if yaw_rate_scale < 1.0 {
            (cfg.mc_att_p[2] / cfg.mc_yaw_weight).min(0.25 * yaw_k * yaw_rate_scale)
        } else {
            cfg.mc_att_p[2] / cfg.mc_yaw_weight
        };
        let vel_dd = DirtyDerivative::new(1.0 / (std::f64::consts::TAU * VEL_DERIVATIVE_CUTOFF_HZ));
        let gyro_dd = DirtyDerivative::new(1.0 / (std::f64::consts::TAU * GYRO_DERIVATIVE_CUTOFF_HZ));
        Ok(Self {
            cfg: cfg.clone(),
            hover,
            yaw_rate_scale,
            yaw_att_gain,
            vel_int: [0.0; 3],
            vel_rate: [vel_dd; 3],
            rate_int: [0.0; 3],
            gyro_rate: [gyro_dd; 3],
            saturated: [0.0; 3],
            thr_sp: [0.0; 3],
            attitude_ref: [0.0; 3],
            rate_sp: [0.0; 3],
            torque_norm: [0.0; 3],
        })
    }

    /// Steps 1-3: the normalised thrust vector (world frame, Z-up).
    fn position_velocity(&mut self, input: &ControlInput<'_>) -> Vector3<f64> {
        let c = &self.cfg;
        let (m, r, dt) = (input.measurement, input.reference, input.dt_s);
        let g = input.airframe.gravity_m_s2;
        let pos = Vector3::from(m.position_m);
        let vel = Vector3::from(m.velocity_m_s);
        let e_p = Vector3::from(r.position_m) - pos;
        let mut v_sp = Vector3::new(c.mpc_xy_p * e_p.x, c.mpc_xy_p * e_p.y, c.mpc_z_p * e_p.z);
        if c.feedforward {
            v_sp = plus(v_sp, r.velocity_m_s);
        }
        let v_h = v_sp.x.hypot(v_sp.y);
        if v_h > c.mpc_xy_vel_max {
            v_sp.x *= c.mpc_xy_vel_max / v_h;
            v_sp.y *= c.mpc_xy_vel_max / v_h;
        }
        v_sp.z = v_sp.z.clamp(-c.mpc_z_vel_max_dn, c.mpc_z_vel_max_up);

        let p = [c.mpc_xy_vel_p_acc, c.mpc_xy_vel_p_acc, c.mpc_z_vel_p_acc];
        let i_gain = [c.mpc_xy_vel_i_acc, c.mpc_xy_vel_i_acc, c.mpc_z_vel_i_acc];
        let d = [c.mpc_xy_vel_d_acc, c.mpc_xy_vel_d_acc, c.mpc_z_vel_d_acc];
        let mut vel_err: [f64; 3] = std::array::from_fn(|k| v_sp[k] - vel[k]);
        let a_ff = if c.feedforward { r.acceleration_m_s2 } else { [0.0; 3] };
        let acc: [f64; 3] = std::array::from_fn(|k| {
            let v_dot = self.vel_rate[k].update(vel[k], dt);
            let a = p[k] * vel_err[k] + self.vel_int[k] - d[k] * v_dot;
            if a_ff[k] != 0.0 { a + a_ff[k] } else { a }
        });

        // Acceleration to thrust (PX4 `_accelerationControl`).
        let body_z = limit_tilt(
            Vector3::new(acc[0], acc[1], g).normalize(),
            c.mpc_tiltmax_air.to_radians(),
        );
        let collective = (acc[2] + g) * (self.hover / g) / body_z.z;
        let mut thr = body_z * collective;

        // Vertical anti-windup and saturation.
        if (thr.z <= c.mpc_thr_min && vel_err[2] <= 0.0) || (thr.z >= c.mpc_thr_max && vel_err[2] >= 0.0) {
            vel_err[2] = 0.0;
        }
        thr.z = thr.z.clamp(c.mpc_thr_min, c.mpc_thr_max);
        let thr_xy_max = (c.mpc_thr_max * c.mpc_thr_max - thr.z * thr.z).max(0.0).sqrt();
        let unsat = [thr.x, thr.y];
        let thr_h = thr.x.hypot(thr.y);
        if thr_h > thr_xy_max {
            thr.x *= thr_xy_max / thr_h;
            thr.y *= thr_xy_max / thr_h;
        }
        // Horizontal tracking anti-windup (Rundqwist 1990), in acceleration units.
        let arw_gain = 2.0 / c.mpc_xy_vel_p_acc;
        let to_acc = g / self.hover;
        vel_err[0] -= arw_gain * (unsat[0] - thr.x) * to_acc;
        vel_err[1] -= arw_gain * (unsat[1] - thr.y) * to_acc;
        for k in 0..3 {
            self.vel_int[k] += vel_err[k] * i_gain[k] * dt;
        }
        thr
    }

    /// Step 5: body-rate setpoint (rad/s) tracking `qd` from `q`, with the yaw-rate
    /// feed-forward `yaw_rate_rad_s` about the world z axis.
    fn attitude(&self, q: UnitQuaternion<f64>, qd: UnitQuaternion<f64>, yaw_rate_rad_s: f64) -> [f64; 3] {
        let c = &self.cfg;
        let e_z = q * Vector3::z();
        let e_z_d = qd * Vector3::z();
        let qd_red = match UnitQuaternion::rotation_between(&e_z, &e_z_d) {
            Some(red) if red.i.abs() <= 1.0 - 1e-5 && red.j.abs() <= 1.0 - 1e-5 => red * q,
            _ => qd,
        };
        let dyaw = canonical((qd_red.inverse() * qd).into_inner());
        let (w, z) = (dyaw.w.clamp(-1.0, 1.0), dyaw.k.clamp(-1.0, 1.0));
        let yaw_w = c.mc_yaw_weight;
        let partial = UnitQuaternion::from_quaternion(Quaternion::new(
            (yaw_w * w.acos()).cos(),
            0.0,
            0.0,
            (yaw_w * z.asin()).sin(),
        ));
        let qd_weighted = qd_red * partial;
        let qe = canonical((q.inverse() * qd_weighted).into_inner());
        let eq = 2.0 * qe.imag();
        let gains = [c.mc_att_p[0], c.mc_att_p[1], self.yaw_att_gain];
        let ff = if c.feedforward && yaw_rate_rad_s != 0.0 {
            q.inverse() * Vector3::z() * yaw_rate_rad_s
        } else {
            Vector3::zeros()
        };
        std::array::from_fn(|i| {
            let limit = c.mc_rate_max[i].to_radians();
            let w = gains[i] * eq[i];
            let w = if ff[i] != 0.0 { w + ff[i] } else { w };
            w.clamp(-limit, limit)
        })
    }

    /// Step 6: normalised torque for the rate setpoint.
    fn rate(&mut self, rate_sp: [f64; 3], gyro: [f64; 3], dt: f64) -> [f64; 3] {
        let c = &self.cfg;
        let mut out = [0.0; 3];
        for i in 0..3 {
            let mut e = rate_sp[i] - gyro[i];
            let accel = self.gyro_rate[i].update(gyro[i], dt);
            let k = c.mc_rate_k[i] * if i == 2 { self.yaw_rate_scale } else { 1.0 };
            out[i] = k * (c.mc_rate_p[i] * e + self.rate_int[i] - c.mc_rate_d[i] * accel);
            // Integral (PX4 `updateIntegral`), with the last step's saturation.
            if self.saturated[i] > 0.0 {
                e = e.min(0.0);
            } else if self.saturated[i] < 0.0 {
                e = e.max(0.0);
            }
            let f = e / I_FACTOR_RATE_DEG_S.to_radians();
            let i_factor = (1.0 - f * f).max(0.0);
            let next = self.rate_int[i] + i_factor * c.mc_rate_i[i] * e * dt;
            if next.is_finite() {
                self.rate_int[i] = next.clamp(-c.mc_rate_int_lim[i], c.mc_rate_int_lim[i]);
            }
        }
        out
    }
}

impl Controller for Px4Cascade {
    fn name(&self) -> &str {
        NAME
    }

    fn update(&mut self, input: &ControlInput<'_>) -> Result<Command, ControllerError> {
        let af = input.airframe;
        let m = input.measurement;
        let thr = self.position_velocity(input);
        let qd = body_z_to_attitude(thr, input.reference.yaw_rad);
        let q = frames::quat_from_euler_zyx(m.euler_rad);
        let rate_sp = self.attitude(q, qd, input.reference.yaw_rate_rad_s);
        let tau = self.rate(rate_sp, m.gyro_rad_s, input.dt_s);
        let l = &af.limits;
        let torque_max = [l.u2_max_nm, l.u3_max_nm, l.u4_max_nm];
        self.saturated = tau.map(|t| {
            if t >= 1.0 {
                1.0
            } else if t <= -1.0 {
                -1.0
            } else {
                0.0
            }
        });
        let u = [
            thr.norm() * l.u1_max_n,
            tau[0] * torque_max[0],
            tau[1] * torque_max[1],
            tau[2] * torque_max[2],
        ];
        self.thr_sp = thr.into();
        self.attitude_ref = frames::euler_zyx_from_rotation(&qd.to_rotation_matrix());
        self.rate_sp = rate_sp;
        self.torque_norm = tau;
        Ok(Command::Wrench(l.saturate(u)))
    }

    fn reset(&mut self) {
        *self = Self {
            cfg: self.cfg.clone(),
            hover: self.hover,
            yaw_rate_scale: self.yaw_rate_scale,
            yaw_att_gain: self.yaw_att_gain,
            vel_int: [0.0; 3],
            vel_rate: self.vel_rate.map(|mut f| {
                f.reset();
                f
            }),
            rate_int: [0.0; 3],
            gyro_rate: self.gyro_rate.map(|mut f| {
                f.reset();
                f
            }),
            saturated: [0.0; 3],
            thr_sp: [0.0; 3],
            attitude_ref: [0.0; 3],
            rate_sp: [0.0; 3],
            torque_norm: [0.0; 3],
        };
    }

    fn telemetry_names(&self) -> Vec<String> {
        TELEMETRY.iter().map(|s| s.to_string()).collect()
    }

    fn write_telemetry(&self, out: &mut [f64]) {
        out[0..3].copy_from_slice(&self.thr_sp);
        out[3..6].copy_from_slice(&self.attitude_ref);
        out[6..9].copy_from_slice(&self.rate_sp);
        out[9..12].copy_from_slice(&self.torque_norm);
    }

    fn attitude_reference(&self) -> Option<[f64; 3]> {
        Some(self.attitude_ref)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{CONTROL_DT, RigidBody, fly, hover_at, max_after, x_airframes};

    fn controller(af: &AirframeInfo) -> Px4Cascade {
        Px4Cascade::new(&Px4Config::default(), af, CONTROL_DT).expect("builds")
    }

    /// Overshoot of a unit step through the linear PX4 horizontal cascade with ideal attitude:
    /// `v_sp = P e`, `a = (P_v (v_sp - v) + int) / (1 + D_v)` (the D term on the measured
    /// acceleration), `int' = I_v (v_sp - v)`.
    fn linear_step_overshoot(c: &Px4Config) -> f64 {
        let (mut x, mut v, mut int, dt) = (0.0f64, 0.0, 0.0, 1e-4);
        let mut peak = 0.0f64;
        for _ in 0..200_000 {
            let ve = c.mpc_xy_p * (1.0 - x) - v;
            let a = (c.mpc_xy_vel_p_acc * ve + int) / (1.0 + c.mpc_xy_vel_d_acc);
            int += c.mpc_xy_vel_i_acc * ve * dt;
            v += a * dt;
            x += v * dt;
            peak = peak.max(x);
        }
        peak - 1.0
    }

    /// A 1 m step in x from hover. The position loop is first order with MPC_XY_P = 0.95 1/s
    /// behind a velocity loop about MPC_XY_VEL_P_ACC = 1.8 1/s, so 5 % of the step is left after
    /// about ln(20) / 0.95 + 1 / 1.8 = 3.7 s; asserted: within 5 cm after 6 s, within 1 cm after
    /// 10 s, altitude within 5 cm. The velocity integral makes the loop type 2, so the step
    /// overshoots: by 11 % in the linear model with ideal attitude
    /// ([`linear_step_overshoot`]); the attitude loop and the filters may add 3 points.
    #[test]
    fn tracks_a_one_metre_step() {
        for (name, af) in x_airframes() {
            let mut c = controller(&af);
            let start = RigidBody::at_rest([0.0, 0.0, 1.0], [0.0; 3]);
            let run = fly(&mut c, &af, start, hover_at([1.0, 0.0, 1.0]), 12.0);
            let target = nalgebra::Vector3::new(1.0, 0.0, 1.0);
            let err6 = max_after(&run, 6.0, |s| (s.body.p - target).norm());
            let err10 = max_after(&run, 10.0, |s| (s.body.p - target).norm());
            let overshoot = run.iter().map(|s| s.body.p.x).fold(f64::MIN, f64::max) - 1.0;
            let z_dev = max_after(&run, 0.0, |s| (s.body.p.z - 1.0).abs());
            let hover_u1 = max_after(&run, 10.0, |s| (s.u[0] / af.weight_n() - 1.0).abs());
            eprintln!(
                "{name}: px4 x step: |p-p_d| <= {err6:.2e} m after 6 s, {err10:.2e} m after 10 s, overshoot \
                 {:.2} %, |z-1| <= {z_dev:.3} m, |U1/mg - 1| <= {hover_u1:.2e} after 10 s",
                100.0 * overshoot
            );
            assert!(err6 < 0.05, "{name}: {err6} m after 6 s");
            assert!(err10 < 0.01, "{name}: {err10} m after 10 s");
            let predicted = linear_step_overshoot(&Px4Config::default());
            assert!(
                overshoot > predicted - 0.01 && overshoot < predicted + 0.03,
                "{name}: overshoot {overshoot}, linear model {predicted}"
            );
            assert!(z_dev < 0.05, "{name}: altitude deviation {z_dev}");
            assert!(hover_u1 < 0.01, "{name}: hover thrust off by {hover_u1}");
        }
    }

    /// A 30 m step: the tilt stays within MPC_TILTMAX_AIR (45 deg, with 5 deg for the attitude
    /// loop's lag), the speed within MPC_XY_VEL_MAX (12 m/s) plus the overshoot of the velocity
    /// integral, which charges while the acceleration is tilt-limited (PX4's anti-windup acts on
    /// thrust saturation only; in flight PX4 smooths setpoints with a trajectory generator, not
    /// modelled here): asserted below 20 %; and it gets there.
    #[test]
    fn respects_speed_and_tilt_limits() {
        for (name, af) in x_airframes() {
            let mut c = controller(&af);
            let start = RigidBody::at_rest([0.0, 0.0, 1.0], [0.0; 3]);
            let run = fly(&mut c, &af, start, hover_at([30.0, 0.0, 1.0]), 15.0);
            let speed = max_after(&run, 0.0, |s| s.body.v.x.hypot(s.body.v.y));
            let tilt = max_after(&run, 0.0, |s| s.body.tilt().to_degrees());
            let err = max_after(&run, 13.0, |s| (s.body.p.x - 30.0).abs());
            eprintln!(
                "{name}: 30 m step: speed <= {speed:.2} m/s, tilt <= {tilt:.1} deg, |x - 30| <= {err:.3} m after 13 s"
            );
            assert!(speed < 12.0 * 1.2, "{name}: speed {speed}");
            assert!(tilt < 50.0, "{name}: tilt {tilt}");
            assert!(err < 0.1, "{name}: {err} m from the target after 13 s");
        }
    }

    /// With MC_YAW_WEIGHT < 1 a combined tilt and yaw error is resolved tilt first: the rate
    /// setpoint's yaw share is smaller than with full weight.
    #[test]
    fn yaw_rate_is_fed_forward_about_the_world_z_axis() {
        let af = crate::testing::x_quad();
        let c = controller(&af);
        // Level and on target: the rate setpoint is the yaw rate itself.
        let q = UnitQuaternion::identity();
        assert_eq!(c.attitude(q, q, 0.5), [0.0, 0.0, 0.5]);
        // Rolled 0.4 rad: world z is (0, sin 0.4, cos 0.4) in the body frame.
        let q = UnitQuaternion::from_euler_angles(0.4, 0.0, 0.0);
        let w = c.attitude(q, q, 0.5);
        let expected = [0.0, 0.5 * 0.4f64.sin(), 0.5 * 0.4f64.cos()];
        for k in 0..3 {
            assert!((w[k] - expected[k]).abs() < 1e-12, "{w:?} vs {expected:?}");
        }
        let off = Px4Config {
            feedforward: false,
            ..Default::default()
        };
        let c = Px4Cascade::new(&off, &af, CONTROL_DT).expect("builds");
        assert_eq!(c.attitude(q, q, 0.5), [0.0; 3]);
    }

    /// On the figure eight the velocity and acceleration feed-forward leave PX4's own lag: its
    /// velocity D term acts on the measured acceleration, taking back `D a_d`, which the
    /// position and velocity gains turn into a position error of about `D a / (P_xy P_vel)`
    /// (a = 1.23 m/s^2 peak on the y axis): the largest error stays within twice that (the
    /// rest is the attitude lag), and at least 4 times below the error without feed-forward.
    #[test]
    fn feeds_the_trajectory_forward() {
        use crate::testing::{Sample, figure_eight, fly_with, max_after};
        let c = Px4Config::default();
        let a_max = 2.0 * (std::f64::consts::TAU / 8.0).powi(2);
        let bound = 2.0 * c.mpc_xy_vel_d_acc * a_max / (c.mpc_xy_p * c.mpc_xy_vel_p_acc);
        let err = |run: &[Sample]| {
            max_after(run, 16.0, |s| {
                (s.body.p - nalgebra::Vector3::from(figure_eight(s.t).position_m)).norm()
            })
        };
        for (name, af) in crate::testing::x_airframes() {
            let start = RigidBody::at_rest(figure_eight(0.0).position_m, [0.0; 3]);
            let with = err(&fly_with(
                &mut controller(&af),
                &af,
                &af,
                start.clone(),
                figure_eight,
                24.0,
            ));
            let without = err(&fly_with(
                &mut controller(&af),
                &af,
                &af,
                start,
                |t| crate::testing::hover_at(figure_eight(t).position_m),
                24.0,
            ));
            eprintln!("{name}: max error {with:.3} m with feed-forward (bound {bound:.3} m), {without:.3} m without");
            assert!(with < bound, "{name}: {with} m, bound {bound} m");
            assert!(with < without / 4.0, "{name}: {with} m vs {without} m");
        }
    }

    #[test]
    fn yaw_is_deprioritised() {
        let af = crate::testing::x_quad();
        let c = controller(&af);
        let q = UnitQuaternion::identity();
        let qd = UnitQuaternion::from_euler_angles(0.3, 0.0, 0.8);
        let weighted = c.attitude(q, qd, 0.0);
        let cfg = Px4Config {
            mc_yaw_weight: 1.0,
            ..Default::default()
        };
        let full = Px4Cascade::new(&cfg, &af, CONTROL_DT).expect("builds");
        let unweighted = full.attitude(q, qd, 0.0);
        eprintln!("rate setpoint, yaw weight 0.4: {weighted:?}; 1.0: {unweighted:?}");
        // The yaw gain is divided by the weight, so pure yaw errors are tracked at MC_YAW_P; here
        // the mixed error gives a roll-dominated command either way, and a different split.
        assert!(weighted[0].abs() > 0.5 * unweighted[0].abs());
        assert!((weighted[2] - unweighted[2]).abs() > 1e-3);
        // A pure yaw error is tracked at MC_YAW_P whatever the weight (PX4's compensation).
        let qd = UnitQuaternion::from_euler_angles(0.0, 0.0, 0.1);
        let w = c.attitude(q, qd, 0.0)[2];
        let expected = 2.8 * 2.0 * (0.4f64 * 0.05).sin() / 0.4;
        assert!((w - expected).abs() < 1e-9, "{w} vs {expected}");
    }

    #[test]
    fn rejects_what_it_cannot_fly() {
        let mut af = crate::testing::cf2x();
        af.inertia_kg_m2[2] = 0.0;
        let err = Px4Cascade::new(&Px4Config::default(), &af, CONTROL_DT).expect_err("rejected");
        assert!(err.to_string().contains("inertia_kg_m2[2]"), "{err}");
        let af = crate::testing::cf2x();
        let cfg = Px4Config {
            mpc_thr_hover: Some(1.5),
            ..Default::default()
        };
        let err = Px4Cascade::new(&cfg, &af, CONTROL_DT).expect_err("rejected");
        assert!(err.to_string().contains("px4.mpc_thr_hover"), "{err}");
        let cfg = Px4Config {
            mpc_thr_min: 0.5,
            ..Default::default()
        };
        // cf2x hovers at 1 / 2.25 = 0.44 of full thrust, below this thrust floor.
        let err = Px4Cascade::new(&cfg, &af, CONTROL_DT).expect_err("rejected");
        assert!(err.to_string().contains("hover thrust"), "{err}");
    }

    #[test]
    fn reset_returns_to_the_initial_state() {
        let af = crate::testing::x_quad();
        let run = |c: &mut Px4Cascade| {
            let start = RigidBody::at_rest([0.0, 0.0, 1.0], [0.0; 3]);
            fly(c, &af, start, hover_at([1.0, 0.5, 1.5]), 1.0)
                .into_iter()
                .map(|s| s.u)
                .collect::<Vec<_>>()
        };
        let mut c = controller(&af);
        let fresh = run(&mut c);
        assert_ne!(run(&mut c), fresh);
        c.reset();
        assert_eq!(run(&mut c), fresh);
    }
}
