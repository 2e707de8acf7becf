//! The panels around the 3D view: the status bar on top (mode, pause, the core's status
//! line), the controls on the left (scene, mode and view; the robot's tendons, tip and
//! contacts; timing; the policy; training and run folders), the training plots at the
//! bottom, and the help window with the keys.

use super::AppUi;
use super::plots::plots;
use crate::app::core::{Command, Mode};
use crate::app::keys;
use crate::app::platform;
use crate::render::ViewMode;
use crate::rl::Task;
use crate::util::units::{ms_to_s, s_to_ms};
use egui::{Color32, Vec2};
use std::path::PathBuf;
use std::time::Duration;

impl AppUi {
    /// The status bar, the controls and, while there is a training run, its plots.
    pub(super) fn panels(&mut self, ui: &mut egui::Ui) {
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
        if let Some(t) = &self.core.training {
            egui::Panel::bottom("plots")
                .default_size(230.0)
                .resizable(true)
                .show(ui, |ui| plots(ui, t));
        }
    }

    /// The left panel's sections, top to bottom.
    fn controls(&mut self, ui: &mut egui::Ui) {
        self.scene_controls(ui);
        ui.separator();
        self.robot_readout(ui);
        ui.separator();
        self.timing_controls(ui);
        ui.separator();
        self.policy_controls(ui);
        ui.separator();
        self.training_controls(ui);
    }

    /// Scene, mode, view mode and what is drawn.
    fn scene_controls(&mut self, ui: &mut egui::Ui) {
        ui.heading("Scene");
        let mut scene = self.core.scene.kind;
        egui::ComboBox::from_id_salt("scene")
            .selected_text(scene.name())
            .show_ui(ui, |ui| {
                for k in Task::NAVIGATION {
                    ui.selectable_value(&mut scene, k, k.name());
                }
            });
        if scene != self.core.scene.kind {
            self.pending.push(Command::SetScene(scene));
        }
        ui.horizontal(|ui| {
            for m in [Mode::Teleop, Mode::Policy, Mode::Training] {
                if ui.selectable_label(self.core.mode == m, m.name()).clicked() {
                    self.pending.push(Command::SetMode(m));
                }
            }
        });
        ui.horizontal(|ui| {
            ui.label("view");
            for m in ViewMode::ALL {
                if ui
                    .selectable_label(self.core.view.mode == m, m.name())
                    .clicked()
                {
                    self.pending.push(Command::SetView(m));
                }
            }
        });
        if self.core.view.mode == ViewMode::Cut {
            ui.add(
                egui::Slider::new(&mut self.core.view.cut_offset_mm, -20.0..=20.0)
                    .text("cut offset (mm)"),
            );
        }
        ui.checkbox(&mut self.core.view.show_wall, "show wall");
        ui.checkbox(&mut self.core.view.show_region, "show target region");
        ui.checkbox(&mut self.core.tip.shown, "tip camera (I)");
        if self.core.tip.shown {
            ui.add(
                egui::Slider::new(&mut self.core.tip.fov_deg, 30.0..=170.0)
                    .text("field of view (°)"),
            );
        }
    }

    /// The shown robot: tendons, insertion, tip, target, distance and contacts.
    fn robot_readout(&self, ui: &mut egui::Ui) {
        let core = &self.core;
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
        if let Some(f) = core.grab_force_n() {
            let newtons = f.iter().map(|c| c * c).sum::<f64>().sqrt();
            ui.label(format!(
                "mouse spring {newtons:.3} N ({:+.3}, {:+.3}, {:+.3})",
                f[0], f[1], f[2]
            ));
        }
    }

    /// Step time, frame rate, speed, 3D resolution; pause, single step, reset.
    fn timing_controls(&mut self, ui: &mut egui::Ui) {
        ui.heading("Timing");
        let step_ms = match &self.core.training {
            Some(t) if self.core.mode == Mode::Training => s_to_ms(t.progress.env_step_s),
            _ => s_to_ms(self.core.step_time_s),
        };
        ui.label(format!("sim step {step_ms:.2} ms"));
        ui.label(format!("frame rate {:.0} FPS", self.fps()));
        ui.label(format!("speed x{}", self.core.speed));
        if let Some(scale) = &mut self.render_scale {
            ui.add(egui::Slider::new(scale, 0.25..=1.0).text("3D resolution"));
        }
        ui.horizontal(|ui| {
            if ui
                .button(if self.core.paused { "resume" } else { "pause" })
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
        let label = if self.core.recording() {
            "stop recording"
        } else {
            "record"
        };
        if ui.button(label).clicked() {
            self.pending.push(Command::ToggleRecording);
        }
    }

    /// Where the policy came from; a random target, the Fig. 8 circle.
    fn policy_controls(&mut self, ui: &mut egui::Ui) {
        ui.heading("Policy");
        ui.label(match &self.core.scene.policy {
            Some(_) => format!("loaded: {}", self.core.scene.policy_source),
            None => self.core.scene.policy_source.clone(),
        });
        ui.horizontal(|ui| {
            if ui.button("random target").clicked() {
                self.pending.push(Command::RandomTarget);
            }
            if ui.button("Fig. 8 circle").clicked() {
                self.pending.push(Command::Circle);
            }
        });
    }

    /// The next run's seed, steps and budget; starting, pausing and using a run; run
    /// folders (desktop only).
    fn training_controls(&mut self, ui: &mut egui::Ui) {
        ui.heading("Training");
        ui.horizontal(|ui| {
            ui.label("seed");
            ui.add(egui::DragValue::new(&mut self.core.train_seed));
            ui.label("steps");
            ui.add(egui::DragValue::new(&mut self.core.train_steps).range(2048..=10_000_000));
            ui.label("threads")
                .on_hover_text("of the next run; the results do not depend on it");
            ui.add(egui::DragValue::new(&mut self.core.train_threads).range(1..=64));
        });
        // The frame's training budget only matters where the frame runs the trainer.
        if !self.core.train_on_worker {
            ui.horizontal(|ui| {
                ui.checkbox(&mut self.core.train_budget_auto, "auto");
                let mut budget_ms = s_to_ms(self.core.train_budget.as_secs_f64());
                let slider = egui::Slider::new(&mut budget_ms, 2.0..=30.0).text("ms per frame");
                if ui
                    .add_enabled(!self.core.train_budget_auto, slider)
                    .changed()
                {
                    self.core.train_budget = Duration::from_secs_f64(ms_to_s(budget_ms));
                }
            });
        }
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
        if self.core.training.is_some() {
            self.training_run_controls(ui);
        }
        if !platform::HAS_FILE_SYSTEM {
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
        ui.horizontal(|ui| {
            // As wide as the load row's field and button, so the panel does not grow.
            ui.add(
                egui::TextEdit::singleline(&mut self.recording_path)
                    .hint_text("recording.json")
                    .desired_width(180.0),
            );
            if ui.button("open recording").clicked() {
                self.pending
                    .push(Command::OpenRecording(PathBuf::from(&self.recording_path)));
            }
        });
    }

    /// The running training: its progress, pause and view toggles, using and saving it.
    fn training_run_controls(&mut self, ui: &mut egui::Ui) {
        let Some(t) = &self.core.training else { return };
        let tr = &t.progress;
        ui.label(format!(
            "{} steps, {} updates, {} episodes ({:.0} %), from {}",
            tr.global_step,
            tr.updates,
            tr.episodes,
            100.0 * tr.progress,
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
                self.pending.push(Command::ShowTrainingEnv(!show));
            }
        });
        if ui.button("use trained policy").clicked() {
            self.pending.push(Command::UseTrainedPolicy);
        }
        if platform::HAS_FILE_SYSTEM {
            ui.horizontal(|ui| {
                ui.text_edit_singleline(&mut self.save_dir);
                if ui.button("save run").clicked() {
                    self.pending
                        .push(Command::SaveRun(PathBuf::from(&self.save_dir)));
                }
            });
        }
    }

    /// The keys and what they do, over the middle of the window.
    pub(super) fn help_window(&self, ctx: &egui::Context) {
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
}
