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

use super::assembly::{State, assemble, material_stiffness, node_weights};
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
    /// Share of the mode's stiffness φᵀK_tφ that is material stiffness (the rest is the
    /// geometric stiffness of gravity and tension): 1 without prestress, well under 1 for a
    /// long hanging rod, whose swing gravity stiffens.
    pub material_fraction: f64,
    /// (δx, δy, δθ) of each node, clamp included, scaled so the largest translation is 1.
    pub shape: Vec<[f64; 3]>,
}

/// Which stiffness the Rayleigh term β_K K multiplies.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DampedStiffness {
    /// The whole tangent K_t of the modes: ζ = α/(2ω) + β_K ω/2.
    Tangent,
    /// The material stiffness only, as endonav's corotational FEM does (its element
    /// stiffness, rotated, without geometric terms): ζ = α/(2ω) + β_K ω f/2, with f the
    /// mode's [`Mode::material_fraction`].
    Material,
}

impl Mode {
    /// The mode's damping ratio under the material's Rayleigh damping.
    pub fn damping_ratio(&self, material: &Material, damped: DampedStiffness) -> f64 {
        let omega = self.angular_frequency_rad_s;
        let share = match damped {
            DampedStiffness::Tangent => 1.0,
            DampedStiffness::Material => self.material_fraction,
        };
        material.rayleigh_mass_per_s / (2.0 * omega)
            + material.rayleigh_stiffness_s * share * omega / 2.0
    }

    /// The amplitude ratio from one period to the next under the material's damping.
    pub fn decay_per_period(&self, material: &Material, damped: DampedStiffness) -> Option<f64> {
        decay_per_period(self.damping_ratio(material, damped))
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
        let material = material_stiffness(self, &mesh, &state);
        let mut modes: Vec<Mode> = pairs
            .into_iter()
            .map(|(omega, phi)| {
                let phi = held.as_ref().map_or(phi.clone(), |q| q.expand(&phi));
                let fraction = phi.dot(&(&material * &phi)) / phi.dot(&(&sys.tangent * &phi));
                mode(omega, fraction, &phi, &state, &weights)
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
fn mode(omega: f64, fraction: f64, phi: &DVector<f64>, state: &State, weights: &[f64]) -> Mode {
    let (mut along, mut total, mut largest) = (0.0, 0.0, 0.0_f64);
    let mut shape = vec![[0.0; 3]];
    let free_nodes = state.theta.iter().zip(weights).skip(1);
    for (k, (theta, weight)) in (0..).step_by(3).zip(free_nodes) {
        let u = Vector2::new(phi[k], phi[k + 1]);
        let normal = Vector2::new(theta.cos(), theta.sin());
        along += weight * u.dot(&normal).powi(2);
        total += weight * u.norm_squared();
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
        material_fraction: fraction,
        shape: shape.into_iter().map(|s| s.map(|c| c * scale)).collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::validate::rod::{RodSection, TendonSpan};
    use std::f64::consts::PI;

    fn section(radius: f64) -> RodSection {
        RodSection::solid_circle(&Material::default(), radius, 0.75 * radius).unwrap()
    }

    fn frequencies(rod: &ClampedRod, delta: f64) -> Result<Vec<f64>, RodError> {
        rod.bending_frequencies_hz(&rod.solve_statics(delta)?, 3)
    }

    #[test]
    fn weightless_cantilever_modes_match_euler_bernoulli_and_the_axial_bar() {
        // L/R = 200: shear and rotary inertia shift mode 2 by about 3e-4.
        let (r, l) = (1e-3, 0.2);
        let s = section(r);
        let rod = ClampedRod::new(s.clone(), l, 200);
        let modes = rod.modes(&rod.solve_statics(0.0).unwrap()).unwrap();
        let bending: Vec<_> = modes
            .iter()
            .filter(|m| m.kind == ModeKind::Bending)
            .collect();
        let scale = (s.bending_stiffness_n_m2() / s.mass_per_length_kg_m()).sqrt() / (TAU * l * l);
        for (mode, beta_l) in bending.iter().zip([1.875_104, 4.694_091]) {
            let expected = beta_l * beta_l * scale;
            let error = mode.frequency_hz / expected - 1.0;
            println!(
                "bending {:.5} Hz, Euler–Bernoulli {expected:.5} Hz ({error:+.1e})",
                mode.frequency_hz
            );
            assert!(error.abs() < 1e-3);
        }
        // Clamped-free bar: ω = (π/2L) √(E/ρ).
        let axial = modes.iter().find(|m| m.kind == ModeKind::Axial).unwrap();
        let m = &s.material;
        let expected = (m.young_modulus_pa / m.density_kg_m3).sqrt() / (4.0 * l);
        assert!(
            (axial.frequency_hz / expected - 1.0).abs() < 1e-4,
            "{}",
            axial.frequency_hz
        );
        assert!(bending[0].axial_fraction < 1e-12 && axial.axial_fraction > 1.0 - 1e-12);
        // No prestress, no geometric stiffness: both damping readings agree.
        assert!((bending[0].material_fraction - 1.0).abs() < 1e-9);
        let tangent = bending[0].damping_ratio(m, DampedStiffness::Tangent);
        let omega = bending[0].angular_frequency_rad_s;
        let textbook = rayleigh_damping_ratio(m.rayleigh_mass_per_s, m.rayleigh_stiffness_s, omega);
        assert!((tangent - textbook).abs() < 1e-15);
        assert!((bending[0].damping_ratio(m, DampedStiffness::Material) - tangent).abs() < 1e-9);
    }

    #[test]
    fn a_hanging_chain_swings_at_the_bessel_zeros() {
        // Stiff in stretch and shear, with bending negligible (EI/(qL³) ≈ 2e-8): the hanging
        // chain, ω_n = (j₀,ₙ/2) √(g/L), j₀,ₙ the zeros of J₀.
        let stiff = Material {
            young_modulus_pa: 1e9,
            ..Material::default()
        };
        let area = PI * 1e-6;
        let s = RodSection::from_area_inertia(&stiff, area, area * 1e-6 * 0.25e-6, 0.0).unwrap();
        let (l, g) = (1.0, 9.81);
        let rod = ClampedRod::new(s, l, 200).with_gravity(g, 0.0);
        let modes = rod.modes(&rod.solve_statics(0.0).unwrap()).unwrap();
        let bending = modes.iter().filter(|m| m.kind == ModeKind::Bending);
        // Gravity holds a chain up: almost none of its stiffness is material.
        assert!(
            modes[0].material_fraction < 1e-3,
            "{}",
            modes[0].material_fraction
        );
        let found: Vec<f64> = bending.map(|m| m.frequency_hz).collect();
        for (f, j) in found.iter().zip([2.404_826, 5.520_078, 8.653_728]) {
            let expected = j / 2.0 * (g / l).sqrt() / TAU;
            println!("chain mode {f:.5} Hz, closed form {expected:.5} Hz");
            assert!((f / expected - 1.0).abs() < 2e-3, "{f} against {expected}");
        }
    }

    #[test]
    fn gravity_stiffens_a_hanging_rod_and_softens_a_standing_one() {
        let rod = ClampedRod::new(section(5.9e-3), 0.12, 100);
        let weightless = frequencies(&rod, 0.0).unwrap()[0];
        let hanging = frequencies(&rod.clone().with_gravity(9.81, 0.0), 0.0).unwrap()[0];
        let standing = frequencies(&rod.clone().with_gravity(9.81, PI), 0.0).unwrap()[0];
        println!("standing {standing:.4} < weightless {weightless:.4} < hanging {hanging:.4} Hz");
        assert!(standing < weightless && weightless < hanging);
    }

    #[test]
    fn a_standing_rod_buckles_under_its_own_weight_at_greenhill_load() {
        // A heavy column clamped at its foot buckles at q L³/(E I) = 7.837 (Greenhill 1881);
        // shear softens this slender one (L/R ≈ 57) by about 0.2 %.
        let s = section(1e-3);
        let q = s.mass_per_length_kg_m() * 9.81;
        let critical = (7.837 * s.bending_stiffness_n_m2() / q).cbrt();
        for (factor, stable) in [(0.98, true), (1.02, false)] {
            let rod = ClampedRod::new(s.clone(), factor * critical, 100).with_gravity(9.81, PI);
            let result = frequencies(&rod, 0.0);
            assert_eq!(result.is_ok(), stable, "L = {factor} L_cr: {result:?}");
            if !stable {
                assert!(matches!(result, Err(RodError::Unstable(_))));
            }
        }
    }

    #[test]
    fn holding_the_tendon_interlaces_the_modes() {
        // One constraint: ω_k ≤ ω_k(held) ≤ ω_{k+1} (Cauchy interlacing). A 1 µm pull makes
        // the cable taut with a negligible prestress.
        let rod = ClampedRod::new(section(5.9e-3), 0.12, 60).with_tendon(TendonSpan::endonav(0.12));
        let all = |delta: f64| {
            let sol = rod.solve_statics(delta).unwrap();
            (sol.tension_n, rod.modes(&sol).unwrap())
        };
        let (slack_t, free) = all(0.0);
        let (held_t, held) = all(1e-6);
        assert!(slack_t == 0.0 && held_t > 0.0);
        for k in 0..6 {
            let (lo, mid, hi) = (
                free[k].frequency_hz,
                held[k].frequency_hz,
                free[k + 1].frequency_hz,
            );
            assert!(
                lo <= mid * (1.0 + 1e-6) && mid <= hi * (1.0 + 1e-6),
                "mode {k}: {lo} {mid} {hi}"
            );
        }
    }

    #[test]
    fn modes_converge_as_one_over_n_squared() {
        let first = |n: usize| {
            let rod = ClampedRod::new(section(5.9e-3), 0.2, n).with_gravity(9.81, 0.0);
            frequencies(&rod, 0.0).unwrap()
        };
        let (a, b, c) = (first(50), first(100), first(200));
        for k in 0..2 {
            let ratio = (a[k] - b[k]) / (b[k] - c[k]);
            let change = (b[k] - c[k]).abs() / c[k];
            println!(
                "mode {k}: {:.6} {:.6} {:.6} Hz, ratio {ratio:.2}, last change {change:.1e}",
                a[k], b[k], c[k]
            );
            assert!((3.5..4.5).contains(&ratio) && change < 2e-4);
        }
    }

    #[test]
    fn rayleigh_damping_has_its_textbook_minimum_and_decay() {
        // ζ(ω) = α/(2ω) + βω/2 is least, √(αβ), at ω = √(α/β).
        let (alpha, beta) = (0.1, 0.005);
        let least = rayleigh_damping_ratio(alpha, beta, (alpha / beta).sqrt());
        assert!((least - (alpha * beta).sqrt()).abs() < 1e-15);
        // Logarithmic decrement 2πζ/√(1−ζ²): ζ = 0.1 gives 0.6315.
        assert!((decay_per_period(0.1).unwrap().ln() + 0.631_483).abs() < 1e-6);
        assert_eq!(decay_per_period(0.0), Some(1.0));
        assert_eq!(decay_per_period(1.0), None);
    }
}
