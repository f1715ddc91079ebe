//! Integration tests of quadsim (one test binary; modules by topic).

mod airframes;
mod bad_input;
mod bench;
#[cfg(feature = "render")]
mod cameras;
mod campaign;
mod cli;
mod common;
mod compare;
mod contacts;
mod determinism;
mod environment;
mod failures;
mod faults;
mod fleet;
#[cfg(feature = "render")]
mod fleet_video;
mod ftc_envelope;
mod hardening;
#[cfg(feature = "live")]
mod live;
#[cfg(feature = "mcap")]
mod mcap;
mod metrics;
mod paper;
mod plant_physics;
mod plugins;
mod properties;
mod relaxed_hover;
mod rigid;
mod simulation;
mod trajectories;
#[cfg(feature = "render")]
mod video;
