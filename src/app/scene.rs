//! A world's state as the renderer's scene data.

use crate::render::{ContactMarker, RobotMesh, SceneData, WallMesh};
use crate::sim::World;
use crate::sim::surface::TriSurface;
use std::sync::Arc;

fn f32x3(v: [f64; 3]) -> [f32; 3] {
    v.map(|c| c as f32)
}

/// The robot, its tendons and its contacts as they are now. `wall` is the drawable wall of
/// the world's obstacle (see [`wall_mesh`]), built once per scene.
pub fn scene_of(world: &World, wall: Option<Arc<WallMesh>>) -> SceneData {
    let model = world.model();
    let [back, tendon, _] = model.section_lengths_m;
    let sections = model
        .s
        .iter()
        .map(|&s| u8::from(s > back) + u8::from(s > back + tendon))
        .collect();
    let triangles = world
        .surface_triangles()
        .iter()
        .map(|t| t.map(|i| i as u32))
        .collect();
    let x = world.positions();
    let tendons = model
        .cables
        .iter()
        .map(|c| {
            c.points
                .iter()
                .map(|p| f32x3((p.position(x) * 1e3).into()))
                .collect()
        })
        .collect();
    let contacts = world
        .contacts()
        .iter()
        .map(|c| ContactMarker {
            point_mm: f32x3(c.point_mm),
            normal: f32x3(c.normal),
            force_n: c.normal_force_n as f32,
            friction_n: c.friction_force_n.iter().map(|f| f * f).sum::<f64>().sqrt() as f32,
        })
        .collect();
    SceneData {
        robot: RobotMesh::new(world.positions_mm_f32(), sections, triangles),
        tendons,
        wall,
        contacts,
        target: None,
        tip_trail_mm: Vec::new(),
    }
}

/// A wall surface ready to draw.
pub fn wall_mesh(surface: &TriSurface) -> Arc<WallMesh> {
    let positions_mm: Vec<[f32; 3]> = surface.vertices_mm.iter().map(|p| f32x3(*p)).collect();
    let normals = crate::render::scene::smooth_normals(&positions_mm, &surface.triangles);
    Arc::new(WallMesh {
        positions_mm,
        normals,
        triangles: surface.triangles.clone(),
    })
}
