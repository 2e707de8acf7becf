//! The cells' forces against finite differences of their energy, their stiffness against
//! the forces' Jacobian, and their zero modes and bending.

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

/// An irregular tet of about 2 mm (metre literals) with its six edge nodes.
fn tet10_nodes() -> Vec<Vector3<f64>> {
    let mut x = vec![
        Vector3::new(0.0, 0.0, 0.0),
        Vector3::new(2.1e-3, 0.2e-3, 0.1e-3),
        Vector3::new(0.4e-3, 1.9e-3, -0.2e-3),
        Vector3::new(0.5e-3, 0.6e-3, 1.8e-3),
    ];
    for [i, j] in TET10_EDGES {
        x.push((x[i] + x[j]) * 0.5);
    }
    x
}

fn cells() -> Vec<(Cell, Vec<Vector3<f64>>)> {
    let x = wedge();
    let prism = Cell::prism([0, 1, 2, 3, 4, 5], &x, Section::Tendon).unwrap();
    let y = tet10_nodes();
    let tet = Cell::tet10(std::array::from_fn(|k| k), &y, Section::Tendon).unwrap();
    vec![(prism, x), (tet, y)]
}

/// Finite differences of the energy, the cell's mean dilatation included: the forces
/// the integrator uses are its exact gradient under large rotation.
#[test]
fn forces_are_minus_the_energy_gradient() {
    let (mu, lambda) = lame(1e6, 0.45);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    for (cell, rest) in cells() {
        for _ in 0..10 {
            let rot =
                Rotation3::from_scaled_axis(Vector3::from_fn(|_, _| rng.random_range(-2.0..2.0)));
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
        let block = |a: usize, b: usize| full_block(&blocks, &c, n, lambda / cell.volume_m3, a, b);
        let forces = |y: &[Vector3<f64>]| {
            let mut out = vec![Vector3::zeros(); n];
            cell.add_stress_forces(&rots, |a| y[cell.nodes[a]], 1.0, mu, lambda, &mut out);
            out
        };
        assert_jacobian(&cell, &x, block, forces, 1e-6, "fixed rotations");
    }
}

/// Asserts that `block(a, b)` is the derivative of `g(x)[a]` with respect to node b's
/// position, by central differences, within `rel_tol` of the largest diagonal block.
fn assert_jacobian(
    cell: &Cell,
    x: &[Vector3<f64>],
    block: impl Fn(usize, usize) -> Matrix3<f64>,
    g: impl Fn(&[Vector3<f64>]) -> Vec<Vector3<f64>>,
    rel_tol: f64,
    case: &str,
) {
    let n = cell.nodes.len();
    let h = 1e-8;
    let scale = (0..n).map(|a| block(a, a).norm()).fold(0.0, f64::max);
    for b in 0..n {
        for col in 0..3 {
            let (mut xp, mut xm) = (x.to_vec(), x.to_vec());
            xp[cell.nodes[b]][col] += h;
            xm[cell.nodes[b]][col] -= h;
            let (gp, gm) = (g(&xp), g(&xm));
            for a in 0..n {
                let fd = (gp[a] - gm[a]) / (2.0 * h);
                let k = block(a, b).column(col).into_owned();
                assert!(
                    (fd - k).norm() < rel_tol * scale,
                    "{case}: block ({a},{b}) column {col}: fd {fd} vs {k}"
                );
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
            let rot =
                Rotation3::from_scaled_axis(Vector3::from_fn(|_, _| rng.random_range(-2.0..2.0)));
            let f = Matrix3::identity() * stretch
                + Matrix3::from_fn(|_, _| rng.random_range(-0.01..0.01));
            let x: Vec<_> = rest.iter().map(|p| rot * (f * p)).collect();
            let n = cell.nodes.len();
            let rots = polar_rotations(&cell, &x);
            let mut blocks = vec![Matrix3::zeros(); n * n];
            let mut c = vec![Vector3::zeros(); n];
            cell.add_stiffness_blocks(&rots, mu, 1.0, &mut blocks, &mut c);
            cell.add_stress_stiffness_blocks(&rots, &x, mu, lambda, 1.0, false, &mut blocks);
            let block =
                |a: usize, b: usize| full_block(&blocks, &c, n, lambda / cell.volume_m3, a, b);
            let minus_forces = |y: &[Vector3<f64>]| {
                let f = forces_at(&cell, y, mu, lambda);
                f.into_iter().map(|f| -f).collect()
            };
            let case = format!("stretch {stretch}");
            assert_jacobian(&cell, &x, block, minus_forces, 1e-5, &case);
        }
    }
}

/// The rest stiffness (the Jacobian of the stress forces at rest) of one cell, by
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

/// Neither the wedge's reduced axial integration nor the quadratic tet's four points may
/// admit hourglass modes: exactly six zero eigenvalues (the rigid motions), the rest
/// clearly positive.
#[test]
fn cells_have_only_rigid_zero_modes() {
    let (mu, lambda) = lame(1e6, 0.45);
    for (cell, _) in cells() {
        let k = rest_stiffness(&cell, mu, lambda);
        assert!(
            (&k - k.transpose()).norm() < 1e-9 * k.norm(),
            "not symmetric"
        );
        let mut eig: Vec<f64> = k.symmetric_eigenvalues().iter().copied().collect();
        eig.sort_by(f64::total_cmp);
        let largest = eig[eig.len() - 1];
        let n = cell.nodes.len();
        assert!(
            eig[..6].iter().all(|e| e.abs() < 1e-9 * largest),
            "{n} nodes: {eig:?}"
        );
        assert!(
            eig[6] > 1e-3 * largest,
            "{n} nodes, a spurious soft mode: {eig:?}"
        );
    }
}

/// The quadratic tet's lumped masses are positive and sum to its volume, and its
/// quadrature weights too.
#[test]
fn tet10_masses_are_positive_and_sum_to_the_volume() {
    let (cell, x) = cells().remove(1);
    let volume = (x[1] - x[0]).cross(&(x[2] - x[0])).dot(&(x[3] - x[0])) / 6.0;
    let lumped: f64 = cell.node_volume_m3.iter().sum();
    let weights: f64 = cell.points.iter().map(|p| p.weight_m3).sum();
    assert!(cell.node_volume_m3.iter().all(|&v| v > 0.0));
    assert!(
        (lumped / volume - 1.0).abs() < 1e-12,
        "{lumped} vs {volume}"
    );
    assert!(
        (weights / volume - 1.0).abs() < 1e-12,
        "{weights} vs {volume}"
    );
}

/// The quadratic tet holds pure bending (u_x = κ z²/2, u_z = −κ x z, ν = 0) at its exact
/// energy ∫ E/2 κ² x² dV, with ∫ x² dV = V/20 (Σ x_i² + (Σ x_i)²) over the corners: the
/// field is quadratic, so the element represents it exactly, where a linear tet cannot.
#[test]
fn tet10_bends_without_parasitic_shear() {
    let (mu, lambda) = lame(1e6, 0.0);
    let (cell, x0) = cells().remove(1);
    let kappa = 1.0; // 1/m
    let bent: Vec<_> = x0
        .iter()
        .map(|p| p + Vector3::new(0.5 * kappa * p.z * p.z, 0.0, -kappa * p.x * p.z))
        .collect();
    let rots = vec![Matrix3::identity(); 4];
    let corners_x = [x0[0].x, x0[1].x, x0[2].x, x0[3].x];
    let xx = (corners_x.iter().map(|v| v * v).sum::<f64>() + corners_x.iter().sum::<f64>().powi(2))
        * cell.volume_m3
        / 20.0;
    let exact = 0.5 * 1e6 * kappa * kappa * xx;
    let e = cell.energy(&bent, &rots, mu, lambda);
    assert!((e / exact - 1.0).abs() < 1e-9, "tet10 {e} vs exact {exact}");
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
