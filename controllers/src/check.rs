//! One validation vocabulary: [`Invalid`] (dotted key, reason) and the range checks that the
//! validators of the simulator (scenario, wind, world, sensors, faults, airframe) and of the
//! controllers use; a plugin's own settings can use them too. An [`Invalid`] becomes a
//! [`ControllerError::InvalidConfig`](crate::ControllerError::InvalidConfig) with `?`.
//!
//! One set of rules for NaN and infinity: every check rejects NaN and both infinities, except
//! [`positive_or_off`], where `+inf` means "this criterion is off" (crash limits).
//! The documented upper bounds of physical magnitudes and counts are the simulator's (its
//! `limits` module); the bounds here are the caller's arguments.
//!
//! ```
//! use quadsim_controllers::ControllerError;
//! use quadsim_controllers::check::{self, Checked};
//!
//! fn gains(kp: &[f64; 3], tau_s: f64) -> Checked {
//!     check::non_negative3("mine.kp", kp)?;
//!     check::positive_at_most("mine.tau_s", tau_s, 1.0, "s")
//! }
//!
//! let err: ControllerError = gains(&[1.0, -1.0, 1.0], 0.1).unwrap_err().into();
//! assert_eq!(
//!     err.to_string(),
//!     "invalid controller setting `mine.kp[1]`: must not be negative, got -1"
//! );
//! ```

use std::fmt::Display;

/// A value that is out of its range: the dotted key (`wind.layers[1].duration_s`) and why.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("`{key}`: {reason}")]
pub struct Invalid {
    /// Dotted key, relative to the file (a scenario key, or a URDF element and attribute).
    pub key: String,
    /// Why the value is rejected.
    pub reason: String,
}

/// The result of a check.
pub type Checked = Result<(), Invalid>;

impl Invalid {
    /// An error for `key`.
    pub fn new(key: impl Display, reason: impl Into<String>) -> Self {
        Self {
            key: key.to_string(),
            reason: reason.into(),
        }
    }

    /// The same error with `prefix.` in front of its key.
    pub fn under(self, prefix: &str) -> Self {
        Self {
            key: format!("{prefix}.{}", self.key),
            reason: self.reason,
        }
    }

    /// The same error with `note` appended to its reason, in parentheses.
    pub fn note(self, note: &str) -> Self {
        Self {
            key: self.key,
            reason: format!("{} ({note})", self.reason),
        }
    }
}

/// `v` is a finite number.
pub fn finite(key: impl Display, v: f64) -> Checked {
    if v.is_finite() {
        Ok(())
    } else {
        Err(Invalid::new(key, format!("must be a finite number, got {v}")))
    }
}

/// `v` is finite and greater than zero.
pub fn positive(key: impl Display, v: f64) -> Checked {
    finite(&key, v)?;
    if v > 0.0 {
        Ok(())
    } else {
        Err(Invalid::new(key, format!("must be positive, got {v}")))
    }
}

/// `v` is finite and not negative.
pub fn non_negative(key: impl Display, v: f64) -> Checked {
    finite(&key, v)?;
    if v >= 0.0 {
        Ok(())
    } else {
        Err(Invalid::new(key, format!("must not be negative, got {v}")))
    }
}

/// `v` is greater than zero; `+inf` is allowed (the criterion is then off), NaN is not.
pub fn positive_or_off(key: impl Display, v: f64) -> Checked {
    if v == f64::INFINITY {
        return Ok(());
    }
    positive(key, v).map_err(|e| e.note("or inf: off"))
}

/// `v` is finite and at most `max` (`what` names the bound in the message, e.g. `"m/s"`).
pub fn at_most(key: impl Display, v: f64, max: f64, unit: &str) -> Checked {
    finite(&key, v)?;
    if v <= max {
        Ok(())
    } else {
        Err(Invalid::new(key, format!("must be at most {max} {unit}, got {v}")))
    }
}

/// `v` is finite and in `[lo, hi]`.
pub fn in_range(key: impl Display, v: f64, lo: f64, hi: f64) -> Checked {
    finite(&key, v)?;
    if (lo..=hi).contains(&v) {
        Ok(())
    } else {
        Err(Invalid::new(key, format!("must be from {lo} to {hi}, got {v}")))
    }
}

/// `v` is positive and at most `max`.
pub fn positive_at_most(key: impl Display, v: f64, max: f64, unit: &str) -> Checked {
    positive(&key, v)?;
    at_most(key, v, max, unit)
}

/// `v` is not negative and at most `max`.
pub fn non_negative_at_most(key: impl Display, v: f64, max: f64, unit: &str) -> Checked {
    non_negative(&key, v)?;
    at_most(key, v, max, unit)
}

/// `|v| <= max` and finite.
pub fn magnitude_at_most(key: impl Display, v: f64, max: f64, unit: &str) -> Checked {
    finite(&key, v)?;
    if v.abs() <= max {
        Ok(())
    } else {
        Err(Invalid::new(
            key,
            format!("must be at most {max} {unit} in magnitude, got {v}"),
        ))
    }
}

/// Applies `check` to each component, keyed `key[i]`.
pub fn each<const N: usize>(key: &str, v: &[f64; N], check: impl Fn(String, f64) -> Checked) -> Checked {
    v.iter()
        .enumerate()
        .try_for_each(|(i, x)| check(format!("{key}[{i}]"), *x))
}

/// Every component finite.
pub fn finite3(key: &str, v: &[f64; 3]) -> Checked {
    each(key, v, finite)
}

/// Every component positive.
pub fn positive3(key: &str, v: &[f64; 3]) -> Checked {
    each(key, v, positive)
}

/// Every component not negative.
pub fn non_negative3(key: &str, v: &[f64; 3]) -> Checked {
    each(key, v, non_negative)
}

/// Every component finite, and the Euclidean norm at most `max` (e.g. a wind speed).
pub fn norm_at_most(key: &str, v: &[f64; 3], max: f64, unit: &str) -> Checked {
    finite3(key, v)?;
    let n = v.iter().map(|x| x * x).sum::<f64>().sqrt();
    if n <= max {
        Ok(())
    } else {
        Err(Invalid::new(
            key,
            format!("magnitude must be at most {max} {unit}, got {n:.6e} ({v:?})"),
        ))
    }
}

/// A time window under `prefix`: `prefix.start_s` finite and not negative, `prefix.end_s`
/// (when given) finite and after the start. Which end is open is the caller's convention.
pub fn window(prefix: &str, start_s: f64, end_s: Option<f64>) -> Checked {
    non_negative(format!("{prefix}.start_s"), start_s)?;
    if let Some(e) = end_s {
        let key = format!("{prefix}.end_s");
        finite(&key, e)?;
        if e <= start_s {
            return Err(Invalid::new(key, format!("must be after start_s = {start_s}, got {e}")));
        }
    }
    Ok(())
}

/// An integer count `n` (computed in floating point, e.g. duration x rate) is at most `max`.
/// `what` describes it, `how` says how it was computed.
pub fn count_at_most(key: impl Display, n: f64, max: f64, what: &str, how: &str) -> Checked {
    if n.is_finite() && n <= max {
        Ok(())
    } else {
        Err(Invalid::new(
            key,
            format!("gives {n:.3e} {what} ({how}); at most {max:.0e} are allowed"),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_rule_for_nan_and_infinity() {
        for v in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            assert!(finite("k", v).is_err(), "{v}");
            assert!(positive("k", v).is_err(), "{v}");
            assert!(non_negative("k", v).is_err(), "{v}");
            assert!(in_range("k", v, -1e300, 1e300).is_err(), "{v}");
            assert!(at_most("k", v, f64::MAX, "m").is_err(), "{v}");
            assert!(magnitude_at_most("k", v, f64::MAX, "m").is_err(), "{v}");
            assert!(norm_at_most("k", &[0.0, v, 0.0], f64::MAX, "m").is_err(), "{v}");
        }
        assert!(positive_or_off("k", f64::INFINITY).is_ok());
        assert!(positive_or_off("k", f64::NAN).is_err());
        assert!(positive_or_off("k", f64::NEG_INFINITY).is_err());
        assert!(positive_or_off("k", 0.0).is_err());
    }

    #[test]
    fn bounds_are_inclusive_and_named() {
        assert!(positive("k", 0.0).is_err());
        assert!(positive("k", f64::MIN_POSITIVE).is_ok());
        assert!(non_negative("k", 0.0).is_ok());
        assert!(non_negative("k", -f64::MIN_POSITIVE).is_err());
        assert!(in_range("k", 1.0, 0.0, 1.0).is_ok());
        let e = in_range("a.b", 1.5, 0.0, 1.0).unwrap_err();
        assert_eq!(e.key, "a.b");
        assert!(e.reason.contains("from 0 to 1"), "{e}");
        let e = at_most("w", 151.0, 150.0, "m/s").unwrap_err();
        assert!(e.reason.contains("at most 150 m/s"), "{e}");
        // 3-4-5: the norm, not a component, is bounded.
        assert!(norm_at_most("v", &[3.0, 4.0, 0.0], 5.0, "m/s").is_ok());
        assert!(norm_at_most("v", &[3.0, 4.0, 0.1], 5.0, "m/s").is_err());
        let e = positive3("s", &[1.0, 0.0, 1.0]).unwrap_err();
        assert_eq!(e.key, "s[1]");
    }

    #[test]
    fn windows() {
        assert!(window("f", 0.0, None).is_ok());
        assert!(window("f", 1.0, Some(2.0)).is_ok());
        assert_eq!(window("f", -1.0, None).unwrap_err().key, "f.start_s");
        assert_eq!(window("f", 1.0, Some(1.0)).unwrap_err().key, "f.end_s");
        assert_eq!(window("f", 1.0, Some(f64::NAN)).unwrap_err().key, "f.end_s");
    }

    #[test]
    fn counts() {
        assert!(count_at_most("d", 1e8, 1e8, "ticks", "").is_ok());
        let e = count_at_most("duration", 1e300 * 1e3, 1e8, "physics ticks", "duration x rate").unwrap_err();
        assert!(e.reason.contains("at most 1e8"), "{e}");
        assert!(count_at_most("d", f64::NAN, 1e8, "", "").is_err());
    }

    #[test]
    fn keys_compose() {
        let e = Invalid::new("duration_s", "bad").under("faults.sensor[0].signal");
        assert_eq!(e.key, "faults.sensor[0].signal.duration_s");
        assert_eq!(e.note("why").reason, "bad (why)");
    }
}
