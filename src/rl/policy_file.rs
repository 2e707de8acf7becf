//! A trained policy on disk: a folder with `model.bpk` (burn's burnpack record of actor
//! and critic; the critic is kept so `--init-from` can retrain without a cold value
//! function) and `policy.json` (what the network expects: task, observation layout and
//! sizes, observation-normalisation statistics, tolerance, environment and PPO settings).
//!
//! Folders are written atomically: into a sibling `*.partial` folder, then renamed into
//! place, so an interrupted save never leaves a half-written policy where one was.

use super::normalize::ObsNormalizer;
use super::policy::{ActorCritic, Critic};
use super::ppo_config::PpoConfig;
use burn::module::Module;
use burn::tensor::{Device, Tensor, TensorData};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The `format` field of every policy file.
pub const POLICY_FORMAT: &str = "endonav-policy";
/// The observation layout of the navigation tasks (Eq. 5).
pub const NAV_OBSERVATION_LAYOUT: &str =
    "eq5: tip_mm[3], tendons_mm[4], last_axial_mm, target_mm[3], step";

/// What a policy needs around its weights.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PolicyMeta {
    /// Always [`POLICY_FORMAT`].
    pub format: String,
    /// Format version (1).
    pub version: u32,
    /// The task it was trained on (`free-cylinder`, `free-sphere`, `stomach`, `pendulum`).
    pub task: String,
    /// The observation layout, by name.
    pub observation_layout: String,
    /// Observation length.
    pub observation_dim: usize,
    /// Action length.
    pub action_dim: usize,
    /// Training success tolerance (mm), for tasks with targets.
    pub tolerance_mm: Option<f64>,
    /// The environment's settings (MDP and target region) as trained.
    pub env: serde_json::Value,
    /// The PPO settings used.
    pub ppo: PpoConfig,
    /// Observation-normalisation statistics (part of the policy).
    pub obs_norm: ObsNormalizer,
    /// Environment steps trained.
    pub trained_steps: u64,
    /// Episodes trained.
    pub trained_episodes: u64,
    /// Seed of the training run.
    pub seed: u64,
}

/// A policy ready to act: weights on the CPU device plus metadata.
#[derive(Debug, Clone)]
pub struct Policy {
    /// Metadata.
    pub meta: PolicyMeta,
    /// Actor and critic (inference device).
    pub model: ActorCritic,
    device: Device,
}

impl Policy {
    /// Wraps a trained model (its weights are copied off the autodiff graph).
    pub fn new(meta: PolicyMeta, model: &ActorCritic) -> Self {
        Self {
            meta,
            model: model.clone().valid(),
            device: Device::flex(),
        }
    }

    /// Deterministic action (the mean) for one raw observation.
    pub fn act(&self, observation: &[f32]) -> Vec<f32> {
        self.act_batch(&[observation.to_vec()]).remove(0)
    }

    /// Deterministic actions for a batch of raw observations.
    pub fn act_batch(&self, observations: &[Vec<f32>]) -> Vec<Vec<f32>> {
        let d = self.meta.observation_dim;
        let flat: Vec<f32> = observations
            .iter()
            .flat_map(|o| normalized(&self.meta.obs_norm, o, self.meta.ppo.norm_obs))
            .collect();
        let obs =
            Tensor::<2>::from_data(TensorData::new(flat, [observations.len(), d]), &self.device);
        let mean = self.model.actor.forward(obs);
        let values = mean.into_data().try_into_vec::<f32>().unwrap_or_default();
        values
            .chunks(self.meta.action_dim)
            .map(<[f32]>::to_vec)
            .collect()
    }

    /// Reads a policy folder (or its `policy.json`), checking what can be checked.
    pub fn load(path: &Path) -> Result<Self, String> {
        let dir = if path.is_file() {
            path.parent().unwrap_or(Path::new(".")).to_path_buf()
        } else {
            path.to_path_buf()
        };
        if !dir.is_dir() {
            return Err(format!("policy {}: no such folder", path.display()));
        }
        let meta_path = dir.join("policy.json");
        let text = std::fs::read_to_string(&meta_path).map_err(|e| {
            format!(
                "policy {}: cannot read {}: {e}",
                path.display(),
                meta_path.display()
            )
        })?;
        let meta = parse_meta(&text).map_err(|e| format!("policy {}: {e}", path.display()))?;
        let device = Device::flex();
        let model = load_model(
            &dir.join("model.bpk"),
            meta.observation_dim,
            meta.action_dim,
            &device,
        )
        .map_err(|e| format!("policy {}: {e}", path.display()))?;
        Ok(Self {
            meta,
            model,
            device,
        })
    }

    /// A policy from the text of its `policy.json` and the bytes of its `model.bpk` (the
    /// app embeds the shipped policies this way, for the browser above all).
    pub fn from_parts(policy_json: &str, model_bpk: Vec<u8>) -> Result<Self, String> {
        let meta = parse_meta(policy_json)?;
        let device = Device::flex();
        let model = model_from_bytes(model_bpk, meta.observation_dim, meta.action_dim, &device)
            .map_err(|e| format!("model.bpk: {e}"))?;
        Ok(Self {
            meta,
            model,
            device,
        })
    }

    /// Writes the policy folder atomically.
    pub fn save(&self, dir: &Path) -> Result<(), String> {
        write_dir_atomically(dir, |tmp| {
            save_model(&self.model, &tmp.join("model.bpk"))?;
            let json = serde_json::to_string_pretty(&self.meta).map_err(|e| e.to_string())?;
            std::fs::write(tmp.join("policy.json"), json + "\n")
                .map_err(|e| format!("cannot write policy.json: {e}"))
        })
    }

    /// Refuses a policy whose observation layout or sizes differ from a task's.
    pub fn check_layout(&self, layout: &str, obs_dim: usize, act_dim: usize) -> Result<(), String> {
        if self.meta.observation_layout != layout
            || self.meta.observation_dim != obs_dim
            || self.meta.action_dim != act_dim
        {
            return Err(format!(
                "the policy was trained for observations '{}' ({} values) and {} actions; this task has '{layout}' ({obs_dim} values) and {act_dim} actions",
                self.meta.observation_layout, self.meta.observation_dim, self.meta.action_dim
            ));
        }
        Ok(())
    }
}

/// Parses and checks a `policy.json`.
fn parse_meta(policy_json: &str) -> Result<PolicyMeta, String> {
    let meta: PolicyMeta = serde_json::from_str(policy_json)
        .map_err(|e| format!("policy.json is not a policy: {e}"))?;
    if meta.format != POLICY_FORMAT || meta.version != 1 {
        return Err(format!(
            "format '{}' version {} (expected '{POLICY_FORMAT}' version 1)",
            meta.format, meta.version
        ));
    }
    if meta.obs_norm.mean.len() != meta.observation_dim {
        return Err(format!(
            "normalisation statistics have {} components for {} observations",
            meta.obs_norm.mean.len(),
            meta.observation_dim
        ));
    }
    Ok(meta)
}

/// One observation through the normaliser (or unchanged when normalisation is off).
pub fn normalized(norm: &ObsNormalizer, observation: &[f32], enabled: bool) -> Vec<f32> {
    if !enabled {
        return observation.to_vec();
    }
    let x: Vec<f64> = observation.iter().map(|v| f64::from(*v)).collect();
    norm.normalize(&x).into_iter().map(|v| v as f32).collect()
}

/// Saves actor and critic as one burnpack file.
pub fn save_model(model: &ActorCritic, path: &Path) -> Result<(), String> {
    model
        .clone()
        .save_file(path)
        .map_err(|e| format!("cannot write {}: {e:?}", path.display()))
}

/// Loads actor and critic of the given sizes from a burnpack file, with a clear error.
pub fn load_model(
    path: &Path,
    obs_dim: usize,
    act_dim: usize,
    device: &Device,
) -> Result<ActorCritic, String> {
    if !path.is_file() {
        return Err(format!("{} is missing", path.display()));
    }
    let bytes = std::fs::read(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    model_from_bytes(bytes, obs_dim, act_dim, device)
        .map_err(|e| format!("cannot load {}: {e}", path.display()))
}

/// Actor and critic of the given sizes from the bytes of a burnpack file.
pub fn model_from_bytes(
    bytes: Vec<u8>,
    obs_dim: usize,
    act_dim: usize,
    device: &Device,
) -> Result<ActorCritic, String> {
    let mut rng = rand::SeedableRng::seed_from_u64(0); // overwritten by the file
    let fresh = ActorCritic {
        actor: super::policy::Actor::new(obs_dim, act_dim, 0.0, &mut rng, device),
        critic: Critic::new(obs_dim, &mut rng, device),
    };
    // burn validates shapes and names; a foreign or corrupt file is an error, but guard
    // against a panic inside the reader as well.
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(move || {
        let record =
            burn::store::ModuleRecord::from_bytes(burn::tensor::Bytes::from_bytes_vec(bytes))?;
        fresh.try_load_record(record)
    }));
    match result {
        Ok(Ok(model)) => Ok(model),
        Ok(Err(e)) => Err(format!("{e:?}")),
        Err(_) => Err("the file is corrupt".into()),
    }
}

/// Builds a folder by writing into `<dir>.partial` and renaming it over `dir` (the old one
/// is moved aside first and removed after).
pub fn write_dir_atomically(
    dir: &Path,
    write: impl FnOnce(&Path) -> Result<(), String>,
) -> Result<(), String> {
    let partial = sibling(dir, "partial");
    let old = sibling(dir, "old");
    let _ = std::fs::remove_dir_all(&partial);
    std::fs::create_dir_all(&partial)
        .map_err(|e| format!("cannot create {}: {e}", partial.display()))?;
    write(&partial)?;
    let _ = std::fs::remove_dir_all(&old);
    if dir.exists() {
        std::fs::rename(dir, &old)
            .map_err(|e| format!("cannot move {} aside: {e}", dir.display()))?;
    }
    std::fs::rename(&partial, dir)
        .map_err(|e| format!("cannot move {} into place: {e}", dir.display()))?;
    let _ = std::fs::remove_dir_all(&old);
    Ok(())
}

/// `dir` itself, or the copy moved aside by an interrupted [`write_dir_atomically`].
pub fn existing_or_old(dir: &Path) -> PathBuf {
    let old = sibling(dir, "old");
    if !dir.exists() && old.exists() {
        old
    } else {
        dir.to_path_buf()
    }
}

fn sibling(dir: &Path, suffix: &str) -> PathBuf {
    let name = dir
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "policy".into());
    dir.with_file_name(format!("{name}.{suffix}"))
}
