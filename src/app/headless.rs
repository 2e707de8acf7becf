//! The app without a window: the same [`AppUi::frame`] run in an egui context of a given
//! size, drawn by egui's wgpu renderer into an offscreen texture on a headless device
//! (Mesa lavapipe on a machine without a GPU). `--autotest --headless` and
//! `endonav render --ui` use it; tests drive it frame by frame.

use super::core::Clock;
use super::error::AppError;
use super::ui::{AppUi, Gpu, WINDOW_CLEAR};
use crate::render::canvas::{COLOR_FORMAT, read_texture, texture_2d};
use crate::render::headless::HeadlessGpu;

/// The app, its egui context and the offscreen window texture.
pub struct HeadlessApp {
    /// The app.
    pub app: AppUi,
    gpu: HeadlessGpu,
    ctx: egui::Context,
    egui_renderer: egui_wgpu::Renderer,
    target: wgpu::Texture,
    size: [u32; 2],
    frames: u64,
}

impl HeadlessApp {
    /// A `width`×`height` window (pixels, at least 16 each way, 1 pixel per point) around
    /// `app`.
    pub fn new(app: AppUi, width: u32, height: u32) -> Result<Self, AppError> {
        let gpu = HeadlessGpu::new()?;
        let egui_renderer = egui_wgpu::Renderer::new(
            &gpu.device,
            COLOR_FORMAT,
            egui_wgpu::RendererOptions {
                dithering: false,
                ..Default::default()
            },
        );
        let size = [width.max(16), height.max(16)];
        let target = texture_2d(
            &gpu.device,
            "endonav headless window",
            size,
            COLOR_FORMAT,
            wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
        );
        let ctx = egui::Context::default();
        super::ui::style(&ctx);
        Ok(Self {
            app,
            gpu,
            ctx,
            egui_renderer,
            target,
            size,
            frames: 0,
        })
    }

    /// The adapter it renders on.
    pub fn adapter(&self) -> &str {
        &self.gpu.adapter
    }

    /// Runs one frame of the app and draws the whole window offscreen.
    pub fn frame(&mut self, clock: &dyn Clock) {
        let [w, h] = self.size;
        let raw = egui::RawInput {
            screen_rect: Some(egui::Rect::from_min_size(
                egui::Pos2::ZERO,
                egui::vec2(w as f32, h as f32),
            )),
            time: Some(clock.now().as_secs_f64()),
            focused: true,
            ..Default::default()
        };
        let app = &mut self.app;
        let gpu_software = self.gpu.software;
        let device = &self.gpu.device;
        let renderer = &mut self.egui_renderer;
        let output = self.ctx.run_ui(raw, |ui| {
            let gpu = Gpu {
                device,
                egui_renderer: renderer,
                format: COLOR_FORMAT,
                software: gpu_software,
            };
            app.frame(ui, Some(gpu), clock);
        });
        self.paint(output);
        self.frames += 1;
    }

    fn paint(&mut self, output: egui::FullOutput) {
        let (device, queue) = (&self.gpu.device, &self.gpu.queue);
        let jobs = self.ctx.tessellate(output.shapes, output.pixels_per_point);
        for (id, deltas) in &output.textures_delta.set {
            for delta in deltas {
                self.egui_renderer.update_texture(device, queue, *id, delta);
            }
        }
        let screen = egui_wgpu::ScreenDescriptor {
            size_in_pixels: self.size,
            pixels_per_point: output.pixels_per_point,
        };
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("endonav headless egui"),
        });
        let extra = self
            .egui_renderer
            .update_buffers(device, queue, &mut encoder, &jobs, &screen);
        let view = self
            .target
            .create_view(&wgpu::TextureViewDescriptor::default());
        {
            let pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("endonav headless egui"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color {
                            r: WINDOW_CLEAR[0],
                            g: WINDOW_CLEAR[1],
                            b: WINDOW_CLEAR[2],
                            a: 1.0,
                        }),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: None,
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            let mut pass = pass.forget_lifetime();
            self.egui_renderer.render(&mut pass, &jobs, &screen);
        }
        queue.submit(extra.into_iter().chain([encoder.finish()]));
        for id in &output.textures_delta.free {
            self.egui_renderer.free_texture(id);
        }
    }

    /// The window as RGBA8 rows (after the last frame).
    pub fn read_window(&self) -> Result<(u32, u32, Vec<u8>), AppError> {
        let rgba = read_texture(&self.gpu.device, &self.gpu.queue, &self.target, self.size)?;
        Ok((self.size[0], self.size[1], rgba))
    }

    /// The 3D view alone as RGBA8 rows (after the last frame).
    pub fn read_view(&self) -> Result<(u32, u32, Vec<u8>), AppError> {
        self.read_canvas(super::viewport::ViewResources::canvas)
    }

    /// The tip camera's picture-in-picture as RGBA8 rows (after a frame that showed it).
    pub fn read_tip_view(&self) -> Result<(u32, u32, Vec<u8>), AppError> {
        self.read_canvas(super::viewport::ViewResources::tip_canvas)
    }

    fn read_canvas(
        &self,
        which: fn(&super::viewport::ViewResources) -> Option<&crate::render::Canvas>,
    ) -> Result<(u32, u32, Vec<u8>), AppError> {
        let canvas = self
            .egui_renderer
            .callback_resources
            .get::<super::viewport::ViewResources>()
            .and_then(which)
            .ok_or(AppError::NoView)?;
        let rgba = canvas.read_rgba(&self.gpu.device, &self.gpu.queue)?;
        Ok((canvas.size[0], canvas.size[1], rgba))
    }

    /// Frames run.
    pub fn frames(&self) -> u64 {
        self.frames
    }
}
