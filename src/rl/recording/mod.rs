//! Recordings: a run of the navigation environment kept as what drove it, so that it can
//! be replayed headless, bit for bit. A recording holds the task and its settings (the
//! MDP, the world's configuration, the stomach wall's file), where it came from (the
//! policy, the commit, the platform and CPU features), and a list of events: resets with
//! their seed, and control steps with their action (as given to the environment, before
//! its clipping), target and the external forces (the app's mouse spring) in effect. It
//! also holds the tip after every step, which a replay compares with its own. Training
//! runs the app started while it recorded are kept by their slice schedule
//! (`training.rs`).
//!
//! Key logs would not do: the app steps by wall time. The file is JSON with a format name,
//! a version and an FNV-1a checksum of its contents; a file of another format or version,
//! or one whose checksum does not match (damaged, edited), is refused with a message,
//! never replayed wrongly. Floats are written in their shortest round-trip form, so the
//! replayed actions and forces are the recorded ones to the bit.

mod training;

pub use training::{TrainingReplay, TrainingRun, replay_training};

use super::EnvConfig;
use super::env::{ACTION_DIM, NavEnv, StepResult};
use super::error::RlError;
use super::tasks::{Task, nav_env};
use super::{Policy, PpoConfig};
use crate::sim::WorldConfig;
use crate::util::Provenance;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The format name of recordings.
pub const RECORDING_FORMAT: &str = "endonav-recording";
/// The version of the format this build writes. It replays this one and version 1, which
/// is version 2 without training runs.
pub const RECORDING_VERSION: u32 = 2;

/// One thing that happened to the environment.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "event", rename_all = "snake_case")]
pub enum Event {
    /// The robot back at rest, a target drawn with this seed (then replaced by the next
    /// step's target, if that differs).
    Reset {
        /// The reset's seed.
        seed: u64,
    },
    /// One control step.
    Step {
        /// The action given to the environment.
        action: [f32; ACTION_DIM],
        /// The target during the step (mm).
        target_mm: [f64; 3],
        /// External nodal forces in effect (node, N); none when empty.
        #[serde(default, skip_serializing_if = "Vec::is_empty")]
        forces_n: Vec<(usize, [f64; 3])>,
    },
}

/// A recorded run (see the module docs).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Recording {
    /// [`RECORDING_FORMAT`].
    pub format: String,
    /// [`RECORDING_VERSION`].
    pub version: u32,
    /// What made it: "app", "autotest" or "eval".
    pub source: String,
    /// The task (the app's scene).
    pub task: Task,
    /// The stomach wall's file, when not the shipped one.
    pub stomach: Option<PathBuf>,
    /// The MDP's settings.
    pub mdp: EnvConfig,
    /// The world's configuration.
    pub world: WorldConfig,
    /// The policy that acted, if one did.
    pub policy: Option<String>,
    /// Commit, platform and CPU features of the recording machine.
    pub provenance: Provenance,
    /// What happened, in order.
    pub events: Vec<Event>,
    /// The tip after each step (mm).
    pub tip_mm: Vec<[f64; 3]>,
    /// Training runs started while recording (the app's), by their slice schedule.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub training: Vec<TrainingRun>,
    /// FNV-1a (64 bits, hex) of the file with this field empty.
    pub checksum: String,
}

/// Records a run as it happens.
#[derive(Clone, Debug)]
pub struct Recorder {
    recording: Recording,
}

impl Recorder {
    /// Starts recording `env` of `task`, which was just reset with `seed`.
    pub fn start(
        source: &str,
        task: Task,
        stomach: Option<&Path>,
        env: &NavEnv,
        seed: u64,
        policy: Option<String>,
    ) -> Self {
        Self {
            recording: Recording {
                format: RECORDING_FORMAT.into(),
                version: RECORDING_VERSION,
                source: source.into(),
                task,
                stomach: stomach.map(Path::to_path_buf),
                mdp: env.config().clone(),
                world: env.world().model().config.clone(),
                policy,
                provenance: Provenance::current(),
                events: vec![Event::Reset { seed }],
                tip_mm: Vec::new(),
                training: Vec::new(),
                checksum: String::new(),
            },
        }
    }

    /// The environment was reset with `seed`.
    pub fn reset(&mut self, seed: u64) {
        self.recording.events.push(Event::Reset { seed });
    }

    /// `env` just took a step with `action` and the external `forces_n` in effect.
    pub fn step(
        &mut self,
        env: &NavEnv,
        action: &[f32; ACTION_DIM],
        forces_n: &[(usize, [f64; 3])],
    ) {
        self.recording.events.push(Event::Step {
            action: *action,
            target_mm: env.target_mm(),
            forces_n: forces_n.to_vec(),
        });
        self.recording.tip_mm.push(env.world().tip_mm());
    }

    /// A training run starts (its trainer not yet stepped).
    pub fn start_training(
        &mut self,
        seed: u64,
        budget_steps: u64,
        config: &PpoConfig,
        init_policy: Option<String>,
    ) {
        let run = TrainingRun::new(seed, budget_steps, config.clone(), init_policy);
        self.recording.training.push(run);
    }

    /// The training run started last ran `slices` slices this frame, leaving its first
    /// environment's tip at `tip_mm`.
    pub fn training_frame(&mut self, slices: u32, tip_mm: [f64; 3]) {
        if let Some(run) = self.recording.training.last_mut() {
            run.frame(slices, tip_mm);
        }
    }

    /// What is making it ("app", "autotest", "eval").
    pub fn source(&self) -> &str {
        &self.recording.source
    }

    /// Steps recorded so far.
    pub fn steps(&self) -> usize {
        self.recording.tip_mm.len()
    }

    /// The finished recording, its checksum set.
    pub fn finish(self) -> Recording {
        let mut r = self.recording;
        r.checksum = checksum(&r);
        r
    }
}

/// FNV-1a over the recording's JSON as [`save`] writes it, with an empty checksum field.
fn checksum(r: &Recording) -> String {
    let mut blank = r.clone();
    blank.checksum.clear();
    fnv1a(&serde_json::to_string(&blank).unwrap_or_default())
}

/// FNV-1a over a file's own text with its checksum's value blanked. The file's text, not
/// this build's re-serialisation of it: a field added since (with its default) must not
/// make a file of the same version read as damaged.
fn checksum_of_text(text: &str, checksum: &str) -> Option<String> {
    let field = format!("\"checksum\":\"{checksum}\"");
    (text.matches(&field).count() == 1)
        .then(|| fnv1a(&text.replacen(&field, "\"checksum\":\"\"", 1)))
}

fn fnv1a(text: &str) -> String {
    let hash = text.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    });
    format!("{hash:016x}")
}

/// Writes `recording` to `path` (atomically).
pub fn save(path: &Path, recording: &Recording) -> Result<(), RlError> {
    let text = serde_json::to_string(recording).map_err(|e| RlError::Recording {
        path: path.to_path_buf(),
        reason: e.to_string(),
    })?;
    crate::util::fs::write_atomically(path, text.as_bytes())?;
    Ok(())
}

/// Reads a recording, refusing another format or version and a damaged file.
pub fn load(path: &Path) -> Result<Recording, RlError> {
    let text = std::fs::read_to_string(path).map_err(|e| RlError::Recording {
        path: path.to_path_buf(),
        reason: format!("cannot read it: {e}"),
    })?;
    parse(&text, path)
}

/// Parses a recording's text (from `path`, for messages), refusing another format or
/// version and a damaged one.
pub fn parse(text: &str, path: &Path) -> Result<Recording, RlError> {
    let bad = |reason: String| RlError::Recording {
        path: path.to_path_buf(),
        reason,
    };
    let value: serde_json::Value =
        serde_json::from_str(text).map_err(|e| bad(format!("not a recording (not JSON: {e})")))?;
    if value.get("format").and_then(|f| f.as_str()) != Some(RECORDING_FORMAT) {
        return Err(bad(format!("not an {RECORDING_FORMAT} file")));
    }
    match value.get("version").and_then(|v| v.as_u64()) {
        Some(1 | 2) => {}
        other => {
            return Err(bad(format!(
                "format version {} (this endonav replays versions 1 and {RECORDING_VERSION})",
                other.map_or("missing".to_string(), |v| v.to_string())
            )));
        }
    }
    let recording: Recording =
        serde_json::from_value(value).map_err(|e| bad(format!("damaged: {e}")))?;
    if checksum_of_text(text, &recording.checksum).as_deref() != Some(recording.checksum.as_str()) {
        return Err(bad(
            "damaged or edited: its checksum does not match its contents".into(),
        ));
    }
    Ok(recording)
}

/// What a replay found.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ReplayReport {
    /// Control steps replayed.
    pub steps: usize,
    /// The tip after the last step (mm).
    pub final_tip_mm: [f64; 3],
    /// Every replayed tip position equals the recorded one to the bit.
    pub matches_recording: bool,
    /// The largest distance between a replayed and a recorded tip position (mm), the
    /// training runs' included.
    pub max_tip_deviation_mm: f64,
    /// Frames of live training replayed (0 when the recording holds none).
    pub training_frames: usize,
    /// What differs between this machine and the recording's among what bit-for-bit
    /// replay depends on (commit, platform, CPU features); empty when nothing does.
    pub differences: Vec<String>,
}

/// The environment a recording ran on, rebuilt from its settings.
pub fn environment(recording: &Recording) -> Result<NavEnv, RlError> {
    let mut env = nav_env(
        recording.task,
        recording.mdp.tolerance_mm,
        recording.stomach.as_deref(),
    )?;
    if env.world().model().config != recording.world {
        let mesh = crate::sim::RobotGeometry::default()
            .build()
            .map_err(RlError::DefaultMesh)?;
        env = super::tasks::with_world(&env, recording.world.clone(), &mesh)?;
    }
    Ok(NavEnv::new(
        env.world().clone(),
        env.region().clone(),
        recording.mdp.clone(),
    ))
}

/// Plays a recording back on an environment one control step at a time, comparing each
/// tip position with the recorded one: `endonav replay` and the app's "open recording".
#[derive(Clone, Debug)]
pub struct Replayer {
    recording: Recording,
    next_event: usize,
    steps: usize,
    matches: bool,
    max_deviation_mm: f64,
}

impl Replayer {
    /// Starts at the recording's first event.
    pub fn new(recording: Recording) -> Self {
        Self {
            recording,
            next_event: 0,
            steps: 0,
            matches: true,
            max_deviation_mm: 0.0,
        }
    }

    /// The recording played.
    pub fn recording(&self) -> &Recording {
        &self.recording
    }

    /// Steps played so far, of how many.
    pub fn progress(&self) -> (usize, usize) {
        (self.steps, self.recording.tip_mm.len())
    }

    /// Plays the resets up to the next control step, and that step, on `env`; `None` when
    /// the recording has ended.
    pub fn step(&mut self, env: &mut NavEnv) -> Option<Result<StepResult, RlError>> {
        loop {
            let event = self.recording.events.get(self.next_event)?;
            self.next_event += 1;
            match event {
                Event::Reset { seed } => {
                    env.reset(*seed);
                }
                Event::Step {
                    action,
                    target_mm,
                    forces_n,
                } => {
                    if env.target_mm() != *target_mm {
                        env.set_target(*target_mm);
                    }
                    if let Err(e) = env.set_external_forces(forces_n) {
                        return Some(Err(e.into()));
                    }
                    let result = env.step(action);
                    self.compare(env.world().tip_mm());
                    return Some(Ok(result));
                }
            }
        }
    }

    fn compare(&mut self, tip: [f64; 3]) {
        match self.recording.tip_mm.get(self.steps) {
            Some(rec) => {
                let (same, d) = tip_deviation(tip, *rec);
                self.matches &= same;
                self.max_deviation_mm = self.max_deviation_mm.max(d);
            }
            None => self.matches = false,
        }
        self.steps += 1;
    }

    /// What the replay found so far, `env` being the environment it played on.
    pub fn report(&self, env: &NavEnv) -> ReplayReport {
        ReplayReport {
            steps: self.steps,
            final_tip_mm: env.world().tip_mm(),
            matches_recording: self.matches && self.steps == self.recording.tip_mm.len(),
            max_tip_deviation_mm: self.max_deviation_mm,
            training_frames: 0,
            differences: Provenance::current().differences(&self.recording.provenance),
        }
    }
}

/// Whether a replayed tip is the recorded one to the bit, and their distance (mm; infinite
/// for a NaN, so that it shows as the largest deviation).
fn tip_deviation(tip: [f64; 3], recorded: [f64; 3]) -> (bool, f64) {
    let same = tip.map(f64::to_bits) == recorded.map(f64::to_bits);
    let d = (0..3)
        .map(|k| (tip[k] - recorded[k]).powi(2))
        .sum::<f64>()
        .sqrt();
    (same, if d.is_nan() { f64::INFINITY } else { d })
}

/// Replays `recording` headless, calling `after_step` after every step (to draw frames),
/// then its training runs (`policy_for` gives the policy a run started from, by the name
/// recorded), and compares the tip positions with the recorded ones.
pub fn replay<E: From<RlError>>(
    recording: &Recording,
    policy_for: &dyn Fn(&str) -> Result<Policy, RlError>,
    mut after_step: impl FnMut(&NavEnv) -> Result<(), E>,
) -> Result<ReplayReport, E> {
    let mut env = environment(recording)?;
    let mut replayer = Replayer::new(recording.clone());
    while let Some(step) = replayer.step(&mut env) {
        step?;
        after_step(&env)?;
    }
    let mut report = replayer.report(&env);
    let training = replay_training(recording, policy_for)?;
    report.matches_recording &= training.matches;
    report.max_tip_deviation_mm = report
        .max_tip_deviation_mm
        .max(training.max_tip_deviation_mm);
    report.training_frames = training.frames;
    Ok(report)
}
