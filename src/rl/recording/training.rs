//! Live training in a recording: a training run of the app kept as how it started (seed,
//! step budget, PPO settings, the policy it started from) and its slice schedule (how many
//! of the trainer's slices ran in each frame that trained), with the first training
//! environment's tip after each of those frames. The trainer is deterministic and its
//! slicing does not change a run (the trainer's tests check both), so the schedule
//! replays the run bit for bit and says which state each frame showed.

use super::{Recording, environment, tip_deviation};
use crate::rl::error::RlError;
use crate::rl::{Budget, Policy, PpoConfig, Trainer};
use serde::{Deserialize, Serialize};

/// One recorded training run (see the module docs).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainingRun {
    /// The trainer's seed.
    pub seed: u64,
    /// Its step budget (the learning-rate schedule follows it).
    pub budget_steps: u64,
    /// Its PPO settings.
    pub config: PpoConfig,
    /// The policy it started from, as the app named it (a shipped policy or a folder);
    /// none for a run from scratch.
    pub init_policy: Option<String>,
    /// The trainer's slices in each frame that trained.
    pub slices: Vec<u32>,
    /// The first training environment's tip after each of those frames (mm).
    pub tip_mm: Vec<[f64; 3]>,
}

impl TrainingRun {
    /// A run that is about to start.
    pub fn new(
        seed: u64,
        budget_steps: u64,
        config: PpoConfig,
        init_policy: Option<String>,
    ) -> Self {
        Self {
            seed,
            budget_steps,
            config,
            init_policy,
            slices: Vec::new(),
            tip_mm: Vec::new(),
        }
    }

    /// A frame ran `slices` slices, leaving the first training environment's tip at `tip_mm`.
    pub fn frame(&mut self, slices: u32, tip_mm: [f64; 3]) {
        self.slices.push(slices);
        self.tip_mm.push(tip_mm);
    }
}

/// What replaying a recording's training runs found.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TrainingReplay {
    /// Frames replayed, over every run.
    pub frames: usize,
    /// Every replayed tip equals the recorded one to the bit.
    pub matches: bool,
    /// The largest distance between a replayed and a recorded tip (mm).
    pub max_tip_deviation_mm: f64,
}

/// Replays every training run of `recording` headless; `policy_for` gives the policy a run
/// started from by the name the app recorded.
pub fn replay_training(
    recording: &Recording,
    policy_for: &dyn Fn(&str) -> Result<Policy, RlError>,
) -> Result<TrainingReplay, RlError> {
    let mut out = TrainingReplay {
        matches: true,
        ..TrainingReplay::default()
    };
    for run in &recording.training {
        let envs = vec![environment(recording)?; run.config.num_envs];
        let budget = Budget {
            steps: Some(run.budget_steps),
            episodes: None,
        };
        let mut trainer = Trainer::new(envs, run.config.clone(), run.seed, budget)?;
        if let Some(name) = &run.init_policy {
            trainer.init_from(&policy_for(name)?)?;
        }
        for (&slices, recorded) in run.slices.iter().zip(&run.tip_mm) {
            for _ in 0..slices {
                trainer.step_slice();
            }
            let tip = trainer.envs()[0].world().tip_mm();
            let (same, d) = tip_deviation(tip, *recorded);
            out.matches &= same;
            out.max_tip_deviation_mm = out.max_tip_deviation_mm.max(d);
            out.frames += 1;
        }
        out.matches &= run.slices.len() == run.tip_mm.len();
    }
    Ok(out)
}
