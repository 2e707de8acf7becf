//! Reinforcement learning on the simulator: the paper's navigation environments. This layer
//! uses `sim` only; the PPO trainer (burn) builds on it.

pub mod env;

pub use env::{Action, EnvConfig, NavEnv, Observation, StepResult, TargetRegion, step_all};
