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

use super::environment::{Environment, Step, step_parallel, thread_count};
use super::gae::{Transition, gae};
use super::normalize::{ObsNormalizer, RewardScaler};
use super::policy::{
    Actor, ActorCritic, Critic, clip_global_grad_norm, clipped_surrogate_loss, gaussian_entropy,
    gaussian_log_prob, training_device,
};
use super::policy_file::{Policy, PolicyMeta, normalized};
use super::ppo_config::PpoConfig;
use burn::module::Module;
use burn::optim::{AdamConfig, GradientsParams, ModuleOptimizer};
use burn::tensor::{Device, Tensor, TensorData};
use rand::{Rng, SeedableRng};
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

/// One row of `metrics.csv`: CleanRL's names plus the task's success figures.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct UpdateMetrics {
    /// Update index (1-based).
    pub update: u64,
    /// Environment steps so far.
    pub global_step: u64,
    /// Episodes finished so far.
    pub episodes: u64,
    /// Seconds of training so far (over resumes).
    pub wall_s: f64,
    /// Mean undiscounted return of the episodes that ended in this rollout (NaN: none).
    pub episodic_return: f64,
    /// Mean length of those episodes.
    pub episodic_length: f64,
    /// Share of those episodes that reached their target.
    pub success_rate: f64,
    /// Mean tip-target distance at their end (mm).
    pub final_distance_mm: f64,
    /// Learning rate of this update.
    pub learning_rate: f64,
    /// Value loss (mean over minibatches).
    pub value_loss: f64,
    /// Policy loss (mean over minibatches).
    pub policy_loss: f64,
    /// Entropy of the Gaussian.
    pub entropy: f64,
    /// KL estimate -mean(log r) of the last minibatch.
    pub old_approx_kl: f64,
    /// KL estimate mean((r - 1) - log r) of the last minibatch.
    pub approx_kl: f64,
    /// Share of ratios outside the clip range.
    pub clipfrac: f64,
    /// 1 - Var(returns - values) / Var(returns) over the rollout.
    pub explained_variance: f64,
    /// Environment steps per second over this update (collection and update).
    #[serde(rename = "SPS")]
    pub sps: f64,
    /// Episodes that ended in a simulation error in this rollout.
    pub sim_errors: u64,
}

impl UpdateMetrics {
    /// The CSV header.
    pub const CSV_HEADER: &'static str = "update,global_step,episodes,wall_s,episodic_return,episodic_length,success_rate,final_distance_mm,learning_rate,value_loss,policy_loss,entropy,old_approx_kl,approx_kl,clipfrac,explained_variance,SPS,sim_errors";

    /// One CSV line (NaN as an empty field).
    pub fn csv_row(&self) -> String {
        let f = |v: f64| {
            if v.is_finite() {
                format!("{v}")
            } else {
                String::new()
            }
        };
        format!(
            "{},{},{},{:.3},{},{},{},{},{},{},{},{},{},{},{},{},{:.1},{}",
            self.update,
            self.global_step,
            self.episodes,
            self.wall_s,
            f(self.episodic_return),
            f(self.episodic_length),
            f(self.success_rate),
            f(self.final_distance_mm),
            f(self.learning_rate),
            f(self.value_loss),
            f(self.policy_loss),
            f(self.entropy),
            f(self.old_approx_kl),
            f(self.approx_kl),
            f(self.clipfrac),
            f(self.explained_variance),
            self.sps,
            self.sim_errors
        )
    }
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

/// Policy outputs for one vector step, waiting for the environments to be stepped.
struct Pending {
    obs: Vec<Vec<f32>>,
    actions: Vec<Vec<f32>>,
    logp: Vec<f32>,
    values: Vec<f32>,
    results: Vec<Option<Step>>,
    next_env: usize,
}

/// The rollout buffer, indexed t * num_envs + env.
#[derive(Default)]
struct Rollout {
    obs: Vec<f32>,
    actions: Vec<f32>,
    logp: Vec<f32>,
    values: Vec<f32>,
    rewards: Vec<f64>,
    ended: Vec<bool>,
    bootstrap: Vec<bool>,
    final_values: Vec<f32>,
    steps: usize,
}

/// Progress through the minibatches of one update.
struct UpdateState {
    advantages: Vec<f32>,
    returns: Vec<f32>,
    order: Vec<usize>,
    epoch: usize,
    next: usize,
    lr: f64,
    sums: [f64; 3],
    count: usize,
    clipfracs: Vec<f64>,
    kl: [f64; 2],
}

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
    costs: SliceCosts,
}

/// A well-mixed seed for stream `(a, b, c)` of a run (SplitMix64 finaliser).
fn mix_seed(seed: u64, a: u64, b: u64) -> u64 {
    let mut z = seed
        ^ a.wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ b.wrapping_mul(0xC2B2_AE3D_27D4_EB4F).rotate_left(17);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A standard normal draw (Box–Muller).
fn standard_normal(rng: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = 1.0 - rng.random::<f64>(); // (0, 1]
    let u2: f64 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

fn tensor2(values: Vec<f32>, rows: usize, cols: usize, device: &Device) -> Tensor<2> {
    Tensor::from_data(TensorData::new(values, [rows, cols]), device)
}

fn tensor1(values: Vec<f32>, device: &Device) -> Tensor<1> {
    let n = values.len();
    Tensor::from_data(TensorData::new(values, [n]), device)
}

fn to_vec<const D: usize>(t: Tensor<D>) -> Vec<f32> {
    t.into_data().try_into_vec::<f32>().unwrap_or_default()
}

impl<E: Environment> Trainer<E> {
    /// A fresh run over `envs` (`config.num_envs` of them), seeded with `seed`.
    pub fn new(envs: Vec<E>, config: PpoConfig, seed: u64, budget: Budget) -> Result<Self, String> {
        config.validate()?;
        if envs.len() != config.num_envs {
            return Err(format!(
                "{} environments for num_envs = {}",
                envs.len(),
                config.num_envs
            ));
        }
        let obs_dim = envs[0].observation_dim();
        let act_dim = envs[0].action_dim();
        let device = training_device(seed);
        let mut init = ChaCha8Rng::seed_from_u64(mix_seed(seed, 0x1417, 0));
        let model = ActorCritic {
            actor: Actor::new(
                obs_dim,
                act_dim,
                config.log_std_init as f32,
                &mut init,
                &device,
            ),
            critic: Critic::new(obs_dim, &mut init, &device),
        };
        let state = TrainerState {
            config: config.clone(),
            seed,
            budget,
            updates: 0,
            global_step: 0,
            episodes: 0,
            env_episodes: vec![0; config.num_envs],
            obs_norm: ObsNormalizer::new(obs_dim),
            reward_scale: RewardScaler::new(config.num_envs, config.gamma),
            wall_s: 0.0,
        };
        let optim = AdamConfig::new().with_epsilon(1e-5).init();
        Ok(Self::assemble(envs, state, model, optim, device))
    }

    /// Continues a run from its saved state, weights and optimiser.
    pub fn resume(
        envs: Vec<E>,
        state: TrainerState,
        model: ActorCritic,
        optim: ModuleOptimizer,
    ) -> Result<Self, String> {
        state.config.validate()?;
        if envs.len() != state.config.num_envs || state.env_episodes.len() != envs.len() {
            return Err("the checkpoint's environment count does not match".into());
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
            obs_norm: state.obs_norm,
            reward_scale: state.reward_scale,
            current_obs: Vec::new(),
            episode_return: vec![0.0; n],
            episode_length: vec![0; n],
            env_episodes: state.env_episodes,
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
            costs: SliceCosts::default(),
        };
        trainer.current_obs = (0..n).map(|i| trainer.reset_env(i)).collect();
        let first: Vec<Vec<f64>> = trainer.current_obs.iter().map(|o| widen(o)).collect();
        if trainer.config.norm_obs {
            trainer.obs_norm.update(&first);
        }
        trainer
    }

    /// Replaces actor and critic with a trained policy's, and its observation statistics
    /// (the paper's retrain strategy, `--init-from`).
    pub fn init_from(&mut self, policy: &Policy) -> Result<(), String> {
        if policy.meta.observation_dim != self.obs_dim || policy.meta.action_dim != self.act_dim {
            return Err(format!(
                "the policy has {} observations and {} actions; this task has {} and {}",
                policy.meta.observation_dim, policy.meta.action_dim, self.obs_dim, self.act_dim
            ));
        }
        let model = trainable(policy.model.clone(), &self.device);
        self.inference = model.valid();
        self.model = Some(model);
        self.optim = AdamConfig::new().with_epsilon(1e-5).init();
        self.obs_norm = policy.meta.obs_norm.clone();
        Ok(())
    }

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
    /// Average cost of the smallest slices so far.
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
        let s = self
            .budget
            .steps
            .map_or(0.0, |n| self.global_step as f64 / n.max(1) as f64);
        let e = self
            .budget
            .episodes
            .map_or(0.0, |n| self.episodes as f64 / n.max(1) as f64);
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
        match &self.phase {
            Phase::Collect(_) => {
                self.collect(false);
                None
            }
            Phase::Update(_) => self.minibatch(),
        }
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
                Phase::Collect(_) => self.collect(true),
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
        }
        self.rollout = Rollout::default();
        self.phase = Phase::Collect(None);
    }

    /// Policy outputs for every environment's current observation.
    fn policy_outputs(&mut self) -> Pending {
        let n = self.envs.len();
        let obs = self.normalized_obs();
        let flat: Vec<f32> = obs.iter().flatten().copied().collect();
        let x = tensor2(flat, n, self.obs_dim, &Device::flex());
        let mean = to_vec(self.inference.actor.forward(x.clone()));
        let values = to_vec(self.inference.critic.forward(x));
        let log_std = to_vec(self.inference.actor.log_std.val());
        let mut actions = Vec::with_capacity(n);
        let mut logp = Vec::with_capacity(n);
        for i in 0..n {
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
            actions.push(a);
            logp.push(lp as f32);
        }
        Pending {
            obs,
            actions,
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

    /// Advances collection: one environment (`all` false) or every remaining one.
    fn collect(&mut self, all: bool) {
        let start = Instant::now();
        if self.rollout.steps == 0 && matches!(self.phase, Phase::Collect(None)) {
            self.update_started = Instant::now();
            self.update_start_step = self.global_step;
            self.update_start_episodes = self.episodes;
        }
        let mut pending = match std::mem::replace(&mut self.phase, Phase::Collect(None)) {
            Phase::Collect(Some(p)) => p,
            _ => self.policy_outputs(),
        };
        let n = self.envs.len();
        let stepped = if all {
            let from = pending.next_env;
            let results = step_parallel(
                &mut self.envs[from..],
                &pending.actions[from..],
                self.threads,
            );
            for (slot, r) in pending.results[from..].iter_mut().zip(results) {
                *slot = Some(r);
            }
            pending.next_env = n;
            n - from
        } else {
            let i = pending.next_env;
            pending.results[i] = Some(self.envs[i].step(&pending.actions[i]));
            pending.next_env += 1;
            1
        };
        let done = pending.next_env == n;
        if done {
            self.finish_vector_step(pending);
        } else {
            self.phase = Phase::Collect(Some(pending));
        }
        let c = &mut self.costs;
        let total = c.env_step_s * c.env_steps as f64 + start.elapsed().as_secs_f64();
        c.env_steps += stepped as u64;
        c.env_step_s = total / c.env_steps as f64;
    }

    /// Records a completed vector step in the rollout; resets ended episodes.
    fn finish_vector_step(&mut self, pending: Pending) {
        let n = self.envs.len();
        let results: Vec<Step> = pending
            .results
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
        // V(final observation) of time-limit truncations: they are bootstrapped.
        let bootstrap: Vec<bool> = results
            .iter()
            .map(|r| !r.terminated && r.info.error.is_none())
            .collect();
        let mut final_values = vec![0.0f32; n];
        let truncated: Vec<usize> = (0..n).filter(|&i| ended[i] && bootstrap[i]).collect();
        if !truncated.is_empty() {
            let flat: Vec<f32> = truncated
                .iter()
                .flat_map(|&i| {
                    normalized(
                        &self.obs_norm,
                        &results[i].observation,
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
        }
        let r = &mut self.rollout;
        for i in 0..n {
            r.obs.extend_from_slice(&pending.obs[i]);
            r.actions.extend_from_slice(&pending.actions[i]);
        }
        r.logp.extend_from_slice(&pending.logp);
        r.values.extend_from_slice(&pending.values);
        r.rewards.extend_from_slice(&rewards);
        r.ended.extend_from_slice(&ended);
        r.bootstrap.extend_from_slice(&bootstrap);
        r.final_values.extend_from_slice(&final_values);
        r.steps += 1;
        self.global_step += n as u64;
        for (i, step) in results.into_iter().enumerate() {
            self.episode_return[i] += raw[i];
            self.episode_length[i] += 1;
            if ended[i] {
                let record = EpisodeRecord {
                    episodic_return: self.episode_return[i],
                    length: self.episode_length[i],
                    success: step.info.success,
                    final_distance_mm: step.info.distance_mm,
                    error: step.info.error.is_some(),
                };
                self.finished.push(record.clone());
                self.recent.push(record);
                self.episodes += 1;
                self.current_obs[i] = self.reset_env(i);
            } else {
                self.current_obs[i] = step.observation;
            }
        }
        if self.config.norm_obs {
            let batch: Vec<Vec<f64>> = self.current_obs.iter().map(|o| widen(o)).collect();
            self.obs_norm.update(&batch);
        }
        if self.rollout.steps == self.config.num_steps {
            self.start_update();
        }
    }

    /// GAE over the finished rollout; enters the update phase.
    fn start_update(&mut self) {
        let n = self.envs.len();
        let t_max = self.rollout.steps;
        let last = self.current_values(); // V(s_T) of the observations after the rollout
        let r = &self.rollout;
        let mut advantages = vec![0.0f32; n * t_max];
        let mut returns = vec![0.0f32; n * t_max];
        for e in 0..n {
            let steps: Vec<Transition> = (0..t_max)
                .map(|t| {
                    let k = t * n + e;
                    let next_value = if r.ended[k] {
                        r.final_values[k]
                    } else if t + 1 < t_max {
                        r.values[k + n]
                    } else {
                        last[e]
                    };
                    Transition {
                        reward: r.rewards[k],
                        value: f64::from(r.values[k]),
                        next_value: f64::from(next_value),
                        bootstrap: !r.ended[k] || r.bootstrap[k],
                        episode_end: r.ended[k],
                    }
                })
                .collect();
            let (adv, ret) = gae(&steps, self.config.gamma, self.config.gae_lambda);
            for t in 0..t_max {
                advantages[t * n + e] = adv[t] as f32;
                returns[t * n + e] = ret[t] as f32;
            }
        }
        let frac = 1.0 - self.progress();
        let lr = if self.config.anneal_lr {
            self.config.learning_rate * frac.max(0.0)
        } else {
            self.config.learning_rate
        };
        let mut state = UpdateState {
            advantages,
            returns,
            order: Vec::new(),
            epoch: 0,
            next: 0,
            lr,
            sums: [0.0; 3],
            count: 0,
            clipfracs: Vec::new(),
            kl: [0.0; 2],
        };
        self.shuffle(&mut state);
        self.phase = Phase::Update(Box::new(state));
    }

    fn shuffle(&self, state: &mut UpdateState) {
        let batch = self.rollout.values.len();
        let mut rng = ChaCha8Rng::seed_from_u64(mix_seed(
            self.seed ^ 0x5EED,
            self.updates,
            state.epoch as u64,
        ));
        let mut order: Vec<usize> = (0..batch).collect();
        for i in (1..batch).rev() {
            order.swap(i, rng.random_range(0..=i));
        }
        state.order = order;
        state.next = 0;
    }

    /// One minibatch gradient step; returns the metrics after the last one of the update.
    fn minibatch(&mut self) -> Option<UpdateMetrics> {
        let start = Instant::now();
        let Phase::Update(mut state) = std::mem::replace(&mut self.phase, Phase::Collect(None))
        else {
            return None;
        };
        let batch = state.order.len();
        let mb = self.config.minibatch_size;
        let idx: Vec<usize> = state.order[state.next..(state.next + mb).min(batch)].to_vec();
        state.next += idx.len();
        self.gradient_step(&idx, &mut state);
        let epoch_done = state.next + mb > batch; // a short tail is dropped, as SB3 keeps full batches
        let kl_stop = self
            .config
            .target_kl
            .is_some_and(|target| state.kl[1] > target);
        let mut result = None;
        if epoch_done {
            state.epoch += 1;
            if state.epoch >= self.config.update_epochs || kl_stop {
                result = Some(self.finish_update(&state));
            } else {
                self.shuffle(&mut state);
            }
        }
        if result.is_none() {
            self.phase = Phase::Update(state);
        }
        let c = &mut self.costs;
        c.minibatch_s = (c.minibatch_s * c.minibatches as f64 + start.elapsed().as_secs_f64())
            / (c.minibatches + 1) as f64;
        c.minibatches += 1;
        result
    }

    fn gradient_step(&mut self, idx: &[usize], state: &mut UpdateState) {
        let (d, a, m) = (self.obs_dim, self.act_dim, idx.len());
        let r = &self.rollout;
        let gather = |src: &[f32], width: usize| -> Vec<f32> {
            idx.iter()
                .flat_map(|&i| src[i * width..(i + 1) * width].iter().copied())
                .collect()
        };
        let mut adv = gather(&state.advantages, 1);
        if self.config.norm_adv && m > 1 {
            let mean = adv.iter().map(|v| f64::from(*v)).sum::<f64>() / m as f64;
            let var = adv
                .iter()
                .map(|v| (f64::from(*v) - mean).powi(2))
                .sum::<f64>()
                / (m - 1) as f64;
            let std = var.sqrt() + 1e-8;
            for v in &mut adv {
                *v = ((f64::from(*v) - mean) / std) as f32;
            }
        }
        let dev = &self.device;
        let obs = tensor2(gather(&r.obs, d), m, d, dev);
        let act = tensor2(gather(&r.actions, a), m, a, dev);
        let old_logp = tensor1(gather(&r.logp, 1), dev);
        let old_values = tensor1(gather(&r.values, 1), dev);
        let returns = tensor1(gather(&state.returns, 1), dev);
        let adv = tensor1(adv, dev);

        let model = self.model.take().expect("model present");
        let mean = model.actor.forward(obs.clone());
        let log_std = if self.config.learn_log_std {
            model.actor.log_std.val()
        } else {
            model.actor.log_std.val().detach()
        };
        let logp = gaussian_log_prob(mean, log_std.clone(), act);
        let entropy = gaussian_entropy(log_std);
        let clip = self.config.clip_coef as f32;
        let pg_loss = clipped_surrogate_loss(logp.clone(), old_logp.clone(), adv, clip);
        let values = model.critic.forward(obs);
        let v_loss = if self.config.clip_vloss {
            let unclipped = (values.clone() - returns.clone()).square();
            let clipped_v = old_values.clone() + (values - old_values).clamp(-clip, clip);
            let clipped = (clipped_v - returns).square();
            unclipped.max_pair(clipped).mean().mul_scalar(0.5)
        } else {
            (values - returns).square().mean().mul_scalar(0.5)
        };
        let loss = pg_loss.clone() - entropy.clone().mul_scalar(self.config.ent_coef as f32)
            + v_loss.clone().mul_scalar(self.config.vf_coef as f32);

        // Diagnostics (CleanRL's estimators), off the graph.
        let logratio = to_vec(logp.clone().detach() - old_logp);
        let (mut kl_old, mut kl, mut clipped_n) = (0.0, 0.0, 0usize);
        for lr in &logratio {
            let lr = f64::from(*lr);
            kl_old += -lr;
            kl += lr.exp() - 1.0 - lr;
            if (lr.exp() - 1.0).abs() > self.config.clip_coef {
                clipped_n += 1;
            }
        }
        state.kl = [kl_old / m as f64, kl / m as f64];
        state.clipfracs.push(clipped_n as f64 / m as f64);
        state.sums[0] += f64::from(pg_loss.into_scalar::<f32>());
        state.sums[1] += f64::from(v_loss.into_scalar::<f32>());
        state.sums[2] += f64::from(entropy.into_scalar::<f32>());
        state.count += 1;

        let mut grads = GradientsParams::from_grads(loss.backward(), &model);
        clip_global_grad_norm(&model, &mut grads, self.config.max_grad_norm as f32);
        self.model = Some(self.optim.step(state.lr, model, grads));
    }

    fn finish_update(&mut self, state: &UpdateState) -> UpdateMetrics {
        self.updates += 1;
        self.inference = self.model().valid();
        let r = &self.rollout;
        let ret: Vec<f64> = state.returns.iter().map(|v| f64::from(*v)).collect();
        let val: Vec<f64> = r.values.iter().map(|v| f64::from(*v)).collect();
        let var = |x: &[f64]| {
            let m = x.iter().sum::<f64>() / x.len() as f64;
            x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / x.len() as f64
        };
        let resid: Vec<f64> = ret.iter().zip(&val).map(|(a, b)| a - b).collect();
        let var_ret = var(&ret);
        let explained_variance = if var_ret == 0.0 {
            f64::NAN
        } else {
            1.0 - var(&resid) / var_ret
        };
        let episodes = std::mem::take(&mut self.finished);
        let k = episodes.len() as f64;
        let mean_of = |f: &dyn Fn(&EpisodeRecord) -> f64| {
            if episodes.is_empty() {
                f64::NAN
            } else {
                episodes.iter().map(f).sum::<f64>() / k
            }
        };
        let distances: Vec<f64> = episodes
            .iter()
            .filter_map(|e| e.final_distance_mm)
            .collect();
        let count = state.count.max(1) as f64;
        let steps = self.global_step - self.update_start_step;
        let metrics = UpdateMetrics {
            update: self.updates,
            global_step: self.global_step,
            episodes: self.episodes,
            wall_s: self.wall_s(),
            episodic_return: mean_of(&|e| e.episodic_return),
            episodic_length: mean_of(&|e| f64::from(e.length)),
            // Tasks without targets (Pendulum) have no success to report.
            success_rate: if distances.is_empty() {
                f64::NAN
            } else {
                mean_of(&|e| f64::from(u8::from(e.success)))
            },
            final_distance_mm: if distances.is_empty() {
                f64::NAN
            } else {
                distances.iter().sum::<f64>() / distances.len() as f64
            },
            learning_rate: state.lr,
            policy_loss: state.sums[0] / count,
            value_loss: state.sums[1] / count,
            entropy: state.sums[2] / count,
            old_approx_kl: state.kl[0],
            approx_kl: state.kl[1],
            clipfrac: state.clipfracs.iter().sum::<f64>() / state.clipfracs.len().max(1) as f64,
            explained_variance,
            sps: steps as f64 / self.update_started.elapsed().as_secs_f64().max(1e-9),
            sim_errors: episodes.iter().filter(|e| e.error).count() as u64,
        };
        self.rollout = Rollout::default();
        self.phase = Phase::Collect(None);
        metrics
    }
}

/// A copy of a loaded (plain-device) model whose parameters are fresh leaves of the
/// autodiff graph on `device`, so it can be trained.
fn trainable(model: ActorCritic, device: &Device) -> ActorCritic {
    model.fork(device).train()
}

fn widen(o: &[f32]) -> Vec<f64> {
    o.iter().map(|v| f64::from(*v)).collect()
}
