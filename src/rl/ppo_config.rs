//! Every PPO setting in one struct, with the paper's and CleanRL's defaults, overridable
//! from a TOML file (`--config FILE`: any subset of the fields; unknown names are errors).
//!
//! "Batch 512" in the paper is read as the minibatch size (Stable-Baselines3, which the
//! authors' SOFA + Python stack used, calls the minibatch `batch_size`). A rollout is
//! `num_envs × num_steps` = 8 × 256 = 2048 transitions (SB3's and CleanRL's `n_steps`),
//! split into 4 minibatches of 512 for each of 10 epochs.

use super::RlError;
use serde::{Deserialize, Serialize};

/// PPO hyperparameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PpoConfig {
    /// Environments stepped in parallel.
    pub num_envs: usize,
    /// Steps per environment per rollout.
    pub num_steps: usize,
    /// Transitions per gradient step (the paper's "batch 512").
    pub minibatch_size: usize,
    /// Passes over each rollout.
    pub update_epochs: usize,
    /// Adam learning rate (the paper's 3e-4).
    pub learning_rate: f64,
    /// Anneal the learning rate linearly over the run: the update whose rollout starts with a
    /// fraction f of the budget spent runs at `learning_rate` × (1 − f).
    pub anneal_lr: bool,
    /// Discount factor.
    pub gamma: f64,
    /// GAE λ.
    pub gae_lambda: f64,
    /// PPO clip ε for the policy ratio.
    pub clip_coef: f64,
    /// Clip the value update around the old value by the same ε.
    pub clip_vloss: bool,
    /// Entropy bonus coefficient (0, as Stable-Baselines3's default; see the crate docs).
    pub ent_coef: f64,
    /// Value loss coefficient.
    pub vf_coef: f64,
    /// Global gradient-norm clip.
    pub max_grad_norm: f64,
    /// Stop an update's epochs early once the approximate KL passes this (none: never).
    pub target_kl: Option<f64>,
    /// Normalise advantages per minibatch.
    pub norm_adv: bool,
    /// Normalise observations with running statistics (saved with the policy).
    pub norm_obs: bool,
    /// Scale rewards by the running standard deviation of the discounted return.
    pub norm_reward: bool,
    /// Initial log standard deviation of the Gaussian exploration.
    pub log_std_init: f64,
    /// Learn the log-std (false keeps the paper's fixed exploration variance).
    pub learn_log_std: bool,
    /// With `--init-from`: every log-std of the trained policy set to this value instead of
    /// kept (none keeps it). A narrower exploration than the policy ended with, for a
    /// tighter tolerance: with π1's std of about 0.35 of the action range the noise moves
    /// the tip by more than a 1–2 mm tolerance a step.
    pub retrain_log_std: Option<f64>,
    /// Keep the observation statistics as they start (an inherited policy's with
    /// `--init-from`) instead of updating them with every rollout. A policy retrained on
    /// another region otherwise sees its inputs drift as that region's observations enter
    /// the running statistics: retraining π1 on `free-circle`, the normalised target height
    /// moved by 0.2 σ against the tip's (about 4 mm) within 60 k steps, and the policy lost
    /// its 2 mm success at any learning rate tried (3e-4, 1e-4, 5e-5).
    pub freeze_obs_norm: bool,
    /// The paper's disturbance noise (%, as `eval --noise`) added to every action the
    /// environments are given while training, on top of the exploration; the stored action
    /// and its log-probability stay the policy's own, so the noise is part of the
    /// environment's dynamics. 0 (the default) trains as the paper does, without it.
    pub disturbance_percent: f64,
    /// The navigation environments' shaped approach term while training
    /// ([`EnvConfig::depth_reward_per_mm`](crate::rl::EnvConfig), per mm inside the
    /// tolerance); `train` sets it on them. 0 (the default) is the paper's reward.
    pub depth_reward_per_mm: f64,
    /// The navigation environments' settle steps while training
    /// ([`EnvConfig::settle_steps`](crate::rl::EnvConfig): steps the tip must stay inside
    /// the tolerance before the episode succeeds); `train` sets it on them, and `eval
    /// --settle-steps` measures the same way. 0 (the default) is the paper's episode.
    pub settle_steps: u32,
    /// Generalized state-dependent exploration (gSDE, SB3's `use_sde`): noise linear in the
    /// actor's last hidden layer, with a learned `[64, act_dim]` σ (see `rl::policy`).
    pub use_sde: bool,
    /// With gSDE, draw fresh noise weights every this many steps (0: once per rollout, SB3's
    /// −1).
    pub sde_sample_freq: usize,
    /// Width of the actor's first hidden layer (its second, the features gSDE uses, is 64).
    pub actor_hidden: usize,
    /// Width of each of the critic's two hidden layers.
    pub critic_hidden: usize,
    /// A tanh on the action mean (the paper's "tanh in the final layer"); off, the mean is
    /// unbounded and the environment clips the action, as in Stable-Baselines3.
    pub tanh_mean: bool,
    /// Threads that step environments (0: all cores).
    pub threads: usize,
    /// Write a checkpoint every this many updates.
    pub checkpoint_every: usize,
}

impl Default for PpoConfig {
    fn default() -> Self {
        Self {
            num_envs: 8,
            num_steps: 256,
            minibatch_size: 512,
            update_epochs: 10,
            learning_rate: 3e-4,
            anneal_lr: true,
            gamma: 0.99,
            gae_lambda: 0.95,
            clip_coef: 0.2,
            clip_vloss: true,
            ent_coef: 0.0,
            vf_coef: 0.5,
            max_grad_norm: 0.5,
            target_kl: None,
            norm_adv: true,
            norm_obs: true,
            norm_reward: true,
            log_std_init: 0.0,
            learn_log_std: true,
            retrain_log_std: None,
            freeze_obs_norm: false,
            disturbance_percent: 0.0,
            depth_reward_per_mm: 0.0,
            settle_steps: 0,
            use_sde: false,
            sde_sample_freq: 0,
            actor_hidden: 128,
            critic_hidden: 256,
            tanh_mean: true,
            threads: 0,
            checkpoint_every: 10,
        }
    }
}

impl PpoConfig {
    /// Transitions per rollout.
    pub fn batch_size(&self) -> usize {
        self.num_envs * self.num_steps
    }

    /// The observation statistics are updated with every rollout (normalised and not frozen).
    pub fn updates_obs_norm(&self) -> bool {
        self.norm_obs && !self.freeze_obs_norm
    }

    /// Reads a TOML file of overrides on top of the defaults.
    pub fn from_toml(text: &str) -> Result<Self, RlError> {
        let config: Self =
            toml::from_str(text).map_err(|e| RlError::Config(e.message().to_string()))?;
        config.validate()?;
        Ok(config)
    }

    /// Checks that the settings make a runnable trainer.
    pub fn validate(&self) -> Result<(), RlError> {
        let positive = [
            ("num_envs", self.num_envs),
            ("num_steps", self.num_steps),
            ("minibatch_size", self.minibatch_size),
            ("update_epochs", self.update_epochs),
            ("checkpoint_every", self.checkpoint_every),
            ("actor_hidden", self.actor_hidden),
            ("critic_hidden", self.critic_hidden),
        ];
        for (name, v) in positive {
            if v == 0 {
                return Err(RlError::Config(format!("{name} must be at least 1")));
            }
        }
        if self.minibatch_size > self.batch_size() {
            return Err(RlError::Config(format!(
                "minibatch_size {} is larger than a rollout (num_envs × num_steps = {})",
                self.minibatch_size,
                self.batch_size()
            )));
        }
        let unit = [("gamma", self.gamma), ("gae_lambda", self.gae_lambda)];
        for (name, v) in unit {
            if !(0.0..=1.0).contains(&v) {
                return Err(RlError::Config(format!(
                    "{name} must be in [0, 1], got {v}"
                )));
            }
        }
        let finite_non_negative = [
            ("learning_rate", self.learning_rate),
            ("clip_coef", self.clip_coef),
            ("ent_coef", self.ent_coef),
            ("vf_coef", self.vf_coef),
            ("max_grad_norm", self.max_grad_norm),
            ("depth_reward_per_mm", self.depth_reward_per_mm),
        ];
        for (name, v) in finite_non_negative {
            if !v.is_finite() || v < 0.0 {
                return Err(RlError::Config(format!(
                    "{name} must be a finite non-negative number, got {v}"
                )));
            }
        }
        if !(0.0..=100.0).contains(&self.disturbance_percent) {
            return Err(RlError::Config(format!(
                "disturbance_percent must be between 0 and 100, got {}",
                self.disturbance_percent
            )));
        }
        if !self.log_std_init.is_finite() || self.retrain_log_std.is_some_and(|v| !v.is_finite()) {
            return Err(RlError::Config(
                "log_std_init and retrain_log_std must be finite".into(),
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn toml_overrides_only_what_it_names() {
        let c = PpoConfig::from_toml("gamma = 0.9\nnum_envs = 4\n").unwrap();
        assert_eq!((c.gamma, c.num_envs), (0.9, 4));
        assert_eq!(c.learning_rate, 3e-4);
        assert_eq!(c.minibatch_size, 512);
        let err = PpoConfig::from_toml("gama = 0.9").unwrap_err();
        assert!(err.is_bad_input(), "a bad config is the user's input");
        assert!(err.to_string().contains("gama"), "{err}");
        let err = PpoConfig::from_toml("num_steps = 8\nnum_envs = 2").unwrap_err();
        assert!(err.to_string().contains("minibatch_size"), "{err}");
        assert!(PpoConfig::from_toml("gamma = \"high\"").is_err());
    }
}
