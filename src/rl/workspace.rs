//! The robot's free-space workspace as horizontal sections: which radii about the insertion
//! axis the tip can hold at each height. The Fig. 8 circle is a horizontal circle about the
//! axis, so a circle of radius r fits at height z when r lies in that height's section.
//!
//! The map is quasi-static. For each insertion (0 to the end of the insertion range, every
//! `insert_step_mm`) and each of two bending directions (toward one tendon; between two,
//! both pulled alike), the pull rises from 0 to the tendon limit in `pull_step_mm` steps,
//! the other tendons released (at −limit, so that they stay slack), and after each
//! increment the world is held until the tip moves less than `settle_mm` in a step. A
//! strong mass damping (`settle_damping_per_s`) makes the holds short; it leaves the
//! equilibria alone, since the forces are exact. With four tendons 90° apart, these two
//! directions bound every other: a bend between them uses both.
//!
//! Each (insertion, direction) gives a curve of tip positions as the pull rises. A section
//! at height z collects the radii at which those curves cross z (linearly between their
//! points); its range is the smallest and largest, and per direction as well. A circle of
//! radius r at height z needs r within the range of both directions there.

use super::RlError;
use super::environment::for_each_parallel;
use crate::sim::{Controls, TetMesh, World, WorldConfig};

/// How the map is made.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct WorkspaceSettings {
    /// Spacing of the insertions (mm).
    pub insert_step_mm: f64,
    /// Pull increment of the bending tendons (mm).
    pub pull_step_mm: f64,
    /// A hold ends when the tip moves less than this in one step (mm).
    pub settle_mm: f64,
    /// At most this many steps per hold.
    pub max_hold_steps: usize,
    /// Rayleigh mass damping during the map (1/s).
    pub settle_damping_per_s: f64,
    /// Spacing of the sections (mm).
    pub section_step_mm: f64,
}

impl Default for WorkspaceSettings {
    fn default() -> Self {
        Self {
            insert_step_mm: 2.0,
            pull_step_mm: 0.5,
            settle_mm: 0.005,
            max_hold_steps: 60,
            settle_damping_per_s: 30.0,
            section_step_mm: 2.0,
        }
    }
}

/// A bending direction of the map.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Direction {
    /// Toward tendon 0, the others released.
    Tendon,
    /// Between tendons 0 and 1, both pulled alike.
    Between,
}

/// One quasi-static tip position.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct WorkspacePoint {
    /// Insertion (mm).
    pub insert_mm: f64,
    /// The bending tendons' pull (mm).
    pub pull_mm: f64,
    /// Which way it bends.
    pub direction: Direction,
    /// Tip (mm).
    pub tip_mm: [f64; 3],
    /// Distance of the tip from the insertion axis (mm).
    pub radius_mm: f64,
    /// Steps the hold took (`max_hold_steps` when it had not settled).
    pub hold_steps: usize,
}

/// The radii the tip can hold at one height.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Section {
    /// Height (mm).
    pub z_mm: f64,
    /// Smallest and largest radius toward a tendon (mm); none when no curve crosses z.
    pub tendon_mm: Option<[f64; 2]>,
    /// The same between two tendons (mm).
    pub between_mm: Option<[f64; 2]>,
}

impl Section {
    /// The radii a whole circle can have at this height: within both directions' ranges.
    pub fn circle_range_mm(&self) -> Option<[f64; 2]> {
        let (a, b) = (self.tendon_mm?, self.between_mm?);
        let range = [a[0].max(b[0]), a[1].min(b[1])];
        (range[0] <= range[1]).then_some(range)
    }
}

/// The quasi-static sweep (see the module docs) of the robot `mesh` under `config`, the
/// curves shared out over `threads` threads; points ordered by direction, insertion, pull.
pub fn sweep(
    mesh: &TetMesh,
    config: &WorldConfig,
    settings: &WorkspaceSettings,
    threads: usize,
) -> Result<Vec<WorkspacePoint>, RlError> {
    let mut config = config.clone();
    config.material.rayleigh_mass_per_s = settings.settle_damping_per_s;
    let [lo, hi] = config.box_pose.insert_range_mm;
    let count = ((hi - lo) / settings.insert_step_mm).floor() as usize + 1;
    // One curve per (direction, insertion), each with the slot its points go into.
    let mut curves: Vec<(Direction, f64, Result<Vec<WorkspacePoint>, RlError>)> =
        [Direction::Tendon, Direction::Between]
            .into_iter()
            .flat_map(|d| {
                (0..count)
                    .map(move |k| (d, lo + k as f64 * settings.insert_step_mm, Ok(Vec::new())))
            })
            .collect();
    let base = World::new(config, mesh)?;
    for_each_parallel(&mut curves, threads, |(direction, insert_mm, out)| {
        *out = curve(&base, settings, *direction, *insert_mm);
    });
    let mut points = Vec::new();
    for (_, _, r) in curves {
        points.extend(r?);
    }
    Ok(points)
}

/// One curve: the pull rising from 0 at one insertion and direction.
fn curve(
    base: &World,
    settings: &WorkspaceSettings,
    direction: Direction,
    insert_mm: f64,
) -> Result<Vec<WorkspacePoint>, RlError> {
    let mut world = base.clone();
    world.reset();
    let limit = world.model().config.tendon_limit_mm;
    let pulls = (limit / settings.pull_step_mm).round() as usize;
    let mut out = Vec::with_capacity(pulls + 1);
    for k in 0..=pulls {
        let pull_mm = (k as f64 * settings.pull_step_mm).min(limit);
        let mut tendon_mm = [-limit; 4];
        tendon_mm[0] = pull_mm;
        if direction == Direction::Between {
            tendon_mm[1] = pull_mm;
        }
        let controls = Controls {
            tendon_mm,
            insert_mm,
        };
        let mut hold_steps = 0;
        let mut last = world.tip_mm();
        while hold_steps < settings.max_hold_steps {
            world.step(&controls)?;
            hold_steps += 1;
            let tip = world.tip_mm();
            let moved = (0..3)
                .map(|i| (tip[i] - last[i]).powi(2))
                .sum::<f64>()
                .sqrt();
            last = tip;
            // Insertion and tendons are rate-limited: not settled until both are reached.
            let reached = (world.insert_mm() - insert_mm).abs() < 1e-9;
            if reached && moved < settings.settle_mm {
                break;
            }
        }
        let axis = world.model().axis;
        let tip = nalgebra::Vector3::from(last);
        let radius_mm = (tip - axis * tip.dot(&axis)).norm();
        out.push(WorkspacePoint {
            insert_mm,
            pull_mm,
            direction,
            tip_mm: last,
            radius_mm,
            hold_steps,
        });
    }
    Ok(out)
}

/// The sections every `step_mm` over the heights the points span (see the module docs).
pub fn sections(points: &[WorkspacePoint], step_mm: f64) -> Vec<Section> {
    let z = |p: &WorkspacePoint| p.tip_mm[2];
    let (lo, hi) = points
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(z(p)), b.max(z(p)))
        });
    if !(lo.is_finite() && hi.is_finite()) || step_mm <= 0.0 {
        return Vec::new();
    }
    let first = (lo / step_mm).ceil() as i64;
    let last = (hi / step_mm).floor() as i64;
    (first..=last)
        .map(|k| {
            let z_mm = k as f64 * step_mm;
            Section {
                z_mm,
                tendon_mm: crossing_range(points, Direction::Tendon, z_mm),
                between_mm: crossing_range(points, Direction::Between, z_mm),
            }
        })
        .collect()
}

/// Smallest and largest radius at which a curve of `direction` crosses height `z_mm`.
fn crossing_range(points: &[WorkspacePoint], direction: Direction, z_mm: f64) -> Option<[f64; 2]> {
    let mut range: Option<[f64; 2]> = None;
    let curve_points: Vec<&WorkspacePoint> =
        points.iter().filter(|p| p.direction == direction).collect();
    for w in curve_points.windows(2) {
        let (a, b) = (w[0], w[1]);
        if a.insert_mm != b.insert_mm {
            continue; // the next curve starts
        }
        let (za, zb) = (a.tip_mm[2], b.tip_mm[2]);
        if (za - z_mm) * (zb - z_mm) > 0.0 || za == zb {
            continue;
        }
        let t = (z_mm - za) / (zb - za);
        let r = a.radius_mm + t * (b.radius_mm - a.radius_mm);
        range = Some(range.map_or([r, r], |[lo, hi]| [lo.min(r), hi.max(r)]));
    }
    range
}
