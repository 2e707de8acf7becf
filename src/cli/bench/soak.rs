//! `endonav bench --soak N`: N seeded random and extreme steps with contact in the shipped
//! stomach, checking that the simulator never fails silently.
//!
//! The commands are absolute targets the world approaches at its rate limits: most steps
//! jitter the current targets, and now and then an extreme event replaces them (a full
//! ±7 mm flip of a tendon pair, the insertion's end at the fastest rate, a reversal of
//! everything, or uniform random targets). Episodes restart from the initial pose every
//! 64–512 steps, and after any error.
//!
//! What it counts: steps and episodes; errors by reason (digits masked, so that reasons
//! group), each checked to be a truncation that kept the world's last good state; states
//! with a non-finite number; the wall time per step (median, p99, max: a hang would show);
//! and the unsure contact solves. It prints one JSON object, and exits non-zero when an
//! error changed the state or a state held a non-finite number.

use crate::cli::CliError;
use crate::rl::stomach_scene::{SHIPPED_PATH, StomachTask, load_wall, world_in};
use crate::sim::contact::ContactUnsure;
use crate::sim::{Controls, SimError, StepReport, World};
use crate::util::median;
use crate::util::stats::quantile;
use crate::util::units::s_to_ms;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::BTreeMap;
use std::time::Instant;

/// Chance per step of an extreme event.
const EVENT_CHANCE: f64 = 0.15;
/// Largest jitter of a tendon target per step (mm).
const JITTER_MM: f64 = 0.5;

/// Random and extreme command targets (see the module docs).
struct Commands {
    rng: ChaCha8Rng,
    controls: Controls,
    limit: f64,
    range: [f64; 2],
}

impl Commands {
    /// Next step's targets.
    fn next(&mut self) -> Controls {
        let (limit, [lo, hi]) = (self.limit, self.range);
        let c = &mut self.controls;
        let rng = &mut self.rng;
        if rng.random_bool(EVENT_CHANCE) {
            match rng.random_range(0..4) {
                0 => {
                    // A full flip of an antagonistic pair (tendons k and k + 2).
                    let k = rng.random_range(0..2);
                    let sign = if c.tendon_mm[k] > 0.0 { -1.0 } else { 1.0 };
                    c.tendon_mm[k] = sign * limit;
                    c.tendon_mm[k + 2] = -sign * limit;
                }
                1 => {
                    c.insert_mm = if c.insert_mm > 0.5 * (lo + hi) {
                        lo
                    } else {
                        hi
                    }
                }
                2 => {
                    c.tendon_mm = c.tendon_mm.map(|t| -t);
                    c.insert_mm = lo + hi - c.insert_mm;
                }
                _ => {
                    c.tendon_mm = [0; 4].map(|_| rng.random_range(-limit..=limit));
                    c.insert_mm = rng.random_range(lo..=hi);
                }
            }
        } else {
            for t in &mut c.tendon_mm {
                *t = (*t + rng.random_range(-JITTER_MM..=JITTER_MM)).clamp(-limit, limit);
            }
        }
        *c
    }
}

/// What the soak saw.
#[derive(Default)]
struct Tally {
    episodes: u64,
    errors: BTreeMap<String, u64>,
    errors_state_changed: u64,
    not_finite_states: u64,
    step_ms: Vec<f64>,
    steps_with_contact: u64,
    max_contacts: usize,
    max_penetration_mm: f64,
    unsure_steps: u64,
    unsure: ContactUnsure,
}

/// The reason of an error with its digits masked, so that reasons group.
fn reason_group(e: &SimError) -> String {
    let text = match e {
        SimError::Diverged { reason, .. } => reason.clone(),
        other => format!("not a divergence: {other}"),
    };
    text.chars()
        .map(|c| if c.is_ascii_digit() { '#' } else { c })
        .collect()
}

/// Whether every number of the world's state and of its report is finite.
fn all_finite(world: &World, report: &StepReport) -> bool {
    let vectors = world.positions().iter().chain(world.velocities());
    let contact = [
        report.contact.total_force_n,
        report.contact.max_penetration_mm,
    ];
    let mut numbers = report
        .tip_mm
        .iter()
        .chain(&report.tendon_tension_n)
        .chain(&contact);
    vectors.flat_map(|v| v.iter()).all(|x| x.is_finite()) && numbers.all(|x| x.is_finite())
}

impl Tally {
    /// Counts one successful step.
    fn ok(&mut self, world: &World, report: &StepReport) {
        let c = &report.contact;
        self.not_finite_states += u64::from(!all_finite(world, report));
        self.steps_with_contact += u64::from(c.count > 0);
        self.max_contacts = self.max_contacts.max(c.count);
        self.max_penetration_mm = self.max_penetration_mm.max(c.max_penetration_mm);
        self.unsure_steps += u64::from(c.unsure.any());
        self.unsure.add(&c.unsure);
    }

    /// Counts one error, checking that the world kept its state from before the step.
    fn error(&mut self, e: &SimError, world: &World, before: &(Vec<f64>, u64)) {
        *self.errors.entry(reason_group(e)).or_default() += 1;
        self.errors_state_changed += u64::from(fingerprint(world) != *before);
    }
}

/// The world's positions, velocities and step count, to tell whether an error changed them.
fn fingerprint(world: &World) -> (Vec<f64>, u64) {
    let numbers = world.positions().iter().chain(world.velocities());
    let values = numbers.flat_map(|v| v.iter().copied()).collect();
    (values, world.steps())
}

/// `bench --soak N` (see the module docs).
pub(super) fn soak(steps: usize, seed: u64) -> Result<String, CliError> {
    let mut world = world_in(load_wall(None)?, SHIPPED_PATH, StomachTask::Upper)?;
    let config = &world.model().config;
    let mut commands = Commands {
        rng: ChaCha8Rng::seed_from_u64(seed),
        controls: Controls::default(),
        limit: config.tendon_limit_mm,
        range: config.box_pose.insert_range_mm,
    };
    let mut episode_rng = ChaCha8Rng::seed_from_u64(seed ^ 0x50a6);
    let mut tally = Tally::default();
    let mut left_in_episode = 0;
    let start = Instant::now();
    for _ in 0..steps {
        if left_in_episode == 0 {
            world.reset();
            commands.controls = Controls::default();
            tally.episodes += 1;
            left_in_episode = episode_rng.random_range(64..=512);
        }
        left_in_episode -= 1;
        let controls = commands.next();
        let before = fingerprint(&world);
        let t0 = Instant::now();
        let outcome = world.step(&controls);
        tally.step_ms.push(s_to_ms(t0.elapsed().as_secs_f64()));
        match outcome {
            Ok(report) => tally.ok(&world, &report),
            Err(e) => {
                tally.error(&e, &world, &before);
                left_in_episode = 0;
            }
        }
    }
    let json = summary(&tally, steps, seed, start.elapsed().as_secs_f64());
    if tally.errors_state_changed > 0 || tally.not_finite_states > 0 {
        return Err(CliError::run(format!("the soak failed its checks: {json}")));
    }
    Ok(json.to_string())
}

/// The JSON summary.
fn summary(t: &Tally, steps: usize, seed: u64, wall_s: f64) -> serde_json::Value {
    let errors: u64 = t.errors.values().sum();
    serde_json::json!({
        "soak": "stomach", "steps": steps, "seed": seed, "episodes": t.episodes,
        "wall_s": wall_s, "threads": 1,
        "errors": errors, "errors_by_reason": t.errors,
        "errors_state_changed": t.errors_state_changed,
        "not_finite_states": t.not_finite_states,
        "step_ms": {
            "median": median(&t.step_ms), "p99": quantile(&t.step_ms, 0.99),
            "max": t.step_ms.iter().copied().fold(0.0, f64::max),
        },
        "steps_with_contact": t.steps_with_contact, "max_contacts": t.max_contacts,
        "max_penetration_mm": t.max_penetration_mm,
        "unsure_steps": t.unsure_steps, "unsure": t.unsure,
    })
}
