//! `endonav bench`: wall time of one control step of the default robot in free space under
//! a seeded random sequence of tendon and axial increments at the RL action scale
//! (0.5 mm of tendon and 2 mm of insertion per step at most), single thread.

use super::CliError;
use crate::sim::{Controls, RobotGeometry, World, WorldConfig};
use rand::{Rng, SeedableRng};
use std::time::Instant;

/// Largest tendon increment per step in the benchmark (mm), the RL action scale.
pub const TENDON_STEP_MM: f64 = 0.5;
/// Largest insertion increment per step in the benchmark (mm), the RL action scale.
pub const INSERT_STEP_MM: f64 = 2.0;

/// Runs the benchmark and returns what to print.
pub fn run(json: bool, steps: usize, seed: u64) -> Result<String, CliError> {
    let mesh = RobotGeometry::default()
        .build()
        .map_err(|e| CliError::run(e.to_string()))?;
    let mut world =
        World::new(WorldConfig::default(), &mesh).map_err(|e| CliError::run(e.to_string()))?;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let limit = world.model().config.tendon_limit_mm;
    let [lo, hi] = world.model().config.box_pose.insert_range_mm;
    let mut controls = Controls {
        tendon_mm: [0.0; 4],
        insert_mm: world.insert_mm(),
    };
    let mut step =
        |world: &mut World, rng: &mut rand_chacha::ChaCha8Rng| -> Result<f64, CliError> {
            for t in &mut controls.tendon_mm {
                *t = (*t + rng.random_range(-1.0..=1.0) * TENDON_STEP_MM).clamp(-limit, limit);
            }
            controls.insert_mm =
                (controls.insert_mm + rng.random_range(-1.0..=1.0) * INSERT_STEP_MM).clamp(lo, hi);
            let t0 = Instant::now();
            world
                .step(&controls)
                .map_err(|e| CliError::run(e.to_string()))?;
            Ok(t0.elapsed().as_secs_f64() * 1e3)
        };
    for _ in 0..50 {
        step(&mut world, &mut rng)?;
    }
    let mut times = (0..steps.max(10))
        .map(|_| step(&mut world, &mut rng))
        .collect::<Result<Vec<_>, _>>()?;
    times.sort_by(f64::total_cmp);
    let median = times[times.len() / 2];
    let p95 = times[(times.len() * 95 / 100).min(times.len() - 1)];
    let (nodes, tets) = (world.model().rest.len(), world.model().elements.len());
    if json {
        let v = serde_json::json!({
            "step_ms_median": median, "step_ms_p95": p95, "steps_per_s": 1e3 / median,
            "nodes": nodes, "tets": tets, "steps": times.len(), "threads": 1, "seed": seed,
        });
        return Ok(v.to_string());
    }
    Ok(format!(
        "endonav bench: default robot ({nodes} nodes, {tets} tets), free space, {} random steps, 1 thread\n\
         step median {median:.3} ms, p95 {p95:.3} ms, {:.0} steps/s",
        times.len(),
        1e3 / median
    ))
}
