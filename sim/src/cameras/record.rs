//! One camera's files in the run folder: `camera_<name>.mp4` (the colour frames, H.264, when
//! `video = true`) and `camera_<name>.json` (intrinsics, mount, label map, and each frame's time
//! with its depth and segmentation statistics).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use image::RgbaImage;
use serde::Serialize;

use super::pose::Mount;
use crate::error::SimError;
use crate::render::{Intrinsics, SensorFrame};
use crate::replay::output::Partial;
use crate::sensors::camera::{CameraConfig, CameraOutput};
use crate::video::VideoWriter;

/// The frame rate of a camera's MP4: `rate_hz` rounded, within what the encoder takes.
pub fn video_fps(rate_hz: f64) -> u32 {
    rate_hz.round().clamp(1.0, 1000.0) as u32
}

/// A failure writing `path`, as the runner reports it.
pub(super) fn output_error(path: &Path, e: impl std::fmt::Display) -> SimError {
    SimError::Output {
        path: path.to_path_buf(),
        source: std::io::Error::other(e.to_string()),
    }
}

/// The depth seen in a frame, m (`null` in JSON where nothing is hit).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
struct DepthStats {
    /// At the image centre (the optical axis).
    centre_m: Option<f32>,
    /// The nearest surface seen.
    min_m: Option<f32>,
    /// The share of pixels that hit a surface (not the sky), 0..1.
    hit_share: f64,
}

/// One frame's line in the JSON.
#[derive(Debug, Clone, PartialEq, Serialize)]
struct FrameLine {
    /// Frame index (its position in the MP4).
    index: usize,
    /// The logged row's time, s.
    t_s: f64,
    /// The camera fault active in the frame: 0 none, 1 blackout, 2 frozen, 3 noise, 4 smudge.
    fault: u8,
    /// The camera's eye, world, m.
    eye_m: [f64; 3],
    /// World from camera, (w, x, y, z).
    rotation_wxyz: [f64; 4],
    #[serde(skip_serializing_if = "Option::is_none")]
    depth: Option<DepthStats>,
    /// Pixels of each label seen.
    #[serde(skip_serializing_if = "Option::is_none")]
    label_pixels: Option<BTreeMap<u16, u64>>,
}

#[derive(Debug, Serialize)]
struct IntrinsicsJson {
    fx: f64,
    fy: f64,
    cx: f64,
    cy: f64,
}

#[derive(Debug, Serialize)]
struct MountJson {
    xyz_m: [f64; 3],
    rpy_deg: [f64; 3],
    rotation_wxyz: [f64; 4],
}

/// `camera_<name>.json`.
#[derive(Debug, Serialize)]
struct CameraJson<'a> {
    name: &'a str,
    width: u32,
    height: u32,
    fov_deg: f64,
    rate_hz: f64,
    near_m: f64,
    far_m: f64,
    outputs: &'a [CameraOutput],
    convention: &'static str,
    intrinsics: IntrinsicsJson,
    mount: MountJson,
    video: Option<String>,
    video_fps: Option<u32>,
    labels: BTreeMap<u16, &'a str>,
    frames: &'a [FrameLine],
}

const CONVENTION: &str = "camera frame x forward, y left, z up; image columns to the right (-y), rows down (-z); \
    pixel centres at integers (ROS); u = cx - fx y / x, v = cy - fy z / x; depth along +x, m; \
    rotation_wxyz is world from camera; mount.rotation_wxyz is body from camera";

/// The MP4 being written.
struct Video {
    partial: Partial,
    writer: VideoWriter,
    path: PathBuf,
    image: RgbaImage,
}

/// One camera's output files, open while the run flies.
pub(super) struct Recorder {
    cfg: CameraConfig,
    mount: Mount,
    intrinsics: Intrinsics,
    json: PathBuf,
    video: Option<Video>,
    frames: Vec<FrameLine>,
}

impl Recorder {
    /// Opens the files of camera `cfg` in `dir` (the MP4 under a temporary name until
    /// [`Recorder::finish`]).
    pub fn create(dir: &Path, cfg: &CameraConfig, mount: Mount, intrinsics: Intrinsics) -> Result<Self, SimError> {
        let video = if cfg.video {
            let path = dir.join(format!("camera_{}.mp4", cfg.name));
            let partial = Partial::new(&path);
            let writer = VideoWriter::create_mp4(partial.path(), cfg.width, cfg.height, video_fps(cfg.rate_hz))
                .map_err(|e| output_error(&path, e))?;
            Some(Video {
                partial,
                writer,
                path,
                image: RgbaImage::new(cfg.width, cfg.height),
            })
        } else {
            None
        };
        Ok(Self {
            cfg: cfg.clone(),
            mount,
            intrinsics,
            json: dir.join(format!("camera_{}.json", cfg.name)),
            video,
            frames: Vec::new(),
        })
    }

    /// Records `frame`, taken at `t_s` from `eye_m` with `rotation_wxyz`, with the camera
    /// fault `fault` active (its code, 0 none).
    pub fn push(
        &mut self,
        t_s: f64,
        (eye_m, rotation_wxyz): ([f64; 3], [f64; 4]),
        fault: u8,
        frame: &SensorFrame,
    ) -> Result<(), SimError> {
        if let Some(v) = &mut self.video {
            for (px, rgb) in v.image.pixels_mut().zip(frame.rgb.chunks_exact(3)) {
                *px = image::Rgba([rgb[0], rgb[1], rgb[2], 255]);
            }
            v.writer.push(&v.image).map_err(|e| output_error(&v.path, e))?;
        }
        let depth = self.cfg.records(CameraOutput::Depth).then(|| depth_stats(frame));
        let label_pixels = self.cfg.records(CameraOutput::Segmentation).then(|| {
            let mut counts = BTreeMap::new();
            for l in &frame.segmentation {
                *counts.entry(*l).or_insert(0) += 1;
            }
            counts
        });
        self.frames.push(FrameLine {
            index: self.frames.len(),
            t_s,
            fault,
            eye_m,
            rotation_wxyz,
            depth,
            label_pixels,
        });
        Ok(())
    }

    /// Finishes the MP4 (renamed into place) and writes the JSON; `labels` maps each label to
    /// the name of what it marks.
    pub fn finish(self, labels: &[(u16, String)]) -> Result<(), SimError> {
        let (video, video_fps) = match self.video {
            Some(v) => {
                v.writer.finish().map_err(|e| output_error(&v.path, e))?;
                v.partial.commit().map_err(|e| output_error(&v.path, e))?;
                (
                    v.path.file_name().map(|n| n.to_string_lossy().into_owned()),
                    Some(video_fps(self.cfg.rate_hz)),
                )
            }
            None => (None, None),
        };
        let c = &self.cfg;
        let i = self.intrinsics;
        let json = CameraJson {
            name: &c.name,
            width: c.width,
            height: c.height,
            fov_deg: c.fov_deg,
            rate_hz: c.rate_hz,
            near_m: c.near_m,
            far_m: c.far_m,
            outputs: &c.outputs,
            convention: CONVENTION,
            intrinsics: IntrinsicsJson {
                fx: i.fx,
                fy: i.fy,
                cx: i.cx,
                cy: i.cy,
            },
            mount: MountJson {
                xyz_m: c.xyz_m,
                rpy_deg: c.rpy_deg,
                rotation_wxyz: quadsim_controllers::frames::quat_to_wxyz(&self.mount.rotation),
            },
            video,
            video_fps,
            labels: labels.iter().map(|(l, n)| (*l, n.as_str())).collect(),
            frames: &self.frames,
        };
        let text = serde_json::to_string_pretty(&json).map_err(|e| output_error(&self.json, e))?;
        crate::output::write_atomic(&self.json, text.as_bytes()).map_err(|e| output_error(&self.json, e))
    }
}

/// The depth statistics of `frame`.
fn depth_stats(frame: &SensorFrame) -> DepthStats {
    let (w, h) = (frame.width as usize, frame.height as usize);
    let finite = |d: f32| d.is_finite().then_some(d);
    // The centre of an even-sized image is a pixel corner: the mean of the four around it.
    let around = [
        (h / 2 - 1, w / 2 - 1),
        (h / 2 - 1, w / 2),
        (h / 2, w / 2 - 1),
        (h / 2, w / 2),
    ];
    let centre: Option<Vec<f32>> = around
        .iter()
        .map(|(r, c)| frame.depth_m.get(r * w + c).copied().and_then(finite))
        .collect();
    let hits = frame.depth_m.iter().filter(|d| d.is_finite()).count();
    DepthStats {
        centre_m: centre.map(|v| v.iter().sum::<f32>() / v.len() as f32),
        min_m: frame.depth_m.iter().copied().filter(|d| d.is_finite()).reduce(f32::min),
        hit_share: hits as f64 / frame.depth_m.len().max(1) as f64,
    }
}
