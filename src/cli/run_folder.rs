//! Run folders, shared by `endonav train` and the app: `run.json` (task, tolerance, seed),
//! `metrics.csv`, `checkpoint/` (weights, optimiser, trainer state) and `policy/`. Every
//! file is written atomically. This module has no native-only dependency, so the app's
//! save and load compile for the web as well (where there is no file system to use them).

use super::CliError;
use super::tasks::Task;
use crate::rl::policy_file::{
    POLICY_FORMAT, existing_or_old, load_model, save_model, write_dir_atomically,
};
use crate::rl::{Budget, Environment, PolicyMeta, PpoConfig, Trainer, TrainerState, UpdateMetrics};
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
}

/// Observation length of a task.
pub fn obs_dim(task: Task) -> usize {
    if task == Task::Pendulum { 3 } else { 12 }
}

/// Action length of a task.
pub fn act_dim(task: Task) -> usize {
    if task == Task::Pendulum { 1 } else { 5 }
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
pub fn load_checkpoint(dir: &Path, budget: Budget) -> Result<Checkpoint, CliError> {
    let text = std::fs::read_to_string(dir.join("run.json"))
        .map_err(|e| CliError::input(format!("--resume {}: no run.json ({e})", dir.display())))?;
    let info: RunInfo = serde_json::from_str(&text)
        .map_err(|e| CliError::input(format!("--resume {}: run.json: {e}", dir.display())))?;
    let ckpt = existing_or_old(&dir.join("checkpoint"));
    let state_text = std::fs::read_to_string(ckpt.join("state.json"))
        .map_err(|e| CliError::input(format!("--resume {}: no checkpoint ({e})", dir.display())))?;
    let mut state: TrainerState = serde_json::from_str(&state_text).map_err(|e| {
        CliError::input(format!("--resume {}: checkpoint state: {e}", dir.display()))
    })?;
    if budget.steps.is_some() || budget.episodes.is_some() {
        state.budget = budget;
    }
    let device = burn::tensor::Device::flex();
    let model = load_model(
        &ckpt.join("model.bpk"),
        obs_dim(info.task),
        act_dim(info.task),
        &device,
    )
    .map_err(|e| CliError::input(format!("--resume {}: {e}", dir.display())))?;
    let optim_path = ckpt.join("optimizer.bpk");
    let optim = std::panic::catch_unwind(|| {
        AdamConfig::new()
            .with_epsilon(1e-5)
            .init()
            .load(&optim_path)
    })
    .map_err(|_| {
        CliError::input(format!(
            "--resume {}: optimizer.bpk is corrupt",
            dir.display()
        ))
    })?
    .map_err(|e| CliError::input(format!("--resume {}: optimizer.bpk: {e:?}", dir.display())))?;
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
) -> Result<(), CliError> {
    std::fs::create_dir_all(dir)
        .map_err(|e| CliError::input(format!("cannot create {}: {e}", dir.display())))?;
    let info = RunInfo {
        task,
        tolerance_mm,
        seed,
        init_from: None,
        stomach: None,
    };
    write_atomically(
        &dir.join("run.json"),
        &serde_json::to_string_pretty(&info).unwrap_or_default(),
    )?;
    let mut csv = format!("{}\n", UpdateMetrics::CSV_HEADER);
    for m in metrics {
        csv.push_str(&m.csv_row());
        csv.push('\n');
    }
    write_atomically(&dir.join("metrics.csv"), &csv)?;
    save_all(trainer, dir, &info, &trainer.describe_env())
}

/// Writes a text file atomically (temporary file, then rename).
pub fn write_atomically(path: &Path, text: &str) -> Result<(), CliError> {
    let tmp = path.with_extension("partial");
    std::fs::write(&tmp, text)
        .and_then(|_| std::fs::rename(&tmp, path))
        .map_err(|e| CliError::run(format!("cannot write {}: {e}", path.display())))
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
) -> Result<(), CliError> {
    write_dir_atomically(&dir.join("checkpoint"), |tmp| {
        save_model(trainer.model(), &tmp.join("model.bpk"))?;
        trainer
            .optimizer()
            .save(tmp.join("optimizer.bpk"))
            .map_err(|e| format!("cannot write optimizer.bpk: {e:?}"))?;
        let state = serde_json::to_string_pretty(&trainer.state()).map_err(|e| e.to_string())?;
        std::fs::write(tmp.join("state.json"), state).map_err(|e| e.to_string())
    })
    .map_err(CliError::run)?;
    trainer
        .policy(meta_for(info, env.clone()))
        .save(&dir.join("policy"))
        .map_err(CliError::run)
}
