//! The 10-node (quadratic) tet, the cell of loaded Gmsh meshes: corners 0–3 and a node at
//! the middle of each edge, in Gmsh's order ([`TET10_EDGES`]). Its shape functions are
//! N_a = L_a (2 L_a − 1) at the corners and N_ij = 4 L_i L_j on the edges (L the
//! barycentric coordinates), so its strain is linear inside the tet: the bending field that
//! one linear tet across a rod's radius cannot hold. With straight edges the Jacobian is
//! the corner tet's, constant; the four-point degree-2 rule integrates the stiffness
//! exactly, so no spurious zero mode is left, and the cell's one mean dilatation (a
//! constant pressure, the P2/P0 pair) keeps it free of volumetric locking. Masses are
//! lumped by HRZ (the consistent mass matrix's diagonal scaled to the cell's mass):
//! 1/36 of the cell to each corner and 4/27 to each edge node, all positive, where row sums
//! would give the corners a negative mass.

use super::{BadCell, Cell, QuadPoint};
use crate::sim::mesh::Section;
use nalgebra::{Matrix3, Vector3};

/// The edge (pair of corners) of each edge node 4–9, in Gmsh's order for its 10-node tet.
pub const TET10_EDGES: [[usize; 2]; 6] = [[0, 1], [1, 2], [2, 0], [3, 0], [3, 2], [3, 1]];

/// Barycentric coordinates of the degree-2 four-point rule: each point is (a, b, b, b)
/// permuted, weight 1/4 of the volume.
const RULE_A: f64 = 0.585_410_196_624_968_5;
const RULE_B: f64 = 0.138_196_601_125_010_5;

/// HRZ mass shares of a corner and of an edge node (fractions of the cell's volume).
const CORNER_SHARE: f64 = 1.0 / 36.0;
const EDGE_SHARE: f64 = 4.0 / 27.0;

/// ∇N of the ten nodes at barycentric point `l`, given the corners' ∇L (constant).
fn shape_gradients(l: [f64; 4], dl: &[Vector3<f64>; 4]) -> Vec<Vector3<f64>> {
    let corners = (0..4).map(|a| dl[a] * (4.0 * l[a] - 1.0));
    let edges = TET10_EDGES
        .iter()
        .map(|&[i, j]| (dl[j] * l[i] + dl[i] * l[j]) * 4.0);
    corners.chain(edges).collect()
}

impl Cell {
    /// The 10-node tet on corners `nodes[..4]` (positively oriented) and edge nodes
    /// `nodes[4..]` at the middle of [`TET10_EDGES`]. Refused when the corners are
    /// inverted or flat.
    pub fn tet10(
        nodes: [usize; 10],
        positions: &[Vector3<f64>],
        section: Section,
    ) -> Result<Self, BadCell> {
        let x = nodes.map(|i| positions[i]);
        let Dm = Matrix3::from_columns(&[x[1] - x[0], x[2] - x[0], x[3] - x[0]]);
        let det = Dm.determinant();
        let Some(Dm_inv) = Dm.try_inverse().filter(|_| det > 0.0) else {
            return Err(BadCell { det });
        };
        let g: [Vector3<f64>; 3] = [0, 1, 2].map(|r| Dm_inv.row(r).transpose());
        let dl = [-(g[0] + g[1] + g[2]), g[0], g[1], g[2]];
        let volume = det / 6.0;
        let points = (0..4)
            .map(|p| {
                let l = std::array::from_fn(|k| if k == p { RULE_A } else { RULE_B });
                QuadPoint {
                    corners: shape_gradients(l, &dl).into_iter().enumerate().collect(),
                    weight_m3: volume / 4.0,
                }
            })
            .collect();
        let node_volume_m3 = (0..10)
            .map(|a| volume * if a < 4 { CORNER_SHARE } else { EDGE_SHARE })
            .collect();
        Ok(Self {
            nodes: nodes.to_vec(),
            rest: x.to_vec(),
            points,
            volume_m3: volume,
            node_volume_m3,
            first_point: 0,
            section,
        })
    }
}
