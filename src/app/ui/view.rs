//! The 3D view in the middle of the window: a paint callback that draws the scene at the
//! chosen resolution (see `app::viewport`), the tip camera's picture-in-picture in its
//! bottom-left corner (the I key), the strain colour bar in the cut view, and the mouse: a
//! click picks a target, a drag orbits or pans the camera, the wheel zooms.

use super::{AppUi, Gpu, SOFTWARE_RENDER_SCALE};
use crate::app::core::Command;
use crate::app::viewport::{ViewCallback, ViewSlot, install};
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
                let pip = (self.core.tip.shown && !self.core.tip.main).then(|| tip_rect(rect));
                self.mouse(ui, &response, rect, pip, ppp, first_pass);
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
                    let size_px = self.view_px.map(|v| (v * scale).round().max(1.0) as u32);
                    let aspect = rect.width() / rect.height().max(1.0);
                    let (camera, options) = if self.core.tip.main {
                        (self.core.tip_camera(aspect), self.core.tip_view_options())
                    } else {
                        (self.core.camera, self.core.view)
                    };
                    // The picture-in-picture gets its copy of the scene first.
                    let tip = pip.map(|pip| {
                        let side = (pip.width() * ppp * scale).round().max(1.0) as u32;
                        let callback = ViewCallback {
                            scene: scene.clone(),
                            camera: self.core.tip_camera(1.0),
                            options: self.core.tip_view_options(),
                            size_px: [side, side],
                            slot: ViewSlot::Tip,
                        };
                        (pip, callback)
                    });
                    let main = ViewCallback {
                        scene,
                        camera,
                        options,
                        size_px,
                        slot: ViewSlot::Main,
                    };
                    let painter = ui.painter();
                    painter.add(egui_wgpu::Callback::new_paint_callback(rect, main));
                    if let Some((pip, callback)) = tip {
                        painter.add(egui_wgpu::Callback::new_paint_callback(pip, callback));
                    }
                }
                if let Some(pip) = pip {
                    tip_frame(ui, pip, self.core.tip.fov_deg);
                }
                self.spring_label(ui, rect);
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
        pip: Option<Rect>,
        ppp: f32,
        first_pass: bool,
    ) {
        // A click on the tip camera's picture is not a click in the scene.
        if response.clicked()
            && let Some(p) = response.interact_pointer_pos()
            && !pip.is_some_and(|r| r.contains(p))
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
        if self.spring_mouse(ui, response, rect, ppp) {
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

impl AppUi {
    /// Ctrl+drag: grab the robot with the mouse spring, drag it, let go. Returns whether
    /// the mouse is the spring's this frame (then it does not move the camera).
    fn spring_mouse(
        &mut self,
        ui: &egui::Ui,
        response: &egui::Response,
        rect: Rect,
        ppp: f32,
    ) -> bool {
        let local = |p: Pos2| {
            let v = (p - rect.min) * ppp;
            (v.x, v.y)
        };
        let ctrl = ui.input(|i| i.modifiers.ctrl);
        if response.drag_started_by(egui::PointerButton::Primary) && ctrl {
            let origin = ui.input(|i| i.pointer.press_origin());
            if let Some((x, y)) = origin.or(response.interact_pointer_pos()).map(local) {
                self.pending.push(Command::GrabStart { x, y });
                self.grabbing = true;
            }
        }
        if !self.grabbing {
            return false;
        }
        if response.drag_stopped() || !response.dragged() {
            self.pending.push(Command::GrabEnd);
            self.grabbing = false;
        } else if let Some((x, y)) = response.interact_pointer_pos().map(local) {
            self.pending.push(Command::GrabMove { x, y });
        }
        true
    }

    /// The spring's force in newtons beside the mouse's end.
    pub(super) fn spring_label(&self, ui: &egui::Ui, rect: Rect) {
        let (Some(g), Some(f)) = (&self.core.grab, self.core.grab_force_n()) else {
            return;
        };
        let m = glam::Vec3::from_array(g.mouse_mm.map(|v| v as f32));
        let Some([x, y]) = self.core.camera.project(m, rect.width(), rect.height()) else {
            return;
        };
        let newtons = f.iter().map(|c| c * c).sum::<f64>().sqrt();
        ui.painter().text(
            rect.min + Vec2::new(x + 10.0, y - 10.0),
            egui::Align2::LEFT_BOTTOM,
            format!("{newtons:.3} N"),
            egui::FontId::proportional(14.0),
            Color32::WHITE,
        );
    }
}

/// Where the tip camera's picture goes: a square in the view's bottom-left corner, a
/// third of the view's smaller side (at least 120 points).
fn tip_rect(view: Rect) -> Rect {
    let side = (view.width().min(view.height()) / 3.0).max(120.0);
    let margin = 12.0;
    Rect::from_min_size(
        Pos2::new(view.left() + margin, view.bottom() - margin - side),
        Vec2::splat(side),
    )
}

/// The picture's frame and label.
fn tip_frame(ui: &egui::Ui, pip: Rect, fov_deg: f32) {
    let painter = ui.painter();
    painter.rect_stroke(
        pip,
        0.0,
        egui::Stroke::new(1.5, Color32::from_gray(200)),
        egui::StrokeKind::Outside,
    );
    painter.text(
        pip.left_top() + Vec2::new(4.0, 3.0),
        egui::Align2::LEFT_TOP,
        format!("tip camera {fov_deg:.0}°"),
        egui::FontId::proportional(12.0),
        Color32::WHITE,
    );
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
