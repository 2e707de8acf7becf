//! The app's three scenes and what each loads on start: the environment (the same
//! [`NavEnv`] the headless commands build), its drawable statics and the shipped policy
//! (free-cylinder π1, free-sphere π2, stomach π3).
//!
//! The shipped policies are built into the binary, so the app (and the browser build,
//! which has no file system) can drive clicked targets wherever it runs; on the desktop a
//! policy folder in `assets/policies` takes precedence, so a retrained policy saved there
//! is picked up without a rebuild.

use super::scene::SceneStatics;
use crate::cli::tasks::{Task, nav_env};
use crate::rl::{NavEnv, Policy};
use std::path::{Path, PathBuf};

/// A scene of the app.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SceneKind {
    /// E_f1: targets on a cylinder side, free space.
    FreeCylinder,
    /// E_f2: targets in a ball, free space; the Fig. 8 circle.
    FreeSphere,
    /// E_s: the stomach, with contact.
    Stomach,
}

impl SceneKind {
    /// All scenes, in the selector's order.
    pub const ALL: [SceneKind; 3] = [Self::FreeCylinder, Self::FreeSphere, Self::Stomach];

    /// The command-line and panel name (the `--env` names).
    pub fn name(self) -> &'static str {
        self.task().name()
    }

    /// Parses a `--scene` value.
    pub fn parse(s: &str) -> Result<Self, String> {
        Self::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| {
                format!("unknown scene '{s}' (expected free-cylinder, free-sphere or stomach)")
            })
    }

    /// The training task of this scene.
    pub fn task(self) -> Task {
        match self {
            Self::FreeCylinder => Task::FreeCylinder,
            Self::FreeSphere => Task::FreeSphere,
            Self::Stomach => Task::Stomach,
        }
    }

    /// Folder name of the shipped policy under `assets/policies`.
    pub fn shipped_policy(self) -> &'static str {
        match self {
            Self::FreeCylinder => "pi1-free-cylinder",
            Self::FreeSphere => "pi2-free-sphere",
            Self::Stomach => "pi3-stomach-retrained",
        }
    }
}

/// A scene ready to run.
pub struct LoadedScene {
    /// Which scene.
    pub kind: SceneKind,
    /// The environment the app steps (teleoperation and policy).
    pub env: NavEnv,
    /// What is drawn and does not change.
    pub statics: SceneStatics,
    /// The policy that drives clicked targets, if one loaded.
    pub policy: Option<Policy>,
    /// Where the policy came from (or why there is none).
    pub policy_source: String,
}

/// The shipped policy of each scene: its `policy.json` and `model.bpk`, built in.
fn embedded_policy(kind: SceneKind) -> (&'static str, &'static [u8]) {
    macro_rules! policy {
        ($name:literal) => {
            (
                include_str!(concat!("../../assets/policies/", $name, "/policy.json")),
                include_bytes!(concat!("../../assets/policies/", $name, "/model.bpk")).as_slice(),
            )
        };
    }
    match kind {
        SceneKind::FreeCylinder => policy!("pi1-free-cylinder"),
        SceneKind::FreeSphere => policy!("pi2-free-sphere"),
        SceneKind::Stomach => policy!("pi3-stomach-retrained"),
    }
}

/// `assets/` of this checkout: the working directory's when it has one, else the one the
/// binary was built from.
pub fn assets_dir() -> PathBuf {
    let here = Path::new("assets");
    if here.join("policies").is_dir() {
        here.to_path_buf()
    } else {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("assets")
    }
}

/// Builds `kind` (with a user wall for the stomach) and loads its shipped policy; a
/// missing policy is not an error (teleoperation still works), a bad scene is.
pub fn load(kind: SceneKind, stomach: Option<&Path>) -> Result<LoadedScene, String> {
    let task = kind.task();
    let tolerance = task.default_tolerance_mm().unwrap_or(5.0);
    let stomach = stomach.filter(|_| kind == SceneKind::Stomach);
    let mut env = nav_env(task, tolerance, stomach).map_err(|e| e.to_string())?;
    env.reset(0);
    let statics = SceneStatics::new(env.world(), Some(env.region()));
    let (policy, policy_source) = match shipped_policy(kind) {
        Ok((p, source)) => (Some(p), source),
        Err(e) => (None, format!("no policy: {e}")),
    };
    Ok(LoadedScene {
        kind,
        env,
        statics,
        policy,
        policy_source,
    })
}

/// The scene's shipped policy and where it came from: the folder in `assets/policies`
/// when there is one (desktop), else the built-in copy.
fn shipped_policy(kind: SceneKind) -> Result<(Policy, String), String> {
    let dir = assets_dir().join("policies").join(kind.shipped_policy());
    if cfg!(not(target_arch = "wasm32")) && dir.join("policy.json").is_file() {
        return Ok((load_policy(&dir, kind.task())?, dir.display().to_string()));
    }
    let (json, bpk) = embedded_policy(kind);
    let policy = Policy::from_parts(json, bpk.to_vec())
        .map_err(|e| format!("built-in {}: {e}", kind.shipped_policy()))?;
    Ok((
        fits(policy, kind.task())?,
        format!("{} (built in)", kind.shipped_policy()),
    ))
}

/// Loads a policy folder and checks that it fits `task`.
pub fn load_policy(dir: &Path, task: Task) -> Result<Policy, String> {
    fits(Policy::load(dir)?, task)
}

/// The policy, when its observations and actions are the navigation tasks'.
fn fits(policy: Policy, task: Task) -> Result<Policy, String> {
    policy.check_layout(task.observation_layout(), 12, 5)?;
    Ok(policy)
}
