//! The tasks the commands and the app train and evaluate on, by name, what each one's
//! policy sees and does (the observation and action sizes), and how their environments are
//! built (the default robot in the default world). The three navigation tasks are also the
//! app's scenes.

use super::RlError;
use super::env::{ACTION_DIM, NAV_OBSERVATION_LAYOUT, NavEnv, OBSERVATION_DIM, default_world};
use super::pendulum::{PENDULUM_ACTION_DIM, PENDULUM_OBSERVATION_DIM};
use super::stomach_scene::StomachTask;
use super::{EnvConfig, PendulumEnv, TargetRegion};
use std::path::Path;

/// A task name given on the command line.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Task {
    /// E_f1: targets on the side of a cylinder reachable by bending.
    FreeCylinder,
    /// E_f2: targets in a ball about the insertion axis (the paper's Fig. 8 region).
    FreeSphere,
    /// Ours: targets on a band about the largest Fig. 8 circle that fits the workspace, in
    /// chained episodes, for the precise circle policy.
    FreeCircle,
    /// E_s: targets on the reachable stomach wall, with contact, insertion up to 80 mm.
    Stomach,
    /// E_s made winnable: insertion up to 200 mm, into the body of the stomach, and targets
    /// R + 1 mm off the reachable wall ([`StomachTask::Deep`]).
    StomachDeep,
    /// Gymnasium's Pendulum-v1, the PPO sanity task.
    Pendulum,
}

/// The tasks `--env` accepts.
pub const TASK_NAMES: &str =
    "free-cylinder, free-sphere, free-circle, stomach, stomach-deep, pendulum";

impl Task {
    /// The navigation tasks, which are also the app's scenes, in the selector's order.
    pub const NAVIGATION: [Task; 4] = [
        Self::FreeCylinder,
        Self::FreeSphere,
        Self::Stomach,
        Self::StomachDeep,
    ];

    /// Parses a `--env` value.
    pub fn parse(s: &str) -> Result<Self, String> {
        match s {
            "free-cylinder" => Ok(Self::FreeCylinder),
            "free-sphere" => Ok(Self::FreeSphere),
            "free-circle" => Ok(Self::FreeCircle),
            "stomach" => Ok(Self::Stomach),
            "stomach-deep" => Ok(Self::StomachDeep),
            "pendulum" => Ok(Self::Pendulum),
            other => Err(format!(
                "unknown env '{other}' (expected one of {TASK_NAMES})"
            )),
        }
    }

    /// The command-line name.
    pub fn name(self) -> &'static str {
        match self {
            Self::FreeCylinder => "free-cylinder",
            Self::FreeSphere => "free-sphere",
            Self::FreeCircle => "free-circle",
            Self::Stomach => "stomach",
            Self::StomachDeep => "stomach-deep",
            Self::Pendulum => "pendulum",
        }
    }

    /// Whether the task has the stomach's wall (E_s or `stomach-deep`).
    pub fn is_stomach(self) -> bool {
        self.stomach_task().is_some()
    }

    /// The stomach task of a task with a wall.
    pub fn stomach_task(self) -> Option<StomachTask> {
        match self {
            Self::Stomach => Some(StomachTask::Upper),
            Self::StomachDeep => Some(StomachTask::Deep),
            _ => None,
        }
    }

    /// The default training tolerance (mm): 3 for E_f1 (the paper's accuracy figure), 20
    /// for E_f2 (the paper trained π2 with 20 mm), 5 for E_s (our choice: the paper does not
    /// say; at 10 mm π2 already reaches 91 % of the reachable wall's targets in training, so
    /// 10 mm would not ask for anything contact teaches; the same for `stomach-deep`), 2 for
    /// the circle band (the Fig. 8 error asked for).
    pub fn default_tolerance_mm(self) -> Option<f64> {
        match self {
            Self::FreeCylinder => Some(3.0),
            Self::FreeSphere => Some(20.0),
            Self::FreeCircle => Some(2.0),
            Self::Stomach | Self::StomachDeep => Some(5.0),
            Self::Pendulum => None,
        }
    }

    /// Parses a `--scene` value: a navigation task.
    pub fn parse_scene(s: &str) -> Result<Self, String> {
        Self::NAVIGATION
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| {
                let names = Self::NAVIGATION.map(Self::name).join(", ");
                format!("unknown scene '{s}' (expected one of {names})")
            })
    }

    /// The observation layout the policy sees.
    pub fn observation_layout(self) -> &'static str {
        match self {
            Self::Pendulum => "pendulum-v1: cos, sin, theta_dot",
            _ => NAV_OBSERVATION_LAYOUT,
        }
    }

    /// Length of the observation the policy sees.
    pub fn observation_dim(self) -> usize {
        match self {
            Self::Pendulum => PENDULUM_OBSERVATION_DIM,
            _ => OBSERVATION_DIM,
        }
    }

    /// Length of the action the policy gives.
    pub fn action_dim(self) -> usize {
        match self {
            Self::Pendulum => PENDULUM_ACTION_DIM,
            _ => ACTION_DIM,
        }
    }

    /// Folder name of the shipped policy of a navigation task under `assets/policies`
    /// (the one the app drives clicked targets with).
    pub fn shipped_policy(self) -> Option<&'static str> {
        match self {
            Self::FreeCylinder => Some("pi1-free-cylinder"),
            Self::FreeSphere => Some("pi2-free-sphere"),
            Self::FreeCircle => Some("fig8-free-circle"),
            Self::Stomach => Some("pi3-stomach-retrained"),
            Self::StomachDeep => Some("pi3-stomach-deep-1.5m"),
            Self::Pendulum => None,
        }
    }
}

/// Episodes in a row that `free-circle` starts where the last one reached its target (see
/// [`EnvConfig::chain_episodes`]): 20 points make one circle, so after a few the robot is
/// as bent as the circle ever leaves it, and resets keep the start at rest in the mix.
pub const CIRCLE_CHAIN_EPISODES: u32 = 8;

/// One navigation environment for `task` with the given tolerance; `stomach` is the wall
/// of the stomach task (the shipped one when `None`; other tasks refuse it).
pub fn nav_env(task: Task, tolerance_mm: f64, stomach: Option<&Path>) -> Result<NavEnv, RlError> {
    let config = EnvConfig {
        tolerance_mm,
        chain_episodes: if task == Task::FreeCircle {
            CIRCLE_CHAIN_EPISODES
        } else {
            0
        },
        ..EnvConfig::default()
    };
    if task.stomach_task().is_none() && stomach.is_some() {
        return Err(RlError::Settings(format!(
            "--stomach only applies to --env stomach or stomach-deep, not {}",
            task.name()
        )));
    }
    let (world, region) = if let Some(stomach_task) = task.stomach_task() {
        let scene = super::stomach_scene::scene(stomach, stomach_task)?;
        (scene.world, TargetRegion::Wall(scene.targets))
    } else {
        let region = match task {
            Task::FreeCylinder => TargetRegion::free_cylinder(),
            Task::FreeSphere => TargetRegion::free_sphere(),
            Task::FreeCircle => TargetRegion::free_circle(),
            _ => return Err(RlError::Settings(format!("{} has no targets", task.name()))),
        };
        (default_world()?, region)
    };
    Ok(NavEnv::new(world, region, config))
}

/// `n` Pendulum-v1 environments.
pub fn pendulum_envs(n: usize) -> Vec<PendulumEnv> {
    vec![PendulumEnv::default(); n]
}

/// Parses and checks a tolerance in mm.
pub fn parse_tolerance(s: &str) -> Result<f64, String> {
    let v = s
        .trim()
        .parse::<f64>()
        .ok()
        .filter(|x| x.is_finite())
        .ok_or_else(|| format!("'{s}' is not a finite number"))?;
    if v <= 0.0 {
        return Err(format!("tolerance must be positive, got {v} mm"));
    }
    Ok(v)
}

/// `env` with its world rebuilt from `config` and `mesh`: the same wall, target region and
/// MDP (a Gmsh robot, another gravity, a recording's world settings).
pub fn with_world(
    env: &NavEnv,
    config: crate::sim::WorldConfig,
    mesh: &crate::sim::TetMesh,
) -> Result<NavEnv, RlError> {
    let mut world = crate::sim::World::new(config, mesh)?;
    world.set_obstacle(env.world().obstacle().cloned())?;
    Ok(NavEnv::new(
        world,
        env.region().clone(),
        env.config().clone(),
    ))
}
