//! Offscreen rendering of a plain scene snapshot into an RGBA image, with wgpu.
//!
//! The renderer knows nothing of the physics: callers describe one instant as a [`Scene`]
//! (camera, objects drawn from meshes added once with [`Renderer::add_mesh`], polylines and
//! overlay text, all in the world frame, Z up, metres) and [`Renderer::render`] returns the
//! picture. [`Label`]s put a line of text beside a world point (a vehicle's name), in the
//! overlay's font; [`Renderer::last_labels`] says where they went. It draws a sky gradient, a 60 m ground square at z = 0 with a 1 m grid (10 m lines
//! darker), the objects with Lambert + ambient lighting from a fixed sun, the polylines as
//! screen-space quads of the requested width in pixels, and the overlay text top-left (white on
//! a dark box, DejaVu Sans drawn on the CPU after readback, sized to the image, so it is the
//! same on every adapter).
//! Objects with alpha below 1 (rotor discs) are blended, drawn after the opaque ones from far
//! to near. With [`Renderer::set_shadows`] (off by default), opaque objects cast shadows from
//! the sun onto the ground and onto each other: a
//! depth-only pass from the sun renders a shadow map (orthographic, covering a 30 m square
//! around the point where the camera target's shadow falls), sampled with one bilinear
//! comparison tap (a 2x2 texel footprint); shadowed surfaces keep the ambient share of the
//! light. Shadows fade out towards the border of that square. Blended objects (rotor discs) receive shadows but cast
//! none.
//!
//! [`SensorRenderer`] is the other renderer of the crate: onboard cameras (colour,
//! optical-axis depth, segmentation labels) of many pinhole cameras per call, for sensors
//! rather than videos (see [`sensor`]).
//!
//! No GPU is needed: with `allow_gpu = false` only a software adapter is used (Mesa's lavapipe
//! on Vulkan, or llvmpipe on GL); colours are display values (no sRGB conversion), and 4x
//! multisampling is used where the adapter supports it.
//!
//! ```no_run
//! use quadsim_render::{Camera, MeshSource, Object, Renderer, Scene};
//! let mut renderer = Renderer::new(640, 360, false)?;
//! let cube = renderer.add_mesh(MeshSource::UnitBox);
//! let scene = Scene {
//!     camera: Camera::looking_at([4.0, -6.0, 3.0], [0.0, 0.0, 0.5]),
//!     objects: vec![Object::new(cube, [0.0, 0.0, 0.5], [1.0, 0.2, 0.2, 1.0])],
//!     lines: vec![],
//!     overlay: vec!["t = 0.00 s".into()],
//!     labels: vec![],
//!     sky_rgb: [0.45, 0.65, 0.9],
//! };
//! renderer.render(&scene)?.save("frame.png")?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

#![warn(missing_docs, missing_debug_implementations)]

mod bench;
mod device;
mod font;
mod frame;
mod labels;
mod lines;
mod mesh;
mod pipelines;
pub mod sensor;
mod shadow;
mod targets;
#[cfg(test)]
mod tests;
pub mod video;

use std::collections::VecDeque;

use nalgebra::{Matrix4, Point3, Vector3, Vector4};

#[doc(hidden)]
pub use bench::{BenchResult, CameraBenchResult, bare_loop, bench_cameras, bench_frames};
use device::Gpu;
pub use device::quiet_runtime_dir;
pub use labels::{DrawnLabel, Label};
use mesh::GpuMesh;
use pipelines::{FrameUniform, Pipelines};
pub use sensor::{
    Intrinsics, Pinhole, SensorCamera, SensorFrame, SensorGround, SensorObject, SensorRenderer, SensorScene,
};
use shadow::{ShadowFrame, ShadowMap};
use targets::{DynBuffer, InFlight, Targets};

/// What to draw at one instant (all world frame, Z up, metres).
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    /// The camera.
    pub camera: Camera,
    /// The objects, each an instance of a mesh added with [`Renderer::add_mesh`].
    pub objects: Vec<Object>,
    /// Polylines: trajectory trail, reference marker, wind arrow, ...
    pub lines: Vec<Polyline>,
    /// Text lines drawn top-left.
    pub overlay: Vec<String>,
    /// Text beside world points, drawn under the overlay (see [`Renderer::last_labels`]).
    pub labels: Vec<Label>,
    /// Colour of the sky at the zenith (RGB in 0..1); the horizon is a lighter shade of it.
    pub sky_rgb: [f32; 3],
}

/// A perspective camera.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    /// Eye position, m.
    pub eye_m: [f64; 3],
    /// The point looked at (centre of the image), m.
    pub target_m: [f64; 3],
    /// The up direction (world frame; need not be unit nor orthogonal to the view direction,
    /// but not parallel to it).
    pub up: [f64; 3],
    /// Vertical field of view, rad.
    pub fov_y_rad: f64,
    /// Near clipping distance, m (> 0).
    pub near_m: f64,
    /// Far clipping distance, m (> near).
    pub far_m: f64,
}

impl Camera {
    /// A camera at `eye_m` looking at `target_m` with Z up, a 60 degree vertical field of view
    /// and clipping distances 0.05 m to 500 m.
    pub fn looking_at(eye_m: [f64; 3], target_m: [f64; 3]) -> Self {
        Self {
            eye_m,
            target_m,
            up: [0.0, 0.0, 1.0],
            fov_y_rad: 60f64.to_radians(),
            near_m: 0.05,
            far_m: 500.0,
        }
    }

    /// World-to-view matrix (right-handed, the camera looks along -z of the view frame), or
    /// `None` when the camera is degenerate.
    fn view(&self) -> Option<Matrix4<f64>> {
        let eye = Point3::from(self.eye_m);
        let target = Point3::from(self.target_m);
        let forward = target - eye;
        let up = Vector3::from(self.up);
        let crossed = forward.cross(&up).norm();
        if forward.norm().partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater)
            || crossed.partial_cmp(&(1e-12 * forward.norm() * up.norm())) != Some(std::cmp::Ordering::Greater)
        {
            return None;
        }
        let m = Matrix4::look_at_rh(&eye, &target, &up);
        m.iter().all(|v| v.is_finite()).then_some(m)
    }

    /// View-to-clip matrix with wgpu's depth range [0, 1], or `None` when the parameters are
    /// invalid.
    fn projection(&self, aspect: f64) -> Option<Matrix4<f64>> {
        let (n, f) = (self.near_m, self.far_m);
        let valid = self.fov_y_rad > 0.0
            && self.fov_y_rad < std::f64::consts::PI
            && n > 0.0
            && f > n
            && f.is_finite()
            && aspect > 0.0;
        if !valid {
            return None;
        }
        let t = 1.0 / (self.fov_y_rad / 2.0).tan();
        #[rustfmt::skip]
        let m = Matrix4::new(
            t / aspect, 0.0, 0.0, 0.0,
            0.0, t, 0.0, 0.0,
            0.0, 0.0, f / (n - f), n * f / (n - f),
            0.0, 0.0, -1.0, 0.0,
        );
        Some(m)
    }
}

/// One instance of a mesh.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Object {
    /// The mesh, from [`Renderer::add_mesh`].
    pub mesh: MeshId,
    /// Position of the mesh's origin, m.
    pub position_m: [f64; 3],
    /// Orientation, unit quaternion (w, x, y, z), mesh frame to world frame (normalised when
    /// drawn; a zero quaternion is the identity).
    pub rotation_wxyz: [f64; 4],
    /// Scale along the mesh's own axes, applied before the rotation.
    pub scale: [f64; 3],
    /// Colour and opacity (0..1); alpha below 1 is blended.
    pub rgba: [f32; 4],
}

impl Object {
    /// An unrotated, unscaled instance of `mesh` at `position_m`.
    pub fn new(mesh: MeshId, position_m: [f64; 3], rgba: [f32; 4]) -> Self {
        Self {
            mesh,
            position_m,
            rotation_wxyz: [1.0, 0.0, 0.0, 0.0],
            scale: [1.0; 3],
            rgba,
        }
    }
}

/// A polyline drawn as screen-space quads of constant width in pixels (occluded by objects and
/// the ground; blended when alpha is below 1).
#[derive(Debug, Clone, PartialEq)]
pub struct Polyline {
    /// The points, m; consecutive points are joined (two points make one segment).
    pub points_m: Vec<[f64; 3]>,
    /// Colour and opacity (0..1).
    pub rgba: [f32; 4],
    /// Width, pixels.
    pub width_px: f32,
}

/// The shape of a mesh, in its own frame.
#[derive(Debug, Clone, PartialEq)]
pub enum MeshSource {
    /// A cube of side 1 centred on the origin.
    UnitBox,
    /// A cylinder of radius 1 and length 1 along z, centred on the origin.
    UnitCylinder,
    /// A sphere of radius 1 centred on the origin.
    UnitSphere,
    /// A disc of radius 1 in the xy plane (lit from both sides), for rotor discs.
    Disc,
    /// A triangle mesh (flat-shaded; triangles with an index out of range or zero area are
    /// dropped).
    Triangles {
        /// Vertex positions.
        vertices: Vec<[f32; 3]>,
        /// Triangles as indices into `vertices`.
        triangles: Vec<[u32; 3]>,
    },
}

/// A mesh uploaded to a [`Renderer`]; valid only with the renderer that returned it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct MeshId(usize);

/// Errors of the renderer. Device errors are reported here, never as panics.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RenderError {
    /// No adapter of the requested kind.
    #[error(
        "no {wanted} graphics adapter found (adapters found: {found}); for a software adapter \
         install Mesa's lavapipe: apt-get install mesa-vulkan-drivers libvulkan1, or llvmpipe: \
         apt-get install libegl1 libgl1-mesa-dri"
    )]
    NoAdapter {
        /// `software (CPU)` or `any`.
        wanted: &'static str,
        /// The adapters that were found, or `none`.
        found: String,
    },
    /// The adapter refused to create a device.
    #[error("could not open a device on {adapter}: {message}")]
    Device {
        /// The adapter.
        adapter: String,
        /// What wgpu said.
        message: String,
    },
    /// A device error (validation, out of memory, device lost, readback failure).
    #[error("graphics device error while {context}: {message}")]
    Gpu {
        /// What the renderer was doing.
        context: &'static str,
        /// What wgpu said.
        message: String,
    },
    /// The requested image size is zero or beyond the device's limit.
    #[error("invalid image size {width}x{height} (each side must be 1..={max})")]
    InvalidSize {
        /// Requested width.
        width: u32,
        /// Requested height.
        height: u32,
        /// The device's maximum texture side.
        max: u32,
    },
    /// The scene's camera is degenerate (eye on the target, up parallel to the view
    /// direction, bad field of view or clipping distances).
    #[error("invalid camera: {0:?}")]
    InvalidCamera(Camera),
    /// [`Renderer::render`] was called while frames given to [`Renderer::submit`] were still
    /// in flight (take them with [`Renderer::finish_next`] first).
    #[error("{count} submitted frames are still in flight")]
    FramesInFlight {
        /// Frames submitted and not yet taken.
        count: usize,
    },
    /// An object refers to a mesh this renderer does not have.
    #[error("object {index} refers to unknown mesh {mesh:?}")]
    UnknownMesh {
        /// Index of the object in [`Scene::objects`] (or [`SensorScene::objects`]).
        index: usize,
        /// Its mesh.
        mesh: MeshId,
    },
    /// A camera given to [`SensorRenderer::render`] has a parameter out of range.
    #[error("sensor camera {index}: {field} = {value} is invalid (expected {expected})")]
    InvalidSensorCamera {
        /// Index of the camera in the call.
        index: usize,
        /// The field, e.g. `hfov_rad`, `eye_m`.
        field: &'static str,
        /// Its value.
        value: String,
        /// What it must be.
        expected: String,
    },
    /// An object given to [`SensorRenderer::render`] has a non-finite field.
    #[error("sensor object {index}: {field} is not finite")]
    InvalidSensorObject {
        /// Index of the object in [`SensorScene::objects`].
        index: usize,
        /// The field, e.g. `position_m`.
        field: &'static str,
    },
    /// More cameras in one [`SensorRenderer::render`] call than the device has texture
    /// layers.
    #[error("{count} sensor cameras in one call, more than the device's {max}")]
    TooManyCameras {
        /// Cameras in the call.
        count: usize,
        /// The device's limit.
        max: u32,
    },
    /// [`Renderer::finish_next_into`] was given a target the image does not fit in.
    #[error("a {size:?} image at {origin:?} does not fit in a {target:?} target")]
    OutsideTarget {
        /// The renderer's image size.
        size: (u32, u32),
        /// Where its top-left pixel was to go.
        origin: (u32, u32),
        /// The target's size.
        target: (u32, u32),
    },
}

/// Multisampling when supported.
const WANTED_SAMPLES: u32 = 4;
/// Readback buffers of a renderer: up to this many frames minus one stay in flight after
/// [`Renderer::submit`] returns.
pub const FRAME_RING: usize = 3;

/// An offscreen renderer of a fixed image size.
///
/// [`Renderer::render`] draws one frame and waits for it. For a sequence of frames,
/// [`Renderer::submit`] queues a frame and returns an earlier one once [`FRAME_RING`] are
/// queued, so that the rasteriser (threads of its own on a software adapter) draws the next
/// frames while the caller reads back and encodes the earlier ones; [`Renderer::finish_next`]
/// takes the rest. Both give the same pixels.
pub struct Renderer {
    gpu: Gpu,
    pipelines: Pipelines,
    targets: Targets,
    frame_buffer: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    shadow_map: ShadowMap,
    /// Readback buffers, one per frame in flight.
    ring: Vec<wgpu::Buffer>,
    /// Frames submitted and not yet read back, oldest first.
    in_flight: VecDeque<InFlight>,
    instances: DynBuffer,
    line_vertices: DynBuffer,
    meshes: Vec<GpuMesh>,
    /// Whether opaque objects cast shadows.
    shadows: bool,
    /// The overlay's text at this image size, with its glyph cache.
    overlay: font::Overlay,
    /// Where the labels of the frame read back last were drawn.
    last_labels: Vec<DrawnLabel>,
}

impl std::fmt::Debug for Renderer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Renderer")
            .field("width", &self.targets.width)
            .field("height", &self.targets.height)
            .field("adapter", &self.adapter_info())
            .field("samples", &self.gpu.samples)
            .field("meshes", &self.meshes.len())
            .field("shadows", &self.shadows)
            .field("in_flight", &self.in_flight.len())
            .finish_non_exhaustive()
    }
}

impl Renderer {
    /// A renderer of `width` x `height` images.
    ///
    /// `allow_gpu = false`: only a software adapter (device type CPU: lavapipe, llvmpipe) is
    /// used, so that images are the same on every machine; `true`: any adapter, preferring a
    /// discrete then an integrated GPU. Among equals, Vulkan is preferred over GL.
    pub fn new(width: u32, height: u32, allow_gpu: bool) -> Result<Self, RenderError> {
        Self::with_samples(width, height, allow_gpu, WANTED_SAMPLES)
    }

    /// Like [`Renderer::new`] with `samples` MSAA samples per pixel (1 or 4; falls back to 1
    /// when the adapter cannot).
    pub fn with_samples(width: u32, height: u32, allow_gpu: bool, wanted_samples: u32) -> Result<Self, RenderError> {
        let gpu = Gpu::open(width, height, allow_gpu, wanted_samples)?;
        let scopes = gpu.scopes();
        let device = &gpu.device;
        let pipelines = Pipelines::new(device, gpu.samples);
        let frame_buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("frame uniforms"),
            size: std::mem::size_of::<FrameUniform>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("frame"),
            layout: &pipelines.layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: frame_buffer.as_entire_binding(),
            }],
        });
        let shadow_map = ShadowMap::new(device, &pipelines.shadow_layout);
        let targets = Targets::new(device, width, height, gpu.samples);
        let ring = (0..FRAME_RING).map(|_| targets.readback_buffer(device)).collect();
        let instances = DynBuffer::new(device, "instances", wgpu::BufferUsages::VERTEX);
        let line_vertices = DynBuffer::new(device, "line vertices", wgpu::BufferUsages::VERTEX);
        gpu.check(scopes, "creating the pipelines and targets")?;
        Ok(Self {
            gpu,
            pipelines,
            targets,
            frame_buffer,
            bind_group,
            shadow_map,
            ring,
            in_flight: VecDeque::new(),
            instances,
            line_vertices,
            meshes: Vec::new(),
            shadows: false,
            overlay: font::Overlay::new(width, height),
            last_labels: Vec::new(),
        })
    }

    /// The adapter in use: name, backend and device type, e.g. `llvmpipe (LLVM 15.0.7, 256
    /// bits) (Vulkan, Cpu)`, and the multisampling.
    pub fn adapter_info(&self) -> String {
        format!("{}, {}x MSAA", device::describe(&self.gpu.info), self.gpu.samples)
    }

    /// Image size in pixels (width, height).
    pub fn size(&self) -> (u32, u32) {
        (self.targets.width, self.targets.height)
    }

    /// Turns the sun's shadows on or off (off after [`Renderer::new`]): when on, opaque objects
    /// cast shadows onto the ground and onto objects (a shadow map covering a 30 m square
    /// around the camera target's shadow, fading out at its border).
    pub fn set_shadows(&mut self, on: bool) {
        self.shadows = on;
    }

    /// Whether shadows are on ([`Renderer::set_shadows`]).
    pub fn shadows(&self) -> bool {
        self.shadows
    }

    /// Uploads a mesh once; objects then refer to it by the returned id.
    pub fn add_mesh(&mut self, source: MeshSource) -> MeshId {
        self.meshes.push(GpuMesh::upload(&self.gpu.device, &source));
        MeshId(self.meshes.len() - 1)
    }

    /// The aspect ratio of the images, width / height.
    fn aspect(&self) -> f64 {
        f64::from(self.targets.width) / f64::from(self.targets.height)
    }

    /// World point -> pixel coordinates (x right, y down, pixel centres at half-integers, so
    /// the image spans [0, width] x [0, height]) with `camera`; `None` behind the camera (or
    /// for a degenerate camera). Points outside the image are returned too.
    pub fn project(&self, camera: &Camera, point_m: [f64; 3]) -> Option<[f64; 2]> {
        let view_proj = camera.projection(self.aspect())? * camera.view()?;
        let clip = view_proj * Vector4::new(point_m[0], point_m[1], point_m[2], 1.0);
        if clip.w.is_nan() || clip.w <= 0.0 {
            return None;
        }
        let (x, y) = (clip.x / clip.w, clip.y / clip.w);
        Some([
            (x + 1.0) * 0.5 * f64::from(self.targets.width),
            (1.0 - y) * 0.5 * f64::from(self.targets.height),
        ])
    }

    /// Where the [`Scene::labels`] of the frame read back last ([`Renderer::render`],
    /// [`Renderer::finish_next_into`], ...) were drawn, in their order.
    pub fn last_labels(&self) -> &[DrawnLabel] {
        &self.last_labels
    }

    /// Renders `scene` offscreen and reads it back as a `width` x `height` RGBA image (waits
    /// for it; nothing may be in flight from [`Renderer::submit`]).
    pub fn render(&mut self, scene: &Scene) -> Result<image::RgbaImage, RenderError> {
        if !self.in_flight.is_empty() {
            return Err(RenderError::FramesInFlight {
                count: self.in_flight.len(),
            });
        }
        self.submit_frame(scene)?;
        self.finish_next()?
            .ok_or_else(|| targets::gpu_error("the frame was lost"))
    }

    /// Queues `scene` for rendering; once [`FRAME_RING`] frames are queued, waits for the
    /// oldest and returns it (frames come back in submission order, each the image
    /// [`Renderer::render`] gives for its scene). Take the last ones with
    /// [`Renderer::finish_next`].
    pub fn submit(&mut self, scene: &Scene) -> Result<Option<image::RgbaImage>, RenderError> {
        self.submit_frame(scene)?;
        if self.in_flight.len() >= self.ring.len() {
            self.finish_next()
        } else {
            Ok(None)
        }
    }

    /// Queues `scene` for rendering without waiting for anything. At most [`FRAME_RING`]
    /// frames can be in flight: take the oldest with [`Renderer::finish_next_into`] (or
    /// [`Renderer::finish_next`]) first, or this fails with [`RenderError::FramesInFlight`].
    pub fn queue(&mut self, scene: &Scene) -> Result<(), RenderError> {
        self.submit_frame(scene)
    }

    /// Frames submitted and not yet taken.
    pub fn frames_in_flight(&self) -> usize {
        self.in_flight.len()
    }

    /// Waits for the oldest frame in flight and returns it (`None` when nothing is in flight).
    pub fn finish_next(&mut self) -> Result<Option<image::RgbaImage>, RenderError> {
        if self.in_flight.is_empty() {
            return Ok(None);
        }
        let (width, height) = self.size();
        let mut image = image::RgbaImage::new(width, height);
        self.finish_next_into(&mut image, (0, 0))?;
        Ok(Some(image))
    }

    /// Waits for the oldest frame in flight and writes it, overlay included, into `target`
    /// with its top-left pixel at `origin` (the rest of `target` is left alone), straight
    /// from the readback buffer. Returns `false` when nothing is in flight.
    ///
    /// # Errors
    ///
    /// [`RenderError::OutsideTarget`] if the image does not fit there (the frame stays in
    /// flight); [`RenderError::Gpu`] if the device failed (what else was in flight is dropped).
    pub fn finish_next_into(&mut self, target: &mut image::RgbaImage, origin: (u32, u32)) -> Result<bool, RenderError> {
        let size = self.size();
        let fits = |o: u32, s: u32, t: u32| o.checked_add(s).is_some_and(|end| end <= t);
        if !fits(origin.0, size.0, target.width()) || !fits(origin.1, size.1, target.height()) {
            return Err(RenderError::OutsideTarget {
                size,
                origin,
                target: target.dimensions(),
            });
        }
        let Some(frame) = self.in_flight.pop_front() else {
            return Ok(false);
        };
        let result = self.read_back(&frame, target, origin);
        if result.is_err() {
            // The device is unusable: drop what else is queued.
            self.in_flight.clear();
        }
        result.map(|()| true)
    }

    /// Waits for `frame`'s readback, copies it into `target` at `origin` and draws its labels
    /// and overlay.
    fn read_back(
        &mut self,
        frame: &InFlight,
        target: &mut image::RgbaImage,
        origin: (u32, u32),
    ) -> Result<(), RenderError> {
        targets::wait_mapped(&self.gpu.device, frame.submission.clone(), &frame.mapped)?;
        let stride = 4 * target.width() as usize;
        self.targets.read_into(&self.ring[frame.slot], target, stride, origin)?;
        self.gpu.take_async_error(targets::READBACK)?;
        let (width, height) = self.size();
        let mut pane = font::Pane {
            pixels: target,
            stride,
            x: origin.0,
            y: origin.1,
            width,
            height,
        };
        for (label, drawn) in frame.labels.iter().filter_map(|l| Some((l, l.rect?))) {
            self.overlay
                .draw_box(&mut pane, drawn, std::slice::from_ref(&label.text), label.rgb);
        }
        self.overlay.draw(&mut pane, &frame.overlay);
        self.last_labels.clone_from(&frame.labels);
        Ok(())
    }

    /// Encodes and submits one frame into a free readback buffer.
    fn submit_frame(&mut self, scene: &Scene) -> Result<(), RenderError> {
        self.gpu.take_async_error("rendering")?;
        let slot = (0..self.ring.len())
            .find(|s| self.in_flight.iter().all(|f| f.slot != *s))
            .ok_or(RenderError::FramesInFlight {
                count: self.in_flight.len(),
            })?;
        let (mut encoder, scopes) = self.record(scene)?;
        let buffer = &self.ring[slot];
        self.targets.copy_to(&mut encoder, buffer);
        let submission = self.gpu.queue.submit([encoder.finish()]);
        let mapped = targets::map_for_read(buffer);
        self.gpu.check(scopes, "rendering")?;
        let labels = labels::layout(&scene.labels, &self.overlay, self.size(), |p| {
            self.project(&scene.camera, p)
        });
        self.in_flight.push_back(InFlight {
            slot,
            submission,
            mapped,
            overlay: scene.overlay.clone(),
            labels,
        });
        Ok(())
    }

    /// Checks `scene`, uploads its uniforms, instances and line vertices, and records its
    /// shadow and scene passes (not submitted). The error scopes are open until
    /// [`device::Gpu::check`] closes them.
    fn record(&mut self, scene: &Scene) -> Result<(wgpu::CommandEncoder, [wgpu::ErrorScopeGuard; 2]), RenderError> {
        let camera = &scene.camera;
        let invalid = || RenderError::InvalidCamera(*camera);
        let view = camera.view().ok_or_else(invalid)?;
        let proj = camera.projection(self.aspect()).ok_or_else(invalid)?;
        let view_proj = proj * view;
        let inv = view_proj.try_inverse().ok_or_else(invalid)?;
        for (index, o) in scene.objects.iter().enumerate() {
            if o.mesh.0 >= self.meshes.len() {
                return Err(RenderError::UnknownMesh { index, mesh: o.mesh });
            }
        }
        let meshes = &self.meshes;
        let bounds = scene.objects.iter().map(|o| (o.position_m, frame::radius_m(o, meshes)));
        let casters = scene
            .objects
            .iter()
            .filter(|o| self.shadows && o.rgba[3] >= 1.0)
            .map(|o| (o.position_m, frame::radius_m(o, meshes)));
        let shadows = ShadowFrame::new(camera.target_m, bounds, casters);
        let uniforms = frame::uniforms(camera, &view_proj, &inv, scene.sky_rgb, &shadows);
        let batches = frame::batch_draws(scene, &view);
        let (width, height) = self.size();
        let lines = lines::line_vertices(&scene.lines, &view, &proj, camera.near_m, width, height);

        let scopes = self.gpu.scopes();
        let (device, queue) = (&self.gpu.device, &self.gpu.queue);
        queue.write_buffer(&self.frame_buffer, 0, bytemuck::bytes_of(&uniforms));
        self.instances
            .write(device, queue, bytemuck::cast_slice(&batches.instances));
        self.line_vertices.write(device, queue, bytemuck::cast_slice(&lines));
        let inputs = frame::PassInputs {
            pipelines: &self.pipelines,
            frame_bind_group: &self.bind_group,
            shadow_bind_group: &self.shadow_map.bind_group,
            instances: &self.instances.buffer,
            line_vertices: &self.line_vertices.buffer,
            meshes: &self.meshes,
        };
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("frame") });
        if shadows.has_casters {
            frame::encode_shadow_pass(&mut encoder, &self.shadow_map.view, &inputs, &batches.draws);
        }
        let target = frame::SceneDraw {
            colour: self.targets.colour_attachment(),
            depth: &self.targets.depth_view,
            sky_rgb: scene.sky_rgb,
            shadowed: shadows.has_casters,
            line_vertices: lines.len() as u32,
        };
        frame::encode_scene_pass(&mut encoder, &target, &inputs, &batches.draws);
        Ok((encoder, scopes))
    }
}
