//! A world's state as the renderer's scene data. What does not change in a scene (the tet
//! topology, the wall, the box, the target region) is built once as [`SceneStatics`]; each
//! frame adds the deforming robot, its tendons, its strain and its contacts.

use crate::render::{
    BoxShape, ContactMarker, RegionShape, RobotMesh, SceneData, TargetMarker, TetTopology, WallMesh,
};
use crate::rl::{NavEnv, TargetRegion};
use crate::sim::World;
use crate::sim::surface::TriSurface;
use crate::util::units::m3_to_mm;
use nalgebra::Matrix3;
use std::sync::Arc;

fn f32x3(v: [f64; 3]) -> [f32; 3] {
    v.map(|c| c as f32)
}

/// The parts of a scene that stay the same from frame to frame.
#[derive(Clone, Debug, Default)]
pub struct SceneStatics {
    /// The robot's tetrahedra.
    pub tets: Arc<TetTopology>,
    /// The wall, drawable.
    pub wall: Option<Arc<WallMesh>>,
    /// The actuation box.
    pub actuation_box: Option<BoxShape>,
    /// The free-space target region.
    pub region: Option<RegionShape>,
    /// Cross-section layer of each node (nodes of equal material coordinate s).
    node_layer: Vec<u32>,
    /// Number of layers.
    layers: usize,
}

impl SceneStatics {
    /// The statics of `world`, with its obstacle's wall and the region of `targets`.
    pub fn new(world: &World, targets: Option<&TargetRegion>) -> Self {
        let model = world.model();
        let tets = model
            .elements
            .iter()
            .map(|e| e.nodes.map(|i| i as u32))
            .collect();
        let b = &model.config.box_pose;
        let axis = model.axis;
        let region = match targets {
            Some(TargetRegion::CylinderSide {
                radius_mm,
                z_range_mm,
            }) => Some(RegionShape::CylinderSide {
                radius_mm: *radius_mm as f32,
                z_range_mm: z_range_mm.map(|z| z as f32),
            }),
            Some(TargetRegion::Ball {
                center_mm,
                radius_mm,
            }) => Some(RegionShape::Ball {
                center_mm: f32x3(*center_mm),
                radius_mm: *radius_mm as f32,
            }),
            _ => None,
        };
        let (node_layer, layers) = layers_of(&model.s);
        Self {
            node_layer,
            layers,
            tets: Arc::new(TetTopology::new(tets)),
            wall: world.obstacle().map(|o| wall_mesh(o.surface())),
            actuation_box: Some(BoxShape {
                exit_mm: f32x3(b.exit_mm),
                axis: f32x3([axis.x, axis.y, axis.z]),
                length_mm: b.length_mm as f32,
                width_mm: b.width_mm as f32,
            }),
            region,
        }
    }
}

/// Groups nodes by their material coordinate s (equal within 1 µm): the cross-sections.
fn layers_of(s: &[f64]) -> (Vec<u32>, usize) {
    let mut sorted: Vec<f64> = s.to_vec();
    sorted.sort_by(f64::total_cmp);
    sorted.dedup_by(|a, b| (*a - *b).abs() < 1e-6);
    let layer = s
        .iter()
        .map(|v| sorted.partition_point(|x| *x < v - 1e-6) as u32)
        .collect();
    (layer, sorted.len())
}

/// The centreline point at each tet (mm): the mean of its nodes' cross-section centres.
fn tet_axis_mm(world: &World, statics: &SceneStatics) -> Vec<[f32; 3]> {
    let x = world.positions();
    let mut sum = vec![nalgebra::Vector3::zeros(); statics.layers];
    let mut count = vec![0usize; statics.layers];
    for (p, &l) in x.iter().zip(&statics.node_layer) {
        sum[l as usize] += p;
        count[l as usize] += 1;
    }
    let centre: Vec<nalgebra::Vector3<f64>> = sum
        .iter()
        .zip(&count)
        .map(|(s, &n)| s / n.max(1) as f64)
        .collect();
    statics
        .tets
        .tets
        .iter()
        .map(|t| {
            let c = t
                .iter()
                .map(|&i| centre[statics.node_layer[i as usize] as usize])
                .sum::<nalgebra::Vector3<f64>>()
                * 250.0;
            f32x3(c.into())
        })
        .collect()
}

/// The robot, its tendons and contacts as they are now, with the statics (the cut view's
/// strain comes from [`add_cut_data`]).
pub fn scene_of(world: &World, statics: &SceneStatics) -> SceneData {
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
                .map(|p| f32x3(m3_to_mm(p.position(x).into())))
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
        tets: Some(statics.tets.clone()),
        tet_strain: Vec::new(),
        tet_axis_mm: Vec::new(),
        tendons,
        actuation_box: statics.actuation_box,
        wall: statics.wall.clone(),
        contacts,
        region: statics.region,
        target: None,
        tip_trail_mm: Vec::new(),
        route: None,
        spring: None,
    }
}

/// The target of `env` as drawn: its point and its tolerance sphere, green once reached.
pub fn target_marker(env: &NavEnv) -> TargetMarker {
    let tolerance = env.config().tolerance_mm;
    TargetMarker {
        position_mm: env.target_mm().map(|v| v as f32),
        tolerance_mm: tolerance as f32,
        reached: env.distance_mm() <= tolerance,
    }
}

/// Adds what only the cut view draws: each tet's strain and centreline point. Kept out of
/// [`scene_of`] because the frame loop needs it in one view mode only.
pub fn add_cut_data(scene: &mut SceneData, world: &World, statics: &SceneStatics) {
    scene.tet_strain = tet_strain(world);
    if statics.layers > 0 {
        scene.tet_axis_mm = tet_axis_mm(world, statics);
    }
}

/// The von Mises equivalent of each tet's Green–Lagrange strain E = ½(FᵀF − I), with
/// F = Σ_a x_a ⊗ ∇N_a: sqrt(2/3 · dev E : dev E). Zero for rigid motion.
pub fn tet_strain(world: &World) -> Vec<f32> {
    let x = world.positions();
    world
        .model()
        .elements
        .iter()
        .map(|e| {
            let mut f = Matrix3::zeros();
            for (a, g) in e.nodes.iter().zip(&e.grads) {
                f += x[*a] * g.transpose();
            }
            let strain = 0.5 * (f.transpose() * f - Matrix3::identity());
            let dev = strain - Matrix3::identity() * (strain.trace() / 3.0);
            ((2.0 / 3.0) * dev.component_mul(&dev).sum()).sqrt() as f32
        })
        .collect()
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
