//! Tetrahedral meshes of the robot in its own *material frame*.
//!
//! A [`TetMesh`] holds rest node positions in metres in the robot frame: the robot's axis is
//! +z, its proximal end (the end held by the actuation box) at z = 0 and its tip at
//! z = `length_m`. Each tet knows which [`Section`] it belongs to. The world places this frame
//! in space (see `model`). Construction validates the mesh: indices in range, every node used
//! by a tet (an unused node would have no mass and make the step's matrix singular), no
//! degenerate or inverted tets, and it extracts the outward-oriented boundary triangles used
//! for rendering and contact. Construction repairs nothing: loaders clean their input first
//! (the Gmsh loader drops unused nodes, reorients tets and refuses slivers, see `gmsh`) and
//! say what they changed in [`TetMesh::notes`].
//!
//! [`radius_ratio`] is the tet quality measure the loaders use: 3 r_in / r_circ, the
//! normalised radius ratio (Gmsh's "gamma"), 1 for a regular tet and 0 for a flat one.

use super::cell::TET10_EDGES;
use crate::util::units::volume_m3_to_mm3;
use nalgebra::Vector3;
use std::collections::HashMap;

/// The three parts of the robot along its axis (paper, Fig. 2a).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Section {
    /// The long passive back end (1000 mm in the paper), mostly inside the actuation box.
    Back,
    /// The tendon-driven bending section (68 mm).
    Tendon,
    /// The rigid-ish front end that would carry a camera (19 mm).
    Front,
}

/// Why a mesh was rejected.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum MeshError {
    /// A tet refers to a node that does not exist.
    #[error("tet {tet} refers to node {node}, but the mesh has only {nodes} nodes")]
    BadIndex {
        /// Index of the offending tet.
        tet: usize,
        /// The out-of-range node index.
        node: usize,
        /// Number of nodes in the mesh.
        nodes: usize,
    },
    /// A tet has (nearly) zero volume or repeats a node.
    #[error("tet {tet} is degenerate (volume {volume_mm3:.3e} mm^3)")]
    Degenerate {
        /// Index of the offending tet.
        tet: usize,
        /// Its signed volume.
        volume_mm3: f64,
    },
    /// A tet's corner order gives a negative volume.
    #[error("tet {tet} is inverted (signed volume {volume_mm3:.3e} mm^3 < 0)")]
    Inverted {
        /// Index of the offending tet.
        tet: usize,
        /// Its signed volume.
        volume_mm3: f64,
    },
    /// Some nodes belong to no tet: they would have no mass.
    #[error(
        "{count} nodes are used by no tet (the first is node {first}); they would have no mass"
    )]
    UnusedNodes {
        /// How many nodes no tet uses.
        count: usize,
        /// The lowest such index.
        first: usize,
    },
    /// The mesh is empty or has non-finite coordinates.
    #[error("{0}")]
    Invalid(String),
}

/// A validated tetrahedral mesh in the robot's material frame (metres).
#[derive(Clone, Debug)]
pub struct TetMesh {
    /// Rest positions of the nodes (m), robot frame.
    pub nodes: Vec<Vector3<f64>>,
    /// Corner indices of each tet, positively oriented.
    pub tets: Vec<[usize; 4]>,
    /// Section of each tet.
    pub tet_sections: Vec<Section>,
    /// Boundary triangles, counter-clockwise seen from outside (outward normals).
    pub surface: Vec<[usize; 3]>,
    /// Lengths of the back, tendon and front sections (m), proximal to distal.
    pub section_lengths_m: [f64; 3],
    /// Outer radius of the robot (m).
    pub radius_m: f64,
    /// Radius of an inner lumen (m); 0 for a solid rod.
    pub lumen_radius_m: f64,
    /// Quadratic tets (the four corners of `tets[t]`, then the nodes at the middle of
    /// [`TET10_EDGES`]), after [`TetMesh::with_edge_nodes`]: the integrator's elements for a
    /// mesh without prisms. Empty otherwise.
    pub tets10: Vec<[usize; 10]>,
    /// Wedges (bottom triangle, then the top nodes above it) and their sections, when the
    /// mesh was built from prisms (the generated robot): the integrator then uses them as
    /// its elements (see `cell`), and the tets only for display. Empty for loaded meshes.
    pub prisms: Vec<([usize; 6], Section)>,
    /// What the loader changed in the user's input (dropped nodes, reoriented tets), one
    /// sentence each, for the user interface to show once; empty for generated meshes.
    pub notes: Vec<String>,
}

/// Signed volume of the tet (a, b, c, d): positive when (b-a, c-a, d-a) is right-handed.
pub fn signed_volume(
    a: &Vector3<f64>,
    b: &Vector3<f64>,
    c: &Vector3<f64>,
    d: &Vector3<f64>,
) -> f64 {
    (b - a).cross(&(c - a)).dot(&(d - a)) / 6.0
}

/// Quality of the tet (a, b, c, d): the normalised radius ratio 3 r_in / r_circ (Gmsh's
/// "gamma"), in [0, 1], 1 for a regular tet, 0 for a flat one; independent of scale and of
/// corner order.
pub fn radius_ratio(a: &Vector3<f64>, b: &Vector3<f64>, c: &Vector3<f64>, d: &Vector3<f64>) -> f64 {
    let volume = signed_volume(a, b, c, d).abs();
    let len = |p: &Vector3<f64>, q: &Vector3<f64>| (p - q).norm();
    // Products of opposite edge lengths: 24 V r_circ = sqrt of Heron's product of them.
    let (p, q, r) = (
        len(a, b) * len(c, d),
        len(a, c) * len(b, d),
        len(a, d) * len(b, c),
    );
    let heron = (p + q + r) * (p + q - r) * (p - q + r) * (-p + q + r);
    let area =
        |p: &Vector3<f64>, q: &Vector3<f64>, r: &Vector3<f64>| 0.5 * (q - p).cross(&(r - p)).norm();
    let faces = area(a, b, c) + area(a, b, d) + area(a, c, d) + area(b, c, d);
    if volume == 0.0 || heron <= 0.0 || faces == 0.0 {
        return 0.0;
    }
    // r_in = 3 V / faces and r_circ = sqrt(heron) / (24 V).
    (216.0 * volume * volume / (faces * heron.sqrt())).min(1.0)
}

impl TetMesh {
    /// Validates nodes and tets and extracts the surface.
    ///
    /// A tet counts as degenerate when its volume is below 1e-6 of the volume of a regular
    /// tet with the mesh's mean edge length.
    pub fn new(
        nodes: Vec<Vector3<f64>>,
        tets: Vec<[usize; 4]>,
        tet_sections: Vec<Section>,
        section_lengths_m: [f64; 3],
        radius_m: f64,
        lumen_radius_m: f64,
    ) -> Result<Self, MeshError> {
        if nodes.is_empty() || tets.is_empty() {
            return Err(MeshError::Invalid(
                "the mesh has no nodes or no tetrahedra".into(),
            ));
        }
        if tet_sections.len() != tets.len() {
            return Err(MeshError::Invalid("one section per tet is required".into()));
        }
        if let Some(i) = nodes.iter().position(|p| !p.iter().all(|c| c.is_finite())) {
            return Err(MeshError::Invalid(format!(
                "node {i} has a non-finite coordinate"
            )));
        }
        for (t, tet) in tets.iter().enumerate() {
            if let Some(&node) = tet.iter().find(|&&n| n >= nodes.len()) {
                return Err(MeshError::BadIndex {
                    tet: t,
                    node,
                    nodes: nodes.len(),
                });
            }
        }
        check_all_nodes_used(nodes.len(), &tets)?;
        let mean_edge = mean_edge_length(&nodes, &tets);
        let min_volume = 1e-6 * mean_edge.powi(3) / (6.0 * std::f64::consts::SQRT_2);
        for (t, tet) in tets.iter().enumerate() {
            let [a, b, c, d] = tet.map(|i| nodes[i]);
            let v = signed_volume(&a, &b, &c, &d);
            let volume_mm3 = volume_m3_to_mm3(v);
            if v.abs() <= min_volume {
                return Err(MeshError::Degenerate { tet: t, volume_mm3 });
            }
            if v < 0.0 {
                return Err(MeshError::Inverted { tet: t, volume_mm3 });
            }
        }
        let surface = boundary_triangles(&tets);
        Ok(Self {
            nodes,
            tets,
            tet_sections,
            surface,
            section_lengths_m,
            radius_m,
            lumen_radius_m,
            tets10: Vec::new(),
            prisms: Vec::new(),
            notes: Vec::new(),
        })
    }

    /// Total length along the axis (m).
    pub fn length_m(&self) -> f64 {
        self.section_lengths_m.iter().sum()
    }

    /// The mesh with a node at the middle of every tet edge (appended after the corners,
    /// in the order the tets first meet the edges) and its quadratic tets in
    /// [`TetMesh::tets10`]; each boundary triangle is split in four through its edges'
    /// nodes, so that they draw and touch scenery too. `tets` keep the corners.
    pub fn with_edge_nodes(mut self) -> Self {
        let mut edge_node: HashMap<[usize; 2], usize> = HashMap::new();
        let mut middle = |nodes: &mut Vec<Vector3<f64>>, a: usize, b: usize| {
            *edge_node.entry([a.min(b), a.max(b)]).or_insert_with(|| {
                nodes.push((nodes[a] + nodes[b]) * 0.5);
                nodes.len() - 1
            })
        };
        self.tets10 = self
            .tets
            .iter()
            .map(|t| {
                let mut t10 = [0; 10];
                t10[..4].copy_from_slice(t);
                for (k, [i, j]) in TET10_EDGES.iter().enumerate() {
                    t10[4 + k] = middle(&mut self.nodes, t[*i], t[*j]);
                }
                t10
            })
            .collect();
        self.surface = self
            .surface
            .iter()
            .flat_map(|&[a, b, c]| {
                let [ab, bc, ca] =
                    [(a, b), (b, c), (c, a)].map(|(p, q)| middle(&mut self.nodes, p, q));
                [[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]
            })
            .collect();
        self
    }

    /// Attaches the wedges the tets were split from (see [`TetMesh::prisms`]).
    pub fn with_prisms(mut self, prisms: Vec<([usize; 6], Section)>) -> Result<Self, MeshError> {
        if let Some(bad) = prisms
            .iter()
            .flat_map(|p| p.0)
            .find(|&n| n >= self.nodes.len())
        {
            return Err(MeshError::Invalid(format!(
                "a prism refers to node {bad}, but the mesh has only {} nodes",
                self.nodes.len()
            )));
        }
        self.prisms = prisms;
        Ok(self)
    }

    /// Number of boundary triangles.
    pub fn surface_triangle_count(&self) -> usize {
        self.surface.len()
    }
}

/// Refuses nodes that no tet uses (indices are already known to be in range).
fn check_all_nodes_used(node_count: usize, tets: &[[usize; 4]]) -> Result<(), MeshError> {
    let mut used = vec![false; node_count];
    for &n in tets.iter().flatten() {
        used[n] = true;
    }
    let count = used.iter().filter(|u| !**u).count();
    match used.iter().position(|u| !u) {
        Some(first) => Err(MeshError::UnusedNodes { count, first }),
        None => Ok(()),
    }
}

fn mean_edge_length(nodes: &[Vector3<f64>], tets: &[[usize; 4]]) -> f64 {
    let sum: f64 = tets
        .iter()
        .map(|t| {
            (nodes[t[1]] - nodes[t[0]]).norm()
                + (nodes[t[2]] - nodes[t[0]]).norm()
                + (nodes[t[3]] - nodes[t[0]]).norm()
        })
        .sum();
    sum / (3 * tets.len()) as f64
}

/// Faces that belong to exactly one tet, oriented so their normal points away from the tet.
fn boundary_triangles(tets: &[[usize; 4]]) -> Vec<[usize; 3]> {
    // Faces of a positively oriented tet (a, b, c, d), each counter-clockwise from outside.
    const FACES: [[usize; 3]; 4] = [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]];
    let mut count: HashMap<[usize; 3], (u32, [usize; 3])> = HashMap::new();
    for tet in tets {
        for f in FACES {
            let face = [tet[f[0]], tet[f[1]], tet[f[2]]];
            let mut key = face;
            key.sort_unstable();
            count
                .entry(key)
                .and_modify(|e| e.0 += 1)
                .or_insert((1, face));
        }
    }
    let mut surface: Vec<[usize; 3]> = count
        .into_values()
        .filter(|(n, _)| *n == 1)
        .map(|(_, f)| f)
        .collect();
    surface.sort_unstable(); // HashMap order is random: keep output deterministic.
    surface
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit_tet() -> (Vec<Vector3<f64>>, Vec<[usize; 4]>) {
        let nodes = vec![Vector3::zeros(), Vector3::x(), Vector3::y(), Vector3::z()];
        (nodes, vec![[0, 1, 2, 3]])
    }

    #[test]
    fn single_tet_surface_points_outward() {
        let (nodes, tets) = unit_tet();
        let m = TetMesh::new(
            nodes.clone(),
            tets,
            vec![Section::Back],
            [1.0, 0.0, 0.0],
            1.0,
            0.0,
        )
        .unwrap();
        assert_eq!(m.surface.len(), 4);
        let centroid = nodes.iter().sum::<Vector3<f64>>() / 4.0;
        for f in &m.surface {
            let [a, b, c] = f.map(|i| nodes[i]);
            let n = (b - a).cross(&(c - a));
            assert!(n.dot(&(a - centroid)) > 0.0, "face {f:?} points inward");
        }
    }

    #[test]
    fn inverted_and_degenerate_tets_are_rejected() {
        let one = |nodes: Vec<Vector3<f64>>, tet: [usize; 4]| {
            TetMesh::new(
                nodes,
                vec![tet],
                vec![Section::Back],
                [1.0, 0.0, 0.0],
                1.0,
                0.0,
            )
        };
        let (nodes, _) = unit_tet();
        assert!(matches!(
            one(nodes.clone(), [0, 2, 1, 3]),
            Err(MeshError::Inverted { tet: 0, .. })
        ));
        let flat = vec![
            Vector3::zeros(),
            Vector3::x(),
            Vector3::y(),
            Vector3::new(0.5, 0.5, 0.0),
        ];
        assert!(matches!(
            one(flat, [0, 1, 2, 3]),
            Err(MeshError::Degenerate { tet: 0, .. })
        ));
        assert!(matches!(
            one(nodes, [0, 1, 2, 7]),
            Err(MeshError::BadIndex { node: 7, .. })
        ));
    }

    #[test]
    fn unused_nodes_are_rejected() {
        let (mut nodes, tets) = unit_tet();
        nodes.push(Vector3::new(5.0, 5.0, 5.0));
        let m = TetMesh::new(nodes, tets, vec![Section::Back], [1.0, 0.0, 0.0], 1.0, 0.0);
        assert_eq!(
            m.unwrap_err(),
            MeshError::UnusedNodes { count: 1, first: 4 }
        );
    }

    #[test]
    fn radius_ratio_is_one_for_a_regular_tet_and_small_for_a_sliver() {
        let regular = [
            Vector3::new(1.0, 1.0, 1.0),
            Vector3::new(1.0, -1.0, -1.0),
            Vector3::new(-1.0, 1.0, -1.0),
            Vector3::new(-1.0, -1.0, 1.0),
        ];
        let q = |p: &[Vector3<f64>; 4]| radius_ratio(&p[0], &p[1], &p[2], &p[3]);
        assert!((q(&regular) - 1.0).abs() < 1e-12, "{}", q(&regular));
        // Scale and corner order do not matter.
        let scaled = regular.map(|p| p * 1e-3);
        assert!((q(&scaled) - 1.0).abs() < 1e-12);
        let swapped = [regular[0], regular[2], regular[1], regular[3]];
        assert!((q(&swapped) - 1.0).abs() < 1e-12);
        // The unit corner tet: 3 r_in / r_circ = 3 (3 - sqrt 3) / (3 + sqrt 3) / (sqrt 3 / 2).
        let (nodes, _) = unit_tet();
        let corner = [nodes[0], nodes[1], nodes[2], nodes[3]];
        let s3 = 3f64.sqrt();
        let expected = 3.0 * ((3.0 - s3) / 6.0) / (s3 / 2.0);
        assert!((q(&corner) - expected).abs() < 1e-12, "{}", q(&corner));
        // A sliver: four nearly coplanar corners of a square.
        let sliver = [
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(1.0, 0.0, 0.0),
            Vector3::new(1.0, 1.0, 0.01),
            Vector3::new(0.0, 1.0, 0.0),
        ];
        assert!(q(&sliver) < 0.05, "{}", q(&sliver));
        let flat = [sliver[0], sliver[1], Vector3::new(1.0, 1.0, 0.0), sliver[3]];
        assert_eq!(q(&flat), 0.0);
    }
}
