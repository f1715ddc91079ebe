//! The `Controller` trait: the one seam between the simulator and any control law.

use crate::error::ControllerError;
use crate::types::{Command, ControlInput};

/// A discrete-time flight controller, called once per control step.
///
/// Like bevy's `Plugin`, one method is required ([`Controller::update`]); the others have
/// defaults. Telemetry is a fixed list of named signals (fault estimates, sliding variables, ...)
/// that the simulator logs beside the true state.
pub trait Controller: Send {
    /// Registry name of the controller (`proposed`, `baseline`, ...).
    fn name(&self) -> &str;

    /// Computes the command for this step.
    fn update(&mut self, input: &ControlInput<'_>) -> Result<Command, ControllerError>;

    /// Returns the controller to its initial state.
    fn reset(&mut self) {}

    /// Names of the telemetry signals, with units in brackets (e.g. `f_s_hat_p[rad/s]`).
    /// Called once, before the run.
    fn telemetry_names(&self) -> Vec<String> {
        Vec::new()
    }

    /// Writes the current telemetry values, in the order of [`Controller::telemetry_names`].
    fn write_telemetry(&self, _out: &mut [f64]) {}

    /// The roll, pitch and yaw the inner loop tracked at the last step (rad), if the controller
    /// has a cascade structure. Metrics use it as the attitude reference.
    fn attitude_reference(&self) -> Option<[f64; 3]> {
        None
    }
}
