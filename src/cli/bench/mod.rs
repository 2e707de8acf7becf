//! `endonav bench`: wall time of one control step of the default robot in free space under
//! a seeded random sequence of tendon and axial increments at the RL action scale
//! (0.5 mm of tendon and 2 mm of insertion per step at most), single thread, with the
//! medians of the step's phases ([`crate::sim::StepPhases`]: assembly, factorization,
//! constraint solve, rotations; `assembly_ms`, `factor_ms`, `solve_ms`, `rotations_ms` in
//! the JSON) and the share of steps split because a point turned fast
//! ([`crate::sim::MAX_TURN_RAD`]; `split_step_share`).
//! `--scene stomach` (and `stomach-deep`, whose robot goes 200 mm in) compares free space and
//! the stomach under the reachability sweep's
//! waypoint commands, which press the robot on the wall; `--scene floor` (`floor.rs`) the
//! robot pressed along a floor, tens of contacts at once, against free space. `--soak N`
//! (`soak.rs`) runs N random and extreme steps in the stomach and counts what went wrong.
//! The contact scenes report the unsure contact solves (`ContactUnsure`).

mod floor;
mod soak;

use super::CliError;
use crate::rl::reach::{SweepSettings, WaypointDriver};
use crate::rl::stomach_scene::{SHIPPED_PATH, StomachTask, load_wall, world_in};
use crate::rl::tasks::{Task, nav_env};
use crate::rl::{Budget, PpoConfig, Trainer};
use crate::sim::contact::ContactUnsure;
use crate::sim::{Controls, MAX_TURN_RAD, RobotGeometry, StepPhases, World, WorldConfig};
use crate::util::median;
use crate::util::stats::quantile;
use crate::util::units::s_to_ms;
use rand::{Rng, SeedableRng};
use std::time::Instant;

/// Options of `endonav bench`.
#[derive(Debug, Clone, clap::Args)]
pub struct BenchArgs {
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
    /// Timed steps (after 50 warm-up steps).
    #[arg(long, default_value_t = 500)]
    pub steps: usize,
    /// Seed of the random command sequence.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Also time the PPO trainer's smallest slices (one update, about 10 s).
    #[arg(long)]
    pub trainer: bool,
    /// free (default), stomach, stomach-deep or floor: contact against free space under the
    /// same commands.
    #[arg(long)]
    pub scene: Option<String>,
    /// Instead of timing, N random and extreme steps in the stomach, with a JSON summary
    /// of the errors, non-finite states, step times and unsure contact solves.
    #[arg(long, value_name = "N")]
    pub soak: Option<usize>,
    /// Time the free scene with the experimental implicit stress stiffness
    /// (`WorldConfig::implicit_stress`).
    #[arg(long)]
    pub implicit_stress: bool,
}

/// Largest tendon increment per step in the benchmark (mm), the RL action scale.
pub const TENDON_STEP_MM: f64 = 0.5;
/// Largest insertion increment per step in the benchmark (mm), the RL action scale.
pub const INSERT_STEP_MM: f64 = 2.0;

/// Median cost (ms) of the trainer's smallest slices on free-cylinder, one thread, over
/// one whole update driven slice by slice as the app drives it: (environment step,
/// minibatch update).
fn trainer_slices(seed: u64) -> Result<(f64, f64), CliError> {
    let env = nav_env(Task::FreeCylinder, 3.0, None)?;
    let config = PpoConfig {
        threads: 1,
        ..PpoConfig::default()
    };
    let envs = vec![env; config.num_envs];
    let mut trainer = Trainer::new(envs, config, seed, Budget::default())?;
    let (mut env_ms, mut mb_ms) = (Vec::new(), Vec::new());
    loop {
        let collecting = trainer.is_collecting();
        let t0 = Instant::now();
        let done = trainer.step_slice().is_some();
        let ms = s_to_ms(t0.elapsed().as_secs_f64());
        if collecting {
            env_ms.push(ms)
        } else {
            mb_ms.push(ms)
        }
        if done {
            break;
        }
    }
    Ok((median(&env_ms), median(&mb_ms)))
}

/// What `waypoint_steps` measured: step times (ms) of the two worlds, the stomach's contact
/// count per step, and its unsure contact solves.
type Waypoints = ([Vec<f64>; 2], Vec<usize>, Unsure);

/// Step times (ms) of a world in free space and one in the stomach driven by the same
/// random waypoints of the reachability sweep, in episodes of 128 steps from the initial
/// pose, interleaved step by step so that both see the same machine load; the stomach's
/// contact count per step, and its unsure contact solves.
fn waypoint_steps(
    mut worlds: [&mut World; 2],
    steps: usize,
    seed: u64,
) -> Result<Waypoints, CliError> {
    let settings = SweepSettings::default();
    let (mut times, mut contacts) = ([Vec::new(), Vec::new()], Vec::new());
    let mut unsure = Unsure::default();
    let mut episode = 0u64;
    while contacts.len() < steps {
        for w in worlds.iter_mut() {
            w.reset();
        }
        let mut drivers = [0, 1].map(|k| WaypointDriver::new(worlds[k], &settings, seed ^ episode));
        episode += 1;
        for _ in 0..settings.episode_steps.min(steps - contacts.len()) {
            for (k, world) in worlds.iter_mut().enumerate() {
                let controls = drivers[k].next_controls();
                let t0 = Instant::now();
                let report = world.step(&controls)?;
                times[k].push(s_to_ms(t0.elapsed().as_secs_f64()));
                if k == 1 {
                    contacts.push(report.contact.count);
                    unsure.add(&report.contact.unsure);
                }
            }
        }
    }
    Ok((times, contacts, unsure))
}

/// Unsure contact solves over a run: the steps with any, and the counts summed.
#[derive(Clone, Copy, Debug, Default)]
struct Unsure {
    steps: u32,
    counts: ContactUnsure,
}

impl Unsure {
    fn add(&mut self, step: &ContactUnsure) {
        self.steps += u32::from(step.any());
        self.counts.add(step);
    }

    fn text(&self) -> String {
        let c = &self.counts;
        format!(
            "unsure steps {}: capped rounds {}, capped LCP solves {}, over-penetration {}, deepest unresolved {:.4} mm",
            self.steps, c.capped_rounds, c.lcp_capped, c.over_penetration, c.unresolved_mm
        )
    }
}

/// `bench --scene stomach` (or `stomach-deep`): the same waypoint commands in free space and
/// in the stomach, with the task's insertion range in both.
fn stomach_bench(
    json: bool,
    steps: usize,
    seed: u64,
    task: StomachTask,
) -> Result<String, CliError> {
    let wall = load_wall(None)?;
    let mut inside = world_in(wall, SHIPPED_PATH, task)?;
    let mut free = inside.clone();
    free.set_obstacle(None)?;
    let steps = steps.max(128);
    let ([free_ms, stomach_ms], counts, unsure) =
        waypoint_steps([&mut free, &mut inside], steps, seed)?;
    let touching: Vec<f64> = stomach_ms
        .iter()
        .zip(&counts)
        .filter(|(_, c)| **c > 0)
        .map(|(t, _)| *t)
        .collect();
    let free_median = median(&free_ms);
    let stomach_median = median(&stomach_ms);
    let (free_p99, stomach_p99) = (quantile(&free_ms, 0.99), quantile(&stomach_ms, 0.99));
    let contacts_median = median(&counts.iter().map(|&c| c as f64).collect::<Vec<_>>());
    let touching_median = median(&touching);
    let share = touching.len() as f64 / counts.len() as f64;
    let max_contacts = counts.iter().copied().max().unwrap_or(0);
    if json {
        return Ok(serde_json::json!({
            "scene": task.name(), "steps": steps, "seed": seed, "threads": 1,
            "free_step_ms_median": free_median, "stomach_step_ms_median": stomach_median,
            "ratio": stomach_median / free_median,
            "free_step_ms_p99": free_p99, "stomach_step_ms_p99": stomach_p99,
            "p99_ratio": stomach_p99 / free_p99,
            "contacts_median": contacts_median, "contacts_max": max_contacts,
            "steps_with_contact": share, "contact_step_ms_median": touching_median,
            "unsure_steps": unsure.steps, "unsure": unsure.counts,
        })
        .to_string());
    }
    Ok(format!(
        "endonav bench --scene {}: {steps} steps of random waypoints (episodes of 128 from the initial pose), 1 thread, interleaved\n\
         free space: step median {free_median:.3} ms, p99 {free_p99:.3} ms\n\
         stomach:    step median {stomach_median:.3} ms ({:.2}× free), p99 {stomach_p99:.3} ms ({:.2}× free), contacts_median {contacts_median}, max {max_contacts}\n\
         steps with contact: {:.0} %, their median {touching_median:.3} ms ({:.2}× free)\n\
         {}",
        task.name(),
        stomach_median / free_median,
        stomach_p99 / free_p99,
        100.0 * share,
        touching_median / free_median,
        unsure.text()
    ))
}

/// Runs the benchmark and returns what to print.
pub fn run(args: &BenchArgs) -> Result<String, CliError> {
    let BenchArgs {
        json,
        steps,
        seed,
        trainer,
        ..
    } = *args;
    if args.implicit_stress && (args.soak.is_some() || args.scene.is_some()) {
        return Err(CliError::input(
            "--implicit-stress times the free scene only; it takes no --scene or --soak",
        ));
    }
    match (args.soak, args.scene.as_deref()) {
        (Some(0), _) => return Err(CliError::input("--soak must be at least 1 step")),
        (Some(_), Some(_)) => {
            return Err(CliError::input(
                "--soak runs in the shipped stomach; it takes no --scene",
            ));
        }
        (Some(n), None) => return soak::soak(n, seed),
        (None, None | Some("free")) => {}
        (None, Some("stomach")) => return stomach_bench(json, steps, seed, StomachTask::Upper),
        (None, Some("stomach-deep")) => {
            return stomach_bench(json, steps, seed, StomachTask::Deep);
        }
        (None, Some("floor")) => return floor::floor_bench(json, steps, seed),
        (None, Some(other)) => {
            return Err(CliError::input(format!(
                "--scene: unknown scene '{other}' (expected free, stomach, stomach-deep or floor)"
            )));
        }
    }
    let mesh = RobotGeometry::default()
        .build()
        .map_err(|e| CliError::run(e.to_string()))?;
    let config = WorldConfig {
        implicit_stress: args.implicit_stress,
        ..WorldConfig::default()
    };
    let mut world = World::new(config, &mesh)?;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let limit = world.model().config.tendon_limit_mm;
    let [lo, hi] = world.model().config.box_pose.insert_range_mm;
    let mut controls = Controls {
        tendon_mm: [0.0; 4],
        insert_mm: world.insert_mm(),
    };
    let mut step = |world: &mut World,
                    rng: &mut rand_chacha::ChaCha8Rng|
     -> Result<(f64, StepPhases), CliError> {
        for t in &mut controls.tendon_mm {
            *t = (*t + rng.random_range(-1.0..=1.0) * TENDON_STEP_MM).clamp(-limit, limit);
        }
        controls.insert_mm =
            (controls.insert_mm + rng.random_range(-1.0..=1.0) * INSERT_STEP_MM).clamp(lo, hi);
        let t0 = Instant::now();
        world.step(&controls)?;
        Ok((
            s_to_ms(t0.elapsed().as_secs_f64()),
            world.last_step_phases(),
        ))
    };
    for _ in 0..50 {
        step(&mut world, &mut rng)?;
    }
    let (times, phases): (Vec<f64>, Vec<StepPhases>) = (0..steps.max(10))
        .map(|_| step(&mut world, &mut rng))
        .collect::<Result<Vec<_>, _>>()?
        .into_iter()
        .unzip();
    let phase = |f: fn(&StepPhases) -> f64| median(&phases.iter().map(f).collect::<Vec<_>>());
    let split = [
        ("assembly_ms", phase(|p| p.assembly_ms)),
        ("factor_ms", phase(|p| p.factor_ms)),
        ("solve_ms", phase(|p| p.solve_ms)),
        ("rotations_ms", phase(|p| p.rotations_ms)),
    ];
    let configured = world.model().config.substeps;
    let split_share =
        phases.iter().filter(|p| p.substeps > configured).count() as f64 / phases.len() as f64;
    let median = median(&times);
    let p95 = quantile(&times, 0.95);
    let (nodes, tets) = (world.model().rest.len(), world.model().elements.len());
    let slices = if trainer {
        Some(trainer_slices(seed)?)
    } else {
        None
    };
    if json {
        let mut v = serde_json::json!({
            "step_ms_median": median, "step_ms_p95": p95, "steps_per_s": 1e3 / median,
            "nodes": nodes, "tets": tets, "steps": times.len(), "threads": 1, "seed": seed,
            "split_step_share": split_share,
        });
        for (name, ms) in split {
            v[name] = ms.into();
        }
        if let Some((env_ms, mb_ms)) = slices {
            v["trainer_env_step_ms_median"] = env_ms.into();
            v["trainer_minibatch_ms_median"] = mb_ms.into();
        }
        return Ok(v.to_string());
    }
    let mut text = format!(
        "endonav bench: default robot ({nodes} nodes, {tets} tets), free space, {} random steps, 1 thread\n\
         step median {median:.3} ms, p95 {p95:.3} ms, {:.0} steps/s, {:.1} % of steps split (a point turned over {MAX_TURN_RAD} rad)\n\
         medians of its phases: {}",
        times.len(),
        1e3 / median,
        100.0 * split_share,
        split
            .map(|(name, ms)| format!("{} {ms:.3} ms", name.trim_end_matches("_ms")))
            .join(", ")
    );
    if let Some((env_ms, mb_ms)) = slices {
        text.push_str(&format!(
            "\ntrainer slices (one update on free-cylinder, 1 thread): environment step {env_ms:.2} ms, minibatch of 512 {mb_ms:.1} ms (medians)"
        ));
    }
    Ok(text)
}
