//! The app's four scenes and what each loads on start: the environment (the same
//! [`NavEnv`] the headless commands build), its drawable statics and the shipped policy
//! (free-cylinder π1, free-sphere π2, stomach π3 and stomach-deep its π3,
//! [`crate::rl::stomach_deep`]).
//!
//! The shipped policies come from [`shipped`] (built into the desktop binary, fetched by
//! the page: [`files_of`] names what a scene needs), so the app can drive clicked targets
//! wherever it runs; on the desktop a policy folder in `assets/policies` takes precedence,
//! so a retrained policy saved there is picked up without a rebuild.

use super::error::AppError;
use super::platform;
use super::scene::SceneStatics;
use crate::rl::tasks::{Task, nav_env};
use crate::rl::{NavEnv, Policy, RlError, shipped};
use std::path::{Path, PathBuf};

/// A scene ready to run.
pub struct LoadedScene {
    /// Which scene (a navigation task).
    pub kind: Task,
    /// The environment the app steps (teleoperation and policy).
    pub env: NavEnv,
    /// What is drawn and does not change.
    pub statics: SceneStatics,
    /// The policy that drives clicked targets, if one loaded.
    pub policy: Option<Policy>,
    /// Where the policy came from (or why there is none).
    pub policy_source: String,
    /// The policy that traces the Fig. 8 circle in the free scenes (the shipped
    /// `fig8-free-circle`, 2 mm); without it the scene's policy traces it.
    pub circle_policy: Option<Policy>,
}

/// The files a scene needs from [`shipped`] before it loads: its policy, the circle
/// policy in the free scenes, and the stomach's wall.
pub fn files_of(kind: Task) -> Vec<String> {
    let mut files: Vec<String> = kind
        .shipped_policy()
        .into_iter()
        .chain((!kind.is_stomach()).then_some("fig8-free-circle"))
        .flat_map(shipped::policy_files)
        .collect();
    if let Some(task) = kind.stomach_task() {
        files.extend(task.shipped_files().map(String::from));
    }
    files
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
pub fn load(kind: Task, stomach: Option<&Path>) -> Result<LoadedScene, AppError> {
    let tolerance = kind.default_tolerance_mm().unwrap_or(5.0);
    let stomach = stomach.filter(|_| kind.is_stomach());
    let mut env = nav_env(kind, tolerance, stomach)?;
    env.reset(0);
    let statics = SceneStatics::new(env.world(), Some(env.region()));
    let (policy, policy_source) = match shipped_policy(kind) {
        Ok((p, source)) => (Some(p), source),
        Err(e) => (None, format!("no policy: {e}")),
    };
    let circle_policy = (!kind.is_stomach())
        .then(|| shipped_policy(Task::FreeCircle).ok().map(|(p, _)| p))
        .flatten();
    Ok(LoadedScene {
        kind,
        env,
        statics,
        policy,
        policy_source,
        circle_policy,
    })
}

/// The scene's shipped policy and where it came from: the folder in `assets/policies`
/// when there is one (desktop), else the built-in copy.
fn shipped_policy(kind: Task) -> Result<(Policy, String), AppError> {
    let Some(name) = kind.shipped_policy() else {
        return Err(AppError::Input(format!("{} is not a scene", kind.name())));
    };
    let dir = assets_dir().join("policies").join(name);
    if platform::HAS_FILE_SYSTEM && dir.join("policy.json").is_file() {
        return Ok((load_policy(&dir, kind)?, dir.display().to_string()));
    }
    let built_in = |source| AppError::BuiltInPolicy { name, source };
    let [json, bpk] = shipped::policy_files(name);
    let missing = |why| built_in(RlError::Policy(why));
    let json = shipped::text(&json).map_err(missing)?;
    let bpk = shipped::bytes(&bpk).map_err(missing)?;
    let policy = Policy::from_parts(json, bpk.to_vec()).map_err(built_in)?;
    Ok((fits(policy, kind)?, format!("{name} (built in)")))
}

/// The policy the app names `name` for `task`: the shipped one (`NAME (built in)`, as the
/// app shows it) or a folder, as a recording of training started from it names it.
pub fn policy_named(name: &str, task: Task) -> Result<Policy, AppError> {
    match name.strip_suffix(" (built in)") {
        Some(shipped) if task.shipped_policy() == Some(shipped) => Ok(shipped_policy(task)?.0),
        _ => load_policy(Path::new(name), task),
    }
}

/// Loads a policy folder and checks that it fits `task`.
pub fn load_policy(dir: &Path, task: Task) -> Result<Policy, AppError> {
    fits(Policy::load(dir)?, task)
}

/// The policy, when its observations and actions are the navigation tasks'.
fn fits(policy: Policy, task: Task) -> Result<Policy, AppError> {
    policy.check_task(task)?;
    Ok(policy)
}
