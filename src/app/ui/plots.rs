//! The training plots under the view: six learning curves against the global step, from
//! the metrics of every completed update (as `endonav plot` draws them from
//! `metrics.csv`).

use crate::app::core::TrainingSession;
use crate::rl::UpdateMetrics;

/// One curve: its title and the metric it plots.
type Series = (&'static str, fn(&UpdateMetrics) -> f64);

/// The plots of `training`, in a grid filling `ui`.
pub(super) fn plots(ui: &mut egui::Ui, training: &TrainingSession) {
    // Three a row.
    let series: [Series; 6] = [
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
                let points: Vec<[f64; 2]> = training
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
                            let policy: Vec<[f64; 2]> = training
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
