//! The browser side of the platform seam: the page has no file system, so screenshots
//! are taken by the page's test (`web/test.sh`) when the app asks for one through the
//! `#autotest` element, the report is written into that element, and the log is the
//! console. The shipped files a scene needs (the policies, the stomach's wall) are fetched
//! from the bundle's `assets/` folder the first time a scene asks for them. The page helpers
//! the browser's start-up (`app::web`) uses are here too.

use super::Files;
use crate::app::error::AppError;
use crate::rl::shipped;
use std::cell::RefCell;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use wasm_bindgen::JsCast;

/// In a browser.
pub const IN_BROWSER: bool = true;
/// No file system: run folders are the desktop app's, the policies are fetched.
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

thread_local! {
    /// The shipped files being fetched (`None`) or that failed (why).
    static FETCHES: RefCell<HashMap<String, Option<String>>> = RefCell::new(HashMap::new());
}

/// Where `paths` (under `assets/`) stand; starts fetching those not asked for yet, each
/// from `assets/PATH` beside the page, into [`shipped::provide`]. A failed fetch is
/// reported once and tried again the next time it is asked for.
pub fn fetch_files(paths: &[String]) -> Files {
    if shipped::has_all(paths) {
        return Files::Ready;
    }
    FETCHES.with_borrow_mut(|fetches| {
        for path in paths.iter().filter(|p| shipped::file(p).is_none()) {
            match fetches.get(path) {
                Some(Some(_)) => {
                    // Said once; asking again (the scene chosen again) fetches it again.
                    let why = fetches.remove(path).flatten().unwrap_or_default();
                    return Files::Failed(format!("assets/{path}: {why}"));
                }
                Some(None) => {}
                None => {
                    fetches.insert(path.clone(), None);
                    let path = path.clone();
                    wasm_bindgen_futures::spawn_local(async move {
                        match fetch_bytes(&format!("assets/{path}")).await {
                            Ok(bytes) => {
                                shipped::provide(&path, bytes);
                                FETCHES.with_borrow_mut(|f| f.remove(&path));
                            }
                            Err(why) => {
                                FETCHES.with_borrow_mut(|f| f.insert(path, Some(why)));
                            }
                        }
                    });
                }
            }
        }
        Files::Loading
    })
}

/// Waits until `paths` are at hand, or says why one could not be fetched.
pub async fn fetched(paths: &[String]) -> Result<(), String> {
    loop {
        match fetch_files(paths) {
            Files::Ready => return Ok(()),
            Files::Failed(why) => return Err(why),
            Files::Loading => next_tick().await,
        }
    }
}

/// The response to a GET of `url` when it is a success, or why not.
async fn fetch(url: &str) -> Result<web_sys::Response, String> {
    let window = web_sys::window().ok_or("no window")?;
    let response = wasm_bindgen_futures::JsFuture::from(window.fetch_with_str(url))
        .await
        .map_err(|e| format!("cannot fetch it: {}", js_text(&e)))?
        .dyn_into::<web_sys::Response>()
        .map_err(|_| "the fetch gave no response".to_string())?;
    if !response.ok() {
        return Err(format!(
            "the server answered {} {}",
            response.status(),
            response.status_text()
        ));
    }
    Ok(response)
}

/// The text at `url`, or why it could not be fetched.
pub async fn fetch_text(url: &str) -> Result<String, String> {
    let text = fetch(url).await?.text().map_err(|e| js_text(&e))?;
    wasm_bindgen_futures::JsFuture::from(text)
        .await
        .map_err(|e| format!("cannot read it: {}", js_text(&e)))?
        .as_string()
        .ok_or_else(|| "it is not text".to_string())
}

/// The bytes at `url`, or why they could not be fetched.
async fn fetch_bytes(url: &str) -> Result<Vec<u8>, String> {
    let buffer = fetch(url).await?.array_buffer().map_err(|e| js_text(&e))?;
    let buffer = wasm_bindgen_futures::JsFuture::from(buffer)
        .await
        .map_err(|e| format!("cannot read it: {}", js_text(&e)))?;
    Ok(js_sys::Uint8Array::new(&buffer).to_vec())
}

/// A JS value as text (errors are usually strings or Error objects).
pub fn js_text(value: &wasm_bindgen::JsValue) -> String {
    value
        .as_string()
        .or_else(|| {
            value
                .dyn_ref::<js_sys::Error>()
                .map(|e| String::from(e.message()))
        })
        .unwrap_or_else(|| format!("{value:?}"))
}

/// Resolves on the next turn of the browser's event loop (so the page repaints).
pub async fn next_tick() {
    let promise = js_sys::Promise::new(&mut |resolve, _| {
        if let Some(w) = web_sys::window() {
            let _ = w.set_timeout_with_callback_and_timeout_and_arguments_0(&resolve, 0);
        }
    });
    let _ = wasm_bindgen_futures::JsFuture::from(promise).await;
}
