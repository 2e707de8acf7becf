//! A wgpu device without a window, for offscreen rendering (tests, `endonav render`, the
//! headless app). On a machine without a GPU, Mesa's lavapipe (`mesa-vulkan-drivers`)
//! provides a CPU Vulkan adapter.

/// A device and queue with the adapter's description.
pub struct HeadlessGpu {
    /// The device.
    pub device: wgpu::Device,
    /// Its queue.
    pub queue: wgpu::Queue,
    /// Adapter name and backend, for reports.
    pub adapter: String,
}

impl HeadlessGpu {
    /// Opens the first adapter wgpu finds (any backend, software allowed).
    pub fn new() -> Result<Self, String> {
        pollster::block_on(Self::open())
    }

    async fn open() -> Result<Self, String> {
        let instance =
            wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
        let adapter = instance
            .request_adapter(&wgpu::RequestAdapterOptions {
                power_preference: wgpu::PowerPreference::default(),
                compatible_surface: None,
                force_fallback_adapter: false,
                apply_limit_buckets: false,
            })
            .await
            .map_err(|e| {
                format!(
                    "no GPU adapter for offscreen rendering ({e}); on Debian without a GPU \
                     install Mesa's CPU Vulkan driver: apt-get install mesa-vulkan-drivers"
                )
            })?;
        let info = adapter.get_info();
        let (device, queue) = adapter
            .request_device(&wgpu::DeviceDescriptor {
                label: Some("endonav headless"),
                required_features: wgpu::Features::empty(),
                required_limits: wgpu::Limits::downlevel_webgl2_defaults()
                    .using_resolution(adapter.limits()),
                ..Default::default()
            })
            .await
            .map_err(|e| format!("opening the GPU device: {e}"))?;
        Ok(Self {
            device,
            queue,
            adapter: format!("{} ({:?})", info.name, info.backend),
        })
    }
}
