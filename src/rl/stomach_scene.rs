//! The stomach scene of the E_s task, for the commands and the app: the wall (the shipped generated stomach, or a user's
//! OBJ/STL given with `--stomach PATH`), the world holding the robot inside it, and the
//! reachable wall that E_s draws its targets from.
//!
//! The reachable wall comes from a sweep (see [`crate::rl::reach`]) of 10^5 steps, a few
//! minutes on two cores, so it is cached beside the mesh as `<mesh>.reach.json` and reused
//! while the mesh, the robot's configuration and the sweep settings are unchanged. The
//! shipped stomach's cache ships with it (see [`super::shipped`]); `endonav reach` recomputes a cache.

use super::RlError;
use super::reach::{SweepSettings, WallTargets, sweep_tips, triangles_near};
use super::shipped::STOMACH_FILES;
use crate::sim::World;
use crate::sim::contact::Obstacle;
use crate::sim::model::RobotModel;
use crate::sim::surface::TriSurface;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The shipped stomach (`assets/stomach/stomach.obj`; see [`super::shipped`]).
pub fn shipped_obj() -> Result<&'static str, RlError> {
    super::shipped::text(STOMACH_FILES[0]).map_err(RlError::ShippedStomach)
}

/// Its reachable-wall cache (`assets/stomach/stomach.obj.reach.json`).
pub fn shipped_reach() -> Result<&'static str, RlError> {
    super::shipped::text(STOMACH_FILES[1]).map_err(RlError::ShippedStomach)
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
    /// Tip positions the sweep visited.
    pub visited_tips: usize,
    /// Reachable share of the wall's area.
    pub share_of_wall: f64,
    /// Reachable triangle indices, ascending.
    pub triangles: Vec<u32>,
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

/// The default robot inside the wall; fails when the robot cannot enter it.
pub fn world_in(wall: Arc<Obstacle>, name: &str) -> Result<World, RlError> {
    let mut world = super::env::default_world()?;
    world.set_obstacle(Some(wall)).map_err(|e| RlError::Wall {
        wall: name.to_string(),
        reason: e.to_string(),
    })?;
    Ok(world)
}

/// The scene for `--stomach PATH` (or the shipped stomach), computing and caching the
/// reachable wall when no valid cache exists.
pub fn scene(path: Option<&Path>) -> Result<StomachScene, RlError> {
    let wall = load_wall(path)?;
    let source = path.map_or(SHIPPED_PATH.to_string(), |p| p.display().to_string());
    let world = world_in(wall.clone(), &source)?;
    let settings = SweepSettings::default();
    let fingerprint = fingerprint(wall.surface(), world.model());
    let cached = match path {
        None => Some(shipped_reach()?.to_string()),
        Some(p) => std::fs::read_to_string(cache_path(p)).ok(),
    }
    .and_then(|text| serde_json::from_str::<ReachCache>(&text).ok())
    .filter(|c| c.format == REACH_FORMAT && c.fingerprint == fingerprint);
    let cache = match cached {
        Some(c) => c,
        None => {
            let cache = compute(&world, &settings, 0)?;
            if let Some(p) = path {
                match write_cache(&cache_path(p), &cache) {
                    Ok(()) => eprintln!("reachable wall cached in {}", cache_path(p).display()),
                    Err(e) => eprintln!("warning: reachable wall not cached: {e}"),
                }
            }
            cache
        }
    };
    let targets =
        WallTargets::new(wall.surface(), &cache.triangles).map_err(|e| RlError::Wall {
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
    let tips = sweep_tips(world, settings, threads, &progress);
    let triangles = triangles_near(wall.surface(), &tips, settings.radius_mm);
    let share = WallTargets::new(wall.surface(), &triangles)
        .map_err(|_| {
            RlError::Settings(format!(
                "no wall triangle came within {} mm of the tip in a {}-step sweep; sweep longer (endonav reach --steps N)",
                settings.radius_mm, settings.steps
            ))
        })?
        .share();
    Ok(ReachCache {
        format: REACH_FORMAT.into(),
        fingerprint: fingerprint(wall.surface(), world.model()),
        sweep: *settings,
        visited_tips: tips.len(),
        share_of_wall: share,
        triangles,
    })
}

/// `<mesh>.reach.json`.
pub fn cache_path(mesh: &Path) -> PathBuf {
    let mut name = mesh.as_os_str().to_owned();
    name.push(".reach.json");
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
