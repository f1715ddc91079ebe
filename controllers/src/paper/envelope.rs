//! The envelope an ITSMC configuration is built for on an airframe, stated so that `quadsim
//! gains` can print it and `quadsim check` can warn about a scenario outside it.
//!
//! | bound | rule |
//! |---|---|
//! | additive actuator fault, per channel | the saturation of the fault estimate the law compensates (`proposed.ua_limit`): beyond it the rest of the fault is not compensated |
//! | attitude reference | the tilt limit of (39) (`reference.max_tilt_deg`) |
//! | roll and pitch rate | `sqrt(2 alpha (90 deg - tilt limit))`: the rate that the hover torque authority `alpha = T / I` stops before a vehicle at the tilt limit passes 90 deg; with a fault at its limit, `alpha` shrinks to `(T - fault) / I` |
//!
//! The first two are what the design does; the third is a physical bound on what any
//! controller can do with the airframe's torque, not a certificate of the nonlinear loop. The
//! upset and fault campaigns of the README measure how much of it the controllers reach.

use std::fmt::Write as _;

use crate::paper::ItsmcConfig;
use crate::paper::design::{axis_authority, hover_torque_authority};
use crate::types::AirframeInfo;

/// Channel names of the fault bounds.
const CHANNELS: [&str; 4] = ["thrust", "roll", "pitch", "yaw"];
/// Units of the fault bounds.
const UNITS: [&str; 4] = ["m/s^2", "N m", "N m", "N m"];

/// See the module docs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Envelope {
    /// Largest additive actuator fault per channel that is compensated: thrust in m/s^2,
    /// roll, pitch, yaw torques in N m.
    pub fault_limit: [f64; 4],
    /// The same as a share of the authority: the climb acceleration `U1max / m - g` for
    /// thrust, the hover torque authority for the torques.
    pub fault_share: [f64; 4],
    /// Tilt limit of the attitude reference, rad.
    pub max_tilt_rad: f64,
    /// Roll and pitch rates that the hover torque authority stops before 90 deg from the tilt
    /// limit, rad/s.
    pub max_rate_rad_s: [f64; 2],
    /// The same with a fault at its limit on the axis, rad/s.
    pub max_rate_at_fault_limit_rad_s: [f64; 2],
}

impl Envelope {
    /// The envelope of `cfg` on `af`.
    pub fn of(cfg: &ItsmcConfig, af: &AirframeInfo) -> Self {
        let hover = hover_torque_authority(af);
        let climb = axis_authority(af).map_or(f64::NAN, |a| a[0]);
        let fault_limit = cfg.proposed.ua_limit;
        let authority = [climb, hover[0], hover[1], hover[2]];
        let max_tilt_rad = cfg.reference.max_tilt_deg.to_radians();
        let margin = (std::f64::consts::FRAC_PI_2 - max_tilt_rad).max(0.0);
        let rate = |torque: f64, axis: usize| (2.0 * torque.max(0.0) / af.inertia_kg_m2[axis] * margin).sqrt();
        Self {
            fault_limit,
            fault_share: std::array::from_fn(|i| fault_limit[i] / authority[i]),
            max_tilt_rad,
            max_rate_rad_s: std::array::from_fn(|k| rate(hover[k], k)),
            max_rate_at_fault_limit_rad_s: std::array::from_fn(|k| rate(hover[k] - fault_limit[k + 1], k)),
        }
    }

    /// Multi-line text for `quadsim gains`.
    pub fn report(&self) -> String {
        let mut s = String::from("envelope (controllers::paper::envelope):\n");
        for i in 0..4 {
            let _ = writeln!(
                s,
                "  {} fault compensated up to {:.6} {} ({:.0} % of the {})",
                CHANNELS[i],
                self.fault_limit[i],
                UNITS[i],
                100.0 * self.fault_share[i],
                if i == 0 {
                    "climb acceleration"
                } else {
                    "hover torque authority"
                }
            );
        }
        let _ = writeln!(
            s,
            "  attitude reference within {:.1} deg of level",
            self.max_tilt_rad.to_degrees()
        );
        let _ = writeln!(
            s,
            "  roll, pitch rates the hover torque stops before 90 deg from the tilt limit: {:.2}, {:.2} rad/s \
             ({:.2}, {:.2} rad/s with a fault at its limit)",
            self.max_rate_rad_s[0],
            self.max_rate_rad_s[1],
            self.max_rate_at_fault_limit_rad_s[0],
            self.max_rate_at_fault_limit_rad_s[1]
        );
        s
    }

    /// Why an additive fault of peak `magnitude` on `channel` (0 thrust, 1 roll, 2 pitch,
    /// 3 yaw) is outside the envelope, if it is.
    pub fn fault_warning(&self, channel: usize, magnitude: f64) -> Option<String> {
        let limit = *self.fault_limit.get(channel)?;
        (magnitude.abs() > limit).then(|| {
            format!(
                "a {} fault of {:.6} {} exceeds the {:.6} {} the controller compensates ({:.0} % of the authority): \
                 the rest acts uncompensated",
                CHANNELS[channel],
                magnitude,
                UNITS[channel],
                limit,
                UNITS[channel],
                100.0 * self.fault_share[channel]
            )
        })
    }

    /// Why an initial roll (`axis` 0) or pitch (1) rate is outside the envelope, if it is.
    pub fn rate_warning(&self, axis: usize, rate_rad_s: f64) -> Option<String> {
        let limit = *self.max_rate_rad_s.get(axis)?;
        (rate_rad_s.abs() > limit).then(|| {
            format!(
                "an initial {} rate of {:.2} rad/s exceeds the {:.2} rad/s the hover torque authority stops before 90 deg \
                 from the tilt limit",
                ["roll", "pitch"][axis],
                rate_rad_s,
                limit
            )
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::paper::design::{DesignParams, PAPER_DT_S};

    #[test]
    fn the_paper_airframe_envelope() {
        let af = AirframeInfo::paper();
        let cfg = ItsmcConfig::for_airframe(&af, PAPER_DT_S, &DesignParams::default()).unwrap();
        let e = Envelope::of(&cfg, &af);
        // The paper's fault ranges: 6.5 m/s^2 and 0.32 N m.
        assert!((e.fault_limit[0] - 6.5).abs() < 1e-12 && (e.fault_limit[1] - 0.32).abs() < 1e-12);
        // Roll: T = 0.362 N m on I = 0.004 kg m^2 (90.5 rad/s^2), 55 deg of margin from 35 deg:
        // sqrt(2 90.5 0.96) = 13.2 rad/s; with 0.32 N m gone, sqrt(2 10.5 0.96) = 4.5 rad/s.
        let alpha = hover_torque_authority(&af)[0] / 0.004;
        let margin = 55f64.to_radians();
        assert!(
            (e.max_rate_rad_s[0] - (2.0 * alpha * margin).sqrt()).abs() < 1e-9,
            "{e:?}"
        );
        assert!((12.0..14.0).contains(&e.max_rate_rad_s[0]), "{e:?}");
        assert!((4.0..5.0).contains(&e.max_rate_at_fault_limit_rad_s[0]), "{e:?}");
        assert!(e.fault_warning(1, 0.3).is_none());
        assert!(e.fault_warning(1, -0.33).unwrap().contains("roll fault"));
        assert!(e.rate_warning(0, 20.0).unwrap().contains("roll rate"));
        assert!(e.report().contains("35.0 deg"));
    }
}
