//! Monte Carlo campaigns: many runs of one base scenario with swept and randomly drawn keys,
//! several controllers compared on the same draws, run on worker threads or sharded across
//! processes (Slurm job arrays, Kubernetes Indexed Jobs), then merged into one results table
//! (CSV and Parquet) and a `report.md` with figures.
//!
//! | file | job |
//! |---|---|
//! | [`spec`] | the campaign file format (TOML) and its checks |
//! | [`expand`] | expansion into runs and their seeds (SplitMix64, documented there) |
//! | [`shard`] | `--shard I/N` and the Slurm / Kubernetes environment |
//! | [`execute`](mod@execute) | worker threads, progress, atomic per-run result files, `--resume` |
//! | [`flight`] | the one call into the simulator per run |
//! | [`results`] | the per-run result record and the metric catalog |
//! | [`merge`](mod@merge) | result folders into one table; CSV writer |
//! | `parquet_table` | (feature `parquet`) the Parquet writer |
//! | [`report`] | `report.md`: summary, worst runs with their reproducing commands |
//! | [`figures`] | success rate against each swept axis; RMSE box plots |
//! | [`cli`] | `quadsim campaign` and `quadsim campaign merge` (clap arguments and entry points) |
//!
//! Output folder layout: `campaign.json` (what was expanded, its fingerprint), `runs/r<id>.json`
//! (one result per run, written to a temp file and renamed), and after a merge `results.csv`,
//! `results.parquet`, `report.md` and `figures/*.png`.

pub mod cli;
pub mod execute;
pub mod expand;
pub mod figures;
pub mod flight;
pub mod merge;
#[cfg(feature = "parquet")]
mod parquet_table;
pub mod report;
pub mod results;
pub mod shard;
pub mod spec;

use std::path::PathBuf;

use thiserror::Error;

pub use execute::{ExecOptions, ExecSummary, execute};
pub use expand::{Plan, RunSpec};
pub use merge::{MergeOutput, Table, merge};
pub use results::RunResult;
pub use shard::Shard;
pub use spec::CampaignSpec;

/// Anything that can stop a campaign (a run's own failure is not one: it is recorded).
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum CampaignError {
    /// A file could not be read.
    #[error("{path}: cannot read: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The campaign file is not valid TOML.
    #[error("{path}: not valid TOML: {message}")]
    Syntax {
        /// The file.
        path: PathBuf,
        /// Parser message, with line and column.
        message: String,
    },
    /// A key of the campaign file is missing, of the wrong type or out of range.
    #[error("{path}: key `{key}`: {reason}")]
    Key {
        /// The campaign file.
        path: PathBuf,
        /// Dotted key.
        key: String,
        /// Why.
        reason: String,
    },
    /// The base scenario (with the campaign's fixed overrides) is unusable.
    #[error("{campaign}: base scenario: {source}")]
    Scenario {
        /// The campaign file.
        campaign: PathBuf,
        /// The cause.
        source: crate::ScenarioError,
    },
    /// A bad `--shard`, `--jobs` or shard environment variable.
    #[error("{0}")]
    Usage(String),
    /// The output folder holds something that stops the campaign (another campaign's results,
    /// or results of this one without `--resume`).
    #[error("{path}: {reason}")]
    Folder {
        /// The folder.
        path: PathBuf,
        /// Why.
        reason: String,
    },
    /// Output could not be written.
    #[error("{path}: cannot write: {source}")]
    Output {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// A result file or table could not be read or written (Parquet, JSON, plots).
    #[error("{path}: {reason}")]
    Data {
        /// The file.
        path: PathBuf,
        /// Why.
        reason: String,
    },
    /// The campaign was stopped (a signal) before every run of its shard was flown; the
    /// message says how to resume it.
    #[error("{0}")]
    Interrupted(String),
}

impl CampaignError {
    /// True when the error is the user's input (exit code 2).
    pub fn is_input_error(&self) -> bool {
        matches!(
            self,
            CampaignError::Io { .. }
                | CampaignError::Syntax { .. }
                | CampaignError::Key { .. }
                | CampaignError::Scenario { .. }
                | CampaignError::Usage(_)
                | CampaignError::Folder { .. }
        )
    }
}

/// `f(path)` as the error of writing `path`.
pub(crate) fn write_error(path: &std::path::Path) -> impl Fn(std::io::Error) -> CampaignError + '_ {
    move |source| CampaignError::Output {
        path: path.to_path_buf(),
        source,
    }
}

/// Writes `bytes` to `path` atomically: a temp file beside it, then a rename (a reader, or a
/// killed writer, never leaves a half-written `path`).
pub(crate) fn write_atomic(path: &std::path::Path, bytes: &[u8]) -> Result<(), CampaignError> {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = path.with_file_name(format!(".{name}.{}.tmp", std::process::id()));
    std::fs::write(&tmp, bytes).map_err(write_error(&tmp))?;
    std::fs::rename(&tmp, path).map_err(write_error(path))
}
