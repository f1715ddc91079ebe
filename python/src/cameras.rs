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

/// A camera as the environments describe it: name, width, height (pixels), outputs.
pub type CameraSpec = (String, u32, u32, Vec<&'static str>);

/// The key of a camera output in the observation dicts.
pub fn output_key(o: quadsim::sensors::camera::CameraOutput) -> &'static str {
    use quadsim::sensors::camera::CameraOutput;
    match o {
        CameraOutput::Rgb => "rgb",
        CameraOutput::Depth => "depth_m",
        CameraOutput::Segmentation => "segmentation",
    }
}

/// The cameras `configs` as (name, width, height, outputs), outputs among `"rgb"`,
/// `"depth_m"` and `"segmentation"`: what the environments' observation spaces are made of.
pub fn specs(configs: &[quadsim::sensors::camera::CameraConfig]) -> Vec<CameraSpec> {
    use quadsim::sensors::camera::CameraOutput;
    configs
        .iter()
        .map(|c| {
            let outputs = CameraOutput::ALL
                .into_iter()
                .filter(|o| c.records(*o))
                .map(output_key)
                .collect();
            (c.name.clone(), c.width, c.height, outputs)
        })
        .collect()
}

/// Camera `k`'s image `of` each of `frames` (one camera list per world), one after the other
/// (`len` values each; `len` copies of `fill` for a world whose camera has no such frame
/// yet). `None` when a world has no camera `k`.
pub fn stack<'a, T: Copy + 'a>(
    frames: impl ExactSizeIterator<Item = &'a [quadsim::controllers::CameraFrame]>,
    (k, len, fill): (usize, usize, T),
    of: impl Fn(&quadsim::controllers::CameraFrame) -> &Vec<T>,
) -> Option<Vec<T>> {
    let mut all = Vec::with_capacity(frames.len() * len);
    for world in frames {
        let v = of(world.get(k)?);
        if v.len() == len {
            all.extend_from_slice(v);
        } else {
            all.extend(std::iter::repeat_n(fill, len));
        }
    }
    Some(all)
}

/// `{name: {output: array}}` of the cameras `configs` in `frames` (one camera list per
/// world, stacked: `rgb` uint8 (n, H, W, 3), `depth_m` float32 (n, H, W), `segmentation`
/// uint16 (n, H, W); without the leading n when `batched` is false and there is one world).
pub fn observations<'py>(
    py: pyo3::Python<'py>,
    configs: &[quadsim::sensors::camera::CameraConfig],
    frames: &[&[quadsim::controllers::CameraFrame]],
    batched: bool,
) -> pyo3::PyResult<pyo3::Bound<'py, pyo3::types::PyDict>> {
    use numpy::{PyArray1, PyArrayMethods};
    use pyo3::prelude::*;
    let out = pyo3::types::PyDict::new(py);
    let n = frames.len();
    let shape = |h: usize, w: usize, c: Option<usize>| -> Vec<usize> {
        let mut s = if batched { vec![n, h, w] } else { vec![h, w] };
        s.extend(c);
        s
    };
    for (k, (name, w, h, outputs)) in specs(configs).into_iter().enumerate() {
        let (w, h) = (w as usize, h as usize);
        let cam = pyo3::types::PyDict::new(py);
        for o in outputs {
            let worlds = frames.iter().copied();
            let stacked = match o {
                "rgb" => stack(worlds, (k, w * h * 3, 0u8), |f| &f.rgb).map(|v| {
                    PyArray1::from_vec(py, v)
                        .reshape(shape(h, w, Some(3)))
                        .map(Bound::into_any)
                }),
                "depth_m" => stack(worlds, (k, w * h, f32::INFINITY), |f| &f.depth_m).map(|v| {
                    PyArray1::from_vec(py, v)
                        .reshape(shape(h, w, None))
                        .map(Bound::into_any)
                }),
                _ => stack(worlds, (k, w * h, 0u16), |f| &f.segmentation).map(|v| {
                    PyArray1::from_vec(py, v)
                        .reshape(shape(h, w, None))
                        .map(Bound::into_any)
                }),
            };
            let stacked = stacked.ok_or_else(|| {
                pyo3::exceptions::PyRuntimeError::new_err(format!("camera `{name}`: a world has no such camera"))
            })?;
            cam.set_item(o, stacked?)?;
        }
        out.set_item(name, cam)?;
    }
    Ok(out)
}
