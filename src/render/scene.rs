//! The plain data a frame is drawn from, in millimetres and the world frame: the deforming
//! robot surface with smooth per-vertex normals and its section per vertex, the tendons as
//! polylines, the wall, the contacts with their forces (the wall load), the target with its
//! tolerance and the tip trail, the tetrahedra with their strain, the actuation box and the
//! region targets are drawn from.

use std::sync::Arc;

/// The robot's boundary surface for one frame.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RobotMesh {
    /// Vertex positions (mm).
    pub positions_mm: Vec<[f32; 3]>,
    /// Unit vertex normals, area-weighted over the adjacent triangles (zero for vertices on
    /// no triangle).
    pub normals: Vec<[f32; 3]>,
    /// Section of each vertex: 0 back, 1 tendon-driven, 2 front (to colour them apart).
    pub sections: Vec<u8>,
    /// Outward triangles.
    pub triangles: Vec<[u32; 3]>,
}

impl RobotMesh {
    /// A mesh with its normals computed from the triangles.
    pub fn new(positions_mm: Vec<[f32; 3]>, sections: Vec<u8>, triangles: Vec<[u32; 3]>) -> Self {
        let normals = smooth_normals(&positions_mm, &triangles);
        Self {
            positions_mm,
            normals,
            sections,
            triangles,
        }
    }
}

/// A rigid wall (mm), shared between frames.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct WallMesh {
    /// Vertex positions (mm).
    pub positions_mm: Vec<[f32; 3]>,
    /// Unit vertex normals, pointing out of the cavity.
    pub normals: Vec<[f32; 3]>,
    /// Triangles.
    pub triangles: Vec<[u32; 3]>,
}

/// One contact of the robot with the wall.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ContactMarker {
    /// Where the robot touches (mm).
    pub point_mm: [f32; 3],
    /// Unit direction the wall pushes.
    pub normal: [f32; 3],
    /// Normal force (N).
    pub force_n: f32,
    /// Friction force magnitude (N).
    pub friction_n: f32,
}

/// The tetrahedra of the robot: corners index [`RobotMesh::positions_mm`]. The topology
/// does not change, so it is shared between frames.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TetTopology {
    /// Corner indices of each tet.
    pub tets: Vec<[u32; 4]>,
    /// Every edge once.
    pub edges: Vec<[u32; 2]>,
}

impl TetTopology {
    /// The topology of `tets`, with each edge listed once.
    pub fn new(tets: Vec<[u32; 4]>) -> Self {
        let mut edges: Vec<[u32; 2]> = tets
            .iter()
            .flat_map(|t| {
                [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)]
                    .map(|(a, b)| [t[a].min(t[b]), t[a].max(t[b])])
            })
            .collect();
        edges.sort_unstable();
        edges.dedup();
        Self { tets, edges }
    }
}

/// The actuation box the robot leaves (mm): a cuboid behind its exit face.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BoxShape {
    /// Centre of the exit face (mm).
    pub exit_mm: [f32; 3],
    /// Unit insertion direction (out of the box).
    pub axis: [f32; 3],
    /// Length along the axis (mm).
    pub length_mm: f32,
    /// Side of the square cross-section (mm).
    pub width_mm: f32,
}

/// Where a free-space scene draws its targets (mm).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RegionShape {
    /// The side of a vertical cylinder about the z axis.
    CylinderSide {
        /// Radius (mm).
        radius_mm: f32,
        /// Lowest and highest z (mm).
        z_range_mm: [f32; 2],
    },
    /// A ball.
    Ball {
        /// Centre (mm).
        center_mm: [f32; 3],
        /// Radius (mm).
        radius_mm: f32,
    },
}

/// The target and whether the tip is within its tolerance.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TargetMarker {
    /// Position (mm).
    pub position_mm: [f32; 3],
    /// Tolerance radius (mm).
    pub tolerance_mm: f32,
    /// The tip is within the tolerance.
    pub reached: bool,
}

/// Everything one frame shows.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SceneData {
    /// The robot surface.
    pub robot: RobotMesh,
    /// The robot's tetrahedra (for the tet and cut views).
    pub tets: Option<Arc<TetTopology>>,
    /// Equivalent (von Mises) Green–Lagrange strain of each tet, dimensionless.
    pub tet_strain: Vec<f32>,
    /// The robot's centreline point at each tet (mm): where the cut view's plane passes.
    pub tet_axis_mm: Vec<[f32; 3]>,
    /// Each tendon as a polyline through its cable points (mm).
    pub tendons: Vec<Vec<[f32; 3]>>,
    /// The actuation box.
    pub actuation_box: Option<BoxShape>,
    /// The wall, if the scene has one.
    pub wall: Option<Arc<WallMesh>>,
    /// The contacts of the last step.
    pub contacts: Vec<ContactMarker>,
    /// The target region of a free-space scene.
    pub region: Option<RegionShape>,
    /// The target, its tolerance and whether it is reached.
    pub target: Option<TargetMarker>,
    /// Recent tip positions, oldest first (mm).
    pub tip_trail_mm: Vec<[f32; 3]>,
    /// The route a policy follows (the Fig. 8 circle, waypoints), if one runs.
    pub route: Option<RouteMarker>,
    /// The mouse spring pulling on the robot, if any.
    pub spring: Option<SpringMarker>,
}

/// A route of points the policy follows in order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RouteMarker {
    /// The points, in order (mm).
    pub points_mm: Vec<[f32; 3]>,
    /// How many have been left behind (drawn dimmer).
    pub passed: usize,
    /// The route closes on its first point (the circle).
    pub closed: bool,
}

/// The mouse spring: from the grabbed point on the robot to the mouse's point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpringMarker {
    /// The grabbed point, moving with the robot (mm).
    pub anchor_mm: [f32; 3],
    /// The spring's other end, under the mouse (mm).
    pub mouse_mm: [f32; 3],
}

impl SceneData {
    /// Sum of the contacts' normal forces (N).
    pub fn wall_load_n(&self) -> f32 {
        self.contacts.iter().map(|c| c.force_n).sum()
    }
}

/// Area-weighted vertex normals of a triangle mesh (unit, or zero where undefined).
pub fn smooth_normals(positions: &[[f32; 3]], triangles: &[[u32; 3]]) -> Vec<[f32; 3]> {
    let mut sum = vec![[0.0f32; 3]; positions.len()];
    for t in triangles {
        let [a, b, c] = t.map(|i| positions[i as usize]);
        let (u, v) = (
            [b[0] - a[0], b[1] - a[1], b[2] - a[2]],
            [c[0] - a[0], c[1] - a[1], c[2] - a[2]],
        );
        // The cross product's length is twice the area: the weighting comes free.
        let n = [
            u[1] * v[2] - u[2] * v[1],
            u[2] * v[0] - u[0] * v[2],
            u[0] * v[1] - u[1] * v[0],
        ];
        for &i in t {
            for k in 0..3 {
                sum[i as usize][k] += n[k];
            }
        }
    }
    sum.into_iter()
        .map(|n| {
            let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
            if len > 0.0 {
                n.map(|c| c / len)
            } else {
                [0.0; 3]
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_tets_six_edges_are_listed_once_even_when_shared() {
        let topo = TetTopology::new(vec![[0, 1, 2, 3], [1, 2, 3, 4]]);
        assert_eq!(topo.edges.len(), 9);
        assert!(topo.edges.iter().all(|e| e[0] < e[1]));
    }

    #[test]
    fn smooth_normals_of_a_closed_tetrahedron_point_outwards() {
        let p = vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
        ];
        let t = vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]];
        let n = smooth_normals(&p, &t);
        let centre = [0.25f32; 3];
        for (v, n) in p.iter().zip(&n) {
            let out: f32 = (0..3).map(|k| (v[k] - centre[k]) * n[k]).sum();
            let len: f32 = n.iter().map(|c| c * c).sum::<f32>().sqrt();
            assert!(out > 0.0 && (len - 1.0).abs() < 1e-6, "{v:?} {n:?}");
        }
    }
}
