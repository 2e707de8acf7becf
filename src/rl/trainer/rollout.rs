//! Collecting a rollout: the policy's outputs for a vector step, the environments stepped
//! one at a time (the app's slices) or all in parallel, the finished vector step recorded
//! with its episode bookkeeping, and GAE over the full rollout.
//!
//! Time-limit truncations are bootstrapped with the value of the real final observation;
//! terminated and failed steps never are (ppo.md).

use super::buffers::{Pending, Rollout};
use super::tensors::{tensor2, to_vec, widen};
use super::{EpisodeRecord, Phase, RolloutStart, Trainer};
use crate::rl::environment::{Environment, Step, step_parallel};
use crate::rl::gae::{Transition, gae};
use crate::rl::policy_file::normalized;
use burn::tensor::Device;
use web_time::Instant;

/// A finished vector step's outcome per environment, as the rollout stores it.
struct VectorStep {
    results: Vec<Step>,
    /// Rewards as the environments gave them.
    raw: Vec<f64>,
    /// Rewards as trained on (scaled when `norm_reward` is on).
    rewards: Vec<f64>,
    ended: Vec<bool>,
    bootstrap: Vec<bool>,
}

impl<E: Environment> Trainer<E> {
    /// Advances collection: one environment (`all` false) or every remaining one; returns
    /// how many were stepped.
    pub(super) fn collect(&mut self, all: bool) -> usize {
        let start = Instant::now();
        if self.rollout.steps == 0 && matches!(self.phase, Phase::Collect(None)) {
            self.update_started = Instant::now();
            self.update_start_step = self.global_step;
            self.update_start_episodes = self.episodes;
            self.rollout_start = RolloutStart {
                obs_norm: self.obs_norm.clone(),
                reward_scale: self.reward_scale.clone(),
                env_episodes: self.env_episodes.clone(),
            };
            if self.current_obs.is_empty() {
                self.restart_episodes();
            }
        }
        let mut pending = match std::mem::replace(&mut self.phase, Phase::Collect(None)) {
            Phase::Collect(Some(p)) => p,
            _ => self.policy_outputs(),
        };
        let stepped = self.step_envs(&mut pending, all);
        if pending.next_env == self.envs.len() {
            self.finish_vector_step(pending);
        } else {
            self.phase = Phase::Collect(Some(pending));
        }
        self.costs
            .add_env_steps(stepped as u64, start.elapsed().as_secs_f64());
        stepped
    }

    /// Steps the next environment (`all` false) or every remaining one in parallel;
    /// returns how many were stepped.
    fn step_envs(&mut self, pending: &mut Pending, all: bool) -> usize {
        let n = self.envs.len();
        if all {
            let from = pending.next_env;
            let results = step_parallel(
                &mut self.envs[from..],
                &pending.given()[from..],
                self.threads,
            );
            for (slot, r) in pending.results[from..].iter_mut().zip(results) {
                *slot = Some(r);
            }
            pending.next_env = n;
            n - from
        } else {
            let i = pending.next_env;
            pending.results[i] = Some(self.envs[i].step(&pending.given()[i]));
            pending.next_env += 1;
            1
        }
    }

    /// Policy outputs for every environment's current observation.
    fn policy_outputs(&mut self) -> Pending {
        let n = self.envs.len();
        let obs = self.normalized_obs();
        let flat: Vec<f32> = obs.iter().flatten().copied().collect();
        let x = tensor2(flat, n, self.obs_dim, &Device::flex());
        let (mean, latent) = self.inference.actor.forward_with_latent(x.clone());
        let mean = to_vec(mean);
        let values = to_vec(self.inference.critic.forward(x));
        let log_std = to_vec(self.inference.actor.log_std.val());
        let (actions, logp): (Vec<Vec<f32>>, Vec<f32>) = if self.config.use_sde {
            let latent = to_vec(latent);
            (0..n)
                .map(|i| self.sample_sde_action(i, &mean, &latent, &log_std))
                .unzip()
        } else {
            (0..n)
                .map(|i| self.sample_action(i, &mean, &log_std))
                .unzip()
        };
        let disturbed = self.disturbed(&actions);
        Pending {
            obs,
            actions,
            disturbed,
            logp,
            values,
            results: vec![None; n],
            next_env: 0,
        }
    }

    /// Every environment's current observation as the networks see it.
    fn normalized_obs(&self) -> Vec<Vec<f32>> {
        self.current_obs
            .iter()
            .map(|o| normalized(&self.obs_norm, o, self.config.norm_obs))
            .collect()
    }

    /// V(s) of every environment's current observation.
    fn current_values(&self) -> Vec<f32> {
        let flat: Vec<f32> = self.normalized_obs().concat();
        let x = tensor2(flat, self.envs.len(), self.obs_dim, &Device::flex());
        to_vec(self.inference.critic.forward(x))
    }

    /// Records a completed vector step in the rollout; resets ended episodes.
    fn finish_vector_step(&mut self, mut pending: Pending) {
        let step = self.vector_step(std::mem::take(&mut pending.results));
        let final_values = self.truncation_values(&step);
        self.rollout.push(&pending, &step, &final_values);
        self.global_step += self.envs.len() as u64;
        self.advance_episodes(step);
        if self.config.updates_obs_norm() {
            let batch: Vec<Vec<f64>> = self.current_obs.iter().map(|o| widen(o)).collect();
            self.obs_norm.update(&batch);
        }
        if self.rollout.steps == self.config.num_steps {
            self.start_update();
        }
    }

    /// The environments' steps with their rewards (scaled) and how each one ended.
    fn vector_step(&mut self, results: Vec<Option<Step>>) -> VectorStep {
        let results: Vec<Step> = results
            .into_iter()
            .map(|r| r.expect("every environment was stepped"))
            .collect();
        let ended: Vec<bool> = results
            .iter()
            .map(|r| r.terminated || r.truncated)
            .collect();
        let raw: Vec<f64> = results.iter().map(|r| r.reward).collect();
        let rewards = if self.config.norm_reward {
            self.reward_scale.scale(&raw, &ended)
        } else {
            raw.clone()
        };
        let bootstrap: Vec<bool> = results
            .iter()
            .map(|r| !r.terminated && r.info.error.is_none())
            .collect();
        VectorStep {
            results,
            raw,
            rewards,
            ended,
            bootstrap,
        }
    }

    /// V(final observation) of time-limit truncations (they are bootstrapped); 0 for
    /// every other environment.
    fn truncation_values(&self, step: &VectorStep) -> Vec<f32> {
        let n = self.envs.len();
        let mut final_values = vec![0.0f32; n];
        let truncated: Vec<usize> = (0..n)
            .filter(|&i| step.ended[i] && step.bootstrap[i])
            .collect();
        if truncated.is_empty() {
            return final_values;
        }
        let flat: Vec<f32> = truncated
            .iter()
            .flat_map(|&i| {
                normalized(
                    &self.obs_norm,
                    &step.results[i].observation,
                    self.config.norm_obs,
                )
            })
            .collect();
        let x = tensor2(flat, truncated.len(), self.obs_dim, &Device::flex());
        for (&i, v) in truncated
            .iter()
            .zip(to_vec(self.inference.critic.forward(x)))
        {
            final_values[i] = v;
        }
        final_values
    }

    /// Adds the step to each episode; records and resets the episodes that ended.
    fn advance_episodes(&mut self, step: VectorStep) {
        for (i, result) in step.results.into_iter().enumerate() {
            self.episode_return[i] += step.raw[i];
            self.episode_length[i] += 1;
            if step.ended[i] {
                let record = EpisodeRecord {
                    episodic_return: self.episode_return[i],
                    length: self.episode_length[i],
                    success: result.info.success,
                    final_distance_mm: result.info.distance_mm,
                    error: result.info.error.is_some(),
                };
                self.finished.push(record.clone());
                self.recent.push(record);
                self.episodes += 1;
                self.current_obs[i] = self.reset_env(i);
            } else {
                self.current_obs[i] = result.observation;
            }
        }
    }

    /// GAE over the finished rollout: advantages and returns, indexed as the rollout.
    pub(super) fn advantages_and_returns(&self) -> (Vec<f32>, Vec<f32>) {
        let n = self.envs.len();
        let t_max = self.rollout.steps;
        let last = self.current_values(); // V(s_T) of the observations after the rollout
        let mut advantages = vec![0.0f32; n * t_max];
        let mut returns = vec![0.0f32; n * t_max];
        for e in 0..n {
            let steps = self.rollout.transitions(e, n, last[e]);
            let (adv, ret) = gae(&steps, self.config.gamma, self.config.gae_lambda);
            for t in 0..t_max {
                advantages[t * n + e] = adv[t] as f32;
                returns[t * n + e] = ret[t] as f32;
            }
        }
        (advantages, returns)
    }
}

impl Rollout {
    /// Appends a completed vector step.
    fn push(&mut self, pending: &Pending, step: &VectorStep, final_values: &[f32]) {
        for (obs, action) in pending.obs.iter().zip(&pending.actions) {
            self.obs.extend_from_slice(obs);
            self.actions.extend_from_slice(action);
        }
        self.logp.extend_from_slice(&pending.logp);
        self.values.extend_from_slice(&pending.values);
        self.rewards.extend_from_slice(&step.rewards);
        self.ended.extend_from_slice(&step.ended);
        self.bootstrap.extend_from_slice(&step.bootstrap);
        self.final_values.extend_from_slice(final_values);
        self.steps += 1;
    }

    /// Environment `e`'s transitions (of `n`), for GAE; `last_value` is V(s_T) of its
    /// observation after the rollout.
    fn transitions(&self, e: usize, n: usize, last_value: f32) -> Vec<Transition> {
        let t_max = self.steps;
        (0..t_max)
            .map(|t| {
                let k = t * n + e;
                let next_value = if self.ended[k] {
                    self.final_values[k]
                } else if t + 1 < t_max {
                    self.values[k + n]
                } else {
                    last_value
                };
                Transition {
                    reward: self.rewards[k],
                    value: f64::from(self.values[k]),
                    next_value: f64::from(next_value),
                    bootstrap: !self.ended[k] || self.bootstrap[k],
                    episode_end: self.ended[k],
                }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::super::{Budget, Phase, Trainer};
    use super::{tensor2, to_vec};
    use crate::rl::environment::{Environment, Step, StepInfo};
    use crate::rl::ppo_config::PpoConfig;
    use burn::tensor::Device;

    /// Episodes of three steps with reward 1: environment 0 ends them terminated, 1 at a
    /// time limit, 2 in a simulation error. The observation is (step in episode, id), so a
    /// final observation (3, id) differs from the next episode's first (0, id).
    struct ThreeSteps {
        id: usize,
        t: u32,
    }

    impl Environment for ThreeSteps {
        fn observation_dim(&self) -> usize {
            2
        }
        fn action_dim(&self) -> usize {
            1
        }
        fn reset(&mut self, _seed: u64) -> Vec<f32> {
            self.t = 0;
            vec![0.0, self.id as f32]
        }
        fn step(&mut self, _action: &[f32]) -> Step {
            self.t += 1;
            let end = self.t == 3;
            Step {
                observation: vec![self.t as f32, self.id as f32],
                reward: 1.0,
                terminated: end && self.id == 0,
                truncated: end && self.id != 0,
                info: StepInfo {
                    distance_mm: None,
                    success: false,
                    error: (end && self.id == 2).then(|| "diverged".into()),
                },
            }
        }
    }

    /// The trainer's advantages against GAE written out by hand (ppo.md): a terminated or
    /// failed step has no future, a time-limit step's future is V of its real final
    /// observation (not the reset one), and no advantage flows back across an episode end.
    #[test]
    fn truncation_and_termination_reach_gae_as_the_rules_say() {
        let config = PpoConfig {
            num_envs: 3,
            num_steps: 5,
            minibatch_size: 15,
            update_epochs: 1,
            norm_obs: false,
            norm_reward: false,
            threads: 1,
            ..PpoConfig::default()
        };
        let (gamma, lambda) = (config.gamma, config.gae_lambda);
        let envs = (0..3).map(|id| ThreeSteps { id, t: 0 }).collect();
        let budget = Budget {
            steps: Some(1000),
            episodes: None,
        };
        let mut trainer = Trainer::new(envs, config, 1, budget).unwrap();
        while matches!(trainer.phase, Phase::Collect(_)) {
            trainer.collect(true);
        }
        let Phase::Update(state) = &trainer.phase else {
            unreachable!("the rollout is full");
        };
        let critic = &trainer.inference.critic;
        let value = |k: u32, id: usize| -> f64 {
            let x = tensor2(vec![k as f32, id as f32], 1, 2, &Device::flex());
            f64::from(to_vec(critic.forward(x))[0])
        };
        for id in 0..3 {
            let mut next_advantage = 0.0;
            for t in (0..5u32).rev() {
                // Step t starts from (t mod 3) and reaches (t mod 3 + 1); the third ends it.
                let (k, reached) = (t % 3, t % 3 + 1);
                let ended = reached == 3;
                let future = match (ended, id) {
                    (true, 1) => value(3, 1),
                    (true, _) => 0.0,
                    (false, _) => value(reached, id),
                };
                let delta = 1.0 + gamma * future - value(k, id);
                let advantage = delta
                    + if ended {
                        0.0
                    } else {
                        gamma * lambda * next_advantage
                    };
                let got = f64::from(state.advantages[t as usize * 3 + id]);
                assert!(
                    (got - advantage).abs() < 1e-4 * (1.0 + advantage.abs()),
                    "env {id}, step {t}: {got} against {advantage}"
                );
                next_advantage = advantage;
            }
        }
    }

    /// gSDE's actions against the distribution their log-probability assumes: over many
    /// draws of W the noise a − μ has mean 0 and variance Σ_j h_j² σ_jk² + ε (the update's
    /// `sde_log_std`, a separate tensor implementation), the rollout's log-probability is
    /// that Gaussian's density, and each W is held for `sde_sample_freq` steps.
    #[test]
    fn gsde_noise_has_the_variance_its_log_probability_assumes() {
        use crate::rl::policy::sde_log_std;
        let config = PpoConfig {
            num_envs: 1,
            num_steps: 4,
            minibatch_size: 4,
            norm_obs: false,
            use_sde: true,
            sde_sample_freq: 2,
            log_std_init: -0.5,
            threads: 1,
            ..PpoConfig::default()
        };
        let budget = Budget {
            steps: Some(1000),
            episodes: None,
        };
        let mut trainer =
            Trainer::new(vec![ThreeSteps { id: 1, t: 0 }], config, 7, budget).unwrap();
        let obs = vec![0.5f32, 1.0];
        trainer.current_obs = vec![obs.clone()];
        let x = tensor2(obs, 1, 2, &Device::flex());
        let actor = &trainer.inference.actor;
        let (mean, latent) = actor.forward_with_latent(x);
        let mean = f64::from(to_vec(mean)[0]);
        let log_std = f64::from(to_vec(sde_log_std(latent, actor.log_std.val(), 1))[0]);
        let variance = (2.0 * log_std).exp();
        let n = 4000;
        let mut noise = Vec::with_capacity(n);
        for update in 0..n as u64 {
            trainer.updates = update;
            let p = trainer.policy_outputs();
            let e = f64::from(p.actions[0][0]) - mean;
            let density = -0.5 * e * e / variance - log_std - 0.5 * std::f64::consts::TAU.ln();
            assert!(
                (f64::from(p.logp[0]) - density).abs() < 1e-4 * (1.0 + density.abs()),
                "log-probability {} where the Gaussian gives {density}",
                p.logp[0]
            );
            noise.push(e);
        }
        let m = noise.iter().sum::<f64>() / n as f64;
        let var = noise.iter().map(|e| (e - m) * (e - m)).sum::<f64>() / (n - 1) as f64;
        // Three standard errors of the sample mean and of the sample variance.
        assert!(
            m.abs() < 3.0 * (variance / n as f64).sqrt(),
            "mean noise {m}"
        );
        let se = variance * (2.0 / (n - 1) as f64).sqrt();
        assert!(
            (var - variance).abs() < 3.0 * se,
            "variance {var} vs {variance}"
        );
        // Steps 0 and 1 share W, step 2 draws a new one.
        trainer.updates = 0;
        let at = |t: &mut Trainer<ThreeSteps>, step: usize| {
            t.rollout.steps = step;
            t.policy_outputs().actions[0][0]
        };
        let (a0, a1, a2) = (
            at(&mut trainer, 0),
            at(&mut trainer, 1),
            at(&mut trainer, 2),
        );
        assert_eq!(a0, a1, "W is held for sde_sample_freq steps");
        assert_ne!(a0, a2, "W is drawn afresh after sde_sample_freq steps");
    }
}
