//! Integration tests of quadsim (one test binary; modules by topic).

mod bad_input;
mod cli;
mod common;
mod compare;
mod contacts;
mod determinism;
mod environment;
mod failures;
mod faults;
mod metrics;
mod paper;
mod plant_physics;
mod rigid;
mod simulation;
mod trajectories;
#[cfg(feature = "render")]
mod video;
