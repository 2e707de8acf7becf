//! The app's one frame as egui sees it: read the keyboard and the mouse, run
//! [`AppCore::frame`], lay out the panels and the plots, draw the 3D view through the
//! [`Viewport`](super::viewport) and show it. [`AppUi::frame`] is called by the window
//! (eframe) and by the headless runner alike; scripts inject keys and commands through
//! [`Injected`].
//!
//! This file holds the app around the core and the frame's outline; the side, status and
//! help panels are in `panels.rs`, the training plots in `plots.rs`, and the 3D view with
//! its mouse handling in `view.rs`.

mod panels;
mod plots;
mod view;

use super::core::{AppCore, Clock, Command, FrameInput};
use super::keys;
use super::platform;
use crate::rl::Task;
use egui::{Color32, Key, Rect};
use std::collections::{BTreeSet, VecDeque};
use std::sync::mpsc;
use std::time::Duration;

/// The GPU the 3D view draws with, and egui's renderer whose pass it draws in.
pub struct Gpu<'a> {
    /// Device.
    pub device: &'a wgpu::Device,
    /// egui's wgpu renderer (the 3D renderer lives in its callback resources).
    pub egui_renderer: &'a mut egui_wgpu::Renderer,
    /// Colour format of egui's target.
    pub format: wgpu::TextureFormat,
    /// The adapter rasterises on the CPU (llvmpipe): the view then starts at a lower
    /// resolution.
    pub software: bool,
}

/// Input a script adds to a frame, as if typed.
#[derive(Clone, Debug, Default)]
pub struct Injected {
    /// Keys held during the frame.
    pub keys_down: BTreeSet<String>,
    /// Keys pressed once this frame.
    pub pressed: Vec<Key>,
    /// Commands (clicks, scene changes, ...).
    pub commands: Vec<Command>,
}

/// The app's look: egui's dark theme with see-through panels. The window is cleared to
/// the panel colour instead ([`WINDOW_CLEAR`]), which looks the same and saves a software
/// rasteriser from shading every panel pixel (a third of the frame time on llvmpipe).
pub fn visuals() -> egui::Visuals {
    let mut v = egui::Visuals::dark();
    v.panel_fill = Color32::TRANSPARENT;
    v
}

/// The app's look on `ctx`: [`visuals`] and [`fonts`].
pub fn style(ctx: &egui::Context) {
    ctx.set_visuals(visuals());
    ctx.set_fonts(fonts());
}

/// The one typeface the app draws text in, egui's Ubuntu Light, for proportional and
/// monospaced text alike (the app shows no code), with egui's few icons behind it. egui's
/// own set adds Hack for monospace: 0.3 MB more for the browser to download, for no text
/// the app shows.
pub fn fonts() -> egui::FontDefinitions {
    use egui::{FontData, FontFamily, FontTweak};
    let icons = FontData::from_static(epaint_default_fonts::EGUI_ICONS).tweak(FontTweak {
        scale: 0.90, // as egui's own set has them
        ..Default::default()
    });
    let mut defs = egui::FontDefinitions::empty();
    let text = FontData::from_static(epaint_default_fonts::UBUNTU_LIGHT);
    defs.font_data.insert("Ubuntu-Light".into(), text.into());
    defs.font_data.insert("egui-icons".into(), icons.into());
    let chain = vec!["Ubuntu-Light".to_string(), "egui-icons".to_string()];
    defs.families
        .insert(FontFamily::Proportional, chain.clone());
    defs.families.insert(FontFamily::Monospace, chain);
    defs
}

/// The colour the window is cleared to: egui's dark panel fill (gamma-encoded RGB).
pub const WINDOW_CLEAR: [f64; 3] = [27.0 / 255.0, 27.0 / 255.0, 27.0 / 255.0];

/// One frame's work by part (s): the control steps, the trainer's slices, and the UI (the
/// panels' layout and the view's scene data). Drawing (egui's tessellation and wgpu's
/// rendering and presenting) is what is left of the frame's interval.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FrameParts {
    /// Control steps.
    pub simulation_s: f64,
    /// Trainer slices.
    pub trainer_s: f64,
    /// The UI.
    pub ui_s: f64,
}

/// Frames kept for the frame-rate display.
const FPS_WINDOW: usize = 60;

/// The app: its core plus what egui and the GPU need around it.
pub struct AppUi {
    /// The frame loop's state.
    pub core: AppCore,
    pending: Vec<Command>,
    /// A Ctrl+drag holds the mouse spring.
    grabbing: bool,
    /// Size of the 3D view in the last frame (physical pixels).
    pub view_px: [f32; 2],
    /// Where the 3D view sits in the window (points).
    pub view_rect: Rect,
    recent_frames: VecDeque<f64>,
    /// Time between consecutive frames (s), every frame since start.
    pub frame_intervals_s: Vec<f64>,
    /// Where each frame's own work went (the rest of its interval is drawing).
    pub frame_parts: Vec<FrameParts>,
    last_frame_at: Option<Duration>,
    /// Simulated time per frame (s) instead of the real interval (autotests), so a script
    /// gives the same steps on any machine.
    pub fixed_dt_s: Option<f64>,
    /// What a script adds to the next frame.
    pub injected: Injected,
    save_dir: String,
    load_dir: String,
    /// The recording "open recording" plays.
    recording_path: String,
    /// The scene the folder fields were named after.
    folders_for: Task,
    /// Draw the 3D view alone, without panels (`endonav render` without `--ui`).
    pub view_only: bool,
    /// Resolution of the 3D view relative to the window (0.25 to 1); `None` until the
    /// first frame picks 1 for a GPU and [`SOFTWARE_RENDER_SCALE`] for a CPU rasteriser.
    pub render_scale: Option<f32>,
    /// Status messages that arrive after their frame (the screenshot key's file is written
    /// when egui delivers the image): sent from there, shown at the next frame.
    late_status: (mpsc::Sender<String>, mpsc::Receiver<String>),
    /// Recordings dropped on the window or the page, as commands (the page reads files
    /// asynchronously).
    dropped: (mpsc::Sender<Command>, mpsc::Receiver<Command>),
}

/// The 3D view's resolution on a software rasteriser: 0.6 of the window's pixels each
/// way (a third of the fill work), copied up to the window without filtering.
pub const SOFTWARE_RENDER_SCALE: f32 = 0.6;

impl AppUi {
    /// The app around `core`.
    pub fn new(core: AppCore) -> Self {
        let kind = core.scene.kind;
        let save_dir = default_run_dir(kind);
        Self {
            core,
            pending: Vec::new(),
            grabbing: false,
            view_px: [0.0, 0.0],
            view_rect: Rect::NOTHING,
            recent_frames: VecDeque::new(),
            frame_intervals_s: Vec::new(),
            frame_parts: Vec::new(),
            last_frame_at: None,
            fixed_dt_s: None,
            injected: Injected::default(),
            load_dir: save_dir.clone(),
            recording_path: String::new(),
            save_dir,
            folders_for: kind,
            view_only: false,
            render_scale: None,
            late_status: mpsc::channel(),
            dropped: mpsc::channel(),
        }
    }

    /// Plays a recording's text back from the next frame, as if it had been dropped on the
    /// window (the page opens the one its URL names this way).
    pub fn play_recording_text(&mut self, name: String, text: String) {
        let text = text.into();
        self.pending.push(Command::PlayRecording { name, text });
    }

    /// Frames per second over the last frames.
    pub fn fps(&self) -> f64 {
        let n = self.recent_frames.len();
        let total: f64 = self.recent_frames.iter().sum();
        if n == 0 || total <= 0.0 {
            0.0
        } else {
            n as f64 / total
        }
    }

    /// One frame: input, the core's frame, panels, 3D view.
    pub fn frame(&mut self, ui: &mut egui::Ui, gpu: Option<Gpu<'_>>, clock: &dyn Clock) {
        // egui may run a frame's pass twice (it discards the first when a layout first
        // appears). The app's own frame runs on the first pass only; a later pass replays
        // the same input, so what the panels asked for is asked again.
        let first_pass = ui.ctx().current_pass_index() == 0;
        let start = clock.now();
        if first_pass {
            self.app_frame(ui.ctx(), clock);
        } else {
            self.pending.clear();
        }
        if self.folders_for != self.core.scene.kind {
            self.folders_for = self.core.scene.kind;
            self.save_dir = default_run_dir(self.folders_for);
            self.load_dir = self.save_dir.clone();
        }
        if !self.view_only {
            self.panels(ui);
        }
        self.view(ui, gpu, first_pass);
        if self.core.help && !self.view_only {
            self.help_window(ui.ctx());
        }
        platform::show_status(&self.core.status);
        if first_pass {
            let own_s = (clock.now() - start).as_secs_f64();
            let f = &self.core.last_frame;
            self.frame_parts.push(FrameParts {
                simulation_s: f.sim_s,
                trainer_s: f.train_s,
                ui_s: (own_s - f.sim_s - f.train_s).max(0.0),
            });
        }
    }

    /// Timing, input and the core's frame.
    fn app_frame(&mut self, ctx: &egui::Context, clock: &dyn Clock) {
        let now = clock.now();
        let real_dt = self.last_frame_at.map_or(0.0, |t| (now - t).as_secs_f64());
        self.last_frame_at = Some(now);
        if real_dt > 0.0 {
            self.frame_intervals_s.push(real_dt);
            self.recent_frames.push_back(real_dt);
            if self.recent_frames.len() > FPS_WINDOW {
                self.recent_frames.pop_front();
            }
        }
        while let Ok(message) = self.late_status.1.try_recv() {
            self.core.status = message;
        }
        self.core.fit_train_budget(real_dt);
        let input = self.collect_input(ctx, self.fixed_dt_s.unwrap_or(real_dt.min(0.25)));
        self.core.frame(&input, clock);
        if self.core.screenshot_requested {
            let late_status = self.late_status.0.clone();
            platform::save_key_screenshot(ctx, move |message| {
                let _ = late_status.send(message);
            });
        }
    }

    /// The frame's input: held keys and pressed keys (unless a text field has the
    /// keyboard), what the panels asked for, and what a script injected.
    /// Files dropped this frame become recordings to play: on the desktop by their path,
    /// on the page by their contents, read asynchronously.
    fn dropped_recordings(&self, ctx: &egui::Context) {
        for file in ctx.input(|i| i.raw.dropped_files.clone()) {
            #[cfg(not(target_arch = "wasm32"))]
            let _ = self
                .dropped
                .0
                .send(Command::OpenRecording(file.path().to_path_buf()));
            #[cfg(target_arch = "wasm32")]
            {
                let (commands, status) = (self.dropped.0.clone(), self.late_status.0.clone());
                wasm_bindgen_futures::spawn_local(async move {
                    let name = file.path().display().to_string();
                    match file.bytes_async().await {
                        Ok(bytes) => {
                            let text = String::from_utf8_lossy(&bytes).into();
                            let _ = commands.send(Command::PlayRecording { name, text });
                        }
                        Err(e) => {
                            let _ = status.send(format!("{name}: cannot read it: {e}"));
                        }
                    }
                });
            }
        }
    }

    fn collect_input(&mut self, ctx: &egui::Context, dt_s: f64) -> FrameInput {
        let typing = ctx.egui_wants_keyboard_input();
        let injected = std::mem::take(&mut self.injected);
        let keys = keys::held(|k| {
            injected.keys_down.contains(k.name()) || (!typing && ctx.input(|i| i.key_down(k)))
        });
        let mut commands = std::mem::take(&mut self.pending);
        if !typing {
            let pressed: Vec<Key> = ctx.input(|i| {
                i.events
                    .iter()
                    .filter_map(|e| match e {
                        egui::Event::Key {
                            key,
                            pressed: true,
                            repeat: false,
                            ..
                        } => Some(*key),
                        _ => None,
                    })
                    .collect()
            });
            commands.extend(pressed.into_iter().filter_map(keys::pressed));
        }
        commands.extend(injected.pressed.into_iter().filter_map(keys::pressed));
        commands.extend(injected.commands);
        self.dropped_recordings(ctx);
        commands.extend(self.dropped.1.try_iter());
        FrameInput {
            dt_s,
            keys,
            commands,
            viewport_px: self.view_px,
        }
    }
}

/// Where the panel proposes to save a run of `kind`.
fn default_run_dir(kind: Task) -> String {
    format!("runs/app-{}", kind.name())
}
