//! The window: eframe with its wgpu renderer runs [`AppUi::frame`] every frame (and an
//! autotest script, when one is given, the same way the headless runner does). The same
//! [`WindowApp`] runs in a desktop window (`app::run` opens it) and on the browser page's
//! canvas (`app::web`); where screenshots and the report go is the platform's
//! (`app::platform`).

use super::autotest::{Next, Runner, frame_stats_ms};
use super::core::SystemClock;
use super::platform;
use super::ui::{AppUi, Gpu};
use std::path::PathBuf;
use web_time::Instant;

/// An autotest running in the window.
pub struct WindowScript {
    /// The runner.
    pub runner: Runner,
    /// Where screenshots and the report go.
    pub out: PathBuf,
}

/// The eframe app around [`AppUi`]: the desktop window's and the browser page's.
pub struct WindowApp {
    app: AppUi,
    clock: SystemClock,
    script: Option<WindowScript>,
    shots: Vec<String>,
    /// Frames to run without script input after a screenshot request: egui captures a
    /// later frame, which must still show the same state.
    settle: u32,
}

/// Frames a screenshot waits in the window (egui captures "the next frame").
const SCREENSHOT_SETTLE_FRAMES: u32 = 2;

impl WindowApp {
    /// The app, with a script to run when given.
    pub fn new(app: AppUi, script: Option<WindowScript>) -> Self {
        Self {
            app,
            clock: SystemClock::default(),
            script,
            shots: Vec::new(),
            settle: 0,
        }
    }

    /// Feeds the script's next frame, screenshot or end to the app (one per frame: a
    /// screenshot is taken of a later frame, so the script then waits a few frames).
    fn step_script(&mut self, ctx: &egui::Context) {
        if platform::screenshot_pending() {
            return; // the page's test is taking the screenshot: stay frozen
        }
        if self.settle > 0 {
            self.settle -= 1;
            if self.settle > 0 {
                return; // still frozen: the screenshot's frame is being drawn
            }
            self.app.core.frozen = false;
        }
        let Some(s) = &mut self.script else { return };
        if self.app.core.waiting_for_files() {
            return; // the page is fetching a scene's files: the script holds still
        }
        match s.runner.next(&mut self.app) {
            Next::Frame => {}
            Next::Screenshot(name) => {
                let path = s.out.join(format!("{name}.png"));
                self.shots.push(path.display().to_string());
                platform::save_script_screenshot(ctx, path, &name);
                self.settle = SCREENSHOT_SETTLE_FRAMES;
                self.app.core.frozen = true;
            }
            Next::Done => {
                // The browser has no files to write the session's recordings to.
                #[cfg(not(target_arch = "wasm32"))]
                let recordings = {
                    self.app.core.stop_recording();
                    platform::save_recordings(&self.app.core.recordings, &s.out)
                        .unwrap_or_else(|e| vec![format!("not saved: {e}")])
                };
                #[cfg(target_arch = "wasm32")]
                let recordings: Vec<String> = Vec::new();
                let report = serde_json::json!({
                    "mode": platform::REPORT_MODE,
                    "frame_time": frame_stats_ms(&self.app.frame_intervals_s),
                    "screenshots": self.shots,
                    "recordings": recordings,
                    "log": s.runner.log,
                });
                platform::finish_script(ctx, &s.out, &report);
                self.script = None;
            }
        }
    }
}

impl eframe::App for WindowApp {
    fn ui(&mut self, ui: &mut egui::Ui, frame: &mut eframe::Frame) {
        let started = Instant::now();
        // egui may run a frame's pass twice; the script advances once per frame.
        if ui.ctx().current_pass_index() == 0 {
            self.step_script(ui.ctx());
        }
        match frame.wgpu_render_state() {
            Some(rs) => {
                let mut renderer = rs.renderer.write();
                let gpu = Gpu {
                    device: &rs.device,
                    egui_renderer: &mut renderer,
                    format: rs.target_format,
                    software: rs.adapter.get_info().device_type == wgpu::DeviceType::Cpu,
                };
                self.app.frame(ui, Some(gpu), &self.clock);
            }
            None => self.app.frame(ui, None, &self.clock),
        }
        match self.app.core.worker_frame_period() {
            Some(period) => ui
                .ctx()
                .request_repaint_after(period.saturating_sub(started.elapsed())),
            None => ui.ctx().request_repaint(),
        }
    }

    fn clear_color(&self, _visuals: &egui::Visuals) -> [f32; 4] {
        let [r, g, b] = super::ui::WINDOW_CLEAR.map(|c| c as f32);
        [r, g, b, 1.0]
    }
}
