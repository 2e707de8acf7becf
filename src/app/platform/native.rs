//! The desktop side of the platform seam: screenshots and reports are files (written
//! atomically), the log is stderr, and a windowed autotest closes its window when done.

use crate::app::error::AppError;
use crate::util::fs::{create_dir, write_atomically_with};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Not in a browser.
pub const IN_BROWSER: bool = false;
/// Run folders, policy folders and `assets/` can be read and written.
pub const HAS_FILE_SYSTEM: bool = true;
/// The `mode` of a windowed autotest's report.
pub const REPORT_MODE: &str = "window";

/// The shipped files are built in: always ready.
pub fn fetch_files(_paths: &[String]) -> super::Files {
    super::Files::Ready
}

/// One line on stderr.
pub fn log(line: &str) {
    eprintln!("{line}");
}

/// The screenshot key: the window as drawn a frame later, saved at [`screenshot_path`];
/// what became of it goes to the log and to `note` (the status line).
pub fn save_key_screenshot(ctx: &egui::Context, note: impl FnOnce(String) + Send + 'static) {
    ctx.request_screenshot(|image| {
        let path = screenshot_path();
        let message = match save_image(&path, &image) {
            Ok(()) => format!("screenshot saved to {}", path.display()),
            Err(e) => format!("screenshot not saved: {e}"),
        };
        log(&message);
        note(message);
    });
}

/// An autotest's `screenshot NAME`: the window as drawn a frame later, saved to `path`.
pub fn save_script_screenshot(ctx: &egui::Context, path: PathBuf, _name: &str) {
    ctx.request_screenshot(move |image| {
        if let Err(e) = save_image(&path, &image) {
            log(&format!("autotest: {e}"));
        }
    });
}

/// The app's status line, for a test outside the app: the window shows it, nothing more.
pub fn show_status(_status: &str) {}

/// Whether a screenshot is still being taken elsewhere: never on the desktop (egui takes
/// it within the frames the script waits).
pub fn screenshot_pending() -> bool {
    false
}

/// The end of a windowed autotest: writes `OUT/autotest.json` and closes the window.
pub fn finish_script(ctx: &egui::Context, out: &Path, report: &serde_json::Value) {
    if let Err(e) = write_report(out, report) {
        log(&format!("autotest: {e}"));
    }
    ctx.send_viewport_cmd(egui::ViewportCommand::Close);
}

/// Writes an RGBA8 image as PNG, atomically (temp file, then rename); creates its folder.
pub fn save_png(path: &Path, width: u32, height: u32, rgba: &[u8]) -> Result<(), AppError> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        create_dir(dir)?;
    }
    write_atomically_with(path, |out| {
        let mut encoder = png::Encoder::new(out, width, height);
        encoder.set_color(png::ColorType::Rgba);
        encoder.set_depth(png::BitDepth::Eight);
        let mut writer = encoder.write_header().map_err(std::io::Error::other)?;
        writer
            .write_image_data(rgba)
            .map_err(std::io::Error::other)?;
        writer.finish().map_err(std::io::Error::other)
    })?;
    Ok(())
}

/// An egui screenshot as PNG.
fn save_image(path: &Path, image: &egui::ColorImage) -> Result<(), AppError> {
    let [w, h] = image.size;
    let rgba: Vec<u8> = image.pixels.iter().flat_map(|c| c.to_array()).collect();
    save_png(path, w as u32, h as u32, &rgba)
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

/// Writes a session's recordings to `OUT/recording-K.json`; returns their paths, for the
/// autotest's report.
pub fn save_recordings(
    recordings: &[crate::rl::recording::Recording],
    out: &Path,
) -> Result<Vec<String>, AppError> {
    let mut paths = Vec::new();
    for (k, r) in recordings.iter().enumerate() {
        let path = out.join(format!("recording-{}.json", k + 1));
        crate::rl::recording::save(&path, r)?;
        paths.push(path.display().to_string());
    }
    Ok(paths)
}

/// Writes `DIR/autotest.json` atomically (creating `DIR`).
pub fn write_report(dir: &Path, report: &serde_json::Value) -> Result<(), AppError> {
    create_dir(dir)?;
    write_atomically_with(&dir.join("autotest.json"), |out| {
        serde_json::to_writer_pretty(&mut *out, report)?;
        out.write_all(b"\n")
    })?;
    Ok(())
}
