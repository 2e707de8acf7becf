//! The frame loop's state and its one step, [`AppCore::frame`], with no window, GPU or
//! egui: each frame applies the input (held keys and discrete commands), advances the
//! simulation by the control steps the elapsed time calls for (teleoperation or the policy
//! toward the clicked target), advances the trainer within its per-frame time budget,
//! and records what the panels and plots show. The window, the headless runner and the
//! tests all drive this same function; time comes in through a [`Clock`] so tests can
//! simulate it.

use super::scene::{SceneStatics, add_cut_data, scene_of};
use super::scenes::{self, LoadedScene, SceneKind};
use crate::render::{Camera, SceneData, TargetMarker, ViewMode, ViewOptions};
use crate::rl::{
    Action, Budget, NavEnv, Policy, PpoConfig, StepResult, TargetRegion, Trainer, UpdateMetrics,
};
use glam::Vec3;
use std::collections::VecDeque;
use std::path::{Path, PathBuf};
use std::time::Duration;
use web_time::Instant;

/// Time since some fixed start, injectable for tests.
pub trait Clock {
    /// Time now.
    fn now(&self) -> Duration;
}

/// The real clock.
pub struct SystemClock(Instant);

impl Default for SystemClock {
    fn default() -> Self {
        Self(Instant::now())
    }
}

impl Clock for SystemClock {
    fn now(&self) -> Duration {
        self.0.elapsed()
    }
}

/// What the app is doing with the robot.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Mode {
    /// Keys drive the tendons and the insertion; a click sets the target only.
    Teleop,
    /// A click sets the target and the policy drives the tip to it.
    Policy,
    /// PPO trains on the current scene.
    Training,
}

impl Mode {
    /// Panel name.
    pub fn name(self) -> &'static str {
        match self {
            Mode::Teleop => "teleoperation",
            Mode::Policy => "policy",
            Mode::Training => "training",
        }
    }
}

/// Keys held during a frame: pull and release per tendon, insert and retract.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct HeldKeys {
    /// Pull tendon k (shorten: the tip bends toward it).
    pub pull: [bool; 4],
    /// Release tendon k.
    pub release: [bool; 4],
    /// Push the robot out of the box.
    pub insert: bool,
    /// Pull it back in.
    pub retract: bool,
}

impl HeldKeys {
    /// The MDP action these keys give: ±1 per held key, so one control step moves a
    /// tendon by the MDP's tendon step (0.5 mm) and the insertion by its step (2 mm).
    pub fn action(&self) -> Action {
        let axis = |plus: bool, minus: bool| f32::from(u8::from(plus)) - f32::from(u8::from(minus));
        [
            axis(self.pull[0], self.release[0]),
            axis(self.pull[1], self.release[1]),
            axis(self.pull[2], self.release[2]),
            axis(self.pull[3], self.release[3]),
            axis(self.insert, self.retract),
        ]
    }
}

/// A discrete request from a key, a click or a panel control.
#[derive(Clone, Debug, PartialEq)]
pub enum Command {
    /// Pause or resume the simulation (and the trainer).
    TogglePause,
    /// Advance one control step while paused.
    SingleStep,
    /// Double the simulation speed.
    Faster,
    /// Halve it.
    Slower,
    /// Put the robot back at rest (and clear the target run).
    ResetRobot,
    /// Cycle surface → tets → cut.
    CycleView,
    /// Set the view mode.
    SetView(ViewMode),
    /// Back to the scene's default camera.
    ResetCamera,
    /// Frame the whole robot.
    FrameRobot,
    /// Show or hide the help overlay.
    ToggleHelp,
    /// Save a screenshot (the runner does the saving).
    Screenshot,
    /// Switch mode.
    SetMode(Mode),
    /// Load another scene.
    SetScene(SceneKind),
    /// A click in the 3D view at pixel `(x, y)`: pick a target there.
    Click {
        /// Pixel column from the left.
        x: f32,
        /// Pixel row from the top.
        y: f32,
    },
    /// Set the target (mm) directly.
    SetTarget([f64; 3]),
    /// A random target from the scene's region, driven by the policy.
    RandomTarget,
    /// Run the Fig. 8 circle with the policy.
    Circle,
    /// Mouse drag orbit by pixels.
    Orbit(f32, f32),
    /// Zoom by a factor.
    Zoom(f32),
    /// Start training: from the loaded policy (retrain) when true, else from scratch.
    StartTraining {
        /// Initialise from the scene's policy.
        from_policy: bool,
    },
    /// Pause or resume the running training.
    ToggleTraining,
    /// Stop training and drive with the trained policy.
    UseTrainedPolicy,
    /// Save the training run as a run folder (checkpoint, policy, metrics), as
    /// `endonav train --out` writes it.
    SaveRun(PathBuf),
    /// Load a run folder (resume its training) or a policy folder (drive with it).
    Load(PathBuf),
    /// Draw the training environment or not.
    ToggleTrainingView,
}

/// Input for one frame.
#[derive(Clone, Debug, Default)]
pub struct FrameInput {
    /// Seconds since the previous frame (real time).
    pub dt_s: f64,
    /// Keys held.
    pub keys: HeldKeys,
    /// Requests, in order.
    pub commands: Vec<Command>,
    /// Size of the 3D view (pixels), for picking.
    pub viewport_px: [f32; 2],
}

/// A policy driving the tip to one target, or along the circle.
#[derive(Clone, Debug, PartialEq)]
struct PolicyRun {
    steps: u32,
    circle: Vec<[f64; 3]>,
    next_circle_point: usize,
    /// Tip-target distance (mm) when each circle point was left.
    circle_errors: Vec<f64>,
}

/// Training state shown in the app.
pub struct TrainingSession {
    /// The trainer (the same state machine `endonav train` runs).
    pub trainer: Trainer<NavEnv>,
    /// Not paused.
    pub running: bool,
    /// Every completed update, in order (the plots).
    pub metrics: Vec<UpdateMetrics>,
    /// Draw the first training environment in the 3D view.
    pub show_env: bool,
    /// Seed of the run.
    pub seed: u64,
    /// Initialised from the scene's policy.
    pub from_policy: bool,
}

/// One sample of the frame loop's timing.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FrameStats {
    /// Control steps run this frame.
    pub sim_steps: u32,
    /// Seconds spent in simulation steps this frame.
    pub sim_s: f64,
    /// Seconds spent training this frame.
    pub train_s: f64,
}

/// Frame rate the automatic training budget aims for.
pub const TARGET_FPS: f64 = 30.0;
/// ... and with the training environment hidden (more training per frame).
pub const HIDDEN_TARGET_FPS: f64 = 10.0;
/// In the browser, when drawing alone takes more than a 1/[`TARGET_FPS`] frame (a
/// software WebGL, as in headless Chromium), training still gets what keeps the page at
/// this frame rate; otherwise it would get one slice a frame and hardly move.
pub const WEB_SLOW_DRAWING_TRAINING_FPS: f64 = 12.0;

/// Most control steps one frame runs (a slow frame does not snowball).
const MAX_STEPS_PER_FRAME: u32 = 4;
/// Tip trail length (control steps).
const TRAIL_LEN: usize = 400;
/// The Fig. 8 circle: radius (mm) and number of points.
const CIRCLE_RADIUS_MM: f64 = 50.0;
const CIRCLE_POINTS: usize = 20; // as `endonav circle`

/// The state of the app.
pub struct AppCore {
    /// The scene.
    pub scene: LoadedScene,
    /// A fresh copy of the scene's environment, for new training runs.
    template: NavEnv,
    /// Mode.
    pub mode: Mode,
    /// Simulation paused.
    pub paused: bool,
    /// Simulated seconds per real second.
    pub speed: f64,
    step_debt: f64,
    single_step: bool,
    /// The camera.
    pub camera: Camera,
    /// Drawing options.
    pub view: ViewOptions,
    /// The help overlay is shown.
    pub help: bool,
    /// Draw the target (off for `render` without a target).
    pub show_target: bool,
    /// Nothing advances (neither the simulation nor the trainer) and input is ignored:
    /// a windowed autotest holds the state still while egui takes a screenshot.
    pub frozen: bool,
    /// A screenshot was asked for this frame.
    pub screenshot_requested: bool,
    trail: VecDeque<[f32; 3]>,
    run: Option<PolicyRun>,
    /// The last control step's result.
    pub last_step: Option<StepResult>,
    /// Wall time of the last control step (s).
    pub step_time_s: f64,
    /// Per-frame training time budget.
    pub train_budget: Duration,
    /// Fit the budget each frame so the window keeps [`TARGET_FPS`] (else it is fixed).
    pub train_budget_auto: bool,
    /// The training run, if one was started.
    pub training: Option<TrainingSession>,
    /// Seed for the next training run.
    pub train_seed: u64,
    /// Step budget of the next training run.
    pub train_steps: u64,
    /// A one-line message for the status bar (errors, saves).
    pub status: String,
    /// The last pick's snap distance to the reachable wall (mm).
    pub last_pick_snap_mm: Option<f64>,
    stomach_path: Option<PathBuf>,
    next_random_target: u64,
    /// Timing of the last frame.
    pub last_frame: FrameStats,
}

impl AppCore {
    /// Loads `kind` (with a user wall for the stomach).
    pub fn new(kind: SceneKind, stomach: Option<&Path>) -> Result<Self, String> {
        let scene = scenes::load(kind, stomach)?;
        let template = scene.env.clone();
        let camera = default_camera(&scene);
        let status = match &scene.policy {
            Some(_) => format!("{}: policy {}", kind.name(), scene.policy_source),
            None => format!("{}: {}", kind.name(), scene.policy_source),
        };
        Ok(Self {
            scene,
            template,
            mode: Mode::Policy,
            paused: false,
            speed: 1.0,
            step_debt: 0.0,
            single_step: false,
            camera,
            view: ViewOptions::default(),
            help: false,
            show_target: true,
            frozen: false,
            screenshot_requested: false,
            trail: VecDeque::new(),
            run: None,
            last_step: None,
            step_time_s: 0.0,
            train_budget: Duration::from_millis(20),
            train_budget_auto: true,
            training: None,
            train_seed: 1,
            train_steps: 250_000,
            status,
            last_pick_snap_mm: None,
            stomach_path: stomach.map(Path::to_path_buf),
            next_random_target: 1,
            last_frame: FrameStats::default(),
        })
    }

    /// The environment the view shows: the first training environment while training
    /// with the view on, else the app's own.
    pub fn shown_env(&self) -> &NavEnv {
        match &self.training {
            Some(t) if self.mode == Mode::Training && t.show_env => &t.trainer.envs()[0],
            _ => &self.scene.env,
        }
    }

    /// Tip-target distance of the shown environment (mm).
    pub fn distance_mm(&self) -> f64 {
        let env = self.shown_env();
        let (tip, target) = (env.world().tip_mm(), env.target_mm());
        (0..3)
            .map(|k| (tip[k] - target[k]).powi(2))
            .sum::<f64>()
            .sqrt()
    }

    /// With the automatic budget on, gives training what the last frame left of a
    /// 1/[`TARGET_FPS`] frame, less one slice (the budget may be overshot by one), at most
    /// 100 ms; at least one slice always runs. `frame_s` was the last frame's length.
    pub fn fit_train_budget(&mut self, frame_s: f64) {
        if !self.train_budget_auto || frame_s <= 0.0 {
            return;
        }
        let slice = self.training.as_ref().map_or(0.0, |t| {
            let c = t.trainer.slice_costs();
            if t.trainer.is_collecting() {
                c.env_step_s
            } else {
                c.minibatch_s
            }
        });
        // With the training environment hidden, the user asked for speed: aim lower.
        let fps = match &self.training {
            Some(t) if !t.show_env => HIDDEN_TARGET_FPS,
            _ => TARGET_FPS,
        };
        let other = (frame_s - self.last_frame.train_s).max(0.0);
        let slow_drawing = other + slice >= 1.0 / fps;
        let fps = if cfg!(target_arch = "wasm32") && slow_drawing {
            WEB_SLOW_DRAWING_TRAINING_FPS.min(fps)
        } else {
            fps
        };
        let left = (1.0 / fps - other - slice).clamp(0.0, 0.1);
        self.train_budget = Duration::from_secs_f64(left);
    }

    /// Whether the policy is driving toward a target now.
    pub fn policy_running(&self) -> bool {
        self.run.is_some()
    }

    /// One frame: input, simulation, training. Returns the frame's timing.
    pub fn frame(&mut self, input: &FrameInput, clock: &dyn Clock) -> FrameStats {
        let mut stats = FrameStats::default();
        self.screenshot_requested = false;
        if self.frozen {
            self.last_frame = stats;
            return stats;
        }
        for c in &input.commands {
            if let Err(e) = self.apply(c, input.viewport_px) {
                self.status = e;
            }
        }
        if self.mode == Mode::Training {
            stats.train_s = self.train_frame(clock);
        } else {
            let start = clock.now();
            stats.sim_steps = self.sim_frame(input);
            stats.sim_s = (clock.now() - start).as_secs_f64();
        }
        self.last_frame = stats;
        stats
    }

    fn sim_frame(&mut self, input: &FrameInput) -> u32 {
        let dt = self.scene.env.world().model().config.control_dt_s;
        let steps = if self.paused {
            self.step_debt = 0.0;
            u32::from(std::mem::take(&mut self.single_step))
        } else {
            self.step_debt += input.dt_s.max(0.0) * self.speed / dt;
            let n = (self.step_debt.floor() as u32).min(MAX_STEPS_PER_FRAME);
            self.step_debt = (self.step_debt - f64::from(n)).min(1.0);
            n
        };
        for _ in 0..steps {
            self.control_step(&input.keys);
        }
        steps
    }

    /// Control steps per second of the scene: `n` steps of a copy of its environment back
    /// to back, with the tendons held still (the app's own robot does not move).
    pub fn bench_steps(&self, n: u32) -> f64 {
        let mut env = self.scene.env.clone();
        let still = HeldKeys::default().action();
        let start = Instant::now();
        for _ in 0..n {
            env.step(&still);
        }
        f64::from(n) / start.elapsed().as_secs_f64().max(1e-9)
    }

    /// One control step of the app's environment: the policy's action while it drives
    /// toward a target, the keys' otherwise.
    fn control_step(&mut self, keys: &HeldKeys) {
        let start = Instant::now();
        let action = match (&self.run, &self.scene.policy) {
            (Some(_), Some(policy)) => {
                let a = policy.act(&self.scene.env.observation());
                [a[0], a[1], a[2], a[3], a[4]]
            }
            _ => keys.action(),
        };
        let result = self.scene.env.step(&action);
        self.step_time_s = start.elapsed().as_secs_f64();
        let tip = self.scene.env.world().tip_mm().map(|v| v as f32);
        self.trail.push_back(tip);
        while self.trail.len() > TRAIL_LEN {
            self.trail.pop_front();
        }
        if let Some(e) = &result.error {
            self.status = format!("simulation error: {e}; the robot was reset");
            self.reset_robot();
            return;
        }
        self.advance_run(&result);
        self.last_step = Some(result);
    }

    /// Ends a policy run on success or at the episode's step limit, or moves the circle on.
    fn advance_run(&mut self, result: &StepResult) {
        let Some(run) = &mut self.run else { return };
        run.steps += 1;
        let done = result.success || run.steps >= self.scene.env.config().max_steps;
        if !done {
            return;
        }
        if !run.circle.is_empty() {
            run.circle_errors.push(result.distance_mm);
        }
        if run.next_circle_point < run.circle.len() {
            let p = run.circle[run.next_circle_point];
            run.next_circle_point += 1;
            run.steps = 0;
            self.scene.env.retarget(p);
            self.status = format!(
                "Fig. 8 circle: point {} of {}",
                run.next_circle_point,
                run.circle.len()
            );
        } else if !run.circle.is_empty() {
            let errors = &run.circle_errors;
            self.status = format!(
                "Fig. 8 circle: {} points, median error {:.1} mm, max {:.1} mm",
                errors.len(),
                crate::rl::evaluate::median(errors),
                errors.iter().copied().fold(0.0, f64::max)
            );
            self.run = None;
        } else {
            self.status = format!(
                "{} in {} steps, {:.1} mm from the target",
                if result.success {
                    "reached"
                } else {
                    "not reached"
                },
                run.steps,
                result.distance_mm
            );
            self.run = None;
        }
    }

    fn train_frame(&mut self, clock: &dyn Clock) -> f64 {
        let Some(t) = &mut self.training else {
            return 0.0;
        };
        if !t.running || self.paused || t.trainer.is_done() {
            return 0.0;
        }
        let start = clock.now();
        let metrics = t
            .trainer
            .run_for_clock(self.train_budget, &mut || clock.now() - start);
        t.metrics.extend(metrics);
        if t.trainer.is_done() {
            t.running = false;
            self.status = format!("training done: {} steps", t.trainer.global_step());
        }
        (clock.now() - start).as_secs_f64()
    }

    fn apply(&mut self, command: &Command, viewport: [f32; 2]) -> Result<(), String> {
        match command {
            Command::TogglePause => self.paused = !self.paused,
            Command::SingleStep => {
                self.paused = true;
                self.single_step = true;
            }
            // ×4 is what MAX_STEPS_PER_FRAME allows at 30 FPS.
            Command::Faster => self.speed = (self.speed * 2.0).min(4.0),
            Command::Slower => self.speed = (self.speed / 2.0).max(1.0 / 16.0),
            Command::ResetRobot => self.reset_robot(),
            Command::CycleView => self.view.mode = self.view.mode.next(),
            Command::SetView(m) => self.view.mode = *m,
            Command::ResetCamera => self.camera = default_camera(&self.scene),
            Command::FrameRobot => self.camera = robot_camera(self.shown_env(), &self.camera),
            Command::ToggleHelp => self.help = !self.help,
            Command::Screenshot => self.screenshot_requested = true,
            Command::SetMode(m) => self.set_mode(*m),
            Command::SetScene(k) => self.set_scene(*k)?,
            Command::Click { x, y } => self.click(*x, *y, viewport)?,
            Command::SetTarget(p) => self.drive_to(*p),
            Command::RandomTarget => {
                let target = self.random_target();
                self.drive_to(target);
            }
            Command::Circle => self.circle()?,
            Command::Orbit(dx, dy) => self.camera.orbit(*dx, *dy),
            Command::Zoom(f) => self.camera.zoom(*f),
            Command::StartTraining { from_policy } => self.start_training(*from_policy)?,
            Command::ToggleTraining => {
                if let Some(t) = &mut self.training {
                    t.running = !t.running;
                    self.mode = Mode::Training;
                }
            }
            Command::UseTrainedPolicy => self.use_trained_policy()?,
            Command::SaveRun(dir) => self.save_run(dir)?,
            Command::Load(dir) => self.load(dir)?,
            Command::ToggleTrainingView => {
                if let Some(t) = &mut self.training {
                    t.show_env = !t.show_env;
                }
            }
        }
        Ok(())
    }

    fn set_mode(&mut self, mode: Mode) {
        if mode == Mode::Training && self.training.is_none() {
            self.status = "start training from the panel (or the T key) first".into();
            return;
        }
        if mode != Mode::Policy {
            self.run = None;
        }
        self.mode = mode;
    }

    fn set_scene(&mut self, kind: SceneKind) -> Result<(), String> {
        if kind == self.scene.kind {
            return Ok(());
        }
        let fresh = Self::new(kind, self.stomach_path.as_deref())?;
        let (view, speed, budget) = (self.view, self.speed, self.train_budget);
        let dropped = self.training.as_ref().map(|t| t.trainer.global_step());
        let old = self.scene.kind;
        *self = fresh;
        self.view = view;
        self.speed = speed;
        self.train_budget = budget;
        if let Some(steps) = dropped {
            self.status = format!(
                "{}: the training run of {} ({steps} steps) was closed; save a run before switching to keep it",
                kind.name(),
                old.name()
            );
        }
        Ok(())
    }

    fn reset_robot(&mut self) {
        let target = self.scene.env.target_mm();
        self.scene.env.reset(0);
        self.scene.env.set_target(target);
        self.trail.clear();
        self.run = None;
        self.last_step = None;
    }

    /// Sets the target and, in policy mode, lets the policy drive to it.
    fn drive_to(&mut self, target: [f64; 3]) {
        self.scene.env.retarget(target);
        self.run = None;
        if self.mode == Mode::Training {
            return;
        }
        if self.mode == Mode::Policy {
            if self.scene.policy.is_some() {
                self.run = Some(PolicyRun {
                    steps: 0,
                    circle: Vec::new(),
                    next_circle_point: 0,
                    circle_errors: Vec::new(),
                });
            } else {
                self.status = "no policy loaded: drive with the keys".into();
            }
        }
    }

    fn random_target(&mut self) -> [f64; 3] {
        use rand::SeedableRng;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(self.next_random_target);
        self.next_random_target += 1;
        self.scene.env.region().sample(&mut rng)
    }

    fn circle(&mut self) -> Result<(), String> {
        if self.scene.kind == SceneKind::Stomach {
            return Err("the Fig. 8 circle is a free-space task: open free-sphere (π2)".into());
        }
        if self.scene.policy.is_none() {
            return Err("the circle needs a policy".into());
        }
        let points = crate::rl::evaluate::circle_points(CIRCLE_RADIUS_MM, CIRCLE_POINTS);
        self.mode = Mode::Policy;
        self.drive_to(points[0]);
        if let Some(run) = &mut self.run {
            run.circle = points;
            run.next_circle_point = 1;
        }
        Ok(())
    }

    /// Picks the target under pixel `(x, y)`: the first wall seen from inside, snapped to
    /// the reachable wall, in the stomach; the region's surface (cylinder side) or the
    /// depth of its centre (ball) in free space.
    fn click(&mut self, x: f32, y: f32, viewport: [f32; 2]) -> Result<(), String> {
        let [w, h] = viewport;
        if w < 1.0 || h < 1.0 {
            return Ok(());
        }
        let ray = self.camera.ray(x, y, w, h);
        let target = pick(&self.scene.env, ray.origin, ray.dir)
            .ok_or_else(|| "the click missed the target region".to_string())?;
        self.last_pick_snap_mm = Some(target.1);
        self.drive_to(target.0);
        Ok(())
    }

    fn start_training(&mut self, from_policy: bool) -> Result<(), String> {
        let config = PpoConfig::default();
        let envs = vec![self.template.clone(); config.num_envs];
        let budget = Budget {
            steps: Some(self.train_steps),
            episodes: None,
        };
        let mut trainer = Trainer::new(envs, config, self.train_seed, budget)?;
        if from_policy {
            let policy = self
                .scene
                .policy
                .as_ref()
                .ok_or("no policy loaded to retrain from")?;
            trainer.init_from(policy)?;
        }
        self.training = Some(TrainingSession {
            trainer,
            running: true,
            metrics: Vec::new(),
            show_env: true,
            seed: self.train_seed,
            from_policy,
        });
        self.run = None;
        self.mode = Mode::Training;
        self.status = format!(
            "training {} from {}",
            self.scene.kind.name(),
            if from_policy {
                "the loaded policy"
            } else {
                "scratch"
            }
        );
        Ok(())
    }

    /// The trained policy with its metadata (as `endonav train` writes it).
    pub fn trained_policy(&self) -> Option<Policy> {
        let t = self.training.as_ref()?;
        let task = self.scene.kind.task();
        let meta = crate::cli::run_folder::policy_meta(
            task,
            Some(self.scene.env.config().tolerance_mm),
            t.seed,
            t.trainer.describe_env(),
        );
        Some(t.trainer.policy(meta))
    }

    fn use_trained_policy(&mut self) -> Result<(), String> {
        let policy = self.trained_policy().ok_or("nothing trained yet")?;
        if let Some(t) = &mut self.training {
            t.running = false;
        }
        self.scene.policy = Some(policy);
        self.scene.policy_source = "trained in the app".into();
        self.mode = Mode::Policy;
        self.status = "driving with the trained policy".into();
        Ok(())
    }

    fn save_run(&mut self, dir: &Path) -> Result<(), String> {
        let t = self.training.as_ref().ok_or("nothing trained yet")?;
        crate::cli::run_folder::save_run(
            &t.trainer,
            dir,
            self.scene.kind.task(),
            Some(self.scene.env.config().tolerance_mm),
            t.seed,
            &t.metrics,
        )
        .map_err(|e| e.message)?;
        self.status = format!(
            "saved the run to {} (endonav train --resume continues it)",
            dir.display()
        );
        Ok(())
    }

    /// A run folder resumes its training (paused); a policy folder becomes the policy.
    fn load(&mut self, dir: &Path) -> Result<(), String> {
        if dir.join("run.json").is_file() {
            let budget = Budget::default();
            let c = crate::cli::run_folder::load_checkpoint(dir, budget).map_err(|e| e.message)?;
            if c.task != self.scene.kind.task() {
                return Err(format!(
                    "{} is a {} run, not {}",
                    dir.display(),
                    c.task.name(),
                    self.scene.kind.name()
                ));
            }
            let seed = c.state.seed;
            let n = c.state.config.num_envs;
            let trainer =
                Trainer::resume(vec![self.template.clone(); n], c.state, c.model, c.optim)?;
            let metrics = read_metrics(&dir.join("metrics.csv"));
            self.training = Some(TrainingSession {
                trainer,
                running: false,
                metrics,
                show_env: true,
                seed,
                from_policy: false,
            });
            self.mode = Mode::Training;
            self.status = format!(
                "resumed {} (paused: Y or the panel continues)",
                dir.display()
            );
            return Ok(());
        }
        let policy_dir = if dir.join("policy").join("policy.json").is_file() {
            dir.join("policy")
        } else {
            dir.to_path_buf()
        };
        let p = scenes::load_policy(&policy_dir, self.scene.kind.task())?;
        self.scene.policy = Some(p);
        self.scene.policy_source = policy_dir.display().to_string();
        self.status = format!("loaded policy {}", policy_dir.display());
        Ok(())
    }

    /// What the renderer draws this frame.
    pub fn scene_data(&self) -> SceneData {
        let env = self.shown_env();
        let mut data = scene_of(env.world(), &self.scene.statics);
        if self.view.mode == ViewMode::Cut {
            add_cut_data(&mut data, env.world(), &self.scene.statics);
        }
        let target = env.target_mm();
        let tolerance = env.config().tolerance_mm;
        data.target = self.show_target.then(|| TargetMarker {
            position_mm: target.map(|v| v as f32),
            tolerance_mm: tolerance as f32,
            reached: self.distance_mm() <= tolerance,
        });
        if std::ptr::eq(env, &self.scene.env) {
            data.tip_trail_mm = self.trail.iter().copied().collect();
        }
        data
    }

    /// Replaces the tip trail (mm), oldest first.
    pub fn set_trail(&mut self, trail: &[[f32; 3]]) {
        self.trail = trail.iter().rev().take(TRAIL_LEN).rev().copied().collect();
    }

    /// The statics of the scene (wall, box, region).
    pub fn statics(&self) -> &SceneStatics {
        &self.scene.statics
    }
}

/// The metric rows of a run's `metrics.csv` (for the plots of a resumed run); rows that do
/// not parse are skipped.
fn read_metrics(path: &Path) -> Vec<UpdateMetrics> {
    let text = std::fs::read_to_string(path).unwrap_or_default();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
    lines
        .filter_map(|line| {
            let value = |name: &str| -> f64 {
                header
                    .iter()
                    .position(|h| *h == name)
                    .and_then(|i| line.split(',').nth(i))
                    .and_then(|v| v.parse().ok())
                    .unwrap_or(f64::NAN)
            };
            let update = value("update");
            update.is_finite().then(|| UpdateMetrics {
                update: update as u64,
                global_step: value("global_step") as u64,
                episodic_return: value("episodic_return"),
                episodic_length: value("episodic_length"),
                success_rate: value("success_rate"),
                value_loss: value("value_loss"),
                policy_loss: value("policy_loss"),
                entropy: value("entropy"),
                approx_kl: value("approx_kl"),
                ..UpdateMetrics::default()
            })
        })
        .collect()
}

/// Picks a target along a ray (mm) in `env`'s region; returns it and how far it was
/// moved to land on the reachable wall (0 in free space).
pub fn pick(env: &NavEnv, origin: Vec3, dir: Vec3) -> Option<([f64; 3], f64)> {
    let o = origin.as_dvec3().to_array();
    let d = dir.as_dvec3().to_array();
    match env.region() {
        TargetRegion::Wall(targets) => {
            let wall = env.world().obstacle()?;
            let (hit, _) = wall.first_exit(o, d, 1e5)?;
            let snapped = targets.nearest(hit);
            let moved = (0..3)
                .map(|k| (snapped[k] - hit[k]).powi(2))
                .sum::<f64>()
                .sqrt();
            Some((snapped, moved))
        }
        TargetRegion::CylinderSide {
            radius_mm,
            z_range_mm,
        } => {
            // |o_xy + t d_xy| = r: the nearest root in front inside the z range.
            let (a, b, c) = (
                d[0] * d[0] + d[1] * d[1],
                2.0 * (o[0] * d[0] + o[1] * d[1]),
                o[0] * o[0] + o[1] * o[1] - radius_mm * radius_mm,
            );
            let disc = b * b - 4.0 * a * c;
            if a < 1e-12 || disc < 0.0 {
                return None;
            }
            let roots = [
                (-b - disc.sqrt()) / (2.0 * a),
                (-b + disc.sqrt()) / (2.0 * a),
            ];
            roots.into_iter().filter(|&t| t > 0.0).find_map(|t| {
                let p = [o[0] + t * d[0], o[1] + t * d[1], o[2] + t * d[2]];
                (z_range_mm[0]..=z_range_mm[1])
                    .contains(&p[2])
                    .then_some((p, 0.0))
            })
        }
        TargetRegion::Ball {
            center_mm,
            radius_mm,
        } => {
            let t = (0..3).map(|k| (center_mm[k] - o[k]) * d[k]).sum::<f64>();
            let p = [0, 1, 2].map(|k| o[k] + t * d[k]);
            let r = (0..3)
                .map(|k| (p[k] - center_mm[k]).powi(2))
                .sum::<f64>()
                .sqrt();
            (t > 0.0 && r <= *radius_mm).then_some((p, 0.0))
        }
    }
}

/// The scene's default camera: the distal sections and the target region.
pub fn default_camera(scene: &LoadedScene) -> Camera {
    let (yaw, pitch) = (0.9, 0.25);
    match scene.env.region() {
        // The reachable wall and the robot's free part: the region the targets come from.
        TargetRegion::Wall(targets) => {
            let (lo, hi) = targets.bounds();
            let (rlo, rhi) = bounds(scene.env.world().positions().iter().filter_map(|p| {
                let mm: [f64; 3] = (p * 1e3).into();
                (mm[2] < 0.0).then_some(mm)
            }));
            let f = |v: [f64; 3]| Vec3::from_array(v.map(|c| c as f32));
            Camera::framing_box(f(lo).min(rlo), f(hi).max(rhi), yaw, pitch)
        }
        // The free-space regions hang below the box (z = 0): frame from the box exit to
        // the region's bottom, so the distal sections and the region fill the view.
        TargetRegion::CylinderSide { z_range_mm, .. } => {
            let bottom = z_range_mm[0] as f32;
            Camera::framing(
                Vec3::new(0.0, 0.0, bottom / 2.0),
                -bottom / 2.0 + 10.0,
                yaw,
                pitch,
            )
        }
        TargetRegion::Ball {
            center_mm,
            radius_mm,
        } => {
            let bottom = (center_mm[2] - radius_mm) as f32;
            let c = Vec3::new(center_mm[0] as f32, center_mm[1] as f32, bottom / 2.0);
            Camera::framing(c, (-bottom / 2.0).max(*radius_mm as f32) + 10.0, yaw, pitch)
        }
    }
}

/// A camera on the whole robot, keeping the current angles.
fn robot_camera(env: &NavEnv, current: &Camera) -> Camera {
    let (lo, hi) = bounds(env.world().positions().iter().map(|p| (p * 1e3).into()));
    Camera::framing_box(lo, hi, current.yaw, current.pitch)
}

fn bounds(points: impl Iterator<Item = [f64; 3]>) -> (Vec3, Vec3) {
    let mut lo = Vec3::splat(f32::MAX);
    let mut hi = Vec3::splat(f32::MIN);
    for p in points {
        let v = Vec3::from_array(p.map(|c| c as f32));
        lo = lo.min(v);
        hi = hi.max(v);
    }
    (lo, hi)
}
