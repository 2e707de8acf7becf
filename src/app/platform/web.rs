//! The browser side of the platform seam: the page has no file system, so screenshots
//! are taken by the page's test (`web/test.sh`) when the app asks for one through the
//! `#autotest` element, the report is written into that element, and the log is the
//! console. The page helpers the browser's start-up (`app::web`) uses are here too.

use crate::app::error::AppError;
use std::path::{Path, PathBuf};

/// In a browser.
pub const IN_BROWSER: bool = true;
/// No file system: run folders are the desktop app's, the policies are built in.
pub const HAS_FILE_SYSTEM: bool = false;
/// The `mode` of the page's autotest report.
pub const REPORT_MODE: &str = "browser";

/// One console line.
pub fn log(line: &str) {
    web_sys::console::log_1(&line.into());
}

/// The screenshot key: the page cannot save files, so it points at the browser's own
/// (in the log and in `note`, the status line).
pub fn save_key_screenshot(_ctx: &egui::Context, note: impl FnOnce(String) + Send + 'static) {
    let message = "screenshots: use the browser's (the page has no file system)";
    log(message);
    note(message.to_string());
}

/// An autotest's `screenshot NAME`: asks the page's test for it (`#autotest[data-shot]`);
/// the app holds still until the test has taken it and removed the attribute.
pub fn save_script_screenshot(_ctx: &egui::Context, _path: PathBuf, name: &str) {
    if let Some(el) = element("autotest") {
        let _ = el.set_attribute("data-shot", name);
    }
    log(&format!("autotest: screenshot {name}"));
}

/// The app's status line into the page's hidden `#app-status` (when it changed), where the
/// page's test reads how a recording played back.
pub fn show_status(status: &str) {
    thread_local! {
        static SHOWN: std::cell::RefCell<String> = const { std::cell::RefCell::new(String::new()) };
    }
    SHOWN.with_borrow_mut(|shown| {
        if shown != status {
            status.clone_into(shown);
            set_text("app-status", status);
        }
    });
}

/// Whether a requested screenshot has not been taken yet.
pub fn screenshot_pending() -> bool {
    element("autotest").is_some_and(|el| el.has_attribute("data-shot"))
}

/// The end of the page's autotest: the report goes to `#autotest` (marked done) and to
/// the console.
pub fn finish_script(_ctx: &egui::Context, _out: &Path, report: &serde_json::Value) {
    let text = report.to_string();
    if let Some(el) = element("autotest") {
        el.set_text_content(Some(&text));
        let _ = el.set_attribute("data-done", "1");
    }
    log(&format!("autotest: done {text}"));
}

/// The page's document.
pub fn document() -> Result<web_sys::Document, AppError> {
    web_sys::window()
        .and_then(|w| w.document())
        .ok_or_else(|| AppError::Page("no document".into()))
}

/// The page's element with id `id`, if there is one.
pub fn element(id: &str) -> Option<web_sys::Element> {
    document().ok().and_then(|d| d.get_element_by_id(id))
}

/// Sets the text of the page's element `id` (when it has one).
pub fn set_text(id: &str, text: &str) {
    if let Some(el) = element(id) {
        el.set_text_content(Some(text));
    }
}
