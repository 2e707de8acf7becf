//! The stomach scene of the stomach tasks, for the commands and the app: the wall (the
//! shipped generated stomach, or a user's OBJ/STL given with `--stomach PATH`), the world
//! holding the robot inside it, and the reachable wall the task draws its targets from.
//!
//! Two tasks share the wall ([`StomachTask`]): `stomach`, E_s as first built (insertion up
//! to 80 mm, targets on the wall), on which the shipped π3 and π4 were trained, and
//! `stomach-deep`, the task that can be won: insertion up to 200 mm, so the robot goes down
//! into the body of the stomach and its back end lies on the greater curvature, and targets
//! R + 1 mm off the wall along its inward normal (R the body radius), so that the distal
//! face's centre can reach a target with the body beside the wall, not in it.
//!
//! The reachable wall comes from a sweep (see [`crate::rl::reach`]) of 10^5 steps or more,
//! minutes on two cores, so it is cached beside the mesh as `<mesh>.reach.json`
//! (`<mesh>.reach-deep.json` for `stomach-deep`) and reused while the mesh, the robot's
//! configuration and the target inset are unchanged. The shipped stomach's caches ship with
//! it (see [`super::shipped`]); `endonav reach` recomputes a cache.

use super::RlError;
use super::reach::{SweepSettings, WallTargets, episode_triangles, reached_by_share, sweep_tips};
use super::shipped::STOMACH_FILES;
use crate::sim::contact::Obstacle;
use crate::sim::model::RobotModel;
use crate::sim::surface::TriSurface;
use crate::sim::{RobotGeometry, World};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The shipped stomach (`assets/stomach/stomach.obj`; see [`super::shipped`]).
pub fn shipped_obj() -> Result<&'static str, RlError> {
    super::shipped::text(STOMACH_FILES[0]).map_err(RlError::ShippedStomach)
}

/// Which stomach task a scene is for: how deep the robot may go and where the targets sit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StomachTask {
    /// `stomach`, E_s as first built: insertion 0–80 mm, which keeps the robot in the upper
    /// stomach, and targets on the wall, which the distal face's centre reaches only
    /// head-on (the shipped π3 and π4 were trained on it).
    Upper,
    /// `stomach-deep`: insertion 0–200 mm (pushed straight in, the tip meets the greater
    /// curvature at about 110 mm and slides toward the antrum, the body bending against
    /// the wall with 8–9 nodes in contact at 200 mm) and targets
    /// [`StomachTask::target_inset_mm`] off the wall.
    Deep,
}

impl StomachTask {
    /// The insertion range (mm) of the task's world.
    pub fn insert_range_mm(self) -> [f64; 2] {
        match self {
            Self::Upper => [0.0, 80.0],
            Self::Deep => [0.0, 200.0],
        }
    }

    /// How far the targets sit off the wall along its inward normal (mm): 0 for `stomach`,
    /// the default robot's radius plus 1 mm for `stomach-deep`, so that the distal face's
    /// centre can be there with the body's side 1 mm from the wall.
    pub fn target_inset_mm(self) -> f64 {
        match self {
            Self::Upper => 0.0,
            Self::Deep => RobotGeometry::default().diameter_mm / 2.0 + 1.0,
        }
    }

    /// The sweep that finds the task's reachable wall: for `stomach` 10^5 steps, every
    /// triangle any episode reached; for `stomach-deep`, whose robot goes further, 4 × 10^5
    /// steps and the triangles that at least 1 % of the episodes reached, a set that settles
    /// as the sweep grows (its growth with the sweep's length is in [`crate::rl`]).
    pub fn sweep(self) -> SweepSettings {
        SweepSettings {
            steps: match self {
                Self::Upper => 100_000,
                Self::Deep => 400_000,
            },
            target_inset_mm: self.target_inset_mm(),
            min_episode_share: match self {
                Self::Upper => 0.0,
                Self::Deep => 0.01,
            },
            ..SweepSettings::default()
        }
    }

    /// The task's `--env` name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Upper => "stomach",
            Self::Deep => "stomach-deep",
        }
    }

    fn cache_suffix(self) -> &'static str {
        match self {
            Self::Upper => ".reach.json",
            Self::Deep => ".reach-deep.json",
        }
    }

    /// The shipped stomach's reachable-wall cache for this task.
    pub fn shipped_reach(self) -> Result<&'static str, RlError> {
        super::shipped::text(self.shipped_files()[1]).map_err(RlError::ShippedStomach)
    }

    /// The shipped wall and this task's reachable-wall cache, by their paths under
    /// `assets/` (what the page fetches before it opens the scene).
    pub fn shipped_files(self) -> [&'static str; 2] {
        let reach = match self {
            Self::Upper => STOMACH_FILES[1],
            Self::Deep => super::shipped::STOMACH_DEEP_REACH,
        };
        [STOMACH_FILES[0], reach]
    }
}
/// Where the shipped stomach lives in the repository.
pub const SHIPPED_PATH: &str = "assets/stomach/stomach.obj";

/// A `<mesh>.reach.json` file.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct ReachCache {
    /// Format tag.
    pub format: String,
    /// Hash of the wall's vertices and triangles and of the world configuration.
    pub fingerprint: String,
    /// How the sweep ran.
    pub sweep: SweepSettings,
    /// The reachable share of the wall's area from the first 1/8, 1/4, 1/2 and all of the
    /// sweep's episodes: how much a longer sweep would still add.
    #[serde(default)]
    pub coverage: Vec<Coverage>,
    /// Tip positions the sweep visited.
    pub visited_tips: usize,
    /// Reachable share of the wall's area.
    pub share_of_wall: f64,
    /// Reachable triangle indices, ascending.
    pub triangles: Vec<u32>,
}

/// The reachable share of the wall from the first `steps` tip positions of a sweep.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Coverage {
    /// Tip positions (steps that were taken) of the sweep's prefix.
    pub steps: usize,
    /// Reachable share of the wall's area from that prefix.
    pub share_of_wall: f64,
    /// The share that any one of the prefix's episodes reached (the `stomach` task's rule):
    /// beside `share_of_wall`, it shows what the 1 % threshold of `stomach-deep` settles.
    #[serde(default)]
    pub any_visit_share: f64,
}

const REACH_FORMAT: &str = "endonav-reach-1";

/// The stomach scene: the robot's world with the wall, and the reachable wall.
pub struct StomachScene {
    /// The world with the wall set.
    pub world: World,
    /// Targets on the reachable wall.
    pub targets: Arc<WallTargets>,
    /// Where the wall came from (for messages and run files).
    pub source: String,
}

/// Reads and validates a wall: the shipped one when `path` is `None`.
pub fn load_wall(path: Option<&Path>) -> Result<Arc<Obstacle>, RlError> {
    let (surface, name) = match path {
        Some(p) => (
            TriSurface::read(p).map_err(|e| RlError::Wall {
                wall: "--stomach".into(),
                reason: e.to_string(),
            })?,
            p.display().to_string(),
        ),
        None => (
            TriSurface::from_obj_str(shipped_obj()?)
                .map_err(|e| RlError::ShippedStomach(e.to_string()))?,
            SHIPPED_PATH.to_string(),
        ),
    };
    let wall = Obstacle::new(surface).map_err(|e| RlError::Wall {
        wall: name,
        reason: e.to_string(),
    })?;
    Ok(Arc::new(wall))
}

/// The default robot inside the wall with the task's insertion range; fails when the robot
/// cannot enter it.
pub fn world_in(wall: Arc<Obstacle>, name: &str, task: StomachTask) -> Result<World, RlError> {
    let mesh = RobotGeometry::default()
        .build()
        .map_err(RlError::DefaultMesh)?;
    let mut config = crate::sim::WorldConfig::default();
    config.box_pose.insert_range_mm = task.insert_range_mm();
    let mut world = World::new(config, &mesh)?;
    world.set_obstacle(Some(wall)).map_err(|e| RlError::Wall {
        wall: name.to_string(),
        reason: e.to_string(),
    })?;
    Ok(world)
}

/// The scene of `task` for `--stomach PATH` (or the shipped stomach), computing and
/// caching the reachable wall when no valid cache exists.
pub fn scene(path: Option<&Path>, task: StomachTask) -> Result<StomachScene, RlError> {
    let wall = load_wall(path)?;
    let source = path.map_or(SHIPPED_PATH.to_string(), |p| p.display().to_string());
    let world = world_in(wall.clone(), &source, task)?;
    let settings = task.sweep();
    let fingerprint = fingerprint(wall.surface(), world.model());
    let cached = match path {
        None => Some(task.shipped_reach()?.to_string()),
        Some(p) => std::fs::read_to_string(cache_path(p, task)).ok(),
    }
    .and_then(|text| serde_json::from_str::<ReachCache>(&text).ok())
    .filter(|c| {
        c.format == REACH_FORMAT
            && c.fingerprint == fingerprint
            && c.sweep.target_inset_mm == settings.target_inset_mm
            && c.sweep.min_episode_share == settings.min_episode_share
    });
    let cache = match cached {
        Some(c) => c,
        None => {
            let cache = compute(&world, &settings, 0)?;
            if let Some(p) = path {
                let out = cache_path(p, task);
                match write_cache(&out, &cache) {
                    Ok(()) => eprintln!("reachable wall cached in {}", out.display()),
                    Err(e) => eprintln!("warning: reachable wall not cached: {e}"),
                }
            }
            cache
        }
    };
    let targets = WallTargets::new(wall.surface(), &cache.triangles, settings.target_inset_mm)
        .map_err(|e| RlError::Wall {
            wall: source.clone(),
            reason: e.to_string(),
        })?;
    Ok(StomachScene {
        world,
        targets,
        source,
    })
}

/// Runs the reachability sweep (progress on stderr) and returns the cache to store.
pub fn compute(
    world: &World,
    settings: &SweepSettings,
    threads: usize,
) -> Result<ReachCache, RlError> {
    let wall = world
        .obstacle()
        .ok_or_else(|| RlError::Settings("the sweep needs a wall".into()))?
        .clone();
    let threads = super::environment::thread_count(threads);
    eprintln!(
        "sweeping the reachable wall: {} steps on {threads} threads",
        settings.steps
    );
    let progress = |done: usize, total: usize| {
        if done.is_multiple_of(50) || done == total {
            eprint!("\r  {done}/{total} episodes");
            if done == total {
                eprintln!();
            }
        }
    };
    let episodes = sweep_tips(world, settings, threads, &progress);
    let share = |triangles: &[u32]| {
        WallTargets::new(wall.surface(), triangles, settings.target_inset_mm)
            .map_or(0.0, |t| t.share())
    };
    let per_episode = episode_triangles(wall.surface(), &episodes, settings);
    let walls = wall.surface().triangles.len();
    let reachable = |prefix: &[Vec<u32>], min_share: f64| {
        let mut triangles = reached_by_share(prefix, walls, min_share);
        triangles.retain(|&t| body_fits(&wall, t, settings.target_inset_mm));
        triangles
    };
    let triangles = reachable(&per_episode, settings.min_episode_share);
    if triangles.is_empty() {
        return Err(RlError::Settings(format!(
            "no wall triangle came within {} mm of the tip in a {}-step sweep; sweep longer (endonav reach --steps N)",
            settings.radius_mm, settings.steps
        )));
    }
    let whole_share = share(&triangles);
    let coverage = [8, 4, 2, 1]
        .map(|d| episodes.len().div_ceil(d))
        .into_iter()
        .map(|n| Coverage {
            steps: episodes[..n].iter().map(Vec::len).sum(),
            // The whole sweep's set is `triangles`: filtering the wall again costs seconds.
            share_of_wall: if n == episodes.len() {
                whole_share
            } else {
                share(&reachable(&per_episode[..n], settings.min_episode_share))
            },
            any_visit_share: share(&reachable(&per_episode[..n], 0.0)),
        })
        .collect();
    Ok(ReachCache {
        format: REACH_FORMAT.into(),
        fingerprint: fingerprint(wall.surface(), world.model()),
        sweep: *settings,
        coverage,
        visited_tips: episodes.iter().map(Vec::len).sum(),
        share_of_wall: whole_share,
        triangles,
    })
}

/// Whether the robot's body fits around the target centre of triangle `t` moved `inset_mm`
/// off the wall (R + 1 mm): that point is at least R = `inset_mm` − 1 mm from every part of
/// the wall. In a fold, where the wall turns on itself within a body's width, the moved
/// point comes close to the wall opposite and the face's centre cannot get there.
fn body_fits(wall: &Obstacle, t: u32, inset_mm: f64) -> bool {
    if inset_mm <= 0.0 {
        return true;
    }
    let surface = wall.surface();
    let corners = surface.triangles[t as usize].map(|i| surface.vertices_mm[i as usize]);
    let moved = super::reach::inset_triangle(corners, inset_mm);
    let centre = [0, 1, 2].map(|k| (moved[0][k] + moved[1][k] + moved[2][k]) / 3.0);
    wall.clearance(centre).gap_mm >= inset_mm - 1.0
}

/// `<mesh>.reach.json` (`<mesh>.reach-deep.json` for `stomach-deep`).
pub fn cache_path(mesh: &Path, task: StomachTask) -> PathBuf {
    let mut name = mesh.as_os_str().to_owned();
    name.push(task.cache_suffix());
    PathBuf::from(name)
}

/// Writes a cache atomically.
pub fn write_cache(path: &Path, cache: &ReachCache) -> Result<(), RlError> {
    let text = serde_json::to_string(cache).map_err(|e| RlError::Training(e.to_string()))?;
    Ok(crate::util::write_atomically(path, text)?)
}

/// FNV-1a over the wall's numbers, the world configuration and the robot's model (its rest
/// nodes and its elements' nodes and quadrature points), so that a cache made with another
/// robot or another element is not taken for this one's. Indices are hashed as `u64` and
/// rest nodes to the nanometre, so that the browser (32-bit `usize`, its own `libm`) reads
/// the same fingerprint as the desktop.
pub fn fingerprint(surface: &TriSurface, model: &RobotModel) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |bytes: &[u8]| {
        for b in bytes {
            h = (h ^ u64::from(*b)).wrapping_mul(0x0100_0000_01b3);
        }
    };
    for v in &surface.vertices_mm {
        for c in v {
            eat(&c.to_le_bytes());
        }
    }
    for t in &surface.triangles {
        for i in t {
            eat(&i.to_le_bytes());
        }
    }
    eat(serde_json::to_string(&model.config)
        .unwrap_or_default()
        .as_bytes());
    for x in &model.rest {
        for c in x.iter() {
            eat(&((c * 1e9).round() as i64).to_le_bytes());
        }
    }
    for cell in &model.cells {
        for n in &cell.nodes {
            eat(&(*n as u64).to_le_bytes());
        }
        eat(&(cell.points.len() as u64).to_le_bytes());
    }
    format!("{h:016x}")
}
