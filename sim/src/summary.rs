//! `summary.json`: how a run ended and what it measured.

use std::path::Path;

use serde::Serialize;

use crate::error::SimError;
use crate::metrics::Metrics;
use crate::runner::{RunReport, Status};

/// The content of `summary.json`.
#[derive(Debug, Clone, Serialize)]
pub struct Summary<'a> {
    /// `completed`, `crashed` or `error`.
    pub status: Status,
    /// Why the run did not complete (null when it did).
    pub reason: Option<&'a str>,
    /// Scenario name.
    pub scenario: &'a str,
    /// Controller registry name.
    pub controller: &'a str,
    /// Plant name.
    pub plant: &'a str,
    /// Seed of the run.
    pub seed: u64,
    /// Control steps taken.
    pub steps: u64,
    /// Simulated time, s.
    pub simulated_s: f64,
    /// Wall-clock time of the simulation loop (including logging), s.
    pub wall_s: f64,
    /// simulated_s / wall_s.
    pub real_time_factor: f64,
    /// Tracking and estimation metrics.
    pub metrics: &'a Metrics,
    /// Contacts of the vehicle with other bodies (time, other body, impact speed).
    pub collisions: &'a [crate::plant::Contact],
}

impl<'a> Summary<'a> {
    /// The summary of a report.
    pub fn of(report: &'a RunReport, seed: u64) -> Self {
        Self {
            status: report.status,
            reason: report.reason.as_deref(),
            scenario: &report.scenario,
            controller: &report.controller,
            plant: &report.plant,
            seed,
            steps: report.steps,
            simulated_s: report.simulated_s,
            wall_s: report.wall_s,
            real_time_factor: if report.wall_s > 0.0 {
                report.simulated_s / report.wall_s
            } else {
                f64::INFINITY
            },
            metrics: &report.metrics,
            collisions: &report.contacts,
        }
    }

    /// Writes the summary as pretty JSON (non-finite numbers become null).
    pub fn write(&self, path: &Path) -> Result<(), SimError> {
        write_json(path, self)
    }
}

/// Writes any serialisable value as pretty JSON, creating the folder.
pub fn write_json<T: Serialize>(path: &Path, value: &T) -> Result<(), SimError> {
    let err = |source| SimError::Output {
        path: path.to_path_buf(),
        source,
    };
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).map_err(err)?;
    }
    let text = serde_json::to_string_pretty(value).map_err(|e| err(std::io::Error::other(e)))?;
    std::fs::write(path, text + "\n").map_err(err)
}
