//! quadsim-core: the simulation core of quadsim.
//!
//! Everything a program needs to fly a scenario and read what happened, and nothing more: it
//! prints nothing, lays out no output folder and has no command line, plotting or rendering
//! (those are the `quadsim` application and `quadsim-render`). A stepper (a Python binding, a
//! reinforcement-learning environment, a hardware-in-the-loop bridge) depends on this crate only.
//!
//! | module | what |
//! |---|---|
//! | [`scenario`] | scenario files (TOML), `--set` overrides, validation, JSON Schema; built-in names through a [`scenario::Resolver`] the caller passes |
//! | [`check`] | the validation vocabulary: `Invalid { key, reason }` and range checks (shared with the controllers crate) |
//! | [`limits`] | documented upper bounds on inputs (ticks, rates, magnitudes, file sizes) |
//! | [`files`] | reading input files (regular files only, with a size cap) and writing files atomically |
//! | [`signal`] | time shapes of faults |
//! | [`faults`] | fault schedules: sensor channels, virtual inputs, rotors |
//! | [`airframe`] | URDF airframes: mass, inertia, rotors, geometry |
//! | [`plant`] | the `Plant` trait, the paper's equation (1) plant and the rapier rigid-body plant |
//! | [`wind`] | wind layers: constant, "1 - cosine" gusts, Dryden turbulence |
//! | [`world`] | obstacles, crash criteria and bounds of a scenario; OBJ/STL mesh loading |
//! | [`sensors`] | sensor models: noise, biases, bias walk, sample-and-hold |
//! | [`latency`] | control latency: delay lines on the command and the measurement, jitter |
//! | [`payload`] | payloads: point masses carried from an attach time to a release time |
//! | [`push`] | pushes: external forces and torques on the vehicle over a window |
//! | [`mismatch`] | parameter mismatch: the plant flies a scaled airframe, the controller the nominal |
//! | [`trajectory`] | reference trajectories with feed-forward (min-snap waypoints, circle, figure eight) |
//! | [`runner`] | the steppable `Simulation`, row sinks, and the run loop |
//! | [`log`] | the log schema's home: in-memory recording, CSV log and its column sidecar |
//! | [`metrics`] | tracking RMSE and fault-estimation errors |
//! | [`error`] | [`SimError`] and [`ScenarioError`] |
//!
//! ```
//! use quadsim_core::scenario::{self, NoBuiltins};
//! use quadsim_core::runner::{self, RunOptions, Status};
//! use quadsim_controllers::registry::Registry;
//!
//! let text = "duration = 1.0\n[controller]\nkind = \"pid\"\n";
//! let sc = scenario::load_str(text, "hover.toml".as_ref(), &[])?;
//! let built = runner::build_plant(&sc)?;
//! let mut controller = runner::build_controller_for(&sc, &built.info, &Registry::default())?;
//! let report = runner::run_on(&sc, built, controller.as_mut(), RunOptions::default(), &mut [])?;
//! assert_eq!(report.status, Status::Completed);
//! # let _ = NoBuiltins;
//! # Ok::<(), quadsim_core::SimError>(())
//! ```

#![warn(missing_docs, missing_debug_implementations)]

pub mod airframe;
pub mod check;
pub mod error;
pub mod faults;
pub mod files;
pub mod latency;
pub mod limits;
pub mod log;
pub mod metrics;
pub mod mismatch;
pub mod payload;
pub mod plant;
pub mod push;
pub mod runner;
pub mod scenario;
pub mod sensors;
pub mod signal;
pub mod trajectory;
pub mod wind;
pub mod world;

pub use error::{ScenarioError, SimError};
pub use quadsim_controllers as controllers;
