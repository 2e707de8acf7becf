//! The one seam between the desktop and the browser. Everything the two builds do
//! differently sits behind the same small API, implemented twice: `native.rs` (files, a
//! window, stderr) and `web.rs` (the page: its elements, the console, and the page's test
//! that takes screenshots). This file picks one of them for the target; nothing else in
//! the app asks which target it is built for.
//!
//! The API: whether the app runs in a browser ([`IN_BROWSER`]) and can read and write
//! files ([`HAS_FILE_SYSTEM`]); one line of log ([`log`]); the screenshot key
//! ([`save_key_screenshot`]); an autotest's screenshots ([`save_script_screenshot`],
//! [`screenshot_pending`]) and its end ([`finish_script`], with the report's
//! [`REPORT_MODE`]); the app's status line for the page's test ([`show_status`]; the
//! desktop shows it in the window only); the shipped files a scene needs ([`fetch_files`]:
//! built in on the desktop, fetched by the page). The desktop alone also writes PNG files and reports directly
//! ([`save_png`], [`write_report`], [`screenshot_path`]), for the headless runner and
//! `endonav render`.

#[cfg(not(target_arch = "wasm32"))]
mod native;
#[cfg(target_arch = "wasm32")]
pub mod web;

#[cfg(not(target_arch = "wasm32"))]
pub use native::{
    HAS_FILE_SYSTEM, IN_BROWSER, REPORT_MODE, fetch_files, finish_script, log, save_key_screenshot,
    save_script_screenshot, screenshot_pending, show_status,
};
#[cfg(not(target_arch = "wasm32"))]
pub use native::{save_png, save_recordings, screenshot_path, write_report};
#[cfg(target_arch = "wasm32")]
pub use web::{
    HAS_FILE_SYSTEM, IN_BROWSER, REPORT_MODE, fetch_files, finish_script, log, save_key_screenshot,
    save_script_screenshot, screenshot_pending, show_status,
};

/// Where the shipped files a scene needs stand ([`fetch_files`]).
#[derive(Clone, Debug, PartialEq)]
pub enum Files {
    /// All at hand.
    Ready,
    /// The page is still fetching some.
    Loading,
    /// One could not be fetched: why.
    Failed(String),
}
