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

/// Reward scaling by the running standard deviation of each environment's discounted
/// return (Gymnasium's `NormalizeReward`, as CleanRL uses it): the returns of the robot
/// task reach -10^4, far outside the range the critic's output layer starts in.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RewardScaler {
    /// Discount of the tracked return.
    pub gamma: f64,
    /// Running discounted return per environment.
    pub returns: Vec<f64>,
    /// Statistics of the discounted returns.
    pub stats: ObsNormalizer,
}

impl RewardScaler {
    /// A scaler for `num_envs` environments.
    pub fn new(num_envs: usize, gamma: f64) -> Self {
        Self {
            gamma,
            returns: vec![0.0; num_envs],
            stats: ObsNormalizer::new(1),
        }
    }

    /// Scales one vector step's rewards; `ended[i]` restarts environment i's return.
    pub fn scale(&mut self, rewards: &[f64], ended: &[bool]) -> Vec<f64> {
        for (g, r) in self.returns.iter_mut().zip(rewards) {
            *g = *g * self.gamma + r;
        }
        let batch: Vec<Vec<f64>> = self.returns.iter().map(|g| vec![*g]).collect();
        self.stats.update(&batch);
        let std = (self.stats.var[0] + 1e-8).sqrt();
        for (g, e) in self.returns.iter_mut().zip(ended) {
            if *e {
                *g = 0.0;
            }
        }
        let clip = self.stats.clip;
        rewards
            .iter()
            .map(|r| (r / std).clamp(-clip, clip))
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

    #[test]
    fn rewards_are_divided_by_the_spread_of_the_discounted_return() {
        let mut s = RewardScaler::new(2, 0.5);
        s.stats.count = 0.0;
        let a = s.scale(&[2.0, 4.0], &[false, true]);
        // Returns (2, 4): variance 1, so rewards pass unchanged; env 1's return restarts.
        assert!(
            (a[0] - 2.0).abs() < 1e-6 && (a[1] - 4.0).abs() < 1e-6,
            "{a:?}"
        );
        assert_eq!(s.returns, vec![2.0, 0.0]);
        let b = s.scale(&[1.0, 1.0], &[false, false]);
        // Returns now (2, 1); all four returns (2, 4, 2, 1) have variance 1.1875.
        let std = 1.1875f64.sqrt();
        assert!((b[0] - 1.0 / std).abs() < 1e-6, "{b:?}");
    }
}
