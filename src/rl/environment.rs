//! The Gymnasium-shaped environment interface the PPO trainer works against, its
//! implementations for the navigation MDP and Pendulum-v1, and parallel stepping.
//!
//! `reset(seed) -> observation`, `step(action) -> { observation, reward, terminated,
//! truncated, info }`. Observations and actions are flat `f32` vectors so one trainer serves
//! every task; actions are in [-1, 1] per component and each environment scales them.

use super::env::{ACTION_DIM, NavEnv, OBSERVATION_DIM, StepResult};
use super::pendulum::{PENDULUM_ACTION_DIM, PENDULUM_OBSERVATION_DIM, Pendulum};
use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// What a step reports besides reward and episode ends.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct StepInfo {
    /// Tip-target distance after the step (mm); `None` for tasks without a target.
    pub distance_mm: Option<f64>,
    /// Whether the episode succeeded (reached its target).
    pub success: bool,
    /// A simulation error that ended the episode (truncated, a failure, not bootstrapped).
    pub error: Option<String>,
}

/// The result of one step.
#[derive(Clone, Debug, PartialEq)]
pub struct Step {
    /// Observation after the step (the final observation when the episode ended).
    pub observation: Vec<f32>,
    /// Reward of the step.
    pub reward: f64,
    /// The episode ended in a terminal state (no bootstrapping).
    pub terminated: bool,
    /// The episode was cut: a time limit (bootstrapped) or a simulation error (not).
    pub truncated: bool,
    /// Distance, success and error.
    pub info: StepInfo,
}

/// A reinforcement-learning task in the Gymnasium shape.
pub trait Environment: Send {
    /// Length of the observation vector.
    fn observation_dim(&self) -> usize;
    /// Length of the action vector.
    fn action_dim(&self) -> usize;
    /// Starts an episode drawn with `seed`; returns the first observation.
    fn reset(&mut self, seed: u64) -> Vec<f32>;
    /// Applies one action (components in [-1, 1]; values outside are clipped).
    fn step(&mut self, action: &[f32]) -> Step;
    /// The settings that define the task, stored with a trained policy.
    fn describe(&self) -> serde_json::Value {
        serde_json::Value::Null
    }
}

impl From<StepResult> for Step {
    fn from(r: StepResult) -> Self {
        Self {
            observation: r.observation.to_vec(),
            reward: r.reward,
            terminated: r.terminated,
            truncated: r.truncated,
            info: StepInfo {
                distance_mm: Some(r.distance_mm),
                success: r.success,
                error: r.error,
            },
        }
    }
}

impl Environment for NavEnv {
    fn observation_dim(&self) -> usize {
        OBSERVATION_DIM
    }
    fn action_dim(&self) -> usize {
        ACTION_DIM
    }
    fn reset(&mut self, seed: u64) -> Vec<f32> {
        // The trainer's episodes: chained where the task asks for it.
        self.next_episode(seed).to_vec()
    }
    fn step(&mut self, action: &[f32]) -> Step {
        let mut a = [0.0f32; ACTION_DIM];
        for (dst, src) in a.iter_mut().zip(action) {
            *dst = *src;
        }
        NavEnv::step(self, &a).into()
    }
    fn describe(&self) -> serde_json::Value {
        serde_json::json!({ "mdp": self.config(), "region": self.region() })
    }
}

/// Pendulum-v1 with the torque range ±2 N·m mapped to the action range [-1, 1].
#[derive(Clone, Debug, Default)]
pub struct PendulumEnv(pub Pendulum);

impl Environment for PendulumEnv {
    fn observation_dim(&self) -> usize {
        PENDULUM_OBSERVATION_DIM
    }
    fn action_dim(&self) -> usize {
        PENDULUM_ACTION_DIM
    }
    fn reset(&mut self, seed: u64) -> Vec<f32> {
        self.0.reset(seed).to_vec()
    }
    fn step(&mut self, action: &[f32]) -> Step {
        let u = 2.0 * f64::from(action.first().copied().unwrap_or(0.0)).clamp(-1.0, 1.0);
        let (obs, reward, truncated) = self.0.step(u);
        Step {
            observation: obs.to_vec(),
            reward,
            terminated: false,
            truncated,
            info: StepInfo::default(),
        }
    }
}

/// Steps every environment with its action, in parallel on up to `threads` threads (one
/// thread steps in place, as on the web). The environments are independent, so the results
/// do not depend on the thread count or the schedule.
pub fn step_parallel<E: Environment>(
    envs: &mut [E],
    actions: &[Vec<f32>],
    threads: usize,
) -> Vec<Step> {
    assert_eq!(envs.len(), actions.len(), "one action per environment");
    let mut work: Vec<(&mut E, &Vec<f32>, Option<Step>)> = envs
        .iter_mut()
        .zip(actions)
        .map(|(env, action)| (env, action, None))
        .collect();
    for_each_parallel(&mut work, threads, |(env, action, out)| {
        *out = Some(env.step(action));
    });
    work.into_iter()
        .map(|(_, _, step)| step.expect("every environment was stepped"))
        .collect()
}

/// Calls `f` on every item, the items split in contiguous chunks over up to `threads`
/// threads (one thread, or one item: in place).
pub fn for_each_parallel<T: Send>(items: &mut [T], threads: usize, f: impl Fn(&mut T) + Sync) {
    if threads <= 1 || items.len() <= 1 {
        items.iter_mut().for_each(f);
        return;
    }
    let chunk = items.len().div_ceil(threads.min(items.len()));
    let f = &f;
    std::thread::scope(|scope| {
        for part in items.chunks_mut(chunk) {
            scope.spawn(move || part.iter_mut().for_each(f));
        }
    });
}

/// The number of threads to use for `requested` (0 means all cores).
pub fn thread_count(requested: usize) -> usize {
    if requested > 0 {
        requested
    } else {
        std::thread::available_parallelism().map_or(1, |n| n.get())
    }
}

/// Adds the paper's disturbance noise to an action and clips it to [-1, 1]: each component
/// moves by a uniform sample in ±`noise_percent` / 100 of the action range's half-width.
pub fn disturb(action: &mut [f32], noise_percent: f64, rng: &mut ChaCha8Rng) {
    let x = noise_percent / 100.0;
    for a in action.iter_mut() {
        let n = if x > 0.0 {
            rng.random_range(-x..=x)
        } else {
            0.0
        };
        *a = (f64::from(*a) + n).clamp(-1.0, 1.0) as f32;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    /// The paper's disturbance: each component moves by at most x/100, the result stays in
    /// [-1, 1], and the draws fill the band (not a fixed offset).
    #[test]
    fn noise_stays_within_its_bound_and_the_action_range() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let (mut lowest, mut highest) = (f64::INFINITY, f64::NEG_INFINITY);
        for _ in 0..2000 {
            let clean = [0.0f32, 0.5, -0.5, 0.95, -0.95];
            let mut a = clean;
            disturb(&mut a, 30.0, &mut rng);
            for (d, c) in a.iter().zip(clean) {
                assert!((-1.0..=1.0).contains(d));
                let shift = f64::from(*d) - f64::from(c);
                assert!(shift.abs() <= 0.3 + 1e-6, "{shift}");
                if c == 0.0 {
                    lowest = lowest.min(shift);
                    highest = highest.max(shift);
                }
            }
        }
        assert!(lowest < -0.29 && highest > 0.29, "{lowest} {highest}");
        let mut a = [0.25f32; 5];
        disturb(&mut a, 0.0, &mut rng);
        assert_eq!(a, [0.25; 5]);
    }
}
