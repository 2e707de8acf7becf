//! Tendons as cables through the mesh, behaving like SoftRobots' `CableConstraint`.
//!
//! A cable is a polyline of points fixed in the material (each coupled to a whole
//! cross-section: see [`MaterialPoint`]), running parallel to the axis at distance r from
//! the proximal end of the tendon section to its anchor at the section's distal end, so
//! its forces are internal to the robot. Its controlled value is the displacement
//! δ = L_rest - L (mm in reports). One scalar tension λ ≥ 0 per cable: the cable only
//! pulls, and a command that would need pushing leaves it slack. The tension acts as
//! f = -λ ∇L, i.e. each middle point is pulled along unit(prev - cur) + unit(next - cur) as
//! through frictionless eyelets.

use nalgebra::{Matrix3, Matrix4, Vector3, Vector4};

/// A point attached to the material as a weighted combination of nodes.
///
/// Cable points and the tip are attached to a whole cross-section with the minimum-norm
/// weights that reproduce linear displacement fields (a distributing coupling, like
/// Nastran's RBE3): a cable force then spreads over the section as a force plus a moment,
/// as through the rigid spacer disks that guide a real endoscope's tendons, instead of
/// indenting one tet (a point load in a soft 3-D body has no mesh-independent answer).
#[derive(Clone, Debug, PartialEq)]
pub struct MaterialPoint {
    /// Nodes (world numbering).
    pub nodes: Vec<usize>,
    /// Weights (sum to 1).
    pub weights: Vec<f64>,
}

impl MaterialPoint {
    /// Current position from node positions.
    #[inline]
    pub fn position(&self, x: &[Vector3<f64>]) -> Vector3<f64> {
        self.nodes
            .iter()
            .zip(&self.weights)
            .map(|(&n, &w)| x[n] * w)
            .sum()
    }

    /// Minimum-norm weights over the cross-section `nodes` (robot-frame rest positions
    /// `section`, axis +z) that place the point at `p` and reproduce every linear field
    /// across it: Σ w = 1, Σ w x = p. A section whose nodes share one axial coordinate (a
    /// layer of the generated mesh) fixes only the lateral position, Σ w (x, y) = (p.x, p.y),
    /// and the point lies in that layer. A slab of an unstructured mesh also fixes z: the
    /// slab's mean z is not p.z in general (at the distal face of a quadratic-tet mesh the
    /// slab holds the face's nodes and the mid-edge nodes behind it, and the tip sat 0.55 mm
    /// short of the face of the 120 mm Gmsh fixture).
    pub fn coupling(nodes: Vec<usize>, section: &[Vector3<f64>], p: &Vector3<f64>) -> Self {
        let n = nodes.len() as f64;
        let (mean, m) = moments(&nodes, section);
        let in_plane = m.fixed_view::<2, 2>(0, 0).into_owned();
        let lateral_spread = in_plane.symmetric_eigenvalues().min().max(0.0);
        let weights = if m[(2, 2)] > AXIAL_SPREAD_FLOOR * lateral_spread {
            let t = m.try_inverse().unwrap_or_else(Matrix3::zeros) * (p - mean);
            nodes
                .iter()
                .map(|&i| 1.0 / n + (section[i] - mean).dot(&t))
                .collect()
        } else {
            let t = in_plane
                .try_inverse()
                .unwrap_or_else(nalgebra::Matrix2::zeros)
                * (p.xy() - mean.xy());
            nodes
                .iter()
                .map(|&i| 1.0 / n + (section[i].xy() - mean.xy()).dot(&t))
                .collect()
        };
        Self { nodes, weights }
    }

    /// Smallest in-plane spread (m) of a cross-section: √(λ_min / n) of its second moment.
    pub fn section_spread(nodes: &[usize], section: &[Vector3<f64>]) -> f64 {
        let (_, m) = moments(nodes, section);
        let in_plane = m.fixed_view::<2, 2>(0, 0).into_owned();
        (in_plane.symmetric_eigenvalues().min().max(0.0) / nodes.len().max(1) as f64).sqrt()
    }
}

/// Axial second moment, relative to the smallest lateral one, below which a section counts
/// as one layer (a millionth of the spread, squared: rounding, not geometry).
const AXIAL_SPREAD_FLOOR: f64 = 1e-12;

/// Centroid and second moment of the nodes' positions.
fn moments(nodes: &[usize], section: &[Vector3<f64>]) -> (Vector3<f64>, Matrix3<f64>) {
    let n = nodes.len().max(1) as f64;
    let mean = nodes.iter().map(|&i| section[i]).sum::<Vector3<f64>>() / n;
    let mut m = Matrix3::zeros();
    for &i in nodes {
        let d = section[i] - mean;
        m += d * d.transpose();
    }
    (mean, m)
}

/// One cable: its points from the pull end to the anchor, and its rest length (m).
#[derive(Clone, Debug)]
pub struct Cable {
    /// Cable points, proximal first.
    pub points: Vec<MaterialPoint>,
    /// Length at rest (m).
    pub rest_length_m: f64,
}

/// Sparse row of the cable-length Jacobian: (node, dL/dx_node).
pub type CableGradient = Vec<(usize, Vector3<f64>)>;

impl Cable {
    /// Builds a cable and measures its rest length.
    pub fn new(points: Vec<MaterialPoint>, rest: &[Vector3<f64>]) -> Self {
        let mut c = Self {
            points,
            rest_length_m: 0.0,
        };
        c.rest_length_m = c.length(rest);
        c
    }

    /// Current length (m).
    pub fn length(&self, x: &[Vector3<f64>]) -> f64 {
        let p: Vec<_> = self.points.iter().map(|m| m.position(x)).collect();
        p.windows(2).map(|w| (w[1] - w[0]).norm()).sum()
    }

    /// Length and its gradient with respect to node positions (entries may repeat a node).
    pub fn length_and_gradient(&self, x: &[Vector3<f64>], grad: &mut CableGradient) -> f64 {
        grad.clear();
        let p: Vec<_> = self.points.iter().map(|m| m.position(x)).collect();
        let mut length = 0.0;
        let mut dl = vec![Vector3::zeros(); p.len()];
        for j in 0..p.len().saturating_sub(1) {
            let d = p[j + 1] - p[j];
            let n = d.norm();
            length += n;
            if n > 1e-15 {
                let u = d / n;
                dl[j] -= u;
                dl[j + 1] += u;
            }
        }
        for (m, g) in self.points.iter().zip(&dl) {
            for (&node, &w) in m.nodes.iter().zip(&m.weights) {
                grad.push((node, g * w));
            }
        }
        length
    }
}

/// Solves the 4-cable complementarity problem w = q + W λ, w ≥ 0, λ ≥ 0, wᵀλ = 0, where
/// `active` marks cables that may carry tension. W is symmetric positive definite, so the
/// solution is unique; it is found by enumerating the active sets (16 at most).
pub fn solve_cable_lcp(w: &Matrix4<f64>, q: &Vector4<f64>, active: [bool; 4]) -> Vector4<f64> {
    let tol = 1e-12 * (1.0 + q.amax());
    let mut best = Vector4::zeros();
    let mut best_violation = f64::INFINITY;
    for mask in 0u32..16 {
        if (0..4).any(|k| mask & (1 << k) != 0 && !active[k]) {
            continue;
        }
        let set = |k: usize| mask & (1 << k) != 0;
        let mut m = Matrix4::identity();
        let mut rhs = Vector4::zeros();
        for i in 0..4 {
            if set(i) {
                rhs[i] = -q[i];
                for j in 0..4 {
                    m[(i, j)] = if set(j) { w[(i, j)] } else { 0.0 };
                }
            }
        }
        let Some(lambda) = m.lu().solve(&rhs) else {
            continue;
        };
        let slack = q + w * lambda;
        let violation = (0..4)
            .map(|k| {
                if set(k) {
                    (-lambda[k]).max(0.0)
                } else {
                    (-slack[k]).max(0.0)
                }
            })
            .fold(0.0, f64::max);
        if violation <= tol {
            return lambda;
        }
        if violation < best_violation {
            best_violation = violation;
            best = lambda.map(|l| l.max(0.0));
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lcp_pulls_only_cables_that_need_it() {
        let w = Matrix4::new(
            2.0, 0.5, 0.0, -0.5, 0.5, 2.0, 0.5, 0.0, 0.0, 0.5, 2.0, 0.5, -0.5, 0.0, 0.5, 2.0,
        );
        // Cable 0 must shorten (q < 0), cable 2 is already short enough (q > 0).
        let q = Vector4::new(-1.0, 0.2, 0.3, 0.1);
        let l = solve_cable_lcp(&w, &q, [true; 4]);
        let s = q + w * l;
        for k in 0..4 {
            assert!(
                l[k] >= 0.0 && s[k] >= -1e-12 && (l[k] * s[k]).abs() < 1e-12,
                "{l} {s}"
            );
        }
        assert!(l[0] > 0.0 && l[2] == 0.0);
    }

    #[test]
    fn cable_gradient_matches_finite_differences() {
        let x = vec![
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(0.1, 0.02, 1.0),
            Vector3::new(0.3, -0.1, 2.0),
            Vector3::new(0.2, 0.4, 2.5),
        ];
        let pt = |a: usize, b: usize, t: f64| MaterialPoint {
            nodes: vec![a, b],
            weights: vec![1.0 - t, t],
        };
        let cable = Cable::new(vec![pt(0, 1, 0.2), pt(1, 2, 0.5), pt(2, 3, 0.9)], &x);
        let mut g = Vec::new();
        cable.length_and_gradient(&x, &mut g);
        for node in 0..4 {
            for c in 0..3 {
                let analytic: f64 = g
                    .iter()
                    .filter(|(n, _)| *n == node)
                    .map(|(_, v)| v[c])
                    .sum();
                let (mut xp, mut xm) = (x.clone(), x.clone());
                xp[node][c] += 1e-7;
                xm[node][c] -= 1e-7;
                let fd = (cable.length(&xp) - cable.length(&xm)) / 2e-7;
                assert!(
                    (fd - analytic).abs() < 1e-6,
                    "node {node} c {c}: {fd} vs {analytic}"
                );
            }
        }
    }
}
