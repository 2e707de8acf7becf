//! PPO-Clip as a resumable state machine: collect a rollout, then update minibatch by
//! minibatch. The same trainer runs flat out headless ([`Trainer::run_update`]) and in
//! small slices from the app's frame loop ([`Trainer::step_slice`], [`Trainer::run_for`]):
//! the smallest slice is one environment step or one minibatch update.
//!
//! Checklist of ppo.md: GAE that bootstraps time-limit truncations with the value of the
//! real final observation and never bootstraps a terminated or failed step; raw sampled
//! actions and their log-probabilities are stored, only the environment clips; advantages
//! are normalised per minibatch; observation statistics belong to the policy; every random
//! draw comes from a seeded generator derived from (seed, update, environment), so a run
//! is the same for the same seed and does not depend on slicing or thread count.
//!
//! This file holds the trainer, its public interface and the phase machine; collecting is
//! in `rollout`, the gradient steps in `update`, the update's metrics in `report`.

mod buffers;
mod random;
mod report;
mod rollout;
mod sampling;
mod tensors;
mod update;

use self::buffers::{Pending, Rollout, UpdateState};
use self::random::mix_seed;
use self::tensors::widen;
use super::RlError;
use super::environment::{Environment, thread_count};
use super::metrics::UpdateMetrics;
use super::normalize::{ObsNormalizer, RewardScaler};
use super::policy::{ActorCritic, ModelShape, training_device};
use super::policy_file::{Policy, PolicyMeta};
use super::ppo_config::PpoConfig;
use burn::module::Module;
use burn::optim::{AdamConfig, ModuleOptimizer};
use burn::tensor::Device;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::time::Duration;
use web_time::Instant;

/// When a run ends: after this many environment steps and/or episodes (the first reached).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Budget {
    /// Environment steps (summed over all environments).
    pub steps: Option<u64>,
    /// Finished episodes.
    pub episodes: Option<u64>,
}

/// One finished episode, as the progress display and the app's plots show it.
#[derive(Clone, Debug, PartialEq)]
pub struct EpisodeRecord {
    /// Undiscounted return.
    pub episodic_return: f64,
    /// Steps.
    pub length: u32,
    /// Reached its target.
    pub success: bool,
    /// Distance at the end (mm), for tasks with targets.
    pub final_distance_mm: Option<f64>,
    /// A simulation error ended it.
    pub error: bool,
}

/// What a trainer must keep across a restart besides weights and optimiser state.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrainerState {
    /// PPO settings.
    pub config: PpoConfig,
    /// Run seed.
    pub seed: u64,
    /// When the run ends.
    pub budget: Budget,
    /// Updates done.
    pub updates: u64,
    /// Environment steps done.
    pub global_step: u64,
    /// Episodes finished.
    pub episodes: u64,
    /// Episodes started per environment (their reset seeds derive from it).
    pub env_episodes: Vec<u64>,
    /// Observation statistics.
    pub obs_norm: ObsNormalizer,
    /// Reward scaling statistics.
    pub reward_scale: RewardScaler,
    /// Seconds trained before this session.
    pub wall_s: f64,
}

/// Average wall time of the smallest slices (seconds), for the app's budget and the README.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SliceCosts {
    /// One environment step, including its share of the batched policy forward pass.
    pub env_step_s: f64,
    /// One minibatch gradient step.
    pub minibatch_s: f64,
    env_steps: u64,
    minibatches: u64,
}

impl SliceCosts {
    /// Adds `steps` environment steps that took `elapsed_s` together.
    fn add_env_steps(&mut self, steps: u64, elapsed_s: f64) {
        let total = self.env_step_s * self.env_steps as f64 + elapsed_s;
        self.env_steps += steps;
        self.env_step_s = total / self.env_steps as f64;
    }

    /// Adds one minibatch that took `elapsed_s`.
    fn add_minibatch(&mut self, elapsed_s: f64) {
        self.minibatch_s = (self.minibatch_s * self.minibatches as f64 + elapsed_s)
            / (self.minibatches + 1) as f64;
        self.minibatches += 1;
    }
}

/// What the trainer does next: collect (with the vector step in progress, if any), or
/// update.
enum Phase {
    Collect(Option<Pending>),
    Update(Box<UpdateState>),
}

/// The PPO trainer over a vector of environments.
pub struct Trainer<E: Environment> {
    config: PpoConfig,
    seed: u64,
    budget: Budget,
    envs: Vec<E>,
    threads: usize,
    obs_dim: usize,
    act_dim: usize,
    device: Device,
    model: Option<ActorCritic>,
    inference: ActorCritic,
    optim: ModuleOptimizer,
    obs_norm: ObsNormalizer,
    reward_scale: RewardScaler,
    current_obs: Vec<Vec<f32>>,
    episode_return: Vec<f64>,
    episode_length: Vec<u32>,
    env_episodes: Vec<u64>,
    rollout: Rollout,
    phase: Phase,
    updates: u64,
    global_step: u64,
    episodes: u64,
    finished: Vec<EpisodeRecord>,
    recent: Vec<EpisodeRecord>,
    wall_before_s: f64,
    started: Instant,
    update_started: Instant,
    update_start_step: u64,
    update_start_episodes: u64,
    /// The statistics and reset seeds as the rollout in flight found them, so that
    /// dropping it leaves nothing behind.
    rollout_start: RolloutStart,
    costs: SliceCosts,
    /// Slices run by [`Trainer::step_slice`] in this session (a recording's schedule counts
    /// them).
    slices: u64,
}

/// What collecting a rollout changes besides the counters and the buffers.
#[derive(Clone, Debug)]
struct RolloutStart {
    obs_norm: ObsNormalizer,
    reward_scale: RewardScaler,
    env_episodes: Vec<u64>,
}

impl TrainerState {
    /// The state of a run that has not started.
    fn fresh(config: PpoConfig, seed: u64, budget: Budget, obs_dim: usize) -> Self {
        Self {
            seed,
            budget,
            updates: 0,
            global_step: 0,
            episodes: 0,
            env_episodes: vec![0; config.num_envs],
            obs_norm: ObsNormalizer::new(obs_dim),
            reward_scale: RewardScaler::new(config.num_envs, config.gamma),
            wall_s: 0.0,
            config,
        }
    }
}

impl<E: Environment> Trainer<E> {
    /// A fresh run over `envs` (`config.num_envs` of them), seeded with `seed`.
    pub fn new(
        envs: Vec<E>,
        config: PpoConfig,
        seed: u64,
        budget: Budget,
    ) -> Result<Self, RlError> {
        config.validate()?;
        if envs.len() != config.num_envs {
            return Err(RlError::Settings(format!(
                "{} environments for num_envs = {}",
                envs.len(),
                config.num_envs
            )));
        }
        let obs_dim = envs[0].observation_dim();
        let act_dim = envs[0].action_dim();
        let device = training_device(seed);
        let model = fresh_model(obs_dim, act_dim, &config, seed, &device);
        let state = TrainerState::fresh(config, seed, budget, obs_dim);
        Ok(Self::assemble(
            envs,
            state,
            model,
            fresh_optimizer(),
            device,
        ))
    }

    /// Continues a run from its saved state, weights and optimiser.
    pub fn resume(
        envs: Vec<E>,
        state: TrainerState,
        model: ActorCritic,
        optim: ModuleOptimizer,
    ) -> Result<Self, RlError> {
        state.config.validate()?;
        if envs.len() != state.config.num_envs || state.env_episodes.len() != envs.len() {
            return Err(RlError::Settings(
                "the checkpoint's environment count does not match".into(),
            ));
        }
        let device = training_device(mix_seed(state.seed, state.updates, 7));
        let model = trainable(model, &device);
        Ok(Self::assemble(envs, state, model, optim, device))
    }

    fn assemble(
        envs: Vec<E>,
        state: TrainerState,
        model: ActorCritic,
        optim: ModuleOptimizer,
        device: Device,
    ) -> Self {
        let obs_dim = envs[0].observation_dim();
        let act_dim = envs[0].action_dim();
        let n = envs.len();
        let mut trainer = Self {
            threads: thread_count(state.config.threads),
            config: state.config,
            seed: state.seed,
            budget: state.budget,
            envs,
            obs_dim,
            act_dim,
            inference: model.valid(),
            model: Some(model),
            device,
            optim,
            obs_norm: state.obs_norm.clone(),
            reward_scale: state.reward_scale.clone(),
            current_obs: Vec::new(),
            episode_return: vec![0.0; n],
            episode_length: vec![0; n],
            env_episodes: state.env_episodes.clone(),
            rollout: Rollout::default(),
            phase: Phase::Collect(None),
            updates: state.updates,
            global_step: state.global_step,
            episodes: state.episodes,
            finished: Vec::new(),
            recent: Vec::new(),
            wall_before_s: state.wall_s,
            started: Instant::now(),
            update_started: Instant::now(),
            update_start_step: state.global_step,
            update_start_episodes: state.episodes,
            rollout_start: RolloutStart {
                obs_norm: state.obs_norm,
                reward_scale: state.reward_scale,
                env_episodes: state.env_episodes,
            },
            costs: SliceCosts::default(),
            slices: 0,
        };
        trainer.restart_episodes();
        trainer
    }

    /// Starts every environment's next episode and counts the first observations in the
    /// statistics: at the start and after a dropped rollout, as a resumed run does.
    pub(super) fn restart_episodes(&mut self) {
        let n = self.envs.len();
        self.current_obs = (0..n).map(|i| self.reset_env(i)).collect();
        let first: Vec<Vec<f64>> = self.current_obs.iter().map(|o| widen(o)).collect();
        if self.config.updates_obs_norm() {
            self.obs_norm.update(&first);
        }
    }

    /// Replaces actor and critic with a trained policy's, and its observation and
    /// reward-scaling statistics (the paper's retrain strategy, `--init-from`); the
    /// optimiser starts afresh.
    pub fn init_from(&mut self, policy: &Policy) -> Result<(), RlError> {
        if policy.meta.observation_dim != self.obs_dim || policy.meta.action_dim != self.act_dim {
            return Err(RlError::Policy(format!(
                "the policy has {} observations and {} actions; this task has {} and {}",
                policy.meta.observation_dim, policy.meta.action_dim, self.obs_dim, self.act_dim
            )));
        }
        let (theirs, ours) = (
            policy.meta.model_shape(),
            ModelShape::new(self.obs_dim, self.act_dim, &self.config),
        );
        if theirs != ours {
            return Err(RlError::Policy(format!(
                "the policy's network is {theirs:?}; these settings make {ours:?} (set actor_hidden, critic_hidden, use_sde and tanh_mean to match)"
            )));
        }
        let mut model = policy.model.clone();
        if let Some(log_std) = self.config.retrain_log_std {
            model.actor.set_log_std(log_std as f32);
        }
        let model = trainable(model, &self.device);
        self.inference = model.valid();
        self.model = Some(model);
        self.optim = fresh_optimizer();
        self.obs_norm = policy.meta.obs_norm.clone();
        if let Some(stats) = &policy.meta.reward_stats {
            self.reward_scale.stats = stats.clone();
        }
        Ok(())
    }

    /// Starts the reward scaling afresh (after [`Trainer::init_from`], which carries the
    /// policy's).
    pub fn reset_reward_scale(&mut self) {
        self.reward_scale = RewardScaler::new(self.config.num_envs, self.config.gamma);
    }

    /// Starts environment `i`'s next episode; returns its first observation.
    fn reset_env(&mut self, i: usize) -> Vec<f32> {
        let seed = mix_seed(self.seed, i as u64 + 1, self.env_episodes[i]);
        self.env_episodes[i] += 1;
        self.episode_return[i] = 0.0;
        self.episode_length[i] = 0;
        self.envs[i].reset(seed)
    }

    /// The PPO settings.
    pub fn config(&self) -> &PpoConfig {
        &self.config
    }
    /// Updates done.
    pub fn updates(&self) -> u64 {
        self.updates
    }
    /// Environment steps done.
    pub fn global_step(&self) -> u64 {
        self.global_step
    }
    /// Episodes finished.
    pub fn episodes(&self) -> u64 {
        self.episodes
    }
    /// The task settings of the environments.
    pub fn describe_env(&self) -> serde_json::Value {
        self.envs[0].describe()
    }
    /// The environments (the app shows one of them).
    pub fn envs(&self) -> &[E] {
        &self.envs
    }
    /// Slices run in this session: one per [`Trainer::step_slice`] call.
    pub fn slices_run(&self) -> u64 {
        self.slices
    }

    /// Average wall time of the smallest slices so far.
    pub fn slice_costs(&self) -> SliceCosts {
        self.costs
    }
    /// Seconds trained, over resumes.
    pub fn wall_s(&self) -> f64 {
        self.wall_before_s + self.started.elapsed().as_secs_f64()
    }
    /// Episodes finished since the last call (for live plots).
    pub fn take_finished_episodes(&mut self) -> Vec<EpisodeRecord> {
        std::mem::take(&mut self.recent)
    }

    /// Share of the budget used, in [0, 1] (0 when there is no budget).
    pub fn progress(&self) -> f64 {
        self.progress_at(self.global_step, self.episodes)
    }

    /// The fraction of the budget that `steps` and `episodes` stand for.
    fn progress_at(&self, steps: u64, episodes: u64) -> f64 {
        let s = self
            .budget
            .steps
            .map_or(0.0, |n| steps as f64 / n.max(1) as f64);
        let e = self
            .budget
            .episodes
            .map_or(0.0, |n| episodes as f64 / n.max(1) as f64);
        s.max(e).min(1.0)
    }

    /// Whether the budget is spent (checked at update boundaries).
    pub fn is_done(&self) -> bool {
        matches!(self.phase, Phase::Collect(None))
            && self.rollout.steps == 0
            && (self.budget.steps.is_some() || self.budget.episodes.is_some())
            && self.progress() >= 1.0
    }

    /// The state to save with the weights at an update boundary.
    pub fn state(&self) -> TrainerState {
        TrainerState {
            config: self.config.clone(),
            seed: self.seed,
            budget: self.budget,
            updates: self.updates,
            global_step: self.global_step,
            episodes: self.episodes,
            env_episodes: self.env_episodes.clone(),
            obs_norm: self.obs_norm.clone(),
            reward_scale: self.reward_scale.clone(),
            wall_s: self.wall_s(),
        }
    }

    /// The model (autodiff device) as of the last completed update.
    pub fn model(&self) -> &ActorCritic {
        self.model
            .as_ref()
            .expect("the model is only out during an optimiser step")
    }

    /// The optimiser, for checkpoints.
    pub fn optimizer(&self) -> &ModuleOptimizer {
        &self.optim
    }

    /// Changes the budget (e.g. when a resumed run is given a new `--steps`).
    pub fn set_budget(&mut self, budget: Budget) {
        self.budget = budget;
    }

    /// The current policy, with metadata filled by `meta` (everything but statistics and
    /// counters, which the trainer supplies).
    pub fn policy(&self, mut meta: PolicyMeta) -> Policy {
        meta.observation_dim = self.obs_dim;
        meta.action_dim = self.act_dim;
        meta.ppo = self.config.clone();
        meta.obs_norm = self.obs_norm.clone();
        meta.reward_stats = Some(self.reward_scale.stats.clone());
        meta.trained_steps = self.global_step;
        meta.trained_episodes = self.episodes;
        meta.seed = self.seed;
        Policy::new(meta, self.model())
    }

    /// Whether the next slice collects (an environment step) rather than updates.
    pub fn is_collecting(&self) -> bool {
        matches!(self.phase, Phase::Collect(_))
    }

    /// Runs the smallest unit of work: one environment step while collecting, one
    /// minibatch while updating. Returns the metrics when an update completes.
    pub fn step_slice(&mut self) -> Option<UpdateMetrics> {
        self.slices += 1;
        match &self.phase {
            Phase::Collect(_) => {
                self.collect(false);
                None
            }
            Phase::Update(_) => self.minibatch(),
        }
    }

    /// Like [`Trainer::step_slice`], but steps every environment left in this vector step
    /// at once, in parallel on the trainer's threads. It counts as one slice per
    /// environment stepped, so that many [`Trainer::step_slice`] calls do the same work.
    pub fn step_vector_slice(&mut self) -> Option<UpdateMetrics> {
        match &self.phase {
            Phase::Collect(_) => {
                self.slices += self.collect(true) as u64;
                None
            }
            Phase::Update(_) => {
                self.slices += 1;
                self.minibatch()
            }
        }
    }

    /// The threads environment steps run on (`PpoConfig::threads`, 0 resolved to every
    /// core).
    pub fn threads(&self) -> usize {
        self.threads
    }

    /// Runs slices until `budget` of wall time has passed (at least one slice).
    pub fn run_for(&mut self, budget: Duration) -> Vec<UpdateMetrics> {
        let start = Instant::now();
        self.run_for_clock(budget, &mut || start.elapsed())
    }

    /// Runs slices until `now()` (time since the call began) reaches `budget`, at least
    /// one slice: the work overshoots the budget by at most the last slice. The clock is a
    /// parameter so the frame loop's budget can be checked with a simulated clock.
    pub fn run_for_clock(
        &mut self,
        budget: Duration,
        now: &mut dyn FnMut() -> Duration,
    ) -> Vec<UpdateMetrics> {
        let mut out = Vec::new();
        loop {
            if self.is_done() {
                return out;
            }
            if let Some(m) = self.step_slice() {
                out.push(m);
            }
            if now() >= budget {
                return out;
            }
        }
    }

    /// One whole update flat out: the rollout with all environments stepped in parallel,
    /// then every minibatch. `stop` is polled between vector steps; when it returns true
    /// the partial rollout is dropped and `None` is returned (the model is unchanged).
    pub fn run_update(&mut self, stop: &dyn Fn() -> bool) -> Option<UpdateMetrics> {
        loop {
            if stop() {
                self.abandon_rollout();
                return None;
            }
            match &self.phase {
                Phase::Collect(_) => {
                    self.collect(true);
                }
                Phase::Update(_) => {
                    if let Some(m) = self.minibatch() {
                        return Some(m);
                    }
                }
            }
        }
    }

    /// Drops a partial rollout (the weights stay those of the last update, and the step
    /// and episode counts return to it too).
    pub fn abandon_rollout(&mut self) {
        if self.rollout.steps > 0 || !matches!(self.phase, Phase::Collect(None)) {
            self.global_step = self.update_start_step;
            self.episodes = self.update_start_episodes;
            self.finished.clear();
            let start = self.rollout_start.clone();
            self.obs_norm = start.obs_norm;
            self.reward_scale = start.reward_scale;
            self.env_episodes = start.env_episodes;
            // The episodes in flight started from seeds the restored counts give out
            // again: the next rollout restarts them, as a resumed run would.
            self.current_obs.clear();
        }
        self.rollout = Rollout::default();
        self.phase = Phase::Collect(None);
    }
}

/// Actor and critic with CleanRL's orthogonal initialisation, from the run's init stream.
fn fresh_model(
    obs_dim: usize,
    act_dim: usize,
    config: &PpoConfig,
    seed: u64,
    device: &Device,
) -> ActorCritic {
    let mut init = ChaCha8Rng::seed_from_u64(mix_seed(seed, 0x1417, 0));
    let shape = ModelShape::new(obs_dim, act_dim, config);
    ActorCritic::new(shape, config.log_std_init as f32, &mut init, device)
}

/// Adam as PPO uses it (ε = 1e-5, as CleanRL and SB3).
fn fresh_optimizer() -> ModuleOptimizer {
    AdamConfig::new().with_epsilon(1e-5).init()
}

/// A copy of a loaded (plain-device) model whose parameters are fresh leaves of the
/// autodiff graph on `device`, so it can be trained.
fn trainable(model: ActorCritic, device: &Device) -> ActorCritic {
    model.fork(device).train()
}
