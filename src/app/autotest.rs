//! `endonav --autotest SCRIPT --out DIR [--headless]`: the real app driven by a script,
//! one instruction per line (`#` starts a comment):
//!
//! ```text
//! size 1280 800          window size (headless; first line only)
//! scene stomach          free-cylinder, free-sphere, stomach or stomach-deep
//! mode policy            teleop, policy or training
//! view cut               surface, tets or cut
//! hold Q 30              hold keys (Q, or Q+ArrowUp) for 30 frames
//! press Space            press a key for one frame
//! frames 60              run frames with no input
//! click 640 360          click the 3D view at a pixel (from its top-left corner)
//! click-point 0,25,-150  click where a world point (mm) appears
//! waypoint-point 0,25,-150  Shift+click there: add a waypoint to the policy's route
//! grab-point 0,0,-112    Ctrl+press where a world point appears: grab the robot there
//! drag-point 20,0,-112   drag the mouse spring's end to where a world point appears
//! release                let go of the robot
//! open-recording FILE    play a recording back (its scene loaded) in place of keys and policy
//! target 0,25,-150       set the target directly
//! wait-policy 200        run frames until the policy reaches or gives up (at most 200)
//! train 200              start training (from the loaded policy) and run 200 frames
//! train-scratch 200      the same from scratch
//! seed 7                 seed of the next training run
//! train-threads 1        threads of the next training run's worker (default: every core)
//! training-env hidden    hide (or show) the training environment: training gets more time
//! resolution 1           3D view resolution relative to the window (0.25 to 1)
//! screenshot NAME        save DIR/NAME.png (the whole window)
//! bench 300              time 300 control steps of a copy of the scene, back to back
//! real-time              from here on frames advance by the real clock, not 1/30 s
//! ```
//!
//! Every frame advances 1/30 s of simulated time at speed 1 (one control step), whatever
//! the machine, so a script gives the same run everywhere, in the window and headless.
//! Training frames are the exception: the trainer runs on a worker thread by wall time (in
//! the browser, for a share of each frame), so how far it gets in N frames depends on the
//! machine. After each instruction the runner logs the robot's state; the report
//! (`DIR/autotest.json`) has that log, the screenshots, and the frame-time median and p95.

use super::core::{Command, Mode};
use super::error::AppError;
use super::keys;
use super::ui::AppUi;
use crate::render::ViewMode;
use crate::rl::Task;
use crate::util::units::{per_s_from_ms, s_to_ms};
use glam::Vec3;
use serde_json::{Value, json};
use std::{fmt::Debug, str::FromStr};

/// What an instruction does at a world point's pixel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PointAction {
    /// Click: set the target.
    Click,
    /// Shift+click: add a waypoint.
    Waypoint,
    /// Ctrl+press: grab the robot with the mouse spring.
    Grab,
    /// Drag the spring's end there.
    Drag,
}

/// One instruction of a script.
#[derive(Clone, Debug, PartialEq)]
pub enum Instr {
    /// Window size (headless).
    Size(u32, u32),
    /// A command for one frame.
    Command(Command),
    /// Hold keys for frames.
    Hold(Vec<String>, u32),
    /// Press a key for one frame.
    Press(String),
    /// Frames without input.
    Frames(u32),
    /// Act on the pixel where a world point appears.
    ClickPoint([f64; 3], PointAction),
    /// Frames until the policy run ends (at most).
    WaitPolicy(u32),
    /// Start training and run frames.
    Train {
        /// From the loaded policy.
        from_policy: bool,
        /// Frames.
        frames: u32,
    },
    /// Seed of the next training run.
    Seed(u64),
    /// 3D view resolution.
    Resolution(f32),
    /// Save a screenshot.
    Screenshot(String),
    /// Time control steps of a copy of the scene's environment (logs steps per second).
    Bench(u32),
    /// Frames advance by the real clock from here on.
    RealTime,
}

/// A parsed script: instructions with their line numbers.
#[derive(Clone, Debug, PartialEq)]
pub struct Script {
    /// (line number, source text, instruction).
    pub lines: Vec<(usize, String, Instr)>,
}

/// Coordinates beyond this (mm) are typing mistakes, not places the robot could go.
pub const MAX_COORD_MM: f64 = 10_000.0;

/// A point `X,Y,Z` (mm) within ±[`MAX_COORD_MM`].
fn point(s: &str) -> Result<[f64; 3], AppError> {
    let v: Vec<f64> = s
        .split(',')
        .map(|c| {
            c.trim()
                .parse::<f64>()
                .map_err(|_| AppError::Input(format!("'{s}' is not X,Y,Z")))
        })
        .collect::<Result<_, _>>()?;
    match v.as_slice() {
        [x, y, z] if v.iter().all(|c| c.is_finite() && c.abs() <= MAX_COORD_MM) => Ok([*x, *y, *z]),
        _ => Err(AppError::Input(format!(
            "'{s}' is not X,Y,Z (three numbers within ±{MAX_COORD_MM} mm)"
        ))),
    }
}

/// A frame count (or a size) of instruction `what`.
fn count(s: Option<&str>, what: &str) -> Result<u32, AppError> {
    let s = s.ok_or_else(|| AppError::Input(format!("{what} needs a number")))?;
    s.parse::<u32>()
        .map_err(|_| AppError::Input(format!("'{s}' is not a frame count")))
}

/// The number `s` if it lies in lo..=hi; else an error naming the instruction and range.
fn number_in<T: FromStr + PartialOrd + Debug>(
    s: Option<&str>,
    lo: T,
    hi: T,
    what: &str,
) -> Result<T, AppError> {
    let error = AppError::Input(format!("{what} needs a number from {lo:?} to {hi:?}"));
    s.and_then(|s| s.parse().ok())
        .filter(|v| *v >= lo && *v <= hi)
        .ok_or(error)
}

impl Script {
    /// Parses a script; errors name the line. `size` may only be the first instruction.
    pub fn parse(text: &str) -> Result<Self, AppError> {
        let mut lines: Vec<(usize, String, Instr)> = Vec::new();
        for (i, raw) in text.lines().enumerate() {
            let line = raw.split('#').next().unwrap_or("").trim();
            if line.is_empty() {
                continue;
            }
            let at_line = |e| AppError::ScriptLine {
                line: i + 1,
                source: Box::new(e),
            };
            let instr = parse_line(line).map_err(at_line)?;
            if matches!(instr, Instr::Size(..)) && !lines.is_empty() {
                let misplaced = AppError::Input("size must be the first instruction".into());
                return Err(at_line(misplaced));
            }
            lines.push((i + 1, line.to_string(), instr));
        }
        Ok(Self { lines })
    }

    /// The window size it asks for, if any.
    pub fn size(&self) -> Option<(u32, u32)> {
        self.lines.iter().find_map(|(_, _, i)| match i {
            Instr::Size(w, h) => Some((*w, *h)),
            _ => None,
        })
    }
}

/// How many arguments each instruction takes.
fn arity(head: &str) -> Option<usize> {
    Some(match head {
        "size" | "hold" | "click" => 2,
        "real-time" | "release" => 0,
        "scene" | "mode" | "view" | "press" | "frames" | "click-point" | "waypoint-point"
        | "grab-point" | "drag-point" | "open-recording" | "target" | "wait-policy" | "train"
        | "train-scratch" | "seed" | "train-threads" | "resolution" | "screenshot" | "bench"
        | "training-env" => 1,
        _ => return None,
    })
}

/// One instruction, its arguments checked.
fn parse_line(line: &str) -> Result<Instr, AppError> {
    let mut words = line.split_whitespace();
    let head = words.next().unwrap_or("");
    let arg = words.next();
    let rest: Vec<&str> = words.collect();
    let given = usize::from(arg.is_some()) + rest.len();
    match arity(head) {
        None => return Err(AppError::Input(format!("unknown instruction '{head}'"))),
        Some(n) if n != given => {
            return Err(AppError::Input(format!(
                "'{head}' takes {n} argument{}, not {given}",
                if n == 1 { "" } else { "s" }
            )));
        }
        Some(_) => {}
    }
    fn need<'a>(head: &str, a: Option<&'a str>) -> Result<&'a str, AppError> {
        a.ok_or_else(|| AppError::Input(format!("'{head}' needs an argument")))
    }
    Ok(match head {
        "size" => {
            let w = count(arg, "size")?;
            let h = count(rest.first().copied(), "size")?;
            if !(64..=8192).contains(&w) || !(64..=8192).contains(&h) {
                return Err(AppError::Input(
                    "size must be 64..8192 pixels each way".into(),
                ));
            }
            Instr::Size(w, h)
        }
        "scene" => Instr::Command(Command::SetScene(
            Task::parse_scene(need(head, arg)?).map_err(AppError::Input)?,
        )),
        "mode" => Instr::Command(Command::SetMode(match need(head, arg)? {
            "teleop" => Mode::Teleop,
            "policy" => Mode::Policy,
            "training" => Mode::Training,
            other => {
                return Err(AppError::Input(format!(
                    "unknown mode '{other}' (teleop, policy, training)"
                )));
            }
        })),
        "view" => Instr::Command(Command::SetView(ViewMode::parse(need(head, arg)?)?)),
        "hold" => {
            let names: Vec<String> = need(head, arg)?.split('+').map(str::to_string).collect();
            for n in &names {
                keys::parse(n)?;
            }
            Instr::Hold(names, count(rest.first().copied(), "hold")?)
        }
        "press" => {
            let name = need(head, arg)?;
            keys::parse(name)?;
            Instr::Press(name.to_string())
        }
        "frames" => Instr::Frames(count(arg, "frames")?),
        "click" => {
            let px = |s: Option<&str>| {
                s.and_then(|v| v.parse::<f32>().ok())
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| AppError::Input("click needs X Y pixels".into()))
            };
            Instr::Command(Command::Click {
                x: px(arg)?,
                y: px(rest.first().copied())?,
            })
        }
        "click-point" => Instr::ClickPoint(point(need(head, arg)?)?, PointAction::Click),
        "waypoint-point" => Instr::ClickPoint(point(need(head, arg)?)?, PointAction::Waypoint),
        "grab-point" => Instr::ClickPoint(point(need(head, arg)?)?, PointAction::Grab),
        "drag-point" => Instr::ClickPoint(point(need(head, arg)?)?, PointAction::Drag),
        "release" => Instr::Command(Command::GrabEnd),
        "open-recording" => Instr::Command(Command::OpenRecording(need(head, arg)?.into())),
        "target" => Instr::Command(Command::SetTarget(point(need(head, arg)?)?)),
        "wait-policy" => Instr::WaitPolicy(count(arg, "wait-policy")?),
        "train" | "train-scratch" => Instr::Train {
            from_policy: head == "train",
            frames: count(arg, head)?,
        },
        "seed" => Instr::Seed(
            need(head, arg)?
                .parse()
                .map_err(|_| AppError::Input("seed needs a whole number".into()))?,
        ),
        "train-threads" => Instr::Command(Command::SetTrainThreads(number_in(arg, 1, 64, head)?)),
        "resolution" => Instr::Resolution(number_in(arg, 0.25, 1.0, head)?),
        "bench" => Instr::Bench(count(arg, "bench")?.max(1)),
        "training-env" => Instr::Command(Command::ShowTrainingEnv(match need(head, arg)? {
            "shown" => true,
            "hidden" => false,
            other => return Err(AppError::Input(format!("not shown or hidden: '{other}'"))),
        })),
        "real-time" => Instr::RealTime,
        "screenshot" => {
            let name = need(head, arg)?;
            if name.contains(['/', '\\']) || name.starts_with('.') {
                return Err(AppError::Input(format!(
                    "screenshot name '{name}' must be a plain file name"
                )));
            }
            Instr::Screenshot(name.to_string())
        }
        other => return Err(AppError::Input(format!("unknown instruction '{other}'"))),
    })
}

/// What the driver does next.
#[derive(Clone, Debug, PartialEq)]
pub enum Next {
    /// Run one frame (input is injected).
    Frame,
    /// Save a screenshot named so.
    Screenshot(String),
    /// The script is over.
    Done,
}

/// Steps a script through the app, frame by frame.
pub struct Runner {
    script: Script,
    index: usize,
    frames_left: u32,
    started: bool,
    frames: u64,
    /// Frame intervals recorded when the current instruction began.
    intervals_at_start: usize,
    /// Control steps per second of the last `bench` (for its log entry).
    bench: Option<f64>,
    /// State after each instruction.
    pub log: Vec<Value>,
}

impl Runner {
    /// A runner at the start of `script`.
    pub fn new(script: Script) -> Self {
        Self {
            script,
            index: 0,
            frames_left: 0,
            started: false,
            frames: 0,
            intervals_at_start: 0,
            bench: None,
            log: Vec::new(),
        }
    }

    /// Prepares the next frame's input, or names the next non-frame action.
    pub fn next(&mut self, app: &mut AppUi) -> Next {
        loop {
            let Some((_, _, instr)) = self.script.lines.get(self.index).cloned() else {
                return Next::Done;
            };
            if !self.started {
                self.started = true;
                self.intervals_at_start = app.frame_intervals_s.len();
                self.frames_left = match &instr {
                    Instr::Hold(_, n) | Instr::Frames(n) | Instr::WaitPolicy(n) => *n,
                    Instr::Train { frames, .. } => *frames,
                    Instr::Command(_) | Instr::Press(_) | Instr::ClickPoint(..) => 1,
                    Instr::Size(..)
                    | Instr::Seed(_)
                    | Instr::Screenshot(_)
                    | Instr::Resolution(_)
                    | Instr::Bench(_)
                    | Instr::RealTime => 0,
                };
                match &instr {
                    Instr::Seed(s) => app.core.train_seed = *s,
                    Instr::RealTime => app.fixed_dt_s = None,
                    Instr::Bench(n) => self.bench = Some(app.core.bench_steps(*n)),
                    Instr::Resolution(r) => app.render_scale = Some(*r),
                    Instr::Screenshot(_) if self.frames == 0 => {
                        // Nothing is drawn before the first frame: draw one.
                        self.started = false;
                        self.frames += 1;
                        return Next::Frame;
                    }
                    Instr::Screenshot(name) => {
                        self.finish(app);
                        return Next::Screenshot(name.clone());
                    }
                    Instr::Train { from_policy, .. } => {
                        let from_policy = *from_policy && app.core.scene.policy.is_some();
                        app.injected
                            .commands
                            .push(Command::StartTraining { from_policy });
                    }
                    _ => {}
                }
            }
            let waiting_done = matches!(instr, Instr::WaitPolicy(_))
                && self.frames_left > 0
                && !app.core.policy_running();
            if self.frames_left == 0 || waiting_done {
                self.finish(app);
                continue;
            }
            self.frames_left -= 1;
            self.frames += 1;
            match &instr {
                Instr::Hold(names, _) => app.injected.keys_down.extend(names.iter().cloned()),
                Instr::Press(name) => {
                    if let Ok(k) = keys::parse(name) {
                        app.injected.pressed.push(k);
                    }
                }
                Instr::Command(c) => app.injected.commands.push(c.clone()),
                Instr::ClickPoint(p, action) => {
                    let [w, h] = app.view_px;
                    let at = Vec3::from_array(p.map(|v| v as f32));
                    match app.core.camera.project(at, w, h) {
                        Some([x, y]) => app.injected.commands.push(match action {
                            PointAction::Click => Command::Click { x, y },
                            PointAction::Waypoint => Command::AddWaypoint { x, y },
                            PointAction::Grab => Command::GrabStart { x, y },
                            PointAction::Drag => Command::GrabMove { x, y },
                        }),
                        None => app.core.status = format!("{p:?} is behind the camera"),
                    }
                }
                _ => {}
            }
            return Next::Frame;
        }
    }

    fn finish(&mut self, app: &AppUi) {
        if let Some((line, text, _)) = self.script.lines.get(self.index) {
            let mut entry = state_entry(*line, text, self.frames, app);
            let during = app
                .frame_intervals_s
                .get(self.intervals_at_start..)
                .unwrap_or(&[]);
            if during.len() >= 10 {
                entry["frame_time"] = frame_stats_ms(during);
                entry["frame_parts_ms"] = frame_parts_ms(app, self.intervals_at_start);
            }
            // (+ 0.0: an empty f64 sum is -0.0)
            entry["wall_s"] = json!(round(during.iter().sum::<f64>() + 0.0));
            if let Some(rate) = self.bench.take() {
                entry["bench_steps_per_s"] = json!(round(rate));
            }
            self.log.push(entry);
        }
        self.index += 1;
        self.started = false;
    }

    /// Frames run so far.
    pub fn frames(&self) -> u64 {
        self.frames
    }
}

fn round(v: f64) -> f64 {
    (v * 1e4).round() / 1e4
}

/// What a script can check after an instruction.
fn state_entry(line: usize, text: &str, frames: u64, app: &AppUi) -> Value {
    let core = &app.core;
    let env = core.shown_env();
    let world = env.world();
    let training = core.training.as_ref().map(|t| {
        json!({
            "global_step": t.progress.global_step,
            "updates": t.progress.updates,
            "plot_points": t.metrics.len(),
            "running": t.running,
        })
    });
    json!({
        "line": line,
        "instruction": text,
        "frames": frames,
        "scene": core.scene.kind.name(),
        "mode": core.mode.name(),
        "view": core.view.mode.name(),
        "tip_mm": world.tip_mm().map(round),
        "target_mm": env.target_mm().map(round),
        "distance_mm": round(core.distance_mm()),
        "tendons_mm": world.tendon_values_mm().map(round),
        "insert_mm": round(world.insert_mm()),
        "sim_steps": world.steps(),
        "contacts": world.contacts().len(),
        "spring_force_n": core.grab_force_n().map(|f| f.map(|v| (v * 1e4).round() / 1e4)),
        "policy_running": core.policy_running(),
        "training": training,
        "status": core.status,
    })
}

/// Medians (ms) of the frames' parts from interval `from` on: simulation, trainer, UI,
/// and drawing (the rest of each interval). The interval that ends as frame k starts is
/// frame k − 1's: its work and its drawing.
fn frame_parts_ms(app: &AppUi, from: usize) -> Value {
    let pairs: Vec<(f64, super::ui::FrameParts)> = app
        .frame_intervals_s
        .iter()
        .enumerate()
        .skip(from)
        .filter_map(|(k, dt)| Some((*dt, *app.frame_parts.get(k)?)))
        .collect();
    type Part = dyn Fn(&(f64, super::ui::FrameParts)) -> f64;
    let median = |f: &Part| {
        let mut v: Vec<f64> = pairs.iter().map(f).collect();
        v.sort_by(f64::total_cmp);
        v.get(v.len() / 2).map_or(0.0, |m| round(s_to_ms(*m)))
    };
    // Means too: the control steps fall on some frames only (30 a second), so the median
    // frame may take none.
    let mean = |f: &Part| {
        let n = pairs.len().max(1) as f64;
        round(s_to_ms(pairs.iter().map(f).sum::<f64>() / n))
    };
    let sim: &Part = &|(_, p)| p.simulation_s;
    let trainer: &Part = &|(_, p)| p.trainer_s;
    let ui: &Part = &|(_, p)| p.ui_s;
    let drawing: &Part = &|(dt, p)| (dt - p.simulation_s - p.trainer_s - p.ui_s).max(0.0);
    let parts = |stat: &dyn Fn(&Part) -> f64| {
        json!({
            "simulation": stat(sim),
            "trainer": stat(trainer),
            "ui": stat(ui),
            "drawing": stat(drawing),
        })
    };
    json!({ "median": parts(&median), "mean": parts(&mean) })
}

/// Median and 95th percentile (ms) of frame times (s).
pub fn frame_stats_ms(times_s: &[f64]) -> Value {
    if times_s.is_empty() {
        return json!(null);
    }
    let mut t: Vec<f64> = times_s.iter().map(|s| s_to_ms(*s)).collect();
    t.sort_by(f64::total_cmp);
    let median = crate::util::median(&t);
    let p95 = t[((t.len() as f64 * 0.95).ceil() as usize).clamp(1, t.len()) - 1];
    json!({
        "frames": t.len(),
        "median_ms": round(median),
        "p95_ms": round(p95),
        "fps_at_median": round(per_s_from_ms(median.max(1e-9))),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_browser_script_parses_with_its_timing_instructions() {
        let s = Script::parse(include_str!("../../web/autotest.txt")).unwrap();
        let instrs: Vec<&Instr> = s.lines.iter().map(|(_, _, i)| i).collect();
        assert!(instrs.contains(&&Instr::Bench(300)));
        assert!(instrs.contains(&&Instr::RealTime));
    }

    #[test]
    fn a_script_parses_and_bad_lines_name_themselves() {
        let s = Script::parse(
            "size 640 480\n# c\nhold Q+ArrowUp 3 # pull\nclick-point 0,25,-150\nscreenshot a\n",
        )
        .unwrap();
        assert_eq!(s.size(), Some((640, 480)));
        assert_eq!(s.lines.len(), 4);
        assert_eq!(
            s.lines[1].2,
            Instr::Hold(vec!["Q".into(), "ArrowUp".into()], 3)
        );
        for (bad, why) in [
            ("hold Qq 3", "unknown key"),
            ("frames x", "frame count"),
            ("click-point 1,2", "X,Y,Z"),
            ("screenshot ../x", "plain file name"),
            ("jump", "unknown instruction"),
            ("frames 2 3", "takes 1 argument, not 2"),
            ("size 640 480", "first instruction"),
            ("target 1e300,0,0", "within"),
            ("scene moon", "unknown scene"),
            ("bench", "takes 1 argument, not 0"),
            ("real-time 3", "takes 0 arguments"),
        ] {
            let e = Script::parse(&format!("frames 1\n{bad}"))
                .unwrap_err()
                .to_string();
            assert!(
                e.starts_with("script line 2:") && e.contains(why),
                "{bad}: {e}"
            );
        }
    }

    #[test]
    fn frame_statistics_are_the_median_and_the_95th_percentile() {
        let t: Vec<f64> = (1..=100)
            .map(|i| crate::util::units::ms_to_s(f64::from(i)))
            .collect();
        let s = frame_stats_ms(&t);
        assert_eq!(s["median_ms"], 50.5);
        assert_eq!(s["p95_ms"], 95.0);
    }
}
