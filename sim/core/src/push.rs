//! Pushes: external forces and torques on the vehicle (a hand, a tether, a collision not
//! modelled as one), each constant over a window: a short one is an impulse (force times
//! duration), a long one a step.
//!
//! `[[pushes]]` entries add up. A `world` push keeps its direction in the world frame, a
//! `body` push turns with the vehicle; the force acts at the centre of mass. All three plants
//! take them: the rigid and fast plants add the force to the body's and the torque to the
//! rotors', the paper plant adds `F / m` to its translational and `tau_i / I_i` to its angular
//! accelerations.

use nalgebra::{UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use crate::check::{Checked, finite3, non_negative_at_most, norm_at_most, positive_at_most};
use crate::limits as lim;

/// Largest push force, N.
pub const MAX_PUSH_FORCE_N: f64 = 1e4;
/// Largest push torque, N m.
pub const MAX_PUSH_TORQUE_NM: f64 = 1e3;

/// The frame a push is given in.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum PushFrame {
    /// World axes (Z up): the direction stays put while the vehicle turns.
    #[default]
    World,
    /// Body axes (x forward, y left, z up): the direction turns with the vehicle.
    Body,
}

/// One `[[pushes]]` entry.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Push {
    /// Frame of `force_n` and `torque_nm`.
    #[serde(default)]
    pub frame: PushFrame,
    /// Force at the centre of mass, N.
    #[serde(default)]
    pub force_n: [f64; 3],
    /// Torque about the centre of mass, N m.
    #[serde(default)]
    pub torque_nm: [f64; 3],
    /// Onset, s.
    pub start_s: f64,
    /// How long it pushes, s (> 0): its impulse is `force_n * duration_s`.
    pub duration_s: f64,
}

/// The pushes acting at one instant, resolved: what the plants add.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PushNow {
    /// Force at the centre of mass, world frame, N.
    pub force_world_n: [f64; 3],
    /// Torque about the centre of mass, body frame, N m.
    pub torque_body_nm: [f64; 3],
}

/// The sum of the pushes of `pushes` acting at `t_s`, for a vehicle at attitude
/// `quaternion` (w, x, y, z; body to world).
pub fn at(pushes: &[Push], t_s: f64, quaternion: [f64; 4]) -> PushNow {
    let mut now = PushNow::default();
    let acting = pushes
        .iter()
        .filter(|p| t_s >= p.start_s && t_s < p.start_s + p.duration_s);
    let mut q = None;
    for p in acting {
        let q = *q.get_or_insert_with(|| {
            let [w, x, y, z] = quaternion;
            UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(w, x, y, z))
        });
        let (f, t) = (Vector3::from(p.force_n), Vector3::from(p.torque_nm));
        let (f_w, t_b) = match p.frame {
            PushFrame::World => (f, q.inverse_transform_vector(&t)),
            PushFrame::Body => (q.transform_vector(&f), t),
        };
        for j in 0..3 {
            now.force_world_n[j] += f_w[j];
            now.torque_body_nm[j] += t_b[j];
        }
    }
    now
}

/// Checks every push: finite vectors within [`MAX_PUSH_FORCE_N`] and [`MAX_PUSH_TORQUE_NM`],
/// onset in [0, MAX_DURATION_S], duration in (0, MAX_DURATION_S].
pub fn validate(pushes: &[Push]) -> Checked {
    for (i, p) in pushes.iter().enumerate() {
        let key = |k: &str| format!("pushes[{i}].{k}");
        finite3(&key("force_n"), &p.force_n)?;
        finite3(&key("torque_nm"), &p.torque_nm)?;
        norm_at_most(&key("force_n"), &p.force_n, MAX_PUSH_FORCE_N, "N")?;
        norm_at_most(&key("torque_nm"), &p.torque_nm, MAX_PUSH_TORQUE_NM, "N m")?;
        non_negative_at_most(key("start_s"), p.start_s, lim::MAX_DURATION_S, "s")?;
        positive_at_most(key("duration_s"), p.duration_s, lim::MAX_DURATION_S, "s")?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn push(frame: PushFrame) -> Push {
        Push {
            frame,
            force_n: [1.0, 0.0, 0.0],
            torque_nm: [0.0, 0.0, 2.0],
            start_s: 1.0,
            duration_s: 0.5,
        }
    }

    #[test]
    fn a_push_acts_over_its_window_only_and_pushes_add() {
        let q = [1.0, 0.0, 0.0, 0.0];
        let p = [push(PushFrame::World), push(PushFrame::World)];
        assert_eq!(at(&p, 0.999, q), PushNow::default());
        assert_eq!(at(&p, 1.0, q).force_world_n, [2.0, 0.0, 0.0]);
        assert_eq!(at(&p, 1.499, q).torque_body_nm, [0.0, 0.0, 4.0]);
        assert_eq!(at(&p, 1.5, q), PushNow::default());
    }

    #[test]
    fn frames_turn_with_the_vehicle_or_stay() {
        // Yawed by +90 deg: body x is world y.
        let h = std::f64::consts::FRAC_1_SQRT_2;
        let q = [h, 0.0, 0.0, h];
        let body = at(&[push(PushFrame::Body)], 1.2, q);
        assert!((body.force_world_n[1] - 1.0).abs() < 1e-15 && body.force_world_n[0].abs() < 1e-15);
        assert_eq!(body.torque_body_nm, [0.0, 0.0, 2.0]);
        let world = at(&[push(PushFrame::World)], 1.2, q);
        assert_eq!(world.force_world_n, [1.0, 0.0, 0.0]);
        // A torque about world z is about body z when the vehicle is only yawed.
        assert!((world.torque_body_nm[2] - 2.0).abs() < 1e-15);
    }

    #[test]
    fn bad_pushes_name_the_key() {
        let mut p = push(PushFrame::World);
        p.duration_s = 0.0;
        assert_eq!(validate(&[p.clone()]).unwrap_err().key, "pushes[0].duration_s");
        p.duration_s = 1.0;
        p.force_n = [f64::NAN, 0.0, 0.0];
        assert!(validate(&[p.clone()]).unwrap_err().key.starts_with("pushes[0].force_n"));
        p.force_n = [2e4, 0.0, 0.0];
        assert!(validate(&[p]).unwrap_err().key.starts_with("pushes[0].force_n"));
    }
}
