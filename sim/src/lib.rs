//! quadsim: a simulator for testing fault-tolerant quadrotor control.
//!
//! | module | what |
//! |---|---|
//! | [`scenario`] | scenario files (TOML), `--set` overrides, validation |
//! | [`check`] | the validation vocabulary: `Invalid { key, reason }` and range checks |
//! | [`limits`] | documented upper bounds on inputs (ticks, rates, magnitudes, file sizes) |
//! | [`files`] | reading input files: regular files only, with a size cap |
//! | [`signal`] | time shapes of faults |
//! | [`faults`] | fault schedules: sensor channels, virtual inputs, rotors |
//! | [`plant`] | the `Plant` trait and the paper's equation (1) plant |
//! | [`runner`] | the steppable `Simulation`, row sinks, and the run loop |
//! | [`execute`] | one run into its output folder (resolved scenario, `running` summary, log, scene) |
//! | [`output`] | safe output folders: plain names, atomic files, no writes through symlinks |
//! | [`compare`] | `quadsim compare`: one scenario flown by several controllers, ranked |
//! | [`cli`] | the command line (`quadsim::cli::main_with(registry)` for downstream binaries) |
//! | [`campaign`] | Monte Carlo campaigns: expansion, sharding, parallel runs, merged tables and reports |
//! | [`log`] | in-memory recording and CSV log |
//! | [`metrics`] | tracking RMSE and fault-estimation errors |
//! | [`flagship`] | the main job: `obstacle_gusts` with both controllers, plots, table, video |
//! | [`repro`] | `quadsim repro`: the paper's simulations, tables and figures |
//! | [`plots`] | PNG figures |
//! | [`summary`] | `summary.json` |
//! | `replay` | (feature `render`) videos of runs from `scene.json` and `log.csv`, side by side |
//! | [`scene`] | `scene.json`: the static scene of a run, for re-rendering |
//! | [`airframe`] | URDF airframes: mass, inertia, rotors, geometry |
//! | [`wind`] | wind layers: constant, "1 - cosine" gusts, Dryden turbulence |
//! | [`world`] | obstacles, crash criteria and bounds of a scenario; OBJ/STL mesh loading |
//! | [`sensors`] | sensor models: noise, biases, bias walk, sample-and-hold |
//! | `render` | offscreen wgpu renderer of scene snapshots to RGBA images (feature `render`) |
//! | `video` | (feature `render`) H.264/MP4 and GIF writers for rendered frames, MP4 probe |
//!
//! The controllers live in the `quadsim-controllers` crate, re-exported as [`controllers`].

pub mod airframe;
pub mod campaign;
pub mod check;
pub mod cli;
pub mod compare;
pub mod error;
pub mod execute;
pub mod fault_scaling;
pub mod faults;
pub mod files;
pub mod flagship;
pub mod gains;
pub mod limits;
pub mod log;
pub mod metrics;
pub mod output;
pub mod plant;
pub mod plots;
#[cfg(feature = "render")]
pub mod render;
pub mod replay;
pub mod repro;
pub mod repro_manifest;
pub mod runner;
pub mod scenario;
pub mod scene;
pub mod sensors;
pub mod signal;
pub mod summary;
pub mod tables;
pub mod trajectory;
#[cfg(feature = "render")]
pub mod video;
pub mod wind;
pub mod world;

pub use error::{ScenarioError, SimError};
pub use quadsim_controllers as controllers;
