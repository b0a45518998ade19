//! Finding an adapter and opening a device.

/// Why the GPU back end cannot render.
#[derive(Clone, Debug, PartialEq)]
pub enum GpuError {
    /// No GPU adapter (or no usable device) on this machine.
    NoAdapter(String),
    /// The scene uses something the GPU back end does not implement.
    Unsupported(String),
    /// The device failed while rendering (lost, out of memory, validation).
    Device(String),
}

impl std::fmt::Display for GpuError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            GpuError::NoAdapter(s) => write!(f, "no GPU available: {s}"),
            GpuError::Unsupported(s) => write!(f, "the GPU back end cannot render this scene: {s}"),
            GpuError::Device(s) => write!(f, "GPU error: {s}"),
        }
    }
}
impl std::error::Error for GpuError {}

/// An open device and its queue.
pub struct Gpu {
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    pub info: wgpu::AdapterInfo,
    /// Whether timestamp queries work (for the cost split of the benchmark).
    pub timestamps: bool,
}

impl Gpu {
    /// Opens the first adapter wgpu finds (high-performance preference; software
    /// adapters such as lavapipe count). `WGPU_BACKEND` etc. are honoured.
    pub fn new() -> Result<Gpu, GpuError> {
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
        if std::env::var_os("WGPU_BACKEND").is_none() {
            // Vulkan, Metal, DX12: compute needs no GL, and probing EGL without a display
            // prints errors (WGPU_BACKEND=gl still selects it).
            desc.backends = wgpu::Backends::PRIMARY;
        }
        let instance = wgpu::Instance::new(desc);
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::HighPerformance,
            force_fallback_adapter: false,
            compatible_surface: None,
            ..Default::default()
        }))
        .map_err(|e| {
            GpuError::NoAdapter(format!(
                "{e} (on Linux install a Vulkan driver, e.g. `apt-get install mesa-vulkan-drivers` for the software one)"
            ))
        })?;
        let info = adapter.get_info();
        let features = adapter.features() & wgpu::Features::TIMESTAMP_QUERY;
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("gargantua"),
            required_features: features,
            required_limits: adapter.limits(),
            ..Default::default()
        }))
        .map_err(|e| GpuError::NoAdapter(format!("cannot open {}: {e}", info.name)))?;
        Ok(Gpu {
            device,
            queue,
            info,
            timestamps: !features.is_empty(),
        })
    }

    /// "llvmpipe (LLVM 15.0.6, 256 bits), Vulkan, Cpu": for messages and benchmarks.
    pub fn describe(&self) -> String {
        format!(
            "{} ({:?}, {:?})",
            self.info.name, self.info.backend, self.info.device_type
        )
    }
}
