//! Cascade position loop (38) and the attitude reference (39).

use serde::{Deserialize, Serialize};

use crate::filter::DirtyDerivative;
use crate::types::{AirframeInfo, Measurement, Reference};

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
    /// Default 35 (ours; the paper's references stay within 27 deg): beyond it the small-angle
    /// model of (3) and the inversion (39) lose their meaning, and after an upset or under a
    /// torque fault that takes most of the authority the position loop would ask for tilts
    /// the attitude loop cannot follow. [`crate::paper::ItsmcConfig::for_airframe`] lowers it
    /// further where holding the altitude at that tilt would need more than 80 % of the
    /// maximum thrust.
    pub max_tilt_deg: f64,
}

/// Eq. (39) below the thrust floor (see [`ReferenceFilterConfig::low_thrust`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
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
            max_tilt_deg: 35.0,
        }
    }
}

/// References of the four inner channels (z, roll, pitch, yaw) with their first and second
/// time derivatives (m, rad and their rates).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ChannelReference {
    /// z_d, phi_d, theta_d, psi_d.
    pub value: [f64; 4],
    /// Their first derivatives.
    pub rate: [f64; 4],
    /// Their second derivatives.
    pub accel: [f64; 4],
}

/// The outer loop: position error -> commanded horizontal acceleration (38) -> roll and pitch
/// references (39), with dirty derivatives of phi_d and theta_d for the inner loop.
#[derive(Debug, Clone)]
pub struct OuterLoop {
    cfg: PositionLoopConfig,
    filter: ReferenceFilterConfig,
    integral: [f64; 2],
    delta_rate: [DirtyDerivative; 2],
    angle_rate: [DirtyDerivative; 2],
    angle_accel: [DirtyDerivative; 2],
    /// The last (roll, pitch) reference computed with U1 at or above the floor, rad.
    held: (f64, f64),
}

impl OuterLoop {
    /// A loop with the given gains and reference-derivative filter.
    pub fn new(cfg: &PositionLoopConfig, filter: &ReferenceFilterConfig) -> Self {
        let dd = |tau| [DirtyDerivative::new(tau), DirtyDerivative::new(tau)];
        Self {
            cfg: cfg.clone(),
            filter: filter.clone(),
            integral: [0.0; 2],
            delta_rate: dd(cfg.derivative_tau_s),
            angle_rate: dd(filter.tau_s),
            angle_accel: dd(filter.tau_s),
            held: (0.0, 0.0),
        }
    }

    /// Forgets integrals and filter states.
    pub fn reset(&mut self) {
        self.integral = [0.0; 2];
        self.held = (0.0, 0.0);
        for f in self
            .delta_rate
            .iter_mut()
            .chain(&mut self.angle_rate)
            .chain(&mut self.angle_accel)
        {
            f.reset();
        }
    }

    /// Commanded horizontal acceleration (x, y), m/s^2, from eq. (38).
    fn acceleration(&mut self, meas: &Measurement, reference: &Reference, dt_s: f64) -> [f64; 2] {
        let mut acc = [0.0; 2];
        for (k, a) in acc.iter_mut().enumerate() {
            let delta = self.cfg.kp_out[k] * (reference.position_m[k] - meas.position_m[k]) - meas.velocity_m_s[k];
            let ff = self.cfg.feedforward;
            let delta = if ff {
                feedforward(delta, reference.velocity_m_s[k])
            } else {
                delta
            };
            let d_delta = self.delta_rate[k].update(delta, dt_s);
            let raw = self.cfg.kp_in[k] * delta + self.cfg.ki_in[k] * self.integral[k] + self.cfg.kd_in[k] * d_delta;
            let raw = if ff {
                feedforward(raw, reference.acceleration_m_s2[k])
            } else {
                raw
            };
            *a = raw.clamp(-self.cfg.max_accel_m_s2, self.cfg.max_accel_m_s2);
            // Integrate only while the output is not clamped (conditional anti-windup).
            if raw == *a {
                self.integral[k] += dt_s * delta;
            }
        }
        acc
    }

    /// Runs one step: returns the references of the z, roll, pitch and yaw channels.
    ///
    /// `last_thrust_n` is the last applied U1 (eq. (39) divides by it).
    pub fn update(
        &mut self,
        meas: &Measurement,
        reference: &Reference,
        last_thrust_n: f64,
        af: &AirframeInfo,
        dt_s: f64,
    ) -> ChannelReference {
        let [ax, ay] = self.acceleration(meas, reference, dt_s);
        let (roll, pitch) = self.guarded_reference(ax, ay, meas.euler_rad[2], last_thrust_n, af);
        let mut out = ChannelReference {
            value: [reference.position_m[2], roll, pitch, reference.yaw_rad],
            ..Default::default()
        };
        // Trajectory feed-forward of the yaw channel (zero for steps). The z channel's rate and
        // acceleration are NOT fed forward: the vertical velocity of linear waypoints steps at
        // every waypoint, and feeding it to the ITSMC z channel tilted the flagship
        // (obstacle_gusts, proposed) to 90 deg at t = 10.03 s (measured, issue 10).
        out.rate[3] = reference.yaw_rate_rad_s;
        for k in 0..2 {
            let rate = self.angle_rate[k].update(out.value[k + 1], dt_s);
            out.rate[k + 1] = rate;
            let accel = self.angle_accel[k].update(rate, dt_s);
            if self.filter.feedforward_accel {
                out.accel[k + 1] = accel;
            }
        }
        out
    }
}

impl OuterLoop {
    /// Eq. (39) with the low-thrust rule of [`ReferenceFilterConfig::low_thrust`]: never
    /// +-90 deg from a vanishing U1 and never NaN (a non-finite U1 counts as below the floor).
    fn guarded_reference(&mut self, ax: f64, ay: f64, yaw_rad: f64, thrust_n: f64, af: &AirframeInfo) -> (f64, f64) {
        let floor = self.filter.thrust_floor_fraction * af.weight_n();
        let valid = thrust_n.is_finite() && thrust_n >= floor;
        let max = self.filter.max_tilt_deg.to_radians();
        let clip = |(r, p): (f64, f64)| (r.clamp(-max, max), p.clamp(-max, max));
        let out = match (valid, self.filter.low_thrust) {
            (true, _) => clip(attitude_reference(ax, ay, yaw_rad, thrust_n, af.mass_kg)),
            (false, LowThrust::Floor) => clip(attitude_reference(ax, ay, yaw_rad, floor, af.mass_kg)),
            (false, LowThrust::Hold) => self.held,
        };
        if out.0.is_finite() && out.1.is_finite() {
            if valid {
                self.held = out;
            }
            out
        } else {
            self.held
        }
    }
}

/// Trajectory feed-forward (issue 10): `x + term`, or `x` unchanged when the reference has no
/// such derivative, so that the paper's step references give bit-identical commands.
fn feedforward(x: f64, term: f64) -> f64 {
    if term != 0.0 { x + term } else { x }
}

/// Eq. (39): roll and pitch (rad) that tilt the thrust `thrust_n` to give the horizontal
/// acceleration (ax, ay) m/s^2 at yaw `yaw_rad`. The asin arguments are clipped to [-1, 1].
pub fn attitude_reference(ax: f64, ay: f64, yaw_rad: f64, thrust_n: f64, mass_kg: f64) -> (f64, f64) {
    let (s, c) = yaw_rad.sin_cos();
    let u1 = thrust_n.max(f64::MIN_POSITIVE);
    let roll = (mass_kg * (ax * s - ay * c) / u1).clamp(-1.0, 1.0).asin();
    let pitch = (mass_kg * (ax * c + ay * s) / (u1 * roll.cos()))
        .clamp(-1.0, 1.0)
        .asin();
    (roll, pitch)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Feeding (39)'s angles back into eq. (1)'s translational rows gives the commanded
    /// horizontal acceleration.
    #[test]
    fn attitude_reference_inverts_the_translational_dynamics() {
        let (m, u1, yaw) = (0.74, 8.0, 0.3);
        let (ax, ay) = (1.2, -0.7);
        let (phi, theta) = attitude_reference(ax, ay, yaw, u1, m);
        let a = crate::frames::body_z_from_euler_zyx([phi, theta, yaw]) * (u1 / m);
        let (x_dd, y_dd) = (a.x, a.y);
        assert!((x_dd - ax).abs() < 1e-12 && (y_dd - ay).abs() < 1e-12, "{x_dd} {y_dd}");
    }

    fn loop_with(low_thrust: LowThrust) -> OuterLoop {
        let filter = ReferenceFilterConfig {
            low_thrust,
            ..Default::default()
        };
        OuterLoop::new(&PositionLoopConfig::default(), &filter)
    }

    /// Eq. (39) at U1 = 0, U1 = NaN and a tiny U1: never NaN, never +-90 deg; the floor gives
    /// the tilt the floor thrust 0.5 m g would need, the hold keeps the last valid reference.
    #[test]
    fn low_or_invalid_thrust_gives_bounded_references() {
        let af = AirframeInfo::paper();
        let meas = Measurement {
            velocity_m_s: [-0.05, 0.02, 0.0],
            ..Default::default()
        };
        let reference = Reference {
            position_m: [0.0, 0.0, 1.0],
            yaw_rad: 0.0,
            ..Default::default()
        };
        let max = ReferenceFilterConfig::default().max_tilt_deg.to_radians();
        for mode in [LowThrust::Floor, LowThrust::Hold] {
            let mut outer = loop_with(mode);
            let valid = outer.update(&meas, &reference, af.weight_n(), &af, 0.0025);
            for thrust in [0.0, f64::NAN, 1e-300, -1.0] {
                let r = outer.update(&meas, &reference, thrust, &af, 0.0025);
                for v in [r.value[1], r.value[2]] {
                    assert!(v.is_finite() && v.abs() <= max, "{mode:?} U1 = {thrust}: {r:?}");
                }
                if mode == LowThrust::Hold {
                    assert_eq!((r.value[1], r.value[2]), (valid.value[1], valid.value[2]));
                } else {
                    // a = 7 (0.05, -0.02) m/s^2 tilted by the floor thrust 0.5 m g.
                    let g_floor = 0.5 * 9.81;
                    let roll = (0.14f64 / g_floor).asin();
                    let pitch = (0.35 / (g_floor * roll.cos())).asin();
                    assert!(
                        (r.value[1] - roll).abs() < 1e-9 && (r.value[2] - pitch).abs() < 1e-9,
                        "{r:?}"
                    );
                }
            }
        }
        // A huge commanded acceleration is clipped at the tilt limit, not at 90 deg.
        let mut outer = loop_with(LowThrust::Floor);
        let far = Reference {
            position_m: [1000.0, 0.0, 1.0],
            yaw_rad: 0.0,
            ..Default::default()
        };
        let r = outer.update(&Measurement::default(), &far, af.weight_n(), &af, 0.0025);
        assert!((r.value[2] - max).abs() < 1e-12, "{r:?}");
    }

    #[test]
    fn default_cascade_is_the_paper_pd_law() {
        let cfg = PositionLoopConfig::default();
        let mut outer = OuterLoop::new(&cfg, &ReferenceFilterConfig::default());
        let meas = Measurement {
            position_m: [0.2, -0.1, 0.0],
            velocity_m_s: [0.05, 0.02, 0.0],
            ..Default::default()
        };
        let reference = Reference {
            position_m: [1.0, 1.0, 1.0],
            yaw_rad: 0.0,
            ..Default::default()
        };
        let acc = outer.acceleration(&meas, &reference, 0.0025);
        assert!((acc[0] - (2.5 * 0.8 - 7.0 * 0.05)).abs() < 1e-12);
        assert!((acc[1] - (2.5 * 1.1 - 7.0 * 0.02)).abs() < 1e-12);
    }
}
