//! Progress of a run on standard error: a bar on a terminal, a plain line every 10 % otherwise
//! (batch logs). Counts control steps, as `summary.json` does.

use std::io::IsTerminal;

use super::sink::RowSink;
use crate::error::SimError;

/// A progress display fed as a [`RowSink`].
pub struct Ticker {
    label: String,
    bar: Option<indicatif::ProgressBar>,
    total: u64,
    next_line: u64,
}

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
            eprintln!("{}: {}%", self.label, 100 * k / self.total);
            self.next_line += self.total / 10;
        }
    }
}
