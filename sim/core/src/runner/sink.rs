//! Where logged rows go: a CSV file, an in-memory recording, a live renderer, a progress bar.

use crate::error::SimError;
use crate::log::{CsvLog, Recording};

/// Receives the log of a run as it is written.
///
/// Every method but [`RowSink::row`] has a default, so a sink implements only what it needs.
pub trait RowSink {
    /// The column names, once, before the first row.
    fn columns(&mut self, _columns: &[String]) -> Result<(), SimError> {
        Ok(())
    }

    /// One logged row (one value per column).
    fn row(&mut self, row: &[f64]) -> Result<(), SimError>;

    /// Called after each control step with the number of control steps done and in all
    /// (for progress displays; rows may be decimated or absent).
    fn progress(&mut self, _steps_done: u64, _steps_total: u64) {}

    /// The run has ended (flush files).
    fn finish(&mut self) -> Result<(), SimError> {
        Ok(())
    }
}

impl RowSink for Recording {
    fn columns(&mut self, columns: &[String]) -> Result<(), SimError> {
        if Recording::columns(self) != columns {
            *self = Recording::new(columns.to_vec());
        }
        Ok(())
    }

    fn row(&mut self, row: &[f64]) -> Result<(), SimError> {
        self.push(row);
        Ok(())
    }
}

impl RowSink for CsvLog {
    fn row(&mut self, row: &[f64]) -> Result<(), SimError> {
        self.write_row(row)
    }

    fn finish(&mut self) -> Result<(), SimError> {
        self.flush()
    }
}
