//! The renderer's one error type: what opening an offscreen device, reading a texture back
//! and parsing a view name can fail with. The app wraps it in its own error
//! (`AppError::Render`); the command line prints it.

/// What can go wrong in the renderer.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// No backend has an adapter (no GPU and no software driver installed).
    #[error(
        "no GPU adapter for offscreen rendering ({0}); on Debian without a GPU install Mesa's \
         CPU Vulkan driver: apt-get install mesa-vulkan-drivers"
    )]
    NoAdapter(#[source] wgpu::RequestAdapterError),
    /// The adapter refused to open a device with the limits the renderer needs.
    #[error("opening the GPU device: {0}")]
    Device(#[from] wgpu::RequestDeviceError),
    /// The GPU did not finish the submitted work.
    #[error("waiting for the GPU: {0}")]
    Poll(#[from] wgpu::PollError),
    /// A texture could not be copied back to the CPU (the mapping failed or was dropped).
    #[error("readback: {0}")]
    Readback(String),
    /// A view mode name that is none of the modes (`--view`, an autotest's `view`).
    #[error("unknown view '{0}' (expected surface, tets or cut)")]
    UnknownView(String),
}

impl RenderError {
    /// Whether the user's input caused it (a name they typed), rather than the machine.
    pub fn is_bad_input(&self) -> bool {
        matches!(self, Self::UnknownView(_))
    }
}
