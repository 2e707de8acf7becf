//! The actions a rollout takes: the policy's Gaussian or gSDE sample with its
//! log-probability, each drawn from its own stream of (update, step, environment) so that
//! slicing changes nothing, and the training disturbance (`disturbance_percent`) that the
//! environments are given on top of it.

use super::Trainer;
use super::random::{mix_seed, standard_normal};
use crate::rl::environment::{Environment, disturb};
use crate::rl::policy::{ACTOR_LATENT, SDE_EPSILON};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

impl<E: Environment> Trainer<E> {
    /// With `disturbance_percent`, the actions clipped and disturbed from a stream of
    /// (update, step, environment); `None` without it (the environments get the actions).
    pub(super) fn disturbed(&self, actions: &[Vec<f32>]) -> Option<Vec<Vec<f32>>> {
        let percent = self.config.disturbance_percent;
        if percent == 0.0 {
            return None;
        }
        let stream = self.updates * 1_000_003 + self.rollout.steps as u64;
        let mut disturbed = actions.to_vec();
        for (i, a) in disturbed.iter_mut().enumerate() {
            let mut rng = ChaCha8Rng::seed_from_u64(mix_seed(self.seed ^ 0xD157, stream, i as u64));
            a.iter_mut().for_each(|x| *x = x.clamp(-1.0, 1.0));
            disturb(a, percent, &mut rng);
        }
        Some(disturbed)
    }

    /// Environment `i`'s raw Gaussian action around its mean, and its log-probability.
    pub(super) fn sample_action(&self, i: usize, mean: &[f32], log_std: &[f32]) -> (Vec<f32>, f32) {
        // One stream per (update, environment, step): independent of slicing.
        let mut rng = ChaCha8Rng::seed_from_u64(mix_seed(
            self.seed ^ 0xA5A5,
            self.updates * 1_000_003 + self.rollout.steps as u64,
            i as u64,
        ));
        let mut a = Vec::with_capacity(self.act_dim);
        let mut lp = 0.0f64;
        for k in 0..self.act_dim {
            let z = standard_normal(&mut rng);
            let s = f64::from(log_std[k]);
            a.push((f64::from(mean[i * self.act_dim + k]) + s.exp() * z) as f32);
            lp += -0.5 * z * z - s - 0.5 * (std::f64::consts::TAU).ln();
        }
        (a, lp as f32)
    }

    /// Environment `i`'s gSDE action μ + h·W and its log-probability under the Gaussian of
    /// variance Σ_j h_j² σ_jk² + ε (`rl::policy`). W is drawn afresh every
    /// `sde_sample_freq` steps of the rollout (or once per rollout), from a stream of (update,
    /// block of steps, environment), so it needs no state of its own.
    pub(super) fn sample_sde_action(
        &self,
        i: usize,
        mean: &[f32],
        latent: &[f32],
        log_std: &[f32],
    ) -> (Vec<f32>, f32) {
        let (n, a) = (ACTOR_LATENT, self.act_dim);
        let block = match self.config.sde_sample_freq {
            0 => 0,
            freq => (self.rollout.steps / freq) as u64,
        };
        let mut rng = ChaCha8Rng::seed_from_u64(mix_seed(
            self.seed ^ 0x5DE5,
            self.updates * 1_000_003 + block,
            i as u64,
        ));
        let h = &latent[i * n..(i + 1) * n];
        let mut noise = vec![0.0f64; a];
        let mut variance = vec![SDE_EPSILON; a];
        for (j, &hj) in h.iter().enumerate() {
            let hj = f64::from(hj);
            for k in 0..a {
                let sigma = f64::from(log_std[j * a + k]).exp();
                noise[k] += hj * sigma * standard_normal(&mut rng);
                variance[k] += hj * hj * sigma * sigma;
            }
        }
        let mut lp = 0.0f64;
        let act = (0..a)
            .map(|k| {
                lp += -0.5 * noise[k] * noise[k] / variance[k]
                    - 0.5 * variance[k].ln()
                    - 0.5 * (std::f64::consts::TAU).ln();
                (f64::from(mean[i * a + k]) + noise[k]) as f32
            })
            .collect();
        (act, lp as f32)
    }
}

#[cfg(test)]
mod tests {
    use super::super::{Budget, Phase, Trainer};
    use crate::rl::environment::{Environment, Step, StepInfo};
    use crate::rl::ppo_config::PpoConfig;

    /// Records the actions it is given; episodes never end.
    struct GivenActions {
        given: Vec<f32>,
    }

    impl Environment for GivenActions {
        fn observation_dim(&self) -> usize {
            1
        }
        fn action_dim(&self) -> usize {
            2
        }
        fn reset(&mut self, _seed: u64) -> Vec<f32> {
            vec![0.0]
        }
        fn step(&mut self, action: &[f32]) -> Step {
            self.given.extend_from_slice(action);
            Step {
                observation: vec![0.0],
                reward: 0.0,
                terminated: false,
                truncated: false,
                info: StepInfo::default(),
            }
        }
    }

    /// With `disturbance_percent`, each environment is given the stored (sampled) action
    /// clipped and moved by at most that share, the band filled; without it, the stored
    /// action itself.
    #[test]
    fn the_training_disturbance_reaches_the_environment_not_the_stored_action() {
        for percent in [0.0, 30.0] {
            let config = PpoConfig {
                num_envs: 2,
                num_steps: 64,
                minibatch_size: 128,
                log_std_init: 0.5,
                disturbance_percent: percent,
                threads: 1,
                ..PpoConfig::default()
            };
            let envs = (0..2).map(|_| GivenActions { given: Vec::new() }).collect();
            let budget = Budget {
                steps: Some(1000),
                episodes: None,
            };
            let mut trainer = Trainer::new(envs, config, 4, budget).unwrap();
            while matches!(trainer.phase, Phase::Collect(_)) {
                trainer.collect(true);
            }
            // The rollout is indexed t * num_envs + env, two action components each.
            let stored = &trainer.rollout.actions;
            let mut widest = 0.0f32;
            for (e, env) in trainer.envs.iter().enumerate() {
                for (t, given) in env.given.chunks(2).enumerate() {
                    let raw = &stored[(t * 2 + e) * 2..(t * 2 + e) * 2 + 2];
                    for (g, r) in given.iter().zip(raw) {
                        if percent == 0.0 {
                            assert_eq!(g, r);
                        } else {
                            assert!((-1.0..=1.0).contains(g), "{g}");
                            let shift = (g - r.clamp(-1.0, 1.0)).abs();
                            assert!(shift <= 0.3 + 1e-6, "{shift}");
                            widest = widest.max(shift);
                        }
                    }
                }
            }
            if percent > 0.0 {
                assert!(
                    widest > 0.25,
                    "the disturbance is missing or narrow: {widest}"
                );
            }
        }
    }
}
