//! `[[sensors.camera]]`: onboard pinhole cameras, rendered at control instants from the true
//! pose of the vehicle that carries them and shown to its controller (the quadsim crate
//! renders them through [`crate::runner::CameraSource`]; the core only configures and checks).
//!
//! A camera looks along its own +x with +z up in the image (x forward, y left, z up). Its mount
//! is given in the body frame: `xyz_m` is the eye's position, `rpy_deg` the camera frame's
//! orientation (fixed-axis roll, pitch, yaw, as URDF), so the default mount looks along body +x
//! with body +z up in the image, and `rpy_deg = [0, 30, 0]` pitches it 30 degrees down.

use serde::{Deserialize, Serialize};

use crate::check::{self, Checked, Invalid};

/// The most cameras a vehicle carries.
pub const MAX_CAMERAS: usize = 8;
/// The least image side, pixels.
pub const MIN_SIDE_PX: u32 = 16;
/// The greatest image side, pixels.
pub const MAX_SIDE_PX: u32 = 1024;
/// The greatest horizontal field of view, degrees.
pub const MAX_FOV_DEG: f64 = 170.0;
/// The least `near_m`, m.
pub const MIN_NEAR_M: f64 = 1e-3;
/// The greatest `far_m`, m.
pub const MAX_FAR_M: f64 = 1e5;
/// The greatest distance of a mount from the body origin, per axis, m.
pub const MAX_MOUNT_M: f64 = 10.0;

/// What a camera records.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum CameraOutput {
    /// Colour (the frames of the MP4 when `video = true`).
    Rgb,
    /// Distance along the optical axis, m (per-frame statistics in the camera's JSON).
    Depth,
    /// Segmentation labels (per-frame pixel counts of each label in the camera's JSON).
    Segmentation,
}

impl CameraOutput {
    /// Every output, in the default order.
    pub const ALL: [CameraOutput; 3] = [CameraOutput::Rgb, CameraOutput::Depth, CameraOutput::Segmentation];
}

fn default_near_m() -> f64 {
    0.05
}

fn default_far_m() -> f64 {
    100.0
}

fn default_outputs() -> Vec<CameraOutput> {
    CameraOutput::ALL.to_vec()
}

fn default_true() -> bool {
    true
}

/// One `[[sensors.camera]]` entry: a pinhole camera fixed to the body.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CameraConfig {
    /// Name of the camera (letters, digits, `_`, `-`; unique on its vehicle): its files are
    /// `camera_<name>.mp4` and `camera_<name>.json`.
    pub name: String,
    /// Position of the eye (centre of projection) in the body frame, m. Default [0, 0, 0].
    #[serde(default)]
    pub xyz_m: [f64; 3],
    /// Orientation of the camera in the body frame: roll, pitch, yaw (Z-Y-X, as URDF),
    /// degrees. Zero looks along body +x with body +z up in the image; a positive pitch looks
    /// down. Default [0, 0, 0].
    #[serde(default)]
    pub rpy_deg: [f64; 3],
    /// Image width, pixels (even, 16 to 1024).
    pub width: u32,
    /// Image height, pixels (even, 16 to 1024).
    pub height: u32,
    /// Horizontal field of view, degrees, in (0, 170].
    pub fov_deg: f64,
    /// Frame rate, Hz: frames at t = k / rate_hz, each at the first control instant at or
    /// after it; at most `rates.control_hz`.
    pub rate_hz: f64,
    /// Nearest distance seen along the optical axis, m. Default 0.05.
    #[serde(default = "default_near_m")]
    pub near_m: f64,
    /// Farthest distance seen along the optical axis, m (beyond it is sky). Default 100.
    #[serde(default = "default_far_m")]
    pub far_m: f64,
    /// What the camera records: any of "rgb", "depth", "segmentation" (default all three).
    #[serde(default = "default_outputs")]
    pub outputs: Vec<CameraOutput>,
    /// Write the colour frames as `camera_<name>.mp4` (H.264; needs "rgb" in `outputs`).
    /// Default true.
    #[serde(default = "default_true")]
    pub video: bool,
}

impl CameraConfig {
    /// Whether the camera records `output`.
    pub fn records(&self, output: CameraOutput) -> bool {
        self.outputs.contains(&output)
    }
}

/// Whether `name` is a plain camera name: 1 to 64 ASCII letters, digits, `_` and `-`.
fn plain_name(name: &str) -> bool {
    !name.is_empty()
        && name.len() <= 64
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-'))
}

fn side(key: String, v: u32) -> Checked {
    if !(MIN_SIDE_PX..=MAX_SIDE_PX).contains(&v) || !v.is_multiple_of(2) {
        return Err(Invalid::new(
            key,
            format!("must be an even number of pixels from {MIN_SIDE_PX} to {MAX_SIDE_PX}, got {v}"),
        ));
    }
    Ok(())
}

fn camera(key: &str, c: &CameraConfig, control_hz: f64) -> Checked {
    let k = |field: &str| format!("{key}.{field}");
    if !plain_name(&c.name) {
        return Err(Invalid::new(
            k("name"),
            format!(
                "`{}` is not a plain name (1 to 64 letters, digits, `_`, `-`)",
                c.name.escape_debug()
            ),
        ));
    }
    check::each(&k("xyz_m"), &c.xyz_m, |key, v| {
        check::magnitude_at_most(key, v, MAX_MOUNT_M, "m")
    })?;
    check::each(&k("rpy_deg"), &c.rpy_deg, |key, v| {
        check::magnitude_at_most(key, v, 360.0, "degrees")
    })?;
    side(k("width"), c.width)?;
    side(k("height"), c.height)?;
    check::positive_at_most(k("fov_deg"), c.fov_deg, MAX_FOV_DEG, "degrees")?;
    check::positive(k("rate_hz"), c.rate_hz)?;
    if c.rate_hz > control_hz {
        return Err(Invalid::new(
            k("rate_hz"),
            format!(
                "must be at most {control_hz} Hz, the rate of the logged poses (rates.control_hz), got {}",
                c.rate_hz
            ),
        ));
    }
    check::in_range(k("near_m"), c.near_m, MIN_NEAR_M, MAX_FAR_M)?;
    if !(c.far_m > c.near_m && c.far_m <= MAX_FAR_M) {
        return Err(Invalid::new(
            k("far_m"),
            format!(
                "must be above near_m = {} m and at most {MAX_FAR_M} m, got {}",
                c.near_m, c.far_m
            ),
        ));
    }
    if c.outputs.is_empty() {
        return Err(Invalid::new(k("outputs"), "must name at least one output"));
    }
    for (i, o) in c.outputs.iter().enumerate() {
        if c.outputs[..i].contains(o) {
            return Err(Invalid::new(
                format!("{key}.outputs[{i}]"),
                format!("{o:?} is listed twice"),
            ));
        }
    }
    if c.video && !c.records(CameraOutput::Rgb) {
        return Err(Invalid::new(
            k("video"),
            "needs \"rgb\" in outputs (the video is of the colour frames)",
        ));
    }
    Ok(())
}

/// Checks `[[sensors.camera]]` for a run at `control_hz`: at most [`MAX_CAMERAS`], unique
/// plain names, even image sides from [`MIN_SIDE_PX`] to [`MAX_SIDE_PX`], a field of view in
/// (0, [`MAX_FOV_DEG`]], a rate in (0, control_hz], `near_m` < `far_m` within
/// [[`MIN_NEAR_M`], [`MAX_FAR_M`]], a finite mount. Keys are `sensors.camera[i].<field>`.
pub fn validate(cameras: &[CameraConfig], control_hz: f64) -> Checked {
    if cameras.len() > MAX_CAMERAS {
        return Err(Invalid::new(
            "sensors.camera",
            format!("at most {MAX_CAMERAS} cameras a vehicle, got {}", cameras.len()),
        ));
    }
    for (i, c) in cameras.iter().enumerate() {
        let key = format!("sensors.camera[{i}]");
        camera(&key, c, control_hz)?;
        if cameras[..i].iter().any(|o| o.name == c.name) {
            return Err(Invalid::new(
                format!("{key}.name"),
                format!("`{}` is the name of an earlier camera", c.name),
            ));
        }
    }
    Ok(())
}
