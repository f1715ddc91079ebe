//! When a run ends early: the vehicle crashed (tilt, world bounds) or the state diverged.

use quadsim_controllers::frames;

use crate::plant::VehicleState;
use crate::world::WorldConfig;

/// Distance from the origin beyond which any plant's state counts as diverged, m. No scenario
/// of a quadrotor simulator flies 10 km; a controller that drives the paper plant there has
/// lost it.
pub const MAX_DISTANCE_M: f64 = 1.0e4;
/// Speed beyond which the state counts as diverged, m/s (racing quadrotors reach about 50).
pub const MAX_SPEED_M_S: f64 = 200.0;
/// Body rate beyond which the state counts as diverged, rad/s (aggressive flips reach about 20).
pub const MAX_BODY_RATE_RAD_S: f64 = 200.0;
/// Pitch beyond which the paper plant's Z-Y-X Euler model of eq. (1) is singular, rad (85 deg).
pub const MAX_EULER_PITCH_RAD: f64 = 85.0 * std::f64::consts::PI / 180.0;

/// Why the state counts as diverged at `t_s`, if it does: a non-finite value, or a distance,
/// speed or body rate beyond [`MAX_DISTANCE_M`], [`MAX_SPEED_M_S`], [`MAX_BODY_RATE_RAD_S`];
/// with `euler_model` also a pitch beyond [`MAX_EULER_PITCH_RAD`].
pub fn divergence(state: &VehicleState, euler_model: bool, t_s: f64) -> Option<String> {
    let all = state
        .position_m
        .iter()
        .chain(&state.velocity_m_s)
        .chain(&state.body_rate_rad_s)
        .chain(&state.euler_rad);
    if let Some(v) = all.clone().find(|v| !v.is_finite()) {
        return Some(format!("the state became non-finite ({v}) at t = {t_s:.4} s"));
    }
    let norm = |v: &[f64; 3]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
    let checks = [
        ("distance from the origin", norm(&state.position_m), MAX_DISTANCE_M, "m"),
        ("speed", norm(&state.velocity_m_s), MAX_SPEED_M_S, "m/s"),
        ("body rate", norm(&state.body_rate_rad_s), MAX_BODY_RATE_RAD_S, "rad/s"),
    ];
    for (what, value, limit, unit) in checks {
        if value > limit {
            return Some(format!(
                "the state diverged: {what} {value:.4e} {unit} exceeds {limit} {unit} at t = {t_s:.4} s"
            ));
        }
    }
    let pitch = state.euler_rad[1];
    (euler_model && pitch.abs() > MAX_EULER_PITCH_RAD).then(|| {
        format!(
            "the state diverged: pitch {:.1} deg reached the singularity of the Euler-angle model at t = {t_s:.4} s",
            pitch.to_degrees()
        )
    })
}

/// Why the vehicle counts as crashed at `t_s` (tilt or world bounds), if it does.
pub fn crash_reason(state: &VehicleState, world: &WorldConfig, t_s: f64) -> Option<String> {
    let tilt_deg = frames::tilt(&frames::quat_from_wxyz(state.quaternion)).to_degrees();
    if tilt_deg > world.crash.max_tilt_deg {
        return Some(format!(
            "tilted {tilt_deg:.1} deg (limit {} deg) at t = {t_s:.3} s",
            world.crash.max_tilt_deg
        ));
    }
    let p = state.position_m;
    let outside = (0..3).any(|k| p[k] < world.bounds_min_m[k] || p[k] > world.bounds_max_m[k]);
    outside.then(|| format!("left the world bounds at {p:?} m at t = {t_s:.3} s"))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hover() -> VehicleState {
        VehicleState {
            quaternion: [1.0, 0.0, 0.0, 0.0],
            ..Default::default()
        }
    }

    #[test]
    fn divergence_bounds_are_the_documented_ones() {
        assert_eq!(divergence(&hover(), true, 0.0), None);
        let mut s = hover();
        s.position_m = [0.0, 9_999.0, 0.0];
        assert_eq!(divergence(&s, true, 0.0), None);
        s.position_m = [0.0, 26_000.0, 0.0];
        assert!(divergence(&s, false, 1.0).unwrap().contains("distance"));
        let mut s = hover();
        s.velocity_m_s = [150.0, 150.0, 0.0]; // 212 m/s
        assert!(divergence(&s, false, 1.0).unwrap().contains("speed"));
        let mut s = hover();
        s.body_rate_rad_s = [f64::NAN, 0.0, 0.0];
        assert!(divergence(&s, false, 1.0).unwrap().contains("non-finite"));
        let mut s = hover();
        s.euler_rad = [0.0, 1.5, 0.0]; // 86 deg
        assert!(divergence(&s, true, 1.0).unwrap().contains("singularity"));
        assert_eq!(divergence(&s, false, 1.0), None);
    }
}
