//! Errors of the simulation core. Each keeps its cause (`#[source]`) where it has a typed one;
//! the application wraps [`SimError`] in its own error with rendering, plotting and video.

use std::path::PathBuf;

use quadsim_controllers::ControllerError;
use thiserror::Error;

/// A scenario file (or a command-line override of it) is unusable.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("{path}: cannot read: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The file is not valid TOML.
    #[error("{path}: not valid TOML: {message}")]
    Syntax {
        /// The file.
        path: PathBuf,
        /// Parser message, with line and column.
        message: String,
    },
    /// A key has a wrong type, an invalid value, or is unknown.
    #[error("{path}: key `{key}`: {reason}")]
    Key {
        /// The file.
        path: PathBuf,
        /// Dotted key.
        key: String,
        /// Why the value is rejected.
        reason: String,
    },
    /// A `--set key=value` argument is malformed.
    #[error("--set {arg}: {reason}")]
    Override {
        /// The argument as given.
        arg: String,
        /// What is wrong.
        reason: String,
    },
    /// The name is neither a file nor a built-in scenario.
    #[error("{name}: no such scenario file, and not a built-in scenario (built-in: {known})")]
    NotFound {
        /// What was asked for.
        name: String,
        /// Built-in names.
        known: String,
    },
}

/// Anything that can stop the simulation core.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum SimError {
    /// Bad scenario input.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// A controller could not be built.
    #[error("{path}: {source}")]
    Controller {
        /// The scenario file that configured it.
        path: PathBuf,
        /// The cause.
        source: ControllerError,
    },
    /// The airframe file is unusable (the message names the file and element).
    #[error(transparent)]
    Airframe(#[from] crate::airframe::AirframeError),
    /// The plant could not be built from the airframe.
    #[error("{path}: {source}")]
    Plant {
        /// The airframe file.
        path: PathBuf,
        /// Why.
        source: crate::plant::RigidPlantError,
    },
    /// The fast plant could not be built from the airframe.
    #[error("{path}: {source}")]
    FastPlant {
        /// The airframe file.
        path: PathBuf,
        /// Why.
        source: crate::plant::FastPlantError,
    },
    /// Output (a log, its sidecar) could not be written.
    #[error("{path}: cannot write: {source}")]
    Output {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The onboard cameras (`[[sensors.camera]]`) cannot be rendered or recorded.
    #[error("{path}: the onboard cameras (sensors.camera): {message}")]
    Camera {
        /// The scenario (or the run folder) they belong to.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// A file of a run folder (`log.csv`, `scene.json`) is missing, too large, or malformed.
    #[error("{path}: unusable {what}: {message}")]
    RunFile {
        /// The file.
        path: PathBuf,
        /// What the file is (`run log`, `scene description`).
        what: &'static str,
        /// What is wrong, with the line where there is one.
        message: String,
    },
}

impl SimError {
    /// True when the error is the user's input (exit code 2), not a failure while running.
    pub fn is_input_error(&self) -> bool {
        matches!(
            self,
            SimError::Scenario(_)
                | SimError::Controller { .. }
                | SimError::Airframe(_)
                | SimError::Plant { .. }
                | SimError::FastPlant { .. }
                | SimError::RunFile { .. }
        )
    }
}
