//! Render targets (colour, multisampled colour, depth), growable vertex buffers, and the ring
//! of readback buffers that lets several frames be in flight.

use std::sync::mpsc::Receiver;

use super::RenderError;
use super::pipelines::{COLOR_FORMAT, DEPTH_FORMAT};

/// A growable GPU buffer.
pub(super) struct DynBuffer {
    pub(super) buffer: wgpu::Buffer,
    capacity: u64,
    usage: wgpu::BufferUsages,
    label: &'static str,
}

impl DynBuffer {
    pub(super) fn new(device: &wgpu::Device, label: &'static str, usage: wgpu::BufferUsages) -> Self {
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

    /// Writes `bytes` at the start (growing the buffer when needed). Frames already submitted
    /// keep what they were given: the queue orders the write after them.
    pub(super) fn write(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, bytes: &[u8]) {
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

/// The colour and depth targets of the scene pass.
pub(super) struct Targets {
    pub(super) width: u32,
    pub(super) height: u32,
    /// Multisampled colour target (`None` without multisampling).
    msaa_view: Option<wgpu::TextureView>,
    /// Single-sample colour target, read back.
    resolve_texture: wgpu::Texture,
    resolve_view: wgpu::TextureView,
    pub(super) depth_view: wgpu::TextureView,
    /// Bytes per row of a readback buffer (rows are padded to wgpu's copy alignment).
    padded_row_bytes: u32,
}

impl Targets {
    pub(super) fn new(device: &wgpu::Device, width: u32, height: u32, samples: u32) -> Self {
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
        Self {
            width,
            height,
            msaa_view,
            resolve_texture,
            resolve_view,
            depth_view,
            padded_row_bytes,
        }
    }

    /// The view to draw into and the one to resolve into (with multisampling).
    pub(super) fn colour_attachment(&self) -> (&wgpu::TextureView, Option<&wgpu::TextureView>) {
        match &self.msaa_view {
            Some(msaa) => (msaa, Some(&self.resolve_view)),
            None => (&self.resolve_view, None),
        }
    }

    /// A buffer that holds one read-back image.
    pub(super) fn readback_buffer(&self, device: &wgpu::Device) -> wgpu::Buffer {
        device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("readback"),
            size: u64::from(self.padded_row_bytes) * u64::from(self.height),
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        })
    }

    /// Records the copy of the colour target into `buffer`.
    pub(super) fn copy_to(&self, encoder: &mut wgpu::CommandEncoder, buffer: &wgpu::Buffer) {
        encoder.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture: &self.resolve_texture,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer,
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
    }

    /// Copies a mapped readback buffer into `dst` (row-major RGBA, `stride` bytes per row) with
    /// the image's top-left pixel at `(x, y)`, stripping the row padding, and unmaps it. The
    /// caller checked that the image fits.
    pub(super) fn read_into(
        &self,
        buffer: &wgpu::Buffer,
        dst: &mut [u8],
        stride: usize,
        (x, y): (u32, u32),
    ) -> Result<(), RenderError> {
        let row = 4 * self.width as usize;
        let result = buffer.get_mapped_range(..).map_err(gpu_error).and_then(|mapped| {
            let rows = mapped.chunks(self.padded_row_bytes as usize).take(self.height as usize);
            let mut copied = 0;
            for (k, src) in rows.enumerate() {
                let start = (y as usize + k) * stride + 4 * x as usize;
                let out = dst
                    .get_mut(start..start + row)
                    .ok_or_else(|| gpu_error("image outside its target"))?;
                out.copy_from_slice(src.get(..row).ok_or_else(|| gpu_error("short readback"))?);
                copied += 1;
            }
            if copied == self.height {
                Ok(())
            } else {
                Err(gpu_error("short readback"))
            }
        });
        buffer.unmap();
        result
    }
}

/// What the renderer was doing when a readback failed.
pub(super) const READBACK: &str = "reading the image back";

/// A readback error.
pub(super) fn gpu_error(e: impl std::fmt::Display) -> RenderError {
    RenderError::Gpu {
        context: READBACK,
        message: e.to_string(),
    }
}

/// Starts mapping `buffer` for reading; the receiver fires when it is mapped.
pub(super) fn map_for_read(buffer: &wgpu::Buffer) -> Receiver<Result<(), wgpu::BufferAsyncError>> {
    let (sender, mapped) = std::sync::mpsc::channel();
    buffer.map_async(wgpu::MapMode::Read, .., move |r| {
        let _ = sender.send(r);
    });
    mapped
}

/// Waits until `submission` is done and the buffer whose [`map_for_read`] gave `mapped` is
/// mapped.
pub(super) fn wait_mapped(
    device: &wgpu::Device,
    submission: wgpu::SubmissionIndex,
    mapped: &Receiver<Result<(), wgpu::BufferAsyncError>>,
) -> Result<(), RenderError> {
    device
        .poll(wgpu::PollType::Wait {
            submission_index: Some(submission),
            timeout: None,
        })
        .map_err(gpu_error)?;
    mapped.recv().map_err(gpu_error)?.map_err(gpu_error)
}

/// A frame submitted and not yet read back.
pub(super) struct InFlight {
    /// Its readback buffer (index into the ring).
    pub(super) slot: usize,
    /// Its submission.
    pub(super) submission: wgpu::SubmissionIndex,
    /// Fires when the readback buffer is mapped.
    pub(super) mapped: Receiver<Result<(), wgpu::BufferAsyncError>>,
    /// The overlay text, drawn on the CPU after readback.
    pub(super) overlay: Vec<String>,
    /// The labels, laid out at submission, drawn with the overlay.
    pub(super) labels: Vec<crate::DrawnLabel>,
}
