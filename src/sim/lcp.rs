//! The complementarity problem of unilateral constraints (pull-only cables, push-only
//! contacts): find λ with w = q + W λ, w ≥ 0, λ ≥ 0, wᵀλ = 0.
//!
//! W = J A⁻¹ Jᵀ is symmetric positive definite (or semi-definite when constraints are
//! redundant), so this is the bound-constrained quadratic program min ½ λᵀWλ + qᵀλ, λ ≥ 0,
//! solved here with the Lawson–Hanson active-set method: finite, exact up to round-off,
//! and fast for the tens of constraints a step has.

use nalgebra::{DMatrix, DVector};

/// Solves the LCP (see the module docs). Returns λ ≥ 0.
pub fn solve_lcp(w: &DMatrix<f64>, q: &DVector<f64>) -> DVector<f64> {
    let n = q.len();
    let tol = 1e-12 * (1.0 + q.amax());
    let mut lambda = DVector::zeros(n);
    let mut passive = vec![false; n];
    for _ in 0..3 * n + 10 {
        let slack = q + w * &lambda;
        let entering = (0..n)
            .filter(|&i| !passive[i])
            .min_by(|&a, &b| slack[a].total_cmp(&slack[b]));
        match entering {
            Some(j) if slack[j] < -tol => passive[j] = true,
            _ => break,
        }
        // Inner loop: move toward the unconstrained minimiser on the passive set, dropping
        // constraints whose multiplier would turn negative.
        for _ in 0..n + 1 {
            let z = solve_on_set(w, q, &passive);
            let blocking = (0..n)
                .filter(|&i| passive[i] && z[i] <= 0.0)
                .map(|i| lambda[i] / (lambda[i] - z[i]))
                .fold(f64::INFINITY, f64::min);
            if !blocking.is_finite() {
                lambda = z;
                break;
            }
            let alpha = blocking.clamp(0.0, 1.0);
            lambda += (z - &lambda) * alpha;
            for i in 0..n {
                if passive[i] && lambda[i] <= tol {
                    passive[i] = false;
                    lambda[i] = 0.0;
                }
            }
        }
    }
    lambda.map(|l| l.max(0.0))
}

/// The minimiser of the quadratic with the constraints outside `set` held at zero.
fn solve_on_set(w: &DMatrix<f64>, q: &DVector<f64>, set: &[bool]) -> DVector<f64> {
    let index: Vec<usize> = (0..set.len()).filter(|&i| set[i]).collect();
    let k = index.len();
    let sub = DMatrix::from_fn(k, k, |a, b| w[(index[a], index[b])]);
    let rhs = DVector::from_fn(k, |a, _| -q[index[a]]);
    let z = match sub.clone().cholesky() {
        Some(c) => c.solve(&rhs),
        // Redundant constraints make W singular: the least-squares point is still a
        // minimiser on the set.
        None => sub
            .svd(true, true)
            .solve(&rhs, 1e-12)
            .unwrap_or_else(|_| DVector::zeros(k)),
    };
    let mut full = DVector::zeros(set.len());
    for (a, &i) in index.iter().enumerate() {
        full[i] = z[a];
    }
    full
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn check(w: &DMatrix<f64>, q: &DVector<f64>) {
        let l = solve_lcp(w, q);
        let s = q + w * &l;
        let scale = 1e-9 * (1.0 + q.amax());
        for i in 0..q.len() {
            assert!(l[i] >= 0.0 && s[i] >= -scale, "{l} {s}");
            assert!((l[i] * s[i]).abs() <= scale * (1.0 + l.amax()), "{l} {s}");
        }
    }

    #[test]
    fn solves_random_definite_problems_exactly() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        for n in [1, 2, 5, 12, 40] {
            for _ in 0..20 {
                let b = DMatrix::from_fn(n, n, |_, _| rng.random_range(-1.0..1.0));
                let w = &b * b.transpose() + DMatrix::identity(n, n) * 1e-3; // a regulariser
                let q = DVector::from_fn(n, |_, _| rng.random_range(-1.0..1.0));
                check(&w, &q);
            }
        }
    }

    #[test]
    fn handles_redundant_constraints() {
        // Two identical contacts: W is singular, the load is shared but still balanced.
        let w = DMatrix::from_row_slice(2, 2, &[1.0, 1.0, 1.0, 1.0]);
        let q = DVector::from_vec(vec![-2.0, -2.0]);
        let l = solve_lcp(&w, &q);
        assert!((l.sum() - 2.0).abs() < 1e-9, "{l}");
        check(&w, &q);
    }
}
