//! Cascade position loop (38) and the attitude reference (39).

use crate::config::{LowThrust, PositionLoopConfig, ReferenceFilterConfig};
use crate::filter::DirtyDerivative;
use crate::types::{AirframeInfo, Measurement, Reference};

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
