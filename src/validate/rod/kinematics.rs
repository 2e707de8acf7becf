//! One element of the discrete rod: its strains and their first and second derivatives
//! with respect to its six DOFs (x, y, θ at each end), and the two functions of the strains
//! the rod is made of, the elastic energy and the tendon's path length.
//!
//! The element is Simo and Vu-Quoc's linear Reissner element with one-point (midpoint)
//! integration, which is free of shear locking. With the end positions x_a, x_b, the end
//! angles θ_a, θ_b, rest length h and the midpoint angle θ_m = (θ_a + θ_b)/2:
//!
//! ε = d₁(θ_m)·(x_b − x_a)/h − 1 (stretch), γ = d₂(θ_m)·(x_b − x_a)/h (shear),
//! κ = (θ_b − θ_a)/h (curvature), with d₁ = (cos, sin) and d₂ = (−sin, cos).
//!
//! The strains are exact and constant for any constant-strain (circular-arc) state, which
//! is what makes the tendon result below exact at any element count.

use super::section::RodSection;
use nalgebra::{Matrix2x3, Matrix3, Matrix6, SMatrix, Vector2, Vector3, Vector6};

/// The strains (ε, γ, κ) of one element with their derivatives over its DOFs
/// (x_a, y_a, θ_a, x_b, y_b, θ_b).
pub(super) struct ElementStrain {
    /// (ε, γ, κ).
    pub strain: Vector3<f64>,
    /// ∂(ε, γ, κ)/∂dofs.
    pub jacobian: SMatrix<f64, 3, 6>,
    /// ∂²ε/∂dofs² and ∂²γ/∂dofs² (κ is linear).
    pub hessians: [Matrix6<f64>; 2],
}

/// The strains of the element from node a to node b of rest length `h`.
pub(super) fn element_strain(
    (xa, theta_a): (Vector2<f64>, f64),
    (xb, theta_b): (Vector2<f64>, f64),
    h: f64,
) -> ElementStrain {
    let (s, c) = ((theta_a + theta_b) / 2.0).sin_cos();
    let d = (xb - xa) / h;
    let stretch = c * d.x + s * d.y; // 1 + ε
    let shear = -s * d.x + c * d.y; // γ
    let jacobian = SMatrix::<f64, 3, 6>::from_row_slice(&[
        -c / h,
        -s / h,
        shear / 2.0,
        c / h,
        s / h,
        shear / 2.0, //
        s / h,
        -c / h,
        -stretch / 2.0,
        -s / h,
        c / h,
        -stretch / 2.0, //
        0.0,
        0.0,
        -1.0 / h,
        0.0,
        0.0,
        1.0 / h,
    ]);
    // Directions in DOF space of Δx, Δy and θ_m.
    let u = Vector6::new(-1.0, 0.0, 0.0, 1.0, 0.0, 0.0);
    let v = Vector6::new(0.0, -1.0, 0.0, 0.0, 1.0, 0.0);
    let w = Vector6::new(0.0, 0.0, 0.5, 0.0, 0.0, 0.5);
    let sym = |a: &Vector6<f64>| a * w.transpose() + w * a.transpose();
    let ww = w * w.transpose();
    let hess_stretch = sym(&u) * (-s / h) + sym(&v) * (c / h) - ww * stretch;
    let hess_shear = sym(&u) * (-c / h) + sym(&v) * (-s / h) - ww * shear;
    ElementStrain {
        strain: Vector3::new(stretch - 1.0, shear, (theta_b - theta_a) / h),
        jacobian,
        hessians: [hess_stretch, hess_shear],
    }
}

/// A function F(ε, γ, κ) of one element: its value, strain-space gradient and Hessian.
pub(super) struct StrainFunction {
    pub value: f64,
    pub gradient: Vector3<f64>,
    pub hessian: Matrix3<f64>,
}

impl ElementStrain {
    /// The gradient and Hessian of `f` over the element's DOFs (chain rule, with the
    /// strains' own curvature).
    pub fn pull_back(&self, f: &StrainFunction) -> (Vector6<f64>, Matrix6<f64>) {
        let j = &self.jacobian;
        let gradient = j.transpose() * f.gradient;
        let hessian = j.transpose() * f.hessian * j
            + self.hessians[0] * f.gradient[0]
            + self.hessians[1] * f.gradient[1];
        (gradient, hessian)
    }
}

/// Elastic energy of an element of rest length `h`: h/2 (EA ε² + κGA γ² + EI κ²).
pub(super) fn elastic_energy(
    section: &RodSection,
    h: f64,
    strain: &Vector3<f64>,
) -> StrainFunction {
    let stiffness = Vector3::new(
        section.axial_stiffness_n(),
        section.shear_stiffness_n(),
        section.bending_stiffness_n_m2(),
    );
    let gradient = strain.component_mul(&stiffness) * h;
    StrainFunction {
        value: 0.5 * strain.dot(&gradient),
        gradient,
        hessian: Matrix3::from_diagonal(&stiffness) * h,
    }
}

/// Length of the tendon path over an element: the curve at offset r (along d₂) of the
/// element's constant-strain configuration has tangent (1 + ε − rκ) d₁ + γ d₂, so its length
/// is h √((1 + ε − rκ)² + γ²).
pub(super) fn tendon_length(r: f64, h: f64, strain: &Vector3<f64>) -> StrainFunction {
    let a = 1.0 + strain[0] - r * strain[2];
    let g = strain[1];
    let lambda = (a * a + g * g).sqrt();
    // (a, γ) as functions of (ε, γ, κ).
    let to_ag = Matrix2x3::new(1.0, 0.0, -r, 0.0, 1.0, 0.0);
    let along = Vector2::new(a, g) / lambda;
    let across = Vector2::new(-g, a) / lambda;
    // The Hessian of |(a, γ)| is (I − n nᵀ)/|·|, n = (a, γ)/|·|.
    let hess_ag = across * across.transpose() / lambda;
    StrainFunction {
        value: h * lambda,
        gradient: to_ag.transpose() * along * h,
        hessian: to_ag.transpose() * hess_ag * to_ag * h,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::config::Material;

    /// A bent, stretched, sheared element.
    fn dofs() -> Vector6<f64> {
        Vector6::new(0.01, -0.02, 0.3, 0.115, 0.07, 0.9)
    }

    fn strain_of(q: &Vector6<f64>) -> ElementStrain {
        let a = (Vector2::new(q[0], q[1]), q[2]);
        let b = (Vector2::new(q[3], q[4]), q[5]);
        element_strain(a, b, 0.1)
    }

    #[test]
    fn rest_and_rigid_motions_are_strain_free() {
        let rotated = |phi: f64, x0: Vector2<f64>| {
            let d = Vector2::new(phi.cos(), phi.sin()) * 0.1;
            element_strain((x0, phi), (x0 + d, phi), 0.1).strain
        };
        assert!(rotated(0.0, Vector2::zeros()).norm() < 1e-15);
        assert!(rotated(2.5, Vector2::new(0.3, -1.0)).norm() < 1e-14);
    }

    #[test]
    fn derivatives_match_finite_differences() {
        let q = dofs();
        let es = strain_of(&q);
        let section = RodSection::solid_circle(&Material::default(), 5.9e-3, 4.5e-3).unwrap();
        let energy = |q: &Vector6<f64>| {
            let s = strain_of(q).strain;
            elastic_energy(&section, 0.1, &s).value + tendon_length(0.02, 0.1, &s).value
        };
        let sum = |es: &ElementStrain| {
            let e = es.pull_back(&elastic_energy(&section, 0.1, &es.strain));
            let t = es.pull_back(&tendon_length(0.02, 0.1, &es.strain));
            (e.0 + t.0, e.1 + t.1)
        };
        let (grad, hess) = sum(&es);
        let step = 1e-6;
        for k in 0..6 {
            let mut dq = Vector6::zeros();
            dq[k] = step;
            let fd_grad = (energy(&(q + dq)) - energy(&(q - dq))) / (2.0 * step);
            assert!(
                (fd_grad - grad[k]).abs() < 1e-6 * (1.0 + grad[k].abs()),
                "dof {k}"
            );
            let fd_hess =
                (sum(&strain_of(&(q + dq))).0 - sum(&strain_of(&(q - dq))).0) / (2.0 * step);
            let err = (fd_hess - hess.column(k)).norm();
            assert!(
                err < 1e-5 * (1.0 + hess.column(k).norm()),
                "column {k}: {err}"
            );
        }
    }
}
