//! Short looping GIFs, e.g. of every n-th frame of a flight, downscaled, for a README.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use super::downscale::resize_area;
use super::error::VideoError;

/// Highest accepted input frame rate: GIF delays are whole centiseconds.
const MAX_FPS: u32 = 100;
/// NeuQuant speed of `gif::Frame::from_rgba_speed` (1 best .. 30 fastest; 10 is the crate's
/// recommended compromise).
const QUANT_SPEED: i32 = 10;

/// Writes an endlessly looping GIF.
///
/// Frames may have any size: each kept frame is resized (area average) to the GIF's size,
/// then quantized to its own 256-colour palette (`gif::Frame::from_rgba_speed`). With
/// [`every`](Self::every) only every n-th pushed frame is kept, so the GIF plays at `fps / n`
/// frames per second in real time. Alpha is 1-bit in GIF: fully transparent pixels stay
/// transparent, all others become opaque.
///
/// Browsers show delays below 2 cs as 10 cs, so keep `fps / n` at 50 or less.
pub struct GifWriter {
    path: PathBuf,
    width: u32,
    height: u32,
    fps: u32,
    every: u32,
    encoder: gif::Encoder<BufWriter<File>>,
    /// Frames pushed so far.
    pushed: u64,
    /// Frames written so far.
    written: u64,
}

impl std::fmt::Debug for GifWriter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GifWriter")
            .field("path", &self.path)
            .field("width", &self.width)
            .field("height", &self.height)
            .field("fps", &self.fps)
            .field("every", &self.every)
            .field("pushed", &self.pushed)
            .finish_non_exhaustive()
    }
}

impl GifWriter {
    /// Creates `path` for a `width` x `height` GIF of frames pushed at `fps` frames per second
    /// (every pushed frame kept; see [`every`](Self::every)).
    ///
    /// # Errors
    ///
    /// [`VideoError::Invalid`] if a side is zero or above 65535, or `fps` is not in 1..=100;
    /// [`VideoError::Io`] if the file cannot be created or written.
    pub fn create(path: &Path, width: u32, height: u32, fps: u32) -> Result<Self, VideoError> {
        let (Ok(w16), Ok(h16)) = (u16::try_from(width), u16::try_from(height)) else {
            return Err(VideoError::invalid(
                path,
                format!("GIF size {width}x{height} exceeds 65535x65535"),
            ));
        };
        if width == 0 || height == 0 {
            return Err(VideoError::invalid(path, format!("GIF size {width}x{height} is empty")));
        }
        if fps == 0 || fps > MAX_FPS {
            return Err(VideoError::invalid(
                path,
                format!("frame rate {fps} fps is not in 1..={MAX_FPS}"),
            ));
        }
        let file = File::create(path).map_err(|e| VideoError::io(path, "create", e))?;
        let mut encoder =
            gif::Encoder::new(BufWriter::new(file), w16, h16, &[]).map_err(|e| VideoError::gif(path, "write", e))?;
        encoder
            .set_repeat(gif::Repeat::Infinite)
            .map_err(|e| VideoError::gif(path, "write", e))?;
        Ok(Self {
            path: path.to_path_buf(),
            width,
            height,
            fps,
            every: 1,
            encoder,
            pushed: 0,
            written: 0,
        })
    }

    /// Keeps only every `n`-th pushed frame (the 1st, the (n+1)-th, ...); `n = 0` counts as 1.
    #[must_use]
    pub fn every(mut self, n: u32) -> Self {
        self.every = n.max(1);
        self
    }

    /// The file being written.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Offers one frame; it is written if it is one of the kept frames.
    ///
    /// # Errors
    ///
    /// [`VideoError::Invalid`] for an empty frame; [`VideoError::Gif`] or [`VideoError::Io`]
    /// if writing fails.
    pub fn push(&mut self, frame: &image::RgbaImage) -> Result<(), VideoError> {
        if frame.width() == 0 || frame.height() == 0 {
            return Err(VideoError::invalid(
                &self.path,
                format!("frame {} is empty", self.pushed),
            ));
        }
        let index = self.pushed;
        self.pushed += 1;
        if !index.is_multiple_of(u64::from(self.every)) {
            return Ok(());
        }
        let mut pixels = if frame.dimensions() == (self.width, self.height) {
            frame.as_raw().clone()
        } else {
            resize_area(frame.as_raw(), frame.dimensions(), (self.width, self.height))
                .ok_or_else(|| VideoError::invalid(&self.path, format!("frame {index} has a bad size")))?
        };
        // Sizes were checked to fit u16 in `create`.
        let mut gif_frame =
            gif::Frame::from_rgba_speed(self.width as u16, self.height as u16, &mut pixels, QUANT_SPEED);
        gif_frame.delay = self.delay_cs(self.written);
        self.encoder
            .write_frame(&gif_frame)
            .map_err(|e| VideoError::gif(&self.path, "write", e))?;
        self.written += 1;
        Ok(())
    }

    /// Writes the trailer and flushes; returns the number of frames in the GIF.
    ///
    /// # Errors
    ///
    /// [`VideoError::Invalid`] if no frame was written; [`VideoError::Gif`] or
    /// [`VideoError::Io`] if writing fails.
    pub fn finish(self) -> Result<u64, VideoError> {
        let mut out = self
            .encoder
            .into_inner()
            .map_err(|e| VideoError::gif(&self.path, "write", e))?;
        out.flush().map_err(|e| VideoError::io(&self.path, "write", e))?;
        if self.written == 0 {
            return Err(VideoError::invalid(&self.path, "no frames were pushed"));
        }
        Ok(self.written)
    }

    /// Delay of the `k`-th written frame in centiseconds: differences of rounded cumulative
    /// times, so the GIF's total length matches real time; at least 1 cs.
    fn delay_cs(&self, k: u64) -> u16 {
        let step = u64::from(self.every) * 100;
        let fps = u64::from(self.fps);
        let at = |i: u64| (i.saturating_mul(step) + fps / 2) / fps;
        u16::try_from(at(k + 1) - at(k)).unwrap_or(u16::MAX).max(1)
    }
}
