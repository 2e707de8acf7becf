//! The browser build's start-up (`web/`, built with trunk): the same [`AppCore`], panels and
//! renderer as the desktop app, run by eframe on the page's canvas with wgpu (WebGPU where
//! the browser has it, WebGL2 otherwise). Everything runs on the page's main thread: the
//! simulator steps and the trainer's slices fit inside each frame as they do on the
//! desktop. Progress and errors go to the page's `#status` element, the mesh size to
//! `#mesh`, and with `?autotest=1` the app runs `web/autotest.txt` and writes its report to
//! `#autotest` (and the console), where `web/test.sh` reads it.

use super::autotest::{Runner, Script};
use super::core::AppCore;
use super::scenes::SceneKind;
use super::ui::AppUi;
use super::window::{WindowApp, WindowScript};
use wasm_bindgen::JsCast;

/// The script `?autotest=1` runs.
const AUTOTEST_SCRIPT: &str = include_str!("../../web/autotest.txt");

/// The page's canvas (`web/index.html`).
const CANVAS_ID: &str = "endonav_canvas";

/// Starts the app on the page; failures end up on the page, readable.
pub fn start() {
    wasm_bindgen_futures::spawn_local(async {
        if let Err(e) = run().await {
            fail(&e);
        }
    });
}

async fn run() -> Result<(), String> {
    let document = document()?;
    let canvas = document
        .get_element_by_id(CANVAS_ID)
        .ok_or_else(|| format!("the page has no #{CANVAS_ID} canvas"))?
        .dyn_into::<web_sys::HtmlCanvasElement>()
        .map_err(|_| format!("#{CANVAS_ID} is not a canvas"))?;
    let autotest = query_has("autotest=1");
    set_status("building the robot's FEM mesh and loading the policies…");
    next_tick().await; // let the page show the status before the mesh is built
    let core = AppCore::new(SceneKind::FreeCylinder, None)?;
    let mesh = core.scene.env.world().model();
    set_text(
        "mesh",
        &format!(
            "FEM mesh: {} nodes, {} tetrahedra, the desktop app's (the paper's: 1920 and 4728)",
            mesh.rest.len(),
            mesh.elements.len()
        ),
    );
    let mut app = AppUi::new(core);
    let script = if autotest {
        let script =
            Script::parse(AUTOTEST_SCRIPT).map_err(|e| format!("web/autotest.txt: {e}"))?;
        app.fixed_dt_s = Some(app.core.scene.env.world().model().config.control_dt_s);
        log("autotest: started");
        Some(WindowScript {
            runner: Runner::new(script),
            out: std::path::PathBuf::new(),
        })
    } else {
        None
    };
    set_status("starting the renderer…");
    let options = eframe::WebOptions {
        dithering: false,
        ..Default::default()
    };
    eframe::WebRunner::new()
        .start(
            canvas,
            options,
            Box::new(move |cc| {
                cc.egui_ctx.set_visuals(super::ui::visuals());
                Ok(Box::new(WindowApp::new(app, script)))
            }),
        )
        .await
        .map_err(|e| {
            set_text("status-detail", &js_text(&e));
            "This browser cannot draw endonav's 3D view: neither WebGPU nor WebGL2 could \
             start. Turn on hardware acceleration or WebGL in the browser's settings, or run \
             the desktop app (cargo run --release)."
                .to_string()
        })?;
    set_status("");
    if let Some(el) = document.get_element_by_id("loading") {
        let _ = el.set_attribute("hidden", "");
    }
    Ok(())
}

/// Writes the autotest report to `#autotest` (marked done) and to the console.
pub fn report(report: &serde_json::Value) {
    let text = report.to_string();
    if let Some(el) = document()
        .ok()
        .and_then(|d| d.get_element_by_id("autotest"))
    {
        el.set_text_content(Some(&text));
        let _ = el.set_attribute("data-done", "1");
    }
    log(&format!("autotest: done {text}"));
}

/// Asks the page's test for a screenshot named `name` (`#autotest[data-shot]`); the app
/// holds still until the test has taken it and removed the attribute.
pub fn request_shot(name: &str) {
    if let Some(el) = document()
        .ok()
        .and_then(|d| d.get_element_by_id("autotest"))
    {
        let _ = el.set_attribute("data-shot", name);
    }
    log(&format!("autotest: screenshot {name}"));
}

/// Whether a requested screenshot has not been taken yet.
pub fn shot_pending() -> bool {
    document()
        .ok()
        .and_then(|d| d.get_element_by_id("autotest"))
        .is_some_and(|el| el.has_attribute("data-shot"))
}

/// One console line.
pub fn log(line: &str) {
    web_sys::console::log_1(&line.into());
}

/// Shows an error on the page (the loading box stays, with the message).
fn fail(message: &str) {
    log(&format!("endonav error: {message}"));
    set_status(message);
    if let Some(el) = document().ok().and_then(|d| d.get_element_by_id("status")) {
        let _ = el.set_attribute("data-state", "error");
    }
}

fn document() -> Result<web_sys::Document, String> {
    web_sys::window()
        .and_then(|w| w.document())
        .ok_or_else(|| "no document".to_string())
}

fn set_text(id: &str, text: &str) {
    if let Some(el) = document().ok().and_then(|d| d.get_element_by_id(id)) {
        el.set_text_content(Some(text));
    }
}

fn set_status(text: &str) {
    set_text("status", text);
}

fn query_has(item: &str) -> bool {
    web_sys::window()
        .and_then(|w| w.location().search().ok())
        .is_some_and(|q| q.trim_start_matches('?').split('&').any(|p| p == item))
}

/// A JS value as text (errors are usually strings or Error objects).
fn js_text(value: &wasm_bindgen::JsValue) -> String {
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
async fn next_tick() {
    let promise = js_sys::Promise::new(&mut |resolve, _| {
        if let Some(w) = web_sys::window() {
            let _ = w.set_timeout_with_callback_and_timeout_and_arguments_0(&resolve, 0);
        }
    });
    let _ = wasm_bindgen_futures::JsFuture::from(promise).await;
}
