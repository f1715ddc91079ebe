//! Errors of the controllers crate.

use thiserror::Error;

use crate::check::Invalid;

/// A controller could not be built or could not compute a command.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum ControllerError {
    /// No controller is registered under that name.
    #[error("unknown controller `{name}` (known: {known})")]
    Unknown {
        /// The requested name.
        name: String,
        /// Comma-separated registered names.
        known: String,
    },
    /// A configuration value is out of its valid range.
    #[error("invalid controller setting `{key}`: {reason}")]
    InvalidConfig {
        /// Dotted key below `controller.`, e.g. `surface.q`.
        key: String,
        /// Why the value is rejected.
        reason: String,
    },
    /// The controller failed while running.
    #[error("controller `{name}` failed: {reason}")]
    Failed {
        /// Controller name.
        name: String,
        /// What went wrong.
        reason: String,
    },
    /// The airframe lacks what the controller needs (positive mass, thrust margin, ...).
    #[error("controller `{name}` cannot fly this airframe: `{quantity}` {reason}")]
    Airframe {
        /// Controller name.
        name: String,
        /// The `AirframeInfo` quantity at fault, e.g. `limits.u1_max_n`.
        quantity: String,
        /// Why it is rejected, with the value.
        reason: String,
    },
    /// A data file the controller reads is missing or malformed.
    #[error("{path}{}: {reason}", line.map(|l| format!(":{l}")).unwrap_or_default())]
    File {
        /// The file, as configured.
        path: String,
        /// 1-based line number, when the fault is on one line.
        line: Option<usize>,
        /// What is wrong.
        reason: String,
        /// The I/O error behind `reason`, when reading the file failed.
        #[source]
        source: Option<std::io::Error>,
    },
}

/// A setting out of its range is an [`ControllerError::InvalidConfig`] with the same key and
/// reason ("invalid controller setting `key`: reason").
impl From<Invalid> for ControllerError {
    fn from(e: Invalid) -> Self {
        Self::InvalidConfig {
            key: e.key,
            reason: e.reason,
        }
    }
}
