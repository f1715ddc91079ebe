//! Parameter mismatch: the plant flies a perturbed airframe while the controller is built for
//! the nominal one (the question "how wrong may the model be").
//!
//! `[mismatch]` scales the flown airframe's mass, inertia (per body axis), rotor thrust and
//! drag-torque coefficients and motor time constants; the controller's [`AirframeInfo`] stays
//! the nominal file's (or the `[vehicle]` constants on the paper plant, where only mass and
//! inertia exist). With every scale 1 (the default) nothing changes. The inertia tensor is
//! scaled as `I'_ij = sqrt(s_i s_j) I_ij`, which keeps it symmetric positive definite and scales
//! each principal moment on a diagonal tensor by its axis's factor.

use std::borrow::Cow;

use quadsim_controllers::AirframeInfo;
use serde::{Deserialize, Serialize};

use crate::airframe::Airframe;
use crate::check::{Checked, Invalid, positive_at_most};

/// Largest scale factor of `[mismatch]` (and the inverse of the smallest).
pub const MAX_SCALE: f64 = 10.0;

/// `[mismatch]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct MismatchConfig {
    /// Flown mass over the nominal, dimensionless.
    pub mass_scale: f64,
    /// Flown moment of inertia over the nominal, per body axis x, y, z, dimensionless.
    pub inertia_scale: [f64; 3],
    /// Flown rotor thrust coefficient over the nominal, every rotor, dimensionless (rigid and
    /// fast plants).
    pub thrust_coefficient_scale: f64,
    /// Flown rotor drag-torque coefficient over the nominal, every rotor, dimensionless (rigid
    /// and fast plants).
    pub torque_coefficient_scale: f64,
    /// Flown motor time constant over the nominal, every rotor, dimensionless (rigid and fast
    /// plants).
    pub motor_time_constant_scale: f64,
}

impl Default for MismatchConfig {
    fn default() -> Self {
        Self {
            mass_scale: 1.0,
            inertia_scale: [1.0; 3],
            thrust_coefficient_scale: 1.0,
            torque_coefficient_scale: 1.0,
            motor_time_constant_scale: 1.0,
        }
    }
}

impl MismatchConfig {
    /// True when the plant flies the nominal airframe.
    pub fn is_nominal(&self) -> bool {
        *self == Self::default()
    }

    /// Whether a scale that only the rotor plants have is set.
    fn scales_rotors(&self) -> Option<&'static str> {
        [
            ("mismatch.thrust_coefficient_scale", self.thrust_coefficient_scale),
            ("mismatch.torque_coefficient_scale", self.torque_coefficient_scale),
            ("mismatch.motor_time_constant_scale", self.motor_time_constant_scale),
        ]
        .into_iter()
        .find(|(_, v)| *v != 1.0)
        .map(|(k, _)| k)
    }

    /// The airframe the rigid and fast plants fly (`nominal` itself when nothing is scaled).
    pub fn flown<'a>(&self, nominal: &'a Airframe) -> Cow<'a, Airframe> {
        if self.is_nominal() {
            return Cow::Borrowed(nominal);
        }
        let mut af = nominal.clone();
        af.mass_kg *= self.mass_scale;
        af.inertia_kg_m2 = scale_inertia(nominal.inertia_kg_m2, self.inertia_scale);
        for r in &mut af.rotors {
            r.thrust_coeff_n_s2 *= self.thrust_coefficient_scale;
            r.torque_coeff_nm_s2 *= self.torque_coefficient_scale;
            r.time_constant_s *= self.motor_time_constant_scale;
            r.time_constant_down_s *= self.motor_time_constant_scale;
        }
        Cow::Owned(af)
    }

    /// The `[vehicle]` constants the paper plant flies (mass and inertia scaled).
    pub fn flown_vehicle(&self, nominal: &AirframeInfo) -> AirframeInfo {
        let mut v = nominal.clone();
        v.mass_kg *= self.mass_scale;
        for (i, s) in v.inertia_kg_m2.iter_mut().zip(self.inertia_scale) {
            *i *= s;
        }
        v
    }
}

fn scale_inertia(i: [[f64; 3]; 3], s: [f64; 3]) -> [[f64; 3]; 3] {
    let mut out = i;
    for (r, row) in out.iter_mut().enumerate() {
        for (c, v) in row.iter_mut().enumerate() {
            *v *= (s[r] * s[c]).sqrt();
        }
    }
    out
}

/// Checks each scale is in [1 / MAX_SCALE, MAX_SCALE]; on the paper plant (`rotors` false)
/// the rotor scales must stay 1.
pub fn validate(c: &MismatchConfig, rotors: bool) -> Checked {
    let min = 1.0 / MAX_SCALE;
    let check = |key: String, v: f64| {
        positive_at_most(&key, v, MAX_SCALE, "")?;
        if v < min {
            return Err(Invalid::new(key, format!("{v}: at least {min} (1 / MAX_SCALE)")));
        }
        Ok(())
    };
    check("mismatch.mass_scale".into(), c.mass_scale)?;
    for (k, v) in c.inertia_scale.iter().enumerate() {
        check(format!("mismatch.inertia_scale[{k}]"), *v)?;
    }
    check("mismatch.thrust_coefficient_scale".into(), c.thrust_coefficient_scale)?;
    check("mismatch.torque_coefficient_scale".into(), c.torque_coefficient_scale)?;
    check("mismatch.motor_time_constant_scale".into(), c.motor_time_constant_scale)?;
    if !rotors && let Some(key) = c.scales_rotors() {
        return Err(Invalid::new(
            key,
            "the paper plant has no rotors (it takes the wrench directly): use plant.kind = \"rigid\" or \"fast\"",
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The motor time-constant scale applies to spin-up and spin-down alike.
    #[test]
    fn both_motor_time_constants_scale() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../urdf/x_quad.urdf");
        let mut nominal = crate::airframe::load(&path).expect("x_quad");
        nominal.rotors[0].time_constant_down_s = 0.05;
        let m = MismatchConfig {
            motor_time_constant_scale: 2.0,
            ..MismatchConfig::default()
        };
        let flown = m.flown(&nominal);
        assert_eq!(flown.rotors[0].time_constant_s, 2.0 * nominal.rotors[0].time_constant_s);
        assert_eq!(flown.rotors[0].time_constant_down_s, 0.1);
    }

    #[test]
    fn the_inertia_scales_per_axis_and_stays_symmetric() {
        let i = [[2.0, 0.1, 0.0], [0.1, 3.0, 0.2], [0.0, 0.2, 4.0]];
        let o = scale_inertia(i, [4.0, 1.0, 9.0]);
        assert_eq!(o[0][0], 8.0);
        assert_eq!(o[1][1], 3.0);
        assert_eq!(o[2][2], 36.0);
        assert_eq!(o[0][1], o[1][0]);
        assert!((o[0][1] - 0.2).abs() < 1e-15 && (o[1][2] - 0.6).abs() < 1e-15);
    }

    #[test]
    fn bounds_and_the_paper_plant_name_the_key() {
        let c = MismatchConfig {
            mass_scale: 0.05,
            ..Default::default()
        };
        assert_eq!(validate(&c, true).unwrap_err().key, "mismatch.mass_scale");
        let c = MismatchConfig {
            inertia_scale: [1.0, 11.0, 1.0],
            ..Default::default()
        };
        assert_eq!(validate(&c, true).unwrap_err().key, "mismatch.inertia_scale[1]");
        let c = MismatchConfig {
            motor_time_constant_scale: 2.0,
            ..Default::default()
        };
        assert!(validate(&c, true).is_ok());
        assert_eq!(
            validate(&c, false).unwrap_err().key,
            "mismatch.motor_time_constant_scale"
        );
    }
}
