//! Videos of runs: a run's `scene.json` and `log.csv` become frames (feature `render`), side by
//! side when several runs are shown on one clock, then an MP4 (and optionally PNG frames and a
//! GIF). The renderer only ever sees plain scene snapshots.

mod frame;

use std::path::{Path, PathBuf};

use crate::error::SimError;
use crate::log::Recording;
use crate::render::Renderer;
use crate::scene::SceneDescription;
use crate::video::{GifWriter, VideoWriter};

pub use frame::{CameraMode, FrameBuilder};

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

/// Renders `views` side by side on one clock into `mp4`.
pub fn render_video(views: &[RunView<'_>], opts: &VideoOptions, mp4: &Path) -> Result<VideoReport, SimError> {
    let start = std::time::Instant::now();
    let n = views.len().max(1) as u32;
    // Each panel's width, even; the frame is n panels wide.
    let panel_w = (opts.width / n) & !1;
    let width = panel_w * n;
    let mut renderer = Renderer::new(panel_w, opts.height, opts.allow_gpu).map_err(|e| render_error(mp4, e))?;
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
    if let Some(dir) = mp4.parent() {
        std::fs::create_dir_all(dir).map_err(|source| SimError::Output {
            path: dir.to_path_buf(),
            source,
        })?;
    }
    let mut video = VideoWriter::create_mp4(mp4, width, opts.height, opts.fps).map_err(|e| render_error(mp4, e))?;
    let gif_frames = (20 * opts.fps).min(frames as u32);
    let gif_every = (opts.fps / 10).max(1);
    let gif_w = 480u32.min(width) & !1;
    let gif_h = ((u64::from(opts.height) * u64::from(gif_w) / u64::from(width.max(1))) as u32).max(2) & !1;
    let mut gif = match &opts.gif {
        Some(p) => Some(GifWriter::create(p, gif_w, gif_h, 10).map_err(|e| render_error(p, e))?),
        None => None,
    };
    if let Some(dir) = &opts.png_frames {
        std::fs::create_dir_all(dir).map_err(|source| SimError::Output {
            path: dir.clone(),
            source,
        })?;
    }
    // Rendering (this thread) and encoding (a second thread) overlap, one frame apart.
    let (tx, rx) = std::sync::mpsc::sync_channel::<image::RgbaImage>(4);
    let encoded = std::thread::scope(|scope| -> Result<u64, SimError> {
        let encoder = scope.spawn(move || -> Result<u64, SimError> {
            for (k, frame) in rx.iter().enumerate() {
                video.push(&frame).map_err(|e| render_error(mp4, e))?;
                if let Some(dir) = &opts.png_frames {
                    let p = dir.join(format!("frame_{k:05}.png"));
                    frame.save(&p).map_err(|e| render_error(&p, e))?;
                }
                if let Some(g) = gif
                    .as_mut()
                    .filter(|_| k < gif_frames as usize && k % gif_every as usize == 0)
                {
                    let small = image::imageops::resize(&frame, gif_w, gif_h, image::imageops::FilterType::Triangle);
                    g.push(&small).map_err(|e| render_error(mp4, e))?;
                }
            }
            if let Some(g) = gif {
                g.finish().map_err(|e| render_error(mp4, e))?;
            }
            video.finish().map_err(|e| render_error(mp4, e))
        });
        let mut rendered: Result<(), SimError> = Ok(());
        'frames: for k in 0..frames {
            let t = k as f64 / f64::from(opts.fps);
            let mut frame = image::RgbaImage::new(width, opts.height);
            for (i, b) in builders.iter_mut().enumerate() {
                let scene = b.scene_at(t);
                match renderer.render(&scene) {
                    Ok(panel) => image::imageops::replace(&mut frame, &panel, i64::from(panel_w) * i as i64, 0),
                    Err(e) => {
                        rendered = Err(render_error(mp4, e));
                        break 'frames;
                    }
                }
            }
            if tx.send(frame).is_err() {
                break; // the encoder stopped: its error is reported below
            }
        }
        drop(tx);
        let encoded = encoder
            .join()
            .unwrap_or_else(|_| Err(render_error(mp4, "the encoder thread panicked")));
        rendered?;
        encoded
    })?;
    let frames = encoded;
    Ok(VideoReport {
        frames,
        adapter,
        wall_s: start.elapsed().as_secs_f64(),
    })
}
