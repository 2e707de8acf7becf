//! The finite elements the integrator uses ("cells"): corotational quadrature points with a
//! mean-dilatation volumetric energy.
//!
//! A cell has up to ten nodes and a few quadrature points p, each with its shape-function
//! gradients g_pa = ∇N_a (rest frame, 1/m) and its weight w_p (m³). Its energy is
//!
//! ψ = Σ_p w_p μ ‖F_p − R_p‖² + λ/2 V θ̄²,  θ̄ = (1/V) Σ_p w_p tr(R_pᵀ F_p − I),
//!
//! with F_p = Σ_a x_a ⊗ g_pa and R_p the rotation of its polar decomposition: the
//! fixed-corotated material at each point (small strain in the rotated frame, exact
//! under large rotation), with the λ part on the cell's volume-averaged dilatation θ̄. With
//! R_p polar, f_a = −Σ_p w_p R_p (2μ ε_p + λ θ̄ I) g_pa (ε_p = sym(R_pᵀF_p) − I) is the exact
//! gradient, so the forces are conservative; the tests check it by finite differences.
//!
//! Two kinds of cell:
//! - **Prism** (the generated robot): the 6-node wedge, linear on the cross-section's
//!   triangle times linear along the axis. Its shape functions hold the bending field
//!   u_z ∝ x·z that one ring of linear tets cannot (why those lock: physics notes). It is
//!   integrated at three in-plane points on its axial mid-plane: one axial point removes the
//!   parasitic transverse shear of pure bending (γ_xz ∝ z − z_mid vanishes there), as
//!   reduced integration does for the bilinear quad, and three in-plane points still leave
//!   only the six rigid modes (`prism_has_only_rigid_zero_modes` checks it).
//! - **Quadratic tet** (loaded Gmsh tets, `tet10`): each linear tet of the file gets a node
//!   at the middle of each edge, and the 10-node tet's linear strain holds the bending
//!   field. Linear tets, even grouped three by three under one dilatation (the treatment
//!   they had before), lock: on the shipped Gmsh robot the cantilever was 29 % too stiff
//!   and the tendon angle 8–9.5 % short. The price is about five times the nodes of the
//!   file, so a loaded mesh steps slower than the generated wedges of the same size.

#![allow(non_snake_case)] // F, R: the notation of the derivation

mod prism;
#[cfg(test)]
mod tests;
mod tet10;

pub use tet10::TET10_EDGES;

use super::mesh::Section;
use nalgebra::{Matrix3, Vector3};
use prism::{TRIANGLE_POINTS, prism_jacobian, prism_node_volumes, prism_shape_derivatives};

/// Most quadrature points of a cell: three in a wedge, four in a quadratic tet.
pub const MAX_POINTS: usize = 4;

/// Most nodes of a cell: six in a wedge, ten in a quadratic tet.
pub const MAX_NODES: usize = 10;

/// One quadrature point: the gradient of each of its cell's shape functions that is not
/// zero there (by node slot in the cell), and its weight.
#[derive(Clone, Debug)]
pub struct QuadPoint {
    /// (slot of the node in the cell, ∇N at this point in the rest frame (1/m)).
    pub corners: Vec<(usize, Vector3<f64>)>,
    /// Quadrature weight: the rest volume this point stands for (m³).
    pub weight_m3: f64,
}

/// A finite element of the integrator (see the module docs).
#[derive(Clone, Debug)]
pub struct Cell {
    /// Node indices (world order).
    pub nodes: Vec<usize>,
    /// Rest positions of the nodes (m), world frame at insertion 0.
    pub rest: Vec<Vector3<f64>>,
    /// Quadrature points.
    pub points: Vec<QuadPoint>,
    /// Rest volume V (m³).
    pub volume_m3: f64,
    /// Lumped mass share of each node: ∫ N_a dV (m³), summing to V.
    pub node_volume_m3: Vec<f64>,
    /// Index of the first point's rotation in the world's rotation list.
    pub first_point: usize,
    /// Which part of the robot the cell belongs to.
    pub section: Section,
}

/// A cell whose rest geometry cannot be used (inverted or degenerate).
#[derive(Debug, Clone, PartialEq)]
pub struct BadCell {
    /// Determinant of the rest Jacobian at the point that failed (m³ per reference volume).
    pub det: f64,
}

impl Cell {
    /// The 6-node wedge on bottom triangle (n0, n1, n2) and top (n3, n4, n5), node 3 above
    /// node 0 and so on. Its orientation is fixed here: a wedge whose bottom triangle turns
    /// clockwise seen from its top is mirrored.
    pub fn prism(
        nodes: [usize; 6],
        positions: &[Vector3<f64>],
        section: Section,
    ) -> Result<Self, BadCell> {
        let nodes = if prism_jacobian(&nodes.map(|i| positions[i]), [1.0 / 3.0, 1.0 / 3.0, 0.0])
            .determinant()
            < 0.0
        {
            [nodes[0], nodes[2], nodes[1], nodes[3], nodes[5], nodes[4]]
        } else {
            nodes
        };
        let rest = nodes.map(|i| positions[i]);
        let mut points = Vec::with_capacity(3);
        for [xi, eta] in TRIANGLE_POINTS {
            let J = prism_jacobian(&rest, [xi, eta, 0.0]);
            let det = J.determinant();
            let Some(J_inv_t) = J.try_inverse().map(|m| m.transpose()).filter(|_| det > 0.0) else {
                return Err(BadCell { det });
            };
            let corners = (0..6)
                .map(|a| (a, J_inv_t * prism_shape_derivatives(a, [xi, eta, 0.0])))
                .collect();
            // Reference wedge: triangle area 1/2 × axial length 2; three points of 1/6 each
            // in the triangle, one of weight 2 along the axis.
            points.push(QuadPoint {
                corners,
                weight_m3: det * (1.0 / 6.0) * 2.0,
            });
        }
        let node_volume_m3 = prism_node_volumes(&rest);
        Ok(Self {
            nodes: nodes.to_vec(),
            volume_m3: node_volume_m3.iter().sum(),
            rest: rest.to_vec(),
            points,
            node_volume_m3,
            first_point: 0,
            section,
        })
    }

    /// Deformation gradient F_p = Σ_a x_a ⊗ g_pa at point `p`.
    #[inline]
    pub fn deformation_gradient(&self, p: &QuadPoint, x: &[Vector3<f64>]) -> Matrix3<f64> {
        p.corners
            .iter()
            .map(|(a, g)| x[self.nodes[*a]] * g.transpose())
            .sum()
    }

    /// The smallest node index (cells are sorted by it, so those touching the first `free`
    /// nodes are a prefix).
    pub fn min_node(&self) -> usize {
        self.nodes.iter().copied().min().unwrap_or(0)
    }

    /// Internal force terms of a generalised local displacement, added into `out` (one per
    /// node slot): out_a += Σ_p R_p (2μ w_p ε_p + λ w_p θ̄ I) g_pa with the local
    /// displacement u_pa = R_pᵀ y_a − c X_a. With y = x and c = 1 this is minus the elastic
    /// force; the integrator passes combinations of positions and velocities (see
    /// `world::assemble`). Returns the mean dilatation θ̄.
    #[inline(always)]
    pub fn add_stress_forces(
        &self,
        rots: &[Matrix3<f64>],
        y: impl Fn(usize) -> Vector3<f64>,
        c: f64,
        mu: f64,
        lambda: f64,
        out: &mut [Vector3<f64>],
    ) -> f64 {
        // Each node's terms once, not once per point that reads it.
        let n = self.nodes.len();
        let ys: [Vector3<f64>; MAX_NODES] =
            std::array::from_fn(|a| if a < n { y(a) } else { Vector3::zeros() });
        let rest_c: [Vector3<f64>; MAX_NODES] =
            std::array::from_fn(|a| self.rest.get(a).map_or(Vector3::zeros(), |r| r * c));
        let mut strains = [Matrix3::zeros(); MAX_POINTS];
        let mut theta = 0.0;
        for (k, (p, R)) in self.points.iter().zip(rots).take(MAX_POINTS).enumerate() {
            let Rt = R.transpose();
            let H: Matrix3<f64> = p
                .corners
                .iter()
                .map(|(a, g)| (Rt * ys[*a] - rest_c[*a]) * g.transpose())
                .sum();
            let eps = 0.5 * (H + H.transpose());
            theta += p.weight_m3 * eps.trace();
            strains[k] = eps;
        }
        let theta = theta / self.volume_m3;
        for (k, (p, R)) in self.points.iter().zip(rots).enumerate() {
            let s = R * (strains[k] * (2.0 * mu) + Matrix3::identity() * (lambda * theta));
            for (a, g) in &p.corners {
                out[*a] += s * g * p.weight_m3;
            }
        }
        theta
    }

    /// The cell's warped material stiffness R K Rᵀ (μ part), scaled by `coef`, into the
    /// upper block triangle of `blocks` (n × n, row-major by node slot), and the volumetric
    /// coupling vectors c_a = Σ_p w_p R_p g_pa into `c` (the λ part is λ/V c cᵀ). It is the
    /// Jacobian of [`Cell::add_stress_forces`] with the rotations held fixed.
    #[inline(always)]
    pub fn add_stiffness_blocks(
        &self,
        rots: &[Matrix3<f64>],
        mu: f64,
        coef: f64,
        blocks: &mut [Matrix3<f64>],
        c: &mut [Vector3<f64>],
    ) {
        let n = self.nodes.len();
        for (p, R) in self.points.iter().zip(rots) {
            let g_hat: [Vector3<f64>; MAX_NODES] =
                std::array::from_fn(|k| p.corners.get(k).map_or(Vector3::zeros(), |(_, g)| R * g));
            let coef = coef * mu * p.weight_m3;
            for (i, (sa, ga)) in p.corners.iter().enumerate() {
                for (j, (sb, gb)) in p.corners.iter().enumerate().skip(i) {
                    let block =
                        (Matrix3::identity() * ga.dot(gb) + g_hat[j] * g_hat[i].transpose()) * coef;
                    if sa <= sb {
                        blocks[sa * n + sb] += block;
                    } else {
                        blocks[sb * n + sa] += block.transpose();
                    }
                }
                c[*sa] += g_hat[i] * p.weight_m3;
            }
        }
    }

    /// The stress (geometric) stiffness at positions `x`, scaled by `coef`, added into the
    /// upper block triangle of `blocks`: the part of the exact tangent that the warped
    /// material stiffness leaves out, the derivative of each point's polar rotation times
    /// its stress. With S = RᵀF and the polar variation δR = R ω×,
    /// (tr S I − S) ω = vee(RᵀδF − δFᵀR), the block between corners a and b, in the point's
    /// rotated frame, is w_p (μ((g_a·g_b) I − g_b g_aᵀ) + (g_a×) T (g_b×)) with
    /// T = (2μ − λθ̄)(tr S I − S)⁻¹: zero at rest, symmetric, and (like the physics)
    /// negative in compression. `rots` must be polar at `x`. With `positive_only` each
    /// point's part keeps only its positive semidefinite part (the negative eigenvalues of
    /// N = μ I − T set to zero), so the blocks are positive semidefinite in any state.
    #[allow(clippy::too_many_arguments)] // the kernel's inputs, each a plain number or slice
    pub fn add_stress_stiffness_blocks(
        &self,
        rots: &[Matrix3<f64>],
        x: &[Vector3<f64>],
        mu: f64,
        lambda: f64,
        coef: f64,
        positive_only: bool,
        blocks: &mut [Matrix3<f64>],
    ) {
        let n = self.nodes.len();
        let theta = self.mean_dilatation(x, rots);
        for (p, R) in self.points.iter().zip(rots) {
            let S = R.transpose() * self.deformation_gradient(p, x);
            let S = 0.5 * (S + S.transpose());
            let Some(m_inv) = (Matrix3::identity() * S.trace() - S).try_inverse() else {
                continue; // tr S I − S is singular only for a collapsed point
            };
            // (a×)ᵀ(b×) = (a·b) I − b aᵀ and a× T b× = −(a×)ᵀ T (b×), so the local block
            // is (g_a×)ᵀ N (g_b×) with N = μ I − T: the point's part is PSD iff N is.
            let N = Matrix3::identity() * mu - m_inv * (2.0 * mu - lambda * theta);
            let N = if positive_only { positive_part(N) } else { N };
            // In the world frame: R (g×) Rᵀ = (R g)×, so N and the gradients turn once.
            let N_world = R * N * R.transpose() * (coef * p.weight_m3);
            let g_cross: [Matrix3<f64>; MAX_NODES] = std::array::from_fn(|k| {
                p.corners
                    .get(k)
                    .map_or(Matrix3::zeros(), |(_, g)| (R * g).cross_matrix())
            });
            for (i, (sa, _)) in p.corners.iter().enumerate() {
                let left = g_cross[i].transpose() * N_world;
                for (j, (sb, _)) in p.corners.iter().enumerate().skip(i) {
                    let block = left * g_cross[j];
                    if sa <= sb {
                        blocks[sa * n + sb] += block;
                    } else {
                        blocks[sb * n + sa] += block.transpose();
                    }
                }
            }
        }
    }

    /// The mean dilatation θ̄ = (1/V) Σ_p w_p tr(R_pᵀ F_p − I) at positions `x`.
    pub fn mean_dilatation(&self, x: &[Vector3<f64>], rots: &[Matrix3<f64>]) -> f64 {
        self.points
            .iter()
            .zip(rots)
            .map(|(p, R)| {
                p.weight_m3 * ((R.transpose() * self.deformation_gradient(p, x)).trace() - 3.0)
            })
            .sum::<f64>()
            / self.volume_m3
    }

    /// Elastic energy (J) at positions `x` with point rotations `rots` (polar at `x` for the
    /// true energy).
    pub fn energy(&self, x: &[Vector3<f64>], rots: &[Matrix3<f64>], mu: f64, lambda: f64) -> f64 {
        let mut deviatoric = 0.0;
        let mut theta = 0.0;
        for (p, R) in self.points.iter().zip(rots) {
            let S = R.transpose() * self.deformation_gradient(p, x);
            let eps = 0.5 * (S + S.transpose()) - Matrix3::identity();
            deviatoric += p.weight_m3 * mu * eps.norm_squared();
            theta += p.weight_m3 * eps.trace();
        }
        deviatoric + 0.5 * lambda * theta * theta / self.volume_m3
    }
}

/// The positive semidefinite part of a symmetric 3×3 matrix: its negative eigenvalues set
/// to zero.
fn positive_part(n: Matrix3<f64>) -> Matrix3<f64> {
    let eig = n.symmetric_eigen();
    let mut out = Matrix3::zeros();
    for (k, &value) in eig.eigenvalues.iter().enumerate() {
        if value > 0.0 {
            let e = eig.eigenvectors.column(k);
            out += e * e.transpose() * value;
        }
    }
    out
}
