//! The `endonav` program: on the desktop the app and the headless commands
//! ([`main_native`]); in the browser (wasm32, built by trunk from `web/`) the app on the
//! page's canvas.

#[cfg(not(target_arch = "wasm32"))]
mod main_native;

#[cfg(not(target_arch = "wasm32"))]
fn main() {
    main_native::main();
}

#[cfg(target_arch = "wasm32")]
fn main() {
    endonav::app::web::start();
}
