//! Checks shared by the constructors of the alternative controllers (`geometric`, `px4`,
//! `open_loop`, `external`): what an airframe must offer and what a setting must be.

use std::fmt::Display;

use crate::check::{Checked, Invalid};
use crate::error::ControllerError;
use crate::types::AirframeInfo;

/// Smallest thrust-to-weight ratio `u1_max_n / (m g)` a position controller accepts: below it
/// there is no margin to climb or tilt.
pub const MIN_THRUST_TO_WEIGHT: f64 = 1.1;

fn airframe_error(name: &str, quantity: &str, reason: String) -> ControllerError {
    ControllerError::Airframe {
        name: name.into(),
        quantity: quantity.into(),
        reason,
    }
}

/// Checks that `af` can be flown by a wrench-commanding position controller: positive finite
/// mass, inertia and gravity, non-negative `u1_min_n`, a thrust-to-weight ratio of at least
/// [`MIN_THRUST_TO_WEIGHT`], and positive torque limits.
pub fn rigid_airframe(name: &str, af: &AirframeInfo) -> Result<(), ControllerError> {
    let positive = |v: f64| v.is_finite() && v > 0.0;
    if !positive(af.mass_kg) {
        return Err(airframe_error(
            name,
            "mass_kg",
            format!("must be positive and finite, got {}", af.mass_kg),
        ));
    }
    for (i, &j) in af.inertia_kg_m2.iter().enumerate() {
        if !positive(j) {
            return Err(airframe_error(
                name,
                &format!("inertia_kg_m2[{i}]"),
                format!("must be positive and finite, got {j}"),
            ));
        }
    }
    if !positive(af.gravity_m_s2) {
        return Err(airframe_error(
            name,
            "gravity_m_s2",
            format!("must be positive and finite, got {}", af.gravity_m_s2),
        ));
    }
    let l = &af.limits;
    if !(l.u1_min_n.is_finite() && l.u1_min_n >= 0.0) {
        return Err(airframe_error(
            name,
            "limits.u1_min_n",
            format!("must be non-negative and finite, got {}", l.u1_min_n),
        ));
    }
    let ratio = l.u1_max_n / af.weight_n();
    if !(ratio.is_finite() && ratio >= MIN_THRUST_TO_WEIGHT) {
        return Err(airframe_error(
            name,
            "limits.u1_max_n",
            format!(
                "gives a thrust-to-weight ratio of {ratio:.3} ({} N for a weight of {:.4} N); at least \
                 {MIN_THRUST_TO_WEIGHT} is needed to hover with a margin",
                l.u1_max_n,
                af.weight_n()
            ),
        ));
    }
    for (key, v) in [
        ("limits.u2_max_nm", l.u2_max_nm),
        ("limits.u3_max_nm", l.u3_max_nm),
        ("limits.u4_max_nm", l.u4_max_nm),
    ] {
        if !positive(v) {
            return Err(airframe_error(
                name,
                key,
                format!("must be positive and finite, got {v}"),
            ));
        }
    }
    Ok(())
}

/// Checks the control period handed to a constructor.
pub fn control_dt(name: &str, control_dt_s: f64) -> Result<(), ControllerError> {
    if control_dt_s.is_finite() && control_dt_s > 0.0 {
        Ok(())
    } else {
        Err(ControllerError::Failed {
            name: name.into(),
            reason: format!("needs a positive finite control period, got {control_dt_s} s"),
        })
    }
}

// The settings' range checks, in the wording this crate's messages have always had ("must be a
// positive finite number, got 0"; `crate::check` says "must be positive, got 0"), on the
// vocabulary of `crate::check`: each gives a `Checked`, composes with `check::each`, and becomes
// a `ControllerError::InvalidConfig` with `?`.

/// `v` is finite and greater than zero.
pub fn positive_number(key: impl Display, v: f64) -> Checked {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(Invalid::new(key, format!("must be a positive finite number, got {v}")))
    }
}

/// `v` is finite and not negative.
pub fn non_negative_number(key: impl Display, v: f64) -> Checked {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(Invalid::new(
            key,
            format!("must be a non-negative finite number, got {v}"),
        ))
    }
}

/// `v` is finite.
pub fn finite_number(key: impl Display, v: f64) -> Checked {
    if v.is_finite() {
        Ok(())
    } else {
        Err(Invalid::new(key, format!("must be finite, got {v}")))
    }
}

/// `v` is finite and within `[lo, hi]` (`lo` excluded when `open_lo`).
pub fn within(key: impl Display, v: f64, lo: f64, hi: f64, open_lo: bool) -> Checked {
    let ok = v.is_finite() && v <= hi && if open_lo { v > lo } else { v >= lo };
    if ok {
        Ok(())
    } else {
        let bracket = if open_lo { "(" } else { "[" };
        Err(Invalid::new(key, format!("must lie in {bracket}{lo}, {hi}], got {v}")))
    }
}
