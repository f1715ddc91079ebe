//! [`Pace`] and [`Pacer`]: the live view's clock. The pacer is a row sink that sleeps until the
//! wall clock has caught up with the simulation time of each row divided by the factor; the
//! simulation itself never reads a clock, so a paced run's results are those of an unpaced one.

use std::time::{Duration, Instant};

use crate::error::SimError;
use crate::runner::RowSink;

/// The greatest pace factor.
pub const MAX_FACTOR: f64 = 1e6;
/// The pacer sleeps only when it is at least this far ahead of the wall clock.
const SLACK: Duration = Duration::from_millis(1);

/// How fast a live run or a replay goes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Pace {
    /// `factor` simulated seconds per wall second (1: real time).
    Factor(f64),
    /// As fast as it can.
    Max,
}

impl std::str::FromStr for Pace {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        if s.eq_ignore_ascii_case("max") {
            return Ok(Pace::Max);
        }
        match s.parse::<f64>() {
            Ok(f) if f.is_finite() && f > 0.0 && f <= MAX_FACTOR => Ok(Pace::Factor(f)),
            _ => Err(format!(
                "`{s}`: give a factor in (0, {MAX_FACTOR}] (1 = real time, 2 = twice as fast) or `max`"
            )),
        }
    }
}

/// Holds the rows back to the pace; see the module documentation.
#[derive(Debug)]
pub struct Pacer {
    factor: f64,
    t_column: Option<usize>,
    start: Option<(Instant, f64)>,
}

impl Pacer {
    /// A pacer at `factor` simulated seconds per wall second.
    pub fn new(factor: f64) -> Self {
        Self {
            factor,
            t_column: None,
            start: None,
        }
    }

    /// Sleeps until simulation time `t_s` is due.
    pub fn wait_for(&mut self, t_s: f64) {
        if !t_s.is_finite() {
            return;
        }
        let Some((wall0, t0)) = self.start else {
            self.start = Some((Instant::now(), t_s));
            return;
        };
        let ahead_s = (t_s - t0) / self.factor;
        if !(ahead_s.is_finite() && ahead_s > 0.0) {
            return;
        }
        let due = wall0 + Duration::from_secs_f64(ahead_s.min(1e9));
        let now = Instant::now();
        if due > now + SLACK {
            std::thread::sleep(due - now);
        }
    }
}

impl RowSink for Pacer {
    fn columns(&mut self, columns: &[String]) -> Result<(), SimError> {
        self.t_column = columns.iter().position(|c| quadsim_core::log::base_name(c) == "t");
        Ok(())
    }

    fn row(&mut self, row: &[f64]) -> Result<(), SimError> {
        if let Some(t) = self.t_column.and_then(|i| row.get(i)) {
            self.wait_for(*t);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_factors_and_max_and_refuses_the_rest() {
        assert_eq!("max".parse(), Ok(Pace::Max));
        assert_eq!("2.5".parse(), Ok(Pace::Factor(2.5)));
        for bad in ["0", "-1", "nan", "inf", "1e7", "fast", ""] {
            assert!(bad.parse::<Pace>().is_err(), "{bad}");
        }
    }

    #[test]
    fn a_pacer_holds_rows_to_the_wall_clock() {
        let mut p = Pacer::new(10.0);
        let start = Instant::now();
        for k in 0..=20 {
            p.wait_for(f64::from(k) * 0.01);
        }
        // 0.2 s simulated at 10x: at least 20 ms of wall time.
        assert!(start.elapsed() >= Duration::from_millis(20));
    }
}
