//! Device set-up: choosing an adapter and opening a device with the adapter's own limits.
//!
//! wgpu's default limits cap buffers at 256 MiB and egui-wgpu's GL defaults disable storage
//! buffers altogether, so the device asks for exactly what the adapter offers. [`Gpu::new`]
//! prefers a real GPU; [`Gpu::for_tests`] prefers the CPU adapter (lavapipe / llvmpipe), whose
//! results are stable across machines.

/// Which kind of adapter to pick when several exist.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AdapterPreference {
    /// Discrete, then integrated, then virtual GPUs, then software.
    Gpu,
    /// Software (CPU) adapters first.
    Cpu,
}

/// What can go wrong on the GPU side.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum GpuError {
    /// No adapter at all (no Vulkan/GL/Metal/DX12 driver).
    #[error("no GPU adapter found (backends tried: {backends})")]
    NoAdapter {
        /// The backends searched.
        backends: String,
    },
    /// The adapter refused a device.
    #[error("adapter {adapter} refused a device: {message}")]
    Device {
        /// Adapter name.
        adapter: String,
        /// wgpu's message.
        message: String,
    },
    /// The word buffer exceeds what the device can hold or bind.
    #[error("the structure needs {needed} bytes on the GPU, but {adapter} allows at most {limit} bytes ({why})")]
    TooLarge {
        /// Adapter name.
        adapter: String,
        /// Bytes the word buffer needs.
        needed: u64,
        /// The limit it exceeds.
        limit: u64,
        /// Which limit.
        why: String,
    },
    /// A colour buffer attached to another structure than the one it was made for.
    #[error("the colour buffer was made for another structure than this {kind}")]
    ColoursNotForStructure {
        /// The structure it was attached to.
        kind: svdag_core::StructureKind,
    },
    /// An image or hits buffer larger than the device allows.
    #[error("an image of {width}×{height} is too large for {adapter}: {why}")]
    ImageTooLarge {
        /// Adapter name.
        adapter: String,
        /// Width.
        width: u32,
        /// Height.
        height: u32,
        /// Which limit.
        why: String,
    },
    /// The adapter lacks something the kernel needs.
    #[error("{adapter} cannot run the traversal kernel: {why}")]
    Unsupported {
        /// Adapter name.
        adapter: String,
        /// What is missing.
        why: String,
    },
    /// wgpu reported an error while rendering or reading back.
    #[error("GPU error: {0}")]
    Wgpu(String),
    /// wgpu's validation rejected a call (a bug here, or a driver limit not checked above).
    #[error("wgpu validation error on {adapter}: {message}")]
    Validation {
        /// Adapter name.
        adapter: String,
        /// wgpu's message.
        message: String,
    },
    /// The device ran out of memory.
    #[error("{adapter} is out of memory: {message}")]
    OutOfMemory {
        /// Adapter name.
        adapter: String,
        /// wgpu's message.
        message: String,
    },
}

/// An open device and its queue (cheap to clone: wgpu handles are shared).
#[derive(Clone)]
pub struct Gpu {
    /// The adapter.
    pub adapter: wgpu::Adapter,
    /// The device, with the adapter's limits.
    pub device: wgpu::Device,
    /// Its queue.
    pub queue: wgpu::Queue,
}

impl Gpu {
    /// A device on the best real GPU there is (else whatever adapter exists).
    pub fn new() -> Result<Gpu, GpuError> {
        Self::with_preference(AdapterPreference::Gpu)
    }

    /// A device on the CPU adapter when there is one, for stable test results.
    pub fn for_tests() -> Result<Gpu, GpuError> {
        Self::with_preference(AdapterPreference::Cpu)
    }

    /// A device on the adapter `preference` ranks first (Vulkan before GL among equals).
    pub fn with_preference(preference: AdapterPreference) -> Result<Gpu, GpuError> {
        let desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
        let backends = desc.backends;
        let instance = wgpu::Instance::new(desc);
        let adapters = pollster::block_on(instance.enumerate_adapters(backends));
        let rank = |a: &wgpu::Adapter| {
            let info = a.get_info();
            let kind = match (preference, info.device_type) {
                (AdapterPreference::Cpu, wgpu::DeviceType::Cpu) => 0,
                (_, wgpu::DeviceType::DiscreteGpu) => 1,
                (_, wgpu::DeviceType::IntegratedGpu) => 2,
                (_, wgpu::DeviceType::VirtualGpu) => 3,
                (_, wgpu::DeviceType::Cpu) => 4,
                (_, wgpu::DeviceType::Other) => 5,
            };
            let backend = match info.backend {
                wgpu::Backend::Vulkan | wgpu::Backend::Metal | wgpu::Backend::Dx12 => 0,
                _ => 1,
            };
            (kind, backend)
        };
        let adapter = adapters
            .into_iter()
            .min_by_key(rank)
            .ok_or_else(|| GpuError::NoAdapter { backends: format!("{backends:?}") })?;
        Self::open(adapter)
    }

    /// Opens a device on `adapter` with [`device_descriptor`].
    pub fn open(adapter: wgpu::Adapter) -> Result<Gpu, GpuError> {
        let (device, queue) = pollster::block_on(adapter.request_device(&device_descriptor(&adapter)))
            .map_err(|e| GpuError::Device { adapter: adapter.get_info().name, message: e.to_string() })?;
        Ok(Gpu { adapter, device, queue })
    }

    /// The adapter's name and backend, e.g. `llvmpipe (LLVM 15.0.6, 256 bits) (Vulkan)`.
    pub fn adapter_name(&self) -> String {
        let info = self.adapter.get_info();
        format!("{} ({:?})", info.name, info.backend)
    }

    /// A `Gpu` over a device opened elsewhere (by a window toolkit, say), which must have been
    /// opened with [`device_descriptor`] or limits as large.
    pub fn from_parts(adapter: wgpu::Adapter, device: wgpu::Device, queue: wgpu::Queue) -> Gpu {
        Gpu { adapter, device, queue }
    }

    /// Whether GPU timestamps are available.
    pub fn has_timestamps(&self) -> bool {
        self.device.features().contains(wgpu::Features::TIMESTAMP_QUERY)
    }
}

/// The device every svdag device is opened with: the adapter's own limits (wgpu's defaults cap
/// buffers at 256 MiB and egui-wgpu's GL defaults disable storage buffers) and timestamp queries
/// where the adapter has them.
pub fn device_descriptor(adapter: &wgpu::Adapter) -> wgpu::DeviceDescriptor<'static> {
    wgpu::DeviceDescriptor {
        label: Some("svdag"),
        required_features: adapter.features() & wgpu::Features::TIMESTAMP_QUERY,
        required_limits: adapter.limits(),
        ..Default::default()
    }
}

/// Runs `f` inside validation and out-of-memory error scopes: what wgpu would report to its
/// uncaptured-error handler (a panic by default) comes back as a [`GpuError`].
///
/// In the browser (`wasm32`) a scope's answer is a promise that cannot be waited for on the
/// page's one thread: the scopes are popped without waiting, `f`'s result is returned, and an
/// error that comes back later goes to the browser's console.
pub(crate) fn scoped<T>(gpu: &Gpu, f: impl FnOnce() -> T) -> Result<T, GpuError> {
    let oom = gpu.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
    let validation = gpu.device.push_error_scope(wgpu::ErrorFilter::Validation);
    let out = f();
    // Scopes pop in reverse order of their pushes.
    let (invalid, out_of_memory) = (validation.pop(), oom.pop());
    #[cfg(target_arch = "wasm32")]
    let adapter = gpu.adapter_name();
    #[cfg(target_arch = "wasm32")]
    wasm_bindgen_futures::spawn_local(async move {
        for (what, error) in [("validation", invalid.await), ("out of memory", out_of_memory.await)] {
            if let Some(e) = error {
                web_sys::console::error_1(&format!("svdag: wgpu {what} error on {adapter}: {e}").into());
            }
        }
    });
    #[cfg(not(target_arch = "wasm32"))]
    {
        let (invalid, out_of_memory) = (pollster::block_on(invalid), pollster::block_on(out_of_memory));
        if let Some(e) = out_of_memory {
            return Err(GpuError::OutOfMemory { adapter: gpu.adapter_name(), message: e.to_string() });
        }
        if let Some(e) = invalid {
            return Err(GpuError::Validation { adapter: gpu.adapter_name(), message: e.to_string() });
        }
    }
    Ok(out)
}
