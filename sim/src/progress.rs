//! Progress of a run on standard error: a bar on a terminal; otherwise (batch logs) a plain
//! line at a 10 % mark when at least [`LINE_INTERVAL_S`] of wall time passed since the last
//! line, with the ETA, so a short run prints only its start. Counts control steps, as
//! `summary.json` does.

use std::io::IsTerminal;
use std::time::Instant;

use crate::error::SimError;
use crate::runner::RowSink;

/// How progress is shown.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Progress {
    /// Nothing.
    Quiet,
    /// A bar on a terminal, plain lines every 10 % otherwise.
    Auto,
}

/// A progress display fed as a [`RowSink`].
pub struct Ticker {
    label: String,
    bar: Option<indicatif::ProgressBar>,
    total: u64,
    next_line: u64,
    started: Instant,
    last_line: Instant,
}

/// Shortest wall time between two plain progress lines, s.
pub const LINE_INTERVAL_S: f64 = 2.0;

impl Ticker {
    /// A display for `total` control steps.
    pub fn new(label: &str, total: u64) -> Self {
        let bar = std::io::stderr().is_terminal().then(|| {
            let b = indicatif::ProgressBar::new(total);
            b.set_style(
                indicatif::ProgressStyle::with_template("{msg} [{bar:40}] {percent:>3}% {elapsed_precise} (eta {eta})")
                    .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
            );
            b.set_message(label.to_string());
            b
        });
        if bar.is_none() {
            eprintln!("{label}: started ({total} control steps)");
        }
        Self {
            label: label.to_string(),
            bar,
            total,
            next_line: total / 10,
            started: Instant::now(),
            last_line: Instant::now(),
        }
    }

    /// Clears the bar.
    pub fn done(self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}

impl RowSink for Ticker {
    fn row(&mut self, _: &[f64]) -> Result<(), SimError> {
        Ok(())
    }

    fn progress(&mut self, k: u64, _total: u64) {
        if let Some(b) = &self.bar {
            if k.is_multiple_of(256) {
                b.set_position(k);
            }
        } else if self.total >= 10 && k >= self.next_line.max(1) {
            self.next_line += self.total / 10;
            if self.last_line.elapsed().as_secs_f64() >= LINE_INTERVAL_S {
                self.last_line = Instant::now();
                let elapsed_s = self.started.elapsed().as_secs_f64();
                let eta_s = elapsed_s * (self.total - k.min(self.total)) as f64 / k as f64;
                eprintln!("{}: {}% (ETA {eta_s:.0} s)", self.label, 100 * k / self.total);
            }
        }
    }
}
