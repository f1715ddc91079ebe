//! Rendering runs into video files: offline from finished logs ([`render_video`]) and live
//! from a running simulation ([`render_live`]).

use std::path::Path;

use std::sync::mpsc::{Receiver, SyncSender};

use image::RgbaImage;

use super::frame::FrameBuilder;
use super::layout::{Composer, Grid};
use super::{RunView, VideoOptions, VideoReport, output, progress};
use crate::error::{Error, SimError};
use crate::log::Recording;
use crate::render::{FRAME_RING, Renderer, Scene};
use crate::scene::SceneDescription;
use crate::video::{GifWriter, VideoWriter};

/// Frames the encoder thread hands back for reuse, at most.
const SPARE_FRAMES: usize = 8;

pub(super) fn render_error(path: &Path, e: impl Into<Box<dyn std::error::Error + Send + Sync>>) -> Error {
    Error::Render {
        path: path.to_path_buf(),
        source: e.into(),
    }
}

/// The GIF of a video: 10 frames/s, at most 480 px wide, the first 20 s.
struct GifPlan {
    writer: Option<GifWriter>,
    every: usize,
    frames: usize,
}

impl GifPlan {
    fn new(opts: &VideoOptions, width: u32, height: u32) -> Result<Self, Error> {
        let w = 480u32.min(width) & !1;
        let h = ((u64::from(height) * u64::from(w) / u64::from(width.max(1))) as u32).max(2) & !1;
        let writer = match &opts.gif {
            Some(p) => Some(GifWriter::create(p, w, h, 10).map_err(|e| render_error(p, e))?),
            None => None,
        };
        Ok(Self {
            writer,
            every: (opts.fps / 10).max(1) as usize,
            frames: 20 * opts.fps as usize,
        })
    }
}

/// Encodes the frames that `produce` sends (in a second thread, so that rendering and encoding
/// overlap) into `mp4`, with the PNG frames and GIF `opts` asks for, and hands each frame back
/// through the receiver given to `produce` for reuse. Returns the frame count.
///
/// The MP4 and the GIF are written to temporary files in their folders
/// ([`partial_path`]) and renamed into place only when complete: a failed or interrupted
/// render leaves an earlier video untouched. `total` is the number of frames expected, for
/// the progress display.
fn encode(
    opts: &VideoOptions,
    mp4: &Path,
    (width, height): (u32, u32),
    total: Option<u64>,
    produce: impl FnOnce(&SyncSender<RgbaImage>, Receiver<RgbaImage>) -> Result<(), Error>,
) -> Result<u64, Error> {
    if let Some(dir) = mp4.parent().filter(|d| !d.as_os_str().is_empty()) {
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
    let partial_mp4 = output::Partial::new(mp4);
    let partial_gif = opts.gif.as_deref().map(output::Partial::new);
    let gif_opts = VideoOptions {
        gif: partial_gif.as_ref().map(|p| p.path().to_path_buf()),
        ..opts.clone()
    };
    let mut video =
        VideoWriter::create_mp4(partial_mp4.path(), width, height, opts.fps).map_err(|e| render_error(mp4, e))?;
    let mut gif = GifPlan::new(&gif_opts, width, height)?;
    let progress = progress::FrameProgress::new(opts.progress, mp4, total);
    let (tx, rx) = std::sync::mpsc::sync_channel::<RgbaImage>(4);
    let (give_back, spare) = std::sync::mpsc::sync_channel::<RgbaImage>(SPARE_FRAMES);
    let frames = std::thread::scope(|scope| -> Result<u64, Error> {
        let progress = &progress;
        let encoder = scope.spawn(move || -> Result<u64, Error> {
            for (k, frame) in rx.iter().enumerate() {
                video.push(&frame).map_err(|e| render_error(mp4, e))?;
                if let Some(dir) = &opts.png_frames {
                    let p = dir.join(format!("frame_{k:05}.png"));
                    frame.save(&p).map_err(|e| render_error(&p, e))?;
                }
                if let Some(g) = gif.writer.as_mut().filter(|_| k < gif.frames && k % gif.every == 0) {
                    // The writer shrinks the frame to its size.
                    g.push(&frame).map_err(|e| render_error(mp4, e))?;
                }
                progress.frame_done();
                // A full pool only means the producer has enough frames: drop this one.
                let _ = give_back.try_send(frame);
            }
            if let Some(g) = gif.writer {
                g.finish().map_err(|e| render_error(mp4, e))?;
            }
            video.finish().map_err(|e| render_error(mp4, e))
        });
        let produced = produce(&tx, spare);
        drop(tx);
        let encoded = encoder
            .join()
            .unwrap_or_else(|_| Err(render_error(mp4, "the encoder thread panicked")));
        produced?;
        encoded
    });
    progress.finish(frames.is_ok());
    let frames = frames?;
    partial_mp4.commit()?;
    if let Some(g) = partial_gif {
        g.commit()?;
    }
    Ok(frames)
}

/// Renders `views` on one clock into `mp4`, in the panes of a `Grid`: side by side for two
/// runs, rows of panes for more.
pub fn render_video(views: &[RunView<'_>], opts: &VideoOptions, mp4: &Path) -> Result<VideoReport, Error> {
    let start = std::time::Instant::now();
    let (grid, (panel_w, panel_h)) = layout(views.len(), opts);
    let (width, height) = (panel_w * grid.cols, panel_h * grid.rows);
    let mut renderer = open_renderer((panel_w, panel_h), opts, mp4)?;
    let adapter = renderer.adapter_info();
    let mut builders = builders(&mut renderer, views, opts)?;
    let frames = frame_count(views, opts.fps);
    let frames = encode(opts, mp4, (width, height), Some(frames), |tx, spare| {
        let mut panes = Panes {
            renderer: &mut renderer,
            composer: Composer::new(grid, (panel_w, panel_h), views.len(), spare),
            tx,
            mp4,
        };
        for k in 0..frames {
            let t = k as f64 / f64::from(opts.fps);
            for (b, v) in builders.iter_mut().zip(views) {
                if !panes.push(&b.scene_at(v.log, t))? {
                    return Ok(()); // the encoder stopped: its error is reported
                }
            }
        }
        panes.drain()
    })?;
    Ok(VideoReport {
        frames,
        adapter,
        wall_s: start.elapsed().as_secs_f64(),
    })
}

/// Renders every vehicle of `run` in one view into `mp4` ([`super::FleetBuilder`]), up to the
/// end of the longest log.
pub fn render_fleet(run: &super::FleetRun, opts: &VideoOptions, mp4: &Path) -> Result<VideoReport, Error> {
    let start = std::time::Instant::now();
    let (width, height) = (opts.width & !1, opts.height & !1);
    let mut renderer = open_renderer((width, height), opts, mp4)?;
    let adapter = renderer.adapter_info();
    let mut builder = super::FleetBuilder::new(&mut renderer, run, opts.camera)?;
    let frames = builder.frame_count(opts.fps);
    let frames = encode(opts, mp4, (width, height), Some(frames), |tx, spare| {
        let mut panes = Panes {
            renderer: &mut renderer,
            composer: Composer::new(Grid { cols: 1, rows: 1 }, (width, height), 1, spare),
            tx,
            mp4,
        };
        for k in 0..frames {
            if !panes.push(&builder.scene_at(k as f64 / f64::from(opts.fps)))? {
                return Ok(()); // the encoder stopped: its error is reported
            }
        }
        panes.drain()
    })?;
    Ok(VideoReport {
        frames,
        adapter,
        wall_s: start.elapsed().as_secs_f64(),
    })
}

/// The grid of `panes` runs in a frame of `opts`' size, and the size of each pane.
pub(super) fn layout(panes: usize, opts: &VideoOptions) -> (Grid, (u32, u32)) {
    let grid = Grid::for_panes(panes, opts.width, opts.height);
    (grid, grid.pane_size(opts.width, opts.height))
}

/// A renderer of `pane`-sized images with `opts`' adapter, multisampling and shadows.
pub(super) fn open_renderer(pane: (u32, u32), opts: &VideoOptions, mp4: &Path) -> Result<Renderer, Error> {
    let mut renderer =
        Renderer::with_samples(pane.0, pane.1, opts.allow_gpu, opts.msaa).map_err(|e| render_error(mp4, e))?;
    renderer.set_shadows(opts.shadows);
    Ok(renderer)
}

/// One frame builder per run, their meshes uploaded to `renderer`.
pub(super) fn builders<'v>(
    renderer: &mut Renderer,
    views: &'v [RunView<'_>],
    opts: &VideoOptions,
) -> Result<Vec<FrameBuilder<'v>>, Error> {
    views
        .iter()
        .map(|v| FrameBuilder::new(renderer, v.scene, v.log, &v.status, opts.camera))
        .collect()
}

/// Frames of a video of `views` at `fps`: up to the end of the longest log.
pub(super) fn frame_count(views: &[RunView<'_>], fps: u32) -> u64 {
    let duration = views
        .iter()
        .filter_map(|v| v.log.column("t").and_then(|t| t.last().copied()))
        .fold(0.0, f64::max);
    (duration * f64::from(fps)).floor() as u64 + 1
}

/// The renderer's panes on their way into frames: each is read back straight into its place
/// in the frame being composed, and complete frames go to the encoder.
struct Panes<'r, 't> {
    renderer: &'r mut Renderer,
    composer: Composer,
    tx: &'t SyncSender<RgbaImage>,
    mp4: &'t Path,
}

impl Panes<'_, '_> {
    /// Queues `scene`; once the renderer's ring is full, takes the oldest pane. `false` when
    /// the encoder has stopped.
    fn push(&mut self, scene: &Scene) -> Result<bool, Error> {
        self.renderer.queue(scene).map_err(|e| render_error(self.mp4, e))?;
        if self.renderer.frames_in_flight() >= FRAME_RING {
            self.take()
        } else {
            Ok(true)
        }
    }

    /// Moves the oldest pane in flight into its frame, and sends the frame when complete.
    /// `false` when the encoder has stopped.
    fn take(&mut self) -> Result<bool, Error> {
        let (frame, origin) = self.composer.slot();
        let took = self
            .renderer
            .finish_next_into(frame, origin)
            .map_err(|e| render_error(self.mp4, e))?;
        if !took {
            return Ok(true);
        }
        match self.composer.advance() {
            Some(frame) => Ok(self.tx.send(frame).is_ok()),
            None => Ok(true),
        }
    }

    /// Takes every pane still in flight.
    fn drain(&mut self) -> Result<(), Error> {
        while self.renderer.frames_in_flight() > 0 {
            if !self.take()? {
                break;
            }
        }
        Ok(())
    }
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
) -> Result<VideoReport, Error> {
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
    let frames = encode(opts, mp4, (width, opts.height), None, |tx, spare| {
        let grid = Grid { cols: 1, rows: 1 };
        let mut panes = Panes {
            renderer: &mut renderer,
            composer: Composer::new(grid, (width, opts.height), 1, spare),
            tx,
            mp4,
        };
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
                if !panes.push(&scene)? {
                    return Ok(());
                }
                k += 1;
            }
        }
        panes.drain()
    })?;
    Ok(VideoReport {
        frames,
        adapter,
        wall_s: start.elapsed().as_secs_f64(),
    })
}
