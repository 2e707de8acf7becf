//! The navigation MDP of the paper (Section III-B), Gymnasium-shaped.
//!
//! - Observation (Eq. 5, 12 values): tip position (mm), the four accumulated tendon values
//!   (mm), the last axial motion (mm), the target position (mm), and the step count.
//! - Action (Eq. 6, 5 values in [-1, 1]): four tendon increments and one axial increment,
//!   scaled by `tendon_step_mm` and `insert_step_mm` per step. Accumulated tendon values are
//!   clamped to [-7, 7] mm and the insertion to its range.
//! - Reward (Eq. 7): R = Rf·\[reached\] - μ1·Rd - μ2·Re with Rd the tip-target distance (mm)
//!   and Re the step count in the episode (1 at the first step): "the more steps are taken,
//!   the more negative". Rf = 1000, μ1 = 8, μ2 = 1.
//! - Reaching the target within the tolerance terminates the episode; the step limit (128)
//!   truncates it; a simulation error truncates it too, with the reason, and counts as a
//!   failure. Two training options leave this MDP as the default: a shaped approach term
//!   ([`EnvConfig::depth_reward_per_mm`]) and episodes that go on for a few steps after the
//!   tip enters the tolerance ([`EnvConfig::settle_steps`]).
//!
//! Target regions (world frame, mm), from the robot's measured workspace (`endonav sim
//! --cables 7,-7,-7,-7 --insert X` gives a static lateral reach of 42 mm at insertion 0 and
//! 35.5 mm at 80; a 25 mm lateral bend puts the tip at z = -113 mm at insertion 0 and -192 mm
//! at 80):
//! - `free-cylinder` (E_f1): the side of the vertical cylinder of radius 25 mm about the
//!   insertion axis, z in [-190, -115] mm: reachable by bending alone (radius below the
//!   smallest static reach, above half the largest) over the insertion range.
//! - `free-sphere` (E_f2): the ball of radius 55 mm centred at (0, 0, -150) mm. It contains
//!   the Fig. 8 circle (radius 50 mm, horizontal, centred on the axis at z = -150 mm), which
//!   lies beyond the static reach: the policy must swing the robot.
//! - `free-circle` (ours): the side of the cylinder of radius 40 mm, z in [-112, -104] mm:
//!   the band about the largest horizontal circle the workspace holds with 2 mm to spare
//!   ([`FIG8_CIRCLE`]), where the precise Fig. 8 policy trains.
//! - `stomach` (E_s): points on the stomach wall the robot can reach (see [`super::reach`]),
//!   with the robot inside the stomach and contact on. Same observation, action and reward.
//! - `stomach-deep` (ours, the stomach task that can be won): the same with insertion up to
//!   200 mm and each target the body's radius plus 1 mm off the reachable wall, along its
//!   inward normal ([`super::stomach_scene::StomachTask`]).

use super::reach::WallTargets;
use crate::sim::{Controls, RobotGeometry, SimError, World, WorldConfig};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::sync::Arc;

/// The observation layout of the navigation tasks (Eq. 5), as policy files record it.
pub const NAV_OBSERVATION_LAYOUT: &str =
    "eq5: tip_mm[3], tendons_mm[4], last_axial_mm, target_mm[3], step";
/// Length of the navigation observation (Eq. 5).
pub const OBSERVATION_DIM: usize = 12;
/// Length of the navigation action (Eq. 6).
pub const ACTION_DIM: usize = 5;

/// Observation vector (Eq. 5).
pub type Observation = [f32; OBSERVATION_DIM];
/// Action vector (Eq. 6), each component in [-1, 1].
pub type Action = [f32; ACTION_DIM];

/// A horizontal circle centred on the insertion axis (world frame, mm).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Circle {
    /// Radius (mm).
    pub radius_mm: f64,
    /// Height of its plane (mm).
    pub z_mm: f64,
}

/// The Fig. 8 circle we trace: the paper's is 50 mm in radius, but on the wedge model no
/// horizontal section of the workspace holds a 50 mm circle (`assets/workspace/`, made by
/// `endonav workspace --radius-mm 50`). The largest fits at z = −100 mm (42.9 mm), on the
/// section's edge: the robot fully bent at insertion 0, out of reach of a policy that must
/// correct. The largest that keeps 2 mm (the circle policy's tolerance) to both edges of its
/// section is 40.3 mm at z = −106 mm; at −108 mm a 40 mm circle keeps 2.0 mm outside
/// (outer radius 42.0 mm) and 6 mm inside (34.0 mm).
pub const FIG8_CIRCLE: Circle = Circle {
    radius_mm: 40.0,
    z_mm: -108.0,
};

/// A circle's `n` planned points, starting on +x and going counter-clockwise seen from
/// above.
pub fn circle_points(circle: Circle, n: usize) -> Vec<[f64; 3]> {
    (0..n)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / n as f64;
            [
                circle.radius_mm * a.cos(),
                circle.radius_mm * a.sin(),
                circle.z_mm,
            ]
        })
        .collect()
}

/// Where targets are drawn (world frame, mm).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
#[serde(tag = "shape", rename_all = "snake_case")]
pub enum TargetRegion {
    /// The side surface of a vertical cylinder about the world z axis.
    CylinderSide {
        /// Radius (mm).
        radius_mm: f64,
        /// Lowest and highest z (mm).
        z_range_mm: [f64; 2],
    },
    /// A solid ball.
    Ball {
        /// Centre (mm).
        center_mm: [f64; 3],
        /// Radius (mm).
        radius_mm: f64,
    },
    /// The reachable part of a wall (E_s), drawn by area (see [`super::reach`]).
    Wall(Arc<WallTargets>),
}

impl TargetRegion {
    /// E_f1 (see the module docs).
    pub fn free_cylinder() -> Self {
        Self::CylinderSide {
            radius_mm: 25.0,
            z_range_mm: [-190.0, -115.0],
        }
    }

    /// E_f2 (see the module docs).
    pub fn free_sphere() -> Self {
        Self::Ball {
            center_mm: [0.0, 0.0, -150.0],
            radius_mm: 55.0,
        }
    }

    /// The band about the Fig. 8 circle that `free-circle` trains on (see
    /// [`FIG8_CIRCLE`]): the side of its cylinder, 4 mm above and below.
    pub fn free_circle() -> Self {
        let circle = FIG8_CIRCLE;
        Self::CylinderSide {
            radius_mm: circle.radius_mm,
            z_range_mm: [circle.z_mm - 4.0, circle.z_mm + 4.0],
        }
    }

    /// A uniformly distributed target (uniform in area on the cylinder side, in volume in
    /// the ball).
    pub fn sample(&self, rng: &mut ChaCha8Rng) -> [f64; 3] {
        match *self {
            Self::CylinderSide {
                radius_mm,
                z_range_mm: [lo, hi],
            } => {
                let phi = rng.random_range(0.0..std::f64::consts::TAU);
                [
                    radius_mm * phi.cos(),
                    radius_mm * phi.sin(),
                    rng.random_range(lo..=hi),
                ]
            }
            Self::Ball {
                center_mm: c,
                radius_mm,
            } => loop {
                let p = [0, 1, 2].map(|_| rng.random_range(-1.0..=1.0));
                if p.iter().map(|v| v * v).sum::<f64>() <= 1.0 {
                    break [0, 1, 2].map(|k| c[k] + radius_mm * p[k]);
                }
            },
            Self::Wall(ref wall) => wall.sample(rng),
        }
    }

    /// Whether a point lies in the region (on the side surface within 1e-6 mm).
    pub fn contains(&self, p: [f64; 3]) -> bool {
        match *self {
            Self::CylinderSide {
                radius_mm,
                z_range_mm: [lo, hi],
            } => {
                ((p[0] * p[0] + p[1] * p[1]).sqrt() - radius_mm).abs() < 1e-6
                    && p[2] >= lo
                    && p[2] <= hi
            }
            Self::Ball {
                center_mm: c,
                radius_mm,
            } => (0..3).map(|k| (p[k] - c[k]).powi(2)).sum::<f64>().sqrt() <= radius_mm + 1e-9,
            Self::Wall(ref wall) => wall.contains(p),
        }
    }
}

/// Settings of the MDP.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EnvConfig {
    /// Success tolerance (mm).
    pub tolerance_mm: f64,
    /// Episode step limit (truncation).
    pub max_steps: u32,
    /// Tendon increment at action ±1 (mm per step).
    pub tendon_step_mm: f64,
    /// Insertion increment at action ±1 (mm per step).
    pub insert_step_mm: f64,
    /// Reward for reaching the target, Rf.
    pub reach_reward: f64,
    /// Weight of the distance (mm), μ1.
    pub distance_weight: f64,
    /// Weight of the step count, μ2.
    pub step_weight: f64,
    /// Episodes in a row that the trainer may start where the last one reached its target
    /// ([`NavEnv::next_episode`]), with the robot as it was and a new target, before the
    /// robot is reset to rest (0, the paper's MDP: every episode starts at rest). A truncated
    /// episode always hands on a reset; evaluations always start at rest. The
    /// Fig. 8 circle goes from point to point this way; training so teaches the starts it
    /// meets there.
    pub chain_episodes: u32,
    /// A shaped approach term: a reaching step also earns this much per mm that the tip
    /// arrives inside the tolerance, w·(T − d). With the paper's reward (0 here) every
    /// point of the tolerance ball pays the same, so a policy arrives at its edge: π1
    /// retrained at 1 mm ended its episodes a median 0.80 mm from the target.
    pub depth_reward_per_mm: f64,
    /// Steps the tip must stay inside the tolerance after entering it before the episode
    /// ends as a success (0, the paper's MDP: the first step inside ends it). With k, the
    /// episode succeeds at the (k+1)-th step in a row inside ([`settled_at`]); leaving the
    /// ball starts the count again. Rf is paid once, at that step; the approach term on
    /// every step inside. Episodes that go on after the tip enters teach a policy to stop
    /// at the target rather than pass through its edge.
    pub settle_steps: u32,
}

/// Steps in a row the tip has been inside a tolerance: the one rule of
/// [`EnvConfig::settle_steps`], kept by the environment, the evaluation and
/// [`settled_at`] alike.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SettleCount(u32);

impl SettleCount {
    /// Counts one step (`inside`: within the tolerance; leaving restarts the count) and
    /// says whether the tip has now settled: `settle_steps + 1` steps in a row inside.
    pub fn step(&mut self, inside: bool, settle_steps: u32) -> bool {
        self.0 = if inside { self.0 + 1 } else { 0 };
        self.0 > settle_steps
    }
}

/// The step (0-based) at which an episode with these tip–target distances (mm), one per
/// step, ends as a success at `tolerance_mm` when the tip must stay inside for
/// `settle_steps` more steps after entering: the first step that closes `settle_steps + 1`
/// in a row within the tolerance. `None`: it never does.
pub fn settled_at(distances_mm: &[f64], tolerance_mm: f64, settle_steps: u32) -> Option<usize> {
    let mut count = SettleCount::default();
    distances_mm
        .iter()
        .position(|d| count.step(*d <= tolerance_mm, settle_steps))
}

impl Default for EnvConfig {
    fn default() -> Self {
        Self {
            tolerance_mm: 3.0,
            max_steps: 128,
            tendon_step_mm: 0.5,
            insert_step_mm: 2.0,
            reach_reward: 1000.0,
            distance_weight: 8.0,
            step_weight: 1.0,
            chain_episodes: 0,
            depth_reward_per_mm: 0.0,
            settle_steps: 0,
        }
    }
}

/// What one step returned.
#[derive(Clone, Debug, PartialEq)]
pub struct StepResult {
    /// Observation after the step.
    pub observation: Observation,
    /// Reward of the step.
    pub reward: f64,
    /// The target was reached (the episode ends; do not bootstrap).
    pub terminated: bool,
    /// The episode was cut (step limit or simulation error).
    pub truncated: bool,
    /// Tip-target distance after the step (mm).
    pub distance_mm: f64,
    /// Whether the episode succeeded.
    pub success: bool,
    /// A simulation error that ended the episode (a failure, not to be bootstrapped from).
    pub error: Option<String>,
}

/// One navigation environment: a world, a target region and the episode's bookkeeping.
#[derive(Debug, Clone)]
pub struct NavEnv {
    world: World,
    region: TargetRegion,
    config: EnvConfig,
    rng: ChaCha8Rng,
    target_mm: [f64; 3],
    tendon_mm: [f64; 4],
    insert_mm: f64,
    last_axial_mm: f64,
    steps: u32,
    /// The running episode started where the last one ended, as the `chained`-th in a row.
    chained: u32,
    /// The last step reached the target (the next episode may start from there).
    reached: bool,
    /// Steps in a row the tip has been inside the tolerance.
    inside_steps: SettleCount,
}

impl NavEnv {
    /// An environment over `world` (reset to rest at every episode).
    pub fn new(world: World, region: TargetRegion, config: EnvConfig) -> Self {
        let insert_mm = world.insert_mm();
        Self {
            world,
            region,
            config,
            rng: ChaCha8Rng::seed_from_u64(0),
            target_mm: [0.0; 3],
            tendon_mm: [0.0; 4],
            insert_mm,
            last_axial_mm: 0.0,
            steps: 0,
            chained: 0,
            reached: false,
            inside_steps: SettleCount::default(),
        }
    }

    /// The same environment with the training's shaping terms:
    /// [`EnvConfig::depth_reward_per_mm`] set to `w` and [`EnvConfig::settle_steps`] to
    /// `settle_steps`.
    pub fn with_shaping(mut self, w: f64, settle_steps: u32) -> Self {
        self.config.depth_reward_per_mm = w;
        self.config.settle_steps = settle_steps;
        self
    }

    /// Starts an episode: the robot at rest, a fresh target drawn with `seed`.
    pub fn reset(&mut self, seed: u64) -> Observation {
        self.world.reset();
        self.tendon_mm = [0.0; 4];
        self.insert_mm = self.world.insert_mm();
        self.chained = 0;
        self.new_target(seed)
    }

    /// Starts the trainer's next episode: as [`NavEnv::reset`], but with `chain_episodes`
    /// the robot stays where the last episode reached its target (up to that many in a
    /// row). Evaluations and the app start every episode at rest with `reset`.
    pub fn next_episode(&mut self, seed: u64) -> Observation {
        if self.reached && self.chained < self.config.chain_episodes {
            self.chained += 1;
            self.new_target(seed)
        } else {
            self.reset(seed)
        }
    }

    /// A fresh target drawn with `seed` and the episode's counters restarted.
    fn new_target(&mut self, seed: u64) -> Observation {
        self.rng = ChaCha8Rng::seed_from_u64(seed);
        self.reached = false;
        self.inside_steps = SettleCount::default();
        self.target_mm = self.region.sample(&mut self.rng);
        self.last_axial_mm = 0.0;
        self.steps = 0;
        self.observation()
    }

    /// Takes on the robot, target and episode progress of `other`, an environment of the
    /// same robot: what a view of it draws (the seed stays this one's).
    pub fn mirror(&mut self, other: &NavEnv) {
        self.world.mirror(&other.world);
        self.target_mm = other.target_mm;
        self.tendon_mm = other.tendon_mm;
        self.insert_mm = other.insert_mm;
        self.last_axial_mm = other.last_axial_mm;
        self.steps = other.steps;
        self.chained = other.chained;
        self.reached = other.reached;
        self.inside_steps = other.inside_steps;
    }

    /// Sets the target (mm) of the running episode, e.g. for a clicked point.
    pub fn set_target(&mut self, target_mm: [f64; 3]) {
        self.target_mm = target_mm;
    }

    /// Gives the running robot a new target and restarts the episode's step count without
    /// resetting the robot (the Fig. 8 circle moves from point to point this way).
    pub fn retarget(&mut self, target_mm: [f64; 3]) {
        self.target_mm = target_mm;
        self.steps = 0;
        self.inside_steps = SettleCount::default();
    }

    /// The current target (mm).
    pub fn target_mm(&self) -> [f64; 3] {
        self.target_mm
    }

    /// The simulated world.
    pub fn world(&self) -> &World {
        &self.world
    }

    /// Pushes on the robot with constant nodal forces (N, world frame) from the next step
    /// on, until replaced or cleared (an empty list) or the episode is reset: the app's
    /// mouse spring. See [`World::set_external_forces`].
    pub fn set_external_forces(&mut self, forces: &[(usize, [f64; 3])]) -> Result<(), SimError> {
        self.world.set_external_forces(forces)
    }

    /// The target region.
    pub fn region(&self) -> &TargetRegion {
        &self.region
    }

    /// The MDP settings.
    pub fn config(&self) -> &EnvConfig {
        &self.config
    }

    /// Eq. (5).
    pub fn observation(&self) -> Observation {
        let tip = self.world.tip_mm();
        let t = self.tendon_mm;
        let g = self.target_mm;
        [
            tip[0],
            tip[1],
            tip[2],
            t[0],
            t[1],
            t[2],
            t[3],
            self.last_axial_mm,
            g[0],
            g[1],
            g[2],
            self.steps as f64,
        ]
        .map(|v| v as f32)
    }

    /// The tip-target distance (mm).
    pub fn distance_mm(&self) -> f64 {
        let tip = self.world.tip_mm();
        (0..3)
            .map(|k| (tip[k] - self.target_mm[k]).powi(2))
            .sum::<f64>()
            .sqrt()
    }

    /// Applies one action (components clipped to [-1, 1]).
    pub fn step(&mut self, action: &Action) -> StepResult {
        let a = action.map(|v| {
            if v.is_finite() {
                f64::from(v).clamp(-1.0, 1.0)
            } else {
                0.0
            }
        });
        let model = self.world.model().clone();
        let limit = model.config.tendon_limit_mm;
        let [lo, hi] = model.config.box_pose.insert_range_mm;
        for (t, ak) in self.tendon_mm.iter_mut().zip(a) {
            *t = (*t + ak * self.config.tendon_step_mm).clamp(-limit, limit);
        }
        let before = self.insert_mm;
        self.insert_mm = (self.insert_mm + a[4] * self.config.insert_step_mm).clamp(lo, hi);
        self.last_axial_mm = self.insert_mm - before;
        self.steps += 1;
        self.reached = false;
        let outcome = self.world.step(&Controls {
            tendon_mm: self.tendon_mm,
            insert_mm: self.insert_mm,
        });
        let distance_mm = self.distance_mm();
        let cfg = &self.config;
        let penalty = cfg.distance_weight * distance_mm + cfg.step_weight * f64::from(self.steps);
        match outcome {
            Err(e) => StepResult {
                observation: self.observation(),
                reward: -penalty,
                terminated: false,
                truncated: true,
                distance_mm,
                success: false,
                error: Some(match e {
                    SimError::Diverged { reason, .. } => reason,
                    other => other.to_string(),
                }),
            },
            Ok(_) => {
                let inside = distance_mm <= cfg.tolerance_mm;
                let success = self.inside_steps.step(inside, cfg.settle_steps);
                self.reached = success;
                let rf = if success { cfg.reach_reward } else { 0.0 };
                let approach = if inside {
                    cfg.depth_reward_per_mm * (cfg.tolerance_mm - distance_mm)
                } else {
                    0.0
                };
                StepResult {
                    observation: self.observation(),
                    reward: rf + approach - penalty,
                    terminated: success,
                    truncated: !success && self.steps >= cfg.max_steps,
                    distance_mm,
                    success,
                    error: None,
                }
            }
        }
    }
}

/// The default robot in the default world, in free space.
pub fn default_world() -> Result<World, super::RlError> {
    let mesh = RobotGeometry::default()
        .build()
        .map_err(super::RlError::DefaultMesh)?;
    Ok(World::new(WorldConfig::default(), &mesh)?)
}
