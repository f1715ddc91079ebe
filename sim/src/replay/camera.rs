//! Where a video's camera is, from the `[video]` camera keys and the airframe's size.

#[cfg(feature = "render")]
use crate::render::Camera;
#[cfg(feature = "render")]
use crate::scenario::DEFAULT_FIXED_EYE_M;
#[cfg(all(test, feature = "render"))]
use crate::scenario::DEFAULT_FOV_DEG;
use crate::scenario::{CameraKind, VideoConfig};

/// Chase distance behind the vehicle, in airframe spans.
const CHASE_SPANS: f64 = 4.0;
/// Height of the top-down camera above the vehicle, in airframe spans.
const TOP_DOWN_SPANS: f64 = 6.0;

/// The camera keys of a video, unresolved: what is `None` derives from the airframe.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraConfig {
    /// Placement.
    pub kind: CameraKind,
    /// Chase distance or top-down height, m (default: from the airframe's span).
    pub distance_m: Option<f64>,
    /// Vertical field of view, degrees.
    pub fov_deg: f64,
    /// Eye of the fixed camera, m (default [`DEFAULT_FIXED_EYE_M`]).
    pub eye_m: Option<[f64; 3]>,
    /// The point looked at, m (default: the vehicle).
    pub look_at_m: Option<[f64; 3]>,
}

impl Default for CameraConfig {
    fn default() -> Self {
        Self::of(&VideoConfig::default())
    }
}

impl CameraConfig {
    /// The camera keys of a `[video]` table.
    pub fn of(v: &VideoConfig) -> Self {
        Self {
            kind: v.camera,
            distance_m: v.distance_m,
            fov_deg: v.fov_deg,
            eye_m: v.eye_m,
            look_at_m: v.look_at_m,
        }
    }

    /// A chase camera.
    pub fn chase() -> Self {
        Self::default()
    }

    /// A fixed camera at `eye_m` looking at the vehicle.
    pub fn fixed(eye_m: [f64; 3]) -> Self {
        Self {
            kind: CameraKind::Fixed,
            eye_m: Some(eye_m),
            ..Self::default()
        }
    }

    /// The distance (chase) or height (top-down) for an airframe of span `span_m`, m.
    pub fn distance_for(&self, span_m: f64) -> f64 {
        let spans = match self.kind {
            CameraKind::TopDown => TOP_DOWN_SPANS,
            CameraKind::Chase | CameraKind::Fixed => CHASE_SPANS,
        };
        self.distance_m.unwrap_or(spans * span_m)
    }

    #[cfg(feature = "render")]
    /// The camera for a vehicle at `p_m` with heading `yaw_rad`, of span `span_m`.
    pub fn camera(&self, p_m: [f64; 3], yaw_rad: f64, span_m: f64) -> Camera {
        let d = self.distance_for(span_m);
        let (c, s) = (yaw_rad.cos(), yaw_rad.sin());
        let mut camera = match self.kind {
            // Behind and above, looking a little ahead of the vehicle (the proportions of the
            // original 1.8 m / 0.8 m / 0.5 m chase view).
            CameraKind::Chase => Camera::looking_at(
                [p_m[0] - d * c, p_m[1] - d * s, p_m[2] + 0.45 * d],
                self.look_at_m
                    .unwrap_or([p_m[0] + 0.28 * d * c, p_m[1] + 0.28 * d * s, p_m[2]]),
            ),
            CameraKind::Fixed => {
                Camera::looking_at(self.eye_m.unwrap_or(DEFAULT_FIXED_EYE_M), self.look_at_m.unwrap_or(p_m))
            }
            CameraKind::TopDown => {
                let at = self.look_at_m.unwrap_or(p_m);
                Camera {
                    // Image up = the vehicle's heading.
                    up: [c, s, 0.0],
                    ..Camera::looking_at([at[0], at[1], at[2] + d], at)
                }
            }
        };
        camera.fov_y_rad = self.fov_deg.to_radians();
        // Near and far clipping scale with the view distance, so that a 9 cm airframe seen
        // from 0.4 m is not clipped and a 60 m ground is not cut off.
        camera.near_m = (0.02 * d).clamp(0.005, 0.05);
        camera.far_m = (500.0f64).max(50.0 * d);
        camera
    }
}

impl From<&VideoConfig> for CameraConfig {
    fn from(v: &VideoConfig) -> Self {
        Self::of(v)
    }
}

#[cfg(all(test, feature = "render"))]
mod tests {
    use super::*;

    #[test]
    fn the_chase_distance_scales_with_the_span_unless_set() {
        let c = CameraConfig::chase();
        assert!((c.distance_for(0.1) - 0.4).abs() < 1e-12);
        let set = CameraConfig {
            distance_m: Some(3.0),
            ..c
        };
        assert_eq!(set.distance_for(0.1), 3.0);
        let cam = c.camera([1.0, 2.0, 3.0], 0.0, 0.1);
        // 0.4 m behind along the heading (x), 0.18 m above.
        assert!((cam.eye_m[0] - 0.6).abs() < 1e-12 && (cam.eye_m[2] - 3.18).abs() < 1e-12);
        assert!(cam.near_m < 0.01, "{cam:?}");
        assert_eq!(CameraConfig::default().fov_deg, DEFAULT_FOV_DEG);
    }

    #[test]
    fn top_down_looks_straight_down_with_the_heading_up() {
        let c = CameraConfig {
            kind: CameraKind::TopDown,
            ..Default::default()
        };
        let cam = c.camera([1.0, 2.0, 3.0], std::f64::consts::FRAC_PI_2, 0.5);
        assert_eq!(cam.target_m, [1.0, 2.0, 3.0]);
        assert!((cam.eye_m[2] - 6.0).abs() < 1e-12 && cam.eye_m[0] == 1.0);
        assert!(cam.up[0].abs() < 1e-12 && (cam.up[1] - 1.0).abs() < 1e-12);
    }
}
