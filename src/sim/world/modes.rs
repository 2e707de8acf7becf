//! Vibration modes of the robot linearised about its current pose: K_t φ = ω² M φ over the
//! nodes outside the box, with K_t the exact tangent stiffness (the cells' warped material
//! stiffness, their stress stiffness and the taut cables' geometric stiffness) and M the
//! lumped mass.
//!
//! The control step (1/30 s) cannot resolve the second bending mode of the hanging robot
//! (tens of Hz), so frequencies are measured here, not from a simulated swing. The lowest
//! modes come from subspace iteration (Bathe): block inverse iteration with the sparse
//! Cholesky factor of K_t and a Rayleigh–Ritz step on the subspace, until the wanted
//! eigenvalues stop moving. Bending modes are told apart from torsion and axial ones by how
//! much of their kinetic energy is lateral motion of the cross-sections' centres, and the
//! two bending directions' near-equal pairs are counted once.

use super::World;
use super::assemble::{
    assemble_cable_stiffness, cell_blocks, cell_rotations, rotation_matrices, scatter_cell,
};
use crate::sim::error::SimError;
use faer::Mat;
use nalgebra::{DMatrix, Vector3};

/// Subspace iterations at most.
const MAX_ITERATIONS: usize = 200;

/// The wanted eigenvalues have converged when none moves by more than this, relatively.
const EIGEN_TOLERANCE: f64 = 1e-10;

/// A mode is a bending mode when at least this share of its kinetic energy is lateral
/// motion of its cross-sections' centres (torsion and axial modes have almost none).
const BENDING_SHARE: f64 = 0.5;

/// Two bending frequencies closer than this (relative) are one x/y pair.
const PAIR_TOLERANCE: f64 = 0.02;

/// Width of the axial bins that stand for cross-sections (m; 0.5 mm), for meshes without
/// layers.
const SECTION_BIN_M: f64 = 0.5e-3;

impl World {
    /// The lowest `count` bending frequencies (Hz) of the robot linearised about its current
    /// pose, each pair of bending directions counted once (see the module docs). Fails when
    /// the pose is not stable (the tangent stiffness is not positive definite).
    pub fn bending_frequencies_hz(&mut self, count: usize) -> Result<Vec<f64>, SimError> {
        let free = self.model.free_nodes(self.state.insert_mm);
        self.assemble_tangent(free)?;
        let dim = 3 * free;
        let width = (4 * count + 8).min(dim);
        let (values, vectors) = self.lowest_modes(free, width, 2 * count + 4)?;
        let mut bending: Vec<f64> = Vec::new();
        for (k, &omega2) in values.iter().enumerate() {
            if self.bending_share(free, &vectors.column(k).into_owned()) < BENDING_SHARE {
                continue;
            }
            let hz = omega2.max(0.0).sqrt() / std::f64::consts::TAU;
            match bending.last() {
                Some(&last) if hz - last <= PAIR_TOLERANCE * last => {}
                _ => bending.push(hz),
            }
        }
        bending.truncate(count);
        Ok(bending)
    }

    /// Assembles K_t of the first `free` nodes into the world's system matrix and
    /// factorizes it.
    fn assemble_tangent(&mut self, free: usize) -> Result<(), SimError> {
        let model = self.model.clone();
        let m = &*model;
        let (st, w) = (&self.state, &mut self.work);
        w.matrix.begin(&m.pattern, 3 * free, &m.mass, 0.0);
        rotation_matrices(m, &st.point_rot, free, &mut w.start_rot);
        for (k, cell) in m.cells[..m.active_cells(free)].iter().enumerate() {
            let r = cell_rotations(cell, &w.start_rot);
            cell_blocks(m, (&mut w.cell_blocks, &mut w.cell_c), cell, r, 1.0);
            cell.add_stress_stiffness_blocks(
                r,
                &st.x,
                m.mu,
                m.lambda,
                1.0,
                false,
                &mut w.cell_blocks,
            );
            scatter_cell(m, w, k, cell, m.lambda);
        }
        assemble_cable_stiffness(m, &st.x, &st.tension_n, 1.0, w);
        w.matrix.factorize(&m.pattern).map_err(|e| {
            SimError::Scene(format!(
                "the pose is not stable, so it has no vibration modes: the tangent stiffness is not positive definite ({e})"
            ))
        })
    }

    /// The `wanted` lowest eigenpairs (ω², mass-normalised vectors as columns) of the
    /// factorized K_t and M, by subspace iteration on `width` vectors.
    fn lowest_modes(
        &mut self,
        free: usize,
        width: usize,
        wanted: usize,
    ) -> Result<(Vec<f64>, DMatrix<f64>), SimError> {
        let dim = 3 * free;
        let mass: Vec<f64> = (0..dim).map(|j| self.model.mass[j / 3]).collect();
        // A deterministic start that is not orthogonal to any low mode.
        let mut x = DMatrix::from_fn(dim, width, |i, j| {
            ((i as f64 + 1.0) * (j as f64 + 1.0) * 0.618_033_988_75).sin()
        });
        let mut previous = vec![f64::INFINITY; wanted.min(width)];
        for _ in 0..MAX_ITERATIONS {
            // Y = K⁻¹ M X.
            let mut rhs = Mat::<f64>::from_fn(dim, width, |i, j| mass[i] * x[(i, j)]);
            self.work.matrix.solve_in_place(rhs.as_mut());
            let y = DMatrix::from_fn(dim, width, |i, j| rhs[(i, j)]);
            // Rayleigh–Ritz: K̂ = Yᵀ K Y = Yᵀ M X, M̂ = Yᵀ M Y.
            let my = DMatrix::from_fn(dim, width, |i, j| mass[i] * y[(i, j)]);
            let k_hat = y.transpose() * DMatrix::from_fn(dim, width, |i, j| mass[i] * x[(i, j)]);
            let m_hat = y.transpose() * &my;
            let (values, z) = generalized_eigen(&k_hat, &m_hat)
                .ok_or_else(|| SimError::Scene("the vibration modes' subspace collapsed".into()))?;
            x = &y * z;
            let converged = values
                .iter()
                .zip(&previous)
                .all(|(v, p)| (v - p).abs() <= EIGEN_TOLERANCE * v.abs());
            previous = values[..previous.len()].to_vec();
            if converged {
                return Ok((values, x));
            }
        }
        Err(SimError::Scene(format!(
            "the vibration modes did not converge in {MAX_ITERATIONS} subspace iterations"
        )))
    }

    /// The share of a mode's kinetic energy that is lateral motion of its cross-sections'
    /// centres (nodes binned by their axial material coordinate).
    fn bending_share(&self, free: usize, phi: &nalgebra::DVector<f64>) -> f64 {
        let m = &self.model;
        let axis = m.axis;
        let mut sections: std::collections::BTreeMap<i64, (f64, Vector3<f64>)> = Default::default();
        let mut total = 0.0;
        for i in 0..free {
            let v = Vector3::new(phi[3 * i], phi[3 * i + 1], phi[3 * i + 2]);
            total += m.mass[i] * v.norm_squared();
            let bin = (m.s[i] / SECTION_BIN_M).round() as i64;
            let entry = sections.entry(bin).or_insert((0.0, Vector3::zeros()));
            entry.0 += m.mass[i];
            entry.1 += v * m.mass[i];
        }
        let lateral: f64 = sections
            .values()
            .map(|(mass, momentum)| {
                let centre = momentum / *mass;
                let lat = centre - axis * axis.dot(&centre);
                mass * lat.norm_squared()
            })
            .sum();
        if total > 0.0 { lateral / total } else { 0.0 }
    }
}

/// Eigenvalues (ascending) and M̂-orthonormal eigenvectors of K̂ z = μ M̂ z, for symmetric
/// K̂ and positive definite M̂.
fn generalized_eigen(k: &DMatrix<f64>, m: &DMatrix<f64>) -> Option<(Vec<f64>, DMatrix<f64>)> {
    let m = (m + m.transpose()) * 0.5;
    let l = m.cholesky()?.l();
    let l_inv = l.clone().try_inverse()?;
    let c = &l_inv * ((k + k.transpose()) * 0.5) * l_inv.transpose();
    let n = c.nrows();
    let eig = c.symmetric_eigen();
    let mut order: Vec<usize> = (0..eig.eigenvalues.len()).collect();
    order.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
    let values = order.iter().map(|&k| eig.eigenvalues[k]).collect();
    let vectors = l_inv.transpose()
        * DMatrix::from_fn(n, order.len(), |i, j| eig.eigenvectors[(i, order[j])]);
    Some((values, vectors))
}
