//! quadsim: a simulator for testing fault-tolerant quadrotor control, the application.
//!
//! Three crates, along the line the code has:
//!
//! - `quadsim-core` (`sim/core/`): scenarios, airframes, plants, world, wind, sensors,
//!   faults, trajectories, the steppable `Simulation`, the run loop, logs and metrics. It prints
//!   nothing and writes no folder; a program that only steps the simulator depends on it alone.
//! - `quadsim-render` (`sim/render/`, feature `render`): offscreen wgpu rendering and the
//!   H.264/MP4 and GIF writers, knowing nothing of the physics.
//! - `quadsim` (this crate): the command line, the [`session::Session`] through which every
//!   product flies its runs, run folders and summaries, compare, campaigns, repro, tables, the
//!   main job, gains, plots and replay.
//!
//! The core's modules are re-exported here under their own names (`quadsim::scenario`,
//! `quadsim::runner`, ...), so a downstream crate needs one dependency. [`scenario`] adds the
//! built-in scenarios to the core's module ([`scenario::load`] resolves their names).
//!
//! | module | what |
//! |---|---|
//! | [`session`] | the [`session::Session`] (registry, cancel flag, progress) and one run into its folder |
//! | [`cli`] | the command line (`quadsim::cli::main_with(registry)` for downstream binaries) |
//! | [`output`] | safe output folders: plain names, atomic files, no writes through symlinks |
//! | [`summary`] | `summary.json`, with provenance |
//! | [`run_log`] | the log files beside the CSV (`log.format`), and reading back whichever a run folder has |
//! | `parquet_log` | `log.parquet`: the log as one columnar table (feature `parquet`) |
//! | `live` | the live view: a run's messages over the Foxglove WebSocket protocol while it flies, or a finished run's (feature `live`) |
//! | `mcap_log` | `log.mcap` for Foxglove and PlotJuggler: typed messages, transforms, the 3D scene (feature `mcap`) |
//! | [`scene`] | `scene.json`: the static scene of a run, for re-rendering |
//! | [`compare`] | `quadsim compare`: one scenario flown by several controllers, ranked |
//! | [`recovery`] | recovery after a fault, one definition for `metrics.md`, `compare` and campaigns |
//! | [`campaign`] | Monte Carlo campaigns: expansion, sharding, parallel runs, merged tables and reports |
//! | [`bench`](mod@bench) | `quadsim bench`: a versioned fault-tolerance suite scored per controller, with a leaderboard |
//! | [`flagship`] | the main job: `obstacle_gusts` with both controllers, plots, table, video |
//! | [`repro`] | `quadsim repro`: the paper's simulations as run folders, tables and figures |
//! | [`tables`] | the repro tables beside the paper's |
//! | [`gains`] | `quadsim gains`: the gains derived from an airframe |
//! | [`plots`] | PNG figures |
//! | [`replay`] | videos of run folders from `scene.json` and `log.csv`, side by side or in a grid |
//! | [`progress`] | progress on standard error, as a row sink |
//! | [`error`] | the application's [`Error`] (wraps the core's [`SimError`]) |
//!
//! The controllers live in the `quadsim-controllers` crate, re-exported as [`controllers`].

/// `print!` to standard output that ends the process quietly (exit 0) when the reader has gone
/// (`quadsim scenarios | head -1`), as Unix tools do, instead of panicking.
macro_rules! out {
    ($($arg:tt)*) => {
        $crate::stdout::write(format_args!($($arg)*))
    };
}

/// `println!` with the closed-pipe behaviour of [`out!`].
macro_rules! outln {
    ($($arg:tt)*) => {
        $crate::stdout::write(format_args!("{}\n", format_args!($($arg)*)))
    };
}

pub mod bench;
pub mod builtin;
#[cfg(feature = "render")]
pub mod cameras;
pub mod campaign;
pub mod cli;
pub mod compare;
pub mod envelope;
pub mod error;
pub mod fault_scaling;
pub mod flagship;
pub mod fleet_run;
pub mod gains;
#[cfg(feature = "live")]
pub mod live;
#[cfg(feature = "mcap")]
pub mod mcap_log;
pub mod output;
#[cfg(feature = "parquet")]
pub mod parquet_log;
pub mod plots;
pub mod progress;
pub mod recovery;
pub mod replay;
pub mod repro;
pub mod repro_manifest;
pub mod run_log;
pub mod scene;
pub mod session;
mod stdout;
pub mod summary;
pub mod tables;

pub use error::{Error, ScenarioError, SimError};
pub use quadsim_controllers as controllers;
pub use quadsim_core::{
    airframe, check, faults, files, limits, log, metrics, plant, runner, sensors, signal, trajectory, wind, world,
};
#[cfg(feature = "render")]
pub use quadsim_render as render;
#[cfg(feature = "render")]
pub use quadsim_render::video;

/// Scenarios: the core's [`quadsim_core::scenario`] module, with the built-in scenarios of this
/// crate ([`crate::builtin::load`] resolves their names, [`crate::builtin::BUILTIN`] lists them).
pub mod scenario {
    pub use crate::builtin::{BUILTIN, Builtins, builtin, load};
    pub use quadsim_core::scenario::*;
}
