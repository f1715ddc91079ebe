//! Errors of the controllers crate.

use thiserror::Error;

/// A controller could not be built or could not compute a command.
#[derive(Debug, Error)]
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
}
