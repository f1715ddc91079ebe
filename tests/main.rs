//! Integration tests of quadsim (one test binary; modules by topic).

mod airframes;
mod bad_input;
mod cli;
mod common;
mod determinism;
mod environment;
mod failures;
mod faults;
mod paper;
mod rigid;
#[cfg(feature = "render")]
mod video;
