//! The layered targets of the sensor cameras (one array layer a camera), the per-camera
//! uniform buffer, and the one readback buffer they are all copied into.

use super::SensorFrame;
use super::pipeline::{COLOUR_FORMAT, CameraUniform, DEPTH_M_FORMAT, DEPTH_TEST_FORMAT, LABEL_FORMAT};
use crate::RenderError;
use crate::targets::gpu_error;

/// Bytes a pixel of the colour, depth and label targets, in readback order.
const PIXEL_BYTES: [u32; 3] = [4, 4, 2];

/// Targets and buffers for up to `layers` cameras of `width` x `height`.
pub(super) struct LayeredTargets {
    pub(super) width: u32,
    pub(super) height: u32,
    /// Cameras they hold.
    pub(super) layers: u32,
    /// Colour, depth (m) and label array textures.
    textures: [wgpu::Texture; 3],
    /// One view a layer of each texture: `views[layer][target]`.
    views: Vec<[wgpu::TextureView; 3]>,
    /// The depth-test buffer, shared by the cameras' passes (one after the other).
    pub(super) depth_test: wgpu::TextureView,
    /// Camera uniforms, one entry every `uniform_stride` bytes.
    pub(super) uniforms: wgpu::Buffer,
    pub(super) uniform_stride: u32,
    pub(super) bind_group: wgpu::BindGroup,
    /// All three targets of all layers, one after the other, rows padded.
    pub(super) readback: wgpu::Buffer,
}

/// Bytes a padded row of a target whose pixels are `bytes` wide.
fn padded_row(width: u32, bytes: u32) -> u32 {
    (width * bytes).div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT
}

/// Offsets in the readback buffer of the colour, depth and label sections for `cameras`
/// cameras of `width` x `height`, and the end of the last (each a whole number of padded rows,
/// so every offset is aligned for a copy).
fn section_offsets(width: u32, height: u32, cameras: u32) -> [u64; 4] {
    let mut offsets = [0u64; 4];
    for (k, bytes) in PIXEL_BYTES.into_iter().enumerate() {
        let section = u64::from(padded_row(width, bytes)) * u64::from(height) * u64::from(cameras);
        offsets[k + 1] = offsets[k] + section;
    }
    offsets
}

impl LayeredTargets {
    pub(super) fn new(
        device: &wgpu::Device,
        layout: &wgpu::BindGroupLayout,
        width: u32,
        height: u32,
        layers: u32,
    ) -> Self {
        let texture = |label, format, layers, usage| {
            device.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size: wgpu::Extent3d {
                    width,
                    height,
                    depth_or_array_layers: layers,
                },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage,
                view_formats: &[],
            })
        };
        let usage = wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC;
        let textures = [
            texture("sensor colour", COLOUR_FORMAT, layers, usage),
            texture("sensor depth m", DEPTH_M_FORMAT, layers, usage),
            texture("sensor labels", LABEL_FORMAT, layers, usage),
        ];
        let views = (0..layers)
            .map(|layer| {
                textures.each_ref().map(|t| {
                    t.create_view(&wgpu::TextureViewDescriptor {
                        dimension: Some(wgpu::TextureViewDimension::D2),
                        base_array_layer: layer,
                        array_layer_count: Some(1),
                        ..Default::default()
                    })
                })
            })
            .collect();
        let depth_test = texture(
            "sensor depth test",
            DEPTH_TEST_FORMAT,
            1,
            wgpu::TextureUsages::RENDER_ATTACHMENT,
        )
        .create_view(&Default::default());
        let size = std::mem::size_of::<CameraUniform>() as u32;
        let align = device.limits().min_uniform_buffer_offset_alignment.max(1);
        let uniform_stride = size.div_ceil(align) * align;
        let uniforms = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("sensor cameras"),
            size: u64::from(uniform_stride) * u64::from(layers),
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("sensor cameras"),
            layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer: &uniforms,
                    offset: 0,
                    size: wgpu::BufferSize::new(u64::from(size)),
                }),
            }],
        });
        let readback = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("sensor readback"),
            size: section_offsets(width, height, layers)[3],
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        Self {
            width,
            height,
            layers,
            textures,
            views,
            depth_test,
            uniforms,
            uniform_stride,
            bind_group,
            readback,
        }
    }

    /// The colour, depth and label views of layer `layer`.
    pub(super) fn layer_views(&self, layer: usize) -> &[wgpu::TextureView; 3] {
        &self.views[layer]
    }

    /// Records the copy of the first `cameras` layers of every target into the readback
    /// buffer.
    pub(super) fn copy_to_readback(&self, encoder: &mut wgpu::CommandEncoder, cameras: u32) {
        let offsets = section_offsets(self.width, self.height, cameras);
        for (k, texture) in self.textures.iter().enumerate() {
            encoder.copy_texture_to_buffer(
                wgpu::TexelCopyTextureInfo {
                    texture,
                    mip_level: 0,
                    origin: wgpu::Origin3d::ZERO,
                    aspect: wgpu::TextureAspect::All,
                },
                wgpu::TexelCopyBufferInfo {
                    buffer: &self.readback,
                    layout: wgpu::TexelCopyBufferLayout {
                        offset: offsets[k],
                        bytes_per_row: Some(padded_row(self.width, PIXEL_BYTES[k])),
                        rows_per_image: Some(self.height),
                    },
                },
                wgpu::Extent3d {
                    width: self.width,
                    height: self.height,
                    depth_or_array_layers: cameras,
                },
            );
        }
    }

    /// Splits the mapped readback buffer into `frames` (one a camera, reusing their
    /// allocations), stripping the row padding and the alpha, and unmaps it.
    pub(super) fn read_frames(&self, frames: &mut [SensorFrame]) -> Result<(), RenderError> {
        let result = self
            .readback
            .get_mapped_range(..)
            .map_err(gpu_error)
            .and_then(|mapped| {
                let offsets = section_offsets(self.width, self.height, frames.len() as u32);
                let (w, h) = (self.width as usize, self.height as usize);
                let section = |k: usize| -> Result<&[u8], RenderError> {
                    mapped
                        .get(offsets[k] as usize..offsets[k + 1] as usize)
                        .ok_or_else(|| gpu_error("short readback"))
                };
                let rows = |k: usize| {
                    let pitch = padded_row(self.width, PIXEL_BYTES[k]) as usize;
                    let used = w * PIXEL_BYTES[k] as usize;
                    section(k).map(move |s| s.chunks_exact(pitch).map(move |r| &r[..used]))
                };
                let (colour, depth, labels) = (rows(0)?, rows(1)?, rows(2)?);
                for frame in frames.iter_mut() {
                    frame.width = self.width;
                    frame.height = self.height;
                    frame.rgb.clear();
                    frame.depth_m.clear();
                    frame.segmentation.clear();
                }
                for (row, src) in colour.enumerate() {
                    let frame = &mut frames[row / h];
                    frame.rgb.extend(src.chunks_exact(4).flat_map(|p| [p[0], p[1], p[2]]));
                }
                for (row, src) in depth.enumerate() {
                    let frame = &mut frames[row / h];
                    frame.depth_m.extend(
                        src.chunks_exact(4)
                            .map(|p| f32::from_ne_bytes([p[0], p[1], p[2], p[3]])),
                    );
                }
                for (row, src) in labels.enumerate() {
                    let frame = &mut frames[row / h];
                    frame
                        .segmentation
                        .extend(src.chunks_exact(2).map(|p| u16::from_ne_bytes([p[0], p[1]])));
                }
                Ok(())
            });
        self.readback.unmap();
        result
    }
}
