//! The finite elements the integrator uses ("cells"): corotational quadrature points with a
//! mean-dilatation volumetric energy.
//!
//! A cell has up to six nodes and a few quadrature points p, each with its shape-function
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
//! - **Tet patch** (loaded Gmsh tets): up to three face-adjacent linear tets, one point each
//!   (its constant gradient), sharing one mean dilatation: the volumetric treatment the
//!   prisms get, on meshes that have no prisms.

#![allow(non_snake_case)] // F, R: the notation of the derivation

mod prism;

use super::mesh::Section;
use nalgebra::{Matrix3, Vector3};
use prism::{TRIANGLE_POINTS, prism_jacobian, prism_node_volumes, prism_shape_derivatives};

/// Most quadrature points of a cell: three in a wedge, one per tet in a patch of at most
/// three tets.
pub const MAX_POINTS: usize = 3;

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

    /// A patch of positively oriented linear tets sharing one mean dilatation; only the
    /// first [`MAX_POINTS`] tets are used (callers group at most that many).
    pub fn tet_patch(tets: &[[usize; 4]], positions: &[Vector3<f64>], section: Section) -> Self {
        let tets = &tets[..tets.len().min(MAX_POINTS)];
        let mut nodes: Vec<usize> = tets.iter().flatten().copied().collect();
        nodes.sort_unstable();
        nodes.dedup();
        let mut node_volume_m3 = vec![0.0; nodes.len()];
        let points = tets
            .iter()
            .map(|tet| {
                let x = tet.map(|i| positions[i]);
                let Dm = Matrix3::from_columns(&[x[1] - x[0], x[2] - x[0], x[3] - x[0]]);
                let volume = Dm.determinant() / 6.0;
                let Dm_inv = Dm.try_inverse().unwrap_or_else(Matrix3::zeros);
                let g: [Vector3<f64>; 3] = [0, 1, 2].map(|r| Dm_inv.row(r).transpose());
                let grads = [-(g[0] + g[1] + g[2]), g[0], g[1], g[2]];
                let corners = tet
                    .iter()
                    .zip(grads)
                    .map(|(n, grad)| {
                        let slot = nodes.binary_search(n).unwrap_or(0);
                        node_volume_m3[slot] += volume / 4.0;
                        (slot, grad)
                    })
                    .collect();
                QuadPoint {
                    corners,
                    weight_m3: volume,
                }
            })
            .collect::<Vec<_>>();
        Self {
            rest: nodes.iter().map(|&i| positions[i]).collect(),
            volume_m3: points.iter().map(|p| p.weight_m3).sum(),
            nodes,
            points,
            node_volume_m3,
            first_point: 0,
            section,
        }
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
    pub fn add_stress_forces(
        &self,
        rots: &[Matrix3<f64>],
        y: impl Fn(usize) -> Vector3<f64>,
        c: f64,
        mu: f64,
        lambda: f64,
        out: &mut [Vector3<f64>],
    ) -> f64 {
        let mut strains = [Matrix3::zeros(); MAX_POINTS];
        let mut theta = 0.0;
        for (k, (p, R)) in self.points.iter().zip(rots).take(MAX_POINTS).enumerate() {
            let Rt = R.transpose();
            let H: Matrix3<f64> = p
                .corners
                .iter()
                .map(|(a, g)| (Rt * y(*a) - self.rest[*a] * c) * g.transpose())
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
            let g_hat: [Vector3<f64>; 6] =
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
    /// negative in compression. `rots` must be polar at `x`.
    #[allow(clippy::too_many_arguments)] // the kernel's inputs, each a plain number or slice
    pub fn add_stress_stiffness_blocks(
        &self,
        rots: &[Matrix3<f64>],
        x: &[Vector3<f64>],
        mu: f64,
        lambda: f64,
        coef: f64,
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
            let T = m_inv * (2.0 * mu - lambda * theta);
            let w = coef * p.weight_m3;
            for (i, (sa, ga)) in p.corners.iter().enumerate() {
                for (sb, gb) in p.corners.iter().skip(i) {
                    let local = (Matrix3::identity() * ga.dot(gb) - gb * ga.transpose()) * mu
                        + ga.cross_matrix() * T * gb.cross_matrix();
                    let block = R * local * R.transpose() * w;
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::fem::{extract_rotation, lame};
    use nalgebra::{DMatrix, Rotation3, UnitQuaternion};
    use rand::{Rng, SeedableRng};

    /// A right wedge of about 2 mm with a slightly irregular triangle (metre literals).
    fn wedge() -> Vec<Vector3<f64>> {
        let tri = [[0.0, 0.0], [2.1e-3, 0.2e-3], [0.4e-3, 1.9e-3]];
        let mut x: Vec<_> = tri.iter().map(|p| Vector3::new(p[0], p[1], 0.0)).collect();
        x.extend(tri.iter().map(|p| Vector3::new(p[0], p[1], 1.8e-3)));
        x
    }

    fn polar_rotations(cell: &Cell, x: &[Vector3<f64>]) -> Vec<Matrix3<f64>> {
        cell.points
            .iter()
            .map(|p| {
                let mut q = UnitQuaternion::identity();
                extract_rotation(&cell.deformation_gradient(p, x), &mut q, 200);
                *q.to_rotation_matrix().matrix()
            })
            .collect()
    }

    fn energy_at(cell: &Cell, x: &[Vector3<f64>], mu: f64, lambda: f64) -> f64 {
        cell.energy(x, &polar_rotations(cell, x), mu, lambda)
    }

    fn forces_at(cell: &Cell, x: &[Vector3<f64>], mu: f64, lambda: f64) -> Vec<Vector3<f64>> {
        let rots = polar_rotations(cell, x);
        let mut out = vec![Vector3::zeros(); cell.nodes.len()];
        cell.add_stress_forces(&rots, |a| x[cell.nodes[a]], 1.0, mu, lambda, &mut out);
        out.iter().map(|f| -f).collect()
    }

    /// Block (a, b) of the whole stiffness from the upper block triangle and the λ/V c cᵀ
    /// coupling.
    fn full_block(
        blocks: &[Matrix3<f64>],
        c: &[Vector3<f64>],
        n: usize,
        lambda_per_volume: f64,
        a: usize,
        b: usize,
    ) -> Matrix3<f64> {
        let k = if a <= b {
            blocks[a * n + b]
        } else {
            blocks[b * n + a].transpose()
        };
        k + c[a] * c[b].transpose() * lambda_per_volume
    }

    fn cells() -> Vec<(Cell, Vec<Vector3<f64>>)> {
        let x = wedge();
        let prism = Cell::prism([0, 1, 2, 3, 4, 5], &x, Section::Tendon).unwrap();
        // The same wedge as three tets sharing one dilatation.
        let tets = [[0, 1, 2, 5], [0, 1, 5, 4], [0, 4, 5, 3]];
        let patch = Cell::tet_patch(&tets, &x, Section::Tendon);
        vec![(prism, x.clone()), (patch, x)]
    }

    /// Finite differences of the energy, the patch's mean dilatation included: the forces
    /// the integrator uses are its exact gradient under large rotation.
    #[test]
    fn forces_are_minus_the_energy_gradient() {
        let (mu, lambda) = lame(1e6, 0.45);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        for (cell, rest) in cells() {
            for _ in 0..10 {
                let rot = Rotation3::from_scaled_axis(Vector3::from_fn(|_, _| {
                    rng.random_range(-2.0..2.0)
                }));
                let x: Vec<_> = rest
                    .iter()
                    .map(|p| rot * p + Vector3::from_fn(|_, _| rng.random_range(-2e-4..2e-4)))
                    .collect();
                let f = forces_at(&cell, &x, mu, lambda);
                let scale = f.iter().map(|v| v.norm()).fold(0.0, f64::max);
                let h = 1e-9;
                for a in 0..cell.nodes.len() {
                    for c in 0..3 {
                        let (mut xp, mut xm) = (x.clone(), x.clone());
                        xp[cell.nodes[a]][c] += h;
                        xm[cell.nodes[a]][c] -= h;
                        let fd = -(energy_at(&cell, &xp, mu, lambda)
                            - energy_at(&cell, &xm, mu, lambda))
                            / (2.0 * h);
                        assert!(
                            (fd - f[a][c]).abs() < 1e-5 * scale,
                            "node {a} axis {c}: fd {fd} vs {}",
                            f[a][c]
                        );
                    }
                }
            }
        }
    }

    /// With the rotations held fixed, the stiffness blocks (with the λ coupling) are the
    /// Jacobian of the stress forces: the system matrix is the residual's derivative.
    #[test]
    fn stiffness_blocks_are_the_jacobian_at_fixed_rotations() {
        let (mu, lambda) = lame(1e6, 0.45);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        for (cell, rest) in cells() {
            let rot = Rotation3::from_scaled_axis(Vector3::new(0.4, -1.3, 0.8));
            let x: Vec<_> = rest
                .iter()
                .map(|p| rot * p + Vector3::from_fn(|_, _| rng.random_range(-2e-4..2e-4)))
                .collect();
            let n = cell.nodes.len();
            let rots = polar_rotations(&cell, &x);
            let mut blocks = vec![Matrix3::zeros(); n * n];
            let mut c = vec![Vector3::zeros(); n];
            cell.add_stiffness_blocks(&rots, mu, 1.0, &mut blocks, &mut c);
            let block =
                |a: usize, b: usize| full_block(&blocks, &c, n, lambda / cell.volume_m3, a, b);
            let forces = |y: &[Vector3<f64>]| {
                let mut out = vec![Vector3::zeros(); n];
                cell.add_stress_forces(&rots, |a| y[cell.nodes[a]], 1.0, mu, lambda, &mut out);
                out
            };
            let h = 1e-8;
            let scale = (0..n).map(|a| block(a, a).norm()).fold(0.0, f64::max);
            for b in 0..n {
                for col in 0..3 {
                    let (mut xp, mut xm) = (x.clone(), x.clone());
                    xp[cell.nodes[b]][col] += h;
                    xm[cell.nodes[b]][col] -= h;
                    let (fp, fm) = (forces(&xp), forces(&xm));
                    for a in 0..n {
                        let fd = (fp[a] - fm[a]) / (2.0 * h);
                        let k = block(a, b).column(col).into_owned();
                        assert!(
                            (fd - k).norm() < 1e-6 * scale,
                            "block ({a},{b}) column {col}: fd {fd} vs {k}"
                        );
                    }
                }
            }
        }
    }

    /// Material plus stress stiffness plus the λ coupling is the exact Jacobian of the
    /// forces (finite differences), stretched or compressed, under large rotation.
    #[test]
    fn material_and_stress_stiffness_are_the_force_jacobian() {
        let (mu, lambda) = lame(1e6, 0.45);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        for (cell, rest) in cells() {
            for stretch in [1.02, 0.97] {
                let rot = Rotation3::from_scaled_axis(Vector3::from_fn(|_, _| {
                    rng.random_range(-2.0..2.0)
                }));
                let f = Matrix3::identity() * stretch
                    + Matrix3::from_fn(|_, _| rng.random_range(-0.01..0.01));
                let x: Vec<_> = rest.iter().map(|p| rot * (f * p)).collect();
                let n = cell.nodes.len();
                let rots = polar_rotations(&cell, &x);
                let mut blocks = vec![Matrix3::zeros(); n * n];
                let mut c = vec![Vector3::zeros(); n];
                cell.add_stiffness_blocks(&rots, mu, 1.0, &mut blocks, &mut c);
                cell.add_stress_stiffness_blocks(&rots, &x, mu, lambda, 1.0, &mut blocks);
                let block =
                    |a: usize, b: usize| full_block(&blocks, &c, n, lambda / cell.volume_m3, a, b);
                let h = 1e-8;
                let scale = (0..n).map(|a| block(a, a).norm()).fold(0.0, f64::max);
                for b in 0..n {
                    for col in 0..3 {
                        let (mut xp, mut xm) = (x.clone(), x.clone());
                        xp[cell.nodes[b]][col] += h;
                        xm[cell.nodes[b]][col] -= h;
                        let fp = forces_at(&cell, &xp, mu, lambda);
                        let fm = forces_at(&cell, &xm, mu, lambda);
                        for a in 0..n {
                            let fd = -(fp[a] - fm[a]) / (2.0 * h);
                            let k = block(a, b).column(col).into_owned();
                            assert!(
                                (fd - k).norm() < 1e-5 * scale,
                                "stretch {stretch} block ({a},{b}) column {col}: fd {fd} vs {k}"
                            );
                        }
                    }
                }
            }
        }
    }

    /// The rest stiffness (the Jacobian of the stress forces at rest) of one wedge, by
    /// columns.
    fn rest_stiffness(cell: &Cell, mu: f64, lambda: f64) -> DMatrix<f64> {
        let n = 3 * cell.nodes.len();
        let rots = vec![Matrix3::identity(); cell.points.len()];
        DMatrix::from_fn(n, n, |r, c| {
            let mut out = vec![Vector3::zeros(); cell.nodes.len()];
            let unit = |a: usize| {
                let mut v = Vector3::zeros();
                if a == c / 3 {
                    v[c % 3] = 1.0;
                }
                v
            };
            cell.add_stress_forces(&rots, unit, 0.0, mu, lambda, &mut out);
            out[r / 3][r % 3]
        })
    }

    /// Reduced axial integration must not admit hourglass modes: exactly six zero
    /// eigenvalues (the rigid motions), the rest clearly positive.
    #[test]
    fn prism_has_only_rigid_zero_modes() {
        let (mu, lambda) = lame(1e6, 0.45);
        let (cell, _) = cells().remove(0);
        let k = rest_stiffness(&cell, mu, lambda);
        assert!(
            (&k - k.transpose()).norm() < 1e-9 * k.norm(),
            "not symmetric"
        );
        let mut eig: Vec<f64> = k.symmetric_eigenvalues().iter().copied().collect();
        eig.sort_by(f64::total_cmp);
        let largest = eig[eig.len() - 1];
        assert!(eig[..6].iter().all(|e| e.abs() < 1e-9 * largest), "{eig:?}");
        assert!(eig[6] > 1e-3 * largest, "a spurious soft mode: {eig:?}");
    }

    /// The wedge holds pure bending (u_z = −κ x z, u_x = κ z²/2 at the nodes, ν = 0) at its
    /// exact energy: no parasitic shear, so it does not lock in bending.
    #[test]
    fn prism_bends_without_parasitic_shear() {
        let (mu, lambda) = lame(1e6, 0.0);
        let x0 = wedge();
        let kappa = 1.0; // 1/m: a gentle curvature
        let bent: Vec<_> = x0
            .iter()
            .map(|p| p + Vector3::new(0.5 * kappa * p.z * p.z, 0.0, -kappa * p.x * p.z))
            .collect();
        let (prism, _) = cells().remove(0);
        let rots = vec![Matrix3::identity(); 3];
        // Exact energy of the bending field ε_zz = −κ x (ν = 0): ∫ E/2 κ² x² dV.
        let young = 1e6;
        let exact: f64 = {
            let tri = [x0[0], x0[1], x0[2]];
            let area = 0.5 * (tri[1] - tri[0]).cross(&(tri[2] - tri[0])).norm();
            let xx = (tri.iter().map(|p| p.x * p.x).sum::<f64>()
                + (tri[0].x * tri[1].x + tri[1].x * tri[2].x + tri[0].x * tri[2].x))
                / 6.0;
            0.5 * young * kappa * kappa * xx * area * 1.8e-3
        };
        let e = prism.energy(&bent, &rots, mu, lambda);
        assert!((e / exact - 1.0).abs() < 0.02, "wedge {e} vs exact {exact}");
    }
}
