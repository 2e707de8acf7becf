//! Linear solves for Newton: a banded Cholesky factorisation (the rod's tangent stiffness
//! has half-bandwidth 5, so a solve costs O(N) instead of the O(N³) of a dense one) with a
//! dense LU fallback for the indefinite matrices an early Newton iterate can have.

use super::error::RodError;
use nalgebra::{DMatrix, DVector};

/// L of a banded Cholesky factorisation H = L Lᵀ, stored dense but filled only in the band.
struct BandedCholesky {
    lower: DMatrix<f64>,
    band: usize,
}

impl BandedCholesky {
    /// Factorises `h` (symmetric, half-bandwidth `band`); `None` when it is not positive
    /// definite.
    fn new(h: &DMatrix<f64>, band: usize) -> Option<Self> {
        let n = h.nrows();
        let mut l = DMatrix::zeros(n, n);
        for j in 0..n {
            let first = j.saturating_sub(band);
            let pivot = h[(j, j)] - (first..j).map(|k| l[(j, k)] * l[(j, k)]).sum::<f64>();
            if pivot.is_nan() || pivot <= 1e-14 * h[(j, j)].abs() {
                return None;
            }
            l[(j, j)] = pivot.sqrt();
            for i in j + 1..(j + band + 1).min(n) {
                let first = i.saturating_sub(band);
                let dot: f64 = (first..j).map(|k| l[(i, k)] * l[(j, k)]).sum();
                l[(i, j)] = (h[(i, j)] - dot) / l[(j, j)];
            }
        }
        Some(Self { lower: l, band })
    }

    fn solve(&self, b: &DVector<f64>) -> DVector<f64> {
        let (l, n) = (&self.lower, b.len());
        let mut y = b.clone();
        for i in 0..n {
            let first = i.saturating_sub(self.band);
            let dot: f64 = (first..i).map(|k| l[(i, k)] * y[k]).sum();
            y[i] = (y[i] - dot) / l[(i, i)];
        }
        for i in (0..n).rev() {
            let last = (i + self.band + 1).min(n);
            let dot: f64 = (i + 1..last).map(|k| l[(k, i)] * y[k]).sum();
            y[i] = (y[i] - dot) / l[(i, i)];
        }
        y
    }
}

/// Solves `h` x = b for each right-hand side (`h` symmetric with half-bandwidth `band`).
pub(super) fn solve_symmetric(
    h: &DMatrix<f64>,
    band: usize,
    rhs: &[&DVector<f64>],
) -> Result<Vec<DVector<f64>>, RodError> {
    if let Some(chol) = BandedCholesky::new(h, band) {
        return Ok(rhs.iter().map(|b| chol.solve(b)).collect());
    }
    let lu = h.clone().lu();
    rhs.iter()
        .map(|b| {
            lu.solve(b).ok_or_else(|| {
                RodError::NotConverged("the tangent stiffness became singular".into())
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn banded_cholesky_and_lu_agree_with_the_matrix() {
        let n = 12;
        // A tridiagonal-plus SPD matrix, and an indefinite one that takes the LU path.
        let spd = DMatrix::from_fn(n, n, |i, j| match i.abs_diff(j) {
            0 => 4.0,
            1 => -1.0,
            2 => 0.5,
            _ => 0.0,
        });
        let indefinite = &spd - DMatrix::identity(n, n) * 4.5;
        let b = DVector::from_fn(n, |i, _| (i as f64).sin());
        for h in [spd, indefinite] {
            let x = &solve_symmetric(&h, 2, &[&b]).unwrap()[0];
            assert!((&h * x - &b).norm() < 1e-12);
        }
    }
}
