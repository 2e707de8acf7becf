//! `endonav bench --scene floor`: the robot pressed along a floor, tens of simultaneous
//! contacts, against the same robot in free space under the same commands.
//!
//! The box axis is horizontal (+x) and a floor lies 1 mm under the straight robot: gravity
//! sags the cantilever onto it, so, inserted fully (200 mm free), it lies along the floor
//! from about 85 mm out of the box to its tip (57 contacts at rest). After it has settled,
//! both worlds take the same seeded random walk of the sideways tendons (1 and 3, which
//! bend it along the floor; 0 and 2 would lift it) and the insertion at the RL action scale,
//! interleaved step by step so that both see the
//! same machine load. The requirement the contact path must meet: a floor step's median
//! within 2× and its p99 within 5× of the free-space step's.

use super::{INSERT_STEP_MM, TENDON_STEP_MM};
use crate::cli::CliError;
use crate::sim::contact::{ContactUnsure, Obstacle};
use crate::sim::surface::TriSurface;
use crate::sim::{Controls, RobotGeometry, World, WorldConfig};
use crate::util::median;
use crate::util::stats::quantile;
use crate::util::units::{m_to_mm, s_to_ms};
use rand::{Rng, SeedableRng};
use std::sync::Arc;
use std::time::Instant;

/// Steps before the timing, to insert the robot fully and let it settle onto the floor.
const SETTLE_STEPS: usize = 60;
/// Gap (mm) between the straight robot's underside and the floor.
const FLOOR_GAP_MM: f64 = 1.0;
/// Largest floor step median over the free-space step median.
const MEDIAN_LIMIT: f64 = 2.0;
/// Largest floor step p99 over the free-space step p99.
const P99_LIMIT: f64 = 5.0;

/// An axis-aligned closed box cavity (mm) with outward normals.
fn room(min: [f64; 3], max: [f64; 3]) -> TriSurface {
    let vertices_mm = (0..8)
        .map(|k| [0, 1, 2].map(|a| if k >> a & 1 == 1 { max[a] } else { min[a] }))
        .collect();
    // Faces as corner quads (bit 0 = x, 1 = y, 2 = z), counter-clockwise seen from outside.
    let quads: [[u32; 4]; 6] = [
        [0, 4, 6, 2],
        [1, 3, 7, 5],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 2, 3, 1],
        [4, 5, 7, 6],
    ];
    let triangles = quads
        .iter()
        .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
        .collect();
    TriSurface {
        vertices_mm,
        triangles,
    }
}

/// The horizontal robot over its floor, and the same robot in free space.
fn floor_worlds() -> Result<(World, World), CliError> {
    let mut config = WorldConfig::default();
    config.box_pose.axis = [1.0, 0.0, 0.0];
    config.box_pose.tendon0_dir = [0.0, 0.0, 1.0];
    let mesh = RobotGeometry::default()
        .build()
        .map_err(|e| CliError::run(e.to_string()))?;
    let free = World::new(config, &mesh)?;
    let radius_mm = m_to_mm(free.model().radius_m);
    let floor_z = -radius_mm - FLOOR_GAP_MM;
    let wall = Obstacle::new(room([-50.0, -150.0, floor_z], [400.0, 150.0, 100.0]))
        .map_err(|e| CliError::run(format!("the floor scene: {e}")))?;
    let mut floor = free.clone();
    floor.set_obstacle(Some(Arc::new(wall)))?;
    Ok((free, floor))
}

/// What the two worlds did: step times (ms), the floor's contact counts per step, and its
/// unsure counts.
struct Timed {
    free_ms: Vec<f64>,
    floor_ms: Vec<f64>,
    contacts: Vec<usize>,
    unsure_steps: u32,
    unsure: ContactUnsure,
}

/// Settles both worlds, then steps them through the same random walk.
fn run_walk(worlds: [&mut World; 2], steps: usize, seed: u64) -> Result<Timed, CliError> {
    let [free, floor] = worlds;
    let config = &free.model().config;
    let limit = config.tendon_limit_mm;
    let [lo, hi] = config.box_pose.insert_range_mm;
    let rest = Controls {
        tendon_mm: [0.0; 4],
        insert_mm: hi,
    };
    for _ in 0..SETTLE_STEPS {
        free.step(&rest)?;
        floor.step(&rest)?;
    }
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut controls = rest;
    let mut timed = Timed {
        free_ms: Vec::with_capacity(steps),
        floor_ms: Vec::with_capacity(steps),
        contacts: Vec::with_capacity(steps),
        unsure_steps: 0,
        unsure: ContactUnsure::default(),
    };
    for _ in 0..steps {
        for k in [1, 3] {
            let t = &mut controls.tendon_mm[k];
            *t = (*t + rng.random_range(-1.0..=1.0) * TENDON_STEP_MM).clamp(-limit, limit);
        }
        controls.insert_mm =
            (controls.insert_mm + rng.random_range(-1.0..=1.0) * INSERT_STEP_MM).clamp(lo, hi);
        let t0 = Instant::now();
        free.step(&controls)?;
        timed.free_ms.push(s_to_ms(t0.elapsed().as_secs_f64()));
        let t0 = Instant::now();
        let report = floor.step(&controls)?;
        timed.floor_ms.push(s_to_ms(t0.elapsed().as_secs_f64()));
        timed.contacts.push(report.contact.count);
        timed.unsure_steps += u32::from(report.contact.unsure.any());
        timed.unsure.add(&report.contact.unsure);
    }
    Ok(timed)
}

/// `bench --scene floor` (see the module docs).
pub(super) fn floor_bench(json: bool, steps: usize, seed: u64) -> Result<String, CliError> {
    let (mut free, mut floor) = floor_worlds()?;
    let t = run_walk([&mut free, &mut floor], steps.max(10), seed)?;
    let (free_med, floor_med) = (median(&t.free_ms), median(&t.floor_ms));
    let (free_p99, floor_p99) = (quantile(&t.free_ms, 0.99), quantile(&t.floor_ms, 0.99));
    let (median_ratio, p99_ratio) = (floor_med / free_med, floor_p99 / free_p99);
    let counts: Vec<f64> = t.contacts.iter().map(|&c| c as f64).collect();
    let contacts_median = median(&counts);
    let contacts_min = t.contacts.iter().copied().min().unwrap_or(0);
    let contacts_max = t.contacts.iter().copied().max().unwrap_or(0);
    let meets = median_ratio <= MEDIAN_LIMIT && p99_ratio <= P99_LIMIT;
    if json {
        return Ok(serde_json::json!({
            "scene": "floor", "steps": t.floor_ms.len(), "seed": seed, "threads": 1,
            "free_step_ms_median": free_med, "free_step_ms_p99": free_p99,
            "floor_step_ms_median": floor_med, "floor_step_ms_p99": floor_p99,
            "median_ratio": median_ratio, "p99_ratio": p99_ratio,
            "median_limit": MEDIAN_LIMIT, "p99_limit": P99_LIMIT, "meets_requirement": meets,
            "contacts_median": contacts_median, "contacts_min": contacts_min,
            "contacts_max": contacts_max,
            "unsure_steps": t.unsure_steps, "unsure": t.unsure,
        })
        .to_string());
    }
    let verdict = if meets { "meets" } else { "FAILS" };
    Ok(format!(
        "endonav bench --scene floor: {} random steps along a floor after {SETTLE_STEPS} settling steps, 1 thread, interleaved\n\
         free space: step median {free_med:.3} ms, p99 {free_p99:.3} ms\n\
         floor:      step median {floor_med:.3} ms ({median_ratio:.2}× free), p99 {floor_p99:.3} ms ({p99_ratio:.2}× free): {verdict} median ≤ {MEDIAN_LIMIT}×, p99 ≤ {P99_LIMIT}×\n\
         contacts per step: median {contacts_median}, min {contacts_min}, max {contacts_max}\n\
         unsure steps {}: capped rounds {}, capped LCP solves {}, over-penetration {}, deepest unresolved {:.4} mm",
        t.floor_ms.len(),
        t.unsure_steps,
        t.unsure.capped_rounds,
        t.unsure.lcp_capped,
        t.unsure.over_penetration,
        t.unsure.unresolved_mm
    ))
}
