//! Videos of runs: a run's `scene.json` and `log.csv` become frames (feature `render`), side by
//! side when several runs are shown on one clock, then an MP4 (and optionally PNG frames and a
//! GIF). The renderer only ever sees plain scene snapshots. A fleet run (several vehicles in
//! one world, [`FleetRun`]) is drawn in one view, each vehicle labelled ([`render_fleet`]).
//!
//! The options ([`VideoOptions`], [`VideoArgs`], [`CameraConfig`]) exist without the `render`
//! feature too, so that a command line parses the same either way.

mod args;
#[cfg(feature = "render")]
mod bench;
mod camera;
#[cfg(feature = "render")]
mod fleet;
#[cfg(feature = "render")]
mod fleet_camera;
#[cfg(feature = "render")]
mod fleet_run;
#[cfg(feature = "render")]
pub(crate) mod frame;
#[cfg(feature = "render")]
mod layout;
#[cfg(feature = "render")]
pub(crate) mod meshes;
mod obstacle_track;
pub(crate) mod output;
#[cfg(feature = "render")]
mod progress;
#[cfg(feature = "render")]
pub(crate) mod vehicle;
#[cfg(feature = "render")]
mod video;

use std::path::PathBuf;

use crate::log::Recording;
use crate::scene::SceneDescription;

pub use args::{OptionError, RenderOutArgs, VideoArgs};
#[cfg(feature = "render")]
pub use bench::{Phase, VideoBench, bench_video};
pub use camera::CameraConfig;
#[cfg(feature = "render")]
pub use fleet::{FAULT_LABEL_RGBA, FleetBuilder, LABEL_RGBA, latest_fault, vehicle_label};
#[cfg(feature = "render")]
pub use fleet_camera::{FOLLOW_TAU_S, FleetCamera, SHRINK_TAU_S};
#[cfg(feature = "render")]
pub use fleet_run::{FleetRun, FleetVehicle};
#[cfg(feature = "render")]
pub use frame::FrameBuilder;
pub use obstacle_track::ObstacleTrack;
pub use output::partial_path;
#[cfg(feature = "render")]
pub use video::{LiveMessage, LiveSink, render_fleet, render_live, render_video};

/// One run to show.
pub struct RunView<'a> {
    /// Its static scene.
    pub scene: &'a SceneDescription,
    /// Its log.
    pub log: &'a Recording,
    /// How it ended (shown in the overlay at the end).
    pub status: String,
}

/// Options of a video.
#[derive(Debug, Clone)]
pub struct VideoOptions {
    /// Frame width, px (even).
    pub width: u32,
    /// Frame height, px (even).
    pub height: u32,
    /// Frames per second.
    pub fps: u32,
    /// Camera (what is unset derives from each run's airframe).
    pub camera: CameraConfig,
    /// Allow a hardware adapter (default: software only).
    pub allow_gpu: bool,
    /// Directional-light shadows (on by default; costly on a software rasterizer).
    pub shadows: bool,
    /// MSAA samples per pixel (1 by default; 4 smooths edges at about 1.6 times the cost).
    pub msaa: u32,
    /// Also write every frame as PNG into this folder.
    pub png_frames: Option<PathBuf>,
    /// Also write a short GIF (10 frames/s, 480 px wide, at most 20 s).
    pub gif: Option<PathBuf>,
    /// Show progress with an ETA on stderr (a bar on a terminal, a line per 10 % otherwise).
    pub progress: bool,
}

impl VideoOptions {
    /// Checks the options a caller could get wrong: even sizes from 16 to 3840 px, 1 to 240
    /// frames/s, 1 or 4 MSAA samples, a field of view from 1 to 170 degrees, a positive
    /// camera distance.
    pub fn validate(&self) -> Result<(), OptionError> {
        let bad = |key: &'static str, reason: String| Err(OptionError { key, reason });
        let option = |key: &'static str, r: Result<(), quadsim_core::check::Invalid>| {
            r.map_err(|e| OptionError { key, reason: e.reason })
        };
        option("width", crate::scenario::video_size("width", self.width))?;
        option("height", crate::scenario::video_size("height", self.height))?;
        option("fps", crate::scenario::video_fps("fps", self.fps))?;
        if self.msaa != 1 && self.msaa != 4 {
            return bad("msaa", format!("must be 1 or 4 samples per pixel, got {}", self.msaa));
        }
        let c = &self.camera;
        if !(c.fov_deg >= 1.0 && c.fov_deg <= 170.0) {
            return bad("fov-deg", format!("must be from 1 to 170 degrees, got {}", c.fov_deg));
        }
        if let Some(d) = c.distance_m.filter(|d| !(d.is_finite() && *d > 0.0 && *d <= 1e4)) {
            return bad("distance", format!("must be in (0, 1e4] m, got {d}"));
        }
        for (key, p) in [("eye", c.eye_m), ("look-at", c.look_at_m)] {
            if let Some(p) = p.filter(|p| p.iter().any(|v| !v.is_finite() || v.abs() > 1e6)) {
                return bad(key, format!("must be finite and within 1e6 m, got {p:?}"));
            }
        }
        Ok(())
    }
}

impl Default for VideoOptions {
    fn default() -> Self {
        Self {
            width: 1280,
            height: 720,
            fps: 30,
            camera: CameraConfig::chase(),
            allow_gpu: false,
            shadows: true,
            msaa: 1,
            png_frames: None,
            gif: None,
            progress: false,
        }
    }
}

/// What was written.
#[derive(Debug, Clone)]
pub struct VideoReport {
    /// Frames encoded.
    pub frames: u64,
    /// The adapter used.
    pub adapter: String,
    /// Wall time, s.
    pub wall_s: f64,
}
