//! Linear tetrahedra with corotational linear elasticity (SOFA's "large" tet FEM).
//!
//! Notation follows the usual derivation: for tet e with rest corners X_0..X_3, `Dm_inv` is
//! the inverse of [X_1 - X_0, X_2 - X_0, X_3 - X_0], the shape-function gradients are
//! g_i = ∇N_i (rows of `Dm_inv`, g_0 = -(g_1 + g_2 + g_3)), and the deformation gradient is
//! F = Σ_i x_i ⊗ g_i. R is the rotation of the polar decomposition F = R S. With the local
//! displacement u_i = Rᵀ x_i - X_i the strain is ε = sym(Σ_i u_i ⊗ g_i) and the energy
//! ψ = μ ε:ε + λ/2 tr(ε)², which is the corotational energy μ‖F - R‖² + λ/2 tr(RᵀF - I)².
//! Its exact gradient is f_i = -V R σ g_i with σ = 2με + λ tr(ε) I (McAdams et al. 2011).
//! The stiffness used by the implicit solver is the warped rest stiffness R K_e Rᵀ, which
//! drops the derivative of R (as SOFA does): applied element by element to the residual
//! ([`Element::apply_rest_stiffness`]), and assembled into the sparse system matrix by the
//! world's sub-step.
#![allow(non_snake_case)] // F, R, Dm_inv: the notation of the derivation

use nalgebra::{Matrix3, UnitQuaternion, Vector3};

/// Lamé parameters from Young's modulus and Poisson ratio.
pub fn lame(young_modulus_pa: f64, poisson_ratio: f64) -> (f64, f64) {
    let mu = young_modulus_pa / (2.0 * (1.0 + poisson_ratio));
    let lambda =
        young_modulus_pa * poisson_ratio / ((1.0 + poisson_ratio) * (1.0 - 2.0 * poisson_ratio));
    (mu, lambda)
}

/// Rest data of one tet.
#[derive(Clone, Debug)]
pub struct Element {
    /// Corner node indices.
    pub nodes: [usize; 4],
    /// Shape-function gradients g_0..g_3 (1/m).
    pub grads: [Vector3<f64>; 4],
    /// Rest volume (m³).
    pub volume: f64,
    /// Rest corner positions (m).
    pub rest: [Vector3<f64>; 4],
}

impl Element {
    /// Precomputes the rest data of a positively oriented tet.
    pub fn new(nodes: [usize; 4], positions: &[Vector3<f64>]) -> Self {
        let rest = nodes.map(|i| positions[i]);
        let Dm = Matrix3::from_columns(&[rest[1] - rest[0], rest[2] - rest[0], rest[3] - rest[0]]);
        let volume = Dm.determinant() / 6.0;
        let Dm_inv = Dm.try_inverse().unwrap_or_else(Matrix3::zeros);
        let g1 = Dm_inv.row(0).transpose();
        let g2 = Dm_inv.row(1).transpose();
        let g3 = Dm_inv.row(2).transpose();
        let grads = [-(g1 + g2 + g3), g1, g2, g3];
        Self {
            nodes,
            grads,
            volume,
            rest,
        }
    }

    /// Deformation gradient F = Σ x_i ⊗ g_i at the given positions.
    pub fn deformation_gradient(&self, x: &[Vector3<f64>]) -> Matrix3<f64> {
        let mut F = Matrix3::zeros();
        for k in 0..4 {
            F += x[self.nodes[k]] * self.grads[k].transpose();
        }
        F
    }

    /// Stress σ (Pa) of a small local displacement field `u` (corner displacements, m).
    #[inline]
    fn stress(&self, u: &[Vector3<f64>; 4], mu: f64, lambda: f64) -> Matrix3<f64> {
        let H: Matrix3<f64> = u
            .iter()
            .zip(&self.grads)
            .map(|(uk, g)| uk * g.transpose())
            .sum();
        let eps = 0.5 * (H + H.transpose());
        eps * (2.0 * mu) + Matrix3::identity() * (lambda * eps.trace())
    }

    /// Rest stiffness applied to local corner displacements: (K_e u)_i = V σ(u) g_i.
    #[inline]
    pub fn apply_rest_stiffness(
        &self,
        u: &[Vector3<f64>; 4],
        mu: f64,
        lambda: f64,
    ) -> [Vector3<f64>; 4] {
        let s = self.stress(u, mu, lambda) * self.volume;
        self.grads.map(|g| s * g)
    }

    /// Dilatation tr(ε) of a local displacement field: Σ_i u_i · g_i.
    #[inline]
    pub fn dilatation(&self, u: &[Vector3<f64>; 4]) -> f64 {
        (0..4).map(|k| u[k].dot(&self.grads[k])).sum()
    }

    /// Corotational elastic energy (J) at positions `x` with rotation `R`.
    pub fn energy(&self, x: &[Vector3<f64>], R: &Matrix3<f64>, mu: f64, lambda: f64) -> f64 {
        let u = self.local_displacement(x, R);
        let H: Matrix3<f64> = u
            .iter()
            .zip(&self.grads)
            .map(|(uk, g)| uk * g.transpose())
            .sum();
        let eps = 0.5 * (H + H.transpose());
        self.volume * (mu * eps.norm_squared() + 0.5 * lambda * eps.trace().powi(2))
    }

    /// u_i = Rᵀ x_i - X_i.
    #[inline]
    pub fn local_displacement(&self, x: &[Vector3<f64>], R: &Matrix3<f64>) -> [Vector3<f64>; 4] {
        let Rt = R.transpose();
        [0, 1, 2, 3].map(|k| Rt * x[self.nodes[k]] - self.rest[k])
    }

    /// Elastic forces on the four corners (N): f_i = -R K_e (Rᵀ x - X).
    pub fn forces(
        &self,
        x: &[Vector3<f64>],
        R: &Matrix3<f64>,
        mu: f64,
        lambda: f64,
    ) -> [Vector3<f64>; 4] {
        let u = self.local_displacement(x, R);
        self.apply_rest_stiffness(&u, mu, lambda).map(|k| -(R * k))
    }
}

/// Rotation of the polar decomposition of `F`, by the iteration of Müller et al. (2016),
/// "A Robust Method to Extract the Rotational Part of Deformations", warm-started from `q`.
/// It returns a proper rotation even for inverted or degenerate `F`.
pub fn extract_rotation(F: &Matrix3<f64>, q: &mut UnitQuaternion<f64>, max_iter: usize) {
    for _ in 0..max_iter {
        let R = q.to_rotation_matrix();
        let R = R.matrix();
        let mut num = Vector3::zeros();
        let mut den = 0.0;
        for c in 0..3 {
            num += R.column(c).cross(&F.column(c));
            den += R.column(c).dot(&F.column(c));
        }
        let omega = num / (den.abs() + 1e-9 * F.norm() + 1e-300);
        let w = omega.norm();
        if w < 1e-9 {
            break; // 1e-9 rad: far below anything the solver resolves
        }
        if w < 0.1 {
            // exp(ω/2) to first order: no trigonometry on the common, warm-started path.
            let dq = nalgebra::Quaternion::new(0.0, 0.5 * omega.x, 0.5 * omega.y, 0.5 * omega.z)
                * q.into_inner();
            *q = UnitQuaternion::from_quaternion(q.into_inner() + dq);
        } else {
            *q = UnitQuaternion::from_scaled_axis(omega) * *q;
            q.renormalize_fast();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Rotation3;
    use rand::{Rng, SeedableRng};

    fn rest_tet() -> Vec<Vector3<f64>> {
        vec![
            Vector3::new(0.0, 0.0, 0.0),
            // A tet of about 2 mm, written in metres (literals, not conversions).
            Vector3::new(2e-3, 0.1e-3, 0.0),
            Vector3::new(0.3e-3, 1.8e-3, 0.2e-3),
            Vector3::new(0.2e-3, 0.4e-3, 2.1e-3),
        ]
    }

    fn rotation_of(F: &Matrix3<f64>) -> Matrix3<f64> {
        let mut q = UnitQuaternion::identity();
        extract_rotation(F, &mut q, 100);
        *q.to_rotation_matrix().matrix()
    }

    fn energy_at(e: &Element, x: &[Vector3<f64>], mu: f64, lambda: f64) -> f64 {
        let R = rotation_of(&e.deformation_gradient(x));
        e.energy(x, &R, mu, lambda)
    }

    #[test]
    fn polar_rotation_matches_svd() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        for _ in 0..50 {
            let F =
                Matrix3::from_fn(|_, _| rng.random_range(-1.0..1.0)) + Matrix3::identity() * 1.5;
            if F.determinant() <= 0.1 {
                continue;
            }
            let svd = F.svd(true, true);
            let (u, vt) = (svd.u.unwrap(), svd.v_t.unwrap());
            let expected = u * vt;
            assert!((rotation_of(&F) - expected).norm() < 1e-8);
        }
    }

    #[test]
    fn forces_are_minus_the_energy_gradient() {
        let (mu, lambda) = lame(1e6, 0.45);
        let rest = rest_tet();
        let e = Element::new([0, 1, 2, 3], &rest);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        for _ in 0..20 {
            let rot =
                Rotation3::from_scaled_axis(Vector3::from_fn(|_, _| rng.random_range(-2.0..2.0)));
            let x: Vec<Vector3<f64>> = rest
                .iter()
                .map(|p| rot * p + Vector3::from_fn(|_, _| rng.random_range(-2e-4..2e-4)))
                .collect();
            let R = rotation_of(&e.deformation_gradient(&x));
            let f = e.forces(&x, &R, mu, lambda);
            let h = 1e-9;
            for k in 0..4 {
                for c in 0..3 {
                    let mut xp = x.clone();
                    let mut xm = x.clone();
                    xp[k][c] += h;
                    xm[k][c] -= h;
                    let fd = -(energy_at(&e, &xp, mu, lambda) - energy_at(&e, &xm, mu, lambda))
                        / (2.0 * h);
                    let scale = f.iter().map(|v| v.norm()).fold(0.0, f64::max);
                    assert!(
                        (fd - f[k][c]).abs() < 1e-5 * scale + 1e-9,
                        "corner {k} axis {c}: fd {fd} vs {}",
                        f[k][c]
                    );
                }
            }
        }
    }

    #[test]
    fn warped_stiffness_matches_the_energy_hessian_at_rotated_rest() {
        // At a rotated rest state the stress vanishes, so the dropped dR/dx term is zero and
        // R K_e Rᵀ must equal the exact Hessian (finite differences of the exact forces).
        let (mu, lambda) = lame(1e6, 0.45);
        let rest = rest_tet();
        let e = Element::new([0, 1, 2, 3], &rest);
        let rot = Rotation3::from_scaled_axis(Vector3::new(0.3, -1.1, 0.7));
        let R = *rot.matrix();
        let x: Vec<Vector3<f64>> = rest.iter().map(|p| rot * p).collect();
        let h = 1e-9;
        for k in 0..4 {
            for c in 0..3 {
                // Column (k, c) of R K Rᵀ: apply to a unit perturbation in local coordinates.
                let mut dx = [Vector3::zeros(); 4];
                dx[k][c] = 1.0;
                let local = dx.map(|d| R.transpose() * d);
                let col = e.apply_rest_stiffness(&local, mu, lambda).map(|v| R * v);
                let mut xp = x.clone();
                let mut xm = x.clone();
                xp[k][c] += h;
                xm[k][c] -= h;
                let fp = e.forces(&xp, &rotation_of(&e.deformation_gradient(&xp)), mu, lambda);
                let fm = e.forces(&xm, &rotation_of(&e.deformation_gradient(&xm)), mu, lambda);
                let scale = col.iter().map(|v| v.norm()).fold(0.0, f64::max);
                for j in 0..4 {
                    let fd = -(fp[j] - fm[j]) / (2.0 * h);
                    assert!(
                        (fd - col[j]).norm() < 1e-5 * scale,
                        "column ({k},{c}) corner {j}: {fd} vs {}",
                        col[j]
                    );
                }
            }
        }
    }

    #[test]
    fn rigid_motion_gives_no_force() {
        let (mu, lambda) = lame(1e6, 0.45);
        let rest = rest_tet();
        let e = Element::new([0, 1, 2, 3], &rest);
        let rot = Rotation3::from_scaled_axis(Vector3::new(2.5, 0.4, -0.9));
        let x: Vec<Vector3<f64>> = rest
            .iter()
            .map(|p| rot * p + Vector3::new(0.1, -0.2, 0.3))
            .collect();
        let R = rotation_of(&e.deformation_gradient(&x));
        let f = e.forces(&x, &R, mu, lambda);
        assert!(f.iter().all(|v| v.norm() < 1e-8));
    }
}
