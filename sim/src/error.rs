//! Errors of the application: the core's [`SimError`] (scenario, controller, airframe, plant,
//! log I/O, run files), plus what only the application does: rendering, video options and plots.

use std::path::PathBuf;

pub use quadsim_core::error::{ScenarioError, SimError};
use thiserror::Error;

/// Anything that can stop a product of the application (a run folder, compare, repro, a
/// campaign, a video).
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum Error {
    /// An error of the simulation core.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// A frame or video could not be rendered or written.
    #[error("{path}: cannot render: {source}")]
    Render {
        /// The file.
        path: PathBuf,
        /// The cause: the renderer's, the encoder's, a mesh's, or what went wrong around them.
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    /// A command-line option is unusable (`--controllers`).
    #[error("{option}: {reason}")]
    Option {
        /// The option as given (`--controllers pid,pid`).
        option: String,
        /// What is wrong.
        reason: String,
    },
    /// A video option (command line or `[video]`) is out of range; the key is the option name.
    #[error("video option {0}")]
    VideoOption(quadsim_core::check::Invalid),
    /// A plot could not be drawn.
    #[error("{path}: cannot draw plot: {reason}")]
    Plot {
        /// The file.
        path: PathBuf,
        /// The cause, as the plotting library said it.
        reason: String,
    },
}

impl Error {
    /// True when the error is the user's input (exit code 2), not a failure while running.
    pub fn is_input_error(&self) -> bool {
        match self {
            Error::Sim(e) => e.is_input_error(),
            Error::VideoOption(_) | Error::Option { .. } => true,
            Error::Render { .. } | Error::Plot { .. } => false,
        }
    }
}

impl From<ScenarioError> for Error {
    fn from(e: ScenarioError) -> Self {
        Error::Sim(SimError::Scenario(e))
    }
}

impl From<quadsim_core::airframe::AirframeError> for Error {
    fn from(e: quadsim_core::airframe::AirframeError) -> Self {
        Error::Sim(SimError::Airframe(e))
    }
}
