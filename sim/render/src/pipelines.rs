//! The render pipelines of `scene.wgsl` and the Rust mirrors of its uniform and vertex types.

use super::mesh;

/// Colour format of the offscreen target.
pub(super) const COLOR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;
/// Depth format.
pub(super) const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// Uniforms, matching `Frame` in `scene.wgsl`.
#[repr(C)]
#[derive(Debug, Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub(super) struct FrameUniform {
    pub(super) view_proj: [f32; 16],
    pub(super) inv_view_proj: [f32; 16],
    pub(super) light_view_proj: [f32; 16],
    pub(super) eye: [f32; 4],
    pub(super) light_dir: [f32; 4],
    pub(super) sky: [f32; 4],
    pub(super) params: [f32; 4],
    pub(super) shadow: [f32; 4],
    pub(super) shadow_rect: [f32; 4],
    pub(super) shadow_quad: [[f32; 4]; 4],
}

/// Per-object instance data, matching locations 2..=9 of `MeshIn` in `scene.wgsl`.
#[repr(C)]
#[derive(Debug, Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub(super) struct Instance {
    pub(super) model: [[f32; 4]; 4],
    pub(super) normal: [[f32; 4]; 3],
    pub(super) colour: [f32; 4],
}

/// The vertex buffer of a mesh: locations 0 (position) and 1 (normal).
pub(super) const MESH_VERTEX_LAYOUT: wgpu::VertexBufferLayout<'static> = wgpu::VertexBufferLayout {
    array_stride: std::mem::size_of::<mesh::Vertex>() as u64,
    step_mode: wgpu::VertexStepMode::Vertex,
    attributes: &wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3],
};

/// The attributes of an [`Instance`]: locations 2..=9 (model matrix, normal matrix, colour).
pub(super) const INSTANCE_ATTRIBUTES: [wgpu::VertexAttribute; 8] = wgpu::vertex_attr_array![
    2 => Float32x4, 3 => Float32x4, 4 => Float32x4, 5 => Float32x4,
    6 => Float32x4, 7 => Float32x4, 8 => Float32x4, 9 => Float32x4
];

/// A line-quad vertex: clip position and colour.
#[repr(C)]
#[derive(Debug, Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub(super) struct LineVertex {
    pub(super) clip: [f32; 4],
    pub(super) colour: [f32; 4],
}

/// A triangle-list pipeline without culling, with a vertex and a fragment shader (what the
/// scene's and the sensors' pipelines have in common).
pub(super) struct TrianglePipeline<'a> {
    pub(super) label: &'a str,
    pub(super) layout: &'a wgpu::PipelineLayout,
    pub(super) shader: &'a wgpu::ShaderModule,
    pub(super) vs: &'a str,
    pub(super) fs: &'a str,
    pub(super) buffers: &'a [Option<wgpu::VertexBufferLayout<'a>>],
    pub(super) depth: wgpu::DepthStencilState,
    /// MSAA samples per pixel.
    pub(super) samples: u32,
    pub(super) targets: &'a [Option<wgpu::ColorTargetState>],
}

impl TrianglePipeline<'_> {
    pub(super) fn create(&self, device: &wgpu::Device) -> wgpu::RenderPipeline {
        device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some(self.label),
            layout: Some(self.layout),
            vertex: wgpu::VertexState {
                module: self.shader,
                entry_point: Some(self.vs),
                compilation_options: Default::default(),
                buffers: self.buffers,
            },
            primitive: wgpu::PrimitiveState {
                topology: wgpu::PrimitiveTopology::TriangleList,
                cull_mode: None,
                ..Default::default()
            },
            depth_stencil: Some(self.depth.clone()),
            multisample: wgpu::MultisampleState {
                count: self.samples,
                ..Default::default()
            },
            fragment: Some(wgpu::FragmentState {
                module: self.shader,
                entry_point: Some(self.fs),
                compilation_options: Default::default(),
                targets: self.targets,
            }),
            multiview_mask: None,
            cache: None,
        })
    }
}

/// Every pipeline of a renderer, and the bind group layouts they share.
///
/// The scene pass draws, in this order: the opaque meshes, the ground with shadows where they
/// can fall, the rest of the ground, the sky where nothing was drawn (depth still at the far
/// plane), the blended meshes and the lines. Opaque surfaces come first so that the
/// rasteriser's early depth test skips the ground and the sky behind them, and every visible
/// pixel is shaded about once. Meshes
/// have two fragment shaders: with the shadow-map lookup, and without it for frames that have
/// no shadows (a software rasteriser pays for a lookup in every fragment even when a branch
/// skips it).
pub(super) struct Pipelines {
    /// Group 0: the frame uniforms.
    pub(super) layout: wgpu::BindGroupLayout,
    /// Group 1 of the scene pass: the shadow map and its comparison sampler.
    pub(super) shadow_layout: wgpu::BindGroupLayout,
    /// Depth of the opaque meshes seen from the sun.
    pub(super) shadow: wgpu::RenderPipeline,
    pub(super) sky: wgpu::RenderPipeline,
    pub(super) ground: wgpu::RenderPipeline,
    /// The ground again where shadows can fall, with them.
    pub(super) ground_shadow: wgpu::RenderPipeline,
    /// Opaque and blended meshes with the shadow lookup.
    pub(super) opaque: wgpu::RenderPipeline,
    pub(super) blend: wgpu::RenderPipeline,
    /// Opaque and blended meshes without it.
    pub(super) opaque_unshadowed: wgpu::RenderPipeline,
    pub(super) blend_unshadowed: wgpu::RenderPipeline,
    pub(super) line: wgpu::RenderPipeline,
}

impl Pipelines {
    pub(super) fn new(device: &wgpu::Device, samples: u32) -> Self {
        let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("scene.wgsl"),
            source: wgpu::ShaderSource::Wgsl(concat!(include_str!("shared.wgsl"), include_str!("scene.wgsl")).into()),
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
            Some(MESH_VERTEX_LAYOUT),
            Some(wgpu::VertexBufferLayout {
                array_stride: std::mem::size_of::<Instance>() as u64,
                step_mode: wgpu::VertexStepMode::Instance,
                attributes: &INSTANCE_ATTRIBUTES,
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
                    blend: bool,
                    bias: wgpu::DepthBiasState| {
            TrianglePipeline {
                label,
                layout: &pipeline_layout,
                shader: &shader,
                vs,
                fs,
                buffers,
                depth: wgpu::DepthStencilState {
                    format: DEPTH_FORMAT,
                    depth_write_enabled: Some(depth_write),
                    depth_compare: Some(depth_compare),
                    stencil: Default::default(),
                    bias,
                },
                samples,
                targets: &[Some(wgpu::ColorTargetState {
                    format: COLOR_FORMAT,
                    blend: blend.then_some(wgpu::BlendState::ALPHA_BLENDING),
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }
            .create(device)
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
        use wgpu::CompareFunction::{Less, LessEqual};
        let none = wgpu::DepthBiasState::default();
        Self {
            shadow,
            shadow_layout,
            sky: make("sky", "vs_sky", "fs_sky", &[], false, LessEqual, false, none),
            ground: make("ground", "vs_ground", "fs_ground", &[], true, Less, false, none),
            // Drawn before the plain ground and pulled towards the camera by a few depth units,
            // so that the plain ground (the same plane, triangulated differently) fails the
            // depth test there and each ground pixel is shaded once.
            ground_shadow: make(
                "ground shadows",
                "vs_ground_shadow",
                "fs_ground_shadow",
                &[],
                true,
                Less,
                false,
                wgpu::DepthBiasState {
                    constant: -16,
                    slope_scale: -1.0,
                    clamp: 0.0,
                },
            ),
            opaque: make(
                "opaque meshes",
                "vs_mesh",
                "fs_mesh",
                &mesh_buffers,
                true,
                Less,
                false,
                none,
            ),
            blend: make(
                "blended meshes",
                "vs_mesh",
                "fs_mesh",
                &mesh_buffers,
                false,
                Less,
                true,
                none,
            ),
            opaque_unshadowed: make(
                "opaque meshes, no shadows",
                "vs_mesh",
                "fs_mesh_unshadowed",
                &mesh_buffers,
                true,
                Less,
                false,
                none,
            ),
            blend_unshadowed: make(
                "blended meshes, no shadows",
                "vs_mesh",
                "fs_mesh_unshadowed",
                &mesh_buffers,
                false,
                Less,
                true,
                none,
            ),
            line: make(
                "lines",
                "vs_line",
                "fs_line",
                &line_buffers,
                false,
                LessEqual,
                true,
                none,
            ),
            layout,
        }
    }
}
