//! The settings of the two ITSMC controllers, `proposed` and `baseline`: the sections of
//! `[controller]` they read besides `design` (which [`ItsmcConfig::for_airframe`] turns into
//! these). Each section's type lives beside the part of the stack it sets.

use serde::{Deserialize, Serialize};

use crate::check::{self, Invalid};
use crate::checks::{finite_number, non_negative_number, positive_number};
use crate::error::ControllerError;
use crate::paper::baseline::BaselineConfig;
use crate::paper::position::{PositionLoopConfig, ReferenceFilterConfig};
use crate::paper::proposed::ProposedConfig;
use crate::paper::surface::SurfaceConfig;

/// Configuration of an ITSMC controller (the `position`, `reference`, `surface`, `proposed`
/// and `baseline` sections of a scenario's `[controller]`). Defaults are the paper's values
/// (its Simulations section and Appendix), with the gaps filled as `paper-notes.md` decides.
///
/// Arrays of four are per channel, in the order altitude z, roll, pitch, yaw.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ItsmcConfig {
    /// Cascade position loop, eq. (38).
    pub position: PositionLoopConfig,
    /// Derivatives of the attitude reference.
    pub reference: ReferenceFilterConfig,
    /// Integral terminal sliding surface, eq. (27); shared by `proposed` and `baseline`.
    pub surface: SurfaceConfig,
    /// The proposed fault-tolerant controller, eq. (32).
    pub proposed: ProposedConfig,
    /// The baseline ITSMC.
    pub baseline: BaselineConfig,
}

impl ItsmcConfig {
    /// Checks every gain against the conditions the paper states (positivity, odd q < p,
    /// alpha > 1, 0 < beta < 1). Keys in errors are relative to `controller.`; the scalar
    /// settings checked as one-element lists keep the `[0]` their keys have always had.
    pub fn validate(&self) -> Result<(), ControllerError> {
        let p = &self.position;
        check::each("position.kp_out", &p.kp_out, non_negative_number)?;
        check::each("position.kp_in", &p.kp_in, non_negative_number)?;
        check::each("position.ki_in", &p.ki_in, non_negative_number)?;
        check::each("position.kd_in", &p.kd_in, non_negative_number)?;
        positive_number("position.derivative_tau_s[0]", p.derivative_tau_s)?;
        positive_number("position.max_accel_m_s2[0]", p.max_accel_m_s2)?;
        positive_number("reference.tau_s[0]", self.reference.tau_s)?;
        let f = self.reference.thrust_floor_fraction;
        if !(f > 0.0 && f <= 1.0) {
            return Err(Invalid::new(
                "reference.thrust_floor_fraction",
                format!("must be in (0, 1] (a fraction of m g), got {f}"),
            )
            .into());
        }
        let t = self.reference.max_tilt_deg;
        if !(t > 0.0 && t < 90.0) {
            return Err(Invalid::new("reference.max_tilt_deg", format!("must be in (0, 90) deg, got {t}")).into());
        }
        let s = &self.surface;
        check::each("surface.k1", &s.k1, positive_number)?;
        check::each("surface.k2", &s.k2, positive_number)?;
        if s.q.is_multiple_of(2) || s.p.is_multiple_of(2) {
            return Err(Invalid::new("surface.q", format!("q = {} and p = {} must both be odd", s.q, s.p)).into());
        }
        if s.q == 0 || s.q >= s.p {
            return Err(Invalid::new("surface.q", format!("need 0 < q < p, got q = {}, p = {}", s.q, s.p)).into());
        }
        let c = &self.proposed;
        check::each("proposed.lambda", &c.lambda, positive_number)?;
        check::each("proposed.h1", &c.h1, positive_number)?;
        check::each("proposed.h2", &c.h2, positive_number)?;
        if !(c.alpha > 1.0 && c.alpha.is_finite()) {
            return Err(Invalid::new("proposed.alpha", format!("must be > 1, got {}", c.alpha)).into());
        }
        if !(c.beta > 0.0 && c.beta < 1.0) {
            return Err(Invalid::new("proposed.beta", format!("must be in (0, 1), got {}", c.beta)).into());
        }
        check::each("proposed.fs_limit", &c.fs_limit, non_negative_number)?;
        check::each("proposed.ua_limit", &c.ua_limit, non_negative_number)?;
        if c.rbf.centers.is_empty() {
            return Err(Invalid::new("proposed.rbf.centers", "needs at least one centre").into());
        }
        for (i, &x) in c.rbf.centers.iter().enumerate() {
            finite_number(format!("proposed.rbf.centers[{i}]"), x)?;
        }
        positive_number("proposed.rbf.sigma_sq[0]", c.rbf.sigma_sq)?;
        check::each("proposed.rbf.gamma", &c.rbf.gamma, non_negative_number)?;
        let o = &c.observer;
        for (r, row) in o.l0.iter().enumerate() {
            check::each(&format!("proposed.observer.l0[{r}]"), row, finite_number)?;
        }
        for (name, rows) in [("proposed.observer.k1", &o.k1), ("proposed.observer.k2", &o.k2)] {
            for (r, row) in rows.iter().enumerate() {
                check::each(&format!("{name}[{r}]"), row, finite_number)?;
            }
        }
        check::each("proposed.observer.gamma", &o.gamma, non_negative_number)?;
        non_negative_number("proposed.observer.kappa[0]", o.kappa)?;
        positive_number("proposed.observer.delta[0]", o.delta)?;
        positive_number("proposed.observer.tp_scale[0]", o.tp_scale)?;
        let b = &self.baseline;
        check::each("baseline.lambda", &b.lambda, positive_number)?;
        check::each("baseline.h2", &b.h2, positive_number)?;
        if !(b.beta > 0.0 && b.beta < 1.0) {
            return Err(Invalid::new("baseline.beta", format!("must be in (0, 1), got {}", b.beta)).into());
        }
        Ok(())
    }
}
