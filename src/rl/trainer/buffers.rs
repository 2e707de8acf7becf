//! What the trainer's two phases carry between slices: the policy outputs of a vector step
//! whose environments are not all stepped yet, the rollout buffer, and the progress through
//! an update's minibatches. Plain data; the phases' work is in `rollout` and `update`.

use crate::rl::environment::Step;

/// Policy outputs for one vector step, waiting for the environments to be stepped.
pub(super) struct Pending {
    /// Each environment's observation as the networks saw it.
    pub(super) obs: Vec<Vec<f32>>,
    /// Each environment's raw sampled action (only the environment clips).
    pub(super) actions: Vec<Vec<f32>>,
    /// With `disturbance_percent`, each action clipped and disturbed (what the environment
    /// is given instead); `None` without it.
    pub(super) disturbed: Option<Vec<Vec<f32>>>,
    /// Log-probability of each action.
    pub(super) logp: Vec<f32>,
    /// V(s) of each observation.
    pub(super) values: Vec<f32>,
    /// Each environment's step, once it is taken.
    pub(super) results: Vec<Option<Step>>,
    /// The next environment to step.
    pub(super) next_env: usize,
}

impl Pending {
    /// What the environments are given: the disturbed actions, or the actions themselves.
    pub(super) fn given(&self) -> &[Vec<f32>] {
        self.disturbed.as_deref().unwrap_or(&self.actions)
    }
}

/// The rollout buffer, indexed t * num_envs + env.
#[derive(Default)]
pub(super) struct Rollout {
    /// Observations as the networks saw them, `observation_dim` values each.
    pub(super) obs: Vec<f32>,
    /// Raw sampled actions, `action_dim` values each.
    pub(super) actions: Vec<f32>,
    /// Log-probabilities of the actions.
    pub(super) logp: Vec<f32>,
    /// V(s) of the observations.
    pub(super) values: Vec<f32>,
    /// Rewards as trained on (scaled when `norm_reward` is on).
    pub(super) rewards: Vec<f64>,
    /// The step ended its episode (terminated, failed or truncated).
    pub(super) ended: Vec<bool>,
    /// The step's next state is bootstrapped (not terminated, no simulation error).
    pub(super) bootstrap: Vec<bool>,
    /// V(final observation) of truncated steps (0 elsewhere).
    pub(super) final_values: Vec<f32>,
    /// Vector steps collected.
    pub(super) steps: usize,
}

/// Progress through the minibatches of one update.
pub(super) struct UpdateState {
    /// GAE advantages, indexed as the rollout.
    pub(super) advantages: Vec<f32>,
    /// Returns (advantage + value), indexed as the rollout.
    pub(super) returns: Vec<f32>,
    /// This epoch's shuffled transition indices.
    pub(super) order: Vec<usize>,
    /// Epochs done.
    pub(super) epoch: usize,
    /// The next position in `order`.
    pub(super) next: usize,
    /// The update's learning rate.
    pub(super) lr: f64,
    /// Sums over minibatches of the policy loss, the value loss and the entropy.
    pub(super) sums: [f64; 3],
    /// Minibatches done.
    pub(super) count: usize,
    /// Share of clipped ratios of each minibatch.
    pub(super) clipfracs: Vec<f64>,
    /// The last minibatch's approximate KL: the old estimator and the unbiased one.
    pub(super) kl: [f64; 2],
}
