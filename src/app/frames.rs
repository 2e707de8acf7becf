//! An environment drawn offscreen as the app draws it (the scene's default camera, the
//! target and its tolerance sphere) on the headless wgpu device, read back as RGBA bytes:
//! the Python environments' `rgb_array` frames and `endonav replay`'s frames.

use super::core::default_camera;
use super::scene::{SceneStatics, scene_of, target_marker};
use crate::render::canvas::COLOR_FORMAT;
use crate::render::headless::HeadlessGpu;
use crate::render::{Canvas, RenderError, Renderer, ViewOptions};
use crate::rl::NavEnv;

/// The device, the renderer and the last canvas (kept while the size stays).
pub struct Frames {
    gpu: HeadlessGpu,
    renderer: Renderer,
    statics: SceneStatics,
    canvas: Option<Canvas>,
}

impl Frames {
    /// Opens the headless device for the scene of `env`.
    pub fn new(env: &NavEnv) -> Result<Self, RenderError> {
        let gpu = HeadlessGpu::new()?;
        let renderer = Renderer::new(&gpu.device, COLOR_FORMAT);
        Ok(Self {
            gpu,
            renderer,
            statics: SceneStatics::new(env.world(), Some(env.region())),
            canvas: None,
        })
    }

    /// Draws `env` at `width`×`height` pixels: RGBA bytes, row by row from the top.
    pub fn draw(&mut self, env: &NavEnv, width: u32, height: u32) -> Result<Vec<u8>, RenderError> {
        if self.canvas.as_ref().map(|c| c.size) != Some([width, height]) {
            self.canvas = Some(Canvas::new(&self.gpu.device, width, height));
        }
        let canvas = self.canvas.as_ref().expect("made above");
        let mut scene = scene_of(env.world(), &self.statics);
        scene.target = Some(target_marker(env));
        let camera = default_camera(env);
        let mut encoder = self.gpu.device.create_command_encoder(&Default::default());
        let (device, queue) = (&self.gpu.device, &self.gpu.queue);
        self.renderer.draw(
            device,
            queue,
            &mut encoder,
            canvas,
            &scene,
            &camera,
            &ViewOptions::default(),
        );
        queue.submit([encoder.finish()]);
        canvas.read_rgba(device, queue)
    }
}
