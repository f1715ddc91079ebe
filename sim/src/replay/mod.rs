//! Videos of runs: a run's `scene.json` and `log.csv` become frames (feature `render`), side by
//! side when several runs are shown on one clock, then an MP4 (and optionally PNG frames and a
//! GIF). The renderer only ever sees plain scene snapshots.

mod frame;
mod options;

use std::path::{Path, PathBuf};

use crate::error::SimError;
use crate::log::Recording;
use crate::render::Renderer;
use crate::scene::SceneDescription;
use crate::video::{GifWriter, VideoWriter};

pub use frame::{CameraMode, FrameBuilder};
pub use options::MSAA_SAMPLES;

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
    /// Camera.
    pub camera: CameraMode,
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
}

impl Default for VideoOptions {
    fn default() -> Self {
        Self {
            width: 1280,
            height: 720,
            fps: 30,
            camera: CameraMode::Chase,
            allow_gpu: false,
            shadows: true,
            msaa: 1,
            png_frames: None,
            gif: None,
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

fn render_error(path: &Path, e: impl std::fmt::Display) -> SimError {
    SimError::Render {
        path: path.to_path_buf(),
        reason: e.to_string(),
    }
}

/// The GIF of a video: 10 frames/s, at most 480 px wide, the first 20 s.
struct GifPlan {
    writer: Option<GifWriter>,
    every: usize,
    frames: usize,
    size: (u32, u32),
}

impl GifPlan {
    fn new(opts: &VideoOptions, width: u32) -> Result<Self, SimError> {
        let w = 480u32.min(width) & !1;
        let h = ((u64::from(opts.height) * u64::from(w) / u64::from(width.max(1))) as u32).max(2) & !1;
        let writer = match &opts.gif {
            Some(p) => Some(GifWriter::create(p, w, h, 10).map_err(|e| render_error(p, e))?),
            None => None,
        };
        Ok(Self {
            writer,
            every: (opts.fps / 10).max(1) as usize,
            frames: 20 * opts.fps as usize,
            size: (w, h),
        })
    }
}

/// Encodes the frames that `produce` sends (in a second thread, so that rendering and encoding
/// overlap) into `mp4`, with the PNG frames and GIF `opts` asks for. Returns the frame count.
fn encode(
    opts: &VideoOptions,
    mp4: &Path,
    width: u32,
    produce: impl FnOnce(&std::sync::mpsc::SyncSender<image::RgbaImage>) -> Result<(), SimError>,
) -> Result<u64, SimError> {
    if let Some(dir) = mp4.parent() {
        std::fs::create_dir_all(dir).map_err(|source| SimError::Output {
            path: dir.to_path_buf(),
            source,
        })?;
    }
    if let Some(dir) = &opts.png_frames {
        std::fs::create_dir_all(dir).map_err(|source| SimError::Output {
            path: dir.clone(),
            source,
        })?;
    }
    let mut video = VideoWriter::create_mp4(mp4, width, opts.height, opts.fps).map_err(|e| render_error(mp4, e))?;
    let mut gif = GifPlan::new(opts, width)?;
    let (tx, rx) = std::sync::mpsc::sync_channel::<image::RgbaImage>(4);
    std::thread::scope(|scope| -> Result<u64, SimError> {
        let encoder = scope.spawn(move || -> Result<u64, SimError> {
            for (k, frame) in rx.iter().enumerate() {
                video.push(&frame).map_err(|e| render_error(mp4, e))?;
                if let Some(dir) = &opts.png_frames {
                    let p = dir.join(format!("frame_{k:05}.png"));
                    frame.save(&p).map_err(|e| render_error(&p, e))?;
                }
                if let Some(g) = gif.writer.as_mut().filter(|_| k < gif.frames && k % gif.every == 0) {
                    let (w, h) = gif.size;
                    let small = image::imageops::resize(&frame, w, h, image::imageops::FilterType::Triangle);
                    g.push(&small).map_err(|e| render_error(mp4, e))?;
                }
            }
            if let Some(g) = gif.writer {
                g.finish().map_err(|e| render_error(mp4, e))?;
            }
            video.finish().map_err(|e| render_error(mp4, e))
        });
        let produced = produce(&tx);
        drop(tx);
        let encoded = encoder
            .join()
            .unwrap_or_else(|_| Err(render_error(mp4, "the encoder thread panicked")));
        produced?;
        encoded
    })
}

/// Renders `views` side by side on one clock into `mp4`.
pub fn render_video(views: &[RunView<'_>], opts: &VideoOptions, mp4: &Path) -> Result<VideoReport, SimError> {
    opts.validate().map_err(SimError::VideoOption)?;
    let start = std::time::Instant::now();
    let n = views.len().max(1) as u32;
    // Each panel's width, even; the frame is n panels wide.
    let panel_w = (opts.width / n) & !1;
    let width = panel_w * n;
    let mut renderer =
        Renderer::with_samples(panel_w, opts.height, opts.allow_gpu, opts.msaa).map_err(|e| render_error(mp4, e))?;
    renderer.set_shadows(opts.shadows);
    let adapter = renderer.adapter_info();
    let mut builders: Vec<FrameBuilder<'_>> = views
        .iter()
        .map(|v| FrameBuilder::new(&mut renderer, v.scene, v.log, &v.status, opts.camera))
        .collect::<Result<_, _>>()?;
    let duration = views
        .iter()
        .filter_map(|v| v.log.column("t").and_then(|t| t.last().copied()))
        .fold(0.0, f64::max);
    let frames = (duration * f64::from(opts.fps)).floor() as u64 + 1;
    let frames = encode(opts, mp4, width, |tx| {
        for k in 0..frames {
            let t = k as f64 / f64::from(opts.fps);
            let mut frame = image::RgbaImage::new(width, opts.height);
            for (i, (b, v)) in builders.iter_mut().zip(views).enumerate() {
                let panel = renderer
                    .render(&b.scene_at(v.log, t))
                    .map_err(|e| render_error(mp4, e))?;
                image::imageops::replace(&mut frame, &panel, i64::from(panel_w) * i as i64, 0);
            }
            if tx.send(frame).is_err() {
                break; // the encoder stopped: its error is reported
            }
        }
        Ok(())
    })?;
    Ok(VideoReport {
        frames,
        adapter,
        wall_s: start.elapsed().as_secs_f64(),
    })
}

/// A message of a run being rendered live.
pub enum LiveMessage {
    /// The log's column names (first).
    Columns(Vec<String>),
    /// One logged row.
    Row(Vec<f64>),
}

/// A [`crate::runner::RowSink`] that forwards the log to a live renderer (never blocks the
/// simulation: the channel is unbounded).
pub struct LiveSink(pub std::sync::mpsc::Sender<LiveMessage>);

impl crate::runner::RowSink for LiveSink {
    fn columns(&mut self, columns: &[String]) -> Result<(), SimError> {
        let _ = self.0.send(LiveMessage::Columns(columns.to_vec()));
        Ok(())
    }

    fn row(&mut self, row: &[f64]) -> Result<(), SimError> {
        let _ = self.0.send(LiveMessage::Row(row.to_vec()));
        Ok(())
    }
}

/// Renders a run while it is being simulated: rows arrive from the simulation thread through
/// `rx` ([`LiveSink`]); each frame is rendered once the log has reached its time. Ends when
/// the sender is dropped.
pub fn render_live(
    scene: &SceneDescription,
    rx: std::sync::mpsc::Receiver<LiveMessage>,
    opts: &VideoOptions,
    mp4: &Path,
) -> Result<VideoReport, SimError> {
    opts.validate().map_err(SimError::VideoOption)?;
    let start = std::time::Instant::now();
    let Ok(LiveMessage::Columns(columns)) = rx.recv() else {
        return Err(render_error(mp4, "the run sent no log"));
    };
    let mut log = Recording::new(columns);
    let width = opts.width & !1;
    let mut renderer =
        Renderer::with_samples(width, opts.height, opts.allow_gpu, opts.msaa).map_err(|e| render_error(mp4, e))?;
    renderer.set_shadows(opts.shadows);
    let adapter = renderer.adapter_info();
    let mut builder = FrameBuilder::new(&mut renderer, scene, &log, "", opts.camera)?;
    let t_col = log.index("t").unwrap_or(0);
    let frames = encode(opts, mp4, width, |tx| {
        let mut k = 0u64;
        let mut open = true;
        while open {
            // Block for the next row, then take whatever else has arrived.
            match rx.recv() {
                Ok(LiveMessage::Row(r)) => log.push(&r),
                Ok(LiveMessage::Columns(_)) => {}
                Err(_) => open = false,
            }
            while let Ok(m) = rx.try_recv() {
                if let LiveMessage::Row(r) = m {
                    log.push(&r);
                }
            }
            let Some(last_t) = log.len().checked_sub(1).map(|i| log.row(i)[t_col]) else {
                continue;
            };
            while k as f64 / f64::from(opts.fps) <= last_t {
                let scene = builder.scene_at(&log, k as f64 / f64::from(opts.fps));
                let frame = renderer.render(&scene).map_err(|e| render_error(mp4, e))?;
                if tx.send(frame).is_err() {
                    return Ok(());
                }
                k += 1;
            }
        }
        Ok(())
    })?;
    Ok(VideoReport {
        frames,
        adapter,
        wall_s: start.elapsed().as_secs_f64(),
    })
}
