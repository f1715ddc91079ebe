//! Progress of a video being encoded, with an ETA: an indicatif bar when stderr is a
//! terminal, a plain line per 10 % otherwise (logs, CI).

use std::io::IsTerminal;
use std::path::Path;
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

/// Counts encoded frames and reports them.
pub(super) struct FrameProgress {
    /// `None` when quiet.
    display: Option<Display>,
    done: AtomicU64,
    total: Option<u64>,
    start: Instant,
    name: String,
}

enum Display {
    Bar(indicatif::ProgressBar),
    /// The next tenth to print, 1..=10.
    Lines(Mutex<u64>),
}

impl FrameProgress {
    pub(super) fn new(show: bool, mp4: &Path, total: Option<u64>) -> Self {
        let name = mp4.display().to_string();
        let display = show.then(|| {
            if std::io::stderr().is_terminal() {
                let bar = match total {
                    Some(n) => indicatif::ProgressBar::new(n),
                    None => indicatif::ProgressBar::new_spinner(),
                };
                let template = if total.is_some() {
                    "{msg} [{bar:30}] {pos}/{len} frames, {per_sec}, ETA {eta}"
                } else {
                    "{msg} {spinner} {pos} frames, {per_sec}"
                };
                if let Ok(style) = indicatif::ProgressStyle::with_template(template) {
                    bar.set_style(style.progress_chars("=> "));
                }
                bar.set_message(format!("rendering {name}"));
                Display::Bar(bar)
            } else {
                Display::Lines(Mutex::new(1))
            }
        });
        Self {
            display,
            done: AtomicU64::new(0),
            total,
            start: Instant::now(),
            name,
        }
    }

    /// One more frame encoded.
    pub(super) fn frame_done(&self) {
        let done = self.done.fetch_add(1, Ordering::Relaxed) + 1;
        match &self.display {
            None => {}
            Some(Display::Bar(bar)) => bar.set_position(done),
            Some(Display::Lines(next)) => {
                let Some(total) = self.total.filter(|t| *t > 0) else {
                    return;
                };
                let mut next = next.lock().unwrap_or_else(|p| p.into_inner());
                if done * 10 >= *next * total && *next <= 10 {
                    let elapsed = self.start.elapsed().as_secs_f64();
                    let rate = done as f64 / elapsed.max(1e-9);
                    let eta = (total - done.min(total)) as f64 / rate.max(1e-9);
                    eprintln!(
                        "rendering {}: {:3}% ({done}/{total} frames, {rate:.1} frames/s, ETA {eta:.0} s)",
                        self.name,
                        done * 100 / total
                    );
                    *next = done * 10 / total + 1;
                }
            }
        }
    }

    /// Ends the display.
    pub(super) fn finish(&self, ok: bool) {
        if let Some(Display::Bar(bar)) = &self.display {
            if ok {
                bar.finish_and_clear();
            } else {
                bar.abandon();
            }
        }
    }
}
