//! Rendering runs into video files: offline from finished logs ([`render_video`]) and live
//! from a running simulation ([`render_live`]).

use std::path::Path;

use super::frame::FrameBuilder;
use super::{RunView, VideoOptions, VideoReport, output, progress};
use crate::error::{Error, SimError};
use crate::log::Recording;
use crate::render::Renderer;
use crate::scene::SceneDescription;
use crate::video::{GifWriter, VideoWriter};

fn render_error(path: &Path, e: impl Into<Box<dyn std::error::Error + Send + Sync>>) -> Error {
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
    size: (u32, u32),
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
            size: (w, h),
        })
    }
}

/// Encodes the frames that `produce` sends (in a second thread, so that rendering and encoding
/// overlap) into `mp4`, with the PNG frames and GIF `opts` asks for. Returns the frame count.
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
    produce: impl FnOnce(&std::sync::mpsc::SyncSender<image::RgbaImage>) -> Result<(), Error>,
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
    let (tx, rx) = std::sync::mpsc::sync_channel::<image::RgbaImage>(4);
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
                    let (w, h) = gif.size;
                    let small = image::imageops::resize(&frame, w, h, image::imageops::FilterType::Triangle);
                    g.push(&small).map_err(|e| render_error(mp4, e))?;
                }
                progress.frame_done();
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
    let grid = Grid::for_panes(views.len());
    let (panel_w, panel_h) = grid.pane_size(opts.width, opts.height);
    let (width, height) = (panel_w * grid.cols, panel_h * grid.rows);
    let mut renderer =
        Renderer::with_samples(panel_w, panel_h, opts.allow_gpu, opts.msaa).map_err(|e| render_error(mp4, e))?;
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
    let frames = encode(opts, mp4, (width, height), Some(frames), |tx| {
        let mut composer = Composer::new(width, height, grid, views.len());
        let mut send = |panel: image::RgbaImage| composer.accept(panel).is_none_or(|frame| tx.send(frame).is_ok());
        for k in 0..frames {
            let t = k as f64 / f64::from(opts.fps);
            for (b, v) in builders.iter_mut().zip(views) {
                let done = renderer
                    .submit(&b.scene_at(v.log, t))
                    .map_err(|e| render_error(mp4, e))?;
                if !done.is_none_or(&mut send) {
                    return Ok(()); // the encoder stopped: its error is reported
                }
            }
        }
        while let Some(panel) = renderer.finish_next().map_err(|e| render_error(mp4, e))? {
            if !send(panel) {
                break;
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

/// How the panes of several runs tile one frame: `cols` x `rows`, filled row by row.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Grid {
    /// Panes across.
    pub cols: u32,
    /// Panes down.
    pub rows: u32,
}

impl Grid {
    /// The grid for `n` panes: one row for up to two (a side-by-side pair), otherwise
    /// `ceil(sqrt(n))` columns and as many rows as needed (3 and 4 runs: 2 x 2; 5 and 6: 3 x 2).
    pub fn for_panes(n: usize) -> Self {
        let n = n.max(1) as u32;
        let cols = if n <= 2 {
            n
        } else {
            n.isqrt() + u32::from(n.isqrt().pow(2) < n)
        };
        Self {
            cols,
            rows: n.div_ceil(cols),
        }
    }

    /// Each pane's size in a `width` x `height` frame, px, even (the encoder needs even
    /// sides), at least 2.
    pub fn pane_size(&self, width: u32, height: u32) -> (u32, u32) {
        (((width / self.cols) & !1).max(2), ((height / self.rows) & !1).max(2))
    }

    /// Top-left corner of pane `i`, px.
    pub fn origin(&self, i: usize, pane: (u32, u32)) -> (i64, i64) {
        let i = i as u32;
        (i64::from(pane.0 * (i % self.cols)), i64::from(pane.1 * (i / self.cols)))
    }
}

/// Assembles panels, arriving in order (panel 0 of frame 0, panel 1 of frame 0, ...), into
/// frames laid out on a [`Grid`]; panes of the grid without a run stay black.
struct Composer {
    width: u32,
    height: u32,
    grid: Grid,
    panels: usize,
    received: usize,
    frame: Option<image::RgbaImage>,
}

impl Composer {
    fn new(width: u32, height: u32, grid: Grid, panels: usize) -> Self {
        Self {
            width,
            height,
            grid,
            panels: panels.max(1),
            received: 0,
            frame: None,
        }
    }

    /// Takes the next panel; returns the frame when it is complete.
    fn accept(&mut self, panel: image::RgbaImage) -> Option<image::RgbaImage> {
        let i = self.received % self.panels;
        self.received += 1;
        if self.panels == 1 {
            return Some(panel);
        }
        let (width, height) = (self.width, self.height);
        let frame = self
            .frame
            .get_or_insert_with(|| image::RgbaImage::from_pixel(width, height, image::Rgba([0, 0, 0, 255])));
        let (x, y) = self.grid.origin(i, panel.dimensions());
        image::imageops::replace(frame, &panel, x, y);
        if i + 1 == self.panels { self.frame.take() } else { None }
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
    let frames = encode(opts, mp4, (width, opts.height), None, |tx| {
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
                let done = renderer.submit(&scene).map_err(|e| render_error(mp4, e))?;
                if done.is_some_and(|frame| tx.send(frame).is_err()) {
                    return Ok(());
                }
                k += 1;
            }
        }
        while let Some(frame) = renderer.finish_next().map_err(|e| render_error(mp4, e))? {
            if tx.send(frame).is_err() {
                break;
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn panes_tile_the_frame_without_overlap_and_with_room_for_every_run() {
        let expected = [
            (1, (1, 1)),
            (2, (2, 1)),
            (3, (2, 2)),
            (4, (2, 2)),
            (5, (3, 2)),
            (6, (3, 2)),
            (7, (3, 3)),
            (9, (3, 3)),
            (10, (4, 3)),
        ];
        for (n, (cols, rows)) in expected {
            let g = Grid::for_panes(n);
            assert_eq!((g.cols, g.rows), (cols, rows), "{n} panes");
            let pane = g.pane_size(1280, 720);
            assert!(pane.0.is_multiple_of(2) && pane.1.is_multiple_of(2), "{pane:?}");
            // Every pane inside the frame, none overlapping the next.
            let (w, h) = (pane.0 * g.cols, pane.1 * g.rows);
            assert!(w <= 1280 && h <= 720);
            let mut corners: Vec<(i64, i64)> = (0..n).map(|i| g.origin(i, pane)).collect();
            for &(x, y) in &corners {
                assert!(x + i64::from(pane.0) <= i64::from(w) && y + i64::from(pane.1) <= i64::from(h));
            }
            corners.sort_unstable();
            corners.dedup();
            assert_eq!(corners.len(), n, "{n} panes share a corner");
        }
    }

    #[test]
    fn the_composer_puts_each_run_in_its_pane_and_leaves_empty_panes_black() {
        let grid = Grid::for_panes(3);
        let pane = grid.pane_size(8, 6);
        assert_eq!(pane, (4, 2));
        let mut c = Composer::new(pane.0 * grid.cols, pane.1 * grid.rows, grid, 3);
        let shade = |v: u8| image::RgbaImage::from_pixel(pane.0, pane.1, image::Rgba([v, v, v, 255]));
        assert!(c.accept(shade(10)).is_none());
        assert!(c.accept(shade(20)).is_none());
        let frame = c.accept(shade(30)).expect("the third pane completes the frame");
        assert_eq!(frame.dimensions(), (8, 4));
        let at = |x, y| frame.get_pixel(x, y)[0];
        assert_eq!((at(0, 0), at(4, 0), at(0, 2), at(4, 2)), (10, 20, 30, 0));
    }
}
