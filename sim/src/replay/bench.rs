//! `quadsim render --bench`: the frame rate of the video pipeline against a bare wgpu loop
//! drawing the same scenes with the same renderer settings on the same adapter.

use std::path::Path;
use std::time::Instant;

use super::video::{builders, frame_count, layout, open_renderer, render_error, render_video};
use super::{RunView, VideoOptions};
use crate::error::Error;
use crate::render::{Scene, bare_loop};

/// Wall and CPU time of one phase of [`bench_video`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Phase {
    /// Wall time, s.
    pub wall_s: f64,
    /// CPU time of the whole process (user + system, every thread), s; `None` where
    /// `/proc/self/stat` is not available.
    pub cpu_s: Option<f64>,
}

impl Phase {
    /// Frames per second of wall time for `frames` frames.
    pub fn fps(&self, frames: u64) -> f64 {
        frames as f64 / self.wall_s.max(1e-9)
    }
}

/// What [`bench_video`] measured.
#[derive(Debug, Clone)]
pub struct VideoBench {
    /// Video frames (each of `panes` panes).
    pub frames: u64,
    /// Panes per frame (runs shown).
    pub panes: usize,
    /// Size of a pane, px.
    pub pane: (u32, u32),
    /// The adapter.
    pub adapter: String,
    /// The bare loop before the video and after it.
    pub bare: [Phase; 2],
    /// The whole video pipeline ([`render_video`]: renderer set-up, scenes, drawing, readback,
    /// overlay, composition, H.264 encoding, GIF and PNG frames when asked for, muxing).
    pub video: Phase,
}

impl VideoBench {
    /// Video frames per second over the mean of the bare loop's two runs.
    pub fn ratio(&self) -> f64 {
        let bare_fps = (self.bare[0].fps(self.frames) + self.bare[1].fps(self.frames)) / 2.0;
        self.video.fps(self.frames) / bare_fps.max(1e-9)
    }
}

/// CPU time of this process so far (user + system, all threads), s, from `/proc/self/stat`.
fn cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // Fields after the command name (which may hold spaces, so split after its ')'): state is
    // field 3, utime and stime fields 14 and 15, in clock ticks (100 per second on Linux).
    let rest = stat.get(stat.rfind(')')? + 1..)?;
    let mut fields = rest.split_whitespace().skip(11);
    let utime: f64 = fields.next()?.parse().ok()?;
    let stime: f64 = fields.next()?.parse().ok()?;
    Some((utime + stime) / 100.0)
}

/// Runs `f` and measures it.
fn timed<T>(f: impl FnOnce() -> Result<T, Error>) -> Result<(T, Phase), Error> {
    let (cpu0, start) = (cpu_seconds(), Instant::now());
    let value = f()?;
    let wall_s = start.elapsed().as_secs_f64();
    let cpu_s = cpu0.zip(cpu_seconds()).map(|(a, b)| b - a);
    Ok((value, Phase { wall_s, cpu_s }))
}

/// Times the video of `views` into `mp4` ([`render_video`] with `opts`) between two runs of a
/// bare wgpu loop ([`bare_loop`]) drawing the same scenes, pane by pane, with a renderer of
/// the same pane size, adapter, multisampling and shadows, and nothing after the draw (no
/// readback, overlay, composition or encoding). The scenes are built before the loop starts.
pub fn bench_video(views: &[RunView<'_>], opts: &VideoOptions, mp4: &Path) -> Result<VideoBench, Error> {
    let (_, pane) = layout(views.len(), opts);
    let mut renderer = open_renderer(pane, opts, mp4)?;
    let mut builders = builders(&mut renderer, views, opts)?;
    let frames = frame_count(views, opts.fps);
    let mut scenes: Vec<Scene> = Vec::with_capacity(frames as usize * views.len());
    for k in 0..frames {
        let t = k as f64 / f64::from(opts.fps);
        for (b, v) in builders.iter_mut().zip(views) {
            scenes.push(b.scene_at(v.log, t));
        }
    }
    let mut bare = || timed(|| bare_loop(&mut renderer, &scenes).map_err(|e| render_error(mp4, e)));
    let (_, before) = bare()?;
    let (report, video) = timed(|| render_video(views, opts, mp4))?;
    let (_, after) = bare()?;
    Ok(VideoBench {
        frames: report.frames,
        panes: views.len(),
        pane,
        adapter: report.adapter,
        bare: [before, after],
        video,
    })
}
