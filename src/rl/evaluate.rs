//! Closed-loop evaluation of a policy on the navigation task: the deterministic policy
//! (mean action) with the paper's disturbance noise, success and the final distance of each
//! episode.
//!
//! Success at a tolerance T is the paper's: an episode that ends when the tip comes within
//! T succeeds if that happens within the step limit. Each tolerance is its own set of
//! episodes, but they need not be run apart: the policy, the noise draws and the simulator
//! do not depend on where the episode will end, so the episode ending at T is the prefix,
//! up to the first distance ≤ T, of the one ending at any smaller tolerance. One episode
//! run to the smallest tolerance gives every larger one (`tests/env.rs` checks this
//! against episodes run apart). With settle steps ([`EnvConfig::settle_steps`](super::env::EnvConfig::settle_steps)) an episode
//! succeeds once the tip has stayed inside for that many steps after entering; steps in a
//! row within a small tolerance are within every larger one too, so the prefix argument
//! holds as it is.
//!
//! Noise x (%) is the paper's maximum disturbance error: a uniform sample in
//! [-x/100, x/100] added to each action component, then clipped to [-1, 1].

use super::env::{ACTION_DIM, NavEnv, SettleCount, settled_at};
use super::environment::disturb;
use super::policy_file::Policy;
use super::recording::Recorder;
use crate::sim::contact::{ContactSummary, ContactUnsure};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// How one evaluation episode went: its distances step by step, and the rest as the
/// episode ending at the report tolerance (see [`drive_to_target`]) would have it.
#[derive(Clone, Debug, PartialEq)]
pub struct EpisodeOutcome {
    /// Tip–target distance after each step (mm), up to the end of the episode; a step that
    /// failed in the simulator has none.
    pub distances_mm: Vec<f64>,
    /// Distance where the report tolerance or the step limit ended the episode (mm).
    pub final_distance_mm: f64,
    /// Steps taken.
    pub steps: u32,
    /// Reached the report tolerance.
    pub success: bool,
    /// A simulation error ended the episode before it reached the report tolerance.
    pub error: Option<String>,
    /// Tip position at the end (mm).
    pub final_tip_mm: [f64; 3],
    /// What the robot did to the wall (all zero in free space).
    pub wall: WallLoad,
    /// Steps the tip had to stay inside a tolerance to succeed there
    /// ([`EnvConfig::settle_steps`](super::env::EnvConfig::settle_steps) of the environment it ran in).
    pub settle_steps: u32,
}

impl EpisodeOutcome {
    /// Whether the episode ending at `tolerance_mm` succeeds: the tip came within it
    /// before the step limit and before any simulation error. Exact for tolerances at or
    /// above the one the episode was run to (see the module docs).
    pub fn success_at(&self, tolerance_mm: f64) -> bool {
        settled_at(&self.distances_mm, tolerance_mm, self.settle_steps).is_some()
    }
}

/// The wall load of one episode: the paper's safety argument is a lower, more uniform
/// pressure on the wall.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct WallLoad {
    /// Mean over the steps of the total normal force (N).
    pub mean_total_n: f64,
    /// Largest total normal force of a step (N).
    pub peak_total_n: f64,
    /// Largest normal force on one node (N).
    pub peak_contact_n: f64,
    /// Share of the steps with a contact.
    pub touching_share: f64,
    /// Deepest penetration after a step (mm).
    pub max_penetration_mm: f64,
    /// Steps whose contact solve was unsure (see [`ContactUnsure`]).
    pub unsure_steps: u32,
    /// The unsure counts summed over the steps.
    pub unsure: ContactUnsure,
}

impl WallLoad {
    fn add(&mut self, c: &ContactSummary) {
        self.mean_total_n += c.total_force_n;
        self.peak_total_n = self.peak_total_n.max(c.total_force_n);
        self.peak_contact_n = self.peak_contact_n.max(c.max_force_n);
        self.touching_share += f64::from(u8::from(c.count > 0));
        self.max_penetration_mm = self.max_penetration_mm.max(c.max_penetration_mm);
        self.unsure_steps += u32::from(c.unsure.any());
        self.unsure.add(&c.unsure);
    }

    fn averaged(mut self, steps: u32) -> Self {
        let n = f64::from(steps.max(1));
        self.mean_total_n /= n;
        self.touching_share /= n;
        self
    }
}

/// Drives `env` from its current state toward its current target until its tolerance or
/// the step limit ends the episode. The outcome's fields other than the distances are
/// those of the episode ending at `report_mm` (at or above the environment's tolerance):
/// taken at the first step within it, or at the end. A `recorder` records every step.
pub fn drive_to_target(
    env: &mut NavEnv,
    policy: &Policy,
    noise_percent: f64,
    noise_seed: u64,
    report_mm: f64,
    mut recorder: Option<&mut Recorder>,
) -> EpisodeOutcome {
    let mut rng = ChaCha8Rng::seed_from_u64(noise_seed);
    let mut obs = env.observation().to_vec();
    let mut distances_mm = Vec::new();
    let mut wall = WallLoad::default();
    let mut reported: Option<EpisodeOutcome> = None;
    let settle_steps = env.config().settle_steps;
    let mut inside_report = SettleCount::default();
    loop {
        let mut action = policy.act(&obs);
        disturb(&mut action, noise_percent, &mut rng);
        let mut a = [0.0f32; ACTION_DIM];
        a.iter_mut().zip(&action).for_each(|(d, s)| *d = *s);
        let r = env.step(&a);
        if let Some(rec) = recorder.as_deref_mut() {
            rec.step(env, &a, &[]);
        }
        wall.add(&env.world().report().contact);
        let steps = distances_mm.len() as u32 + 1;
        let ended = r.error.is_some() || r.terminated || r.truncated;
        if r.error.is_none() {
            distances_mm.push(r.distance_mm);
        }
        let within = r.error.is_none() && r.distance_mm <= report_mm;
        let reached = inside_report.step(within, settle_steps);
        if reported.is_none() && (reached || ended) {
            reported = Some(EpisodeOutcome {
                distances_mm: Vec::new(),
                final_distance_mm: r.distance_mm,
                steps,
                success: reached,
                error: r.error.clone(),
                final_tip_mm: env.world().tip_mm(),
                wall: wall.averaged(steps),
                settle_steps,
            });
        }
        if ended {
            let mut outcome = reported.expect("set at the latest when the episode ends");
            outcome.distances_mm = distances_mm;
            return outcome;
        }
        obs = r.observation.to_vec();
    }
}
