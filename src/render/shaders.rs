//! The WGSL sources, built into the binary: each as its file name and its text, for the
//! pipelines that compile them and for the test that validates every file in `shaders/`.

/// Lit triangles: the robot, the wall, the box, the markers.
pub const MESH: (&str, &str) = ("mesh.wgsl", include_str!("../../shaders/mesh.wgsl"));
/// Coloured lines: tendons, tet edges, the trail, outlines.
pub const LINE: (&str, &str) = ("line.wgsl", include_str!("../../shaders/line.wgsl"));
/// The copy of a canvas into another render pass (egui's).
pub const BLIT: (&str, &str) = ("blit.wgsl", include_str!("../../shaders/blit.wgsl"));

/// Every shader, by file name.
pub const SHADERS: [(&str, &str); 3] = [MESH, LINE, BLIT];
