//! Controllers for quadsim.
//!
//! This crate holds the control side of the simulator and depends on no physics or rendering
//! crate: a [`Controller`] sees a [`ControlInput`] (time, step, measurement, reference and the
//! airframe's constants) and returns a [`Command`] (a body wrench U1..U4 or per-rotor speeds).
//!
//! The fault-tolerant stack of "Integral terminal sliding mode fault tolerant
//! control of quadcopter UAV systems" (the paper), is implemented piece by piece:
//!
//! | module | paper | what |
//! |---|---|---|
//! | [`paper::observer`] | eqs. (6)-(9), (14) | adaptive sliding-mode observer of gyro and actuator faults |
//! | [`paper::surface`] | eq. (27) | integral terminal sliding surface |
//! | [`paper::rbf`] | eqs. (30), (31), (33) | radial-basis-function approximator of the coupling terms |
//! | [`paper::proposed`] | eq. (32) | the proposed ITSMC fault-tolerant controller |
//! | [`paper::baseline`] | ref. 33 | the baseline ITSMC without fault estimation |
//! | [`paper::position`] | eqs. (38), (39) | cascade position loop and attitude reference |
//! | [`paper::model`] | eqs. (2), (3) | the model terms that the observer and the baseline use |
//! | [`paper::design`], [`paper::synthesis`] | eqs. (41), (42) | gains from the airframe and the control step; observer gains and their certificate |
//! | [`pid`] | eqs. (38), (39) | cascade PID (`pid`): position, attitude, body rate, gains scaled by mass and inertia |
//!
//! Beside them: [`geometric`] (SE(3) tracking), [`px4`] (PX4's cascade) and [`relaxed_hover`]
//! (flight after the complete loss of one rotor, Mueller and D'Andrea 2014).
//!
//! Frame conventions (world Z up, body to world, Z-Y-X Euler angles, quaternions (w, x, y, z),
//! body and Euler rates, tilt) and their rotation math are defined once in [`frames`], which
//! the simulator uses too.
//!
//! Controllers are built by name through a [`registry::Registry`]: each entry parses its own
//! parameters and builds for the airframe it flies.

// The paper's stack.
pub mod paper;

// The other controllers.
pub mod geometric;
pub mod pid;
pub mod px4;
pub mod relaxed_hover;

// Controllers that talk to the outside: a command file, another process.
pub mod external;
pub mod open_loop;

// The interface every controller implements, and what the families share.
pub mod allocation;
pub mod camera;
pub mod check;
pub mod config;
pub mod controller;
pub mod error;
pub mod filter;
pub mod frames;
pub mod registry;
#[cfg(feature = "schema")]
pub mod schema;
pub mod types;

mod authority;
mod checks;

// The paper's modules at their former paths (`quadsim_controllers::proposed`, ...).
pub use paper::{
    baseline, design, envelope, model, observer, position, proposed, rbf, rotor_dynamics, surface, synthesis,
};

#[cfg(test)]
mod testing;

#[cfg(test)]
mod readme_examples;

// Lets the README example (compiled into the tests) name this crate as its users do.
#[cfg(test)]
extern crate self as quadsim_controllers;

pub use camera::CameraFrame;
pub use controller::Controller;
pub use error::ControllerError;
pub use paper::ItsmcConfig;
pub use paper::design::DesignParams;
pub use types::{Actuation, AirframeInfo, Command, ControlInput, InputLimits, Measurement, Reference, RotorInfo};
