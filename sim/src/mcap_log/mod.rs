//! `log.mcap`: a run's log as typed messages for Foxglove and PlotJuggler (`log.format =
//! "mcap"`, beside or instead of the CSV).
//!
//! Per vehicle (prefix `vehicle`, or the vehicle's name in a fleet, where one file holds every
//! vehicle): `/<v>/state`, `/<v>/sensors`, `/<v>/control`, `/<v>/faults` and, with dynamic
//! obstacles, `/<v>/obstacles` at the log's rate, protobuf messages `quadsim.State`, ... whose
//! fields are the CSV's columns ([`Plan`]); `/<v>/tf` with the vehicle's (and the dynamic
//! obstacles') pose as `foxglove.FrameTransforms` at `log.mcap.transform_hz`; `/scene` with the
//! world, the vehicles and their reference paths as `foxglove.SceneUpdate`; the onboard cameras'
//! frames as `foxglove.RawImage`s with their calibration (`camera`). Units
//! and meanings are in each channel's metadata.
//!
//! Schemas: the scalar messages' `FileDescriptorSet`s are built here from the column list
//! (their fields depend on the controller's telemetry, the faults and the obstacles of a run, so
//! they cannot be compiled in); the transforms and the scene use the well-known schemas of the
//! `foxglove` crate (its message types and their descriptors, the ones Foxglove's 3D panel
//! reads), written with the `mcap` crate directly, so that time is simulation time and nothing
//! else (no clock, no global state) enters the file.

mod camera;
mod out;
mod proto;
mod read;
mod scene;
mod topics;
mod writer;

pub use camera::CameraImage;
pub use proto::{DecodeError, PACKAGE};
pub use read::read_mcap;
#[cfg(feature = "live")]
pub(crate) use read::{messages, read_file, unusable};
pub use topics::{Kind, Plan};
pub use writer::{CameraFeed, LiveHub, McapFile, McapLog, VehicleTopics};

/// The metadata key of a scalar channel's fields, as `log.columns.json` lists columns.
pub const COLUMNS_KEY: &str = "columns";
/// The metadata key of a scalar channel's fields' places in the CSV log's row (JSON list).
pub const COLUMN_INDEX_KEY: &str = "column_index";
/// The topic prefix of a one-vehicle run.
pub const SINGLE_VEHICLE: &str = "vehicle";

/// Simulation time `t_s` as MCAP nanoseconds (negative times as 0).
pub fn nanos(t_s: f64) -> u64 {
    if t_s.is_finite() && t_s > 0.0 {
        (t_s * 1e9).round() as u64
    } else {
        0
    }
}
