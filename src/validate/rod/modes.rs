//! Linearised vibration modes about an equilibrium: [`ClampedRod::modes`] solves
//! K_t φ = ω² M φ, and Rayleigh damping turns each ω into a damping ratio and an amplitude
//! ratio per period.
//!
//! K_t is the Hessian of the total potential at the equilibrium, so it holds the geometric
//! stiffness of the prestress (gravity's tension in a hanging rod, its compression in a
//! standing one, the tendon's tension). A taut tendon is held at its length (the motor
//! does not move), so the modes are those of the rod constrained to ∇ℓ·φ = 0, found in the
//! complement of ∇ℓ. M is the consistent mass of linear elements, translational (ρA) and
//! rotary (ρI). The problem is solved as M φ = (1/ω²) K_t φ after a Cholesky factorisation
//! of K_t, so the lowest modes come out accurately even when shear and rotary inertia make
//! the highest ones extremely stiff; a K_t that is not positive definite means the
//! equilibrium is unstable and has no modes.
//!
//! Each mode is classified by where its kinetic energy goes: translations along the
//! section normal (axial) or across it (bending).

use super::assembly::{State, assemble, node_weights};
use super::clamped::{ClampedRod, Mesh};
use super::error::RodError;
use super::statics::StaticSolution;
use crate::sim::config::Material;
use nalgebra::{DMatrix, DVector, SymmetricEigen, Vector2};
use std::f64::consts::TAU;

/// Whether a mode mostly stretches the rod or mostly bends it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ModeKind {
    /// More than half its translational kinetic energy across the sections.
    Bending,
    /// More than half along the section normals.
    Axial,
}

/// One linearised mode.
#[derive(Clone, Debug, PartialEq)]
pub struct Mode {
    /// ω (rad/s).
    pub angular_frequency_rad_s: f64,
    /// f = ω/2π (Hz).
    pub frequency_hz: f64,
    /// Bending or axial.
    pub kind: ModeKind,
    /// Share of the translational kinetic energy along the section normals (0 to 1).
    pub axial_fraction: f64,
    /// (δx, δy, δθ) of each node, clamp included, scaled so the largest translation is 1.
    pub shape: Vec<[f64; 3]>,
}

impl Mode {
    /// The mode's damping ratio under the material's Rayleigh damping.
    pub fn damping_ratio(&self, material: &Material) -> f64 {
        rayleigh_damping_ratio(
            material.rayleigh_mass_per_s,
            material.rayleigh_stiffness_s,
            self.angular_frequency_rad_s,
        )
    }

    /// The amplitude ratio from one period to the next under the material's damping.
    pub fn decay_per_period(&self, material: &Material) -> Option<f64> {
        decay_per_period(self.damping_ratio(material))
    }
}

/// Modal damping ratio of Rayleigh damping C = α M + β_K K at angular frequency ω:
/// ζ = α/(2ω) + β_K ω/2.
pub fn rayleigh_damping_ratio(mass_per_s: f64, stiffness_s: f64, omega_rad_s: f64) -> f64 {
    mass_per_s / (2.0 * omega_rad_s) + stiffness_s * omega_rad_s / 2.0
}

/// Ratio of successive amplitude peaks, one damped period apart, exp(−2πζ/√(1−ζ²));
/// `None` when ζ ≥ 1 (no oscillation) or ζ < 0.
pub fn decay_per_period(damping_ratio: f64) -> Option<f64> {
    let z = damping_ratio;
    (0.0..1.0)
        .contains(&z)
        .then(|| (-TAU * z / (1.0 - z * z).sqrt()).exp())
}

impl ClampedRod {
    /// All linearised modes about `equilibrium` (a [`StaticSolution`] of this rod), lowest
    /// first.
    pub fn modes(&self, equilibrium: &StaticSolution) -> Result<Vec<Mode>, RodError> {
        let mesh = self.mesh()?;
        if equilibrium.arc_length_m != mesh.arc_length {
            return Err(RodError::Input(
                "the equilibrium belongs to another rod".into(),
            ));
        }
        let state = equilibrium.state();
        let sys = assemble(self, &mesh, &state, 1.0);
        let stiffness = (&sys.tangent + sys.tangent.transpose()) * 0.5;
        let mass = mass_matrix(self, &mesh);
        let taut = equilibrium.tension_n > 0.0;
        let held = taut.then(|| Reflector::new(&sys.tendon_gradient));
        let (k, m) = match &held {
            Some(q) => (q.reduce(&stiffness), q.reduce(&mass)),
            None => (stiffness, mass),
        };
        let pairs = generalized_eigen(k, &m)?;
        let weights = node_weights(self, &mesh);
        let mut modes: Vec<Mode> = pairs
            .into_iter()
            .map(|(omega, phi)| {
                let phi = held.as_ref().map_or(phi.clone(), |q| q.expand(&phi));
                mode(omega, &phi, &state, &weights)
            })
            .collect();
        modes.sort_by(|a, b| {
            a.angular_frequency_rad_s
                .total_cmp(&b.angular_frequency_rad_s)
        });
        Ok(modes)
    }

    /// The `count` lowest bending frequencies (Hz) about `equilibrium`.
    pub fn bending_frequencies_hz(
        &self,
        equilibrium: &StaticSolution,
        count: usize,
    ) -> Result<Vec<f64>, RodError> {
        let modes = self.modes(equilibrium)?;
        let bending = modes.iter().filter(|m| m.kind == ModeKind::Bending);
        Ok(bending.take(count).map(|m| m.frequency_hz).collect())
    }
}

/// Consistent mass of linear elements: ρA h/6 [2 1; 1 2] on x and on y, ρI h/6 [2 1; 1 2]
/// on θ.
fn mass_matrix(rod: &ClampedRod, mesh: &Mesh) -> DMatrix<f64> {
    let n = mesh.dofs();
    let per_length = [
        rod.section.mass_per_length_kg_m(),
        rod.section.mass_per_length_kg_m(),
        rod.section.rotary_inertia_per_length_kg_m(),
    ];
    let mut m = DMatrix::zeros(n, n);
    for (e, h) in mesh.element_length.iter().enumerate() {
        for (comp, mu) in per_length.iter().enumerate() {
            let ends = [mesh.global_dof(e, comp), mesh.global_dof(e, 3 + comp)];
            for (a, ga) in ends.iter().enumerate() {
                for (b, gb) in ends.iter().enumerate() {
                    if let (Some(ga), Some(gb)) = (ga, gb) {
                        m[(*ga, *gb)] += mu * h / 6.0 * if a == b { 2.0 } else { 1.0 };
                    }
                }
            }
        }
    }
    m
}

/// (ω, φ) of K φ = ω² M φ for K symmetric positive definite and M symmetric positive
/// semi-definite, via M φ = μ K φ with μ = 1/ω².
fn generalized_eigen(
    k: DMatrix<f64>,
    m: &DMatrix<f64>,
) -> Result<Vec<(f64, DVector<f64>)>, RodError> {
    let chol = k.cholesky().ok_or_else(|| {
        RodError::Unstable("the tangent stiffness is not positive definite".into())
    })?;
    let l = chol.l();
    let left = l
        .solve_lower_triangular(m)
        .expect("a Cholesky factor is invertible");
    let a = l
        .solve_lower_triangular(&left.transpose())
        .expect("a Cholesky factor is invertible");
    let eigen = SymmetricEigen::new((&a + a.transpose()) * 0.5);
    let pairs = eigen
        .eigenvalues
        .iter()
        .zip(eigen.eigenvectors.column_iter());
    Ok(pairs
        .filter(|(mu, _)| **mu > 0.0)
        .map(|(mu, v)| {
            let phi = l
                .tr_solve_lower_triangular(&v.into_owned())
                .expect("invertible");
            (1.0 / mu.sqrt(), phi)
        })
        .collect())
}

/// A Householder reflector Q whose first column is along the tendon gradient g, so its
/// other columns span the motions that keep the cable's length.
struct Reflector {
    v: DVector<f64>,
    beta: f64,
}

impl Reflector {
    fn new(g: &DVector<f64>) -> Self {
        let mut v = g.clone();
        v[0] += g[0].signum() * g.norm();
        let beta = 2.0 / v.norm_squared();
        Self { v, beta }
    }

    /// Qᵀ A Q without its first row and column.
    fn reduce(&self, a: &DMatrix<f64>) -> DMatrix<f64> {
        let av = a * &self.v;
        let aq = a - av * self.v.transpose() * self.beta;
        let vaq = self.v.transpose() * &aq;
        let qaq = &aq - &self.v * vaq * self.beta;
        let n = a.nrows();
        qaq.view((1, 1), (n - 1, n - 1)).into_owned()
    }

    /// Q [0; ψ].
    fn expand(&self, psi: &DVector<f64>) -> DVector<f64> {
        let mut full = DVector::zeros(psi.len() + 1);
        full.rows_mut(1, psi.len()).copy_from(psi);
        let along = self.v.dot(&full) * self.beta;
        full - &self.v * along
    }
}

/// Builds a [`Mode`]: classifies φ by its kinetic energy along the section normals and
/// normalises it.
fn mode(omega: f64, phi: &DVector<f64>, state: &State, weights: &[f64]) -> Mode {
    let (mut along, mut total, mut largest) = (0.0, 0.0, 0.0_f64);
    let mut shape = vec![[0.0; 3]];
    for node in 1..state.x.len() {
        let k = 3 * (node - 1);
        let u = Vector2::new(phi[k], phi[k + 1]);
        let normal = Vector2::new(state.theta[node].cos(), state.theta[node].sin());
        along += weights[node] * u.dot(&normal).powi(2);
        total += weights[node] * u.norm_squared();
        largest = largest.max(u.norm());
        shape.push([phi[k], phi[k + 1], phi[k + 2]]);
    }
    let scale = if largest > 0.0 { 1.0 / largest } else { 1.0 };
    let axial_fraction = if total > 0.0 { along / total } else { 0.0 };
    Mode {
        angular_frequency_rad_s: omega,
        frequency_hz: omega / TAU,
        kind: if axial_fraction > 0.5 {
            ModeKind::Axial
        } else {
            ModeKind::Bending
        },
        axial_fraction,
        shape: shape.into_iter().map(|s| s.map(|c| c * scale)).collect(),
    }
}
