//! The frame loop's state and its one step, [`AppCore::frame`], with no window, GPU or
//! egui: each frame applies the input (held keys and discrete commands), advances the
//! simulation by the control steps the elapsed time calls for (teleoperation or the policy
//! toward the clicked target), advances training (natively a worker thread trains and the
//! frame reads its progress; in the browser the frame runs the trainer within a time
//! budget), and records what the panels and plots show. The window, the headless runner and the
//! tests all drive this same function; time comes in through a [`Clock`] so tests can
//! simulate it.
//!
//! This file holds the state and the frame's outline; the input vocabulary is in
//! `input.rs`, the control steps and the policy's runs (a clicked target, the Fig. 8
//! circle) in `driving.rs`, training (its budget, start, save and load) in `training.rs`
//! and the run with its worker thread in `session.rs`,
//! and the picking and camera geometry in `framing.rs`. Those files add to [`AppCore`];
//! none of them is needed to read this one.

mod driving;
mod framing;
pub mod grab;
mod input;
mod session;
mod training;

pub use framing::{default_camera, pick, tip_camera};
pub use input::{Clock, Command, FrameInput, HeldKeys, Mode, SystemClock};
pub use session::{TrainerProgress, TrainingSession};
pub use training::{
    HIDDEN_TARGET_FPS, TARGET_FPS, WEB_SLOW_DRAWING_TRAINING_FPS, WORKER_TRAINING_FPS,
};

use super::error::AppError;
use super::platform;
use super::scene::{SceneStatics, add_cut_data, scene_of, target_marker};
use super::scenes::{self, LoadedScene};
use crate::render::{Camera, RouteMarker, SceneData, SpringMarker, ViewMode, ViewOptions};
use crate::rl::recording::{Recorder, Recording, Replayer};
use crate::rl::{NavEnv, StepResult, Task};
use std::collections::VecDeque;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// A policy driving the tip to one target, or along a route of points.
#[derive(Clone, Debug, PartialEq)]
struct PolicyRun {
    steps: u32,
    /// What the route is.
    kind: RouteKind,
    /// The route's points, in order (empty for one target).
    route: Vec<[f64; 3]>,
    next_point: usize,
    /// Tip-target distance (mm) when each route point was left.
    errors: Vec<f64>,
}

/// What a policy run follows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum RouteKind {
    /// One target (a click, a random target).
    Target,
    /// The Fig. 8 circle.
    Circle,
    /// Waypoints added by Shift+click.
    Waypoints,
}

impl RouteKind {
    /// Its name in the status line.
    fn name(self) -> &'static str {
        match self {
            Self::Target => "target",
            Self::Circle => "Fig. 8 circle",
            Self::Waypoints => "waypoints",
        }
    }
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

/// The tip camera: whether and how it is shown.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TipView {
    /// Its picture-in-picture is shown.
    pub shown: bool,
    /// The main view shows it instead of the scene camera (`render --camera tip`).
    pub main: bool,
    /// Horizontal field of view (degrees).
    pub fov_deg: f32,
}

impl Default for TipView {
    /// Hidden, 120° (a common endoscope's field of view).
    fn default() -> Self {
        Self {
            shown: false,
            main: false,
            fov_deg: 120.0,
        }
    }
}

/// Tip trail length (control steps).
const TRAIL_LEN: usize = 400;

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
    /// The tip camera's view.
    pub tip: TipView,
    /// The mouse spring pulling on the robot (Ctrl+drag), if any.
    pub grab: Option<grab::Grab>,
    /// The recording of the control steps, while one runs.
    recorder: Option<Recorder>,
    /// Recordings finished in this session (a scene switch ends one and starts the next).
    pub recordings: Vec<Recording>,
    /// A recording being played back, which then drives the control steps.
    playback: Option<Replayer>,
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
    /// Train on a worker thread while the window draws (native); else the frame runs the
    /// trainer's slices within its budget (the browser, which has no threads).
    pub train_on_worker: bool,
    /// Threads the next run's worker steps environments on (every core by default: the
    /// worker only takes what drawing leaves).
    pub train_threads: usize,
    /// The training run, if one was started.
    pub training: Option<TrainingSession>,
    /// Seed for the next training run.
    pub train_seed: u64,
    /// Step budget of the next training run.
    pub train_steps: u64,
    /// A one-line message for the status bar: what the last command did, or why it
    /// failed (every error of a command, a load or a save ends up here, once).
    pub status: String,
    /// The last pick's snap distance to the reachable wall (mm).
    pub last_pick_snap_mm: Option<f64>,
    stomach_path: Option<PathBuf>,
    next_random_target: u64,
    /// Timing of the last frame.
    pub last_frame: FrameStats,
    /// Commands waiting for a scene's files (see [`AppCore::waiting_for_files`]).
    waiting: Vec<Command>,
}

impl AppCore {
    /// Loads `kind` (with a user wall for the stomach).
    pub fn new(kind: Task, stomach: Option<&Path>) -> Result<Self, AppError> {
        let scene = scenes::load(kind, stomach)?;
        let template = scene.env.clone();
        let camera = default_camera(&scene.env);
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
            tip: TipView::default(),
            grab: None,
            recorder: None,
            recordings: Vec::new(),
            playback: None,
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
            train_on_worker: !super::platform::IN_BROWSER,
            train_threads: crate::rl::environment::thread_count(0),
            training: None,
            train_seed: 1,
            train_steps: 250_000,
            status,
            last_pick_snap_mm: None,
            stomach_path: stomach.map(Path::to_path_buf),
            next_random_target: 1,
            last_frame: FrameStats::default(),
            waiting: Vec::new(),
        })
    }

    /// The environment the view shows: the first training environment while training
    /// with the view on, else the app's own.
    pub fn shown_env(&self) -> &NavEnv {
        match &self.training {
            Some(t) if self.mode == Mode::Training && t.show_env => &t.view_env,
            _ => &self.scene.env,
        }
    }

    /// Tip-target distance of the shown environment (mm).
    pub fn distance_mm(&self) -> f64 {
        self.shown_env().distance_mm()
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
        let waiting = std::mem::take(&mut self.waiting);
        let mut commands = waiting.iter().chain(&input.commands);
        while let Some(c) = commands.next() {
            let result = match self.files_for(c) {
                platform::Files::Ready => self.apply(c, input.viewport_px),
                platform::Files::Loading => {
                    self.waiting = std::iter::once(c).chain(commands).cloned().collect();
                    break;
                }
                platform::Files::Failed(why) => Err(AppError::Page(why)),
            };
            if let Err(e) = result {
                self.status = e.to_string();
            }
        }
        if self.mode == Mode::Training {
            stats.train_s = self.train_frame(clock);
        } else {
            if let Some(t) = &mut self.training {
                t.hold();
            }
            let start = clock.now();
            stats.sim_steps = self.sim_frame(input);
            stats.sim_s = (clock.now() - start).as_secs_f64();
        }
        self.last_frame = stats;
        stats
    }

    /// Whether commands wait for shipped files the page is still fetching (the browser
    /// build: another scene's policies or wall); they run, in order, once the files are in.
    pub fn waiting_for_files(&self) -> bool {
        !self.waiting.is_empty()
    }

    /// Where the files stand that `command` needs (a scene's, in the browser build, where
    /// the page fetches them; the status line says when they are being fetched).
    fn files_for(&mut self, command: &Command) -> platform::Files {
        let scene = command.scene_to_load();
        let Some(task) = scene.filter(|t| *t != self.scene.kind) else {
            return platform::Files::Ready;
        };
        let files = platform::fetch_files(&scenes::files_of(task));
        if files == platform::Files::Loading {
            self.status = format!("{}: downloading the scene's files…", task.name());
        }
        files
    }

    /// Carries out one command; what it cannot do comes back as the error the status
    /// line shows.
    fn apply(&mut self, command: &Command, viewport: [f32; 2]) -> Result<(), AppError> {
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
            Command::ResetCamera => self.camera = default_camera(&self.scene.env),
            Command::FrameRobot => {
                self.camera = framing::robot_camera(self.shown_env(), &self.camera);
            }
            Command::ToggleTipView => self.tip.shown = !self.tip.shown,
            Command::GrabStart { x, y } => self.grab_start(*x, *y, viewport)?,
            Command::GrabMove { x, y } => {
                let camera = self.camera;
                if let Some(g) = &mut self.grab {
                    g.drag_to(&camera, *x, *y, viewport);
                }
            }
            Command::GrabEnd => self.release_grab(),
            Command::ToggleRecording => self.toggle_recording()?,
            Command::OpenRecording(path) => {
                let recording = crate::rl::recording::load(path)?;
                self.play_recording(recording, &path.display().to_string())?;
            }
            Command::PlayRecording { name, text } => {
                let recording = crate::rl::recording::parse(text, Path::new(name))?;
                self.play_recording(recording, name)?;
            }
            Command::ToggleHelp => self.help = !self.help,
            Command::Screenshot => self.screenshot_requested = true,
            Command::SetMode(m) => self.set_mode(*m)?,
            Command::SetScene(k) => self.set_scene(*k)?,
            Command::Click { x, y } => self.click(*x, *y, viewport)?,
            Command::AddWaypoint { x, y } => self.add_waypoint(*x, *y, viewport)?,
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
            Command::SetTrainThreads(n) => self.train_threads = (*n).max(1),
            Command::ShowTrainingEnv(show) => {
                if let Some(t) = &mut self.training {
                    t.show_env = *show;
                }
            }
        }
        Ok(())
    }

    fn set_mode(&mut self, mode: Mode) -> Result<(), AppError> {
        if mode == Mode::Training && self.training.is_none() {
            return Err(AppError::Refused(
                "start training from the panel (or the T key) first".into(),
            ));
        }
        if mode != Mode::Policy {
            self.run = None;
        }
        self.mode = mode;
        Ok(())
    }

    /// Loads another scene, keeping the view, the speed and the training budget; a
    /// training run of the old scene is closed (the status says so).
    fn set_scene(&mut self, kind: Task) -> Result<(), AppError> {
        if kind == self.scene.kind {
            return Ok(());
        }
        let fresh = Self::new(kind, self.stomach_path.as_deref())?;
        let (view, speed, budget, tip) = (self.view, self.speed, self.train_budget, self.tip);
        let recording = self.recorder.as_ref().map(|r| r.source().to_string());
        self.stop_recording();
        let recordings = std::mem::take(&mut self.recordings);
        let dropped = self.training.as_ref().map(|t| t.progress.global_step);
        let old = self.scene.kind;
        *self = fresh;
        self.view = view;
        self.speed = speed;
        self.train_budget = budget;
        self.tip = tip;
        self.recordings = recordings;
        if let Some(source) = recording {
            self.start_recording(&source);
        }
        if let Some(steps) = dropped {
            self.status = format!(
                "{}: the training run of {} ({steps} steps) was closed; save a run before switching to keep it",
                kind.name(),
                old.name()
            );
        }
        Ok(())
    }

    /// What the renderer draws this frame.
    pub fn scene_data(&self) -> SceneData {
        let env = self.shown_env();
        let mut data = scene_of(env.world(), &self.scene.statics);
        if self.view.mode == ViewMode::Cut {
            add_cut_data(&mut data, env.world(), &self.scene.statics);
        }
        data.target = self.show_target.then(|| target_marker(env));
        data.route = self
            .run
            .as_ref()
            .filter(|r| !r.route.is_empty())
            .map(|r| RouteMarker {
                points_mm: r.route.iter().map(|p| p.map(|v| v as f32)).collect(),
                passed: r.next_point.saturating_sub(1),
                closed: r.kind == RouteKind::Circle,
            });
        if std::ptr::eq(env, &self.scene.env) {
            data.tip_trail_mm = self.trail.iter().copied().collect();
            data.spring = self.grab.as_ref().map(|g| SpringMarker {
                anchor_mm: g.anchor_mm(env.world()).map(|v| v as f32),
                mouse_mm: g.mouse_mm.map(|v| v as f32),
            });
        }
        data
    }

    /// Starts recording the control steps from here (see [`crate::rl::recording`]). The
    /// robot must be at rest with the reset's seed known: a fresh scene is, otherwise the
    /// robot is reset first.
    pub fn start_recording(&mut self, source: &str) {
        self.stop_recording();
        let fresh = self.scene.env.world().steps() == 0;
        if !fresh {
            self.reset_robot();
        }
        let policy = Some(self.scene.policy_source.clone()).filter(|_| self.scene.policy.is_some());
        self.recorder = Some(Recorder::start(
            source,
            self.scene.kind,
            self.stomach_path.as_deref(),
            &self.scene.env,
            0,
            policy,
        ));
    }

    /// Ends the running recording (kept in [`AppCore::recordings`]); returns how many
    /// steps it holds.
    pub fn stop_recording(&mut self) -> Option<usize> {
        let r = self.recorder.take()?;
        let steps = r.steps();
        self.recordings.push(r.finish());
        Some(steps)
    }

    /// The record button: start, or stop and save to `recordings/SCENE-SECONDS.json`.
    fn toggle_recording(&mut self) -> Result<(), AppError> {
        let Some(steps) = self.stop_recording() else {
            self.start_recording("app");
            self.status = "recording from rest (the robot was reset)".into();
            return Ok(());
        };
        let recording = self.recordings.last().expect("just finished");
        if !crate::app::platform::HAS_FILE_SYSTEM {
            return Err(AppError::Refused(format!(
                "recording of {steps} steps kept: the browser page cannot save files"
            )));
        }
        let secs = web_time::SystemTime::now()
            .duration_since(web_time::UNIX_EPOCH)
            .map_or(0, |d| d.as_secs());
        let path =
            PathBuf::from("recordings").join(format!("{}-{secs}.json", self.scene.kind.name()));
        crate::util::fs::create_dir(Path::new("recordings"))?;
        crate::rl::recording::save(&path, recording)?;
        self.status = format!(
            "recording of {steps} steps saved to {} (endonav replay {0})",
            path.display()
        );
        Ok(())
    }

    /// Loads a recording's scene and plays it back from the next control step.
    fn play_recording(&mut self, recording: Recording, name: &str) -> Result<(), AppError> {
        if recording.task != self.scene.kind {
            self.set_scene(recording.task)?;
        }
        let env = crate::rl::recording::environment(&recording)?;
        self.scene.statics = SceneStatics::new(env.world(), Some(env.region()));
        self.scene.env = env;
        self.stop_recording();
        self.run = None;
        self.grab = None;
        self.trail.clear();
        self.mode = Mode::Teleop;
        self.paused = false;
        self.status = format!("playing {name}: {} steps", recording.tip_mm.len());
        self.playback = Some(Replayer::new(recording));
        Ok(())
    }

    /// Whether a recording is being played back.
    pub fn playing_back(&self) -> bool {
        self.playback.is_some()
    }

    /// Whether a recording runs.
    pub fn recording(&self) -> bool {
        self.recorder.is_some()
    }

    /// Grabs the robot's surface under pixel `(x, y)` (the app's own robot: not while the
    /// view shows a training environment).
    fn grab_start(&mut self, x: f32, y: f32, viewport: [f32; 2]) -> Result<(), AppError> {
        if !std::ptr::eq(self.shown_env(), &self.scene.env) {
            return Err(AppError::Refused(
                "the mouse spring pulls the app's robot: leave training mode first".into(),
            ));
        }
        self.grab = grab::Grab::start(self.scene.env.world(), &self.camera, x, y, viewport);
        if self.grab.is_none() {
            return Err(AppError::Refused(
                "Ctrl+drag: no robot under the mouse".into(),
            ));
        }
        Ok(())
    }

    /// Lets go of the robot.
    pub(super) fn release_grab(&mut self) {
        if self.grab.take().is_some() {
            // An empty list is always accepted.
            let _ = self.scene.env.set_external_forces(&[]);
        }
    }

    /// The mouse spring's force on the robot now (N), while it pulls.
    pub fn grab_force_n(&self) -> Option<[f64; 3]> {
        let g = self.grab.as_ref()?;
        Some(g.force_n(self.scene.env.world()))
    }

    /// The tip camera for a view of `aspect` (width / height), on the shown robot.
    pub fn tip_camera(&self, aspect: f32) -> Camera {
        tip_camera(self.shown_env(), self.tip.fov_deg, aspect)
    }

    /// The drawing options of the tip camera's view.
    pub fn tip_view_options(&self) -> ViewOptions {
        ViewOptions {
            mode: crate::render::ViewMode::Surface,
            show_region: false,
            endoscope: true,
            ..self.view
        }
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
