//! Encode-speed measurement of [`VideoWriter`] on synthetic frames.

use std::path::Path;
use std::time::{Duration, Instant};

use super::error::VideoError;
use super::mp4_file::VideoWriter;

/// Result of [`bench_encode`].
#[derive(Debug, Clone, PartialEq)]
pub struct EncodeSpeed {
    /// Frame width.
    pub width: u32,
    /// Frame height.
    pub height: u32,
    /// Frames encoded.
    pub frames: u64,
    /// Time spent in [`VideoWriter::push`] and [`VideoWriter::finish`] (colour conversion,
    /// encoding, muxing, writing), not in drawing the frames.
    pub elapsed: Duration,
    /// Size of the file written, in bytes.
    pub bytes: u64,
}

impl EncodeSpeed {
    /// Encoded frames per second.
    pub fn fps(&self) -> f64 {
        self.frames as f64 / self.elapsed.as_secs_f64().max(1e-9)
    }

    /// Mean bitrate of the file at `video_fps` frames per second, in bit/s.
    pub fn bitrate_bps(&self, video_fps: u32) -> f64 {
        self.bytes as f64 * 8.0 * f64::from(video_fps) / (self.frames.max(1) as f64)
    }
}

/// Encodes `frames` synthetic frames (a moving gradient with a moving square) of
/// `width` x `height` at 30 fps into `path` and times it.
///
/// # Errors
///
/// As [`VideoWriter::create_mp4`], [`VideoWriter::push`] and [`VideoWriter::finish`].
pub fn bench_encode(path: &Path, width: u32, height: u32, frames: u64) -> Result<EncodeSpeed, VideoError> {
    const FPS: u32 = 30;
    let mut writer = VideoWriter::create_mp4(path, width, height, FPS)?;
    let mut elapsed = Duration::ZERO;
    for k in 0..frames {
        let frame = synthetic_frame(width, height, k, frames);
        let start = Instant::now();
        writer.push(&frame)?;
        elapsed += start.elapsed();
    }
    let start = Instant::now();
    let frames = writer.finish()?;
    elapsed += start.elapsed();
    let bytes = std::fs::metadata(path)
        .map_err(|e| VideoError::io(path, "read", e))?
        .len();
    Ok(EncodeSpeed {
        width,
        height,
        frames,
        elapsed,
        bytes,
    })
}

/// Frame `k` of `n` of a synthetic clip: a diagonal gradient scrolling right and down, whose
/// brightness ramps up over the clip, and a dark square moving across it. Opaque.
pub(crate) fn synthetic_frame(width: u32, height: u32, k: u64, n: u64) -> image::RgbaImage {
    let w = u64::from(width.max(1));
    let h = u64::from(height.max(1));
    let t = k as f64 / n.max(1) as f64;
    let base = 40.0 + 140.0 * t;
    let side = (w.min(h) / 4).max(1);
    let sq_x = (k * 3) % w;
    let sq_y = h / 3;
    image::RgbaImage::from_fn(width, height, |x, y| {
        let (x, y) = (u64::from(x), u64::from(y));
        if x >= sq_x && x < sq_x + side && y >= sq_y && y < sq_y + side {
            return image::Rgba([20, 20, 60, 255]);
        }
        let fx = ((x + 2 * k) % w) as f64 / w as f64;
        let fy = ((y + k) % h) as f64 / h as f64;
        let r = base + 60.0 * fx - 30.0;
        let g = base + 60.0 * fy - 30.0;
        let b = base + 30.0 * (fx + fy) - 30.0;
        image::Rgba([
            r.clamp(0.0, 255.0) as u8,
            g.clamp(0.0, 255.0) as u8,
            b.clamp(0.0, 255.0) as u8,
            255,
        ])
    })
}
