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
//! | [`observer`] | eqs. (6)-(9), (14) | adaptive sliding-mode observer of gyro and actuator faults |
//! | [`surface`] | eq. (27) | integral terminal sliding surface |
//! | [`rbf`] | eqs. (30), (31), (33) | radial-basis-function approximator of the coupling terms |
//! | [`proposed`] | eq. (32) | the proposed ITSMC fault-tolerant controller |
//! | [`baseline`] | ref. 33 | the baseline ITSMC without fault estimation |
//! | [`position`] | eqs. (38), (39) | cascade position loop and attitude reference |
//! | [`model`] | eqs. (2), (3) | the model terms that the observer and the baseline use |
//! | [`pid`] | eqs. (38), (39) | cascade PID (`pid`): position, attitude, body rate, gains scaled by mass and inertia |
//!
//! Frame conventions (world Z up, body to world, Z-Y-X Euler angles, quaternions (w, x, y, z),
//! body and Euler rates, tilt) and their rotation math are defined once in [`frames`], which
//! the simulator uses too.
//!
//! Controllers are built by name through a [`registry::Registry`]: each entry parses its own
//! parameters and builds for the airframe it flies.

mod authority;
pub mod baseline;
mod checks;
pub mod config;
pub mod controller;
pub mod design;
pub mod error;
pub mod external;
pub mod filter;
pub mod frames;
pub mod geometric;
pub mod model;
pub mod observer;
pub mod open_loop;
pub mod pid;
pub mod position;
pub mod proposed;
pub mod px4;
pub mod rbf;
pub mod registry;
pub mod rotor_dynamics;
#[cfg(feature = "schema")]
pub mod schema;
pub mod surface;
pub mod synthesis;
pub mod types;

#[cfg(test)]
mod testing;

#[cfg(test)]
mod readme_examples;

// Lets the README example (compiled into the tests) name this crate as its users do.
#[cfg(test)]
extern crate self as quadsim_controllers;

pub use config::ControllerConfig;
pub use controller::Controller;
pub use design::DesignParams;
pub use error::ControllerError;
pub use types::{AirframeInfo, Command, ControlInput, InputLimits, Measurement, Reference, RotorInfo};
