//! `repro.json`: what a `quadsim repro` folder holds and whether it is finished. Written with
//! status `running` before the first run and replaced at the end, so a killed or failed
//! reproduction never looks complete; each run's resolved scenario sits beside its CSV and
//! repeats it bit for bit (`quadsim run <key>_<controller>.toml`).

use std::path::Path;

use serde::Serialize;

use crate::error::Error;
use crate::runner::Status;
use crate::summary::{FileStamp, write_json};

/// File name of the manifest in the output folder.
pub const FILE: &str = "repro.json";

/// State of the whole reproduction.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ReproStatus {
    /// Started, not finished (a killed reproduction keeps this).
    Running,
    /// Every run ended and the tables and figures are written.
    Completed,
}

/// One run of the reproduction as the manifest lists it.
#[derive(Debug, Clone, Serialize)]
pub struct ManifestRun {
    /// Scenario key (`sensor_fault`).
    pub scenario: String,
    /// Controller name.
    pub controller: String,
    /// Plant (`paper` or `rigid`).
    pub plant: String,
    /// How the run ended.
    pub status: Status,
    /// The log, relative to the folder.
    pub log: String,
    /// The resolved scenario, relative to the folder.
    pub resolved_scenario: String,
}

/// The content of `repro.json`.
#[derive(Debug, Clone, Serialize)]
pub struct Manifest {
    /// `running` or `completed`.
    pub status: ReproStatus,
    /// quadsim's version.
    pub quadsim_version: &'static str,
    /// The `--set` overrides applied to every scenario, in order.
    pub overrides: Vec<String>,
    /// The airframe of the rigid-body runs (none without them).
    pub airframe: Option<FileStamp>,
    /// Every run (empty while running).
    pub runs: Vec<ManifestRun>,
}

impl Manifest {
    /// Writes the manifest into `dir` (atomically).
    pub fn write(&self, dir: &Path) -> Result<(), Error> {
        write_json(&dir.join(FILE), self)
    }
}
