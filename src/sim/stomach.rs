//! The simplified rigid stomach of the paper's contact scene (Fig. 7c–7f), generated as
//! a closed, consistently oriented triangle surface at human scale.
//!
//! The cavity is an implicit solid: the esophagus, a vertical tube on the insertion axis
//! that rises into the actuation box (where contact is off) and is closed there, smoothly
//! joined at the cardia to a J-shaped bag swept along a centreline with a varying radius:
//! fundus (above and beside the cardia), body, antrum, and a narrow pyloric outlet that is
//! closed. Its surface is extracted by marching tetrahedra on a regular grid (the cube
//! split along its diagonal into six tetrahedra, consistent across neighbours), so it is
//! watertight by construction; each triangle is oriented along the field's gradient, so
//! the normals point out of the cavity (away from the robot).
//!
//! Default dimensions (mm, world frame: origin at the box exit, z up, the robot entering
//! along −z): esophagus radius 11 from z = +40 (inside the box) down to the cardia at
//! z ≈ −90; the bag runs from the fundus at (−25, 0, −80) through the body (radius 45 at
//! z = −130) and the antrum at (45, 0, −215) to the pylorus at (85, 0, −190), radius 10.
//! Overall 160 × 90 × 294 mm (the bag 195 mm tall) with a volume of 0.97 L, as an adult stomach
//! (greater curvature about 30 cm, capacity about 1 L).

use super::surface::TriSurface;
use std::collections::HashMap;

/// Shape parameters of the generated stomach (mm).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct StomachShape {
    /// Esophagus radius.
    pub esophagus_radius_mm: f64,
    /// Top of the esophagus (inside the actuation box, z > 0).
    pub esophagus_top_z_mm: f64,
    /// Where the esophagus tube ends inside the bag.
    pub esophagus_bottom_z_mm: f64,
    /// Centreline of the bag from fundus to pylorus: (point, radius).
    pub centerline_mm: Vec<([f64; 3], f64)>,
    /// Blend radius of the esophagus–bag junction (the cardia).
    pub blend_mm: f64,
}

impl Default for StomachShape {
    fn default() -> Self {
        Self {
            esophagus_radius_mm: 11.0,
            esophagus_top_z_mm: 40.0,
            esophagus_bottom_z_mm: -95.0,
            centerline_mm: vec![
                ([-25.0, 0.0, -80.0], 32.0),  // fundus
                ([-20.0, 0.0, -130.0], 45.0), // upper body
                ([-5.0, 0.0, -180.0], 42.0),  // lower body
                ([45.0, 0.0, -215.0], 28.0),  // antrum
                ([85.0, 0.0, -190.0], 10.0),  // pyloric canal (closed end)
            ],
            blend_mm: 12.0,
        }
    }
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

/// Polynomial smooth minimum (blend width k).
fn smooth_min(a: f64, b: f64, k: f64) -> f64 {
    let h = (k - (a - b).abs()).max(0.0) / k;
    a.min(b) - h * h * k * 0.25
}

impl StomachShape {
    /// Signed field of the cavity (mm, approximately a distance): negative inside.
    pub fn field(&self, p: [f64; 3]) -> f64 {
        // Esophagus: a vertical capsule on the z axis.
        let z = p[2].clamp(self.esophagus_bottom_z_mm, self.esophagus_top_z_mm);
        let eso = norm([p[0], p[1], p[2] - z]) - self.esophagus_radius_mm;
        // Bag: spheres swept along the centreline with linearly varying radius.
        let mut bag = f64::INFINITY;
        for w in self.centerline_mm.windows(2) {
            let ((a, ra), (b, rb)) = (w[0], w[1]);
            let ab = sub(b, a);
            let t = (dot(sub(p, a), ab) / dot(ab, ab)).clamp(0.0, 1.0);
            let c = [a[0] + t * ab[0], a[1] + t * ab[1], a[2] + t * ab[2]];
            bag = bag.min(norm(sub(p, c)) - (ra + t * (rb - ra)));
        }
        smooth_min(eso, bag, self.blend_mm)
    }

    /// The axis-aligned box that contains the cavity with a margin (mm).
    pub fn bounds_mm(&self) -> ([f64; 3], [f64; 3]) {
        let mut lo = [
            -self.esophagus_radius_mm,
            -self.esophagus_radius_mm,
            self.esophagus_bottom_z_mm,
        ];
        let mut hi = [
            self.esophagus_radius_mm,
            self.esophagus_radius_mm,
            self.esophagus_top_z_mm,
        ];
        for (c, r) in &self.centerline_mm {
            for k in 0..3 {
                lo[k] = lo[k].min(c[k] - r);
                hi[k] = hi[k].max(c[k] + r);
            }
        }
        let m = self.blend_mm + 3.0;
        (lo.map(|v| v - m), hi.map(|v| v + m))
    }

    /// The cavity's surface by marching tetrahedra with grid spacing `cell_mm`.
    pub fn surface(&self, cell_mm: f64) -> TriSurface {
        let (lo, hi) = self.bounds_mm();
        marching_tetrahedra(&|p| self.field(p), lo, hi, cell_mm)
    }
}

/// The six tetrahedra of a unit cube along its main diagonal (corner bits x=1, y=2, z=4).
const CUBE_TETS: [[usize; 4]; 6] = [
    [0, 1, 3, 7],
    [0, 1, 5, 7],
    [0, 2, 3, 7],
    [0, 2, 6, 7],
    [0, 4, 5, 7],
    [0, 4, 6, 7],
];

/// The zero level set of `f` (negative inside) in the box [lo, hi], as a closed surface
/// with normals along +∇f, when the set stays inside the box.
pub fn marching_tetrahedra(
    f: &dyn Fn([f64; 3]) -> f64,
    lo: [f64; 3],
    hi: [f64; 3],
    cell_mm: f64,
) -> TriSurface {
    let n = [0, 1, 2].map(|k| ((hi[k] - lo[k]) / cell_mm).ceil() as usize + 1);
    let point = |i: usize, j: usize, k: usize| {
        [
            lo[0] + i as f64 * cell_mm,
            lo[1] + j as f64 * cell_mm,
            lo[2] + k as f64 * cell_mm,
        ]
    };
    let id = |i: usize, j: usize, k: usize| (k * n[1] + j) * n[0] + i;
    // Values on the grid; exact zeros are nudged outside so no vertex sits on a grid point.
    let mut values = vec![0.0; n[0] * n[1] * n[2]];
    for k in 0..n[2] {
        for j in 0..n[1] {
            for i in 0..n[0] {
                let v = f(point(i, j, k));
                values[id(i, j, k)] = if v.abs() < 1e-9 { 1e-9 } else { v };
            }
        }
    }
    let mut surface = TriSurface::default();
    let mut edge_vertex: HashMap<(usize, usize), u32> = HashMap::new();
    let mut vertex_on =
        |a: (usize, [f64; 3], f64), b: (usize, [f64; 3], f64), s: &mut TriSurface| {
            let key = (a.0.min(b.0), a.0.max(b.0));
            *edge_vertex.entry(key).or_insert_with(|| {
                // Kept off the grid points so no triangle degenerates.
                let t = (a.2 / (a.2 - b.2)).clamp(0.02, 0.98);
                s.vertices_mm
                    .push([0, 1, 2].map(|c| a.1[c] + t * (b.1[c] - a.1[c])));
                (s.vertices_mm.len() - 1) as u32
            })
        };
    for k in 0..n[2] - 1 {
        for j in 0..n[1] - 1 {
            for i in 0..n[0] - 1 {
                let corner = |c: usize| {
                    let (di, dj, dk) = (c & 1, (c >> 1) & 1, (c >> 2) & 1);
                    let g = id(i + di, j + dj, k + dk);
                    (g, point(i + di, j + dj, k + dk), values[g])
                };
                for tet in CUBE_TETS {
                    let c = tet.map(corner);
                    let inside: Vec<usize> = (0..4).filter(|&q| c[q].2 < 0.0).collect();
                    if inside.is_empty() || inside.len() == 4 {
                        continue;
                    }
                    let outside: Vec<usize> = (0..4).filter(|&q| c[q].2 >= 0.0).collect();
                    let grad = tet_gradient(&c);
                    let mut polygon = Vec::new();
                    match inside.len() {
                        1 | 3 => {
                            let (lone, others) = if inside.len() == 1 {
                                (inside[0], outside)
                            } else {
                                (outside[0], inside)
                            };
                            for o in others {
                                polygon.push(vertex_on(c[lone], c[o], &mut surface));
                            }
                        }
                        _ => {
                            let (a, b, x, y) = (inside[0], inside[1], outside[0], outside[1]);
                            for (p, q) in [(a, x), (a, y), (b, y), (b, x)] {
                                polygon.push(vertex_on(c[p], c[q], &mut surface));
                            }
                        }
                    }
                    for t in 1..polygon.len() - 1 {
                        let mut tri = [polygon[0], polygon[t], polygon[t + 1]];
                        let [pa, pb, pc] = tri.map(|v| surface.vertices_mm[v as usize]);
                        let (u, v) = (sub(pb, pa), sub(pc, pa));
                        let normal = [
                            u[1] * v[2] - u[2] * v[1],
                            u[2] * v[0] - u[0] * v[2],
                            u[0] * v[1] - u[1] * v[0],
                        ];
                        if dot(normal, grad) < 0.0 {
                            tri.swap(1, 2);
                        }
                        surface.triangles.push(tri);
                    }
                }
            }
        }
    }
    surface
}

/// Gradient of the linear interpolant of a tetrahedron's corner values.
fn tet_gradient(c: &[(usize, [f64; 3], f64); 4]) -> [f64; 3] {
    let m = nalgebra::Matrix3::from_rows(&[1, 2, 3].map(|q| {
        let d = sub(c[q].1, c[0].1);
        nalgebra::RowVector3::new(d[0], d[1], d[2])
    }));
    let rhs = nalgebra::Vector3::new(c[1].2 - c[0].2, c[2].2 - c[0].2, c[3].2 - c[0].2);
    let g = m.try_inverse().map(|inv| inv * rhs).unwrap_or_default();
    [g[0], g[1], g[2]]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_sphere_comes_out_closed_outward_and_of_the_right_volume() {
        let r = 10.0;
        let s = marching_tetrahedra(&|p| norm(p) - r, [-12.0; 3], [12.0; 3], 1.0);
        s.validate().unwrap();
        assert_eq!(s.boundary_edges(), 0);
        let exact = 4.0 / 3.0 * std::f64::consts::PI * r * r * r;
        let v = s.signed_volume_mm3();
        assert!((v / exact - 1.0).abs() < 0.02, "volume {v} vs {exact}");
    }
}
