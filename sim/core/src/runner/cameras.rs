//! [`CameraSource`]: the onboard cameras of a vehicle, rendered at control instants so that the
//! controller receives their frames ([`quadsim_controllers::ControlInput::cameras`]).
//!
//! The core has no renderer: the quadsim crate's camera rig implements this trait (feature
//! `render`) and is attached to a [`super::Simulation`] with
//! [`super::Simulation::attach_cameras`]. At each control instant, before the controller is
//! shown its input, the simulation hands the source the true pose of the vehicle and of the
//! dynamic obstacles; the source renders the cameras that are due and updates their frames in
//! place. Nothing simulated depends on the images unless the controller reads them.

use quadsim_controllers::CameraFrame;

use crate::error::SimError;
use crate::plant::{ObstaclePose, VehicleState};

/// The world at a control instant, as the cameras see it.
#[derive(Debug, Clone, Copy)]
pub struct CameraView<'a> {
    /// Simulation time, s.
    pub time_s: f64,
    /// The vehicle's true state.
    pub state: &'a VehicleState,
    /// The dynamic obstacles' poses, in the scenario's order of `world.obstacles` (fixed ones
    /// skipped; empty without a rigid-body world).
    pub obstacles: &'a [ObstaclePose],
    /// The other vehicles of a fleet still in the world (empty for one vehicle).
    pub peers: &'a [PeerPose],
}

/// Another vehicle of the world at a control instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PeerPose {
    /// Its index in the fleet (`[[vehicles]]` order).
    pub vehicle: u16,
    /// Position, m.
    pub position_m: [f64; 3],
    /// Attitude quaternion (w, x, y, z), body to world.
    pub quaternion: [f64; 4],
}

/// The onboard cameras of one vehicle (see the documentation of the module, `runner/cameras.rs`).
pub trait CameraSource: Send {
    /// One frame per camera, in scenario order, before the first capture: names, sizes,
    /// intrinsics and mounts set, [`CameraFrame::index`] 0 and the images empty.
    fn blank_frames(&self) -> Vec<CameraFrame>;

    /// Renders the cameras due at `view.time_s` and writes their new frames into `frames`
    /// (as [`CameraSource::blank_frames`] made them; a camera not due keeps its frame).
    ///
    /// # Errors
    ///
    /// When a frame cannot be rendered or recorded: the run stops with this error at the
    /// next [`super::Simulation::apply`].
    fn capture(&mut self, view: &CameraView<'_>, frames: &mut [CameraFrame]) -> Result<(), SimError>;

    /// The run has ended: finishes the files the cameras write.
    ///
    /// # Errors
    ///
    /// When a file cannot be finished.
    fn finish(&mut self) -> Result<(), SimError>;
}
