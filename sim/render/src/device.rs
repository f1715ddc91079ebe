//! Adapter choice (software first unless a GPU is allowed), device creation and error scopes.

use std::sync::{Arc, Mutex};

use super::RenderError;
use super::pipelines::{COLOR_FORMAT, DEPTH_FORMAT};

/// An open device and its queue, with the errors wgpu reports outside error scopes.
pub(super) struct Gpu {
    pub(super) device: wgpu::Device,
    pub(super) queue: wgpu::Queue,
    pub(super) info: wgpu::AdapterInfo,
    /// MSAA samples per pixel in use (1 without multisampling).
    pub(super) samples: u32,
    /// Errors reported outside error scopes (and device loss), taken at the next check.
    async_error: Arc<Mutex<Option<String>>>,
}

/// `name (backend, device type)` of an adapter.
pub(super) fn describe(info: &wgpu::AdapterInfo) -> String {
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

/// The best acceptable adapter ([`rank`]): the primary backends (Vulkan here) first, GL only
/// when they have nothing suitable, because probing EGL prints warnings on headless machines.
fn choose_adapter(allow_gpu: bool) -> Result<wgpu::Adapter, RenderError> {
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
        // Good enough without GL: any software adapter when only software is wanted, a GPU
        // otherwise.
        if adapter.as_ref().is_some_and(|(r, _)| !allow_gpu || *r < 6) {
            break;
        }
    }
    adapter.map(|(_, a)| a).ok_or_else(|| {
        let found: Vec<String> = adapters.iter().map(|a| describe(&a.get_info())).collect();
        RenderError::NoAdapter {
            wanted: if allow_gpu { "any" } else { "software (CPU)" },
            found: if found.is_empty() {
                "none".into()
            } else {
                found.join(", ")
            },
        }
    })
}

impl Gpu {
    /// Opens a device for `width` x `height` images with `wanted_samples` MSAA samples (1 when
    /// the adapter cannot).
    pub(super) fn open(width: u32, height: u32, allow_gpu: bool, wanted_samples: u32) -> Result<Self, RenderError> {
        let adapter = choose_adapter(allow_gpu)?;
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
        let supports = |format: wgpu::TextureFormat| {
            adapter
                .get_texture_format_features(format)
                .flags
                .sample_count_supported(wanted_samples)
        };
        let samples = if wanted_samples > 1 && supports(COLOR_FORMAT) && supports(DEPTH_FORMAT) {
            wanted_samples
        } else {
            1
        };
        Ok(Self {
            device,
            queue,
            info,
            samples,
            async_error,
        })
    }

    /// Opens the validation and out-of-memory error scopes that [`Gpu::check`] closes.
    pub(super) fn scopes(&self) -> [wgpu::ErrorScopeGuard; 2] {
        [
            self.device.push_error_scope(wgpu::ErrorFilter::Validation),
            self.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory),
        ]
    }

    /// Pops `scopes` (innermost first) and reports their error or any uncaptured one.
    pub(super) fn check(&self, scopes: [wgpu::ErrorScopeGuard; 2], context: &'static str) -> Result<(), RenderError> {
        let [validation, oom] = scopes;
        for scope in [oom, validation] {
            if let Some(e) = pollster::block_on(scope.pop()) {
                return Err(RenderError::Gpu {
                    context,
                    message: e.to_string(),
                });
            }
        }
        self.take_async_error(context)
    }

    /// The first error reported outside a scope since the last call, if any.
    pub(super) fn take_async_error(&self, context: &'static str) -> Result<(), RenderError> {
        let message = self.async_error.lock().unwrap_or_else(|p| p.into_inner()).take();
        message.map_or(Ok(()), |message| Err(RenderError::Gpu { context, message }))
    }
}

/// Gives Mesa a runtime folder when the environment has none, so that probing for a Wayland
/// display (which wgpu and Mesa do even offscreen) does not print `error: XDG_RUNTIME_DIR is
/// invalid or not set in the environment.` on every render. Sets `XDG_RUNTIME_DIR` to a
/// private folder (mode 0700) under the temporary folder when it is unset or not a folder;
/// does nothing otherwise. Returns the folder it set, if any.
///
/// # Safety
///
/// It changes the process environment ([`std::env::set_var`]): call it before any other
/// thread exists, first thing in `main`.
pub unsafe fn quiet_runtime_dir() -> Option<std::path::PathBuf> {
    let current = std::env::var_os("XDG_RUNTIME_DIR").map(std::path::PathBuf::from);
    if current.is_some_and(|d| d.is_dir()) {
        return None;
    }
    let dir = std::env::temp_dir().join("quadsim-runtime");
    let mut builder = std::fs::DirBuilder::new();
    builder.recursive(true);
    #[cfg(unix)]
    std::os::unix::fs::DirBuilderExt::mode(&mut builder, 0o700);
    builder.create(&dir).ok()?;
    // SAFETY: the caller guarantees that no other thread reads or writes the environment.
    unsafe { std::env::set_var("XDG_RUNTIME_DIR", &dir) };
    Some(dir)
}
