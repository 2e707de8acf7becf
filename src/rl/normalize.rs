//! Running observation normalisation (ppo.md, checklist item 5): the statistics belong to
//! the policy and are saved with it.

/// Running mean and variance per component, merged batch by batch (Chan et al.), with the
/// normalised value clipped to ±`clip`.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ObsNormalizer {
    /// Running mean.
    pub mean: Vec<f64>,
    /// Running (population) variance.
    pub var: Vec<f64>,
    /// Samples seen (starts at a small epsilon, as in Gymnasium's wrapper).
    pub count: f64,
    /// Clip of the normalised values.
    pub clip: f64,
}

impl ObsNormalizer {
    /// A fresh normaliser for `dim` components (mean 0, variance 1).
    pub fn new(dim: usize) -> Self {
        Self {
            mean: vec![0.0; dim],
            var: vec![1.0; dim],
            count: 1e-4,
            clip: 10.0,
        }
    }

    /// Merges a batch of observations into the statistics.
    pub fn update(&mut self, batch: &[Vec<f64>]) {
        if batch.is_empty() {
            return;
        }
        let n = batch.len() as f64;
        for k in 0..self.mean.len() {
            let mean_b = batch.iter().map(|x| x[k]).sum::<f64>() / n;
            let var_b = batch.iter().map(|x| (x[k] - mean_b).powi(2)).sum::<f64>() / n;
            let delta = mean_b - self.mean[k];
            let total = self.count + n;
            let m2 = self.var[k] * self.count + var_b * n + delta * delta * self.count * n / total;
            self.mean[k] += delta * n / total;
            self.var[k] = m2 / total;
        }
        self.count += n;
    }

    /// (x - mean) / sqrt(var + 1e-8), clipped.
    pub fn normalize(&self, x: &[f64]) -> Vec<f64> {
        x.iter()
            .zip(self.mean.iter().zip(&self.var))
            .map(|(v, (m, s2))| ((v - m) / (s2 + 1e-8).sqrt()).clamp(-self.clip, self.clip))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn batched_updates_equal_the_statistics_of_all_samples() {
        let data: Vec<Vec<f64>> = (0..50)
            .map(|i| vec![i as f64 * 0.3 - 2.0, (i * i) as f64 % 7.0])
            .collect();
        let mut n = ObsNormalizer::new(2);
        n.count = 0.0; // exact statistics, no prior
        for chunk in data.chunks(7) {
            n.update(chunk);
        }
        for k in 0..2 {
            let mean = data.iter().map(|x| x[k]).sum::<f64>() / 50.0;
            let var = data.iter().map(|x| (x[k] - mean).powi(2)).sum::<f64>() / 50.0;
            assert!(
                (n.mean[k] - mean).abs() < 1e-12 && (n.var[k] - var).abs() < 1e-10,
                "component {k}"
            );
        }
        let z = n.normalize(&[n.mean[0], 1e9]);
        assert!(z[0].abs() < 1e-12 && z[1] == 10.0, "{z:?}");
    }
}
