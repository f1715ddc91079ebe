//! The camera of a fleet video ([`FleetCamera`]): it follows the vehicles' centroid, smoothed,
//! from far enough that a sphere around that point holding every vehicle stays in view.
//!
//! The point looked at eases towards the centroid with a time constant of [`FOLLOW_TAU_S`];
//! the view distance grows at once when the vehicles need more room and shrinks back with
//! [`SHRINK_TAU_S`], so that the picture does not shake. Since the sphere is centred on the
//! point looked at (not on the centroid), the lag never puts a vehicle outside the frame.

use crate::render::Camera;
use crate::scenario::{CameraKind, DEFAULT_FIXED_EYE_M};

use super::camera::CameraConfig;

/// Time constant of the point looked at following the centroid, s.
pub const FOLLOW_TAU_S: f64 = 0.6;
/// Time constant of the view distance shrinking, s.
pub const SHRINK_TAU_S: f64 = 1.5;
/// Room around the vehicles' sphere: the sphere fills at most `1 / MARGIN` of the narrower
/// half field of view.
const MARGIN: f64 = 1.25;
/// Direction from the point looked at to the eye of the chase view, before normalising:
/// behind along the fleet's initial heading and above (the proportions of the chase camera).
const BEHIND: f64 = 1.0;
const ABOVE: f64 = 0.45;

/// The smoothed state of a fleet's camera.
#[derive(Debug, Clone)]
pub struct FleetCamera {
    config: CameraConfig,
    /// Image width / height.
    aspect: f64,
    /// Heading the view is along, rad (the vehicles' mean heading at the first frame).
    heading_rad: Option<f64>,
    centre_m: Option<[f64; 3]>,
    distance_m: f64,
    last_t_s: f64,
}

impl FleetCamera {
    /// The camera for `config` (its kind, field of view, eye, point looked at; a set
    /// distance is the least view distance) in images of `aspect` = width / height.
    pub fn new(config: CameraConfig, aspect: f64) -> Self {
        Self {
            config,
            aspect: if aspect.is_finite() && aspect > 0.0 {
                aspect
            } else {
                16.0 / 9.0
            },
            heading_rad: None,
            centre_m: None,
            distance_m: 0.0,
            last_t_s: 0.0,
        }
    }

    /// The smaller half field of view (vertical or horizontal), rad.
    fn half_fov(&self) -> f64 {
        let half_y = 0.5 * self.config.fov_deg.to_radians();
        let half_x = (half_y.tan() * self.aspect).atan();
        half_y.min(half_x)
    }

    /// The camera at frame time `t_s` (not decreasing) for vehicles at `positions_m` with
    /// headings `yaws_rad` and spans `spans_m` (same lengths, at least one vehicle).
    pub fn camera(&mut self, t_s: f64, positions_m: &[[f64; 3]], yaws_rad: &[f64], spans_m: &[f64]) -> Camera {
        let n = positions_m.len().max(1) as f64;
        let mut centroid = [0.0; 3];
        for p in positions_m {
            for (c, v) in centroid.iter_mut().zip(p) {
                *c += v / n;
            }
        }
        let heading = *self.heading_rad.get_or_insert_with(|| {
            let (s, c) = yaws_rad.iter().fold((0.0, 0.0), |(s, c), y| (s + y.sin(), c + y.cos()));
            if s == 0.0 && c == 0.0 { 0.0 } else { s.atan2(c) }
        });
        let dt = (t_s - self.last_t_s).max(0.0);
        self.last_t_s = t_s;
        let centre = match self.centre_m {
            None => centroid,
            Some(c) => {
                let a = 1.0 - (-dt / FOLLOW_TAU_S).exp();
                [0, 1, 2].map(|i| c[i] + a * (centroid[i] - c[i]))
            }
        };
        let span = spans_m.iter().copied().fold(0.0, f64::max);
        let radius = positions_m
            .iter()
            .map(|p| ((p[0] - centre[0]).powi(2) + (p[1] - centre[1]).powi(2) + (p[2] - centre[2]).powi(2)).sqrt())
            .fold(0.0, f64::max)
            + span;
        let needed = (MARGIN * radius / self.half_fov().sin()).max(self.config.distance_m.unwrap_or(0.0));
        self.distance_m = if self.centre_m.is_none() || needed >= self.distance_m {
            needed
        } else {
            let a = 1.0 - (-dt / SHRINK_TAU_S).exp();
            self.distance_m + a * (needed - self.distance_m)
        };
        self.centre_m = Some(centre);
        self.place(centre, heading, self.distance_m)
    }

    /// The camera looking at `centre` from `d` away, along `heading` (chase) or from above.
    fn place(&self, centre: [f64; 3], heading: f64, d: f64) -> Camera {
        let (c, s) = (heading.cos(), heading.sin());
        let at = self.config.look_at_m.unwrap_or(centre);
        let mut camera = match self.config.kind {
            CameraKind::Chase => {
                let norm = BEHIND.hypot(ABOVE);
                let (b, u) = (d * BEHIND / norm, d * ABOVE / norm);
                Camera::looking_at([centre[0] - b * c, centre[1] - b * s, centre[2] + u], at)
            }
            CameraKind::Fixed => Camera::looking_at(self.config.eye_m.unwrap_or(DEFAULT_FIXED_EYE_M), at),
            CameraKind::TopDown => Camera {
                up: [c, s, 0.0],
                ..Camera::looking_at([centre[0], centre[1], centre[2] + d], at)
            },
        };
        camera.fov_y_rad = self.config.fov_deg.to_radians();
        camera.near_m = (0.02 * d).clamp(0.005, 0.05);
        camera.far_m = 500f64.max(50.0 * d);
        camera
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_view_holds_every_vehicle_and_moves_smoothly() {
        let mut cam = FleetCamera::new(CameraConfig::chase(), 16.0 / 9.0);
        let spans = [0.3, 0.3];
        let first = cam.camera(0.0, &[[0.0, 0.0, 1.0], [4.0, 0.0, 1.0]], &[0.0, 0.0], &spans);
        assert_eq!(first.target_m, [2.0, 0.0, 1.0]);
        let d0 = cam.distance_m;
        // One vehicle jumps away: the target lags the centroid, the distance grows at once.
        let next = cam.camera(0.1, &[[0.0, 0.0, 1.0], [10.0, 0.0, 1.0]], &[0.0, 0.0], &spans);
        assert!(next.target_m[0] > 2.0 && next.target_m[0] < 5.0, "{next:?}");
        assert!(cam.distance_m > d0);
        let seen = |c: &Camera, p: [f64; 3]| {
            let v = [0, 1, 2].map(|i| p[i] - c.eye_m[i]);
            let f = [0, 1, 2].map(|i| c.target_m[i] - c.eye_m[i]);
            let dot = v[0] * f[0] + v[1] * f[1] + v[2] * f[2];
            let norm = |a: [f64; 3]| (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
            (dot / (norm(v) * norm(f))).acos() < cam.half_fov()
        };
        assert!(seen(&next, [10.0, 0.0, 1.0]) && seen(&next, [0.0, 0.0, 1.0]));
        // Back together: the distance shrinks, slowly.
        let big = cam.distance_m;
        cam.camera(0.2, &[[0.0, 0.0, 1.0], [0.5, 0.0, 1.0]], &[0.0, 0.0], &spans);
        assert!(cam.distance_m < big && cam.distance_m > 0.9 * big);
    }

    #[test]
    fn top_down_and_fixed_look_at_the_centroid_and_a_set_distance_is_the_least() {
        let config = CameraConfig {
            kind: CameraKind::TopDown,
            distance_m: Some(30.0),
            ..CameraConfig::chase()
        };
        let mut cam = FleetCamera::new(config, 1.0);
        let c = cam.camera(0.0, &[[0.0, 0.0, 1.0], [2.0, 2.0, 1.0]], &[0.0, 0.0], &[0.2, 0.2]);
        assert_eq!((c.target_m, c.eye_m), ([1.0, 1.0, 1.0], [1.0, 1.0, 31.0]));
        let mut fixed = FleetCamera::new(CameraConfig::fixed([-5.0, 0.0, 3.0]), 1.0);
        let c = fixed.camera(0.0, &[[0.0, 0.0, 1.0], [2.0, 2.0, 1.0]], &[0.0, 0.0], &[0.2, 0.2]);
        assert_eq!((c.target_m, c.eye_m), ([1.0, 1.0, 1.0], [-5.0, 0.0, 3.0]));
    }
}
