//! `[video]`: camera, size and frame rate of a run's video.

use crate::check::{Checked, Invalid};
use serde::{Deserialize, Serialize};

/// `[video]`. The camera's distance and the reference marker scale with the airframe's size
/// unless set here.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct VideoConfig {
    /// `chase` (behind the vehicle), `fixed` (at `eye_m`, looking at the vehicle) or `top_down`
    /// (straight down onto it); `top-down` is accepted too.
    pub camera: CameraKind,
    /// Eye of the `fixed` camera, m (default [-6, -8, 5]). Only with `camera = "fixed"`.
    pub eye_m: Option<[f64; 3]>,
    /// The point the camera looks at, m (default: the vehicle; the chase camera looks a little
    /// ahead of it).
    pub look_at_m: Option<[f64; 3]>,
    /// `chase`: distance behind the vehicle; `top_down`: height above it, m (default: 4 and 6
    /// times the airframe's span, rotor tip to rotor tip). Not with `camera = "fixed"`.
    pub distance_m: Option<f64>,
    /// Vertical field of view, degrees (1 to 170).
    pub fov_deg: f64,
    /// Frame width, px (even).
    pub width: u32,
    /// Frame height, px (even).
    pub height: u32,
    /// Frames per second.
    pub fps: u32,
}

/// Default vertical field of view, degrees.
pub const DEFAULT_FOV_DEG: f64 = 60.0;
/// Default eye of the fixed camera, m.
pub const DEFAULT_FIXED_EYE_M: [f64; 3] = [-6.0, -8.0, 5.0];

impl Default for VideoConfig {
    fn default() -> Self {
        Self {
            camera: CameraKind::Chase,
            eye_m: None,
            look_at_m: None,
            distance_m: None,
            fov_deg: DEFAULT_FOV_DEG,
            width: 1280,
            height: 720,
            fps: 30,
        }
    }
}

/// Camera placement of a video. Scenario files and the command line accept the same names:
/// `chase`, `fixed`, `top_down` (also `top-down` and `top`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum CameraKind {
    /// Behind and above the vehicle, along its heading.
    #[default]
    Chase,
    /// A fixed eye looking at the vehicle.
    Fixed,
    /// Straight down onto the vehicle.
    #[serde(alias = "top-down", alias = "top")]
    TopDown,
}

impl CameraKind {
    /// Every camera with the names it is accepted under, the first one canonical (the same in
    /// scenario files and on the command line).
    pub const NAMES: [(CameraKind, &'static [&'static str]); 3] = [
        (CameraKind::Chase, &["chase"]),
        (CameraKind::Fixed, &["fixed"]),
        (CameraKind::TopDown, &["top_down", "top-down", "top"]),
    ];
}

impl std::str::FromStr for CameraKind {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        Self::NAMES
            .iter()
            .find(|(_, names)| names.contains(&s))
            .map(|(kind, _)| *kind)
            .ok_or_else(|| format!("unknown camera `{s}` (chase, fixed or top_down)"))
    }
}

impl VideoConfig {
    /// Range checks: the first bad value, with its dotted key.
    pub fn check(&self) -> Checked {
        super::video_size("video.width", self.width)?;
        super::video_size("video.height", self.height)?;
        super::video_fps("video.fps", self.fps)?;
        if !(self.fov_deg >= 1.0 && self.fov_deg <= 170.0) {
            return Err(Invalid::new(
                "video.fov_deg",
                format!("must be from 1 to 170 degrees, got {}", self.fov_deg),
            ));
        }
        if let Some(d) = self.distance_m {
            if !(d.is_finite() && d > 0.0 && d <= 1e4) {
                return Err(Invalid::new(
                    "video.distance_m",
                    format!("must be in (0, 1e4] m, got {d}"),
                ));
            }
            if self.camera == CameraKind::Fixed {
                return Err(Invalid::new(
                    "video.distance_m",
                    "the fixed camera does not use it (set video.eye_m)",
                ));
            }
        }
        for (key, v) in [("video.eye_m", self.eye_m), ("video.look_at_m", self.look_at_m)] {
            if let Some(p) = v.filter(|p| p.iter().any(|c| !c.is_finite() || c.abs() > 1e6)) {
                return Err(Invalid::new(key, format!("must be finite and within 1e6 m, got {p:?}")));
            }
        }
        if self.eye_m.is_some() && self.camera != CameraKind::Fixed {
            return Err(Invalid::new(
                "video.eye_m",
                "only the fixed camera uses it (set video.camera = \"fixed\", or video.distance_m)",
            ));
        }
        if let (Some(eye), Some(at)) = (self.eye_m, self.look_at_m)
            && eye == at
        {
            return Err(Invalid::new("video.look_at_m", "must differ from video.eye_m"));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn both_spellings_of_top_down_are_accepted_in_files_and_on_the_command_line() {
        for s in ["top_down", "top-down", "top"] {
            let v: VideoConfig = toml::from_str(&format!("camera = \"{s}\"")).unwrap();
            assert_eq!(v.camera, CameraKind::TopDown, "{s}");
            assert_eq!(s.parse::<CameraKind>(), Ok(CameraKind::TopDown), "{s}");
        }
        assert!(toml::from_str::<VideoConfig>("camera = \"sideways\"").is_err());
        assert!("sideways".parse::<CameraKind>().is_err());
        for (kind, names) in CameraKind::NAMES {
            let serde_name: CameraKind = toml::from_str::<VideoConfig>(&format!("camera = \"{}\"", names[0]))
                .unwrap()
                .camera;
            assert_eq!(serde_name, kind, "the canonical name is serde's");
        }
    }

    #[test]
    fn keys_a_camera_does_not_use_are_rejected() {
        let fixed_distance = VideoConfig {
            camera: CameraKind::Fixed,
            distance_m: Some(3.0),
            ..Default::default()
        };
        assert_eq!(fixed_distance.check().unwrap_err().key, "video.distance_m");
        let chase_eye = VideoConfig {
            eye_m: Some([1.0, 2.0, 3.0]),
            ..Default::default()
        };
        assert_eq!(chase_eye.check().unwrap_err().key, "video.eye_m");
        let fov = VideoConfig {
            fov_deg: 0.0,
            ..Default::default()
        };
        assert_eq!(fov.check().unwrap_err().key, "video.fov_deg");
        assert!(VideoConfig::default().check().is_ok());
    }
}
