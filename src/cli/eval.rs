//! `endonav eval`: the deterministic policy on N fresh targets, the same targets at every
//! noise level; success-versus-tolerance table (Fig. 6a) and final-distance densities
//! (Fig. 6b) as CSV, PNG and JSON.
//!
//! Each tolerance is its own set of episodes, ending when the tip comes within it, on the
//! same targets and noise draws (`rl::evaluate` says why one run to the smallest gives
//! them all); the final distances, steps and wall loads are those of the episodes ending
//! at `--tolerance-mm` (the training tolerance). Targets are drawn from the task's region
//! with `--seed` (a stream the trainer never uses). Episodes run in parallel on every core
//! (or `--threads N`), one environment per thread; results do not depend on the thread
//! count.

use super::CliError;
use super::charts;
use crate::rl::evaluate::{EpisodeOutcome, drive_to_target};
use crate::rl::recording::{self, Recorder};
use crate::rl::tasks::{Task, nav_env, parse_tolerance};
use crate::rl::{NavEnv, Policy};
use crate::sim::contact::ContactUnsure;
use crate::util::{median, write_atomically};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

/// Options of `endonav eval`.
#[derive(Clone, Debug, clap::Args)]
pub struct EvalArgs {
    /// Policy folder (as written by train, or one in assets/policies).
    #[arg(long)]
    pub policy: PathBuf,
    /// Task (default: the one the policy was trained on).
    #[arg(long, value_parser = Task::parse)]
    pub env: Option<Task>,
    /// Number of fresh targets (the same at every noise level).
    #[arg(long, default_value_t = 100)]
    pub targets: usize,
    /// Seed of the targets and the noise.
    #[arg(long, default_value_t = 2024)]
    pub seed: u64,
    /// Maximum action disturbance in percent, comma-separated.
    #[arg(long, default_value = "0,15,30,45,60", allow_hyphen_values = true)]
    pub noise: String,
    /// Success tolerances in mm, comma-separated.
    #[arg(long, default_value = "1,2,3,5,10,20", allow_hyphen_values = true)]
    pub tolerances: String,
    /// Tolerance whose episodes give the final distances, steps and wall loads, mm (default:
    /// the policy's training tolerance); success is counted for each of --tolerances.
    #[arg(long = "tolerance-mm", value_parser = parse_tolerance, allow_hyphen_values = true)]
    pub tolerance_mm: Option<f64>,
    /// Steps the tip must stay inside a tolerance after entering it for the episode to
    /// succeed there (0: the paper's, the first step inside ends it); default: the
    /// policy's training `settle_steps`.
    #[arg(long = "settle-steps", allow_hyphen_values = true)]
    pub settle_steps: Option<u32>,
    /// Folder for eval.json, CSV tables and PNG plots.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
    /// Worker threads (0: every core); the results do not depend on it.
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Stomach wall for --env stomach or stomach-deep: an OBJ or STL in mm, world frame, normals out of
    /// the cavity (default: the shipped assets/stomach/stomach.obj).
    #[arg(long)]
    pub stomach: Option<PathBuf>,
    /// Write a recording of every episode into this folder (`noise-N-target-I.json`;
    /// `endonav replay` replays one).
    #[arg(long)]
    pub record: Option<PathBuf>,
}

/// Where and how `--record` writes the episodes' recordings.
struct RecordTo<'a> {
    dir: &'a Path,
    task: Task,
    stomach: Option<&'a Path>,
    policy: String,
}

/// Parses "a,b,c" into non-negative numbers, keeping the text of each.
pub fn parse_list(s: &str) -> Result<Vec<(String, f64)>, String> {
    let mut out = Vec::new();
    for item in s.split(',').map(str::trim) {
        let v = super::parse_finite(item)?;
        if v < 0.0 {
            return Err(format!("'{item}' is negative"));
        }
        out.push((item.to_string(), v));
    }
    if out.is_empty() {
        return Err("empty list".into());
    }
    Ok(out)
}

/// The targets of an evaluation: `n` draws from the region with `seed`.
pub fn eval_targets(env: &NavEnv, n: usize, seed: u64) -> Vec<[f64; 3]> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0xE7A1_0000);
    (0..n).map(|_| env.region().sample(&mut rng)).collect()
}

/// Runs every (noise, target) episode on `threads` threads (0: every core), each to `env`'s tolerance, reported at
/// `report_mm` (see [`drive_to_target`]).
fn run_all(
    env: &NavEnv,
    policy: &Policy,
    targets: &[[f64; 3]],
    (noise, seed): (&[(String, f64)], u64),
    report_mm: f64,
    (threads, quiet): (usize, bool),
    record: Option<&RecordTo<'_>>,
) -> Result<Vec<Vec<EpisodeOutcome>>, CliError> {
    let jobs: Vec<(usize, usize)> = (0..noise.len())
        .flat_map(|k| (0..targets.len()).map(move |i| (k, i)))
        .collect();
    let next = AtomicUsize::new(0);
    let threads = crate::rl::environment::thread_count(threads).min(jobs.len().max(1));
    let mut results: Vec<Option<EpisodeOutcome>> = vec![None; jobs.len()];
    std::thread::scope(|scope| {
        let handles: Vec<_> = (0..threads)
            .map(|_| {
                scope.spawn(|| -> Result<_, CliError> {
                    let mut env = env.clone();
                    let policy = policy.clone();
                    let mut done = Vec::new();
                    loop {
                        let j = next.fetch_add(1, Ordering::SeqCst);
                        if j >= jobs.len() {
                            return Ok(done);
                        }
                        let (k, i) = jobs[j];
                        env.reset(0);
                        env.set_target(targets[i]);
                        let noise_seed =
                            seed ^ ((k as u64) << 40) ^ (i as u64).wrapping_mul(0x9E37_79B9);
                        let mut recorder = record.map(|r| {
                            Recorder::start(
                                "eval",
                                r.task,
                                r.stomach,
                                &env,
                                0,
                                Some(r.policy.clone()),
                            )
                        });
                        let outcome = drive_to_target(
                            &mut env,
                            &policy,
                            noise[k].1,
                            noise_seed,
                            report_mm,
                            recorder.as_mut(),
                        );
                        if let (Some(r), Some(rec)) = (record, recorder) {
                            let name = format!("noise-{}-target-{i:05}.json", noise[k].0);
                            recording::save(&r.dir.join(name), &rec.finish())?;
                        }
                        done.push((j, outcome));
                        if !quiet && (j + 1).is_multiple_of(100) {
                            eprint!("\r{} of {} episodes", j + 1, jobs.len());
                        }
                    }
                })
            })
            .collect();
        for h in handles {
            for (j, outcome) in h.join().expect("evaluation thread")? {
                results[j] = Some(outcome);
            }
        }
        Ok::<(), CliError>(())
    })?;
    if !quiet {
        eprintln!();
    }
    let mut out = vec![Vec::with_capacity(targets.len()); noise.len()];
    for ((k, _), r) in jobs.iter().zip(results) {
        out[*k].push(r.expect("every episode ran"));
    }
    Ok(out)
}

/// Medians and extremes over episodes of the wall load (N, mm), and the unsure contact
/// solves summed over them (`unsure_steps`: steps with any; then sub-step counts by kind).
fn wall_load_json(results: &[EpisodeOutcome]) -> serde_json::Value {
    let of = |f: fn(&EpisodeOutcome) -> f64| results.iter().map(f).collect::<Vec<_>>();
    let max = |v: Vec<f64>| v.into_iter().fold(0.0, f64::max);
    let mut unsure = ContactUnsure::default();
    for r in results {
        unsure.add(&r.wall.unsure);
    }
    let unsure_steps: u64 = results.iter().map(|r| u64::from(r.wall.unsure_steps)).sum();
    serde_json::json!({
        "unsure_steps": unsure_steps,
        "unsure": unsure,
        "median_mean_total_n": median(&of(|r| r.wall.mean_total_n)),
        "median_peak_total_n": median(&of(|r| r.wall.peak_total_n)),
        "median_peak_contact_n": median(&of(|r| r.wall.peak_contact_n)),
        "max_peak_contact_n": max(of(|r| r.wall.peak_contact_n)),
        "median_touching_share": median(&of(|r| r.wall.touching_share)),
        "max_penetration_mm": max(of(|r| r.wall.max_penetration_mm)),
    })
}

/// Runs `endonav eval`.
pub fn run(args: &EvalArgs) -> Result<String, CliError> {
    let noise = parse_list(&args.noise).map_err(|e| CliError::input(format!("--noise: {e}")))?;
    let tolerances =
        parse_list(&args.tolerances).map_err(|e| CliError::input(format!("--tolerances: {e}")))?;
    if let Some((t, _)) = noise.iter().find(|(_, v)| *v > 100.0) {
        return Err(CliError::input(format!("--noise: {t}% is above 100%")));
    }
    let policy = Policy::load(&args.policy)?;
    let task = match args.env {
        Some(t) => t,
        None => Task::parse(&policy.meta.task)
            .map_err(|e| CliError::input(format!("the policy's task: {e}; give --env")))?,
    };
    if task == Task::Pendulum {
        return Err(CliError::input(
            "eval measures target reaching; pendulum has no targets (its training return is in metrics.csv)",
        ));
    }
    policy
        .check_task(task)
        .map_err(|e| CliError::input(format!("--policy {}: {e}", args.policy.display())))?;
    if args.targets == 0 {
        return Err(CliError::input("--targets must be at least 1"));
    }
    let tolerance_mm = args
        .tolerance_mm
        .or(policy.meta.tolerance_mm)
        .or(task.default_tolerance_mm())
        .unwrap_or(3.0);
    // Every tolerance is its own set of episodes; run to the smallest, they are all one run
    // (see `rl::evaluate`).
    let smallest = tolerances
        .iter()
        .map(|(_, t)| *t)
        .fold(tolerance_mm, f64::min);
    let settle_steps = args.settle_steps.unwrap_or(policy.meta.ppo.settle_steps);
    let env = nav_env(task, smallest, args.stomach.as_deref())?.with_shaping(0.0, settle_steps);
    let targets = eval_targets(&env, args.targets, args.seed);
    if let Some(dir) = &args.record {
        super::create_out_dir(dir)?;
    }
    let record = args.record.as_deref().map(|dir| RecordTo {
        dir,
        task,
        stomach: args.stomach.as_deref(),
        policy: args.policy.display().to_string(),
    });
    let start = std::time::Instant::now();
    let outcomes = run_all(
        &env,
        &policy,
        &targets,
        (&noise, args.seed),
        tolerance_mm,
        (args.threads, args.json),
        record.as_ref(),
    )?;
    let wall_s = start.elapsed().as_secs_f64();

    let mut noise_json = serde_json::Map::new();
    let mut table_rows = Vec::new();
    let mut densities = Vec::new();
    let mut steps_total = 0u64;
    for ((noise_text, noise), results) in noise.iter().zip(&outcomes) {
        let n = results.len() as f64;
        let mut by_tol = serde_json::Map::new();
        for (tol_text, tol) in &tolerances {
            let rate = results.iter().filter(|r| r.success_at(*tol)).count() as f64 / n;
            by_tol.insert(tol_text.clone(), serde_json::json!(rate));
            table_rows.push(format!("{noise},{tol},{rate}"));
        }
        let finals: Vec<f64> = results.iter().map(|r| r.final_distance_mm).collect();
        // Steps simulated: the episodes run to the smallest tolerance.
        steps_total += results
            .iter()
            .map(|r| r.distances_mm.len() as u64)
            .sum::<u64>();
        let errors = results.iter().filter(|r| r.error.is_some()).count();
        let mut entry = serde_json::json!({
            "success_rate_by_tolerance": by_tol,
            "median_final_distance_mm": median(&finals),
            "mean_steps": results.iter().map(|r| f64::from(r.steps)).sum::<f64>() / n,
            "sim_errors": errors,
        });
        if env.world().obstacle().is_some() {
            entry["wall_load"] = wall_load_json(results);
        }
        noise_json.insert(noise_text.clone(), entry);
        densities.push((noise_text.clone(), finals));
    }
    let report = serde_json::json!({
        "policy": args.policy.display().to_string(),
        "env": task.name(),
        "region": env.region(),
        "tolerance_mm": tolerance_mm,
        "episodes_end_at": "each tolerance",
        "settle_steps": settle_steps,
        "seed": args.seed,
        "targets": args.targets,
        "noise": noise_json,
        "episode_steps": steps_total,
        "wall_s": wall_s,
    });
    if let Some(dir) = &args.out {
        write_outputs(dir, &report, &table_rows, &densities)?;
    }
    if args.json {
        return Ok(report.to_string());
    }
    Ok(summary(
        &report,
        args,
        &noise,
        &tolerances,
        &outcomes,
        steps_total,
        wall_s,
    ))
}

fn write_outputs(
    dir: &Path,
    report: &serde_json::Value,
    table_rows: &[String],
    densities: &[(String, Vec<f64>)],
) -> Result<(), CliError> {
    super::create_out_dir(dir)?;
    write_atomically(
        &dir.join("eval.json"),
        serde_json::to_string_pretty(report).unwrap_or_default() + "\n",
    )?;
    write_atomically(
        &dir.join("success_vs_tolerance.csv"),
        format!(
            "noise_percent,tolerance_mm,success_rate\n{}\n",
            table_rows.join("\n")
        ),
    )?;
    let mut csv = String::from("noise_percent,target,final_distance_mm\n");
    for (noise, finals) in densities {
        for (i, d) in finals.iter().enumerate() {
            csv.push_str(&format!("{noise},{i},{d}\n"));
        }
    }
    write_atomically(&dir.join("final_distance.csv"), &csv)?;
    plot_eval(dir)
}

/// Draws `success_vs_tolerance.png` and `final_distance_density.png` in an eval folder
/// from its CSV files (`endonav plot --eval DIR` redraws them).
pub fn plot_eval(dir: &Path) -> Result<(), CliError> {
    let read = |name: &str| {
        let path = dir.join(name);
        std::fs::read_to_string(&path)
            .map_err(|e| CliError::input(format!("{}: {e}", path.display())))
    };
    // Rows "noise,x,y" grouped by noise in file order.
    let grouped = |text: &str| -> Vec<(String, Vec<(f64, f64)>)> {
        let mut out: Vec<(String, Vec<(f64, f64)>)> = Vec::new();
        for line in text.lines().skip(1) {
            let f: Vec<&str> = line.split(',').collect();
            if f.len() != 3 {
                continue;
            }
            let (x, y) = (
                f[1].parse().unwrap_or(f64::NAN),
                f[2].parse().unwrap_or(f64::NAN),
            );
            match out.last_mut() {
                Some((n, v)) if n == f[0] => v.push((x, y)),
                _ => out.push((f[0].to_string(), vec![(x, y)])),
            }
        }
        out
    };
    let curves: Vec<(String, Vec<(f64, f64)>)> = grouped(&read("success_vs_tolerance.csv")?)
        .into_iter()
        .map(|(n, v)| (format!("noise {n}%"), v))
        .collect();
    charts::lines(
        &curves,
        "tolerance (mm)",
        "success rate",
        Some((0.0, 1.02)),
        true,
        &dir.join("success_vs_tolerance.png"),
    )?;
    let finals = grouped(&read("final_distance.csv")?);
    // The x range covers the bulk (1.5 × the 99th percentile), not a single outlier.
    let mut all: Vec<f64> = finals
        .iter()
        .flat_map(|(_, v)| v.iter().map(|p| p.1))
        .filter(|d| d.is_finite())
        .collect();
    all.sort_by(f64::total_cmp);
    let p99 = all.get(all.len() * 99 / 100).copied().unwrap_or(1.0);
    let x_max = (1.5 * p99).clamp(1.0, 100.0);
    let dens: Vec<(String, Vec<(f64, f64)>)> = finals
        .iter()
        .map(|(n, v)| {
            let d: Vec<f64> = v.iter().map(|p| p.1).filter(|x| x.is_finite()).collect();
            (format!("noise {n}%"), charts::density(&d, x_max, 300))
        })
        .collect();
    charts::lines(
        &dens,
        "final distance (mm)",
        "density",
        None,
        false,
        &dir.join("final_distance_density.png"),
    )
}

fn summary(
    report: &serde_json::Value,
    args: &EvalArgs,
    noise: &[(String, f64)],
    tolerances: &[(String, f64)],
    outcomes: &[Vec<EpisodeOutcome>],
    steps_total: u64,
    wall_s: f64,
) -> String {
    let mut s = format!(
        "{} targets on {} (episodes end at each tolerance{}; final distances at {} mm), {} episode steps in {:.0} s ({:.0} steps/s)\nsuccess rate by tolerance (mm):\n{:>8}",
        args.targets,
        report["env"].as_str().unwrap_or(""),
        match report["settle_steps"].as_u64() {
            Some(k) if k > 0 => format!(
                ", once the tip has stayed inside {k} more step{}",
                if k == 1 { "" } else { "s" }
            ),
            _ => String::new(),
        },
        report["tolerance_mm"],
        steps_total,
        wall_s,
        steps_total as f64 / wall_s.max(1e-9),
        "noise",
    );
    for (t, _) in tolerances {
        s.push_str(&format!("{t:>7}"));
    }
    s.push_str("   median final (mm)\n");
    for ((noise_text, _), results) in noise.iter().zip(outcomes) {
        s.push_str(&format!("{:>7}%", noise_text));
        for (_, tol) in tolerances {
            let rate =
                results.iter().filter(|r| r.success_at(*tol)).count() as f64 / results.len() as f64;
            s.push_str(&format!("{:>7.3}", rate));
        }
        let finals: Vec<f64> = results.iter().map(|r| r.final_distance_mm).collect();
        s.push_str(&format!("   {:.2}\n", median(&finals)));
    }
    if let Some(dir) = &args.out {
        s.push_str(&format!("wrote {}", dir.display()));
    }
    s.trim_end().to_string()
}
