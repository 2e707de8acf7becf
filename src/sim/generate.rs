//! Procedural tetrahedral mesh of the paper's robot.
//!
//! The robot is a solid cylinder (no lumen) built from layers along its axis. Each layer is
//! the same cross-section: a centre node and `rings` concentric rings, ring k holding
//! `segments * k` nodes. Neighbouring layers are joined by triangular prisms, each split into
//! three tets with the minimum-index rule of Dompierre et al. (1999), which keeps shared quad
//! faces conforming. Layers are spaced finely (`fine_spacing_mm`) in the tendon and front
//! sections and grow geometrically (`growth`, up to `max_spacing_mm`) along the back end, so
//! the part of the back end that can leave the actuation box stays well resolved while the
//! part that never leaves it costs few nodes. The default gives 1599 nodes and 4392 tets,
//! close to the paper's Gmsh mesh (1920 nodes, 4728 tets). The prisms themselves are kept
//! ([`TetMesh::prisms`]): the integrator uses them as 6-node wedge elements (see `cell`),
//! which do not lock in bending; the tets are for display and for tools that need tets.

use super::mesh::{MeshError, Section, TetMesh, signed_volume};
use crate::util::units::mm_to_m;
use nalgebra::Vector3;

/// Shape and resolution of a generated robot (millimetres, as in the paper).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RobotGeometry {
    /// Length of the passive back end (mm).
    pub back_mm: f64,
    /// Length of the tendon-driven section (mm).
    pub tendon_mm: f64,
    /// Length of the front end (mm).
    pub front_mm: f64,
    /// Outer diameter (mm).
    pub diameter_mm: f64,
    /// Number of concentric node rings around the centre node of each layer.
    pub rings: usize,
    /// Nodes on the innermost ring; ring k has `segments * k`.
    pub segments: usize,
    /// Layer spacing in the tendon and front sections (mm).
    pub fine_spacing_mm: f64,
    /// Ratio between consecutive layer spacings along the back end.
    pub growth: f64,
    /// Largest layer spacing in the back end (mm).
    pub max_spacing_mm: f64,
}

impl Default for RobotGeometry {
    fn default() -> Self {
        Self {
            back_mm: 1000.0, // a length (1 m), not a conversion
            tendon_mm: 68.0,
            front_mm: 19.0,
            diameter_mm: 11.8,
            rings: 1,
            segments: 12,
            fine_spacing_mm: 2.0,
            growth: 1.04,
            max_spacing_mm: 60.0,
        }
    }
}

impl RobotGeometry {
    /// Checks that every value is usable ([`MeshError::Invalid`] names the first bad one).
    pub fn validate(&self) -> Result<(), MeshError> {
        let positive = [
            ("back_mm", self.back_mm),
            ("tendon_mm", self.tendon_mm),
            ("front_mm", self.front_mm),
            ("diameter_mm", self.diameter_mm),
            ("fine_spacing_mm", self.fine_spacing_mm),
            ("max_spacing_mm", self.max_spacing_mm),
        ];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(MeshError::Invalid(format!(
                    "robot geometry: {name} must be a positive number, got {v}"
                )));
            }
        }
        if !(self.growth.is_finite() && self.growth >= 1.0 && self.growth <= 2.0) {
            return Err(MeshError::Invalid(format!(
                "robot geometry: growth must be in [1, 2], got {}",
                self.growth
            )));
        }
        if self.rings == 0 || self.rings > 8 || self.segments < 3 || self.segments > 64 {
            return Err(MeshError::Invalid(
                "robot geometry: rings must be 1..=8 and segments 3..=64".into(),
            ));
        }
        Ok(())
    }

    /// Axial positions of the layers (m), from the proximal end (0) to the tip.
    pub fn layer_positions_m(&self) -> Vec<f64> {
        let back = self.back_mm;
        let distal = self.tendon_mm + self.front_mm;
        // Distal sections: uniform, with a layer exactly on the tendon/front boundary.
        let mut distal_z = uniform(back, back + self.tendon_mm, self.fine_spacing_mm);
        distal_z.extend(
            uniform(back + self.tendon_mm, back + distal, self.fine_spacing_mm)
                .into_iter()
                .skip(1),
        );
        // Back end: grow spacings proximally from the tendon junction, then fit them to length.
        let mut spacings = Vec::new();
        let (mut h, mut total) = (self.fine_spacing_mm, 0.0);
        while total + h < back {
            spacings.push(h);
            total += h;
            h = (h * self.growth).min(self.max_spacing_mm);
        }
        if spacings.is_empty() || back - total > 0.5 * h {
            spacings.push(back - total);
        } else if let Some(last) = spacings.last_mut() {
            *last += back - total;
        }
        let mut back_z = vec![back];
        for s in &spacings {
            let next = back_z.last().copied().unwrap_or(back) - s;
            back_z.push(next.max(0.0));
        }
        if let Some(first) = back_z.last_mut() {
            *first = 0.0;
        }
        back_z.reverse();
        back_z.pop(); // the junction layer is the first distal layer
        back_z.into_iter().chain(distal_z).map(mm_to_m).collect()
    }

    /// Builds the mesh.
    pub fn build(&self) -> Result<TetMesh, MeshError> {
        self.validate()?;
        let section_nodes = cross_section(self.rings, self.segments, self.radius_m());
        let triangles = triangulate_rings(self.rings, self.segments);
        let z = self.layer_positions_m();
        let per_layer = section_nodes.len();
        let mut nodes = Vec::with_capacity(per_layer * z.len());
        for &zl in &z {
            nodes.extend(section_nodes.iter().map(|p| Vector3::new(p[0], p[1], zl)));
        }
        let back_end = mm_to_m(self.back_mm);
        let tendon_end = mm_to_m(self.back_mm + self.tendon_mm);
        let mut tets = Vec::with_capacity(3 * triangles.len() * (z.len() - 1));
        let mut sections = Vec::with_capacity(tets.capacity());
        let mut prisms = Vec::with_capacity(triangles.len() * (z.len() - 1));
        for l in 0..z.len() - 1 {
            let mid = 0.5 * (z[l] + z[l + 1]);
            let section = if mid < back_end {
                Section::Back
            } else if mid < tendon_end {
                Section::Tendon
            } else {
                Section::Front
            };
            for tri in &triangles {
                let bottom = tri.map(|i| l * per_layer + i);
                let top = tri.map(|i| (l + 1) * per_layer + i);
                let wedge = [bottom[0], bottom[1], bottom[2], top[0], top[1], top[2]];
                prisms.push((wedge, section));
                for tet in split_prism(wedge) {
                    tets.push(orient(tet, &nodes));
                    sections.push(section);
                }
            }
        }
        let lengths = [self.back_mm, self.tendon_mm, self.front_mm].map(mm_to_m);
        TetMesh::new(nodes, tets, sections, lengths, self.radius_m(), 0.0)?.with_prisms(prisms)
    }

    /// Outer radius (m).
    fn radius_m(&self) -> f64 {
        mm_to_m(0.5 * self.diameter_mm)
    }
}

/// Points from `a` to `b` (inclusive) with spacing at most `h`.
fn uniform(a: f64, b: f64, h: f64) -> Vec<f64> {
    let n = ((b - a) / h).ceil().max(1.0) as usize;
    (0..=n).map(|i| a + (b - a) * i as f64 / n as f64).collect()
}

/// Cross-section node positions (m): the centre, then ring by ring, counter-clockwise from +x.
fn cross_section(rings: usize, segments: usize, radius: f64) -> Vec<[f64; 2]> {
    let mut pts = vec![[0.0, 0.0]];
    for k in 1..=rings {
        let r = radius * k as f64 / rings as f64;
        let n = segments * k;
        for j in 0..n {
            let a = std::f64::consts::TAU * j as f64 / n as f64;
            pts.push([r * a.cos(), r * a.sin()]);
        }
    }
    pts
}

/// Triangles of the cross-section (indices into `cross_section`), counter-clockwise.
fn triangulate_rings(rings: usize, segments: usize) -> Vec<[usize; 3]> {
    let mut tris = Vec::new();
    let mut inner: Vec<usize> = vec![0];
    let mut next = 1;
    for k in 1..=rings {
        let n = segments * k;
        let outer: Vec<usize> = (next..next + n).collect();
        next += n;
        if inner.len() == 1 {
            for j in 0..n {
                tris.push([inner[0], outer[j], outer[(j + 1) % n]]);
            }
        } else {
            zip_rings(&inner, &outer, &mut tris);
        }
        inner = outer;
    }
    tris
}

/// Joins two concentric rings (both starting at angle 0) with triangles, advancing along
/// whichever ring's next node comes first in angle.
fn zip_rings(inner: &[usize], outer: &[usize], tris: &mut Vec<[usize; 3]>) {
    let (ni, no) = (inner.len(), outer.len());
    let (mut i, mut o) = (0, 0);
    while i < ni || o < no {
        let next_i_angle = (i + 1) as f64 / ni as f64;
        let next_o_angle = (o + 1) as f64 / no as f64;
        if o < no && (i >= ni || next_o_angle <= next_i_angle) {
            tris.push([inner[i % ni], outer[o], outer[(o + 1) % no]]);
            o += 1;
        } else {
            tris.push([inner[i % ni], outer[o % no], inner[(i + 1) % ni]]);
            i += 1;
        }
    }
}

/// Splits a prism (bottom a b c, top d e f above them) into three tets so that each quad
/// face's diagonal passes through that face's smallest global index (Dompierre et al. 1999).
fn split_prism(v: [usize; 6]) -> [[usize; 4]; 3] {
    let min_pos = (0..6).min_by_key(|&i| v[i]).unwrap_or(0);
    // Reorder so that the minimum sits at position 0: flip top/bottom, then rotate.
    let flipped = if min_pos >= 3 {
        [v[3], v[4], v[5], v[0], v[1], v[2]]
    } else {
        v
    };
    let r = min_pos % 3;
    let p = [
        flipped[r],
        flipped[(r + 1) % 3],
        flipped[(r + 2) % 3],
        flipped[3 + r],
        flipped[3 + (r + 1) % 3],
        flipped[3 + (r + 2) % 3],
    ];
    if p[1].min(p[5]) < p[2].min(p[4]) {
        [
            [p[0], p[1], p[2], p[5]],
            [p[0], p[1], p[5], p[4]],
            [p[0], p[4], p[5], p[3]],
        ]
    } else {
        [
            [p[0], p[1], p[2], p[4]],
            [p[0], p[4], p[2], p[5]],
            [p[0], p[4], p[5], p[3]],
        ]
    }
}

/// Swaps two corners if needed so the tet has positive volume.
fn orient(t: [usize; 4], nodes: &[Vector3<f64>]) -> [usize; 4] {
    if signed_volume(&nodes[t[0]], &nodes[t[1]], &nodes[t[2]], &nodes[t[3]]) < 0.0 {
        [t[0], t[2], t[1], t[3]]
    } else {
        t
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_mesh_is_close_to_the_papers_size() {
        let m = RobotGeometry::default().build().unwrap();
        assert!(
            (1500..=2500).contains(&m.nodes.len()),
            "nodes {}",
            m.nodes.len()
        );
        assert!(
            (4000..=6000).contains(&m.tets.len()),
            "tets {}",
            m.tets.len()
        );
        let volume: f64 = m
            .tets
            .iter()
            .map(|t| {
                signed_volume(
                    &m.nodes[t[0]],
                    &m.nodes[t[1]],
                    &m.nodes[t[2]],
                    &m.nodes[t[3]],
                )
            })
            .sum();
        // A 12-gon inscribed in the circle: area (n/2) r^2 sin(2 pi / n).
        let r = 5.9e-3; // the default radius (m), a literal
        let expected = 6.0 * r * r * (std::f64::consts::TAU / 12.0).sin() * 1.087;
        assert!(
            (volume - expected).abs() < 1e-6 * expected,
            "{volume} vs {expected}"
        );
    }

    #[test]
    fn surface_is_closed_and_refined_meshes_build() {
        for (rings, segments) in [(1, 12), (2, 6), (3, 8)] {
            let g = RobotGeometry {
                back_mm: 30.0,
                rings,
                segments,
                ..Default::default()
            };
            let m = g.build().unwrap();
            // Closed 2-manifold: every surface edge is shared by exactly two triangles.
            let mut edges = std::collections::HashMap::new();
            for t in &m.surface {
                for k in 0..3 {
                    let (a, b) = (t[k], t[(k + 1) % 3]);
                    *edges.entry((a.min(b), a.max(b))).or_insert(0) += 1;
                }
            }
            assert!(
                edges.values().all(|&c| c == 2),
                "rings {rings} segments {segments}"
            );
        }
    }
}
