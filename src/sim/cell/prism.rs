//! The 6-node wedge's shape functions on the reference prism (triangle (ξ, η) × axis ζ in
//! [−1, 1]), its Jacobian and the lumped node volumes, for [`super::Cell::prism`].

use nalgebra::{Matrix3, Vector3};

/// Barycentric (ξ, η) of the degree-2 three-point rule on the reference triangle.
pub(super) const TRIANGLE_POINTS: [[f64; 2]; 3] = [
    [1.0 / 6.0, 1.0 / 6.0],
    [2.0 / 3.0, 1.0 / 6.0],
    [1.0 / 6.0, 2.0 / 3.0],
];

/// ∂N_a/∂(ξ, η, ζ) of the wedge: N_a = L_a (1 − ζ)/2 (bottom), N_{a+3} = L_a (1 + ζ)/2
/// (top), with L = (1 − ξ − η, ξ, η).
pub(super) fn prism_shape_derivatives(a: usize, [xi, eta, zeta]: [f64; 3]) -> Vector3<f64> {
    let (corner, side) = (a % 3, if a < 3 { -1.0 } else { 1.0 });
    let l = [1.0 - xi - eta, xi, eta][corner];
    let dl = [[-1.0, -1.0], [1.0, 0.0], [0.0, 1.0]][corner];
    let axial = 0.5 * (1.0 + side * zeta);
    Vector3::new(dl[0] * axial, dl[1] * axial, l * 0.5 * side)
}

/// The wedge's Jacobian ∂X/∂(ξ, η, ζ) at a reference point.
pub(super) fn prism_jacobian(rest: &[Vector3<f64>; 6], at: [f64; 3]) -> Matrix3<f64> {
    (0..6)
        .map(|a| rest[a] * prism_shape_derivatives(a, at).transpose())
        .sum()
}

/// ∫ N_a dV of each wedge node, by the exact 3 × 2 rule (degree 2 in-plane, 3 axially).
pub(super) fn prism_node_volumes(rest: &[Vector3<f64>; 6]) -> Vec<f64> {
    let mut out = vec![0.0; 6];
    let g = 1.0 / 3.0f64.sqrt();
    for [xi, eta] in TRIANGLE_POINTS {
        for zeta in [-g, g] {
            let w = prism_jacobian(rest, [xi, eta, zeta]).determinant() / 6.0;
            let l = [1.0 - xi - eta, xi, eta];
            for a in 0..6 {
                let axial = 0.5 * (1.0 + if a < 3 { -zeta } else { zeta });
                out[a] += w * l[a % 3] * axial;
            }
        }
    }
    out
}
