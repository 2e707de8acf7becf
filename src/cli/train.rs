//! `endonav train`: headless PPO flat out on all cores, with a progress line, one
//! `metrics.csv` row per update, atomic checkpoints every few updates and on Ctrl+C, and a
//! final policy folder.
//!
//! A run folder holds `run.json` (task, tolerance, seed, and the command, commit, platform
//! and CPU features of the start and of each resume), `metrics.csv`, `checkpoint/`
//! (weights, optimiser, trainer state), `policy/` (the latest policy) and `training.png`.
//! `--resume DIR` continues from the checkpoint: episodes that were running when it was
//! written restart, so a resumed run is not bit-identical to an uninterrupted one. Ctrl+C
//! drops the rollout in flight with everything it changed (counters, observation and
//! reward statistics, episode seeds), so the checkpoint is the last update's state.

use super::CliError;
use super::charts;
use crate::rl::metrics::{MetricsLog, read_csv, truncate_csv, write_csv};
use crate::rl::run_folder::{
    Checkpoint, RunInfo, load_checkpoint, record_resume, save_all, write_run_info,
};
use crate::rl::tasks::{Task, nav_env, parse_tolerance, pendulum_envs};
use crate::rl::{Budget, Environment, EpisodeRecord, Policy, PpoConfig, Trainer};
use crate::util::Provenance;
use crate::util::units::s_to_ms;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// Options of `endonav train`.
#[derive(Clone, Debug, clap::Args)]
pub struct TrainArgs {
    /// Task: free-cylinder, free-sphere, free-circle, stomach, stomach-deep or pendulum (the PPO
    /// sanity check).
    #[arg(long, value_parser = Task::parse)]
    pub env: Option<Task>,
    /// Run folder: metrics.csv, checkpoint/, policy/, training.png.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Seed of the run.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Stop after this many environment steps.
    #[arg(long)]
    pub steps: Option<u64>,
    /// Stop after this many episodes.
    #[arg(long)]
    pub episodes: Option<u64>,
    /// Success tolerance in mm (default 3 for free-cylinder, 20 for free-sphere, 2 for free-circle, 5 for stomach).
    #[arg(long = "tolerance-mm", value_parser = parse_tolerance, allow_hyphen_values = true)]
    pub tolerance_mm: Option<f64>,
    /// Start from this trained policy (the paper's retrain strategy), with its observation
    /// and reward-scaling statistics.
    #[arg(long = "init-from")]
    pub init_from: Option<PathBuf>,
    /// With --init-from: scale rewards afresh instead of by the policy's statistics.
    #[arg(long = "reset-reward-scale")]
    pub reset_reward_scale: bool,
    /// Continue the interrupted run in this folder.
    #[arg(long)]
    pub resume: Option<PathBuf>,
    /// TOML file overriding PPO settings.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Write a checkpoint every N updates (and on Ctrl+C); overrides the settings'
    /// `checkpoint_every` (10), also on --resume.
    #[arg(long = "checkpoint-every")]
    pub checkpoint_every: Option<usize>,
    /// Stop once the run has done N updates, with a checkpoint, leaving the budget (and so
    /// the learning-rate schedule) as --steps or --episodes set it: the first N rows of
    /// `metrics.csv` are then those of the whole run.
    #[arg(long = "stop-after-updates")]
    pub stop_after_updates: Option<u64>,
    /// Threads the environments are stepped on (0: every core); overrides the settings'
    /// `threads`, also on --resume. The run does not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
    /// Stomach wall for --env stomach or stomach-deep: an OBJ or STL in mm, world frame, normals out of
    /// the cavity (default: the shipped assets/stomach/stomach.obj).
    #[arg(long)]
    pub stomach: Option<PathBuf>,
}

/// Set by Ctrl+C; the loop checkpoints and stops.
fn interrupt_flag() -> Arc<AtomicBool> {
    let flag = Arc::new(AtomicBool::new(false));
    let f = flag.clone();
    // A second handler cannot be installed in one process (tests call `run` directly);
    // then Ctrl+C keeps its default behaviour.
    let _ = ctrlc::set_handler(move || f.store(true, Ordering::SeqCst));
    flag
}

/// Runs `endonav train`.
pub fn run(args: &TrainArgs) -> Result<String, CliError> {
    if args.reset_reward_scale && args.init_from.is_none() {
        return Err(CliError::input(
            "--reset-reward-scale goes with --init-from",
        ));
    }
    if args.checkpoint_every == Some(0) {
        return Err(CliError::input("--checkpoint-every must be at least 1"));
    }
    if args.stop_after_updates == Some(0) {
        return Err(CliError::input("--stop-after-updates must be at least 1"));
    }
    let mut config = match &args.config {
        Some(p) => {
            let text = std::fs::read_to_string(p)
                .map_err(|e| CliError::input(format!("config {}: {e}", p.display())))?;
            PpoConfig::from_toml(&text)
                .map_err(|e| CliError::input(format!("config {}: {e}", p.display())))?
        }
        None => PpoConfig::default(),
    };
    if let Some(n) = args.checkpoint_every {
        config.checkpoint_every = n;
    }
    if let Some(n) = args.threads {
        config.threads = n;
    }
    let budget = Budget {
        steps: args.steps,
        episodes: args.episodes,
    };
    if budget.steps == Some(0) || budget.episodes == Some(0) {
        return Err(CliError::input("--steps and --episodes must be at least 1"));
    }
    if let Some(dir) = &args.resume {
        return resume(dir, budget, args);
    }
    let task = args
        .env
        .ok_or_else(|| CliError::input("--env is required (or --resume DIR)"))?;
    let out = args
        .out
        .clone()
        .ok_or_else(|| CliError::input("--out DIR is required (or --resume DIR)"))?;
    if budget.steps.is_none() && budget.episodes.is_none() {
        return Err(CliError::input("give --steps N or --episodes N"));
    }
    if out.join("run.json").exists() {
        return Err(CliError::input(format!(
            "{} already holds a run: continue it with --resume {0} or choose another --out",
            out.display()
        )));
    }
    let tolerance_mm = match (task.default_tolerance_mm(), args.tolerance_mm) {
        (None, Some(_)) => {
            return Err(CliError::input(format!("{} has no tolerance", task.name())));
        }
        (d, given) => given.or(d),
    };
    let init = match &args.init_from {
        Some(p) => {
            let policy = Policy::load(p)?;
            policy
                .check_task(task)
                .map_err(|e| CliError::input(format!("--init-from {}: {e}", p.display())))?;
            Some(policy)
        }
        None => None,
    };
    // Build the environment before touching the run folder, so that a bad scene leaves none.
    let nav = match task {
        Task::Pendulum => None,
        _ => Some(nav_env(
            task,
            tolerance_mm.unwrap_or(3.0),
            args.stomach.as_deref(),
        )?),
    };
    super::create_out_dir(&out)?;
    let info = RunInfo {
        task,
        tolerance_mm,
        seed: args.seed,
        init_from: args.init_from.clone(),
        stomach: args.stomach.clone(),
        started: Some(Provenance::current()),
        resumed: Vec::new(),
    };
    write_run_info(&out, &info)?;
    write_csv(&out.join("metrics.csv"), &[])?;
    match nav {
        None => {
            let envs = pendulum_envs(config.num_envs);
            let trainer = started_trainer(envs, config, args, budget, init.as_ref())?;
            drive(trainer, &out, &info, args.stop_after_updates)
        }
        Some(env) => {
            let envs = vec![
                env.with_shaping(config.depth_reward_per_mm, config.settle_steps);
                config.num_envs
            ];
            let trainer = started_trainer(envs, config, args, budget, init.as_ref())?;
            drive(trainer, &out, &info, args.stop_after_updates)
        }
    }
}

/// A new run's trainer, started from `init` (with `--reset-reward-scale` applied) if given.
fn started_trainer<E: Environment>(
    envs: Vec<E>,
    config: PpoConfig,
    args: &TrainArgs,
    budget: Budget,
    init: Option<&Policy>,
) -> Result<Trainer<E>, CliError> {
    let mut trainer = Trainer::new(envs, config, args.seed, budget)?;
    if let Some(p) = init {
        trainer.init_from(p)?;
        if args.reset_reward_scale {
            trainer.reset_reward_scale();
        }
    }
    Ok(trainer)
}

fn resume(dir: &Path, budget: Budget, args: &TrainArgs) -> Result<String, CliError> {
    let Checkpoint {
        task,
        tolerance_mm,
        stomach,
        mut state,
        model,
        optim,
    } = load_checkpoint(dir, budget)?;
    if let Some(n) = args.checkpoint_every {
        state.config.checkpoint_every = n;
    }
    if let Some(n) = args.threads {
        state.config.threads = n;
    }
    let info = RunInfo {
        task,
        tolerance_mm,
        seed: state.seed,
        init_from: None,
        stomach,
        started: None,
        resumed: Vec::new(),
    };
    // Rows written after the checkpoint belong to updates that are redone.
    truncate_csv(&dir.join("metrics.csv"), state.updates)?;
    let n = state.config.num_envs;
    match info.task {
        Task::Pendulum => {
            let trainer = Trainer::resume(pendulum_envs(n), state, model, optim)?;
            record_resume(dir)?;
            drive(trainer, dir, &info, args.stop_after_updates)
        }
        task => {
            let env = nav_env(
                task,
                info.tolerance_mm.unwrap_or(3.0),
                info.stomach.as_deref(),
            )?;
            let env = env.with_shaping(state.config.depth_reward_per_mm, state.config.settle_steps);
            let trainer = Trainer::resume(vec![env; n], state, model, optim)?;
            record_resume(dir)?;
            drive(trainer, dir, &info, args.stop_after_updates)
        }
    }
}

/// Recent episodes for the progress line.
struct Window {
    episodes: std::collections::VecDeque<EpisodeRecord>,
}

impl Window {
    fn push(&mut self, records: Vec<EpisodeRecord>) {
        for r in records {
            if self.episodes.len() == 200 {
                self.episodes.pop_front();
            }
            self.episodes.push_back(r);
        }
    }
    fn success_rate(&self) -> f64 {
        let n = self.episodes.len().max(1) as f64;
        self.episodes.iter().filter(|e| e.success).count() as f64 / n
    }
    fn mean_return(&self) -> f64 {
        let n = self.episodes.len().max(1) as f64;
        self.episodes.iter().map(|e| e.episodic_return).sum::<f64>() / n
    }
    fn mean_distance(&self) -> Option<f64> {
        let d: Vec<f64> = self
            .episodes
            .iter()
            .filter_map(|e| e.final_distance_mm)
            .collect();
        (!d.is_empty()).then(|| d.iter().sum::<f64>() / d.len() as f64)
    }
}

fn format_duration(s: f64) -> String {
    let s = s.max(0.0) as u64;
    if s >= 3600 {
        format!("{}h{:02}m", s / 3600, (s % 3600) / 60)
    } else {
        format!("{}m{:02}s", s / 60, s % 60)
    }
}

/// Draws the run's `training.png` from its `metrics.csv`.
fn plot_training(dir: &Path) -> Result<(), CliError> {
    let rows = read_csv(&dir.join("metrics.csv"))?;
    charts::training_curves(&[("", &rows)], &dir.join("training.png"))
}

/// The training loop shared by fresh and resumed runs, until the budget is spent, Ctrl+C, or
/// the run has `stop_after` updates.
fn drive<E: Environment>(
    mut trainer: Trainer<E>,
    dir: &Path,
    info: &RunInfo,
    stop_after: Option<u64>,
) -> Result<String, CliError> {
    let env = trainer.describe_env();
    let stop = interrupt_flag();
    let session_start = Instant::now();
    let progress_start = trainer.progress();
    let mut window = Window {
        episodes: Default::default(),
    };
    let mut log = MetricsLog::open(&dir.join("metrics.csv"))?;
    let tty = std::io::IsTerminal::is_terminal(&std::io::stderr());
    let every = trainer.config().checkpoint_every as u64;
    let mut interrupted = false;
    let stopped = |t: &Trainer<E>| stop_after.is_some_and(|n| t.updates() >= n);
    while !trainer.is_done() && !stopped(&trainer) {
        let flag = stop.clone();
        let Some(m) = trainer.run_update(&move || flag.load(Ordering::SeqCst)) else {
            interrupted = true;
            break;
        };
        log.append(&m)?;
        window.push(trainer.take_finished_episodes());
        let done = trainer.progress();
        let elapsed = session_start.elapsed().as_secs_f64();
        let eta = if done > progress_start {
            elapsed * (1.0 - done) / (done - progress_start)
        } else {
            f64::NAN
        };
        // Tasks without targets (Pendulum) have no success or distance to show.
        let reaching = window.mean_distance().map_or(String::new(), |d| {
            format!(
                "  success {:.0}%  final distance {d:.1} mm",
                100.0 * window.success_rate()
            )
        });
        let line = format!(
            "update {} | {} steps, {} episodes | {:.0} steps/s | ETA {} | return {:.0}{reaching}",
            m.update,
            m.global_step,
            m.episodes,
            m.sps,
            format_duration(eta),
            window.mean_return(),
        );
        if tty {
            eprint!("\r\x1b[2K{line}");
        } else {
            eprintln!("{line}");
        }
        if m.update.is_multiple_of(every) {
            save_all(&trainer, dir, info, &env)?;
        }
    }
    if tty {
        eprintln!();
    }
    save_all(&trainer, dir, info, &env)?;
    let plot_note = match plot_training(dir) {
        Ok(()) => format!("curves in {}", dir.join("training.png").display()),
        Err(e) => format!("no plot: {e}"),
    };
    let costs = trainer.slice_costs();
    Ok(format!(
        "{} after {} updates, {} steps, {} episodes in {}: policy in {}, checkpoint in {}, {plot_note}; env step {:.2} ms, minibatch {:.1} ms",
        if interrupted {
            "interrupted"
        } else if stopped(&trainer) && !trainer.is_done() {
            "stopped (--stop-after-updates)"
        } else {
            "done"
        },
        trainer.updates(),
        trainer.global_step(),
        trainer.episodes(),
        format_duration(trainer.wall_s()),
        dir.join("policy").display(),
        dir.join("checkpoint").display(),
        s_to_ms(costs.env_step_s),
        s_to_ms(costs.minibatch_s),
    ))
}
