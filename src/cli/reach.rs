//! `endonav reach`: sweeps the robot inside a stomach wall and writes the reachable-wall
//! cache `<mesh>.reach.json` that the E_s task draws its targets from.

use super::CliError;
use crate::rl::reach::SweepSettings;
use crate::rl::stomach_scene::{cache_path, compute, load_wall, world_in, write_cache};
use std::path::PathBuf;

/// Options of `endonav reach`.
#[derive(Clone, Debug, clap::Args)]
pub struct ReachArgs {
    /// Stomach wall (OBJ or STL, mm).
    #[arg(long, default_value = "assets/stomach/stomach.obj")]
    pub stomach: PathBuf,
    /// Simulated steps of the sweep.
    #[arg(long, default_value_t = 100_000)]
    pub steps: usize,
    /// Seed of the sweep.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Threads (0: all cores).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
}

/// `endonav reach`: sweeps and writes `<mesh>.reach.json`.
pub fn run(args: &ReachArgs) -> Result<String, CliError> {
    if args.steps == 0 {
        return Err(CliError::input("--steps must be at least 1"));
    }
    let mesh = args.stomach.as_path();
    let wall = load_wall(Some(mesh))?;
    let world = world_in(wall, &mesh.display().to_string())?;
    let settings = SweepSettings {
        steps: args.steps,
        seed: args.seed,
        ..SweepSettings::default()
    };
    let start = std::time::Instant::now();
    let cache = compute(&world, &settings, args.threads)?;
    let out = cache_path(mesh);
    write_cache(&out, &cache)?;
    Ok(format!(
        "wrote {}: {} of {} triangles reachable ({:.1} % of the wall's area) from {} tip positions, {:.0} s",
        out.display(),
        cache.triangles.len(),
        world.obstacle().map_or(0, |w| w.surface().triangles.len()),
        100.0 * cache.share_of_wall,
        cache.visited_tips,
        start.elapsed().as_secs_f64()
    ))
}
