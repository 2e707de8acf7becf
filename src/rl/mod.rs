//! Reinforcement learning on the simulator: the paper's navigation environments and the
//! parts of PPO that are plain arithmetic (GAE, observation normalisation). This layer uses
//! `sim` only; the PPO networks and updates (burn) will build on it.

pub mod env;
pub mod gae;
pub mod normalize;
pub mod pendulum;
pub mod policy;

pub use env::{Action, EnvConfig, NavEnv, Observation, StepResult, TargetRegion, step_all};
