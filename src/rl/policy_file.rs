//! A trained policy on disk: a folder with `model.bpk` (burn's burnpack record of actor
//! and critic; the critic is kept so `--init-from` can retrain without a cold value
//! function) and `policy.json` (what the network expects: task, observation layout and
//! sizes, observation-normalisation statistics, tolerance, environment and PPO settings).
//!
//! Folders are written atomically: into a sibling `*.partial` folder, then renamed into
//! place, so an interrupted save never leaves a half-written policy where one was.

use super::normalize::ObsNormalizer;
use super::policy::{ActorCritic, ModelShape};
use super::ppo_config::PpoConfig;
use super::{RlError, Task};
use crate::util::fs::write_dir_atomically;
use burn::module::Module;
use burn::tensor::{Device, Tensor, TensorData};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The `format` field of every policy file.
pub const POLICY_FORMAT: &str = "endonav-policy";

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
    /// The statistics of the discounted return its rewards were scaled by, so that a run
    /// started from it (`--init-from`) scales them as its critic learnt (absent in
    /// policies saved before they were kept).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reward_stats: Option<ObsNormalizer>,
    /// Environment steps trained.
    pub trained_steps: u64,
    /// Episodes trained.
    pub trained_episodes: u64,
    /// Seed of the training run.
    pub seed: u64,
}

impl PolicyMeta {
    /// The shape of the model this policy's weights fill.
    pub fn model_shape(&self) -> ModelShape {
        ModelShape::new(self.observation_dim, self.action_dim, &self.ppo)
    }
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
    pub fn load(path: &Path) -> Result<Self, RlError> {
        let dir = if path.is_file() {
            path.parent().unwrap_or(Path::new(".")).to_path_buf()
        } else {
            path.to_path_buf()
        };
        // Every failure names the policy as the user gave it.
        let in_policy =
            |reason: String| RlError::Policy(format!("policy {}: {reason}", path.display()));
        if !dir.is_dir() {
            return Err(in_policy("no such folder".into()));
        }
        let meta_path = dir.join("policy.json");
        let text = std::fs::read_to_string(&meta_path)
            .map_err(|e| in_policy(format!("cannot read {}: {e}", meta_path.display())))?;
        let meta = parse_meta(&text).map_err(|e| in_policy(e.to_string()))?;
        let device = Device::flex();
        let model = load_model(&dir.join("model.bpk"), meta.model_shape(), &device)
            .map_err(|e| in_policy(e.to_string()))?;
        Ok(Self {
            meta,
            model,
            device,
        })
    }

    /// A policy from the text of its `policy.json` and the bytes of its `model.bpk` (the
    /// app embeds the shipped policies this way, for the browser above all).
    pub fn from_parts(policy_json: &str, model_bpk: Vec<u8>) -> Result<Self, RlError> {
        let meta = parse_meta(policy_json)?;
        let device = Device::flex();
        let model = model_from_bytes(model_bpk, meta.model_shape(), &device)
            .map_err(|e| RlError::Weights(format!("model.bpk: {e}")))?;
        Ok(Self {
            meta,
            model,
            device,
        })
    }

    /// Writes the policy folder atomically.
    pub fn save(&self, dir: &Path) -> Result<(), RlError> {
        write_dir_atomically(dir, |tmp| -> Result<(), RlError> {
            save_model(&self.model, &tmp.join("model.bpk"))?;
            let json = serde_json::to_string_pretty(&self.meta).unwrap_or_default();
            Ok(crate::util::write_atomically(
                &tmp.join("policy.json"),
                json + "\n",
            )?)
        })
    }

    /// Refuses a policy whose observation layout or sizes differ from `task`'s.
    pub fn check_task(&self, task: Task) -> Result<(), RlError> {
        let (layout, obs_dim, act_dim) = (
            task.observation_layout(),
            task.observation_dim(),
            task.action_dim(),
        );
        if self.meta.observation_layout != layout
            || self.meta.observation_dim != obs_dim
            || self.meta.action_dim != act_dim
        {
            return Err(RlError::Policy(format!(
                "the policy was trained for observations '{}' ({} values) and {} actions; this task has '{layout}' ({obs_dim} values) and {act_dim} actions",
                self.meta.observation_layout, self.meta.observation_dim, self.meta.action_dim
            )));
        }
        Ok(())
    }
}

/// Parses and checks a `policy.json`.
fn parse_meta(policy_json: &str) -> Result<PolicyMeta, RlError> {
    let meta: PolicyMeta = serde_json::from_str(policy_json)
        .map_err(|e| RlError::Policy(format!("policy.json is not a policy: {e}")))?;
    if meta.format != POLICY_FORMAT || meta.version != 1 {
        return Err(RlError::Policy(format!(
            "format '{}' version {} (expected '{POLICY_FORMAT}' version 1)",
            meta.format, meta.version
        )));
    }
    if meta.obs_norm.mean.len() != meta.observation_dim {
        return Err(RlError::Policy(format!(
            "normalisation statistics have {} components for {} observations",
            meta.obs_norm.mean.len(),
            meta.observation_dim
        )));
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

/// Saves actor and critic as one burnpack file (a failure is the trainer's, not the user's:
/// the folder was just created).
pub fn save_model(model: &ActorCritic, path: &Path) -> Result<(), RlError> {
    model
        .clone()
        .save_file(path)
        .map_err(|e| RlError::Training(format!("cannot write {}: {e:?}", path.display())))
}

/// Loads actor and critic of `shape` from a burnpack file, with a clear error.
pub fn load_model(path: &Path, shape: ModelShape, device: &Device) -> Result<ActorCritic, RlError> {
    if !path.is_file() {
        return Err(RlError::Weights(format!("{} is missing", path.display())));
    }
    let bytes = std::fs::read(path)
        .map_err(|e| RlError::Weights(format!("cannot read {}: {e}", path.display())))?;
    model_from_bytes(bytes, shape, device)
        .map_err(|e| RlError::Weights(format!("cannot load {}: {e}", path.display())))
}

/// Actor and critic of `shape` from the bytes of a burnpack file.
pub fn model_from_bytes(
    bytes: Vec<u8>,
    shape: ModelShape,
    device: &Device,
) -> Result<ActorCritic, RlError> {
    let mut rng = rand::SeedableRng::seed_from_u64(0); // overwritten by the file
    let fresh = ActorCritic::new(shape, 0.0, &mut rng, device);
    // burn validates shapes and names; a foreign or corrupt file is an error, but guard
    // against a panic inside the reader as well.
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(move || {
        let record =
            burn::store::ModuleRecord::from_bytes(burn::tensor::Bytes::from_bytes_vec(bytes))?;
        fresh.try_load_record(record)
    }));
    match result {
        Ok(Ok(model)) => Ok(model),
        Ok(Err(e)) => Err(RlError::Weights(format!("{e:?}"))),
        Err(_) => Err(RlError::Weights("the file is corrupt".into())),
    }
}
