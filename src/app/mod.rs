//! The glue between the simulator, the learning code and the renderer, and the interactive
//! app built from them. [`scene`] turns a world into the renderer's plain data; [`core`]
//! is the frame loop's state and step (no window, GPU or egui); [`ui`] is the egui frame
//! around it; [`window`] runs it in a window (eframe), [`headless`] offscreen, and
//! [`autotest`] drives either through a script. In the browser, [`web`] starts the same
//! window code on the page's canvas; only start-up, files and screenshots differ there.

pub mod autotest;
pub mod core;
pub mod keys;
pub mod scene;
pub mod scenes;
pub mod ui;
pub mod viewport;
pub mod window;

#[cfg(not(target_arch = "wasm32"))]
pub mod headless;
#[cfg(target_arch = "wasm32")]
pub mod web;

#[cfg(not(target_arch = "wasm32"))]
pub use native::*;

#[cfg(not(target_arch = "wasm32"))]
mod native {
    use super::autotest::{Next, Runner, Script, frame_stats_ms};
    use super::core::{AppCore, SystemClock};
    use super::headless::HeadlessApp;
    use super::scenes::SceneKind;
    use super::ui::AppUi;
    use std::path::{Path, PathBuf};
    use web_time::Instant;

    /// Writes an RGBA8 image as PNG, atomically (temp file, then rename).
    pub fn save_png(path: &Path, width: u32, height: u32, rgba: &[u8]) -> Result<(), String> {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir)
                .map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
        }
        let tmp = path.with_extension("png.partial");
        let write = || -> Result<(), String> {
            let file = std::fs::File::create(&tmp).map_err(|e| e.to_string())?;
            let mut encoder = png::Encoder::new(std::io::BufWriter::new(file), width, height);
            encoder.set_color(png::ColorType::Rgba);
            encoder.set_depth(png::BitDepth::Eight);
            let mut writer = encoder.write_header().map_err(|e| e.to_string())?;
            writer.write_image_data(rgba).map_err(|e| e.to_string())?;
            writer.finish().map_err(|e| e.to_string())
        };
        let done = write().and_then(|()| std::fs::rename(&tmp, path).map_err(|e| e.to_string()));
        if let Err(e) = done {
            let _ = std::fs::remove_file(&tmp);
            return Err(format!("cannot write {}: {e}", path.display()));
        }
        Ok(())
    }

    /// Where the screenshot key saves: `screenshots/endonav-<unix seconds>-<n>.png`.
    pub fn screenshot_path() -> PathBuf {
        use std::sync::atomic::{AtomicU32, Ordering};
        static COUNT: AtomicU32 = AtomicU32::new(0);
        let secs = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_secs());
        let n = COUNT.fetch_add(1, Ordering::Relaxed);
        PathBuf::from("screenshots").join(format!("endonav-{secs}-{n}.png"))
    }

    /// Writes `DIR/autotest.json` atomically.
    pub fn write_report(dir: &Path, report: &serde_json::Value) -> Result<(), String> {
        std::fs::create_dir_all(dir)
            .map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
        let text = serde_json::to_string_pretty(report).map_err(|e| e.to_string())? + "\n";
        crate::cli::run_folder::write_atomically(&dir.join("autotest.json"), &text)
            .map_err(|e| e.message)
    }

    /// Opens the app (`cargo run --release`): the free-cylinder scene with π1.
    pub fn run_window(scene: SceneKind, stomach: Option<&Path>) -> Result<(), String> {
        let core = AppCore::new(scene, stomach)?;
        super::window::run(AppUi::new(core), None)
    }

    /// Runs an autotest script in the window or headless; returns the report's path.
    pub fn run_autotest(
        script_path: &Path,
        out: &Path,
        headless: bool,
        scene: SceneKind,
        stomach: Option<&Path>,
    ) -> Result<String, String> {
        let text = std::fs::read_to_string(script_path)
            .map_err(|e| format!("--autotest {}: {e}", script_path.display()))?;
        let script = Script::parse(&text).map_err(|e| format!("{}: {e}", script_path.display()))?;
        std::fs::create_dir_all(out)
            .map_err(|e| format!("cannot create {}: {e}", out.display()))?;
        let mut app = AppUi::new(AppCore::new(scene, stomach)?);
        app.fixed_dt_s = Some(app.core.scene.env.world().model().config.control_dt_s);
        let report_path = out.join("autotest.json");
        let _ = std::fs::remove_file(&report_path);
        if !headless {
            let script = super::window::WindowScript {
                runner: Runner::new(script),
                out: out.to_path_buf(),
            };
            super::window::run(app, Some(script))?;
            if !report_path.is_file() {
                return Err("the window closed before the script ended: no autotest.json".into());
            }
            return Ok(report_path.display().to_string());
        }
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
                    frame_s.push(start.elapsed().as_secs_f64());
                    if headless.app.core.screenshot_requested {
                        // The screenshot key, headless: the window goes beside the report.
                        let path = out.join(format!("key-screenshot-{}.png", shots.len()));
                        let (w, h, rgba) = headless.read_window()?;
                        save_png(&path, w, h, &rgba)?;
                        shots.push(path.display().to_string());
                    }
                }
                Next::Screenshot(name) => {
                    let path = out.join(format!("{name}.png"));
                    let (w, h, rgba) = headless.read_window()?;
                    save_png(&path, w, h, &rgba)?;
                    shots.push(path.display().to_string());
                }
                Next::Done => break,
            }
        }
        let report = serde_json::json!({
            "mode": "headless",
            "adapter": headless.adapter(),
            "window_px": [w, h],
            "frame_time": frame_stats_ms(&frame_s),
            "screenshots": shots,
            "log": runner.log,
        });
        write_report(out, &report)?;
        Ok(report_path.display().to_string())
    }
}
