//! Checks of [`VideoOptions`], so that a bad command line is an input error before anything
//! is simulated or rendered.

use super::VideoOptions;
use crate::check::{Checked, Invalid};
use crate::scenario::{video_fps, video_size};

/// MSAA sample counts every WebGPU adapter supports for the formats used here.
pub const MSAA_SAMPLES: [u32; 2] = [1, 4];

impl VideoOptions {
    /// Checks the frame size (even, 2 to 3840 px), the frame rate (1 to 240) and the MSAA
    /// sample count (1 or 4). Keys are the option names (`width`, `height`, `fps`, `msaa`).
    pub fn validate(&self) -> Checked {
        video_size("width", self.width)?;
        video_size("height", self.height)?;
        video_fps("fps", self.fps)?;
        if !MSAA_SAMPLES.contains(&self.msaa) {
            return Err(Invalid::new(
                "msaa",
                format!("must be 1 or 4 samples per pixel, got {}", self.msaa),
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn msaa_3_and_odd_sizes_are_rejected() {
        assert!(VideoOptions::default().validate().is_ok());
        let e = VideoOptions {
            msaa: 3,
            ..Default::default()
        }
        .validate()
        .unwrap_err();
        assert_eq!(e.key, "msaa");
        assert!(e.reason.contains("1 or 4"), "{e}");
        for (w, h, fps) in [(641, 480, 30), (640, 0, 30), (640, 480, 0), (8000, 480, 30)] {
            let o = VideoOptions {
                width: w,
                height: h,
                fps,
                ..Default::default()
            };
            assert!(o.validate().is_err(), "{w}x{h} at {fps}");
        }
        assert!(
            VideoOptions {
                msaa: 4,
                ..Default::default()
            }
            .validate()
            .is_ok()
        );
    }
}
