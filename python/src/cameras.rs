//! The onboard cameras (`[[sensors.camera]]`) of a world, kept from one episode to the next:
//! opening a rig's renderers takes tens of milliseconds on lavapipe, so an environment's
//! worlds restart the rig they have ([`quadsim::cameras::CameraRig::restart`]) instead of
//! opening a new one at every reset. Without the `cameras` feature a scenario with cameras is
//! refused ([`quadsim::run_log::open_camera_frames`]).

use quadsim::SimError;
use quadsim::runner::CameraSource;
use quadsim::scenario::Scenario;

/// The rig a world's episodes share (empty until a scenario with cameras is flown).
#[derive(Default)]
pub struct CameraCache {
    #[cfg(feature = "cameras")]
    rig: Option<shared::Shared>,
}

impl std::fmt::Debug for CameraCache {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CameraCache").finish_non_exhaustive()
    }
}

impl CameraCache {
    /// The cameras of a run of `sc` on the plant named `plant` (frames only, no files): the
    /// cached rig restarted when it fits `sc`, else a new one (kept for the next run). `None`
    /// without `[[sensors.camera]]`.
    ///
    /// # Errors
    ///
    /// [`SimError::Camera`] when the cameras cannot be rendered here.
    pub fn source_for(&mut self, sc: &Scenario, plant: &str) -> Result<Option<Box<dyn CameraSource>>, SimError> {
        if sc.sensors.camera.is_empty() {
            return Ok(None);
        }
        #[cfg(feature = "cameras")]
        {
            if let Some(rig) = &self.rig
                && rig.restart(sc, plant)?
            {
                return Ok(Some(Box::new(rig.clone())));
            }
            let rig = quadsim::run_log::open_camera_frames(sc, "python", plant)?.map(shared::Shared::new);
            self.rig = rig.clone();
            Ok(rig.map(|r| Box::new(r) as Box<dyn CameraSource>))
        }
        #[cfg(not(feature = "cameras"))]
        {
            quadsim::run_log::open_camera_frames(sc, "python", plant)
        }
    }
}

#[cfg(feature = "cameras")]
mod shared {
    use std::sync::{Arc, Mutex, MutexGuard};

    use quadsim::SimError;
    use quadsim::cameras::CameraRig;
    use quadsim::controllers::CameraFrame;
    use quadsim::runner::{CameraSource, CameraView};
    use quadsim::scenario::Scenario;

    /// A rig owned by the cache and lent to one run at a time.
    #[derive(Clone)]
    pub struct Shared(Arc<Mutex<Box<CameraRig>>>);

    impl Shared {
        pub fn new(rig: Box<CameraRig>) -> Self {
            Self(Arc::new(Mutex::new(rig)))
        }

        fn lock(&self) -> MutexGuard<'_, Box<CameraRig>> {
            self.0.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
        }

        /// Restarts the rig for a run of `sc` on `plant`; false when it does not fit.
        pub fn restart(&self, sc: &Scenario, plant: &str) -> Result<bool, SimError> {
            let scene = quadsim::scene::SceneDescription::of(sc, "python", plant).map_err(|e| SimError::Camera {
                path: sc.source.clone(),
                message: e.to_string(),
            })?;
            Ok(self
                .lock()
                .restart(&sc.sensors.camera, &scene, (&sc.faults.camera, sc.seed)))
        }
    }

    impl CameraSource for Shared {
        fn blank_frames(&self) -> Vec<CameraFrame> {
            self.lock().blank_frames()
        }

        fn capture(&mut self, view: &CameraView<'_>, frames: &mut [CameraFrame]) -> Result<(), SimError> {
            self.lock().capture(view, frames)
        }

        fn finish(&mut self) -> Result<(), SimError> {
            self.lock().finish()
        }
    }
}
