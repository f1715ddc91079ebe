//! Onboard cameras during a run (`[[sensors.camera]]`, feature `render`): a [`CameraRig`] per
//! vehicle is the run's [`crate::runner::CameraSource`]: at each camera's rate (frames at
//! t = k / rate_hz, each at the first control instant at or after it) it renders the
//! vehicle's cameras from its true pose with [`crate::render::SensorRenderer`] (one renderer
//! per image size, all the cameras due at an instant in one call), hands the frames to the
//! controller ([`crate::controllers::ControlInput::cameras`]), and writes each camera's
//! `camera_<name>.mp4` (colour, H.264, when `video = true`) and `camera_<name>.json`
//! (intrinsics, mount, label map, frame times and per-frame depth and segmentation
//! statistics) into the run folder.
//!
//! - **Pose** ([`Mount`]): the eye is `p + R_body * xyz_m`, the rotation world-from-camera
//!   `R_body * R_mount(rpy_deg)`; the camera looks along its +x with +z up in the image.
//! - **World** (built once from the run's scene description): the ground, the obstacles
//!   (dynamic ones at their logged `obs_<name>_*` pose) and the vehicle itself, which its own
//!   cameras do not see. Labels: 0 sky, 1 ground, 2.. the obstacles in scene order, then the
//!   vehicle (in a fleet, vehicle `i` has label `2 + obstacles + i`, and each vehicle's cameras
//!   see the other vehicles still in the world, with their labels).
//! - **Faults** (`[[faults.camera]]`): applied to each frame after rendering, before it is
//!   recorded ([`crate::sensors::camera_fault`]); each frame's line in the JSON has the code of
//!   the fault active (`fault`: 0 none, 1 blackout, 2 frozen, 3 noise, 4 smudge).
//! - The controller sees each camera's latest frame at every step (the frame's `index` and
//!   `time_s` say when it was taken); rendering reads the state and changes nothing simulated,
//!   so a controller that ignores the images flies exactly as without cameras.

mod pose;
mod record;
mod rig;
mod world;

pub use pose::{CameraPose, Mount};
pub use record::video_fps;
pub use rig::CameraRig;
pub use world::{FIRST_OBSTACLE_LABEL, GROUND_LABEL, SKY_LABEL};

use std::path::Path;

use crate::error::Error;
use crate::scenario::Scenario;
use crate::scene::{Peer, SceneDescription};

/// The camera rig of the vehicle flying `sc` (a one-vehicle scenario or a fleet vehicle's
/// view, the other vehicles `peers`), vehicle `vehicle` named `name`, writing into `dir`;
/// `None` when it has no camera.
/// Opens the renderers now, so that a machine without an adapter fails before the run folder
/// is touched.
pub fn open_rig(
    sc: &Scenario,
    (scene, peers): (&SceneDescription, &[Peer<'_>]),
    (vehicle, name): (u16, &str),
    dir: &Path,
) -> Result<Option<CameraRig>, Error> {
    if sc.sensors.camera.is_empty() {
        return Ok(None);
    }
    let rig = CameraRig::new(
        &sc.sensors.camera,
        (scene, peers),
        (vehicle, name),
        sc.rates.control_hz,
        (&sc.faults.camera, sc.seed),
        dir,
        false,
    )?;
    Ok(Some(rig))
}
