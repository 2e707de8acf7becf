//! The browser build's start-up (`web/`, built with trunk): the same [`AppCore`], panels and
//! renderer as the desktop app, run by eframe on the page's canvas with wgpu (WebGPU where
//! the browser has it, WebGL2 otherwise). Everything runs on the page's main thread: the
//! simulator steps and the trainer's slices fit inside each frame as they do on the
//! desktop. Progress and errors go to the page's `#status` element, the mesh size to
//! `#mesh`, and with `?autotest=1` the app runs `web/autotest.txt` and writes its report to
//! `#autotest` (and the console), where `web/test.sh` reads it. With `?recording=URL` (a
//! path relative to the page, or any URL the browser may fetch) the page fetches that
//! recording and plays it back, as one dropped on the page; the app's status line, which
//! says how it played, is mirrored into the hidden `#app-status`. What the page does
//! differently from the desktop while the app runs is in `platform/web.rs`.

use super::autotest::{Runner, Script};
use super::core::AppCore;
use super::error::AppError;
use super::platform::web::{
    document, element, fetch_text, fetched, js_text, log, next_tick, set_text,
};
use super::scenes;
use super::ui::AppUi;
use super::window::{WindowApp, WindowScript};
use crate::rl::Task;
use wasm_bindgen::JsCast;

/// The script `?autotest=1` runs.
const AUTOTEST_SCRIPT: &str = include_str!("../../web/autotest.txt");

/// The page's canvas (`web/index.html`).
const CANVAS_ID: &str = "endonav_canvas";

/// Starts the app on the page; failures end up on the page, readable.
pub fn start() {
    wasm_bindgen_futures::spawn_local(async {
        if let Err(e) = run().await {
            fail(&e.to_string());
        }
    });
}

async fn run() -> Result<(), AppError> {
    let canvas = canvas()?;
    set_status("fetching the policies…");
    fetched(&scenes::files_of(Task::FreeCylinder))
        .await
        .map_err(AppError::Page)?;
    set_status("building the robot's FEM mesh…");
    next_tick().await; // let the page show the status before the mesh is built
    let core = AppCore::new(Task::FreeCylinder, None)?;
    let mesh = core.scene.env.world().model();
    set_text(
        "mesh",
        &format!(
            "FEM mesh: {} nodes, {} elements ({} tetrahedra drawn), the desktop app's (the paper's: 1920 nodes, 4728 tetrahedra)",
            mesh.rest.len(),
            mesh.cells.len(),
            mesh.elements.len()
        ),
    );
    let mut app = AppUi::new(core);
    if let Some(url) = query_value("recording") {
        set_status(&format!("fetching the recording {url}…"));
        match fetch_text(&url).await {
            Ok(text) => app.play_recording_text(url, text),
            Err(e) => app.core.status = format!("the recording {url}: {e}"),
        }
    }
    let script = if query_has("autotest=1") {
        Some(autotest_script(&mut app)?)
    } else {
        None
    };
    set_status("starting the renderer…");
    start_eframe(canvas, app, script).await?;
    set_status("");
    if let Some(el) = element("loading") {
        let _ = el.set_attribute("hidden", "");
    }
    Ok(())
}

/// The page's canvas element.
fn canvas() -> Result<web_sys::HtmlCanvasElement, AppError> {
    document()?
        .get_element_by_id(CANVAS_ID)
        .ok_or_else(|| AppError::Page(format!("the page has no #{CANVAS_ID} canvas")))?
        .dyn_into::<web_sys::HtmlCanvasElement>()
        .map_err(|_| AppError::Page(format!("#{CANVAS_ID} is not a canvas")))
}

/// `web/autotest.txt`, run frame by frame at the control step as on the desktop.
fn autotest_script(app: &mut AppUi) -> Result<WindowScript, AppError> {
    let script = Script::parse(AUTOTEST_SCRIPT).map_err(|e| AppError::Script {
        path: "web/autotest.txt".into(),
        source: Box::new(e),
    })?;
    app.fixed_dt_s = Some(app.core.scene.env.world().model().config.control_dt_s);
    log("autotest: started");
    Ok(WindowScript {
        runner: Runner::new(script),
        out: std::path::PathBuf::new(),
    })
}

/// Runs the app on `canvas` with eframe; the error says what the browser lacks.
async fn start_eframe(
    canvas: web_sys::HtmlCanvasElement,
    app: AppUi,
    script: Option<WindowScript>,
) -> Result<(), AppError> {
    let options = eframe::WebOptions {
        dithering: false,
        ..Default::default()
    };
    eframe::WebRunner::new()
        .start(
            canvas,
            options,
            Box::new(move |cc| {
                super::ui::style(&cc.egui_ctx);
                Ok(Box::new(WindowApp::new(app, script)))
            }),
        )
        .await
        .map_err(|e| {
            set_text("status-detail", &js_text(&e));
            AppError::Page(
                "This browser cannot draw endonav's 3D view: neither WebGPU nor WebGL2 could \
                 start. Turn on hardware acceleration or WebGL in the browser's settings, or run \
                 the desktop app (cargo run --release)."
                    .to_string(),
            )
        })
}

/// Shows an error on the page (the loading box stays, with the message).
fn fail(message: &str) {
    log(&format!("endonav error: {message}"));
    set_status(message);
    if let Some(el) = element("status") {
        let _ = el.set_attribute("data-state", "error");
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

/// The decoded value of `name=` in the page's query, if it is there.
fn query_value(name: &str) -> Option<String> {
    let query = web_sys::window()?.location().search().ok()?;
    let raw = query
        .trim_start_matches('?')
        .split('&')
        .find_map(|p| p.strip_prefix(name)?.strip_prefix('='))?;
    js_sys::decode_uri_component(&raw.replace('+', " "))
        .ok()
        .map(String::from)
}
