//! Drawing, from plain scene data only: this layer knows nothing of the simulator or the
//! learning code, so the same input can be drawn in a window, offscreen and on the web.
//! [`scene`] is that input, [`geometry`] turns it into vertex lists (CPU), [`gpu`] draws
//! them with wgpu into a [`Canvas`] given a device and a queue, [`camera`] is the orbit
//! camera with its pick ray. Shaders are the WGSL files in `shaders/`.

pub mod camera;
pub mod geometry;
pub mod gpu;
#[cfg(not(target_arch = "wasm32"))]
pub mod headless;
pub mod scene;

pub use camera::{Camera, Ray};
pub use geometry::{ViewMode, ViewOptions};
pub use gpu::{Canvas, Renderer};
pub use scene::{
    BoxShape, ContactMarker, RegionShape, RobotMesh, SceneData, TargetMarker, TetTopology, WallMesh,
};
