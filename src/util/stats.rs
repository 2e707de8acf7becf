//! Summary statistics shared by the benchmarks, the evaluations and the app's reports.

/// Median of the finite values, the mean of the middle two for an even count; NaN when
/// there are none.
pub fn median(values: &[f64]) -> f64 {
    quantile(values, 0.5)
}

/// The `q` quantile (0 ≤ q ≤ 1) of the finite values with linear interpolation between
/// order statistics (numpy's default); NaN when there are none.
pub fn quantile(values: &[f64], q: f64) -> f64 {
    let mut s: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    if s.is_empty() {
        return f64::NAN;
    }
    s.sort_by(f64::total_cmp);
    let pos = q.clamp(0.0, 1.0) * (s.len() - 1) as f64;
    let (lo, hi) = (pos.floor() as usize, pos.ceil() as usize);
    s[lo] + (pos - lo as f64) * (s[hi] - s[lo])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_and_quantiles_match_numpy() {
        // numpy.median([3, 1, 2]) = 2, numpy.median([4, 1, 3, 2]) = 2.5,
        // numpy.quantile([1, 2, 3, 4, 5], 0.95) = 4.8.
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&[4.0, 1.0, 3.0, 2.0]), 2.5);
        assert!((quantile(&[1.0, 2.0, 3.0, 4.0, 5.0], 0.95) - 4.8).abs() < 1e-12);
        assert!(median(&[]).is_nan());
        assert_eq!(median(&[f64::NAN, 7.0]), 7.0);
    }
}
