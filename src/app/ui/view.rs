//! The 3D view in the middle of the window: a paint callback that draws the scene at the
//! chosen resolution (see `app::viewport`), the strain colour bar in the cut view, and the
//! mouse: a click picks a target, a drag orbits or pans the camera, the wheel zooms.

use super::{AppUi, Gpu, SOFTWARE_RENDER_SCALE};
use crate::app::core::Command;
use crate::app::viewport::{ViewCallback, install};
use crate::render::ViewMode;
use crate::render::geometry::strain_color;
use egui::{Color32, Pos2, Rect, Sense, Vec2};

impl AppUi {
    /// The central panel: the 3D view over all the space the other panels left.
    pub(super) fn view(&mut self, ui: &mut egui::Ui, gpu: Option<Gpu<'_>>, first_pass: bool) {
        egui::CentralPanel::default()
            .frame(egui::Frame::NONE)
            .show(ui, |ui| {
                let (rect, response) =
                    ui.allocate_exact_size(ui.available_size(), Sense::click_and_drag());
                let ppp = ui.ctx().pixels_per_point();
                self.view_rect = rect;
                self.view_px = [rect.width() * ppp, rect.height() * ppp];
                self.mouse(ui, &response, rect, ppp, first_pass);
                let scene = self.core.scene_data();
                self.core.view.strain_max =
                    crate::render::geometry::strain_scale(&scene.tet_strain);
                if let Some(gpu) = gpu {
                    install(gpu.device, gpu.egui_renderer, gpu.format);
                    let software = gpu.software;
                    let scale = *self.render_scale.get_or_insert(if software {
                        SOFTWARE_RENDER_SCALE
                    } else {
                        1.0
                    });
                    let callback = ViewCallback {
                        scene,
                        camera: self.core.camera,
                        options: self.core.view,
                        size_px: self.view_px.map(|v| (v * scale).round().max(1.0) as u32),
                    };
                    ui.painter()
                        .add(egui_wgpu::Callback::new_paint_callback(rect, callback));
                }
                if self.core.view.mode == ViewMode::Cut {
                    colour_bar(ui, rect, self.core.view.strain_max);
                }
            });
    }

    /// Clicks become commands; drags and the wheel move the camera (once per frame, on
    /// its first pass).
    fn mouse(
        &mut self,
        ui: &egui::Ui,
        response: &egui::Response,
        rect: Rect,
        ppp: f32,
        first_pass: bool,
    ) {
        if response.clicked()
            && let Some(p) = response.interact_pointer_pos()
        {
            let local = (p - rect.min) * ppp;
            let (x, y) = (local.x, local.y);
            self.pending.push(if ui.input(|i| i.modifiers.shift) {
                Command::AddWaypoint { x, y }
            } else {
                Command::Click { x, y }
            });
        }
        if !first_pass {
            return;
        }
        let delta = response.drag_delta();
        if response.dragged_by(egui::PointerButton::Primary) {
            self.core.camera.orbit(delta.x, delta.y);
        } else if response.dragged_by(egui::PointerButton::Secondary)
            || response.dragged_by(egui::PointerButton::Middle)
        {
            self.core
                .camera
                .pan(delta.x * ppp, delta.y * ppp, self.view_px[1]);
        }
        if response.hovered() {
            let scroll = ui.ctx().input(|i| i.smooth_scroll_delta.y);
            if scroll != 0.0 {
                self.core.camera.zoom((scroll * 0.003).exp());
            }
        }
    }
}

/// The strain colour scale, bottom-right of the view.
fn colour_bar(ui: &egui::Ui, view: Rect, max: f32) {
    let painter = ui.painter();
    let size = Vec2::new(18.0, 160.0);
    let min = view.right_bottom() - size - Vec2::new(70.0, 20.0);
    const STEPS: usize = 32;
    for i in 0..STEPS {
        let t = i as f32 / (STEPS - 1) as f32;
        let [r, g, b] = strain_color(t).map(|c| (c.sqrt() * 255.0) as u8);
        let y0 = min.y + size.y * (1.0 - (i + 1) as f32 / STEPS as f32);
        let band = Rect::from_min_size(
            Pos2::new(min.x, y0),
            Vec2::new(size.x, size.y / STEPS as f32 + 0.5),
        );
        painter.rect_filled(band, 0.0, Color32::from_rgb(r, g, b));
    }
    let font = egui::FontId::proportional(12.0);
    let text = |y: f32, s: String| {
        painter.text(
            Pos2::new(min.x + size.x + 4.0, y),
            egui::Align2::LEFT_CENTER,
            s,
            font.clone(),
            Color32::WHITE,
        );
    };
    text(min.y, format!("{max:.1e}"));
    text(min.y + size.y, "0".into());
    painter.text(
        Pos2::new(min.x + size.x / 2.0, min.y - 12.0),
        egui::Align2::CENTER_CENTER,
        "strain (von Mises)",
        font,
        Color32::WHITE,
    );
}
