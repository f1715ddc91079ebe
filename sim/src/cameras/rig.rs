//! [`CameraRig`]: the [`CameraSource`] that renders a vehicle's cameras at their rates, at
//! control instants, gives the frames to the controller and writes their files.

use std::path::{Path, PathBuf};

use quadsim_controllers::{CameraFrame, frames};

use super::pose::Mount;
use super::record::{Recorder, output_error};
use super::world::RigWorld;
use crate::error::{Error, SimError};
use crate::faults::CameraFault;
use crate::render::{Pinhole, SensorCamera, SensorFrame, SensorRenderer};
use crate::runner::{CameraSource, CameraView};
use crate::scene::{Peer, SceneDescription};
use crate::sensors::camera::CameraConfig;
use crate::sensors::camera_fault::{CameraFaults, ImagesMut};

/// One camera of the rig and when its next frame is due.
struct RigCamera {
    cfg: CameraConfig,
    mount: Mount,
    pinhole: Pinhole,
    /// Its renderer (the one of its image size).
    group: usize,
    /// Index k of the next frame time k / rate_hz.
    next: u64,
    /// Its faults (`[[faults.camera]]` naming it) and their state.
    faults: CameraFaults,
    recorder: Option<Recorder>,
}

impl RigCamera {
    /// Whether a frame is due at the row logged at `t_s`.
    fn due(&self, t_s: f64, tol_s: f64) -> bool {
        t_s >= self.next as f64 / self.cfg.rate_hz - tol_s
    }

    /// After a frame at `t_s`: the next frame time is the first k / rate_hz after it.
    fn advance(&mut self, t_s: f64, tol_s: f64) {
        let rate = self.cfg.rate_hz;
        let guess = ((t_s + tol_s) * rate).floor();
        let mut k = self.next + 1;
        if guess.is_finite() && guess >= k as f64 {
            k = guess as u64;
        }
        while t_s >= k as f64 / rate - tol_s {
            k += 1;
        }
        self.next = k;
    }
}

/// The parts of a scene a rig's world is made of.
#[derive(Debug, Clone, PartialEq)]
struct BuiltFrom {
    visuals: Vec<crate::scene::VisualItem>,
    rotors: Vec<crate::scene::RotorVisual>,
    obstacles: Vec<crate::world::Obstacle>,
    ground: bool,
}

impl BuiltFrom {
    fn of(scene: &SceneDescription) -> Self {
        Self {
            visuals: scene.visuals.clone(),
            rotors: scene.rotors.clone(),
            obstacles: scene.obstacles.clone(),
            ground: scene.ground,
        }
    }
}

/// The onboard cameras of one vehicle, rendered at its control instants (see [`super`]).
pub struct CameraRig {
    dir: PathBuf,
    vehicle: u16,
    tol_s: f64,
    renderers: Vec<SensorRenderer>,
    world: RigWorld,
    cameras: Vec<RigCamera>,
    /// The recorders are open (at the first frame, or at the end of a run without one).
    started: bool,
    /// Whether the cameras' files are written (not for frames only, e.g. from Python).
    files: bool,
    /// What the world was built from (the scene's visuals, rotors, obstacles, ground), to tell
    /// whether a new run can reuse it ([`CameraRig::restart`]).
    built_from: BuiltFrom,
    /// Scratch of one render call: the cameras due and their frames.
    due: Vec<usize>,
    calls: Vec<SensorCamera>,
    frames: Vec<SensorFrame>,
    /// Where the frames also go in `log.mcap` and the live view.
    #[cfg(feature = "mcap")]
    mcap: Option<crate::mcap_log::CameraFeed>,
}

impl std::fmt::Debug for CameraRig {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CameraRig")
            .field("dir", &self.dir)
            .field("vehicle", &self.vehicle)
            .field("cameras", &self.cameras.len())
            .field("renderers", &self.renderers.len())
            .finish_non_exhaustive()
    }
}

impl CameraRig {
    /// The rig of `cameras` on vehicle `vehicle` (named `vehicle_name`) of the run described
    /// by `scene` (with the other vehicles of a fleet, `peers`), writing into `dir` once the run starts (nothing is written before the first
    /// [`CameraSource::capture`]). `control_hz` is the rate of the control instants. `faults` are the
    /// vehicle's `[[faults.camera]]`, applied to each frame after rendering, their noise drawn
    /// from streams of the vehicle's `seed` (see [`crate::sensors::camera_fault`]). Opens one
    /// renderer per image size (software adapter unless `allow_gpu`) and uploads the scene's
    /// meshes.
    ///
    /// # Errors
    ///
    /// [`Error::Render`] (naming `dir`) when no adapter can be opened, [`Error::Option`] for
    /// no cameras, or a mesh file of the scene that cannot be read.
    pub fn new(
        cameras: &[CameraConfig],
        (scene, peers): (&SceneDescription, &[Peer<'_>]),
        (vehicle, vehicle_name): (u16, &str),
        control_hz: f64,
        (faults, seed): (&[CameraFault], u64),
        dir: &Path,
        allow_gpu: bool,
    ) -> Result<Self, Error> {
        let mut sizes: Vec<(u32, u32)> = Vec::new();
        let mut rig_cameras = Vec::with_capacity(cameras.len());
        for c in cameras {
            let size = (c.width, c.height);
            let group = sizes.iter().position(|s| *s == size).unwrap_or_else(|| {
                sizes.push(size);
                sizes.len() - 1
            });
            rig_cameras.push(RigCamera {
                cfg: c.clone(),
                mount: Mount::of(c),
                pinhole: Pinhole {
                    width_px: c.width,
                    height_px: c.height,
                    hfov_rad: c.fov_deg.to_radians(),
                    near_m: c.near_m,
                    far_m: c.far_m,
                },
                group,
                next: 0,
                faults: CameraFaults::new(faults, &c.name, seed),
                recorder: None,
            });
        }
        let mut renderers = sizes
            .iter()
            .map(|&(w, h)| {
                SensorRenderer::new(w, h, allow_gpu).map_err(|e| Error::Render {
                    path: dir.to_path_buf(),
                    source: format!("the onboard cameras (sensors.camera) cannot be rendered: {e}").into(),
                })
            })
            .collect::<Result<Vec<_>, _>>()?;
        let Some((first, rest)) = renderers.split_first_mut() else {
            return Err(Error::Option {
                option: "sensors.camera".into(),
                reason: "a camera rig needs at least one camera".into(),
            });
        };
        let world = RigWorld::new((first, rest), scene, (vehicle, vehicle_name), peers)?;
        Ok(Self {
            dir: dir.to_path_buf(),
            vehicle,
            tol_s: 1e-3 / control_hz,
            renderers,
            world,
            cameras: rig_cameras,
            started: false,
            files: true,
            built_from: BuiltFrom::of(scene),
            due: Vec::new(),
            calls: Vec::new(),
            frames: Vec::new(),
            #[cfg(feature = "mcap")]
            mcap: None,
        })
    }

    /// Also hands every frame (after its faults) to `feed`: `log.mcap` and the live view.
    #[cfg(feature = "mcap")]
    pub fn attach_mcap(&mut self, feed: crate::mcap_log::CameraFeed) {
        self.mcap = Some(feed);
    }

    /// The rig renders the frames for the controller and writes no file (no video, no JSON).
    pub fn without_files(mut self) -> Self {
        self.files = false;
        self
    }

    /// Makes a rig that writes no files ready for a new run (the next episode of an
    /// environment): frames start again at t = 0, and each camera's faults are those of
    /// `faults` with noise from `seed`, as a new rig's would be. False, and nothing changed,
    /// when `cameras` or `scene` (its airframe visuals, rotors, obstacles, ground) are not the
    /// ones the rig was built for, or the rig writes files: open a new rig then. Reusing the
    /// renderers saves opening them (tens of milliseconds on lavapipe); the frames are the
    /// same as a new rig's.
    pub fn restart(
        &mut self,
        cameras: &[CameraConfig],
        scene: &SceneDescription,
        (faults, seed): (&[CameraFault], u64),
    ) -> bool {
        let same_cameras =
            cameras.len() == self.cameras.len() && cameras.iter().zip(&self.cameras).all(|(c, r)| *c == r.cfg);
        if self.files || !same_cameras || BuiltFrom::of(scene) != self.built_from {
            return false;
        }
        for c in &mut self.cameras {
            c.next = 0;
            c.faults = CameraFaults::new(faults, &c.cfg.name, seed);
            c.recorder = None;
        }
        self.started = false;
        true
    }

    /// The adapter the rig renders on.
    pub fn adapter_info(&self) -> String {
        self.renderers
            .first()
            .map(SensorRenderer::adapter_info)
            .unwrap_or_default()
    }
}

impl CameraRig {
    /// Opens each camera's recorder (its files in the run folder), once.
    fn start(&mut self) -> Result<(), SimError> {
        if !std::mem::replace(&mut self.started, true) && self.files {
            for c in &mut self.cameras {
                c.recorder = Some(Recorder::create(&self.dir, &c.cfg, c.mount, c.pinhole.intrinsics())?);
            }
        }
        Ok(())
    }
}

impl CameraSource for CameraRig {
    fn blank_frames(&self) -> Vec<CameraFrame> {
        self.cameras
            .iter()
            .map(|c| {
                let k = c.pinhole.intrinsics();
                CameraFrame {
                    name: c.cfg.name.clone(),
                    width: c.cfg.width,
                    height: c.cfg.height,
                    intrinsics_px: [k.fx, k.fy, k.cx, k.cy],
                    mount: (c.mount.xyz_m, frames::quat_to_wxyz(&c.mount.rotation)),
                    ..CameraFrame::default()
                }
            })
            .collect()
    }

    fn capture(&mut self, view: &CameraView<'_>, out: &mut [CameraFrame]) -> Result<(), SimError> {
        let t = view.time_s;
        if !self.cameras.iter().any(|c| c.due(t, self.tol_s)) {
            return Ok(());
        }
        self.start()?;
        let p = view.state.position_m;
        let q = frames::quat_from_wxyz(view.state.quaternion);
        let scene = self.world.at((view.obstacles, view.peers), p, &q);
        for (g, renderer) in self.renderers.iter_mut().enumerate() {
            self.due.clear();
            self.calls.clear();
            for (k, c) in self.cameras.iter().enumerate() {
                if c.group == g && c.due(t, self.tol_s) {
                    let pose = c.mount.world_pose(p, &q);
                    self.due.push(k);
                    self.calls.push(SensorCamera {
                        pinhole: c.pinhole,
                        eye_m: pose.eye_m,
                        rotation_wxyz: pose.rotation_wxyz(),
                        mounted_on: Some(self.vehicle),
                    });
                }
            }
            if self.calls.is_empty() {
                continue;
            }
            renderer
                .render_into(scene, &self.calls, &mut self.frames)
                .map_err(|e| output_error(&self.dir, format!("rendering the cameras at t = {t} s: {e}")))?;
            for ((&k, call), frame) in self.due.iter().zip(&self.calls).zip(&mut self.frames) {
                let c = &mut self.cameras[k];
                let fault = c.faults.apply(
                    t,
                    &mut ImagesMut {
                        width: frame.width,
                        height: frame.height,
                        rgb: &mut frame.rgb,
                        depth_m: &mut frame.depth_m,
                        segmentation: &mut frame.segmentation,
                    },
                );
                if let Some(r) = &mut c.recorder {
                    r.push(t, (call.eye_m, call.rotation_wxyz), fault, frame)?;
                }
                #[cfg(feature = "mcap")]
                if let Some(feed) = &mut self.mcap {
                    feed.send(mcap_image(c, t, frame))?;
                }
                if let Some(o) = out.get_mut(k) {
                    shown(c, t, frame, o);
                }
                c.advance(t, self.tol_s);
            }
        }
        Ok(())
    }

    fn finish(&mut self) -> Result<(), SimError> {
        #[cfg(feature = "mcap")]
        {
            self.mcap = None;
        }
        self.start()?;
        for c in &mut self.cameras {
            if let Some(r) = c.recorder.take() {
                r.finish(&self.world.labels)?;
            }
        }
        Ok(())
    }
}

/// Writes `frame` of camera `c`, taken at `t_s`, into the controller's `out` (the outputs the
/// camera has; the buffers reused).
fn shown(c: &RigCamera, t_s: f64, frame: &SensorFrame, out: &mut CameraFrame) {
    use crate::sensors::camera::CameraOutput;
    out.index += 1;
    out.time_s = t_s;
    out.width = frame.width;
    out.height = frame.height;
    let has = |o: CameraOutput| c.cfg.records(o);
    if has(CameraOutput::Rgb) {
        out.rgb.clone_from(&frame.rgb);
    }
    if has(CameraOutput::Depth) {
        out.depth_m.clone_from(&frame.depth_m);
    }
    if has(CameraOutput::Segmentation) {
        out.segmentation.clone_from(&frame.segmentation);
    }
}

/// A frame of camera `c` as the MCAP log takes it (the outputs the camera records).
#[cfg(feature = "mcap")]
fn mcap_image(c: &RigCamera, t_s: f64, frame: &SensorFrame) -> crate::mcap_log::CameraImage {
    use crate::sensors::camera::CameraOutput;
    let has = |o: CameraOutput| c.cfg.records(o);
    let k = c.pinhole.intrinsics();
    crate::mcap_log::CameraImage {
        camera: c.cfg.name.clone(),
        t_s,
        width: frame.width,
        height: frame.height,
        intrinsics: [k.fx, k.fy, k.cx, k.cy],
        mount: (c.mount.xyz_m, frames::quat_to_wxyz(&c.mount.rotation)),
        rgb: has(CameraOutput::Rgb).then(|| frame.rgb.clone()),
        depth_m: has(CameraOutput::Depth).then(|| frame.depth_m.clone()),
        segmentation: has(CameraOutput::Segmentation).then(|| frame.segmentation.clone()),
    }
}
