//! The desktop app's two ways in: [`run_window`] opens the app (`cargo run --release`),
//! [`run_autotest`] drives it through a script (`endonav --autotest`), in the window or
//! headless, and writes the report. The browser's way in is `app::web`.

use super::autotest::{Next, Runner, Script, frame_stats_ms};
use super::core::{AppCore, SystemClock};
use super::error::AppError;
use super::headless::HeadlessApp;
use super::platform::{save_png, save_recordings, write_report};
use super::ui::AppUi;
use super::window::{WindowApp, WindowScript};
use crate::rl::Task;
use crate::util::fs::create_dir;
use std::path::Path;
use web_time::Instant;

/// Opens the app (`cargo run --release`): the free-cylinder scene with π1.
pub fn run_window(scene: Task, stomach: Option<&Path>) -> Result<(), AppError> {
    let core = AppCore::new(scene, stomach)?;
    open_window(AppUi::new(core), None)
}

/// Runs an autotest script in the window or headless; returns the report's path.
pub fn run_autotest(
    script_path: &Path,
    out: &Path,
    headless: bool,
    scene: Task,
    stomach: Option<&Path>,
) -> Result<String, AppError> {
    let script = read_script(script_path)?;
    create_dir(out)?;
    let mut app = AppUi::new(AppCore::new(scene, stomach)?);
    app.fixed_dt_s = Some(app.core.scene.env.world().model().config.control_dt_s);
    // Every session is recorded: `OUT/recording-K.json`, one per scene it visits.
    app.core.start_recording("autotest");
    let report_path = out.join("autotest.json");
    let _ = std::fs::remove_file(&report_path);
    if headless {
        run_headless(app, script, out)?;
    } else {
        let script = WindowScript {
            runner: Runner::new(script),
            out: out.to_path_buf(),
        };
        open_window(app, Some(script))?;
        if !report_path.is_file() {
            return Err(AppError::WindowClosed);
        }
    }
    Ok(report_path.display().to_string())
}

/// Reads and parses an autotest script; errors name the file.
fn read_script(path: &Path) -> Result<Script, AppError> {
    let text = std::fs::read_to_string(path).map_err(|source| AppError::ScriptUnreadable {
        path: path.to_path_buf(),
        source,
    })?;
    Script::parse(&text).map_err(|e| AppError::Script {
        path: path.to_path_buf(),
        source: Box::new(e),
    })
}

/// The script in an offscreen window of the size it asks for; writes `OUT/autotest.json`
/// with the screenshots beside it.
fn run_headless(app: AppUi, script: Script, out: &Path) -> Result<(), AppError> {
    let (w, h) = script.size().unwrap_or((1280, 800));
    let mut headless = HeadlessApp::new(app, w, h)?;
    let mut runner = Runner::new(script);
    let clock = SystemClock::default();
    let mut frame_s = Vec::new();
    let mut shots = Vec::new();
    loop {
        match runner.next(&mut headless.app) {
            Next::Frame => {
                let start = Instant::now();
                headless.frame(&clock);
                // Paced as the window is while a worker trains.
                if let Some(period) = headless.app.core.worker_frame_period() {
                    std::thread::sleep(period.saturating_sub(start.elapsed()));
                }
                frame_s.push(start.elapsed().as_secs_f64());
                if headless.app.core.screenshot_requested {
                    // The screenshot key, headless: the window goes beside the report.
                    let path = out.join(format!("key-screenshot-{}.png", shots.len()));
                    shots.push(save_window(&headless, &path)?);
                }
            }
            Next::Screenshot(name) => {
                shots.push(save_window(&headless, &out.join(format!("{name}.png")))?);
            }
            Next::Done => break,
        }
    }
    headless.app.core.stop_recording();
    let recordings = save_recordings(&headless.app.core.recordings, out)?;
    let report = serde_json::json!({
        "mode": "headless",
        "adapter": headless.adapter(),
        "window_px": [w, h],
        "frame_time": frame_stats_ms(&frame_s),
        "screenshots": shots,
        "recordings": recordings,
        "log": runner.log,
    });
    write_report(out, &report)
}

/// Saves the offscreen window as a PNG at `path`; returns the path, for the report.
fn save_window(headless: &HeadlessApp, path: &Path) -> Result<String, AppError> {
    let (w, h, rgba) = headless.read_window()?;
    save_png(path, w, h, &rgba)?;
    Ok(path.display().to_string())
}

/// Opens the window around `app` and runs until it closes.
fn open_window(app: AppUi, script: Option<WindowScript>) -> Result<(), AppError> {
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
            super::ui::style(&cc.egui_ctx);
            Ok(Box::new(WindowApp::new(app, script)))
        }),
    )
    .map_err(|e| AppError::Window(e.to_string()))
}
