//! Run folders, shared by `endonav train` and the app: `run.json` (task, tolerance, seed,
//! and the provenance of the start and of each resume: command, commit, platform, CPU
//! features), `metrics.csv`, `checkpoint/` (weights, optimiser, trainer state) and
//! `policy/`. Every file is written atomically. This module has no native-only dependency, so the app's
//! save and load compile for the web as well (where there is no file system to use them).

use super::RlError;
use super::metrics::{UpdateMetrics, write_csv};
use super::policy::ModelShape;
use super::policy_file::{POLICY_FORMAT, load_model, save_model};
use super::tasks::Task;
use super::{Budget, Environment, PolicyMeta, PpoConfig, Trainer, TrainerState};
use crate::util::Provenance;
use crate::util::fs::{create_dir, existing_or_old, write_atomically, write_dir_atomically};
use burn::optim::AdamConfig;
use std::path::{Path, PathBuf};

/// `run.json`: what a run folder was started with.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct RunInfo {
    /// The task trained.
    pub task: Task,
    /// Training tolerance (mm).
    pub tolerance_mm: Option<f64>,
    /// The run's seed.
    pub seed: u64,
    /// The policy it started from (retrain strategy).
    pub init_from: Option<PathBuf>,
    /// The stomach wall of a stomach run (None: the shipped one).
    #[serde(default)]
    pub stomach: Option<PathBuf>,
    /// How the run was started (absent in runs from before it was kept).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub started: Option<Provenance>,
    /// How it was resumed, each time.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub resumed: Vec<Provenance>,
}

/// A run folder's checkpoint, ready for [`Trainer::resume`].
pub struct Checkpoint {
    /// The task trained.
    pub task: Task,
    /// Training tolerance (mm).
    pub tolerance_mm: Option<f64>,
    /// The stomach wall of a stomach run (None: the shipped one).
    pub stomach: Option<PathBuf>,
    /// Trainer counters, settings and generators.
    pub state: TrainerState,
    /// Actor and critic.
    pub model: crate::rl::policy::ActorCritic,
    /// Adam's state.
    pub optim: burn::optim::ModuleOptimizer,
}

/// Reads the checkpoint of a run folder (`endonav train --out`, or the app's save);
/// `budget` replaces the run's budget when given.
pub fn load_checkpoint(dir: &Path, budget: Budget) -> Result<Checkpoint, RlError> {
    let bad = |reason: String| RlError::RunFolder {
        dir: dir.to_path_buf(),
        reason,
    };
    let info = read_run_info(dir)?;
    let ckpt = existing_or_old(&dir.join("checkpoint"));
    let state_text = std::fs::read_to_string(ckpt.join("state.json"))
        .map_err(|e| bad(format!("no checkpoint ({e})")))?;
    let mut state: TrainerState =
        serde_json::from_str(&state_text).map_err(|e| bad(format!("checkpoint state: {e}")))?;
    if budget.steps.is_some() || budget.episodes.is_some() {
        state.budget = budget;
    }
    let device = burn::tensor::Device::flex();
    let shape = ModelShape::new(
        info.task.observation_dim(),
        info.task.action_dim(),
        &state.config,
    );
    let model =
        load_model(&ckpt.join("model.bpk"), shape, &device).map_err(|e| bad(e.to_string()))?;
    let optim_path = ckpt.join("optimizer.bpk");
    let optim = std::panic::catch_unwind(|| {
        AdamConfig::new()
            .with_epsilon(1e-5)
            .init()
            .load(&optim_path)
    })
    .map_err(|_| bad("optimizer.bpk is corrupt".into()))?
    .map_err(|e| bad(format!("optimizer.bpk: {e:?}")))?;
    Ok(Checkpoint {
        task: info.task,
        tolerance_mm: info.tolerance_mm,
        stomach: info.stomach,
        state,
        model,
        optim,
    })
}

/// Writes a whole run folder from a trainer (the app's save): `run.json`, `metrics.csv`,
/// `checkpoint/` and `policy/`, so `endonav train --resume DIR` continues it and
/// `eval --policy DIR/policy` evaluates it. Every file is written atomically.
pub fn save_run<E: Environment>(
    trainer: &Trainer<E>,
    dir: &Path,
    task: Task,
    tolerance_mm: Option<f64>,
    seed: u64,
    metrics: &[UpdateMetrics],
) -> Result<(), RlError> {
    create_dir(dir)?;
    let info = RunInfo {
        task,
        tolerance_mm,
        seed,
        init_from: None,
        stomach: None,
        started: Some(Provenance::current()),
        resumed: Vec::new(),
    };
    write_run_info(dir, &info)?;
    write_csv(&dir.join("metrics.csv"), metrics)?;
    save_all(trainer, dir, &info, &trainer.describe_env())
}

/// Adds this process's provenance to `run.json`'s resumes.
pub fn record_resume(dir: &Path) -> Result<(), RlError> {
    let mut info = read_run_info(dir)?;
    info.resumed.push(Provenance::current());
    write_run_info(dir, &info)
}

/// Reads a run folder's `run.json`.
pub fn read_run_info(dir: &Path) -> Result<RunInfo, RlError> {
    let bad = |reason: String| RlError::RunFolder {
        dir: dir.to_path_buf(),
        reason,
    };
    let text = std::fs::read_to_string(dir.join("run.json"))
        .map_err(|e| bad(format!("no run.json ({e})")))?;
    serde_json::from_str(&text).map_err(|e| bad(format!("run.json: {e}")))
}

/// Writes `run.json` atomically.
pub fn write_run_info(dir: &Path, info: &RunInfo) -> Result<(), RlError> {
    let text = serde_json::to_string_pretty(info).unwrap_or_default();
    Ok(write_atomically(&dir.join("run.json"), text)?)
}

/// Policy metadata of a run; the trainer fills in sizes, statistics and counters.
pub fn meta_for(info: &RunInfo, env: serde_json::Value) -> PolicyMeta {
    policy_meta(info.task, info.tolerance_mm, info.seed, env)
}

/// Policy metadata for a run on `task` (the app's in-app training saves with it too); the
/// trainer fills in sizes, statistics and counters.
pub fn policy_meta(
    task: Task,
    tolerance_mm: Option<f64>,
    seed: u64,
    env: serde_json::Value,
) -> PolicyMeta {
    PolicyMeta {
        format: POLICY_FORMAT.into(),
        version: 1,
        task: task.name().into(),
        observation_layout: task.observation_layout().into(),
        observation_dim: 0,
        action_dim: 0,
        tolerance_mm,
        env,
        ppo: PpoConfig::default(),
        obs_norm: crate::rl::normalize::ObsNormalizer::new(0),
        reward_stats: None,
        trained_steps: 0,
        trained_episodes: 0,
        seed,
    }
}

/// Writes the checkpoint and the policy folder of the last completed update.
pub fn save_all<E: Environment>(
    trainer: &Trainer<E>,
    dir: &Path,
    info: &RunInfo,
    env: &serde_json::Value,
) -> Result<(), RlError> {
    write_dir_atomically(&dir.join("checkpoint"), |tmp| {
        save_model(trainer.model(), &tmp.join("model.bpk"))?;
        trainer
            .optimizer()
            .save(tmp.join("optimizer.bpk"))
            .map_err(|e| RlError::Training(format!("cannot write optimizer.bpk: {e:?}")))?;
        let state = serde_json::to_string_pretty(&trainer.state()).unwrap_or_default();
        let path = tmp.join("state.json");
        std::fs::write(&path, state)
            .map_err(|e| RlError::File(crate::util::FileError::new("write", &path, e)))
    })?;
    trainer
        .policy(meta_for(info, env.clone()))
        .save(&dir.join("policy"))
}
