//! Drawing, from plain scene data only: this layer knows nothing of the simulator or the
//! learning code, so the same input can be drawn in a window, offscreen and on the web.
//! [`scene`] is that input; the wgpu passes build on it (issue 5).

pub mod scene;

pub use scene::{ContactMarker, RobotMesh, SceneData, WallMesh};
