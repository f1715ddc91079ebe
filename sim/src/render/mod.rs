//! Offscreen rendering of a plain scene snapshot into an RGBA image, with wgpu.
//!
//! The renderer knows nothing of the physics: callers describe one instant as a [`Scene`]
//! (camera, objects drawn from meshes added once with [`Renderer::add_mesh`], polylines and
//! overlay text, all in the world frame, Z up, metres) and [`Renderer::render`] returns the
//! picture. It draws a sky gradient, a 60 m ground square at z = 0 with a 1 m grid (10 m lines
//! darker), the objects with Lambert + ambient lighting from a fixed sun, the polylines as
//! screen-space quads of the requested width in pixels, and the overlay text top-left (white on
//! a dark box, a built-in 5x8 bitmap font drawn on the CPU after readback, so it is exact).
//! Objects with alpha below 1 (rotor discs) are blended, drawn after the opaque ones from far
//! to near. With [`Renderer::set_shadows`] (off by default), opaque objects cast shadows from
//! the sun onto the ground and onto each other: a
//! depth-only pass from the sun renders a shadow map (orthographic, covering a 30 m square
//! around the point where the camera target's shadow falls), sampled with 2x2 bilinear
//! comparison taps (a 3x3 texel footprint); shadowed surfaces keep the ambient share of the light. Shadows fade out
//! towards the border of that square. Blended objects (rotor discs) receive shadows but cast
//! none.
//!
//! No GPU is needed: with `allow_gpu = false` only a software adapter is used (Mesa's lavapipe
//! on Vulkan, or llvmpipe on GL); colours are display values (no sRGB conversion), and 4x
//! multisampling is used where the adapter supports it.
//!
//! ```no_run
//! use quadsim::render::{Camera, MeshSource, Object, Renderer, Scene};
//! let mut renderer = Renderer::new(640, 360, false)?;
//! let cube = renderer.add_mesh(MeshSource::UnitBox);
//! let scene = Scene {
//!     camera: Camera::looking_at([4.0, -6.0, 3.0], [0.0, 0.0, 0.5]),
//!     objects: vec![Object::new(cube, [0.0, 0.0, 0.5], [1.0, 0.2, 0.2, 1.0])],
//!     lines: vec![],
//!     overlay: vec!["t = 0.00 s".into()],
//!     sky_rgb: [0.45, 0.65, 0.9],
//! };
//! renderer.render(&scene)?.save("frame.png")?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod font;
mod mesh;
#[cfg(test)]
mod tests;

use std::sync::{Arc, Mutex};
use std::time::Instant;

use nalgebra::{Matrix3, Matrix4, Point3, Quaternion, UnitQuaternion, Vector3, Vector4};
use wgpu::util::DeviceExt;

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
    /// An object refers to a mesh this renderer does not have.
    #[error("object {index} refers to unknown mesh {mesh:?}")]
    UnknownMesh {
        /// Index of the object in [`Scene::objects`].
        index: usize,
        /// Its mesh.
        mesh: MeshId,
    },
}

/// Colour format of the offscreen target.
const COLOR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;
/// Depth format.
const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
/// Multisampling when supported.
const WANTED_SAMPLES: u32 = 4;
/// Half the side of the ground square, m.
const GROUND_HALF_EXTENT_M: f32 = 30.0;
/// Ambient share of the lighting.
const AMBIENT: f32 = 0.35;
/// Direction towards the sun (normalised when used).
const LIGHT_DIR: [f64; 3] = [0.35, 0.25, 1.0];
/// Side of the square shadow map, texels.
const SHADOW_MAP_SIZE: u32 = 1024;
/// Half the side of the square (across the sun's rays) covered by the shadow map, m.
const SHADOW_HALF_EXTENT_M: f64 = 15.0;
/// The shadow lookup is offset along the surface normal by this many shadow-map texels
/// (against acne on surfaces facing the sun at a grazing angle).
const SHADOW_NORMAL_OFFSET_TEXELS: f64 = 1.5;
/// Constant depth bias of the shadow comparison, m along the sun's rays.
const SHADOW_DEPTH_BIAS_M: f64 = 0.01;

/// Uniforms, matching `Frame` in `scene.wgsl`.
#[repr(C)]
#[derive(Debug, Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct FrameUniform {
    view_proj: [f32; 16],
    inv_view_proj: [f32; 16],
    light_view_proj: [f32; 16],
    eye: [f32; 4],
    light_dir: [f32; 4],
    sky: [f32; 4],
    params: [f32; 4],
    shadow: [f32; 4],
    shadow_rect: [f32; 4],
    shadow_quad: [[f32; 4]; 4],
}

/// Per-object instance data, matching locations 2..=9 of `MeshIn` in `scene.wgsl`.
#[repr(C)]
#[derive(Debug, Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Instance {
    model: [[f32; 4]; 4],
    normal: [[f32; 4]; 3],
    colour: [f32; 4],
}

/// A line-quad vertex: clip position and colour.
#[repr(C)]
#[derive(Debug, Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct LineVertex {
    clip: [f32; 4],
    colour: [f32; 4],
}

struct GpuMesh {
    vertices: wgpu::Buffer,
    indices: wgpu::Buffer,
    index_count: u32,
    /// Largest distance of a vertex from the mesh's origin.
    radius: f32,
}

/// A growable GPU buffer.
struct DynBuffer {
    buffer: wgpu::Buffer,
    capacity: u64,
    usage: wgpu::BufferUsages,
    label: &'static str,
}

impl DynBuffer {
    fn new(device: &wgpu::Device, label: &'static str, usage: wgpu::BufferUsages) -> Self {
        let usage = usage | wgpu::BufferUsages::COPY_DST;
        let capacity = 4096;
        let buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size: capacity,
            usage,
            mapped_at_creation: false,
        });
        Self {
            buffer,
            capacity,
            usage,
            label,
        }
    }

    fn write(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, bytes: &[u8]) {
        if bytes.is_empty() {
            return;
        }
        let needed = bytes.len() as u64;
        if needed > self.capacity {
            let capacity = needed.next_power_of_two();
            self.buffer = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(self.label),
                size: capacity,
                usage: self.usage,
                mapped_at_creation: false,
            });
            self.capacity = capacity;
        }
        queue.write_buffer(&self.buffer, 0, bytes);
    }
}

/// An offscreen renderer of a fixed image size.
pub struct Renderer {
    width: u32,
    height: u32,
    info: wgpu::AdapterInfo,
    samples: u32,
    device: wgpu::Device,
    queue: wgpu::Queue,
    /// Errors reported outside error scopes (and device loss), taken at the next check.
    async_error: Arc<Mutex<Option<String>>>,
    sky_pipeline: wgpu::RenderPipeline,
    ground_pipeline: wgpu::RenderPipeline,
    /// The ground again where shadows can fall, with them.
    ground_shadow_pipeline: wgpu::RenderPipeline,
    opaque_pipeline: wgpu::RenderPipeline,
    blend_pipeline: wgpu::RenderPipeline,
    line_pipeline: wgpu::RenderPipeline,
    shadow_pipeline: wgpu::RenderPipeline,
    frame_buffer: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    /// The shadow map (depth from the sun) and the bind group that samples it.
    shadow_view: wgpu::TextureView,
    shadow_bind_group: wgpu::BindGroup,
    /// Multisampled colour target (`None` without multisampling).
    msaa_view: Option<wgpu::TextureView>,
    /// Single-sample colour target, read back.
    resolve_texture: wgpu::Texture,
    resolve_view: wgpu::TextureView,
    depth_view: wgpu::TextureView,
    readback: wgpu::Buffer,
    padded_row_bytes: u32,
    instances: DynBuffer,
    line_vertices: DynBuffer,
    meshes: Vec<GpuMesh>,
    /// Whether opaque objects cast shadows.
    shadows: bool,
}

impl std::fmt::Debug for Renderer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Renderer")
            .field("width", &self.width)
            .field("height", &self.height)
            .field("adapter", &self.adapter_info())
            .field("samples", &self.samples)
            .field("meshes", &self.meshes.len())
            .field("shadows", &self.shadows)
            .finish_non_exhaustive()
    }
}

/// `name (backend, device type)` of an adapter.
fn describe(info: &wgpu::AdapterInfo) -> String {
    format!("{} ({:?}, {:?})", info.name, info.backend, info.device_type)
}

/// Preference of an adapter (lower is better), or `None` when it is not acceptable.
fn rank(info: &wgpu::AdapterInfo, allow_gpu: bool) -> Option<u32> {
    use wgpu::DeviceType as D;
    let kind = match (info.device_type, allow_gpu) {
        (D::Cpu, _) => 3,
        (_, false) => return None,
        (D::DiscreteGpu, true) => 0,
        (D::IntegratedGpu, true) => 1,
        (D::VirtualGpu, true) => 2,
        (D::Other, true) => 4,
    };
    // Vulkan (lavapipe) before GL (llvmpipe) for the same kind.
    let backend = u32::from(info.backend != wgpu::Backend::Vulkan);
    Some(kind * 2 + backend)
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
        // The primary backends (Vulkan here) first; GL only when they have nothing suitable,
        // because probing EGL prints warnings on headless machines.
        let primary = wgpu::Backends::all() - wgpu::Backends::GL;
        let mut adapters = Vec::new();
        let mut adapter = None;
        for backends in [primary, wgpu::Backends::GL] {
            let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
            desc.backends = backends;
            desc.flags = wgpu::InstanceFlags::empty().with_env();
            let instance = wgpu::Instance::new(desc);
            adapters.extend(pollster::block_on(instance.enumerate_adapters(backends)));
            adapter = adapters
                .iter()
                .filter_map(|a| rank(&a.get_info(), allow_gpu).map(|r| (r, a)))
                .min_by_key(|(r, _)| *r)
                .map(|(r, a)| (r, a.clone()));
            // Good enough without GL: any software adapter when only software is wanted, a
            // GPU otherwise.
            if adapter.as_ref().is_some_and(|(r, _)| !allow_gpu || *r < 6) {
                break;
            }
        }
        let Some((_, adapter)) = adapter else {
            let found: Vec<String> = adapters.iter().map(|a| describe(&a.get_info())).collect();
            return Err(RenderError::NoAdapter {
                wanted: if allow_gpu { "any" } else { "software (CPU)" },
                found: if found.is_empty() {
                    "none".into()
                } else {
                    found.join(", ")
                },
            });
        };
        let info = adapter.get_info();
        let limits = adapter.limits();
        let max = limits.max_texture_dimension_2d;
        if width == 0 || height == 0 || width > max || height > max {
            return Err(RenderError::InvalidSize { width, height, max });
        }
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("quadsim render"),
            required_features: wgpu::Features::empty(),
            required_limits: limits,
            ..Default::default()
        }))
        .map_err(|e| RenderError::Device {
            adapter: describe(&info),
            message: e.to_string(),
        })?;

        let async_error = Arc::new(Mutex::new(None));
        {
            let slot = Arc::clone(&async_error);
            device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
                let mut slot = slot.lock().unwrap_or_else(|p| p.into_inner());
                slot.get_or_insert_with(|| e.to_string());
            }));
            let slot = Arc::clone(&async_error);
            device.set_device_lost_callback(move |reason, message| {
                let mut slot = slot.lock().unwrap_or_else(|p| p.into_inner());
                slot.get_or_insert_with(|| format!("device lost ({reason:?}): {message}"));
            });
        }

        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let oom = device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let samples = if adapter
            .get_texture_format_features(COLOR_FORMAT)
            .flags
            .sample_count_supported(wanted_samples)
            && adapter
                .get_texture_format_features(DEPTH_FORMAT)
                .flags
                .sample_count_supported(wanted_samples)
            && wanted_samples > 1
        {
            wanted_samples
        } else {
            1
        };
        let pipelines = Pipelines::new(&device, samples);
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
        let shadow_view = device
            .create_texture(&wgpu::TextureDescriptor {
                label: Some("shadow map"),
                size: wgpu::Extent3d {
                    width: SHADOW_MAP_SIZE,
                    height: SHADOW_MAP_SIZE,
                    depth_or_array_layers: 1,
                },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: DEPTH_FORMAT,
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
                view_formats: &[],
            })
            .create_view(&Default::default());
        let shadow_sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("shadow comparison"),
            address_mode_u: wgpu::AddressMode::ClampToEdge,
            address_mode_v: wgpu::AddressMode::ClampToEdge,
            address_mode_w: wgpu::AddressMode::ClampToEdge,
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            compare: Some(wgpu::CompareFunction::LessEqual),
            ..Default::default()
        });
        let shadow_bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("shadow map"),
            layout: &pipelines.shadow_layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::TextureView(&shadow_view),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::Sampler(&shadow_sampler),
                },
            ],
        });
        let size = wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        };
        let texture = |label, format, sample_count, usage| {
            device.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size,
                mip_level_count: 1,
                sample_count,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage,
                view_formats: &[],
            })
        };
        let attach = wgpu::TextureUsages::RENDER_ATTACHMENT;
        let resolve_texture = texture("colour", COLOR_FORMAT, 1, attach | wgpu::TextureUsages::COPY_SRC);
        let resolve_view = resolve_texture.create_view(&Default::default());
        let msaa_view = (samples > 1)
            .then(|| texture("colour msaa", COLOR_FORMAT, samples, attach).create_view(&Default::default()));
        let depth_view = texture("depth", DEPTH_FORMAT, samples, attach).create_view(&Default::default());
        let padded_row_bytes =
            (4 * width).div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let readback = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("readback"),
            size: u64::from(padded_row_bytes) * u64::from(height),
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let instances = DynBuffer::new(&device, "instances", wgpu::BufferUsages::VERTEX);
        let line_vertices = DynBuffer::new(&device, "line vertices", wgpu::BufferUsages::VERTEX);
        let renderer = Self {
            width,
            height,
            info,
            samples,
            async_error,
            sky_pipeline: pipelines.sky,
            ground_pipeline: pipelines.ground,
            ground_shadow_pipeline: pipelines.ground_shadow,
            opaque_pipeline: pipelines.opaque,
            blend_pipeline: pipelines.blend,
            line_pipeline: pipelines.line,
            shadow_pipeline: pipelines.shadow,
            frame_buffer,
            bind_group,
            shadow_view,
            shadow_bind_group,
            msaa_view,
            resolve_texture,
            resolve_view,
            depth_view,
            readback,
            padded_row_bytes,
            instances,
            line_vertices,
            meshes: Vec::new(),
            shadows: false,
            device,
            queue,
        };
        renderer.check(oom, "creating the pipelines and targets")?;
        renderer.check(scope, "creating the pipelines and targets")?;
        Ok(renderer)
    }

    /// Pops `scope` and reports its error or any uncaptured one.
    fn check(&self, scope: wgpu::ErrorScopeGuard, context: &'static str) -> Result<(), RenderError> {
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(RenderError::Gpu {
                context,
                message: e.to_string(),
            });
        }
        self.take_async_error(context)
    }

    fn take_async_error(&self, context: &'static str) -> Result<(), RenderError> {
        let message = self.async_error.lock().unwrap_or_else(|p| p.into_inner()).take();
        message.map_or(Ok(()), |message| Err(RenderError::Gpu { context, message }))
    }

    /// The adapter in use: name, backend and device type, e.g. `llvmpipe (LLVM 15.0.7, 256
    /// bits) (Vulkan, Cpu)`, and the multisampling.
    pub fn adapter_info(&self) -> String {
        format!("{}, {}x MSAA", describe(&self.info), self.samples)
    }

    /// Image size in pixels (width, height).
    pub fn size(&self) -> (u32, u32) {
        (self.width, self.height)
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
        let data = mesh::build(&source);
        let radius = data
            .vertices
            .iter()
            .map(|v| Vector3::from(v.position).norm())
            .filter(|r| r.is_finite())
            .fold(0.0f32, f32::max);
        let mut vertices: &[mesh::Vertex] = &data.vertices;
        let mut indices: &[u32] = &data.indices;
        // Zero-sized buffers are not allowed as vertex buffers: keep one degenerate vertex.
        let placeholder_v = [mesh::Vertex {
            position: [0.0; 3],
            normal: [0.0, 0.0, 1.0],
        }];
        let placeholder_i = [0u32; 3];
        if indices.is_empty() {
            vertices = &placeholder_v;
            indices = &placeholder_i;
        }
        let index_count = if data.indices.is_empty() {
            0
        } else {
            indices.len() as u32
        };
        let vertices = self.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("mesh vertices"),
            contents: bytemuck::cast_slice(vertices),
            usage: wgpu::BufferUsages::VERTEX,
        });
        let indices = self.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("mesh indices"),
            contents: bytemuck::cast_slice(indices),
            usage: wgpu::BufferUsages::INDEX,
        });
        self.meshes.push(GpuMesh {
            vertices,
            indices,
            index_count,
            radius,
        });
        MeshId(self.meshes.len() - 1)
    }

    /// The view-projection matrix of `camera` for this renderer's aspect ratio.
    fn view_proj(&self, camera: &Camera) -> Option<Matrix4<f64>> {
        let aspect = f64::from(self.width) / f64::from(self.height);
        Some(camera.projection(aspect)? * camera.view()?)
    }

    /// World point -> pixel coordinates (x right, y down, pixel centres at half-integers, so
    /// the image spans [0, width] x [0, height]) with `camera`; `None` behind the camera (or
    /// for a degenerate camera). Points outside the image are returned too.
    pub fn project(&self, camera: &Camera, point_m: [f64; 3]) -> Option<[f64; 2]> {
        let clip = self.view_proj(camera)? * Vector4::new(point_m[0], point_m[1], point_m[2], 1.0);
        if clip.w.is_nan() || clip.w <= 0.0 {
            return None;
        }
        let (x, y) = (clip.x / clip.w, clip.y / clip.w);
        Some([
            (x + 1.0) * 0.5 * f64::from(self.width),
            (1.0 - y) * 0.5 * f64::from(self.height),
        ])
    }

    /// Renders `scene` offscreen and reads it back as a `width` x `height` RGBA image.
    pub fn render(&mut self, scene: &Scene) -> Result<image::RgbaImage, RenderError> {
        let camera = &scene.camera;
        let view = camera.view().ok_or(RenderError::InvalidCamera(*camera))?;
        let aspect = f64::from(self.width) / f64::from(self.height);
        let proj = camera.projection(aspect).ok_or(RenderError::InvalidCamera(*camera))?;
        let view_proj = proj * view;
        let inv = view_proj.try_inverse().ok_or(RenderError::InvalidCamera(*camera))?;
        for (index, o) in scene.objects.iter().enumerate() {
            if o.mesh.0 >= self.meshes.len() {
                return Err(RenderError::UnknownMesh { index, mesh: o.mesh });
            }
        }
        self.take_async_error("rendering")?;

        let light = Vector3::from(LIGHT_DIR).normalize();
        let eye = camera.eye_m;
        let s = scene.sky_rgb;
        let bounds = scene.objects.iter().map(|o| {
            let scale = o.scale.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            (o.position_m, f64::from(self.meshes[o.mesh.0].radius) * scale)
        });
        let (light_view_proj, light_depth_m) = light_view_proj(&light, camera.target_m, bounds);
        // Where the opaque objects (the casters) are in the shadow map, in the sun's clip x and
        // y (the orthographic view maps a sphere to a disc of the same radius): elsewhere
        // nothing is shadowed and the shaders skip the lookup.
        let mut rect = [f32::INFINITY, f32::INFINITY, f32::NEG_INFINITY, f32::NEG_INFINITY];
        for o in scene.objects.iter().filter(|o| self.shadows && o.rgba[3] >= 1.0) {
            let scale = o.scale.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let radius = f64::from(self.meshes[o.mesh.0].radius) * scale;
            let p = o.position_m;
            let c = light_view_proj * Vector4::new(p[0], p[1], p[2], 1.0);
            // Plus the filter's reach and a margin, in clip units.
            let r = radius / SHADOW_HALF_EXTENT_M + 8.0 / f64::from(SHADOW_MAP_SIZE);
            if !(c.x.is_finite() && c.y.is_finite() && r.is_finite()) {
                continue;
            }
            rect[0] = rect[0].min((c.x - r) as f32);
            rect[1] = rect[1].min((c.y - r) as f32);
            rect[2] = rect[2].max((c.x + r) as f32);
            rect[3] = rect[3].max((c.y + r) as f32);
        }
        let texel_m = 2.0 * SHADOW_HALF_EXTENT_M / f64::from(SHADOW_MAP_SIZE);
        // The ground under the casters' rectangle (clamped to the map): a parallelogram at
        // z = 0, where the ground is drawn again with shadows.
        let clamped = rect.map(|v| v.clamp(-1.0, 1.0));
        let has_casters = clamped[0] < clamped[2] && clamped[1] < clamped[3];
        let mut shadow_quad = [[0.0f32; 4]; 4];
        if let Some(inv_light) = light_view_proj.try_inverse().filter(|_| has_casters) {
            let corners = [
                (clamped[0], clamped[1]),
                (clamped[2], clamped[1]),
                (clamped[2], clamped[3]),
                (clamped[0], clamped[3]),
            ];
            for (q, (x, y)) in shadow_quad.iter_mut().zip(corners) {
                let w = inv_light * Vector4::new(f64::from(x), f64::from(y), 0.5, 1.0);
                let g = w.xyz() / w.w - light * (w.z / w.w / light.z);
                *q = [g.x as f32, g.y as f32, 0.0, 1.0];
            }
        }
        let uniforms = FrameUniform {
            view_proj: to_f32(&view_proj),
            inv_view_proj: to_f32(&inv),
            light_view_proj: to_f32(&light_view_proj),
            eye: [eye[0] as f32, eye[1] as f32, eye[2] as f32, 1.0],
            light_dir: [light.x as f32, light.y as f32, light.z as f32, 0.0],
            sky: [s[0], s[1], s[2], 1.0],
            params: [GROUND_HALF_EXTENT_M, AMBIENT, 0.0, 0.0],
            shadow: [
                1.0 / SHADOW_MAP_SIZE as f32,
                (SHADOW_NORMAL_OFFSET_TEXELS * texel_m) as f32,
                (SHADOW_DEPTH_BIAS_M / light_depth_m) as f32,
                0.0,
            ],
            shadow_rect: rect,
            shadow_quad,
        };

        // Instances: opaque ones grouped by mesh, then blended ones from far to near.
        let mut opaque: Vec<&Object> = scene.objects.iter().filter(|o| o.rgba[3] >= 1.0).collect();
        opaque.sort_by_key(|o| o.mesh.0);
        let mut blended: Vec<(f64, &Object)> = scene
            .objects
            .iter()
            .filter(|o| o.rgba[3] < 1.0 && o.rgba[3] > 0.0)
            .map(|o| {
                (
                    (view * Vector4::new(o.position_m[0], o.position_m[1], o.position_m[2], 1.0)).z,
                    o,
                )
            })
            .collect();
        // View-space z is negative in front of the camera: most negative = farthest first.
        blended.sort_by(|a, b| a.0.total_cmp(&b.0));
        let instances: Vec<Instance> = opaque
            .iter()
            .copied()
            .chain(blended.iter().map(|(_, o)| *o))
            .map(instance)
            .collect();
        let mut draws: Vec<(usize, u32, u32, bool)> = Vec::new(); // mesh, first, count, blended
        for (i, o) in opaque.iter().enumerate() {
            match draws.last_mut() {
                Some(d) if d.0 == o.mesh.0 => d.2 += 1,
                _ => draws.push((o.mesh.0, i as u32, 1, false)),
            }
        }
        for (k, (_, o)) in blended.iter().enumerate() {
            draws.push((o.mesh.0, (opaque.len() + k) as u32, 1, true));
        }
        let lines = line_vertices(&scene.lines, &view, &proj, camera.near_m, self.width, self.height);

        let scope = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        self.queue
            .write_buffer(&self.frame_buffer, 0, bytemuck::bytes_of(&uniforms));
        self.instances
            .write(&self.device, &self.queue, bytemuck::cast_slice(&instances));
        self.line_vertices
            .write(&self.device, &self.queue, bytemuck::cast_slice(&lines));

        let mut encoder = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("frame") });
        if has_casters {
            // Depth of the opaque objects seen from the sun.
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("shadow map"),
                color_attachments: &[],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &self.shadow_view,
                    depth_ops: Some(wgpu::Operations {
                        load: wgpu::LoadOp::Clear(1.0),
                        store: wgpu::StoreOp::Store,
                    }),
                    stencil_ops: None,
                }),
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_bind_group(0, &self.bind_group, &[]);
            pass.set_pipeline(&self.shadow_pipeline);
            pass.set_vertex_buffer(1, self.instances.buffer.slice(..));
            for &(mesh, first, count, blend) in &draws {
                let m = &self.meshes[mesh];
                if blend || m.index_count == 0 {
                    continue;
                }
                pass.set_vertex_buffer(0, m.vertices.slice(..));
                pass.set_index_buffer(m.indices.slice(..), wgpu::IndexFormat::Uint32);
                pass.draw_indexed(0..m.index_count, 0, first..first + count);
            }
        }
        {
            let (view, resolve_target) = match &self.msaa_view {
                Some(msaa) => (msaa, Some(&self.resolve_view)),
                None => (&self.resolve_view, None),
            };
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("scene"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view,
                    depth_slice: None,
                    resolve_target,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color {
                            r: f64::from(s[0]),
                            g: f64::from(s[1]),
                            b: f64::from(s[2]),
                            a: 1.0,
                        }),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &self.depth_view,
                    depth_ops: Some(wgpu::Operations {
                        load: wgpu::LoadOp::Clear(1.0),
                        store: wgpu::StoreOp::Discard,
                    }),
                    stencil_ops: None,
                }),
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_bind_group(0, &self.bind_group, &[]);
            pass.set_bind_group(1, &self.shadow_bind_group, &[]);
            pass.set_pipeline(&self.sky_pipeline);
            pass.draw(0..3, 0..1);
            pass.set_pipeline(&self.ground_pipeline);
            pass.draw(0..6, 0..1);
            if has_casters {
                pass.set_pipeline(&self.ground_shadow_pipeline);
                pass.draw(0..6, 0..1);
            }
            let mut current_blend = None;
            for &(mesh, first, count, blend) in &draws {
                let m = &self.meshes[mesh];
                if m.index_count == 0 {
                    continue;
                }
                if current_blend != Some(blend) {
                    pass.set_pipeline(if blend {
                        &self.blend_pipeline
                    } else {
                        &self.opaque_pipeline
                    });
                    pass.set_vertex_buffer(1, self.instances.buffer.slice(..));
                    current_blend = Some(blend);
                }
                pass.set_vertex_buffer(0, m.vertices.slice(..));
                pass.set_index_buffer(m.indices.slice(..), wgpu::IndexFormat::Uint32);
                pass.draw_indexed(0..m.index_count, 0, first..first + count);
            }
            if !lines.is_empty() {
                pass.set_pipeline(&self.line_pipeline);
                pass.set_vertex_buffer(0, self.line_vertices.buffer.slice(..));
                pass.draw(0..lines.len() as u32, 0..1);
            }
        }
        encoder.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture: &self.resolve_texture,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &self.readback,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(self.padded_row_bytes),
                    rows_per_image: Some(self.height),
                },
            },
            wgpu::Extent3d {
                width: self.width,
                height: self.height,
                depth_or_array_layers: 1,
            },
        );
        self.queue.submit([encoder.finish()]);
        self.check(scope, "rendering")?;

        let mut image = self.read_back()?;
        font::draw_overlay(&mut image, &scene.overlay);
        Ok(image)
    }

    /// Maps the readback buffer and strips the row padding.
    fn read_back(&self) -> Result<image::RgbaImage, RenderError> {
        let context = "reading the image back";
        let (sender, receiver) = std::sync::mpsc::channel();
        self.readback.map_async(wgpu::MapMode::Read, .., move |r| {
            let _ = sender.send(r);
        });
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| RenderError::Gpu {
                context,
                message: e.to_string(),
            })?;
        receiver
            .recv()
            .map_err(|e| RenderError::Gpu {
                context,
                message: e.to_string(),
            })?
            .map_err(|e| RenderError::Gpu {
                context,
                message: e.to_string(),
            })?;
        let row = 4 * self.width as usize;
        let mut pixels = Vec::with_capacity(row * self.height as usize);
        {
            let mapped = self.readback.get_mapped_range(..).map_err(|e| RenderError::Gpu {
                context,
                message: e.to_string(),
            })?;
            for chunk in mapped.chunks(self.padded_row_bytes as usize).take(self.height as usize) {
                pixels.extend_from_slice(&chunk[..row]);
            }
        }
        self.readback.unmap();
        self.take_async_error(context)?;
        image::RgbaImage::from_raw(self.width, self.height, pixels).ok_or(RenderError::Gpu {
            context,
            message: "short readback".into(),
        })
    }
}

/// Column-major f32 copy of a matrix.
fn to_f32(m: &Matrix4<f64>) -> [f32; 16] {
    let mut out = [0.0; 16];
    for (o, v) in out.iter_mut().zip(m.as_slice()) {
        *o = *v as f32;
    }
    out
}

/// The sun's view-projection matrix for the shadow map (orthographic, wgpu depth range), and
/// the depth range it spans along the sun's rays, m.
///
/// The map covers a square of 2 [`SHADOW_HALF_EXTENT_M`] across the rays, centred on the point
/// where the shadow of `target_m` falls on the ground (so both the target and its shadow are
/// covered), snapped to whole texels so that shadow edges do not shimmer as the camera moves.
/// Its depth range reaches from above every object (`objects`: centre and bounding radius, m)
/// to below the ground.
fn light_view_proj(
    light: &Vector3<f64>,
    target_m: [f64; 3],
    objects: impl Iterator<Item = ([f64; 3], f64)>,
) -> (Matrix4<f64>, f64) {
    let target = Vector3::from(target_m).map(|v| if v.is_finite() { v } else { 0.0 });
    let centre = if target.z > 0.0 {
        target - light * (target.z / light.z)
    } else {
        target
    };
    // Orientation of the sun's view (looking along -light); up is any axis not along it.
    let up = if light.z.abs() < 0.99 {
        Vector3::z()
    } else {
        Vector3::y()
    };
    let rotation = Matrix4::look_at_rh(&Point3::origin(), &Point3::from(-light), &up);
    let r = rotation.fixed_view::<3, 3>(0, 0).into_owned();
    let texel = 2.0 * SHADOW_HALF_EXTENT_M / f64::from(SHADOW_MAP_SIZE);
    let mut c = r * centre;
    c.x = (c.x / texel).round() * texel;
    c.y = (c.y / texel).round() * texel;
    let centre = r.transpose() * c;
    // Depth: from above every object (bounding sphere) to below the ground anywhere in the map.
    let margin = 1.0;
    let mut above = SHADOW_HALF_EXTENT_M + margin;
    for (position, radius) in objects {
        let p = Vector3::from(position);
        let d = (p - centre).dot(light) + radius + margin;
        if d.is_finite() && d > above {
            above = d;
        }
    }
    let below = 2.0 * SHADOW_HALF_EXTENT_M + margin;
    let eye = Point3::from(centre + light * above);
    let view = Matrix4::look_at_rh(&eye, &Point3::from(centre), &up);
    let (h, depth) = (SHADOW_HALF_EXTENT_M, above + below);
    #[rustfmt::skip]
    let proj = Matrix4::new(
        1.0 / h, 0.0, 0.0, 0.0,
        0.0, 1.0 / h, 0.0, 0.0,
        0.0, 0.0, -1.0 / depth, 0.0,
        0.0, 0.0, 0.0, 1.0,
    );
    (proj * view, depth)
}

/// The instance data of an object.
fn instance(o: &Object) -> Instance {
    let [w, x, y, z] = o.rotation_wxyz;
    let q = Quaternion::new(w, x, y, z);
    let r = if q.norm() > 0.0 && q.norm().is_finite() {
        UnitQuaternion::from_quaternion(q).to_rotation_matrix().into_inner()
    } else {
        Matrix3::identity()
    };
    let s = Vector3::from(o.scale);
    let rs = r * Matrix3::from_diagonal(&s);
    let inv_s = s.map(|v| if v.abs() > 1e-12 { 1.0 / v } else { 0.0 });
    let normal = r * Matrix3::from_diagonal(&inv_s);
    let p = o.position_m;
    let col = |m: &Matrix3<f64>, c: usize, w: f32| [m[(0, c)] as f32, m[(1, c)] as f32, m[(2, c)] as f32, w];
    Instance {
        model: [
            col(&rs, 0, 0.0),
            col(&rs, 1, 0.0),
            col(&rs, 2, 0.0),
            [p[0] as f32, p[1] as f32, p[2] as f32, 1.0],
        ],
        normal: [col(&normal, 0, 0.0), col(&normal, 1, 0.0), col(&normal, 2, 0.0)],
        colour: o.rgba,
    }
}

/// Expands the polylines into screen-space quads (two triangles per segment, extended by half
/// the width at both ends so that joints close), clipped to the near plane.
fn line_vertices(
    lines: &[Polyline],
    view: &Matrix4<f64>,
    proj: &Matrix4<f64>,
    near: f64,
    width: u32,
    height: u32,
) -> Vec<LineVertex> {
    let (w, h) = (f64::from(width), f64::from(height));
    let mut out = Vec::new();
    for line in lines {
        let half = f64::from(line.width_px.max(0.0)) / 2.0;
        if half.is_nan() || half <= 0.0 {
            continue;
        }
        for seg in line.points_m.windows(2) {
            let to_view = |p: [f64; 3]| view * Vector4::new(p[0], p[1], p[2], 1.0);
            let (mut a, mut b) = (to_view(seg[0]), to_view(seg[1]));
            // Clip to z <= -near (in front of the near plane).
            let limit = -near;
            if a.z > limit && b.z > limit {
                continue;
            }
            if a.z > limit || b.z > limit {
                let t = (limit - a.z) / (b.z - a.z);
                let c = a + (b - a) * t;
                if a.z > limit { a = c } else { b = c }
            }
            let (ca, cb) = (proj * a, proj * b);
            let pa = nalgebra::Vector2::new(ca.x / ca.w * w / 2.0, ca.y / ca.w * h / 2.0);
            let pb = nalgebra::Vector2::new(cb.x / cb.w * w / 2.0, cb.y / cb.w * h / 2.0);
            let d = pb - pa;
            let len = d.norm();
            let dir = if len > 1e-9 {
                d / len
            } else {
                nalgebra::Vector2::new(1.0, 0.0)
            };
            let along = dir * half;
            let across = nalgebra::Vector2::new(-dir.y, dir.x) * half;
            // Pixel offsets to clip offsets (scaled by w for perspective-correct depth).
            let corner = |c: &Vector4<f64>, off: nalgebra::Vector2<f64>| LineVertex {
                clip: [
                    (c.x + off.x * 2.0 / w * c.w) as f32,
                    (c.y + off.y * 2.0 / h * c.w) as f32,
                    c.z as f32,
                    c.w as f32,
                ],
                colour: line.rgba,
            };
            let v0 = corner(&ca, -along - across);
            let v1 = corner(&ca, -along + across);
            let v2 = corner(&cb, along + across);
            let v3 = corner(&cb, along - across);
            out.extend_from_slice(&[v0, v1, v2, v0, v2, v3]);
        }
    }
    out
}

struct Pipelines {
    layout: wgpu::BindGroupLayout,
    shadow_layout: wgpu::BindGroupLayout,
    shadow: wgpu::RenderPipeline,
    sky: wgpu::RenderPipeline,
    ground: wgpu::RenderPipeline,
    ground_shadow: wgpu::RenderPipeline,
    opaque: wgpu::RenderPipeline,
    blend: wgpu::RenderPipeline,
    line: wgpu::RenderPipeline,
}

impl Pipelines {
    fn new(device: &wgpu::Device, samples: u32) -> Self {
        let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("scene.wgsl"),
            source: wgpu::ShaderSource::Wgsl(include_str!("scene.wgsl").into()),
        });
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("frame"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            }],
        });
        // The shadow map is sampled in the scene pass only (group 1); the shadow pass, which
        // writes it, uses group 0 alone.
        let shadow_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("shadow map"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Depth,
                        view_dimension: wgpu::TextureViewDimension::D2,
                        multisampled: false,
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 1,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Comparison),
                    count: None,
                },
            ],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("scene"),
            bind_group_layouts: &[Some(&layout), Some(&shadow_layout)],
            immediate_size: 0,
        });
        let shadow_pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("shadow"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let mesh_buffers = [
            Some(wgpu::VertexBufferLayout {
                array_stride: std::mem::size_of::<mesh::Vertex>() as u64,
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes: &wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3],
            }),
            Some(wgpu::VertexBufferLayout {
                array_stride: std::mem::size_of::<Instance>() as u64,
                step_mode: wgpu::VertexStepMode::Instance,
                attributes: &wgpu::vertex_attr_array![
                    2 => Float32x4, 3 => Float32x4, 4 => Float32x4, 5 => Float32x4,
                    6 => Float32x4, 7 => Float32x4, 8 => Float32x4, 9 => Float32x4
                ],
            }),
        ];
        let line_buffers = [Some(wgpu::VertexBufferLayout {
            array_stride: std::mem::size_of::<LineVertex>() as u64,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &wgpu::vertex_attr_array![0 => Float32x4, 1 => Float32x4],
        })];
        let make = |label: &str,
                    vs: &str,
                    fs: &str,
                    buffers: &[Option<wgpu::VertexBufferLayout>],
                    depth_write: bool,
                    depth_compare: wgpu::CompareFunction,
                    blend: bool| {
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(label),
                layout: Some(&pipeline_layout),
                vertex: wgpu::VertexState {
                    module: &shader,
                    entry_point: Some(vs),
                    compilation_options: Default::default(),
                    buffers,
                },
                primitive: wgpu::PrimitiveState {
                    topology: wgpu::PrimitiveTopology::TriangleList,
                    cull_mode: None,
                    ..Default::default()
                },
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: DEPTH_FORMAT,
                    depth_write_enabled: Some(depth_write),
                    depth_compare: Some(depth_compare),
                    stencil: Default::default(),
                    bias: Default::default(),
                }),
                multisample: wgpu::MultisampleState {
                    count: samples,
                    ..Default::default()
                },
                fragment: Some(wgpu::FragmentState {
                    module: &shader,
                    entry_point: Some(fs),
                    compilation_options: Default::default(),
                    targets: &[Some(wgpu::ColorTargetState {
                        format: COLOR_FORMAT,
                        blend: blend.then_some(wgpu::BlendState::ALPHA_BLENDING),
                        write_mask: wgpu::ColorWrites::ALL,
                    })],
                }),
                multiview_mask: None,
                cache: None,
            })
        };
        let shadow = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("shadow map"),
            layout: Some(&shadow_pipeline_layout),
            vertex: wgpu::VertexState {
                module: &shader,
                entry_point: Some("vs_shadow"),
                compilation_options: Default::default(),
                buffers: &mesh_buffers,
            },
            primitive: wgpu::PrimitiveState {
                topology: wgpu::PrimitiveTopology::TriangleList,
                cull_mode: None,
                ..Default::default()
            },
            depth_stencil: Some(wgpu::DepthStencilState {
                format: DEPTH_FORMAT,
                depth_write_enabled: Some(true),
                depth_compare: Some(wgpu::CompareFunction::Less),
                stencil: Default::default(),
                bias: wgpu::DepthBiasState {
                    constant: 0,
                    slope_scale: 1.5,
                    clamp: 0.0,
                },
            }),
            multisample: Default::default(),
            fragment: None,
            multiview_mask: None,
            cache: None,
        });
        use wgpu::CompareFunction::{Always, Less, LessEqual};
        Self {
            shadow,
            shadow_layout,
            sky: make("sky", "vs_sky", "fs_sky", &[], false, Always, false),
            ground: make("ground", "vs_ground", "fs_ground", &[], true, Less, false),
            ground_shadow: make(
                "ground shadows",
                "vs_ground_shadow",
                "fs_ground_shadow",
                &[],
                false,
                Always,
                false,
            ),
            opaque: make("opaque meshes", "vs_mesh", "fs_mesh", &mesh_buffers, true, Less, false),
            blend: make("blended meshes", "vs_mesh", "fs_mesh", &mesh_buffers, false, Less, true),
            line: make("lines", "vs_line", "fs_line", &line_buffers, false, LessEqual, true),
            layout,
        }
    }
}

/// Frames per second of [`Renderer::render`] (render and readback) measured by
/// [`bench_frames`].
#[derive(Debug, Clone)]
pub struct BenchResult {
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// Frames timed (after one warm-up frame).
    pub frames: u32,
    /// Frames per second.
    pub fps: f64,
    /// [`Renderer::adapter_info`].
    pub adapter: String,
}

/// Renders `frames` frames (after one untimed warm-up frame) of a scene of 25 objects (four
/// quadrotors of five parts each, five obstacles), a trail and an overlay, at `width` x
/// `height`, and reports the frame rate of render + readback.
/// Shadows are on ([`Renderer::set_shadows`]).
pub fn bench_frames(width: u32, height: u32, frames: u32, allow_gpu: bool) -> Result<BenchResult, RenderError> {
    bench_frames_with(width, height, frames, allow_gpu, true)
}

/// [`bench_frames`] with shadows on or off.
fn bench_frames_with(
    width: u32,
    height: u32,
    frames: u32,
    allow_gpu: bool,
    shadows: bool,
) -> Result<BenchResult, RenderError> {
    let mut renderer = Renderer::new(width, height, allow_gpu)?;
    renderer.set_shadows(shadows);
    let mut scene = bench_scene(&mut renderer);
    renderer.render(&scene)?;
    let start = Instant::now();
    for i in 0..frames {
        scene.camera.eye_m[0] = 6.0 + 0.01 * f64::from(i);
        scene.overlay[0] = format!("frame {i}");
        renderer.render(&scene)?;
    }
    let seconds = start.elapsed().as_secs_f64();
    Ok(BenchResult {
        width,
        height,
        frames,
        fps: f64::from(frames) / seconds,
        adapter: renderer.adapter_info(),
    })
}

/// The 25-object scene of [`bench_frames`].
fn bench_scene(renderer: &mut Renderer) -> Scene {
    let cube = renderer.add_mesh(MeshSource::UnitBox);
    let cylinder = renderer.add_mesh(MeshSource::UnitCylinder);
    let sphere = renderer.add_mesh(MeshSource::UnitSphere);
    let disc = renderer.add_mesh(MeshSource::Disc);
    let mut objects = Vec::new();
    for k in 0..4 {
        let centre = [f64::from(k) * 1.5 - 2.0, 0.5 * f64::from(k), 1.0 + 0.3 * f64::from(k)];
        let mut body = Object::new(cube, centre, [0.2, 0.2, 0.25, 1.0]);
        body.scale = [0.3, 0.3, 0.08];
        objects.push(body);
        for (dx, dy) in [(0.2, 0.2), (0.2, -0.2), (-0.2, -0.2), (-0.2, 0.2)] {
            let mut rotor = Object::new(
                disc,
                [centre[0] + dx, centre[1] + dy, centre[2] + 0.06],
                [0.8, 0.8, 0.85, 0.5],
            );
            rotor.scale = [0.12, 0.12, 1.0];
            objects.push(rotor);
        }
    }
    for k in 0..5 {
        let mut pillar = Object::new(cylinder, [-4.0 + 2.0 * f64::from(k), 4.0, 1.5], [0.7, 0.5, 0.3, 1.0]);
        pillar.scale = [0.3, 0.3, 3.0];
        objects.push(pillar);
    }
    objects.truncate(24);
    objects.push(Object {
        scale: [0.3; 3],
        ..Object::new(sphere, [2.0, -2.0, 0.3], [0.2, 0.4, 0.9, 1.0])
    });
    let trail = (0..200).map(|i| {
        let t = f64::from(i) * 0.05;
        [3.0 * t.cos(), 3.0 * t.sin(), 1.0 + 0.1 * t]
    });
    Scene {
        camera: Camera::looking_at([6.0, -8.0, 4.0], [0.0, 0.0, 1.0]),
        objects,
        lines: vec![Polyline {
            points_m: trail.collect(),
            rgba: [1.0, 0.8, 0.1, 1.0],
            width_px: 2.0,
        }],
        overlay: vec!["frame 0".into(), "t = 0.000 s".into(), "bench scene".into()],
        sky_rgb: [0.45, 0.65, 0.9],
    }
}
