//! Payloads: point masses the vehicle carries from `attach_s` (and drops at `release_s`), at an
//! offset in the base link frame. The controller is not told: it flies the airframe it was
//! built for, so a payload is a mass and balance mismatch that starts and ends mid-flight.
//!
//! While payloads are attached the plant flies the combined body: total mass, centre of mass
//! `c = (m c0 + sum m_p r_p) / M`, inertia about `c` by the parallel-axis theorem
//! `I = I0 + m (|d0|^2 1 - d0 d0^T) + sum m_p (|d_p|^2 1 - d_p d_p^T)` (`d` from `c`; the
//! payloads are points). The rigid and fast plants move the centre of mass (the rotors' arms
//! are taken about it, so an offset payload tips the vehicle); the paper plant, which has no
//! centre of mass, takes the mass and the inertia's diagonal.

use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

use crate::check::{Checked, Invalid, finite3, non_negative_at_most, norm_at_most, positive_at_most};
use crate::limits as lim;

/// One `[[payloads]]` entry.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Payload {
    /// Mass, kg.
    pub mass_kg: f64,
    /// Where it hangs, base link frame (x forward, y left, z up), m.
    #[serde(default)]
    pub offset_m: [f64; 3],
    /// When it is attached, s (0: carried from the start).
    #[serde(default)]
    pub attach_s: f64,
    /// When it is released, s (none: carried to the end).
    #[serde(default)]
    pub release_s: Option<f64>,
}

impl Payload {
    /// True while it is carried: `attach_s <= t < release_s`.
    pub fn carried_at(&self, t_s: f64) -> bool {
        t_s >= self.attach_s && self.release_s.is_none_or(|r| t_s < r)
    }
}

/// Mass, centre of mass (base link frame, m) and inertia about it (kg m^2) of a body.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MassProps {
    /// Mass, kg.
    pub mass_kg: f64,
    /// Centre of mass, base link frame, m.
    pub com_m: [f64; 3],
    /// Inertia about the centre of mass, body axes, kg m^2.
    pub inertia_kg_m2: [[f64; 3]; 3],
}

impl MassProps {
    /// `self` with the point masses `carried` (mass kg, offset m) added.
    pub fn with(&self, carried: &[(f64, [f64; 3])]) -> MassProps {
        if carried.is_empty() {
            return *self;
        }
        let total = self.mass_kg + carried.iter().map(|(m, _)| m).sum::<f64>();
        let mut c = Vector3::from(self.com_m) * self.mass_kg;
        for (m, r) in carried {
            c += Vector3::from(*r) * *m;
        }
        c /= total;
        let shift = |m: f64, p: Vector3<f64>| {
            let d = p - c;
            (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * m
        };
        let i0 = self.inertia_kg_m2;
        let mut i = Matrix3::from_fn(|r, k| i0[r][k]) + shift(self.mass_kg, Vector3::from(self.com_m));
        for (m, r) in carried {
            i += shift(*m, Vector3::from(*r));
        }
        MassProps {
            mass_kg: total,
            com_m: c.into(),
            inertia_kg_m2: std::array::from_fn(|r| std::array::from_fn(|k| i[(r, k)])),
        }
    }
}

/// The payloads carried at `t_s`, as (mass kg, offset m), into `out`; returns a key of which
/// ones (bit i for payload i, the first 64) so that a change is cheap to see.
pub fn carried(payloads: &[Payload], t_s: f64, out: &mut Vec<(f64, [f64; 3])>) -> u64 {
    out.clear();
    let mut key = 0u64;
    for (i, p) in payloads.iter().enumerate() {
        if p.carried_at(t_s) {
            out.push((p.mass_kg, p.offset_m));
            key |= 1 << i;
        }
    }
    key
}

/// Most payloads of one scenario.
pub const MAX_PAYLOADS: usize = 64;

/// Checks each payload: mass in (0, MAX_MASS_KG], offset within MAX_SIZE_M, attach in
/// [0, MAX_DURATION_S], release after attach.
pub fn validate(payloads: &[Payload]) -> Checked {
    if payloads.len() > MAX_PAYLOADS {
        return Err(Invalid::new(
            "payloads",
            format!("{} payloads: at most {MAX_PAYLOADS}", payloads.len()),
        ));
    }
    for (i, p) in payloads.iter().enumerate() {
        let key = |k: &str| format!("payloads[{i}].{k}");
        positive_at_most(key("mass_kg"), p.mass_kg, lim::MAX_MASS_KG, "kg")?;
        finite3(&key("offset_m"), &p.offset_m)?;
        norm_at_most(&key("offset_m"), &p.offset_m, lim::MAX_SIZE_M, "m")?;
        non_negative_at_most(key("attach_s"), p.attach_s, lim::MAX_DURATION_S, "s")?;
        if let Some(r) = p.release_s {
            non_negative_at_most(key("release_s"), r, lim::MAX_DURATION_S, "s")?;
            if r <= p.attach_s {
                return Err(Invalid::new(
                    key("release_s"),
                    format!("{r} s: must be after attach_s = {} s", p.attach_s),
                ));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn combined_mass_properties_follow_the_parallel_axis_theorem() {
        let body = MassProps {
            mass_kg: 1.0,
            com_m: [0.0; 3],
            inertia_kg_m2: [[0.01, 0.0, 0.0], [0.0, 0.01, 0.0], [0.0, 0.0, 0.02]],
        };
        assert_eq!(body.with(&[]), body);
        // 0.25 kg at 0.5 m forward: the centre moves to 0.1 m; about it the body (1 kg at
        // 0.1 m) and the payload (0.25 kg at 0.4 m) add 0.01 + 0.04 = 0.05 kg m^2 to Iyy, Izz.
        let c = body.with(&[(0.25, [0.5, 0.0, 0.0])]);
        assert_eq!(c.mass_kg, 1.25);
        assert!((c.com_m[0] - 0.1).abs() < 1e-15);
        assert!((c.inertia_kg_m2[0][0] - 0.01).abs() < 1e-15);
        assert!((c.inertia_kg_m2[1][1] - 0.06).abs() < 1e-15);
        assert!((c.inertia_kg_m2[2][2] - 0.07).abs() < 1e-15);
    }

    #[test]
    fn a_payload_is_carried_from_attach_to_release_and_bad_ones_name_the_key() {
        let p = Payload {
            mass_kg: 0.1,
            offset_m: [0.0; 3],
            attach_s: 1.0,
            release_s: Some(2.0),
        };
        assert!(!p.carried_at(0.99) && p.carried_at(1.0) && p.carried_at(1.99) && !p.carried_at(2.0));
        let mut out = Vec::new();
        assert_eq!(carried(&[p.clone(), p.clone()], 1.5, &mut out), 0b11);
        assert_eq!(out.len(), 2);
        let bad = Payload {
            release_s: Some(0.5),
            ..p
        };
        assert_eq!(validate(&[bad]).unwrap_err().key, "payloads[0].release_s");
    }
}
