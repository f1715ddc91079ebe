//! [`SensorRenderer`]: checks a call, uploads its cameras and instances, records one pass a
//! camera and the copy of every layer, submits once and reads back once.

use nalgebra::Vector3;

use super::pipeline::{CameraUniform, SensorInstance, SensorPipelines};
use super::targets::LayeredTargets;
use super::{SensorCamera, SensorFrame, SensorScene};
use crate::device::{self, Gpu};
use crate::frame::{self, AMBIENT, DrawBatch};
use crate::mesh::GpuMesh;
use crate::shadow::LIGHT_DIR;
use crate::targets::{self as shared, DynBuffer};
use crate::{MeshId, MeshSource, RenderError};

/// Offscreen renderer of onboard cameras of one image size (see [`crate::sensor`]): colour,
/// optical-axis depth and segmentation of many cameras per call, on a software adapter by
/// default.
pub struct SensorRenderer {
    gpu: Gpu,
    pipelines: SensorPipelines,
    /// Grown to the most cameras a call has had.
    targets: LayeredTargets,
    instances: DynBuffer,
    meshes: Vec<GpuMesh>,
}

impl std::fmt::Debug for SensorRenderer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SensorRenderer")
            .field("width", &self.targets.width)
            .field("height", &self.targets.height)
            .field("layers", &self.targets.layers)
            .field("adapter", &self.adapter_info())
            .field("meshes", &self.meshes.len())
            .finish_non_exhaustive()
    }
}

impl SensorRenderer {
    /// A renderer of `width` x `height` camera images. `allow_gpu` as in
    /// [`crate::Renderer::new`] (`false`: software adapter only, the same images everywhere).
    ///
    /// # Errors
    ///
    /// [`RenderError::InvalidSize`] for a zero side or one beyond the device's limit;
    /// [`RenderError::NoAdapter`], [`RenderError::Device`], [`RenderError::Gpu`] when no
    /// device can be opened.
    pub fn new(width: u32, height: u32, allow_gpu: bool) -> Result<Self, RenderError> {
        let gpu = Gpu::open(width, height, allow_gpu, 1)?;
        let scopes = gpu.scopes();
        let device = &gpu.device;
        let pipelines = SensorPipelines::new(device);
        let targets = LayeredTargets::new(device, &pipelines.layout, width, height, 1);
        let instances = DynBuffer::new(device, "sensor instances", wgpu::BufferUsages::VERTEX);
        gpu.check(scopes, "creating the sensor pipelines and targets")?;
        Ok(Self {
            gpu,
            pipelines,
            targets,
            instances,
            meshes: Vec::new(),
        })
    }

    /// The adapter in use: name, backend and device type.
    pub fn adapter_info(&self) -> String {
        device::describe(&self.gpu.info)
    }

    /// Image size in pixels (width, height).
    pub fn size(&self) -> (u32, u32) {
        (self.targets.width, self.targets.height)
    }

    /// Uploads a mesh once; [`super::SensorObject`]s then refer to it by the returned id
    /// (valid with this renderer only).
    pub fn add_mesh(&mut self, source: MeshSource) -> MeshId {
        self.meshes.push(GpuMesh::upload(&self.gpu.device, &source));
        MeshId(self.meshes.len() - 1)
    }

    /// Renders `scene` from every camera of `cameras` (one submission, one readback) and
    /// returns their frames in order (none for no cameras).
    ///
    /// # Errors
    ///
    /// [`RenderError::InvalidSensorCamera`] naming the camera and the field (size other than
    /// the renderer's, field of view outside (0, pi), bad clipping distances, non-finite
    /// pose, zero rotation); [`RenderError::InvalidSensorObject`], [`RenderError::UnknownMesh`]
    /// for a bad object; [`RenderError::TooManyCameras`] beyond the device's texture layers;
    /// [`RenderError::Gpu`] if the device failed.
    pub fn render(&mut self, scene: &SensorScene, cameras: &[SensorCamera]) -> Result<Vec<SensorFrame>, RenderError> {
        let mut frames = Vec::new();
        self.render_into(scene, cameras, &mut frames)?;
        Ok(frames)
    }

    /// [`SensorRenderer::render`] into `frames` (resized to one a camera; their buffers are
    /// reused from call to call).
    pub fn render_into(
        &mut self,
        scene: &SensorScene,
        cameras: &[SensorCamera],
        frames: &mut Vec<SensorFrame>,
    ) -> Result<(), RenderError> {
        self.check(scene, cameras)?;
        frames.resize_with(cameras.len(), SensorFrame::default);
        if cameras.is_empty() {
            return Ok(());
        }
        self.gpu.take_async_error("rendering sensors")?;
        let count = cameras.len() as u32;
        if count > self.targets.layers {
            let (width, height) = self.size();
            let scopes = self.gpu.scopes();
            self.targets = LayeredTargets::new(&self.gpu.device, &self.pipelines.layout, width, height, count);
            self.gpu.check(scopes, "growing the sensor targets")?;
        }
        let mut objects: Vec<_> = scene.objects.iter().collect();
        objects.sort_by_key(|o| o.object.mesh.0);
        let instances: Vec<SensorInstance> = objects
            .iter()
            .map(|o| SensorInstance {
                base: frame::instance(&o.object),
                ids: [u32::from(o.label), o.owner.map_or(0, |k| u32::from(k) + 1)],
            })
            .collect();
        let draws = frame::mesh_runs(objects.iter().map(|o| o.object.mesh.0));
        let stride = self.targets.uniform_stride as usize;
        let mut uniforms = vec![0u8; stride * cameras.len()];
        for (k, camera) in cameras.iter().enumerate() {
            let u = camera_uniform(camera, scene);
            uniforms[k * stride..][..std::mem::size_of::<CameraUniform>()].copy_from_slice(bytemuck::bytes_of(&u));
        }

        let scopes = self.gpu.scopes();
        let (device, queue) = (&self.gpu.device, &self.gpu.queue);
        queue.write_buffer(&self.targets.uniforms, 0, &uniforms);
        self.instances.write(device, queue, bytemuck::cast_slice(&instances));
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("sensors") });
        for k in 0..cameras.len() {
            self.encode_camera(&mut encoder, k, scene, &draws);
        }
        self.targets.copy_to_readback(&mut encoder, count);
        let submission = queue.submit([encoder.finish()]);
        let mapped = shared::map_for_read(&self.targets.readback);
        self.gpu.check(scopes, "rendering sensors")?;
        shared::wait_mapped(device, submission, &mapped)?;
        self.targets.read_frames(frames)?;
        self.gpu.take_async_error(shared::READBACK)
    }

    /// Checks the cameras and the objects of a call.
    fn check(&self, scene: &SensorScene, cameras: &[SensorCamera]) -> Result<(), RenderError> {
        for (index, camera) in cameras.iter().enumerate() {
            camera.check(index, self.size())?;
        }
        let max = self.gpu.device.limits().max_texture_array_layers;
        if cameras.len() > max as usize {
            return Err(RenderError::TooManyCameras {
                count: cameras.len(),
                max,
            });
        }
        for (index, o) in scene.objects.iter().enumerate() {
            let o = &o.object;
            if o.mesh.0 >= self.meshes.len() {
                return Err(RenderError::UnknownMesh { index, mesh: o.mesh });
            }
            let field = if !o.position_m.iter().all(|v| v.is_finite()) {
                Some("position_m")
            } else if !o.rotation_wxyz.iter().all(|v| v.is_finite()) {
                Some("rotation_wxyz")
            } else if !o.scale.iter().all(|v| v.is_finite()) {
                Some("scale")
            } else if !o.rgba.iter().all(|v| v.is_finite()) {
                Some("rgba")
            } else {
                None
            };
            if let Some(field) = field {
                return Err(RenderError::InvalidSensorObject { index, field });
            }
        }
        Ok(())
    }

    /// Records camera `k`'s pass into its layer: the meshes, then the ground.
    fn encode_camera(&self, encoder: &mut wgpu::CommandEncoder, k: usize, scene: &SensorScene, draws: &[DrawBatch]) {
        let s = scene.sky_rgb;
        let [colour, depth_m, label] = self.targets.layer_views(k);
        let attachment = |view, clear| {
            Some(wgpu::RenderPassColorAttachment {
                view,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(clear),
                    store: wgpu::StoreOp::Store,
                },
            })
        };
        let sky = wgpu::Color {
            r: f64::from(s[0]),
            g: f64::from(s[1]),
            b: f64::from(s[2]),
            a: 1.0,
        };
        let far = wgpu::Color {
            r: f64::INFINITY,
            ..wgpu::Color::TRANSPARENT
        };
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("sensor camera"),
            color_attachments: &[
                attachment(colour, sky),
                attachment(depth_m, far),
                attachment(label, wgpu::Color::TRANSPARENT),
            ],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &self.targets.depth_test,
                depth_ops: Some(wgpu::Operations {
                    // Reversed depth: 0 is the far plane.
                    load: wgpu::LoadOp::Clear(0.0),
                    store: wgpu::StoreOp::Discard,
                }),
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        let offset = k as u32 * self.targets.uniform_stride;
        pass.set_bind_group(0, &self.targets.bind_group, &[offset]);
        pass.set_pipeline(&self.pipelines.mesh);
        pass.set_vertex_buffer(1, self.instances.buffer.slice(..));
        for d in draws {
            let m = &self.meshes[d.mesh];
            if m.index_count > 0 {
                frame::draw_batch(&mut pass, m, d);
            }
        }
        if scene.ground.is_some() {
            pass.set_pipeline(&self.pipelines.ground);
            pass.draw(0..6, 0..1);
        }
    }
}

/// The uniforms of `camera` (checked) for `scene`.
fn camera_uniform(camera: &SensorCamera, scene: &SensorScene) -> CameraUniform {
    let f32s = |v: Vector3<f64>, w: f32| [v.x as f32, v.y as f32, v.z as f32, w];
    let eye = Vector3::from(camera.eye_m);
    let (ground_rgb, ground_label) = scene.ground.map_or(([0.0; 3], 0), |g| (g.rgb, g.label));
    let [r, g, b] = ground_rgb;
    CameraUniform {
        view_proj: frame::to_f32(&camera.view_proj()),
        eye: f32s(eye, 1.0),
        forward: f32s(camera.forward(), 0.0),
        light_dir: f32s(Vector3::from(LIGHT_DIR).normalize(), 0.0),
        ground_rgb: [r, g, b, AMBIENT],
        // A square reaching the far distance in every direction from under the eye.
        ground: [eye.x as f32, eye.y as f32, camera.pinhole.far_m as f32, 0.0],
        ids: [
            camera.mounted_on.map_or(0, |k| u32::from(k) + 1),
            u32::from(ground_label),
            0,
            0,
        ],
    }
}
