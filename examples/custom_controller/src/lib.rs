//! `pd_hover`: a minimal controller added from outside the quadsim crates.
//!
//! A proportional-derivative law in acceleration units, mapped to a wrench with the mass and
//! inertia of the airframe it flies (so it needs no per-airframe tuning):
//! `a = kp (p_d - p) - kd v` for position, `alpha = kp_att (angle_d - angle) - kd_att rate`
//! for attitude, with the roll and pitch references of a small-angle thrust-vector mapping.

use quadsim::controllers::check::{self, Checked, Invalid};
use quadsim::controllers::registry::{BuildContext, Entry, Params};
use quadsim::controllers::{Command, ControlInput, Controller, ControllerError};
use serde::{Deserialize, Serialize};

/// `[controller.pd_hover]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PdHoverParams {
    /// Position natural frequency, rad/s.
    pub position_wn_rad_s: f64,
    /// Attitude natural frequency, rad/s.
    pub attitude_wn_rad_s: f64,
    /// Damping ratio of both loops.
    pub damping: f64,
    /// Tilt limit, rad.
    pub max_tilt_rad: f64,
}

impl Default for PdHoverParams {
    fn default() -> Self {
        Self {
            position_wn_rad_s: 1.5,
            attitude_wn_rad_s: 12.0,
            damping: 0.9,
            max_tilt_rad: 0.4,
        }
    }
}

/// The controller.
#[derive(Debug, Clone)]
pub struct PdHover {
    p: PdHoverParams,
}

impl Controller for PdHover {
    fn name(&self) -> &str {
        "pd_hover"
    }

    fn update(&mut self, input: &ControlInput<'_>) -> Result<Command, ControllerError> {
        let (m, r, af) = (input.measurement, input.reference, input.airframe);
        let (wp, wa, z) = (self.p.position_wn_rad_s, self.p.attitude_wn_rad_s, self.p.damping);
        let acc: [f64; 3] =
            std::array::from_fn(|k| wp * wp * (r.position_m[k] - m.position_m[k]) - 2.0 * z * wp * m.velocity_m_s[k]);
        let (s, c) = m.euler_rad[2].sin_cos();
        let g = af.gravity_m_s2;
        let tilt = self.p.max_tilt_rad;
        // Small-angle inversion of the thrust direction in the yawed frame.
        let pitch_d = ((acc[0] * c + acc[1] * s) / g).clamp(-tilt, tilt);
        let roll_d = ((acc[0] * s - acc[1] * c) / g).clamp(-tilt, tilt);
        let [roll, pitch, yaw] = m.euler_rad;
        let thrust = af.mass_kg * (g + acc[2]) / (roll.cos() * pitch.cos()).max(0.5);
        let yaw_err = (r.yaw_rad - yaw + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI;
        let att = |err: f64, rate: f64, w: f64| w * w * err - 2.0 * z * w * rate;
        let [i1, i2, i3] = af.inertia_kg_m2;
        let gyro = m.gyro_rad_s;
        let u = [
            thrust,
            i1 * att(roll_d - roll, gyro[0], wa),
            i2 * att(pitch_d - pitch, gyro[1], wa),
            i3 * att(yaw_err, gyro[2], wa / 3.0),
        ];
        Ok(Command::Wrench(af.limits.saturate(u)))
    }
}

/// `[controller.pd_hover]` `key` is positive and finite: the rule of [`check::positive`], in this
/// plugin's own words. A [`Checked`] error becomes a [`ControllerError`] with `?`.
fn positive(key: &str, v: f64) -> Checked {
    let key = format!("pd_hover.{key}");
    check::positive(&key, v).map_err(|_| Invalid::new(key, format!("must be a positive finite number, got {v}")))
}

fn build(params: &Params, ctx: &BuildContext<'_>) -> Result<Box<dyn Controller>, ControllerError> {
    params.only("pd_hover", &["pd_hover"])?;
    let p: PdHoverParams = params.section("pd_hover", &PdHoverParams::default())?;
    positive("position_wn_rad_s", p.position_wn_rad_s)?;
    positive("attitude_wn_rad_s", p.attitude_wn_rad_s)?;
    positive("damping", p.damping)?;
    positive("max_tilt_rad", p.max_tilt_rad)?;
    if ctx.airframe.mass_kg <= 0.0 || ctx.airframe.inertia_kg_m2.iter().any(|i| *i <= 0.0) {
        return Err(Invalid::new("", "pd_hover needs a positive mass and inertia").into());
    }
    Ok(Box::new(PdHover { p }))
}

/// The registry entry: `quadsim::controllers::registry::Registry::default().with(ENTRY)`.
pub const ENTRY: Entry = Entry {
    name: "pd_hover",
    description: "example plugin: PD position and attitude loops scaled by mass and inertia",
    sections: &["pd_hover"],
    build,
};
