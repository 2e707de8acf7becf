//! The app's one frame as egui sees it: read the keyboard and the mouse, run
//! [`AppCore::frame`], lay out the panels and the plots, draw the 3D view through the
//! [`Viewport`] and show it. [`AppUi::frame`] is called by the window (eframe) and by the
//! headless runner alike; scripts inject keys and commands through [`Injected`].

use super::core::{AppCore, Clock, Command, FrameInput, Mode};
use super::keys;
use super::scenes::SceneKind;
use super::viewport::{ViewCallback, install};
use crate::render::ViewMode;
use crate::render::geometry::strain_color;
use egui::{Color32, Key, Pos2, Rect, Sense, Vec2};
use std::collections::{BTreeSet, VecDeque};
use std::path::PathBuf;
use std::time::Duration;

/// The GPU the 3D view draws with, and egui's renderer whose pass it draws in.
pub struct Gpu<'a> {
    /// Device.
    pub device: &'a wgpu::Device,
    /// egui's wgpu renderer (the 3D renderer lives in its callback resources).
    pub egui_renderer: &'a mut egui_wgpu::Renderer,
    /// Colour format of egui's target.
    pub format: wgpu::TextureFormat,
    /// The adapter rasterises on the CPU (llvmpipe): the view then starts at a lower
    /// resolution.
    pub software: bool,
}

/// Input a script adds to a frame, as if typed.
#[derive(Clone, Debug, Default)]
pub struct Injected {
    /// Keys held during the frame.
    pub keys_down: BTreeSet<String>,
    /// Keys pressed once this frame.
    pub pressed: Vec<Key>,
    /// Commands (clicks, scene changes, ...).
    pub commands: Vec<Command>,
}

/// The app's look: egui's dark theme with see-through panels. The window is cleared to
/// the panel colour instead ([`WINDOW_CLEAR`]), which looks the same and saves a software
/// rasteriser from shading every panel pixel (a third of the frame time on llvmpipe).
pub fn visuals() -> egui::Visuals {
    let mut v = egui::Visuals::dark();
    v.panel_fill = Color32::TRANSPARENT;
    v
}

/// The colour the window is cleared to: egui's dark panel fill (gamma-encoded RGB).
pub const WINDOW_CLEAR: [f64; 3] = [27.0 / 255.0, 27.0 / 255.0, 27.0 / 255.0];

/// Frames kept for the frame-rate display.
const FPS_WINDOW: usize = 60;

/// The app: its core plus what egui and the GPU need around it.
pub struct AppUi {
    /// The frame loop's state.
    pub core: AppCore,
    pending: Vec<Command>,
    /// Size of the 3D view in the last frame (physical pixels).
    pub view_px: [f32; 2],
    /// Where the 3D view sits in the window (points).
    pub view_rect: Rect,
    recent_frames: VecDeque<f64>,
    /// Time between consecutive frames (s), every frame since start.
    pub frame_intervals_s: Vec<f64>,
    last_frame_at: Option<Duration>,
    /// Simulated time per frame (s) instead of the real interval (autotests), so a script
    /// gives the same steps on any machine.
    pub fixed_dt_s: Option<f64>,
    /// What a script adds to the next frame.
    pub injected: Injected,
    save_dir: String,
    load_dir: String,
    /// The scene the folder fields were named after.
    folders_for: SceneKind,
    /// Draw the 3D view alone, without panels (`endonav render` without `--ui`).
    pub view_only: bool,
    /// Resolution of the 3D view relative to the window (0.25 to 1); `None` until the
    /// first frame picks 1 for a GPU and [`SOFTWARE_RENDER_SCALE`] for a CPU rasteriser.
    pub render_scale: Option<f32>,
}

/// The 3D view's resolution on a software rasteriser: 0.6 of the window's pixels each
/// way (a third of the fill work), copied up to the window without filtering.
pub const SOFTWARE_RENDER_SCALE: f32 = 0.6;

impl AppUi {
    /// The app around `core`.
    pub fn new(core: AppCore) -> Self {
        let kind = core.scene.kind;
        let save_dir = default_run_dir(kind);
        Self {
            core,
            pending: Vec::new(),
            view_px: [0.0, 0.0],
            view_rect: Rect::NOTHING,
            recent_frames: VecDeque::new(),
            frame_intervals_s: Vec::new(),
            last_frame_at: None,
            fixed_dt_s: None,
            injected: Injected::default(),
            load_dir: save_dir.clone(),
            save_dir,
            folders_for: kind,
            view_only: false,
            render_scale: None,
        }
    }

    /// Frames per second over the last frames.
    pub fn fps(&self) -> f64 {
        let n = self.recent_frames.len();
        let total: f64 = self.recent_frames.iter().sum();
        if n == 0 || total <= 0.0 {
            0.0
        } else {
            n as f64 / total
        }
    }

    /// One frame: input, the core's frame, panels, 3D view.
    pub fn frame(&mut self, ui: &mut egui::Ui, gpu: Option<Gpu<'_>>, clock: &dyn Clock) {
        // egui may run a frame's pass twice (it discards the first when a layout first
        // appears). The app's own frame runs on the first pass only; a later pass replays
        // the same input, so what the panels asked for is asked again.
        let first_pass = ui.ctx().current_pass_index() == 0;
        if first_pass {
            self.app_frame(ui.ctx(), clock);
        } else {
            self.pending.clear();
        }
        if self.folders_for != self.core.scene.kind {
            self.folders_for = self.core.scene.kind;
            self.save_dir = default_run_dir(self.folders_for);
            self.load_dir = self.save_dir.clone();
        }
        if !self.view_only {
            self.panels(ui);
        }
        self.view(ui, gpu, first_pass);
        if self.core.help && !self.view_only {
            help_window(ui.ctx());
        }
    }

    /// Timing, input and the core's frame.
    fn app_frame(&mut self, ctx: &egui::Context, clock: &dyn Clock) {
        let now = clock.now();
        let real_dt = self.last_frame_at.map_or(0.0, |t| (now - t).as_secs_f64());
        self.last_frame_at = Some(now);
        if real_dt > 0.0 {
            self.frame_intervals_s.push(real_dt);
            self.recent_frames.push_back(real_dt);
            if self.recent_frames.len() > FPS_WINDOW {
                self.recent_frames.pop_front();
            }
        }
        self.core.fit_train_budget(real_dt);
        let input = self.collect_input(ctx, self.fixed_dt_s.unwrap_or(real_dt.min(0.25)));
        self.core.frame(&input, clock);
        if self.core.screenshot_requested {
            request_window_screenshot(ctx);
        }
    }

    fn collect_input(&mut self, ctx: &egui::Context, dt_s: f64) -> FrameInput {
        let typing = ctx.egui_wants_keyboard_input();
        let injected = std::mem::take(&mut self.injected);
        let keys = keys::held(|k| {
            injected.keys_down.contains(k.name()) || (!typing && ctx.input(|i| i.key_down(k)))
        });
        let mut commands = std::mem::take(&mut self.pending);
        if !typing {
            let pressed: Vec<Key> = ctx.input(|i| {
                i.events
                    .iter()
                    .filter_map(|e| match e {
                        egui::Event::Key {
                            key,
                            pressed: true,
                            repeat: false,
                            ..
                        } => Some(*key),
                        _ => None,
                    })
                    .collect()
            });
            commands.extend(pressed.into_iter().filter_map(keys::pressed));
        }
        commands.extend(injected.pressed.into_iter().filter_map(keys::pressed));
        commands.extend(injected.commands);
        FrameInput {
            dt_s,
            keys,
            commands,
            viewport_px: self.view_px,
        }
    }

    fn panels(&mut self, ui: &mut egui::Ui) {
        egui::Panel::top("status").show(ui, |ui| {
            ui.horizontal(|ui| {
                ui.strong("endonav");
                ui.separator();
                ui.label(format!("mode: {}", self.core.mode.name()));
                if self.core.paused {
                    ui.colored_label(Color32::YELLOW, "paused");
                }
                ui.separator();
                ui.label(&self.core.status);
                ui.with_layout(egui::Layout::right_to_left(egui::Align::Center), |ui| {
                    ui.label("F1 / H: keys");
                });
            });
        });
        egui::Panel::left("controls")
            .default_size(270.0)
            .resizable(true)
            .show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| self.controls(ui));
            });
        if self.core.training.is_some() {
            egui::Panel::bottom("plots")
                .default_size(230.0)
                .resizable(true)
                .show(ui, |ui| self.plots(ui));
        }
    }

    fn controls(&mut self, ui: &mut egui::Ui) {
        let core = &self.core;
        let push = |pending: &mut Vec<Command>, c| pending.push(c);
        ui.heading("Scene");
        let mut scene = core.scene.kind;
        egui::ComboBox::from_id_salt("scene")
            .selected_text(scene.name())
            .show_ui(ui, |ui| {
                for k in SceneKind::ALL {
                    ui.selectable_value(&mut scene, k, k.name());
                }
            });
        if scene != core.scene.kind {
            push(&mut self.pending, Command::SetScene(scene));
        }
        ui.horizontal(|ui| {
            for m in [Mode::Teleop, Mode::Policy, Mode::Training] {
                if ui.selectable_label(core.mode == m, m.name()).clicked() {
                    self.pending.push(Command::SetMode(m));
                }
            }
        });
        ui.horizontal(|ui| {
            ui.label("view");
            for m in ViewMode::ALL {
                if ui.selectable_label(core.view.mode == m, m.name()).clicked() {
                    self.pending.push(Command::SetView(m));
                }
            }
        });
        if core.view.mode == ViewMode::Cut {
            ui.add(
                egui::Slider::new(&mut self.core.view.cut_offset_mm, -20.0..=20.0)
                    .text("cut offset (mm)"),
            );
        }
        ui.checkbox(&mut self.core.view.show_wall, "show wall");
        ui.checkbox(&mut self.core.view.show_region, "show target region");
        let core = &self.core;
        ui.separator();
        ui.heading("Robot");
        let env = core.shown_env();
        let world = env.world();
        let values = world.tendon_values_mm();
        let tensions = world.tendon_tensions_n();
        egui::Grid::new("tendons").striped(true).show(ui, |ui| {
            ui.label("tendon");
            ui.label("value (mm)");
            ui.label("tension (N)");
            ui.end_row();
            for k in 0..4 {
                let [r, g, b] =
                    crate::render::geometry::TENDON_COLORS[k].map(|c| (c * 255.0) as u8);
                ui.colored_label(Color32::from_rgb(r, g, b), format!("{k}"));
                ui.label(format!("{:+.2}", values[k]));
                ui.label(format!("{:.3}", tensions[k]));
                ui.end_row();
            }
        });
        let tip = world.tip_mm();
        let target = env.target_mm();
        ui.label(format!("insertion {:.1} mm", world.insert_mm()));
        ui.label(format!(
            "tip ({:.1}, {:.1}, {:.1}) mm",
            tip[0], tip[1], tip[2]
        ));
        ui.label(format!(
            "target ({:.1}, {:.1}, {:.1}) mm",
            target[0], target[1], target[2]
        ));
        let d = core.distance_mm();
        let tol = env.config().tolerance_mm;
        let reached = d <= tol;
        ui.colored_label(
            if reached {
                Color32::GREEN
            } else {
                Color32::LIGHT_GRAY
            },
            format!(
                "distance {d:.1} mm ({} within {tol:.0} mm)",
                if reached { "reached," } else { "not" }
            ),
        );
        if let Some(snap) = core.last_pick_snap_mm.filter(|s| *s > 0.0) {
            ui.label(format!("pick snapped {snap:.1} mm to the reachable wall"));
        }
        if world.obstacle().is_some() {
            // + 0.0: no "-0.0000" from the sum of no forces or rounding.
            let load: f64 = world
                .contacts()
                .iter()
                .map(|c| c.normal_force_n)
                .sum::<f64>()
                + 0.0;
            ui.label(format!(
                "contacts {}, wall load {:.4} N",
                world.contacts().len(),
                load
            ));
        }
        ui.separator();
        ui.heading("Timing");
        let step_ms = match &core.training {
            Some(t) if core.mode == Mode::Training => t.trainer.slice_costs().env_step_s * 1e3,
            _ => core.step_time_s * 1e3,
        };
        ui.label(format!("sim step {step_ms:.2} ms"));
        ui.label(format!("frame rate {:.0} FPS", self.fps()));
        ui.label(format!("speed x{}", core.speed));
        if let Some(scale) = &mut self.render_scale {
            ui.add(egui::Slider::new(scale, 0.25..=1.0).text("3D resolution"));
        }
        ui.horizontal(|ui| {
            if ui
                .button(if core.paused { "resume" } else { "pause" })
                .clicked()
            {
                self.pending.push(Command::TogglePause);
            }
            if ui.button("step").clicked() {
                self.pending.push(Command::SingleStep);
            }
            if ui.button("reset robot").clicked() {
                self.pending.push(Command::ResetRobot);
            }
        });
        ui.separator();
        ui.heading("Policy");
        ui.label(match &core.scene.policy {
            Some(_) => format!("loaded: {}", core.scene.policy_source),
            None => core.scene.policy_source.clone(),
        });
        ui.horizontal(|ui| {
            if ui.button("random target").clicked() {
                self.pending.push(Command::RandomTarget);
            }
            if ui.button("Fig. 8 circle").clicked() {
                self.pending.push(Command::Circle);
            }
        });
        ui.separator();
        self.training_controls(ui);
    }

    fn training_controls(&mut self, ui: &mut egui::Ui) {
        ui.heading("Training");
        ui.horizontal(|ui| {
            ui.label("seed");
            ui.add(egui::DragValue::new(&mut self.core.train_seed));
            ui.label("steps");
            ui.add(egui::DragValue::new(&mut self.core.train_steps).range(2048..=10_000_000));
        });
        ui.horizontal(|ui| {
            ui.checkbox(&mut self.core.train_budget_auto, "auto");
            let mut budget_ms = self.core.train_budget.as_secs_f64() * 1e3;
            let slider = egui::Slider::new(&mut budget_ms, 2.0..=30.0).text("ms per frame");
            if ui
                .add_enabled(!self.core.train_budget_auto, slider)
                .changed()
            {
                self.core.train_budget = Duration::from_secs_f64(budget_ms / 1e3);
            }
        });
        ui.horizontal(|ui| {
            if ui.button("train from scratch").clicked() {
                self.pending
                    .push(Command::StartTraining { from_policy: false });
            }
            if ui
                .add_enabled(
                    self.core.scene.policy.is_some(),
                    egui::Button::new("retrain loaded"),
                )
                .clicked()
            {
                self.pending
                    .push(Command::StartTraining { from_policy: true });
            }
        });
        if let Some(t) = &self.core.training {
            let tr = &t.trainer;
            ui.label(format!(
                "{} steps, {} updates, {} episodes ({:.0} %), from {}",
                tr.global_step(),
                tr.updates(),
                tr.episodes(),
                100.0 * tr.progress(),
                if t.from_policy {
                    "the loaded policy"
                } else {
                    "scratch"
                }
            ));
            let show = t.show_env;
            let running = t.running;
            ui.horizontal(|ui| {
                if ui
                    .button(if running {
                        "pause training"
                    } else {
                        "resume training"
                    })
                    .clicked()
                {
                    self.pending.push(Command::ToggleTraining);
                }
                if ui
                    .button(if show { "hide env" } else { "show env" })
                    .clicked()
                {
                    self.pending.push(Command::ToggleTrainingView);
                }
            });
            if ui.button("use trained policy").clicked() {
                self.pending.push(Command::UseTrainedPolicy);
            }
            if cfg!(not(target_arch = "wasm32")) {
                ui.horizontal(|ui| {
                    ui.text_edit_singleline(&mut self.save_dir);
                    if ui.button("save run").clicked() {
                        self.pending
                            .push(Command::SaveRun(PathBuf::from(&self.save_dir)));
                    }
                });
            }
        }
        if cfg!(target_arch = "wasm32") {
            // The page has no file system: run folders are the desktop app's.
            ui.weak("saving and loading run folders: desktop app");
            return;
        }
        ui.horizontal(|ui| {
            ui.text_edit_singleline(&mut self.load_dir);
            if ui.button("load").clicked() {
                self.pending
                    .push(Command::Load(PathBuf::from(&self.load_dir)));
            }
        });
    }

    fn plots(&self, ui: &mut egui::Ui) {
        let Some(t) = &self.core.training else { return };
        type Metric = fn(&crate::rl::UpdateMetrics) -> f64;
        let series: [(&str, Metric); 6] = [
            ("episodic return", |m| m.episodic_return),
            ("success rate", |m| m.success_rate),
            ("episode length", |m| m.episodic_length),
            ("losses (value, policy)", |m| m.value_loss),
            ("entropy", |m| m.entropy),
            ("approx KL", |m| m.approx_kl),
        ];
        let width = (ui.available_width() / 3.0 - 8.0).max(120.0);
        let height = (ui.available_height() / 2.0 - 24.0).max(60.0);
        egui::Grid::new("plots").show(ui, |ui| {
            for (i, (name, f)) in series.iter().enumerate() {
                ui.vertical(|ui| {
                    ui.label(*name);
                    let points: Vec<[f64; 2]> = t
                        .metrics
                        .iter()
                        .map(|m| [m.global_step as f64, f(m)])
                        .filter(|p| p[1].is_finite())
                        .collect();
                    let mut plot = egui_plot::Plot::new(*name);
                    // Rates and lengths read best against zero (and success against one).
                    plot = match i {
                        1 => plot.include_y(0.0).include_y(1.0),
                        2 => plot.include_y(0.0),
                        _ => plot,
                    };
                    plot.width(width)
                        .height(height)
                        .allow_scroll(false)
                        .show_background(false)
                        .show(ui, |plot| {
                            plot.line(egui_plot::Line::new(*name, points));
                            if i == 3 {
                                let policy: Vec<[f64; 2]> = t
                                    .metrics
                                    .iter()
                                    .map(|m| [m.global_step as f64, m.policy_loss])
                                    .collect();
                                plot.line(egui_plot::Line::new("policy loss", policy));
                            }
                        });
                });
                if i % 3 == 2 {
                    ui.end_row();
                }
            }
        });
    }

    fn view(&mut self, ui: &mut egui::Ui, gpu: Option<Gpu<'_>>, first_pass: bool) {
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
            self.pending.push(Command::Click {
                x: local.x,
                y: local.y,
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

/// Where the panel proposes to save a run of `kind`.
fn default_run_dir(kind: SceneKind) -> String {
    format!("runs/app-{}", kind.name())
}

#[cfg(target_arch = "wasm32")]
fn request_window_screenshot(_ctx: &egui::Context) {
    super::web::log("screenshots: use the browser's (the page has no file system)");
}

#[cfg(not(target_arch = "wasm32"))]
fn request_window_screenshot(ctx: &egui::Context) {
    ctx.request_screenshot(|image| {
        let path = super::screenshot_path();
        let [w, h] = image.size;
        let rgba: Vec<u8> = image.pixels.iter().flat_map(|c| c.to_array()).collect();
        match super::save_png(&path, w as u32, h as u32, &rgba) {
            Ok(()) => eprintln!("screenshot saved to {}", path.display()),
            Err(e) => eprintln!("screenshot not saved: {e}"),
        }
    });
}

fn help_window(ctx: &egui::Context) {
    egui::Window::new("Keys (F1 or H to close)")
        .collapsible(false)
        .resizable(false)
        .anchor(egui::Align2::CENTER_CENTER, Vec2::ZERO)
        .show(ctx, |ui| {
            egui::Grid::new("keys").striped(true).show(ui, |ui| {
                for (key, what) in keys::HELP {
                    ui.strong(key);
                    ui.label(what);
                    ui.end_row();
                }
            });
        });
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
