//! Video files from RGBA frames: H.264 in MP4 ([`VideoWriter`]), looping GIFs ([`GifWriter`]),
//! and a reader of MP4 metadata ([`probe_mp4`]). No system package is needed.
//!
//! The H.264 encoder is Cisco's OpenH264, compiled from its bundled C++ source by the
//! `openh264` crate (its default `source` feature); the MP4 muxer and reader are the pure-Rust
//! `mp4` crate; GIFs use the `gif` crate.
//!
//! # Licensing of the H.264 encoder
//!
//! OpenH264's source code is BSD-2-Clause, but H.264 is covered by patents (MPEG LA / Via LA
//! AVC pool). Cisco's patent licence covers only the **prebuilt binaries that Cisco
//! distributes**; this module compiles OpenH264 from source, so that licence does **not**
//! apply, and whoever builds or distributes a binary with the `render` feature is responsible
//! for any H.264 patent licensing that their use requires. The GIF output has no such concern.
//!
//! # Example
//!
//! ```no_run
//! use std::path::Path;
//! use quadsim_render::video::{VideoWriter, probe_mp4};
//!
//! # fn main() -> Result<(), quadsim_render::video::VideoError> {
//! let path = Path::new("flight.mp4");
//! let mut video = VideoWriter::create_mp4(path, 1280, 720, 30)?;
//! for _ in 0..60 {
//!     let frame = image::RgbaImage::new(1280, 720); // a rendered frame
//!     video.push(&frame)?;
//! }
//! let frames = video.finish()?;
//! assert_eq!(probe_mp4(path)?.frames, frames);
//! # Ok(()) }
//! ```

mod bench;
mod downscale;
mod error;
mod gif_file;
mod mp4_file;
mod nal;
#[cfg(test)]
mod tests;

pub use bench::{EncodeSpeed, bench_encode};
pub use error::VideoError;
pub use gif_file::GifWriter;
pub use mp4_file::{Mp4Info, Mp4Options, VideoWriter, probe_mp4};
