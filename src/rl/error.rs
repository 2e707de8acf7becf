//! The learning layer's one error type. Each variant says what went wrong in words a user
//! can act on; [`RlError::is_bad_input`] tells the command line which ones are the user's
//! input (exit code 2) and which are failures while running (exit code 1).

use crate::sim::{MeshError, SimError};
use crate::util::FileError;
use std::path::PathBuf;

/// What can go wrong in the tasks, the trainer, run folders and policy files.
#[derive(Debug, thiserror::Error)]
pub enum RlError {
    /// The simulator failed while building or stepping a world.
    #[error("world: {0}")]
    Sim(#[from] SimError),
    /// The generated robot's mesh could not be built (a bug, not the user's input).
    #[error("default mesh: {0}")]
    DefaultMesh(#[source] MeshError),
    /// A file could not be read or written.
    #[error(transparent)]
    File(#[from] FileError),
    /// A stomach wall that cannot be used: unreadable, not closed, or the robot cannot
    /// enter it. `wall` names the file (or the shipped stomach).
    #[error("{wall}: {reason}")]
    Wall {
        /// The wall's file, or the shipped stomach's path.
        wall: String,
        /// Why it cannot be used.
        reason: String,
    },
    /// The shipped stomach or its reachable-wall cache does not load (a broken build).
    #[error("shipped stomach: {0}")]
    ShippedStomach(String),
    /// A run folder that cannot be resumed or loaded.
    #[error("--resume {}: {reason}", dir.display())]
    RunFolder {
        /// The run folder.
        dir: PathBuf,
        /// What is missing or damaged.
        reason: String,
    },
    /// A `metrics.csv` that does not parse.
    #[error("metrics {}: {reason}", path.display())]
    Metrics {
        /// The file.
        path: PathBuf,
        /// The line and field that do not parse.
        reason: String,
    },
    /// A policy folder that cannot be read, or does not fit the task.
    #[error("{0}")]
    Policy(String),
    /// A policy's weights (`model.bpk`) that are missing, unreadable, or not a burnpack of
    /// actor and critic of the expected sizes.
    #[error("{0}")]
    Weights(String),
    /// PPO settings that do not parse (a `--config` file) or do not make a runnable trainer
    /// (a value out of range, a minibatch larger than a rollout).
    #[error("{0}")]
    Config(String),
    /// Settings that do not fit together (an option for another task, an empty budget, a
    /// number of environments other than `num_envs`).
    #[error("{0}")]
    Settings(String),
    /// Wall targets that cannot be drawn: no reachable triangle, or an index outside the
    /// wall (a cache of another wall).
    #[error("{0}")]
    Targets(String),
    /// The trainer failed while running (a backend error, a failed write of weights).
    #[error("training: {0}")]
    Training(String),
    /// A recording that cannot be replayed: unreadable, another format or version, or
    /// damaged.
    #[error("recording {}: {reason}", path.display())]
    Recording {
        /// The file.
        path: PathBuf,
        /// Why.
        reason: String,
    },
}

impl RlError {
    /// Whether the user's input caused it (exit code 2), rather than a failure while
    /// running (exit code 1).
    pub fn is_bad_input(&self) -> bool {
        match self {
            Self::Wall { .. }
            | Self::RunFolder { .. }
            | Self::Metrics { .. }
            | Self::Policy(_)
            | Self::Weights(_)
            | Self::Config(_)
            | Self::Settings(_)
            | Self::Targets(_)
            | Self::Recording { .. } => true,
            Self::Sim(_)
            | Self::DefaultMesh(_)
            | Self::File(_)
            | Self::ShippedStomach(_)
            | Self::Training(_) => false,
        }
    }
}
