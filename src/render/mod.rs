//! Drawing, from plain scene data only: this layer knows nothing of the simulator or the
//! learning code, so the same input can be drawn in a window, offscreen and on the web.
//! [`scene`] is that input, [`geometry`] turns it into vertex lists (CPU), [`gpu`] draws
//! them with wgpu into a [`Canvas`] ([`canvas`]: the textures, their readback and the copy
//! into egui's pass) given a device and a queue, [`camera`] is the orbit camera with its
//! pick ray. Shaders are the WGSL files in `shaders/` ([`shaders`]); what can fail is a
//! [`RenderError`].

pub mod camera;
pub mod canvas;
pub mod error;
pub mod geometry;
pub mod gpu;
#[cfg(not(target_arch = "wasm32"))]
pub mod headless;
pub mod scene;
pub mod shaders;

pub use camera::{Camera, Ray};
pub use canvas::Canvas;
pub use error::RenderError;
pub use geometry::{ViewMode, ViewOptions};
pub use gpu::Renderer;
pub use scene::{
    BoxShape, ContactMarker, RegionShape, RobotMesh, RouteMarker, SceneData, SpringMarker,
    TargetMarker, TetTopology, WallMesh,
};
