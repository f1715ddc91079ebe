//! The pipelines of `sensor.wgsl` (meshes and ground into three targets) and the Rust mirrors
//! of its uniform and instance types.

use crate::pipelines::{INSTANCE_ATTRIBUTES, Instance, MESH_VERTEX_LAYOUT, TrianglePipeline};

/// Colour target format.
pub(super) const COLOUR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;
/// Optical-axis depth target format, m.
pub(super) const DEPTH_M_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::R32Float;
/// Segmentation label target format.
pub(super) const LABEL_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::R16Uint;
/// Depth-test buffer format (reversed depth: 1 near, 0 far).
pub(super) const DEPTH_TEST_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// Per-camera uniforms, matching `Cam` in `sensor.wgsl` (one entry per camera, at a dynamic
/// offset).
#[repr(C)]
#[derive(Debug, Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub(super) struct CameraUniform {
    pub(super) view_proj: [f32; 16],
    pub(super) eye: [f32; 4],
    /// Unit optical axis, world frame.
    pub(super) forward: [f32; 4],
    /// Unit vector towards the sun.
    pub(super) light_dir: [f32; 4],
    /// Ground colour, and the ambient share in w.
    pub(super) ground_rgb: [f32; 4],
    /// Centre x, y of the ground square, its half side, m.
    pub(super) ground: [f32; 4],
    /// x: the camera's vehicle + 1 (0: none), y: the ground's label.
    pub(super) ids: [u32; 4],
}

/// Per-object instance data: the scene renderer's [`Instance`] (locations 2..=9), then the
/// label and the owner + 1 (0: none) at location 10.
#[repr(C)]
#[derive(Debug, Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub(super) struct SensorInstance {
    pub(super) base: Instance,
    pub(super) ids: [u32; 2],
}

/// The sensor pipelines and their bind group layout.
pub(super) struct SensorPipelines {
    /// Group 0: the camera uniforms, at a dynamic offset.
    pub(super) layout: wgpu::BindGroupLayout,
    pub(super) mesh: wgpu::RenderPipeline,
    pub(super) ground: wgpu::RenderPipeline,
}

impl SensorPipelines {
    pub(super) fn new(device: &wgpu::Device) -> Self {
        let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("sensor.wgsl"),
            source: wgpu::ShaderSource::Wgsl(
                concat!(include_str!("../shared.wgsl"), include_str!("sensor.wgsl")).into(),
            ),
        });
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("sensor camera"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: true,
                    min_binding_size: wgpu::BufferSize::new(std::mem::size_of::<CameraUniform>() as u64),
                },
                count: None,
            }],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("sensor"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let mut instance_attributes = INSTANCE_ATTRIBUTES.to_vec();
        instance_attributes.push(wgpu::VertexAttribute {
            format: wgpu::VertexFormat::Uint32x2,
            offset: std::mem::size_of::<Instance>() as u64,
            shader_location: 10,
        });
        let mesh_buffers = [
            Some(MESH_VERTEX_LAYOUT),
            Some(wgpu::VertexBufferLayout {
                array_stride: std::mem::size_of::<SensorInstance>() as u64,
                step_mode: wgpu::VertexStepMode::Instance,
                attributes: &instance_attributes,
            }),
        ];
        let targets = [COLOUR_FORMAT, DEPTH_M_FORMAT, LABEL_FORMAT].map(|format| {
            Some(wgpu::ColorTargetState {
                format,
                blend: None,
                write_mask: wgpu::ColorWrites::ALL,
            })
        });
        let make = |label: &str, vs: &str, fs: &str, buffers: &[Option<wgpu::VertexBufferLayout>]| {
            TrianglePipeline {
                label,
                layout: &pipeline_layout,
                shader: &shader,
                vs,
                fs,
                buffers,
                depth: wgpu::DepthStencilState {
                    format: DEPTH_TEST_FORMAT,
                    depth_write_enabled: Some(true),
                    depth_compare: Some(wgpu::CompareFunction::Greater),
                    stencil: Default::default(),
                    bias: Default::default(),
                },
                samples: 1,
                targets: &targets,
            }
            .create(device)
        };
        Self {
            mesh: make("sensor meshes", "vs_mesh", "fs_mesh", &mesh_buffers),
            ground: make("sensor ground", "vs_ground", "fs_ground", &[]),
            layout,
        }
    }
}
