//! `endonav reach`: sweeps the robot inside a stomach wall and writes the reachable-wall
//! cache (`<mesh>.reach.json`, or `<mesh>.reach-deep.json` for `--env stomach-deep`) that
//! the stomach tasks draw their targets from, with the reachable share of the wall from the
//! sweep's first 1/8, 1/4, 1/2 and all of its episodes, so that a user sees whether a longer
//! sweep would still find wall (`--plot` draws that curve).

use super::CliError;
use crate::rl::Task;
use crate::rl::stomach_scene::{cache_path, compute, load_wall, world_in, write_cache};
use std::path::PathBuf;

/// Options of `endonav reach`.
#[derive(Clone, Debug, clap::Args)]
pub struct ReachArgs {
    /// Stomach wall (OBJ or STL, mm).
    #[arg(long, default_value = "assets/stomach/stomach.obj")]
    pub stomach: PathBuf,
    /// The stomach task: stomach (insertion to 80 mm, targets on the wall) or stomach-deep
    /// (insertion to 200 mm, targets the body's radius plus 1 mm off the wall).
    #[arg(long, default_value = "stomach", value_parser = Task::parse)]
    pub env: Task,
    /// Simulated steps of the sweep (default: the task's, 100 000 for stomach and 400 000
    /// for stomach-deep).
    #[arg(long)]
    pub steps: Option<usize>,
    /// Seed of the sweep.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Threads (0: all cores).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Also draw the reachable share against the sweep's length to this PNG.
    #[arg(long)]
    pub plot: Option<PathBuf>,
}

/// `endonav reach`: sweeps and writes the cache.
pub fn run(args: &ReachArgs) -> Result<String, CliError> {
    let task = args.env.stomach_task().ok_or_else(|| {
        CliError::input(format!(
            "--env {} has no wall: reach sweeps stomach or stomach-deep",
            args.env.name()
        ))
    })?;
    if args.steps == Some(0) {
        return Err(CliError::input("--steps must be at least 1"));
    }
    let mesh = args.stomach.as_path();
    let wall = load_wall(Some(mesh))?;
    let world = world_in(wall, &mesh.display().to_string(), task)?;
    let defaults = task.sweep();
    let settings = crate::rl::reach::SweepSettings {
        steps: args.steps.unwrap_or(defaults.steps),
        seed: args.seed,
        ..defaults
    };
    let start = std::time::Instant::now();
    let cache = compute(&world, &settings, args.threads)?;
    let out = cache_path(mesh, task);
    write_cache(&out, &cache)?;
    let curve: Vec<(f64, f64)> = cache
        .coverage
        .iter()
        .map(|c| (c.steps as f64, 100.0 * c.share_of_wall))
        .collect();
    let any_visit: Vec<(f64, f64)> = cache
        .coverage
        .iter()
        .map(|c| (c.steps as f64, 100.0 * c.any_visit_share))
        .collect();
    if let Some(png) = &args.plot {
        let top = any_visit.iter().map(|p| p.1).fold(0.0, f64::max);
        let mut series = vec![("reached in any episode".to_string(), any_visit)];
        if settings.min_episode_share > 0.0 {
            let label = format!(
                "reached in at least {} % of the episodes (the targets)",
                100.0 * settings.min_episode_share
            );
            series.insert(0, (label, curve.clone()));
        }
        super::charts::lines(
            &series,
            &format!("sweep length (steps), {}, seed {}", task.name(), args.seed),
            "reachable share of the wall (%)",
            Some((0.0, (1.2 * top).max(1.0))),
            true,
            png,
        )?;
    }
    let growth = match curve.as_slice() {
        [.., (_, half), (_, all)] if *half > 0.0 => {
            format!(
                ", {:+.2} % of the area in the second half",
                100.0 * (all / half - 1.0)
            )
        }
        _ => String::new(),
    };
    let shares: Vec<String> = curve
        .iter()
        .map(|(n, s)| format!("{n:.0} steps {s:.2} %"))
        .collect();
    Ok(format!(
        "wrote {}: {} of {} triangles reachable ({:.1} % of the wall's area) from {} tip positions, {:.0} s\ncoverage: {}{growth}",
        out.display(),
        cache.triangles.len(),
        world.obstacle().map_or(0, |w| w.surface().triangles.len()),
        100.0 * cache.share_of_wall,
        cache.visited_tips,
        start.elapsed().as_secs_f64(),
        shares.join(", "),
    ))
}
