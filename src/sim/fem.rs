//! Linear tetrahedra and the rotation of a deformation gradient.
//!
//! [`Element`] is a mesh tet's rest data (corner nodes, shape-function gradients
//! g_i = ∇N_i from the inverse of [X_1 - X_0, X_2 - X_0, X_3 - X_0], volume), used for
//! display and strain views; the integrator's elements are in `cell`. [`extract_rotation`]
//! is the polar rotation every corotational point uses, and [`lame`] the Lamé parameters.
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
    use rand::{Rng, SeedableRng};

    fn rotation_of(F: &Matrix3<f64>) -> Matrix3<f64> {
        let mut q = UnitQuaternion::identity();
        extract_rotation(F, &mut q, 100);
        *q.to_rotation_matrix().matrix()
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
}
