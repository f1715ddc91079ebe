//! H.264 in MP4: [`VideoWriter`] encodes RGBA frames with OpenH264 and muxes them with the
//! `mp4` crate; [`probe_mp4`] reads a file's video track back.
//!
//! Layout of the file: `ftyp` (isom, iso2, avc1, mp41), `mdat` with one AVCC sample per frame
//! (4-byte big-endian NAL lengths), `moov` at the end with one `avc1` track whose `avcC` box
//! holds the SPS and PPS of the first encoded frame. Timescale is `fps * 1000`, each sample
//! lasts 1000 ticks, so durations are exact. Baseline profile (OpenH264's default), no
//! B-frames (decode order = presentation order), BT.601 limited-range YUV 4:2:0, flagged in
//! the SPS's VUI.
//!
//! See the [module docs](super) for the H.264 patent-licensing note.

use std::fs::File;
use std::io::{BufReader, BufWriter, Seek, Write};
use std::path::{Path, PathBuf};

use ::mp4::{AvcConfig, FourCC, MediaConfig, Mp4Config, Mp4Reader, Mp4Sample, Mp4Writer, TrackConfig, TrackType};
use openh264::Timestamp;
use openh264::encoder::{
    BitRate, ColorPrimaries, Complexity, Encoder, EncoderConfig, FrameRate, FrameType, IntraFramePeriod,
    RateControlMode, TransferCharacteristics, VuiConfig,
};
use openh264::formats::{RgbaSliceU8, YUVBuffer};

use super::error::VideoError;
use super::nal::{NAL_AUD, NAL_IDR, NAL_PPS, NAL_SPS, nal_type, push_avcc, split_annex_b};

/// Largest frame side OpenH264 encodes (3840x2160 or 2160x3840).
const MAX_LONG_SIDE: u32 = 3840;
/// Largest shorter side OpenH264 encodes.
const MAX_SHORT_SIDE: u32 = 2160;
/// Highest accepted frame rate.
const MAX_FPS: u32 = 1000;
/// Ticks per frame; the timescale is `fps * TICKS_PER_FRAME`.
const TICKS_PER_FRAME: u32 = 1000;
/// Default bits per pixel per frame: 4 Mbit/s at 1280x720, 30 fps.
const DEFAULT_BITS_PER_PIXEL: f64 = 4.0e6 / (1280.0 * 720.0 * 30.0);
/// Floor of the default bitrate, so that tiny videos are not starved.
const MIN_DEFAULT_BITRATE: u32 = 200_000;

/// Encoder settings of [`VideoWriter::create_mp4_with`].
#[derive(Debug, Clone, PartialEq)]
pub struct Mp4Options {
    /// Target bitrate in bit/s; `None` scales 4 Mbit/s at 1280x720, 30 fps by pixels per
    /// second (about 9 Mbit/s at 1920x1080, 30 fps), at least 200 kbit/s.
    pub bitrate_bps: Option<u32>,
    /// Seconds between key frames (IDR), rounded to whole frames, at least one frame.
    pub keyframe_interval_s: f64,
}

impl Default for Mp4Options {
    fn default() -> Self {
        Self {
            bitrate_bps: None,
            keyframe_interval_s: 2.0,
        }
    }
}

/// What [`probe_mp4`] found in an MP4 file's first video track.
#[derive(Debug, Clone, PartialEq)]
pub struct Mp4Info {
    /// Frame width in pixels.
    pub width: u32,
    /// Frame height in pixels.
    pub height: u32,
    /// Number of samples (frames).
    pub frames: u64,
    /// Track duration in seconds (media header duration / timescale).
    pub duration_s: f64,
    /// Sample-entry codec, e.g. `avc1`.
    pub codec: String,
    /// Track timescale (ticks per second).
    pub timescale: u32,
    /// Number of sync samples (key frames); all samples if the file has no sync-sample table.
    pub keyframes: u64,
}

impl Mp4Info {
    /// Mean frame rate: frames / duration (0 for an empty track).
    pub fn fps(&self) -> f64 {
        if self.duration_s > 0.0 {
            self.frames as f64 / self.duration_s
        } else {
            0.0
        }
    }
}

/// Writes RGBA frames as an H.264 video in an MP4 file (plays in browsers, VLC, QuickTime,
/// ffmpeg, ...).
///
/// Frames are converted to YUV 4:2:0 (BT.601, limited range), encoded by OpenH264 at a constant
/// frame rate and written as they come; [`finish`](Self::finish) writes the index (`moov` box).
/// A file that is not finished is not playable. See the [module docs](super) for the H.264
/// patent-licensing note.
pub struct VideoWriter {
    path: PathBuf,
    width: u32,
    height: u32,
    fps: u32,
    encoder: Encoder,
    yuv: YUVBuffer,
    muxer: Mp4Writer<BufWriter<File>>,
    /// SPS and PPS of the first encoded frame, once known (the track is added then).
    params: Option<(Vec<u8>, Vec<u8>)>,
    /// The last encoded frame, held back so that a skipped frame can lengthen it.
    pending: Option<Mp4Sample>,
    /// Frames pushed so far.
    pushed: u64,
    /// Samples written to the muxer so far.
    written: u64,
    /// Presentation time of the next sample, in ticks.
    next_start: u64,
    /// Reusable buffer for one AVCC sample.
    sample_buf: Vec<u8>,
}

impl std::fmt::Debug for VideoWriter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("VideoWriter")
            .field("path", &self.path)
            .field("width", &self.width)
            .field("height", &self.height)
            .field("fps", &self.fps)
            .field("pushed", &self.pushed)
            .finish_non_exhaustive()
    }
}

impl VideoWriter {
    /// Creates `path` for H.264 in MP4 at `fps` frames per second, with the default
    /// [`Mp4Options`] (4 Mbit/s at 1280x720, 30 fps, scaled by pixel rate; a key frame every
    /// 2 s).
    ///
    /// # Errors
    ///
    /// [`VideoError::Invalid`] if `width` or `height` is zero, odd or beyond 3840x2160, or
    /// `fps` is not in 1..=1000; [`VideoError::Io`] if the file cannot be created;
    /// [`VideoError::Encoder`] if OpenH264 cannot be set up.
    pub fn create_mp4(path: &Path, width: u32, height: u32, fps: u32) -> Result<Self, VideoError> {
        Self::create_mp4_with(path, width, height, fps, &Mp4Options::default())
    }

    /// As [`create_mp4`](Self::create_mp4), with explicit encoder settings.
    ///
    /// # Errors
    ///
    /// As [`create_mp4`](Self::create_mp4), and [`VideoError::Invalid`] for a zero bitrate or a
    /// keyframe interval that is not a positive finite number.
    pub fn create_mp4_with(
        path: &Path,
        width: u32,
        height: u32,
        fps: u32,
        options: &Mp4Options,
    ) -> Result<Self, VideoError> {
        if width == 0 || height == 0 {
            return Err(VideoError::invalid(
                path,
                format!("frame size {width}x{height} is empty"),
            ));
        }
        if !width.is_multiple_of(2) || !height.is_multiple_of(2) {
            return Err(VideoError::invalid(
                path,
                format!("frame size {width}x{height}: width and height must be even for YUV 4:2:0"),
            ));
        }
        if width.max(height) > MAX_LONG_SIDE || width.min(height) > MAX_SHORT_SIDE {
            return Err(VideoError::invalid(
                path,
                format!("frame size {width}x{height} exceeds the encoder's limit of 3840x2160 (or 2160x3840)"),
            ));
        }
        if fps == 0 || fps > MAX_FPS {
            return Err(VideoError::invalid(
                path,
                format!("frame rate {fps} fps is not in 1..={MAX_FPS}"),
            ));
        }
        if options.bitrate_bps == Some(0) {
            return Err(VideoError::invalid(path, "bitrate must be positive"));
        }
        if !(options.keyframe_interval_s.is_finite() && options.keyframe_interval_s > 0.0) {
            return Err(VideoError::invalid(
                path,
                format!(
                    "keyframe interval {} s is not a positive number",
                    options.keyframe_interval_s
                ),
            ));
        }

        let bitrate = options
            .bitrate_bps
            .unwrap_or_else(|| default_bitrate(width, height, fps));
        // At most one key frame per ~11 hours at 1000 fps: the cast cannot overflow.
        let keyframe_frames = (options.keyframe_interval_s * f64::from(fps)).round().clamp(1.0, 4.0e7) as u32;
        let config = EncoderConfig::new()
            .bitrate(BitRate::from_bps(bitrate))
            .max_frame_rate(FrameRate::from_hz(fps as f32))
            .rate_control_mode(RateControlMode::Bitrate)
            // Every pushed frame must become a sample, or the frame count and timing break.
            .skip_frames(false)
            .intra_frame_period(IntraFramePeriod::from_num_frames(keyframe_frames))
            // The cheapest mode search and no background detection: rendered frames are clean
            // (no sensor noise to model), and encoding runs beside a software rasteriser on
            // the same cores.
            .complexity(Complexity::Low)
            .background_detection(false)
            // The crate's RGB -> YUV conversion uses the BT.601 matrix, limited range; sRGB
            // content has BT.709 primaries.
            .vui(
                VuiConfig::bt601()
                    .color_primaries(ColorPrimaries::Bt709)
                    .transfer_characteristics(TransferCharacteristics::Bt709),
            );
        let mut encoder = Encoder::with_api_config(openh264::OpenH264API::from_source(), config)
            .map_err(|e| VideoError::encoder(path, e))?;
        quiet_encoder_warnings(&mut encoder);

        let file = File::create(path).map_err(|e| VideoError::io(path, "create", e))?;
        let timescale = fps * TICKS_PER_FRAME;
        let mp4_config = Mp4Config {
            major_brand: FourCC::from(*b"isom"),
            minor_version: 512,
            compatible_brands: [*b"isom", *b"iso2", *b"avc1", *b"mp41"].map(FourCC::from).to_vec(),
            // Movie and track timescales are equal, so the mp4 crate's per-sample conversion
            // of durations between them is exact.
            timescale,
        };
        let muxer =
            Mp4Writer::write_start(BufWriter::new(file), &mp4_config).map_err(|e| VideoError::mp4(path, "write", e))?;

        Ok(Self {
            path: path.to_path_buf(),
            width,
            height,
            fps,
            encoder,
            yuv: YUVBuffer::new(width as usize, height as usize),
            muxer,
            params: None,
            pending: None,
            pushed: 0,
            written: 0,
            next_start: 0,
            sample_buf: Vec::new(),
        })
    }

    /// The file being written.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Frames pushed so far.
    pub fn frames(&self) -> u64 {
        self.pushed
    }

    /// Encodes and appends one frame. Alpha is ignored.
    ///
    /// # Errors
    ///
    /// [`VideoError::Invalid`] if the frame's size differs from the video's (nothing is
    /// written); [`VideoError::Encoder`], [`VideoError::Mp4`] or [`VideoError::Io`] if encoding
    /// or writing fails, after which the file is unusable.
    pub fn push(&mut self, frame: &image::RgbaImage) -> Result<(), VideoError> {
        if frame.dimensions() != (self.width, self.height) {
            return Err(VideoError::invalid(
                &self.path,
                format!(
                    "frame {} is {}x{}, the video is {}x{}",
                    self.pushed,
                    frame.width(),
                    frame.height(),
                    self.width,
                    self.height
                ),
            ));
        }
        let dims = (self.width as usize, self.height as usize);
        self.yuv.read_rgba8(RgbaSliceU8::new(frame.as_raw(), dims));
        let millis = self.pushed * 1000 / u64::from(self.fps);
        let bitstream = self
            .encoder
            .encode_at(&self.yuv, Timestamp::from_millis(millis))
            .map_err(|e| VideoError::encoder(&self.path, e))?;
        let frame_type = bitstream.frame_type();
        let annex_b = bitstream.to_vec();
        self.pushed += 1;

        if matches!(frame_type, FrameType::Skip | FrameType::Invalid) || annex_b.is_empty() {
            // No picture: hold the previous one on screen one frame longer.
            return match self.pending.as_mut() {
                Some(previous) => {
                    previous.duration += TICKS_PER_FRAME;
                    Ok(())
                }
                None => Err(VideoError::encoder(&self.path, "the first frame produced no picture")),
            };
        }

        let mut sps = None;
        let mut pps = None;
        let mut is_sync = false;
        self.sample_buf.clear();
        for nal in split_annex_b(&annex_b) {
            match nal_type(nal) {
                Some(NAL_SPS) => sps = Some(nal),
                Some(NAL_PPS) => pps = Some(nal),
                Some(NAL_AUD) => {}
                Some(t) => {
                    is_sync |= t == NAL_IDR;
                    if !push_avcc(&mut self.sample_buf, nal) {
                        return Err(VideoError::encoder(&self.path, "NAL unit larger than 4 GiB"));
                    }
                }
                None => {}
            }
        }
        if self.sample_buf.is_empty() {
            return Err(VideoError::encoder(
                &self.path,
                format!("frame {} has no slice data", self.pushed - 1),
            ));
        }
        self.check_params(sps, pps)?;

        let sample = Mp4Sample {
            start_time: self.next_start,
            duration: TICKS_PER_FRAME,
            rendering_offset: 0,
            is_sync,
            bytes: ::mp4::Bytes::copy_from_slice(&self.sample_buf),
        };
        if let Some(previous) = self.pending.replace(sample) {
            self.write_sample(&previous)?;
        }
        Ok(())
    }

    /// Finishes the file: writes the last frame and the `moov` box, and flushes. Returns the
    /// number of frames pushed; it equals the file's sample count unless the encoder skipped
    /// frames (then the previous frame is shown longer and the duration stays frames / fps).
    ///
    /// # Errors
    ///
    /// [`VideoError::Invalid`] if no frame was pushed (the file then has no video track);
    /// [`VideoError::Mp4`] or [`VideoError::Io`] if writing fails.
    pub fn finish(mut self) -> Result<u64, VideoError> {
        if let Some(last) = self.pending.take() {
            self.write_sample(&last)?;
        }
        self.muxer
            .write_end()
            .map_err(|e| VideoError::mp4(&self.path, "write", e))?;
        let mut out = self.muxer.into_writer();
        out.flush().map_err(|e| VideoError::io(&self.path, "write", e))?;
        if self.written == 0 {
            return Err(VideoError::invalid(
                &self.path,
                "no frames were pushed; the file has no video track",
            ));
        }
        Ok(self.pushed)
    }

    /// Stores the first frame's SPS and PPS and adds the track; a later frame must repeat the
    /// same ones (an `avc1` track has its parameter sets only in the `avcC` box).
    fn check_params(&mut self, sps: Option<&[u8]>, pps: Option<&[u8]>) -> Result<(), VideoError> {
        match &self.params {
            Some((known_sps, known_pps)) => {
                if sps.is_some_and(|s| s != known_sps.as_slice()) || pps.is_some_and(|p| p != known_pps.as_slice()) {
                    return Err(VideoError::encoder(&self.path, "the SPS/PPS changed within the stream"));
                }
                Ok(())
            }
            None => {
                let (Some(sps), Some(pps)) = (sps, pps) else {
                    return Err(VideoError::encoder(&self.path, "the first frame has no SPS and PPS"));
                };
                // The avcC box copies profile, compatibility and level from SPS bytes 1..=3.
                if sps.len() < 4 || pps.is_empty() {
                    return Err(VideoError::encoder(&self.path, "SPS or PPS is truncated"));
                }
                let track = TrackConfig {
                    track_type: TrackType::Video,
                    timescale: self.fps * TICKS_PER_FRAME,
                    language: "und".to_owned(),
                    media_conf: MediaConfig::AvcConfig(AvcConfig {
                        // Both fit: the size was checked against 3840x2160.
                        width: self.width as u16,
                        height: self.height as u16,
                        seq_param_set: sps.to_vec(),
                        pic_param_set: pps.to_vec(),
                    }),
                };
                self.muxer
                    .add_track(&track)
                    .map_err(|e| VideoError::mp4(&self.path, "write", e))?;
                self.params = Some((sps.to_vec(), pps.to_vec()));
                Ok(())
            }
        }
    }

    fn write_sample(&mut self, sample: &Mp4Sample) -> Result<(), VideoError> {
        self.muxer
            .write_sample(1, sample)
            .map_err(|e| VideoError::mp4(&self.path, "write", e))?;
        self.next_start += u64::from(sample.duration);
        self.written += 1;
        Ok(())
    }
}

/// The default bitrate: [`DEFAULT_BITS_PER_PIXEL`] times the pixel rate, at least
/// [`MIN_DEFAULT_BITRATE`].
fn default_bitrate(width: u32, height: u32, fps: u32) -> u32 {
    let bps = DEFAULT_BITS_PER_PIXEL * f64::from(width) * f64::from(height) * f64::from(fps);
    // At most 3840 * 2160 * 1000 * 0.145 = 1.2e9 < u32::MAX.
    (bps.round() as u32).max(MIN_DEFAULT_BITRATE)
}

/// Reads an MP4 file's index with the `mp4` crate and describes its first video track.
///
/// # Errors
///
/// [`VideoError::Io`] if the file cannot be opened or read; [`VideoError::Mp4`] if it is not a
/// parsable MP4 file or has no video track.
pub fn probe_mp4(path: &Path) -> Result<Mp4Info, VideoError> {
    let reader = open_mp4(path)?;
    let mut tracks: Vec<_> = reader
        .tracks()
        .values()
        .filter(|t| matches!(t.track_type(), Ok(TrackType::Video)))
        .collect();
    tracks.sort_by_key(|t| t.track_id());
    let Some(track) = tracks.first() else {
        return Err(VideoError::Mp4 {
            path: path.to_path_buf(),
            reason: "no video track".to_owned(),
        });
    };
    let mdhd = &track.trak.mdia.mdhd;
    let timescale = mdhd.timescale;
    let duration_s = if timescale > 0 {
        mdhd.duration as f64 / f64::from(timescale)
    } else {
        0.0
    };
    let frames = u64::from(track.sample_count());
    let keyframes = match &track.trak.mdia.minf.stbl.stss {
        Some(stss) => stss.entries.len() as u64,
        None => frames,
    };
    let codec = track
        .box_type()
        .map(|b| b.to_string())
        .unwrap_or_else(|_| "unknown".to_owned());
    Ok(Mp4Info {
        width: u32::from(track.width()),
        height: u32::from(track.height()),
        frames,
        duration_s,
        codec,
        timescale,
        keyframes,
    })
}

/// Opens `path` and parses its boxes (not the sample data).
pub(crate) fn open_mp4(path: &Path) -> Result<Mp4Reader<BufReader<File>>, VideoError> {
    let file = File::open(path).map_err(|e| VideoError::io(path, "open", e))?;
    let size = file.metadata().map_err(|e| VideoError::io(path, "read", e))?.len();
    let mut reader = BufReader::new(file);
    reader.rewind().map_err(|e| VideoError::io(path, "read", e))?;
    // The parser indexes and allocates from untrusted sizes; a panic on a malformed file is
    // turned into an error.
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| Mp4Reader::read_header(reader, size)))
        .map_err(|_| VideoError::Mp4 {
            path: path.to_path_buf(),
            reason: "malformed file (the parser gave up)".to_owned(),
        })?
        .map_err(|e| VideoError::mp4(path, "read", e))
}

/// Lowers OpenH264's log to errors before the encoder initialises on the first frame.
///
/// With frame skipping off (every frame must become a sample), OpenH264 warns at
/// initialisation that a bitrate "can't be controlled ... without enabling skip frame" on every
/// render. That is expected here: the bitrate is a target, met on average. The `openh264` crate
/// sets its own (quiet) trace level only after initialisation, so the warning escapes; OpenH264
/// accepts this option before initialisation (`CWelsH264SVCEncoder::SetOption` exempts the
/// trace options from its initialisation check). Errors are still printed.
fn quiet_encoder_warnings(encoder: &mut Encoder) {
    let mut level: std::ffi::c_int = openh264_sys2::WELS_LOG_ERROR as std::ffi::c_int;
    // SAFETY: the encoder pointer is valid for the encoder's lifetime; OpenH264 reads one int
    // through the option pointer during the call and keeps no reference to it.
    let _status = unsafe {
        encoder
            .raw_api()
            .set_option(openh264_sys2::ENCODER_OPTION_TRACE_LEVEL, (&raw mut level).cast())
    };
}
