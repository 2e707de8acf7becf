//! The complementarity problem of unilateral constraints (pull-only cables, push-only
//! contacts): find λ with w = q + W λ, w ≥ 0, λ ≥ 0, wᵀλ = 0.
//!
//! W = J A⁻¹ Jᵀ is symmetric positive definite (or semi-definite when constraints are
//! redundant), so this is the bound-constrained quadratic program min ½ λᵀWλ + qᵀλ, λ ≥ 0,
//! solved here with the Lawson–Hanson active-set method: finite, exact up to round-off,
//! and fast for the tens of constraints a step has.
//!
//! The method is finite in exact arithmetic, but round-off can make it cycle on degenerate
//! problems (redundant contacts), so its pivots are capped; a solve that stops at the cap
//! says so ([`Lcp::capped`]) and returns its last feasible iterate.

use nalgebra::{DMatrix, DVector};

/// A solved complementarity problem.
#[derive(Clone, Debug, PartialEq)]
pub struct Lcp {
    /// The multipliers, λ ≥ 0.
    pub lambda: DVector<f64>,
    /// The solve stopped at its pivot cap instead of converging: λ is feasible but the
    /// complementarity conditions may not hold.
    pub capped: bool,
}

/// Solves the LCP (see the module docs) within 3n + 10 outer pivots.
pub fn solve_lcp(w: &DMatrix<f64>, q: &DVector<f64>) -> Lcp {
    solve_lcp_capped(w, q, 3 * q.len() + 10)
}

/// Solves the LCP with at most `max_pivots` constraints entering the passive set.
fn solve_lcp_capped(w: &DMatrix<f64>, q: &DVector<f64>, max_pivots: usize) -> Lcp {
    let n = q.len();
    let tol = 1e-12 * (1.0 + q.amax());
    let mut lambda = DVector::zeros(n);
    let mut passive = vec![false; n];
    let mut inner_capped = false;
    for pivot in 0..=max_pivots {
        let slack = q + w * &lambda;
        let entering = (0..n)
            .filter(|&i| !passive[i])
            .min_by(|&a, &b| slack[a].total_cmp(&slack[b]))
            .filter(|&j| slack[j] < -tol);
        let Some(j) = entering else {
            return feasible(lambda, inner_capped);
        };
        if pivot == max_pivots {
            break;
        }
        passive[j] = true;
        inner_capped |= !inner_iterations(w, q, &mut lambda, &mut passive, tol);
    }
    feasible(lambda, true)
}

/// The result from the last iterate, clipped to λ ≥ 0 against round-off.
fn feasible(lambda: DVector<f64>, capped: bool) -> Lcp {
    Lcp {
        lambda: lambda.map(|l| l.max(0.0)),
        capped,
    }
}

/// The inner loop: moves λ toward the unconstrained minimiser on the passive set, dropping
/// constraints whose multiplier would turn negative. False when it stopped at its cap of
/// n + 1 iterations (each drops a constraint, so it never should).
fn inner_iterations(
    w: &DMatrix<f64>,
    q: &DVector<f64>,
    lambda: &mut DVector<f64>,
    passive: &mut [bool],
    tol: f64,
) -> bool {
    let n = q.len();
    for _ in 0..n + 1 {
        let z = solve_on_set(w, q, passive);
        let blocking = (0..n)
            .filter(|&i| passive[i] && z[i] <= 0.0)
            .map(|i| lambda[i] / (lambda[i] - z[i]))
            .fold(f64::INFINITY, f64::min);
        if !blocking.is_finite() {
            *lambda = z;
            return true;
        }
        let alpha = blocking.clamp(0.0, 1.0);
        *lambda += (z - &*lambda) * alpha;
        for i in 0..n {
            if passive[i] && lambda[i] <= tol {
                passive[i] = false;
                lambda[i] = 0.0;
            }
        }
    }
    false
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
        let Lcp { lambda: l, capped } = solve_lcp(w, q);
        assert!(!capped);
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
        let l = solve_lcp(&w, &q).lambda;
        assert!((l.sum() - 2.0).abs() < 1e-9, "{l}");
        check(&w, &q);
    }

    #[test]
    fn a_solve_stopped_at_its_pivot_cap_says_so() {
        // Three violated independent constraints need three pivots.
        let w = DMatrix::identity(3, 3);
        let q = DVector::from_vec(vec![-1.0, -2.0, -3.0]);
        assert!(solve_lcp_capped(&w, &q, 1).capped);
        let full = solve_lcp_capped(&w, &q, 3);
        assert!(!full.capped && (full.lambda.sum() - 6.0).abs() < 1e-12);
    }
}
