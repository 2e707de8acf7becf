//! Reinforcement learning on the simulator: the paper's navigation environments, a
//! Gymnasium-shaped environment interface, and PPO on burn (networks, losses, the
//! resumable trainer, policy files). This layer uses `sim` only; it knows nothing of
//! rendering or the UI.

pub mod env;
pub mod environment;
pub mod evaluate;
pub mod gae;
pub mod normalize;
pub mod pendulum;
pub mod policy;
pub mod policy_file;
pub mod ppo_config;
pub mod reach;
pub mod trainer;

pub use env::{Action, EnvConfig, NavEnv, Observation, StepResult, TargetRegion};
pub use environment::{Environment, PendulumEnv, Step, StepInfo, step_parallel};
pub use policy_file::{Policy, PolicyMeta};
pub use ppo_config::PpoConfig;
pub use trainer::{Budget, EpisodeRecord, Trainer, TrainerState, UpdateMetrics};
