//! What comes into a frame: the time (through a [`Clock`], so tests can simulate it), the
//! keys held ([`HeldKeys`]), the discrete requests of keys, clicks and panels
//! ([`Command`]), all bundled as one [`FrameInput`]; and the [`Mode`] those requests
//! switch between.

use crate::render::ViewMode;
use crate::rl::{Action, Task};
use std::path::PathBuf;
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
    /// Show or hide the tip camera's picture-in-picture.
    ToggleTipView,
    /// Ctrl+press: grab the robot's surface under viewport pixel `(x, y)` with the mouse
    /// spring.
    GrabStart {
        /// Pixels from the left of the view.
        x: f32,
        /// Pixels from the top of the view.
        y: f32,
    },
    /// Drag the spring's end to viewport pixel `(x, y)`.
    GrabMove {
        /// Pixels from the left of the view.
        x: f32,
        /// Pixels from the top of the view.
        y: f32,
    },
    /// Release the robot.
    GrabEnd,
    /// Start recording the control steps (from rest), or stop and save the recording to
    /// `recordings/`.
    ToggleRecording,
    /// Play a recording back in the view, step by step, in place of the keys and the
    /// policy (its scene is loaded).
    OpenRecording(std::path::PathBuf),
    /// Play a recording's text back (a file dropped on the window or the page), named for
    /// messages.
    PlayRecording {
        /// The file's name.
        name: String,
        /// Its contents.
        text: std::sync::Arc<str>,
    },
    /// Show or hide the help overlay.
    ToggleHelp,
    /// Save a screenshot (the runner does the saving).
    Screenshot,
    /// Switch mode.
    SetMode(Mode),
    /// Load another scene.
    SetScene(Task),
    /// A click in the 3D view at pixel `(x, y)`: pick a target there.
    Click {
        /// Pixel column from the left.
        x: f32,
        /// Pixel row from the top.
        y: f32,
    },
    /// A Shift+click in the 3D view at pixel `(x, y)`: add the point there to the policy's
    /// route of waypoints, which it follows in order.
    AddWaypoint {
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
    /// Draw the training environment (true) or hide it (false).
    ShowTrainingEnv(bool),
    /// Threads of the next training run (the run does not depend on them).
    SetTrainThreads(usize),
}

impl Command {
    /// The scene the command loads, if it loads one (a recording of another scene loads
    /// that scene; one that does not parse loads none, and the command says why).
    pub fn scene_to_load(&self) -> Option<Task> {
        match self {
            Command::SetScene(k) => Some(*k),
            Command::PlayRecording { name, text } => {
                crate::rl::recording::parse(text, std::path::Path::new(name))
                    .ok()
                    .map(|r| r.task)
            }
            _ => None,
        }
    }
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
