//! The window: eframe with its wgpu renderer runs [`AppUi::frame`] every frame (and an
//! autotest script, when one is given, the same way the headless runner does). The same
//! [`WindowApp`] runs in a desktop window ([`run`]) and on the browser page's canvas
//! (`app::web`); only where screenshots and the report go differs.

use super::autotest::{Next, Runner, frame_stats_ms};
use super::core::SystemClock;
use super::ui::{AppUi, Gpu};
use std::path::PathBuf;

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
    #[cfg_attr(target_arch = "wasm32", allow(unused_variables))] // ctx: screenshots, close
    fn step_script(&mut self, ctx: &egui::Context) {
        #[cfg(target_arch = "wasm32")]
        if super::web::shot_pending() {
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
        match s.runner.next(&mut self.app) {
            Next::Frame => {}
            Next::Screenshot(name) => {
                let path = s.out.join(format!("{name}.png"));
                self.shots.push(path.display().to_string());
                // In the browser the page's test takes it (the page cannot write files).
                #[cfg(target_arch = "wasm32")]
                super::web::request_shot(&name);
                #[cfg(not(target_arch = "wasm32"))]
                save_screenshot(ctx, path);
                self.settle = SCREENSHOT_SETTLE_FRAMES;
                self.app.core.frozen = true;
            }
            Next::Done => {
                let report = serde_json::json!({
                    "mode": if cfg!(target_arch = "wasm32") { "browser" } else { "window" },
                    "frame_time": frame_stats_ms(&self.app.frame_intervals_s),
                    "screenshots": self.shots,
                    "log": s.runner.log,
                });
                #[cfg(not(target_arch = "wasm32"))]
                {
                    if let Err(e) = super::write_report(&s.out, &report) {
                        eprintln!("autotest: {e}");
                    }
                    ctx.send_viewport_cmd(egui::ViewportCommand::Close);
                }
                #[cfg(target_arch = "wasm32")]
                super::web::report(&report);
                self.script = None;
            }
        }
    }
}

impl eframe::App for WindowApp {
    fn ui(&mut self, ui: &mut egui::Ui, frame: &mut eframe::Frame) {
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
        ui.ctx().request_repaint();
    }

    fn clear_color(&self, _visuals: &egui::Visuals) -> [f32; 4] {
        let [r, g, b] = super::ui::WINDOW_CLEAR.map(|c| c as f32);
        [r, g, b, 1.0]
    }
}

/// Saves the window as it is drawn a frame later (egui's screenshot) to `path`.
#[cfg(not(target_arch = "wasm32"))]
fn save_screenshot(ctx: &egui::Context, path: PathBuf) {
    ctx.request_screenshot(move |image| {
        let [w, h] = image.size;
        let rgba: Vec<u8> = image.pixels.iter().flat_map(|c| c.to_array()).collect();
        if let Err(e) = super::save_png(&path, w as u32, h as u32, &rgba) {
            eprintln!("autotest: {e}");
        }
    });
}

/// Opens the window around `app` and runs until it closes.
#[cfg(not(target_arch = "wasm32"))]
pub fn run(app: AppUi, script: Option<WindowScript>) -> Result<(), String> {
    let options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_title("endonav")
            .with_inner_size([1280.0, 800.0]),
        renderer: eframe::Renderer::Wgpu,
        // As headless: dithering costs a software rasteriser and changes screenshots.
        dithering: false,
        // The frame loop paces itself (the sim by elapsed time, training by its budget);
        // waiting for vertical sync would only take time from the trainer.
        wgpu_options: egui_wgpu::WgpuConfiguration {
            surface: egui_wgpu::SurfaceConfig {
                present_mode: wgpu::PresentMode::AutoNoVsync,
                desired_maximum_frame_latency: Some(2),
            },
            ..Default::default()
        },
        ..Default::default()
    };
    eframe::run_native(
        "endonav",
        options,
        Box::new(move |cc| {
            cc.egui_ctx.set_visuals(super::ui::visuals());
            Ok(Box::new(WindowApp::new(app, script)))
        }),
    )
    .map_err(|e| format!("cannot open the window: {e}"))
}
