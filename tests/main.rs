//! Integration tests of quadsim (one test binary; modules by topic).

mod bad_input;
mod campaign;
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
