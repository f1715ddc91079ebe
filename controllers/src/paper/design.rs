//! Airframe-aware gains: the whole [`ItsmcConfig`] of the proposed controller, the baseline
//! and the observer derived from the airframe they fly and the control step, through the
//! normalised design parameters of [`DesignParams`].
//!
//! The control laws (27)-(39) are written in accelerations (the inputs are divided by the input
//! gains b = (1, 1/I1, 1/I2, 1/I3)), so gains in acceleration units (the surface k1, k2, the
//! reaching gains, the position loop) mean the same closed-loop error dynamics on every
//! airframe. What the airframe decides, and how:
//!
//! | quantity | rule | paper airframe at 400 Hz |
//! |---|---|---|
//! | surface k1 | `min(bandwidth, lag_bandwidth_product / tau_motor, step_bandwidth_product / dt)` | 25 (ideal motors; 0.1 / dt = 40) |
//! | u_a_hat saturation | `fraction_i x axis authority_i` (torques: the box limit on the paper plant, the hover torque authority on rotors; yaw also capped in rad/s^2) | 6.5 m/s^2, 0.32, 0.32, 0.15 N m |
//! | position loop kp_in | `min(7, min(k1) / 3)` (the cascade stays slower than the attitude loop) | 7 |
//! | attitude-reference tilt limit | `min(35 deg, acos(m g / (0.8 U1max)))` | 35 deg (does not bind: the references stay within 27 deg) |
//! | position loop acceleration limit | `min(max_accel, 0.9 sqrt((U1max/m)^2 - g^2))` | 15.26 m/s^2 (does not bind in the paper's runs) |
//! | observer L0, K1, K2, Gamma | the appendix's stored gains when b and dt are the paper's; otherwise [`crate::paper::synthesis`] | eqs. (41), (42) |
//!
//! The axis authority is the mixer's real limit: `U1max/m - g` for z, `U2max/I1`, `U3max/I2`,
//! `U4max/I3` for roll, pitch and yaw ([`AirframeInfo::limits`]). An airframe the model cannot
//! serve (no hover margin, a zero torque authority, a non-positive inertia) is an error naming
//! the quantity.

use serde::{Deserialize, Serialize};

use crate::check::{self, Invalid};
use crate::error::ControllerError;
use crate::paper::ItsmcConfig;
use crate::paper::baseline::BaselineConfig;
use crate::paper::model;
use crate::paper::observer::ObserverConfig;
use crate::paper::position::{PositionLoopConfig, ReferenceFilterConfig};
use crate::paper::proposed::ProposedConfig;
use crate::paper::surface::SurfaceConfig;
use crate::paper::synthesis::{self, ObserverDesign};
use crate::types::{Actuation, AirframeInfo};

/// Share of the maximum thrust that holding the altitude at the tilt limit of the attitude
/// reference may take (the rest is left for the torques).
const TILT_THRUST_SHARE: f64 = 0.8;

/// The paper's control step, s (Ts = 0.0025 s).
pub const PAPER_DT_S: f64 = 0.0025;

/// Normalised design parameters of [`ItsmcConfig::for_airframe`]. The defaults reproduce
/// the paper's gains on the paper's airframe at 400 Hz. Arrays of four are per channel
/// (z, roll, pitch, yaw).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(default, deny_unknown_fields)]
pub struct DesignParams {
    /// Wanted surface gain k1 (the fast error pole of (27)), 1/s. Paper: 25.
    pub surface_bandwidth_rad_s: [f64; 4],
    /// k1 tau_motor may not exceed this (phase lost to the motor lag at k1: atan(0.5) = 27 deg).
    pub lag_bandwidth_product: f64,
    /// k1 dt may not exceed this (forward Euler of the surface integral and of (32)).
    pub step_bandwidth_product: f64,
    /// Surface integral gain k2 of (27). Paper: 0.1.
    pub surface_integral_gain: [f64; 4],
    /// Terminal exponent q/p of (27) (odd integers). Paper: 3/15.
    pub exponent: (u32, u32),
    /// Linear reaching gain lambda, 1/s. Paper-notes: 1.
    pub lambda: [f64; 4],
    /// Gain h1 of the |s|^alpha term of (32). Paper: 1.
    pub h1: [f64; 4],
    /// alpha > 1. Paper: 1.2.
    pub alpha: f64,
    /// Gain h2 of the |s|^beta term of (32) and of the baseline. Paper: 10.
    pub h2: [f64; 4],
    /// 0 < beta < 1. Paper: 0.6.
    pub beta: f64,
    /// Saturation of the sensor-fault estimates (z_dot m/s, then p, q, r rad/s): a sensor
    /// property, the same on every airframe. Paper: 5, 5, 0.25 rad/s on p, q, r.
    pub sensor_fault_limit: [f64; 4],
    /// Saturation of the actuator-fault estimates as fractions of the axis authority (the
    /// climb acceleration `U1max/m - g` for z, the torque limits for roll, pitch, yaw): a fault
    /// beyond the authority cannot be compensated. Paper: 6.5 m/s^2 of 9.78, 0.32 of 0.35 N m
    /// (twice), and 1 for yaw (capped by `yaw_fault_accel_cap_rad_s2`).
    pub actuator_fault_fraction: [f64; 4],
    /// Cap of the yaw actuator-fault range in angular acceleration, rad/s^2: the paper's
    /// 0.15 N m on its Iz = 0.0084 kg m^2. It binds only where the yaw authority is very large
    /// (the paper's printed U4 limit of 78.6 N m); real rotors reach far less.
    pub yaw_fault_accel_cap_rad_s2: f64,
    /// Position loop (38): `x_ddot_c = kp_in (kp_out (x_d - x) - x_dot)`; paper 2.5 / 7 and 7.
    pub position_kp_out: f64,
    /// See `position_kp_out`, 1/s; capped at `min(k1) / cascade_ratio` so that the position
    /// loop stays slower than the attitude loop it commands.
    pub position_kp_in: f64,
    /// Bandwidth separation of the cascade: kp_in <= min(k1) / cascade_ratio (paper: 25 / 7).
    pub cascade_ratio: f64,
    /// Wanted limit of the commanded horizontal acceleration, m/s^2 (capped at 90 % of the
    /// horizontal authority).
    pub max_accel_m_s2: f64,
    /// Use the appendix's published observer gains when the airframe's input gains and the
    /// step are the paper's (otherwise, and when false, synthesise).
    pub published_observer_gains: bool,
    /// The observer synthesis ([`crate::synthesis`]); its bandwidth is capped at
    /// `observer_step_bandwidth_product / dt`.
    pub observer: ObserverDesign,
    /// Cap of the observer bandwidth times the step.
    pub observer_step_bandwidth_product: f64,
}

impl Default for DesignParams {
    fn default() -> Self {
        let p = ProposedConfig::default();
        let s = SurfaceConfig::default();
        Self {
            surface_bandwidth_rad_s: s.k1,
            lag_bandwidth_product: 0.5,
            step_bandwidth_product: 0.1,
            surface_integral_gain: s.k2,
            exponent: (s.q, s.p),
            lambda: p.lambda,
            h1: p.h1,
            alpha: p.alpha,
            h2: p.h2,
            beta: p.beta,
            sensor_fault_limit: p.fs_limit,
            actuator_fault_fraction: {
                let paper = AirframeInfo::paper();
                let climb = paper.limits.u1_max_n / paper.mass_kg - paper.gravity_m_s2;
                [6.5 / climb, 0.32 / 0.35, 0.32 / 0.35, 1.0]
            },
            yaw_fault_accel_cap_rad_s2: 0.15 / 0.0084,
            position_kp_out: 2.5 / 7.0,
            position_kp_in: 7.0,
            cascade_ratio: 3.0,
            max_accel_m_s2: 20.0,
            published_observer_gains: true,
            observer: ObserverDesign {
                bandwidth_rad_s: 80.0,
                ..ObserverDesign::default()
            },
            observer_step_bandwidth_product: 0.2,
        }
    }
}

/// The axis authority in acceleration units: `U1max/m - g` (m/s^2), `U2max/I1`, `U3max/I2`,
/// `U4max/I3` (rad/s^2); an error names the quantity the airframe lacks.
pub fn axis_authority(af: &AirframeInfo) -> Result<[f64; 4], ControllerError> {
    let positive = |key: &str, v: f64| {
        check::positive(key, v).map(|()| v).map_err(|e| {
            Invalid::new(
                e.key,
                format!("must be positive and finite for the model-based controllers, got {v}"),
            )
        })
    };
    let m = positive("vehicle.mass_kg", af.mass_kg)?;
    let g = positive("vehicle.gravity_m_s2", af.gravity_m_s2)?;
    let i: Vec<f64> = (0..3)
        .map(|k| positive(&format!("vehicle.inertia_kg_m2[{k}]"), af.inertia_kg_m2[k]))
        .collect::<Result<_, _>>()?;
    let l = &af.limits;
    let u1 = positive("vehicle.limits.u1_max_n", l.u1_max_n)?;
    let climb = u1 / m - g;
    if climb <= 0.0 {
        return Err(Invalid::new(
            "vehicle.limits.u1_max_n",
            format!(
                "the maximum thrust {u1} N does not exceed the weight {:.6} N: the airframe cannot hover with margin",
                m * g
            ),
        )
        .into());
    }
    Ok([
        climb,
        positive("vehicle.limits.u2_max_nm", l.u2_max_nm)? / i[0],
        positive("vehicle.limits.u3_max_nm", l.u3_max_nm)? / i[1],
        positive("vehicle.limits.u4_max_nm", l.u4_max_nm)? / i[2],
    ])
}

/// The largest torque (N m) about body x, y, z that the rotors make while their thrusts add up
/// to the weight m g and the other two torques are zero: the torque authority in hover, the
/// smaller of the two signs. Along the airframe's allocation (the minimum-norm mixing of
/// [`crate::allocation`], the rigid plant's mixer): for four rotors the only way to make that
/// wrench; with more rotors it is what the mixer reaches, not the most the rotors could make
/// with another distribution. Without a usable allocation (fewer than four rotors, or no
/// authority about some axis): a fractional-knapsack bound per axis and sign with the other
/// torques free. Zero when the rotors cannot lift the weight.
pub fn hover_torque_authority(af: &AirframeInfo) -> [f64; 3] {
    let weight = af.weight_n();
    if let Some(a) = crate::allocation::Allocation::of(af) {
        return a.pure_torque_limits_nm(weight);
    }
    let per_thrust: Vec<([f64; 3], f64)> = af
        .rotors
        .iter()
        .filter_map(|r| {
            let c = r.allocation_column();
            (c[0] > 0.0).then(|| {
                (
                    [c[1] / c[0], c[2] / c[0], c[3] / c[0]],
                    c[0] * r.max_speed_rad_s * r.max_speed_rad_s,
                )
            })
        })
        .collect();
    let total: f64 = per_thrust.iter().map(|p| p.1).sum();
    if total < weight {
        return [0.0; 3];
    }
    std::array::from_fn(|axis| {
        let best = |sign: f64| {
            let mut rotors: Vec<(f64, f64)> = per_thrust.iter().map(|(t, f)| (sign * t[axis], *f)).collect();
            rotors.sort_by(|a, b| b.0.total_cmp(&a.0));
            let (mut left, mut torque) = (weight, 0.0);
            for (arm, fmax) in rotors {
                let f = fmax.min(left);
                torque += arm * f;
                left -= f;
            }
            torque
        };
        best(1.0).min(best(-1.0)).max(0.0)
    })
}

fn paper_gains_apply(af: &AirframeInfo, dt_s: f64) -> bool {
    let paper = AirframeInfo::paper();
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * b.abs();
    (0..3).all(|k| close(af.inertia_kg_m2[k], paper.inertia_kg_m2[k])) && close(dt_s, PAPER_DT_S)
}

/// The observer gains for `af` at `dt_s`: the published ones where they apply, otherwise
/// synthesised (cached per airframe and step); an error when the certificate fails.
pub fn observer_gains(af: &AirframeInfo, dt_s: f64, design: &DesignParams) -> Result<ObserverConfig, ControllerError> {
    let b = model::input_gains(af);
    let base = ObserverConfig::default();
    let gains = if design.published_observer_gains && paper_gains_apply(af, dt_s) {
        base
    } else {
        let mut d = design.observer;
        d.bandwidth_rad_s = d.bandwidth_rad_s.min(design.observer_step_bandwidth_product / dt_s);
        let mut g = synthesis::synthesise_cached(b, dt_s, base.tp_scale, &d)?.observer;
        g.kappa = base.kappa;
        g.delta = base.delta;
        g
    };
    if !certified(&gains, b, dt_s) {
        let cert = synthesis::certify(&gains, b, dt_s);
        if !cert.passes() {
            return Err(Invalid::new(
                "proposed.observer",
                format!("the observer gains fail their certificate:\n{}", cert.report()),
            )
            .into());
        }
        remember_certified(&gains, b, dt_s);
    }
    Ok(gains)
}

/// The exact bits of what a certificate is about (gains, input gains, step): equal keys give
/// equal certificates, so a passed one need not be computed again (it costs about 2 ms, which
/// dominated the build of a paper-plant run in a campaign).
fn certificate_key(gains: &ObserverConfig, b: [f64; 4], dt_s: f64) -> Vec<u64> {
    let rows = gains.l0.iter().chain(&gains.k1).chain(&gains.k2).flatten();
    rows.chain(&gains.gamma)
        .chain([&gains.kappa, &gains.delta, &gains.tp_scale, &dt_s])
        .chain(&b)
        .map(|v| v.to_bits())
        .collect()
}

fn passed_certificates() -> &'static std::sync::Mutex<std::collections::HashSet<Vec<u64>>> {
    static PASSED: std::sync::OnceLock<std::sync::Mutex<std::collections::HashSet<Vec<u64>>>> =
        std::sync::OnceLock::new();
    PASSED.get_or_init(Default::default)
}

/// True when these exact gains already passed their certificate in this process.
fn certified(gains: &ObserverConfig, b: [f64; 4], dt_s: f64) -> bool {
    let key = certificate_key(gains, b, dt_s);
    passed_certificates().lock().is_ok_and(|set| set.contains(&key))
}

fn remember_certified(gains: &ObserverConfig, b: [f64; 4], dt_s: f64) {
    if let Ok(mut set) = passed_certificates().lock() {
        set.insert(certificate_key(gains, b, dt_s));
    }
}

impl ItsmcConfig {
    /// The whole configuration with the gains derived from the airframe `af` at the control
    /// step `control_dt_s` (see the module docs); the `reference` section keeps its
    /// defaults but for the tilt limit, lowered where the thrust asks it. On the paper's airframe at 400 Hz with default `design` the proposed, baseline
    /// and observer gains equal the published ones.
    pub fn for_airframe(
        af: &AirframeInfo,
        control_dt_s: f64,
        design: &DesignParams,
    ) -> Result<ItsmcConfig, ControllerError> {
        if !(control_dt_s.is_finite() && control_dt_s > 0.0) {
            return Err(Invalid::new(
                "rates.control_hz",
                format!("control step {control_dt_s} s must be positive"),
            )
            .into());
        }
        let authority = axis_authority(af)?;
        let [i1, i2, i3] = af.inertia_kg_m2;
        let tau = af.motor_time_constant_s();
        let k1: [f64; 4] = std::array::from_fn(|i| {
            let mut k = design.surface_bandwidth_rad_s[i].min(design.step_bandwidth_product / control_dt_s);
            if tau > 0.0 {
                k = k.min(design.lag_bandwidth_product / tau);
            }
            k
        });
        let scale = [1.0, i1, i2, i3];
        // The torque a fault may take and still be compensated: the box limit where the wrench
        // acts as commanded (paper plant); where it is mixed onto rotors, what they make about
        // each axis while their thrusts still carry the weight (the allocation gives torque
        // priority, so the box the plant reports is not the bound).
        let hover = hover_torque_authority(af);
        let mut ua_limit: [f64; 4] = std::array::from_fn(|i| {
            let f = design.actuator_fault_fraction[i];
            match af.actuation {
                Actuation::Rotors if i > 0 => f * hover[i - 1],
                _ => f * authority[i] * scale[i],
            }
        });
        ua_limit[3] = ua_limit[3].min(design.yaw_fault_accel_cap_rad_s2 * i3);
        let u1_per_m = af.limits.u1_max_n / af.mass_kg;
        let horizontal = (u1_per_m * u1_per_m - af.gravity_m_s2 * af.gravity_m_s2).sqrt();
        let defaults = ItsmcConfig::default();
        // Holding the altitude at tilt t takes m g / cos t: at most 80 % of the maximum thrust,
        // so that the rest stays for the torques.
        let tilt_for_thrust_deg = (af.weight_n() / (TILT_THRUST_SHARE * af.limits.u1_max_n))
            .clamp(-1.0, 1.0)
            .acos()
            .to_degrees();
        let cfg = ItsmcConfig {
            reference: ReferenceFilterConfig {
                max_tilt_deg: defaults.reference.max_tilt_deg.min(tilt_for_thrust_deg),
                ..defaults.reference.clone()
            },
            position: PositionLoopConfig {
                kp_out: [design.position_kp_out; 2],
                kp_in: [design
                    .position_kp_in
                    .min(k1.iter().copied().fold(f64::INFINITY, f64::min) / design.cascade_ratio);
                    2],
                max_accel_m_s2: design.max_accel_m_s2.min(0.9 * horizontal),
                ..defaults.position.clone()
            },
            surface: SurfaceConfig {
                k1,
                k2: design.surface_integral_gain,
                q: design.exponent.0,
                p: design.exponent.1,
            },
            proposed: ProposedConfig {
                lambda: design.lambda,
                h1: design.h1,
                alpha: design.alpha,
                h2: design.h2,
                beta: design.beta,
                fs_limit: design.sensor_fault_limit,
                ua_limit,
                observer: observer_gains(af, control_dt_s, design)?,
                ..defaults.proposed.clone()
            },
            baseline: BaselineConfig {
                lambda: design.lambda,
                h2: design.h2,
                beta: design.beta,
                ..defaults.baseline.clone()
            },
        };
        cfg.validate()?;
        Ok(cfg)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-12 * b.abs().max(1e-300)
    }

    #[test]
    fn the_paper_airframe_at_400_hz_gets_the_published_gains() {
        let got = ItsmcConfig::for_airframe(&AirframeInfo::paper(), PAPER_DT_S, &DesignParams::default()).unwrap();
        let want = ItsmcConfig::default();
        assert_eq!(got.surface, want.surface);
        assert_eq!(got.baseline, want.baseline);
        assert_eq!(got.reference, want.reference);
        assert_eq!(got.proposed.observer, want.proposed.observer);
        let (g, w) = (&got.proposed, &want.proposed);
        assert_eq!(
            (g.lambda, g.h1, g.h2, g.alpha, g.beta, g.fs_limit),
            (w.lambda, w.h1, w.h2, w.alpha, w.beta, w.fs_limit)
        );
        for i in 0..4 {
            assert!(
                close(g.ua_limit[i], w.ua_limit[i]),
                "{:?} vs {:?}",
                g.ua_limit,
                w.ua_limit
            );
        }
        assert_eq!(got.position.kp_out, want.position.kp_out);
        assert_eq!(got.position.kp_in, want.position.kp_in);
    }

    #[test]
    fn another_step_or_airframe_synthesises_observer_gains_that_pass() {
        let d = DesignParams::default();
        let paper = AirframeInfo::paper();
        let at_200 = ItsmcConfig::for_airframe(&paper, 0.005, &d).unwrap();
        assert_ne!(at_200.proposed.observer, ObserverConfig::default());
        let mut small = AirframeInfo::paper();
        small.mass_kg = 0.027;
        small.inertia_kg_m2 = [1.4e-5, 1.4e-5, 2.17e-5];
        small.limits.u1_max_n = 0.6;
        small.limits.u2_max_nm = 0.004;
        small.limits.u3_max_nm = 0.004;
        small.limits.u4_max_nm = 0.0005;
        let c = ItsmcConfig::for_airframe(&small, PAPER_DT_S, &d).unwrap();
        let cert = synthesis::certify(&c.proposed.observer, model::input_gains(&small), PAPER_DT_S);
        assert!(cert.passes(), "{}", cert.report());
        // The fault estimates may not exceed what the rotors can do about each axis, and keep
        // the paper's fraction of it: 0.32 / 0.35 of the pitch torque limit.
        assert!(c.proposed.ua_limit[3] <= 0.0005 + 1e-15);
        assert!((c.proposed.ua_limit[2] - 0.004 * 0.32 / 0.35).abs() < 1e-15);
    }

    #[test]
    fn hover_authority_of_the_paper_plus_layout() {
        // Pitch: F1 = m g / 4 + U3 / (2 L) may not pass 3.625 N, F3 = m g / 4 - U3 / (2 L) not
        // go below 0 (rotors 2 and 4 stay at m g / 4, the yaw torque at zero):
        // U3 <= 2 L min(3.625 - m g / 4, m g / 4).
        let weight = 0.74 * 9.81;
        let expect = 0.2 * (3.625 - weight / 4.0f64).min(weight / 4.0);
        let a = hover_torque_authority(&AirframeInfo::paper());
        assert!((a[1] - expect).abs() < 1e-9, "{a:?} vs {expect}");
        assert!((a[0] - expect).abs() < 1e-9, "{a:?}");
        // Yaw: c/b (F_cw - F_ccw) = 4 (c/b) delta with F_ccw = m g / 4 - delta >= 0.
        let cb = 3.2320e-7 / 2.9842e-5;
        let yaw = 4.0 * cb * (weight / 4.0f64).min(3.625 - weight / 4.0);
        assert!((a[2] - yaw).abs() < 1e-9, "{a:?} vs {yaw}");
        // Without rotors: the knapsack bound, which lets the yaw torque float.
        let mut bare = AirframeInfo::paper();
        bare.rotors.truncate(3);
        let k = hover_torque_authority(&bare);
        assert!(k.iter().all(|v| v.is_finite()), "{k:?}");
    }

    #[test]
    fn motor_lag_caps_the_surface_bandwidth() {
        let mut af = AirframeInfo::paper();
        for r in &mut af.rotors {
            r.time_constant_s = 0.04;
        }
        let c = ItsmcConfig::for_airframe(&af, PAPER_DT_S, &DesignParams::default()).unwrap();
        assert!(
            c.surface.k1.iter().all(|k| (k - 12.5).abs() < 1e-12),
            "{:?}",
            c.surface.k1
        );
    }

    #[test]
    fn an_airframe_without_hover_margin_is_an_error_naming_the_limit() {
        let mut af = AirframeInfo::paper();
        af.limits.u1_max_n = 7.0;
        let err = ItsmcConfig::for_airframe(&af, PAPER_DT_S, &DesignParams::default()).unwrap_err();
        assert!(err.to_string().contains("vehicle.limits.u1_max_n"), "{err}");
        af.limits.u1_max_n = 14.5;
        af.inertia_kg_m2[1] = 0.0;
        let err = ItsmcConfig::for_airframe(&af, PAPER_DT_S, &DesignParams::default()).unwrap_err();
        assert!(err.to_string().contains("inertia_kg_m2[1]"), "{err}");
    }
}
