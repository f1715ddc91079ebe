//! `summary.json`: how a run ended, what it measured, and what exactly was run.

use std::path::Path;

use serde::Serialize;

use crate::error::{Error, SimError};
use crate::metrics::Metrics;
use crate::runner::{RunReport, Status};

/// A file a run read, by path and content hash.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct FileStamp {
    /// The path as resolved (absolute when it could be made so).
    pub path: String,
    /// SHA-256 of the content, hex.
    pub sha256: String,
}

impl FileStamp {
    /// The stamp of `path` (the hash is `unreadable` if the file cannot be read).
    pub fn of(path: &Path) -> Self {
        use sha2::Digest;
        let abs = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
        let sha256 = std::fs::read(path).map_or_else(
            |_| "unreadable".to_string(),
            |bytes| {
                sha2::Sha256::digest(&bytes)
                    .iter()
                    .map(|b| format!("{b:02x}"))
                    .collect()
            },
        );
        Self {
            path: abs.display().to_string(),
            sha256,
        }
    }
}

/// What was run: enough to run it again bit for bit (with `scenario.toml` beside it).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Provenance {
    /// quadsim's version (the crate version).
    pub quadsim_version: &'static str,
    /// The scenario file or built-in name as given.
    pub scenario_source: String,
    /// The `--set` overrides, in order.
    pub overrides: Vec<String>,
    /// The airframe URDF of the rigid plant.
    pub airframe: Option<FileStamp>,
    /// The resolved scenario written beside the log (every key after defaults and overrides).
    pub resolved_scenario: String,
}

/// The content of `summary.json`.
#[derive(Debug, Clone, Serialize)]
pub struct Summary<'a> {
    /// `running` (until the run ends; a killed run keeps it), `completed`, `crashed`,
    /// `diverged`, `interrupted` or `error`.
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
    /// Tracking and estimation metrics (null while running).
    pub metrics: Option<&'a Metrics>,
    /// Contacts of the vehicle with other bodies (time, other body, impact speed).
    pub collisions: &'a [crate::plant::Contact],
    /// What was run (null for summaries written by library callers without it).
    pub provenance: Option<&'a Provenance>,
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
            metrics: Some(&report.metrics),
            collisions: &report.contacts,
            provenance: None,
        }
    }

    /// The summary of a run that has started and not ended.
    pub fn running(scenario: &'a str, controller: &'a str, plant: &'a str, seed: u64) -> Self {
        Self {
            status: Status::Running,
            reason: None,
            scenario,
            controller,
            plant,
            seed,
            steps: 0,
            simulated_s: 0.0,
            wall_s: 0.0,
            real_time_factor: 0.0,
            metrics: None,
            collisions: &[],
            provenance: None,
        }
    }

    /// The same summary with its provenance.
    pub fn with_provenance(mut self, p: &'a Provenance) -> Self {
        self.provenance = Some(p);
        self
    }

    /// Writes the summary as pretty JSON (non-finite numbers become null), atomically.
    pub fn write(&self, path: &Path) -> Result<(), Error> {
        write_json(path, self)
    }
}

/// Writes any serialisable value as pretty JSON, atomically (see
/// [`crate::output::write_atomic`]), creating the folder.
pub fn write_json<T: Serialize>(path: &Path, value: &T) -> Result<(), Error> {
    let text = serde_json::to_string_pretty(value).map_err(|e| SimError::Output {
        path: path.to_path_buf(),
        source: std::io::Error::other(e),
    })?;
    crate::output::write_atomic(path, (text + "\n").as_bytes())
}
