//! The part of a wall the robot can reach, for the stomach environment's targets.
//!
//! A seeded sweep drives the robot as an agent could: episodes of the MDP's length from the
//! initial pose, each a chain of random waypoints (every tendon value uniform in its range
//! and the insertion uniform in its range, a new waypoint every 8 to 32 steps) approached at
//! the MDP's action scale (0.5 mm of tendon and 2 mm of insertion per step at most), with
//! contact. Random waypoints reach the workspace's edges that independent random actions,
//! which average out, never reach. A wall triangle is reachable when it lies within
//! `radius_mm` of a visited tip position (tip positions are merged on a 0.5 mm grid first).
//! With `min_episode_share` above 0 (the `stomach-deep` task), a triangle must be reached so
//! in at least that share of the sweep's episodes: the set is then an estimate of where a
//! random episode reaches with that probability, which settles as the sweep grows, where
//! the set of every triangle ever reached keeps growing at the workspace's edges.
//! Targets are then drawn area-weighted on those triangles. Where targets sit off the wall
//! (`target_inset_mm`, the `stomach-deep` task), each triangle is first moved that far along
//! its inward normal, and reachable means that the moved triangle, where the targets lie,
//! comes within `radius_mm` of a visited tip.

use super::RlError;
use crate::sim::surface::TriSurface;
use crate::sim::{Controls, World};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::{HashMap, HashSet};
use std::sync::Arc;

/// How the sweep runs.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SweepSettings {
    /// Total simulated steps.
    pub steps: usize,
    /// Steps per episode (the MDP's limit).
    pub episode_steps: usize,
    /// Seed.
    pub seed: u64,
    /// Largest tendon change per step (mm), the MDP's action scale.
    pub tendon_step_mm: f64,
    /// Largest insertion change per step (mm), the MDP's action scale.
    pub insert_step_mm: f64,
    /// Distance from a visited tip position within which a triangle counts (mm).
    pub radius_mm: f64,
    /// How far the targets sit off the wall, along its inward normal (mm; 0: on it).
    #[serde(default)]
    pub target_inset_mm: f64,
    /// The share of the sweep's episodes that must reach a triangle for it to count (0: one
    /// episode is enough).
    #[serde(default)]
    pub min_episode_share: f64,
}

impl Default for SweepSettings {
    fn default() -> Self {
        Self {
            steps: 100_000,
            episode_steps: 128,
            seed: 1,
            tendon_step_mm: 0.5,
            insert_step_mm: 2.0,
            radius_mm: 5.0,
            target_inset_mm: 0.0,
            min_episode_share: 0.0,
        }
    }
}

/// Tip positions (mm) visited by the sweep, one list per episode, in episode order whatever
/// the thread count. Steps that fail (divergence) end their episode. `progress` is called
/// with the number of episodes done.
pub fn sweep_tips(
    world: &World,
    settings: &SweepSettings,
    threads: usize,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Vec<Vec<[f64; 3]>> {
    let episodes = settings.steps.div_ceil(settings.episode_steps.max(1));
    let threads = threads.clamp(1, episodes.max(1));
    if threads == 1 {
        // In place: the browser has no threads to spawn.
        let mut world = world.clone();
        return (0..episodes)
            .map(|e| {
                let tips = sweep_episode(&mut world, settings, e as u64);
                progress(e + 1, episodes);
                tips
            })
            .collect();
    }
    let done = std::sync::atomic::AtomicUsize::new(0);
    std::thread::scope(|scope| {
        let handles: Vec<_> = (0..threads)
            .map(|t| {
                let done = &done;
                scope.spawn(move || {
                    let mut world = world.clone();
                    let mut out = Vec::new();
                    for e in (t..episodes).step_by(threads) {
                        out.push((e, sweep_episode(&mut world, settings, e as u64)));
                        let n = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
                        progress(n, episodes);
                    }
                    out
                })
            })
            .collect();
        let mut all: Vec<(usize, Vec<[f64; 3]>)> = handles
            .into_iter()
            .flat_map(|h| h.join().unwrap_or_else(|e| std::panic::resume_unwind(e)))
            .collect();
        all.sort_by_key(|(e, _)| *e);
        all.into_iter().map(|(_, tips)| tips).collect()
    })
}

fn sweep_episode(world: &mut World, s: &SweepSettings, episode: u64) -> Vec<[f64; 3]> {
    world.reset();
    let mut driver = WaypointDriver::new(
        world,
        s,
        s.seed ^ episode.wrapping_mul(0x9E37_79B9_7F4A_7C15),
    );
    let mut tips = Vec::with_capacity(s.episode_steps);
    for _ in 0..s.episode_steps {
        match world.step(&driver.next_controls()) {
            Ok(report) => tips.push(report.tip_mm),
            Err(_) => break,
        }
    }
    tips
}

/// Commands that chase random waypoints at the MDP's action scale (see the module docs).
#[derive(Clone, Debug)]
pub struct WaypointDriver {
    rng: ChaCha8Rng,
    tendon_limit_mm: f64,
    insert_range_mm: [f64; 2],
    tendon_step_mm: f64,
    insert_step_mm: f64,
    controls: Controls,
    waypoint: Controls,
    left: u32,
}

impl WaypointDriver {
    /// A driver starting from the world's current insertion with relaxed tendons.
    pub fn new(world: &World, settings: &SweepSettings, seed: u64) -> Self {
        let config = &world.model().config;
        let controls = Controls {
            tendon_mm: [0.0; 4],
            insert_mm: world.insert_mm(),
        };
        Self {
            rng: ChaCha8Rng::seed_from_u64(seed),
            tendon_limit_mm: config.tendon_limit_mm,
            insert_range_mm: config.box_pose.insert_range_mm,
            tendon_step_mm: settings.tendon_step_mm,
            insert_step_mm: settings.insert_step_mm,
            controls,
            waypoint: controls,
            left: 0,
        }
    }

    /// The next step's commands.
    pub fn next_controls(&mut self) -> Controls {
        if self.left == 0 {
            let (limit, [lo, hi]) = (self.tendon_limit_mm, self.insert_range_mm);
            self.waypoint = Controls {
                tendon_mm: [0; 4].map(|_| self.rng.random_range(-limit..=limit)),
                insert_mm: self.rng.random_range(lo..=hi),
            };
            self.left = self.rng.random_range(8..=32);
        }
        self.left -= 1;
        let (c, w) = (&mut self.controls, &self.waypoint);
        for k in 0..4 {
            c.tendon_mm[k] +=
                (w.tendon_mm[k] - c.tendon_mm[k]).clamp(-self.tendon_step_mm, self.tendon_step_mm);
        }
        c.insert_mm += (w.insert_mm - c.insert_mm).clamp(-self.insert_step_mm, self.insert_step_mm);
        *c
    }
}

/// The triangles each episode of a sweep reached (ascending), as `settings` defines
/// reaching: within `radius_mm` of a tip position after the inset.
pub fn episode_triangles(
    surface: &TriSurface,
    episodes: &[Vec<[f64; 3]>],
    settings: &SweepSettings,
) -> Vec<Vec<u32>> {
    let (radius, inset) = (settings.radius_mm, settings.target_inset_mm);
    episodes
        .iter()
        .map(|tips| triangles_near(surface, tips, radius, inset))
        .collect()
}

/// The triangles (ascending) that at least `min_episode_share` of the episodes reached,
/// given each episode's triangles, of a wall of `triangles` triangles (a share of 0: at
/// least one episode; see the module docs).
pub fn reached_by_share(
    per_episode: &[Vec<u32>],
    triangles: usize,
    min_episode_share: f64,
) -> Vec<u32> {
    let mut count = vec![0_usize; triangles];
    for reached in per_episode {
        for &t in reached {
            count[t as usize] += 1;
        }
    }
    let need = ((min_episode_share.max(0.0) * per_episode.len() as f64).ceil() as usize).max(1);
    (0..count.len())
        .filter(|&t| count[t] >= need)
        .map(|t| t as u32)
        .collect()
}

/// Indices of the triangles within `radius_mm` of any point (ascending), each triangle
/// first moved `inset_mm` along its inward normal (see [`inset_triangle`]).
pub fn triangles_near(
    surface: &TriSurface,
    points: &[[f64; 3]],
    radius_mm: f64,
    inset_mm: f64,
) -> Vec<u32> {
    let merged: HashSet<[i64; 3]> = points
        .iter()
        .map(|p| p.map(|v| (v / 0.5).round() as i64))
        .collect();
    let cell = radius_mm.max(0.5);
    let key = |p: [f64; 3]| p.map(|v| (v / cell).floor() as i64);
    let mut grid: HashMap<[i64; 3], Vec<[f64; 3]>> = HashMap::new();
    for q in &merged {
        let p = q.map(|v| v as f64 * 0.5);
        grid.entry(key(p)).or_default().push(p);
    }
    let mut near = Vec::new();
    for (t, tri) in surface.triangles.iter().enumerate() {
        let v = inset_triangle(tri.map(|i| surface.vertices_mm[i as usize]), inset_mm);
        let lo = key(
            [0, 1, 2].map(|k| v.iter().map(|p| p[k]).fold(f64::INFINITY, f64::min) - radius_mm)
        );
        let hi =
            key([0, 1, 2]
                .map(|k| v.iter().map(|p| p[k]).fold(f64::NEG_INFINITY, f64::max) + radius_mm));
        let hit = (lo[0]..=hi[0]).any(|x| {
            (lo[1]..=hi[1]).any(|y| {
                (lo[2]..=hi[2]).any(|z| {
                    grid.get(&[x, y, z]).is_some_and(|pts| {
                        pts.iter()
                            .any(|p| point_triangle_distance(*p, &v) <= radius_mm)
                    })
                })
            })
        });
        if hit {
            near.push(t as u32);
        }
    }
    near
}

/// A wall triangle moved `inset_mm` along its inward normal: the wall's normals point out
/// of the cavity (as [`TriSurface::validate`] checks), so inward is against the face's
/// winding normal. A degenerate triangle stays where it is.
pub fn inset_triangle(v: [[f64; 3]; 3], inset_mm: f64) -> [[f64; 3]; 3] {
    let n = face_normal(&v);
    let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
    if inset_mm == 0.0 || len == 0.0 {
        return v;
    }
    v.map(|p| [0, 1, 2].map(|k| p[k] - inset_mm * n[k] / len))
}

/// Distance (mm) from a point to a triangle.
pub fn point_triangle_distance(p: [f64; 3], t: &[[f64; 3]; 3]) -> f64 {
    let c = closest_point_on_triangle(p, t);
    (0..3).map(|k| (p[k] - c[k]).powi(2)).sum::<f64>().sqrt()
}

/// The point of a triangle nearest to `p` (Ericson, Real-Time Collision Detection 5.1.5).
pub fn closest_point_on_triangle(p: [f64; 3], t: &[[f64; 3]; 3]) -> [f64; 3] {
    let sub = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let at = |u: f64, v: f64| {
        let (ab, ac) = (sub(t[1], t[0]), sub(t[2], t[0]));
        [0, 1, 2].map(|k| t[0][k] + u * ab[k] + v * ac[k])
    };
    let (a, b, c) = (t[0], t[1], t[2]);
    let (ab, ac, ap) = (sub(b, a), sub(c, a), sub(p, a));
    let (d1, d2) = (dot(ab, ap), dot(ac, ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        a
    } else {
        let bp = sub(p, b);
        let (d3, d4) = (dot(ab, bp), dot(ac, bp));
        let cp = sub(p, c);
        let (d5, d6) = (dot(ab, cp), dot(ac, cp));
        let vc = d1 * d4 - d3 * d2;
        let vb = d5 * d2 - d1 * d6;
        let va = d3 * d6 - d5 * d4;
        if d3 >= 0.0 && d4 <= d3 {
            b
        } else if d6 >= 0.0 && d5 <= d6 {
            c
        } else if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
            at(d1 / (d1 - d3), 0.0)
        } else if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
            at(0.0, d2 / (d2 - d6))
        } else if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
            let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
            [0, 1, 2].map(|k| b[k] + w * (c[k] - b[k]))
        } else {
            let denom = 1.0 / (va + vb + vc);
            at(vb * denom, vc * denom)
        }
    }
}

/// Targets on part of a wall, drawn uniformly by area.
#[derive(Clone, Debug, PartialEq)]
pub struct WallTargets {
    triangles: Vec<[[f64; 3]; 3]>,
    cumulative_area: Vec<f64>,
    wall_area_mm2: f64,
}

impl WallTargets {
    /// The triangles `indices` of `surface`, each moved `inset_mm` off the wall along its
    /// inward normal (see [`inset_triangle`]; 0 keeps them on it). An empty set is an error.
    pub fn new(surface: &TriSurface, indices: &[u32], inset_mm: f64) -> Result<Arc<Self>, RlError> {
        let corners = |t: [u32; 3]| t.map(|i| surface.vertices_mm[i as usize]);
        let mut triangles = Vec::new();
        let mut cumulative_area = Vec::new();
        let mut total = 0.0;
        for &i in indices {
            let tri = surface.triangles.get(i as usize).ok_or_else(|| {
                RlError::Targets(format!("reachable triangle {i} is not in the wall"))
            })?;
            let v = inset_triangle(corners(*tri), inset_mm);
            total += triangle_area(&v);
            triangles.push(v);
            cumulative_area.push(total);
        }
        if triangles.is_empty() || total <= 0.0 {
            return Err(RlError::Targets("no part of the wall is reachable".into()));
        }
        let wall_area_mm2 = surface
            .triangles
            .iter()
            .map(|t| triangle_area(&corners(*t)))
            .sum();
        Ok(Arc::new(Self {
            triangles,
            cumulative_area,
            wall_area_mm2,
        }))
    }

    /// Reachable area (mm²).
    pub fn area_mm2(&self) -> f64 {
        self.cumulative_area.last().copied().unwrap_or(0.0)
    }

    /// Reachable share of the whole wall's area.
    pub fn share(&self) -> f64 {
        self.area_mm2() / self.wall_area_mm2
    }

    /// Number of reachable triangles.
    pub fn len(&self) -> usize {
        self.triangles.len()
    }

    /// Whether no triangle is reachable (never true for a built set).
    pub fn is_empty(&self) -> bool {
        self.triangles.is_empty()
    }

    /// A target drawn uniformly by area (mm).
    pub fn sample(&self, rng: &mut ChaCha8Rng) -> [f64; 3] {
        let a = rng.random_range(0.0..self.area_mm2());
        let i = self
            .cumulative_area
            .partition_point(|&c| c <= a)
            .min(self.triangles.len() - 1);
        let (mut u, mut v): (f64, f64) = (rng.random(), rng.random());
        if u + v > 1.0 {
            (u, v) = (1.0 - u, 1.0 - v);
        }
        let t = &self.triangles[i];
        [0, 1, 2].map(|k| t[0][k] + u * (t[1][k] - t[0][k]) + v * (t[2][k] - t[0][k]))
    }

    /// The axis-aligned bounds of the reachable triangles (mm): lowest and highest corner.
    pub fn bounds(&self) -> ([f64; 3], [f64; 3]) {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for p in self.triangles.iter().flatten() {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        (lo, hi)
    }

    /// The target nearest to `p` (mm): on the reachable wall, or as far off it as the
    /// targets are.
    pub fn nearest(&self, p: [f64; 3]) -> [f64; 3] {
        let d2 = |q: [f64; 3]| (0..3).map(|k| (p[k] - q[k]).powi(2)).sum::<f64>();
        self.triangles
            .iter()
            .map(|t| closest_point_on_triangle(p, t))
            .min_by(|a, b| d2(*a).total_cmp(&d2(*b)))
            .unwrap_or(p)
    }

    /// Whether a point is one of the targets: on a reachable (moved) triangle, within 1e-6 mm.
    pub fn contains(&self, p: [f64; 3]) -> bool {
        self.triangles
            .iter()
            .any(|t| point_triangle_distance(p, t) < 1e-6)
    }
}

impl serde::Serialize for WallTargets {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeStruct;
        let mut out = s.serialize_struct("WallTargets", 3)?;
        out.serialize_field("triangles", &self.len())?;
        out.serialize_field("area_mm2", &self.area_mm2())?;
        out.serialize_field("share_of_wall", &self.share())?;
        out.end()
    }
}

/// The winding normal (b − a) × (c − a), twice the area long.
fn face_normal(v: &[[f64; 3]; 3]) -> [f64; 3] {
    let (a, b) = (
        [0, 1, 2].map(|k| v[1][k] - v[0][k]),
        [0, 1, 2].map(|k| v[2][k] - v[0][k]),
    );
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn triangle_area(v: &[[f64; 3]; 3]) -> f64 {
    let c = face_normal(v);
    0.5 * (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn point_triangle_distance_covers_faces_edges_and_corners() {
        let t = [[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [0.0, 2.0, 0.0]];
        let cases = [
            ([0.5, 0.5, 3.0], 3.0),           // above the face
            ([-1.0, -1.0, 0.0], 2f64.sqrt()), // corner a
            ([3.0, 0.0, 0.0], 1.0),           // corner b
            ([1.0, -2.0, 0.0], 2.0),          // edge ab
            ([2.0, 2.0, 0.0], 2f64.sqrt()),   // edge bc
            ([-0.5, 1.0, 0.0], 0.5),          // edge ac
        ];
        for (p, d) in cases {
            assert!((point_triangle_distance(p, &t) - d).abs() < 1e-12, "{p:?}");
        }
    }

    #[test]
    fn wall_targets_are_drawn_by_area_on_the_chosen_triangles() {
        // Two triangles of a 1 × 1 square and one 3 × 3 triangle far away.
        let surface = TriSurface {
            vertices_mm: vec![
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [1.0, 1.0, 0.0],
                [0.0, 1.0, 0.0],
                [10.0, 0.0, 0.0],
                [13.0, 0.0, 0.0],
                [10.0, 3.0, 0.0],
            ],
            triangles: vec![[0, 1, 2], [0, 2, 3], [4, 5, 6]],
        };
        let targets = WallTargets::new(&surface, &[0, 2], 0.0).unwrap();
        assert!((targets.area_mm2() - 5.0).abs() < 1e-12);
        assert!((targets.share() - 5.0 / 5.5).abs() < 1e-12);
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let far = (0..2000)
            .map(|_| targets.sample(&mut rng))
            .inspect(|p| assert!(targets.contains(*p), "{p:?}"))
            .filter(|p| p[0] > 5.0)
            .count();
        // 4.5 of 5 mm² lie on the far triangle.
        assert!((far as f64 / 2000.0 - 0.9).abs() < 0.03, "{far}");
        assert!(!targets.contains([0.2, 0.8, 0.0]), "the unchosen triangle");
        assert_eq!(
            triangles_near(&surface, &[[0.5, 0.0, 0.5]], 0.5, 0.0),
            vec![0]
        );
        assert!(WallTargets::new(&surface, &[], 0.0).is_err());
    }

    #[test]
    fn inset_targets_sit_off_the_wall_against_its_outward_normal() {
        // One square, wound so that its normal (the wall's outward side) is +z.
        let surface = TriSurface {
            vertices_mm: vec![
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [1.0, 1.0, 0.0],
                [0.0, 1.0, 0.0],
            ],
            triangles: vec![[0, 1, 2], [0, 2, 3]],
        };
        let targets = WallTargets::new(&surface, &[0, 1], 2.0).unwrap();
        assert!(
            (targets.area_mm2() - 1.0).abs() < 1e-12,
            "moving keeps the area"
        );
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        for _ in 0..100 {
            let p = targets.sample(&mut rng);
            assert!((p[2] + 2.0).abs() < 1e-12, "{p:?}");
            assert!(targets.contains(p));
        }
        assert_eq!(targets.nearest([0.5, 0.25, 5.0]), [0.5, 0.25, -2.0]);
        // A tip 2.5 mm below the wall (on the 0.5 mm grid tips are merged on) is 0.5 mm
        // from the moved triangle (0.61 from the other), 2.5 from the wall.
        let tip = [[0.5, 0.0, -2.5]];
        assert_eq!(triangles_near(&surface, &tip, 0.51, 2.0), vec![0]);
        assert!(triangles_near(&surface, &tip, 0.51, 0.0).is_empty());
    }
}
