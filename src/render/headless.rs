//! A wgpu device without a window, for offscreen rendering (tests, `endonav render`, the
//! headless app). On a machine without a GPU, Mesa's lavapipe (`mesa-vulkan-drivers`)
//! provides a CPU Vulkan adapter.

use super::error::RenderError;

/// A device and queue with the adapter's description.
pub struct HeadlessGpu {
    /// The device.
    pub device: wgpu::Device,
    /// Its queue.
    pub queue: wgpu::Queue,
    /// Adapter name and backend, for reports.
    pub adapter: String,
    /// The adapter rasterises on the CPU (lavapipe, llvmpipe).
    pub software: bool,
}

impl HeadlessGpu {
    /// Opens the first adapter wgpu finds (any backend, software allowed).
    pub fn new() -> Result<Self, RenderError> {
        pollster::block_on(Self::open())
    }

    async fn open() -> Result<Self, RenderError> {
        let adapter = find_adapter().await.map_err(RenderError::NoAdapter)?;
        let info = adapter.get_info();
        let (device, queue) = adapter
            .request_device(&wgpu::DeviceDescriptor {
                label: Some("endonav headless"),
                required_features: wgpu::Features::empty(),
                required_limits: wgpu::Limits::downlevel_webgl2_defaults()
                    .using_resolution(adapter.limits()),
                ..Default::default()
            })
            .await?;
        Ok(Self {
            device,
            queue,
            adapter: format!("{} ({:?})", info.name, info.backend),
            software: info.device_type == wgpu::DeviceType::Cpu,
        })
    }
}

/// Vulkan, Metal or DX12 first; GL only when none of them has an adapter (its EGL probing
/// prints warnings without a display). `WGPU_BACKEND` overrides both.
async fn find_adapter() -> Result<wgpu::Adapter, wgpu::RequestAdapterError> {
    let chosen = std::env::var_os("WGPU_BACKEND").is_some();
    let found = adapter_on(wgpu::Backends::PRIMARY, chosen).await;
    if found.is_ok() || chosen {
        return found;
    }
    adapter_on(wgpu::Backends::GL, chosen).await
}

/// The adapter of `backends` (or of the environment's choice, when `chosen`).
async fn adapter_on(
    backends: wgpu::Backends,
    chosen: bool,
) -> Result<wgpu::Adapter, wgpu::RequestAdapterError> {
    let mut desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
    if !chosen {
        desc.backends = backends;
    }
    let instance = wgpu::Instance::new(desc);
    let options = wgpu::RequestAdapterOptions {
        power_preference: wgpu::PowerPreference::default(),
        compatible_surface: None,
        force_fallback_adapter: false,
        apply_limit_buckets: false,
    };
    instance.request_adapter(&options).await
}
