//! The Python extension module `endonav._endonav` (cargo feature `python`, built by
//! maturin from the root `pyproject.toml`; the Python package around it is
//! `src/python/endonav`). It is a layer of its own above `cli`, as thin as it can be:
//!
//! - [`EnvBatch`]: N navigation environments of one task, stepped on Rust threads with the
//!   GIL released. The Gymnasium classes (`endonav.NavigationEnv`, `endonav.NavigationVecEnv`)
//!   keep the seeding, the spaces and the autoreset rule in Python, where Gymnasium's own
//!   tools can check them, and call this for the physics.
//! - `cli(argv)`: the whole `endonav` command line ([`crate::cli::entry`]), so the wheel
//!   installs the same `endonav` command as `cargo install` would.
//!
//! Errors reach Python as exceptions with the command line's messages: a path that does
//! not exist raises `FileNotFoundError`, other bad input `ValueError`, a failure while
//! running `RuntimeError`.

use crate::app::frames::Frames;
use crate::cli::CliError;
use crate::rl::env::ACTION_DIM;
use crate::rl::environment::{disturb, for_each_parallel};
use crate::rl::tasks::{Task, nav_env, with_world};
use crate::rl::{NavEnv, Step, StepInfo};
use crate::sim::contact::ContactSummary;
use pyo3::exceptions::{PyFileNotFoundError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::path::PathBuf;

/// The stream the action noise of an episode is drawn from, apart from the target's.
const NOISE_STREAM: u64 = 0x6e6f_6973_655f_7631;

/// A command-line error as the Python exception for its kind, with the same message.
fn py_err(e: CliError) -> PyErr {
    if e.is_bad_input() {
        PyValueError::new_err(e.to_string())
    } else {
        PyRuntimeError::new_err(e.to_string())
    }
}

/// A command-line error while loading the user's files: `FileNotFoundError` when one of
/// `paths` does not exist (the message is the loader's, as the command line prints it).
fn load_err(e: CliError, paths: &[&Option<PathBuf>]) -> PyErr {
    let missing = paths
        .iter()
        .any(|p| p.as_ref().is_some_and(|p| !p.exists()));
    if missing {
        PyFileNotFoundError::new_err(e.to_string())
    } else {
        py_err(e)
    }
}

/// One transition as Python receives it: the environment's step and the wall's load.
#[derive(Clone, Debug)]
struct Outcome {
    step: Step,
    wall: ContactSummary,
}

/// One environment and the noise stream of its episode.
#[derive(Clone, Debug)]
struct Slot {
    env: NavEnv,
    noise: ChaCha8Rng,
}

impl Slot {
    /// The environment as it is, as a transition that neither rewards nor ends: after a
    /// reset or a new target.
    fn at_rest(&self) -> Outcome {
        self.outcome(Step {
            observation: self.env.observation().to_vec(),
            reward: 0.0,
            terminated: false,
            truncated: false,
            info: StepInfo {
                distance_mm: Some(self.env.distance_mm()),
                ..StepInfo::default()
            },
        })
    }

    fn outcome(&self, step: Step) -> Outcome {
        Outcome {
            step,
            wall: self.env.world().report().contact,
        }
    }

    fn reset(&mut self, seed: u64) -> Outcome {
        self.env.reset(seed);
        self.noise = ChaCha8Rng::seed_from_u64(seed ^ NOISE_STREAM);
        self.at_rest()
    }

    fn step(&mut self, action: &[f32], noise_percent: f64) -> Outcome {
        let mut a = [0.0f32; ACTION_DIM];
        a.copy_from_slice(action);
        disturb(&mut a, noise_percent, &mut self.noise);
        let step = Step::from(self.env.step(&a));
        self.outcome(step)
    }
}

/// Checks one action: `ACTION_DIM` finite values.
fn check_action(which: &str, action: &[f32]) -> PyResult<()> {
    if action.len() != ACTION_DIM {
        return Err(PyValueError::new_err(format!(
            "{which} must have {ACTION_DIM} values (4 tendons, 1 insertion), got {}",
            action.len()
        )));
    }
    if let Some((k, v)) = action.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(PyValueError::new_err(format!(
            "{which}[{k}] is {v}: actions must be finite numbers in [-1, 1]"
        )));
    }
    Ok(())
}

/// N navigation environments of one task (see the module docs).
#[pyclass(module = "endonav._endonav")]
pub struct EnvBatch {
    slots: Vec<Slot>,
    task: Task,
    noise_percent: f64,
    threads: usize,
    frames: Option<Frames>,
}

#[pymethods]
impl EnvBatch {
    /// `task`: free-cylinder, free-sphere, free-circle, stomach or stomach-deep.
    /// `tolerance_mm` defaults to the task's; `mesh` is a Gmsh MSH 4.1 robot (mm), `stomach`
    /// an OBJ or STL wall (mm);
    /// `action_noise` the paper's disturbance in percent of the action range; `threads`
    /// the stepping threads (0: all cores).
    #[new]
    #[pyo3(signature = (task, num_envs=1, tolerance_mm=None, mesh=None, stomach=None, action_noise=0.0, max_steps=None, threads=0))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        task: &str,
        num_envs: usize,
        tolerance_mm: Option<f64>,
        mesh: Option<PathBuf>,
        stomach: Option<PathBuf>,
        action_noise: f64,
        max_steps: Option<u32>,
        threads: usize,
    ) -> PyResult<Self> {
        // Every navigation task, the app's scenes and the Fig. 8 band; not the pendulum.
        let task = Task::parse(task)
            .ok()
            .filter(|t| *t != Task::Pendulum)
            .ok_or_else(|| {
                PyValueError::new_err(format!(
                    "unknown task '{task}' (expected free-cylinder, free-sphere, free-circle, stomach or stomach-deep)"
                ))
            })?;
        if num_envs == 0 {
            return Err(PyValueError::new_err("num_envs must be at least 1"));
        }
        if !(action_noise.is_finite() && (0.0..=100.0).contains(&action_noise)) {
            return Err(PyValueError::new_err(format!(
                "action_noise must be a percentage in [0, 100], got {action_noise}"
            )));
        }
        if max_steps == Some(0) {
            return Err(PyValueError::new_err("max_steps must be at least 1"));
        }
        let tolerance = match tolerance_mm {
            Some(t) => crate::rl::tasks::parse_tolerance(&t.to_string())
                .map_err(|e| PyValueError::new_err(format!("tolerance_mm: {e}")))?,
            None => task.default_tolerance_mm().unwrap_or(3.0),
        };
        let env = build_env(task, tolerance, &mesh, &stomach, max_steps)
            .map_err(|e| load_err(e, &[&mesh, &stomach]))?;
        let slot = Slot {
            env,
            noise: ChaCha8Rng::seed_from_u64(NOISE_STREAM),
        };
        Ok(Self {
            slots: vec![slot; num_envs],
            task,
            noise_percent: action_noise,
            threads: crate::rl::environment::thread_count(threads),
            frames: None,
        })
    }

    /// The task's settings the Python side builds its spaces from.
    fn settings<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let env = &self.slots[0].env;
        let world = &env.world().model().config;
        let d = PyDict::new(py);
        d.set_item("task", self.task.name())?;
        d.set_item("num_envs", self.slots.len())?;
        d.set_item("tolerance_mm", env.config().tolerance_mm)?;
        d.set_item("max_steps", env.config().max_steps)?;
        d.set_item("tendon_step_mm", env.config().tendon_step_mm)?;
        d.set_item("insert_step_mm", env.config().insert_step_mm)?;
        d.set_item("tendon_limit_mm", world.tendon_limit_mm)?;
        d.set_item("insert_range_mm", world.box_pose.insert_range_mm.to_vec())?;
        d.set_item("control_dt_s", world.control_dt_s)?;
        d.set_item("position_bound_mm", position_bound_mm(env))?;
        d.set_item("action_noise", self.noise_percent)?;
        Ok(d)
    }

    /// Resets environment `index` with `seed`: `(observation, info)`.
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        index: usize,
        seed: u64,
    ) -> PyResult<(Vec<f32>, Bound<'py, PyDict>)> {
        let n = self.slots.len();
        let slot = self
            .slots
            .get_mut(index)
            .ok_or_else(|| PyValueError::new_err(format!("index {index} >= num_envs {n}")))?;
        let o = slot.reset(seed);
        Ok((o.step.observation.clone(), info_dict(py, &o)?))
    }

    /// Gives environment `index` the target `target_mm` (mm) for its running episode:
    /// `(observation, info)` with the new target.
    fn set_target<'py>(
        &mut self,
        py: Python<'py>,
        index: usize,
        target_mm: [f64; 3],
    ) -> PyResult<(Vec<f32>, Bound<'py, PyDict>)> {
        if !target_mm.iter().all(|v| v.is_finite()) {
            return Err(PyValueError::new_err(format!(
                "target_mm must be three finite numbers (mm), got {target_mm:?}"
            )));
        }
        let n = self.slots.len();
        let slot = self
            .slots
            .get_mut(index)
            .ok_or_else(|| PyValueError::new_err(format!("index {index} >= num_envs {n}")))?;
        slot.env.set_target(target_mm);
        let o = slot.at_rest();
        Ok((o.step.observation.clone(), info_dict(py, &o)?))
    }

    /// One step of every environment: `actions[i]` steps environment `i`, or, where
    /// `reset_seeds[i]` is a seed, that environment is reset with it instead (reward 0,
    /// neither terminated nor truncated). Returns one
    /// `(observation, reward, terminated, truncated, info)` per environment.
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: Vec<Vec<f32>>,
        reset_seeds: Vec<Option<u64>>,
    ) -> PyResult<Vec<(Vec<f32>, f64, bool, bool, Bound<'py, PyDict>)>> {
        let n = self.slots.len();
        if actions.len() != n || reset_seeds.len() != n {
            return Err(PyValueError::new_err(format!(
                "expected {n} actions and {n} reset seeds, got {} and {}",
                actions.len(),
                reset_seeds.len()
            )));
        }
        for (i, a) in actions.iter().enumerate() {
            let which = if n == 1 {
                "action".to_string()
            } else {
                format!("action of environment {i}")
            };
            check_action(&which, a)?;
        }
        let (noise, threads) = (self.noise_percent, self.threads);
        let slots = &mut self.slots;
        let outcomes = py.detach(|| step_all(slots, &actions, &reset_seeds, noise, threads));
        outcomes
            .into_iter()
            .map(|o| {
                let info = info_dict(py, &o)?;
                let s = o.step;
                Ok((s.observation, s.reward, s.terminated, s.truncated, info))
            })
            .collect()
    }

    /// Environment `index` drawn offscreen as the app shows it (the scene's default
    /// camera, the target with its tolerance sphere): `(height, width, rgb bytes)`.
    fn render<'py>(
        &mut self,
        py: Python<'py>,
        index: usize,
        width: u32,
        height: u32,
    ) -> PyResult<(u32, u32, Bound<'py, PyBytes>)> {
        let slot = self
            .slots
            .get(index)
            .ok_or_else(|| PyValueError::new_err(format!("index {index} out of range")))?;
        if !(16..=8192).contains(&width) || !(16..=8192).contains(&height) {
            return Err(PyValueError::new_err(
                "width and height must be 16..8192 pixels",
            ));
        }
        if self.frames.is_none() {
            let frames =
                Frames::new(&slot.env).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
            self.frames = Some(frames);
        }
        let frames = self.frames.as_mut().expect("made above");
        let rgba = frames
            .draw(&slot.env, width, height)
            .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
        let rgb: Vec<u8> = rgba
            .chunks_exact(4)
            .flat_map(|p| [p[0], p[1], p[2]])
            .collect();
        Ok((height, width, PyBytes::new(py, &rgb)))
    }
}

/// How far (mm) any point of the robot can get from the world origin at the box exit:
/// its farthest node at rest plus the insertion range.
fn position_bound_mm(env: &NavEnv) -> f64 {
    let farthest_m = env
        .world()
        .positions()
        .iter()
        .map(|p| p.norm())
        .fold(0.0, f64::max);
    let [_, insert_max_mm] = env.world().model().config.box_pose.insert_range_mm;
    (crate::util::units::m_to_mm(farthest_m) + insert_max_mm.abs()).ceil()
}

/// The task's environment with the user's tolerance, step limit and robot mesh.
fn build_env(
    task: Task,
    tolerance_mm: f64,
    mesh: &Option<PathBuf>,
    stomach: &Option<PathBuf>,
    max_steps: Option<u32>,
) -> Result<NavEnv, CliError> {
    let mut env = nav_env(task, tolerance_mm, stomach.as_deref())?;
    if let Some(path) = mesh {
        let mesh = crate::cli::sim::load_mesh(Some(path))?;
        env = with_world(&env, env.world().model().config.clone(), &mesh)?;
    }
    if let Some(max_steps) = max_steps {
        let config = crate::rl::EnvConfig {
            max_steps,
            ..env.config().clone()
        };
        env = NavEnv::new(env.world().clone(), env.region().clone(), config);
    }
    Ok(env)
}

/// Resets or steps every slot; the steps run on up to `threads` threads. Each slot is
/// independent, so the outcomes do not depend on the thread count.
fn step_all(
    slots: &mut [Slot],
    actions: &[Vec<f32>],
    reset_seeds: &[Option<u64>],
    noise_percent: f64,
    threads: usize,
) -> Vec<Outcome> {
    let mut outcomes: Vec<Option<Outcome>> = vec![None; slots.len()];
    let mut work: Vec<(&mut Slot, &Vec<f32>, &mut Option<Outcome>)> = Vec::new();
    for (((slot, action), seed), out) in slots
        .iter_mut()
        .zip(actions)
        .zip(reset_seeds)
        .zip(outcomes.iter_mut())
    {
        match seed {
            Some(seed) => *out = Some(slot.reset(*seed)),
            None => work.push((slot, action, out)),
        }
    }
    for_each_parallel(&mut work, threads, |(slot, action, out)| {
        **out = Some(slot.step(action, noise_percent));
    });
    outcomes
        .into_iter()
        .map(|o| o.expect("every environment was reset or stepped"))
        .collect()
}

/// The info dictionary of a reset or step (distances in mm, forces in N).
fn info_dict<'py>(py: Python<'py>, o: &Outcome) -> PyResult<Bound<'py, PyDict>> {
    let (info, wall) = (&o.step.info, &o.wall);
    let d = PyDict::new(py);
    d.set_item("distance_mm", info.distance_mm.unwrap_or(f64::NAN))?;
    d.set_item("success", info.success)?;
    // + 0.0: an empty sum is -0.0, which would print as a negative load.
    d.set_item("wall_force_n", wall.total_force_n + 0.0)?;
    d.set_item("wall_max_force_n", wall.max_force_n)?;
    d.set_item("wall_contacts", wall.count)?;
    if let Some(e) = &info.error {
        d.set_item("error", e)?;
    }
    Ok(d)
}

/// Runs the `endonav` command line with `argv` (the program name first) and returns its
/// exit code, with the GIL released while it runs.
#[pyfunction]
fn cli(py: Python<'_>, argv: Vec<String>) -> i32 {
    py.detach(|| crate::cli::entry::main_with_args(argv))
}

/// The extension module.
#[pymodule]
fn _endonav(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<EnvBatch>()?;
    m.add_function(wrap_pyfunction!(cli, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("OBSERVATION_LAYOUT", crate::rl::env::NAV_OBSERVATION_LAYOUT)?;
    Ok(())
}
