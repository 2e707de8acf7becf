//! PNG charts of the headless commands, drawn from plain data (plotters on a bitmap, text
//! in egui's bundled Ubuntu font, so no system font library is needed): training curves
//! (Fig. 5b, 7a), success versus tolerance (Fig. 6a, 7f), final-distance densities
//! (Fig. 6b) and the Fig. 8 circle. Reading the files they come from is the commands' job.

use super::CliError;
use crate::rl::metrics::UpdateMetrics;
use plotters::prelude::*;
use std::path::Path;

const FONT: &str = "sans-serif";
const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];

fn register_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let _ = plotters::style::register_font(
            FONT,
            FontStyle::Normal,
            epaint_default_fonts::UBUNTU_LIGHT,
        );
    });
}

fn plot_err(e: impl std::fmt::Display) -> CliError {
    CliError::run(format!("plot: {e}"))
}

/// (x, y) pairs of two `metrics.csv` columns where both are numbers.
fn series(rows: &[UpdateMetrics], x: &str, y: &str) -> Result<Vec<(f64, f64)>, CliError> {
    for name in [x, y] {
        if !UpdateMetrics::COLUMNS.contains(&name) {
            return Err(CliError::input(format!("metrics: no column '{name}'")));
        }
    }
    Ok(rows
        .iter()
        .filter_map(|r| Some((r.column(x)?, r.column(y)?)))
        .filter(|(a, b)| a.is_finite() && b.is_finite())
        .collect())
}

/// Moving average and standard deviation over a trailing window of `w` points.
fn smooth(points: &[(f64, f64)], w: usize) -> Vec<(f64, f64, f64)> {
    (0..points.len())
        .map(|i| {
            let lo = i.saturating_sub(w.saturating_sub(1));
            let win = &points[lo..=i];
            let n = win.len() as f64;
            let mean = win.iter().map(|p| p.1).sum::<f64>() / n;
            let sd = (win.iter().map(|p| (p.1 - mean).powi(2)).sum::<f64>() / n).sqrt();
            (points[i].0, mean, sd)
        })
        .collect()
}

/// Tick labels without spurious decimals: 250000 as "250k", 0.25 as "0.25".
fn format_tick(v: f64) -> String {
    let a = v.abs();
    if a >= 1e6 {
        format!("{}M", trim(v / 1e6))
    } else if a >= 1e4 {
        format!("{}k", trim(v / 1e3))
    } else {
        trim(v)
    }
}

fn trim(v: f64) -> String {
    let s = format!("{v:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" { "0".into() } else { s.to_string() }
}

fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo < 1e-9 {
        return (lo - 1.0, hi + 1.0);
    }
    let pad = 0.05 * (hi - lo);
    (lo - pad, hi + pad)
}

/// Training curves of one or more runs (the rows of each one's `metrics.csv`, one colour
/// per run, labelled unless the label is empty): episodic return and success rate against
/// environment steps, a moving average with a ±1 s.d. band.
pub fn training_curves(runs: &[(&str, &[UpdateMetrics])], out: &Path) -> Result<(), CliError> {
    register_font();
    let root = BitMapBackend::new(out, (1100, 800)).into_drawing_area();
    root.fill(&WHITE).map_err(plot_err)?;
    let panels = root.split_evenly((2, 1));
    // Tasks without targets have no success rate: show the episode length instead.
    let has_success = runs
        .iter()
        .any(|(_, rows)| series(rows, "global_step", "success_rate").is_ok_and(|s| !s.is_empty()));
    let second = if has_success {
        ("success_rate", "success rate")
    } else {
        ("episodic_length", "episode length")
    };
    for (panel, (column, label)) in panels
        .iter()
        .zip([("episodic_return", "episodic return"), second])
    {
        let mut all = Vec::new();
        for (name, rows) in runs {
            let s = series(rows, "global_step", column)?;
            let w = (s.len() / 20).clamp(1, 25);
            all.push((*name, smooth(&s, w)));
        }
        let (x0, x1) = range(all.iter().flat_map(|(_, s)| s.iter().map(|p| p.0)));
        let (y0, y1) = if column == "success_rate" {
            (0.0, 1.0)
        } else {
            range(
                all.iter()
                    .flat_map(|(_, s)| s.iter().flat_map(|p| [p.1 - p.2, p.1 + p.2])),
            )
        };
        let mut chart = ChartBuilder::on(panel)
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(75)
            .build_cartesian_2d(x0.max(0.0)..x1, y0..y1)
            .map_err(plot_err)?;
        chart
            .configure_mesh()
            .x_desc("environment steps")
            .y_desc(label)
            .x_label_formatter(&|x| format_tick(*x))
            .y_label_formatter(&|y| format_tick(*y))
            .label_style((FONT, 16))
            .axis_desc_style((FONT, 18))
            .draw()
            .map_err(plot_err)?;
        for (k, (name, s)) in all.iter().enumerate() {
            let color = PALETTE[k % PALETTE.len()];
            let mut band: Vec<(f64, f64)> = s.iter().map(|p| (p.0, p.1 + p.2)).collect();
            band.extend(s.iter().rev().map(|p| (p.0, p.1 - p.2)));
            chart
                .draw_series(std::iter::once(Polygon::new(band, color.mix(0.2).filled())))
                .map_err(plot_err)?;
            let line = chart
                .draw_series(LineSeries::new(
                    s.iter().map(|p| (p.0, p.1)),
                    color.stroke_width(2),
                ))
                .map_err(plot_err)?;
            if !name.is_empty() {
                line.label(*name).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                });
            }
        }
        if all.iter().any(|(n, _)| !n.is_empty()) {
            chart
                .configure_series_labels()
                .label_font((FONT, 16))
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .draw()
                .map_err(plot_err)?;
        }
    }
    root.present().map_err(plot_err)
}

/// Lines of y against x, one per labelled series, with markers.
pub fn lines(
    series: &[(String, Vec<(f64, f64)>)],
    x_desc: &str,
    y_desc: &str,
    y_range: Option<(f64, f64)>,
    markers: bool,
    out: &Path,
) -> Result<(), CliError> {
    register_font();
    let root = BitMapBackend::new(out, (900, 600)).into_drawing_area();
    root.fill(&WHITE).map_err(plot_err)?;
    let (x0, x1) = range(series.iter().flat_map(|(_, s)| s.iter().map(|p| p.0)));
    let (y0, y1) =
        y_range.unwrap_or_else(|| range(series.iter().flat_map(|(_, s)| s.iter().map(|p| p.1))));
    let mut chart = ChartBuilder::on(&root)
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(plot_err)?;
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .x_label_formatter(&|x| format_tick(*x))
        .y_label_formatter(&|y| format_tick(*y))
        .label_style((FONT, 16))
        .axis_desc_style((FONT, 18))
        .draw()
        .map_err(plot_err)?;
    for (k, (name, s)) in series.iter().enumerate() {
        let color = PALETTE[k % PALETTE.len()];
        chart
            .draw_series(LineSeries::new(s.iter().copied(), color.stroke_width(2)))
            .map_err(plot_err)?
            .label(name.as_str())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
            });
        if markers {
            chart
                .draw_series(s.iter().map(|p| Circle::new(*p, 4, color.filled())))
                .map_err(plot_err)?;
        }
    }
    chart
        .configure_series_labels()
        .label_font((FONT, 16))
        .position(SeriesLabelPosition::LowerRight)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(plot_err)?;
    root.present().map_err(plot_err)
}

/// Gaussian kernel density of `samples` on `grid` points over [0, x_max] (Silverman's
/// bandwidth).
pub fn density(samples: &[f64], x_max: f64, grid: usize) -> Vec<(f64, f64)> {
    let n = samples.len() as f64;
    if samples.is_empty() {
        return Vec::new();
    }
    let mean = samples.iter().sum::<f64>() / n;
    let sd = (samples.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n).sqrt();
    let h = (1.06 * sd * n.powf(-0.2)).max(x_max / 200.0);
    (0..grid)
        .map(|i| {
            let x = x_max * i as f64 / (grid - 1) as f64;
            let y = samples
                .iter()
                .map(|s| (-0.5 * ((x - s) / h).powi(2)).exp())
                .sum::<f64>()
                / (n * h * (std::f64::consts::TAU).sqrt());
            (x, y)
        })
        .collect()
}

/// The planned and reached points seen from above, with the workspace's section at their
/// height when `edge_mm` gives its outer radius toward a tendon and between two and its inner
/// radius: the outer edge drawn through those two, r(φ) = r_tendon + (r_between − r_tendon)
/// |sin 2φ| (tendon 0 along +x), the inner one (when not 0) as a circle.
pub fn circle(
    planned: &[[f64; 3]],
    reached: &[[f64; 3]],
    edge_mm: Option<[f64; 3]>,
    out: &Path,
) -> Result<(), CliError> {
    register_font();
    let root = BitMapBackend::new(out, (800, 800)).into_drawing_area();
    root.fill(&WHITE).map_err(plot_err)?;
    let r = planned
        .iter()
        .chain(reached)
        .map(|p| p[0].abs().max(p[1].abs()))
        .chain(edge_mm.map(|[a, b, _]| a.max(b)))
        .fold(10.0f64, f64::max)
        * 1.4; // room in the upper left corner for the legend
    let mut chart = ChartBuilder::on(&root)
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(-r..r, -r..r)
        .map_err(plot_err)?;
    chart
        .configure_mesh()
        .x_desc("x (mm)")
        .y_desc("y (mm)")
        .label_style((FONT, 16))
        .axis_desc_style((FONT, 18))
        .draw()
        .map_err(plot_err)?;
    if let Some([tendon, between, inner]) = edge_mm {
        let outer = |phi: f64| tendon + (between - tendon) * (2.0 * phi).sin().abs();
        draw_loop(
            &mut chart,
            outer,
            PALETTE[2],
            "workspace edge at this height",
        )?;
        if inner > 0.0 {
            let label = "inner edge (inside it the tip hangs lower)";
            draw_loop(&mut chart, |_| inner, PALETTE[3], label)?;
        }
    }
    let closed: Vec<(f64, f64)> = planned
        .iter()
        .chain(planned.first())
        .map(|p| (p[0], p[1]))
        .collect();
    chart
        .draw_series(LineSeries::new(closed, PALETTE[0].stroke_width(1)))
        .map_err(plot_err)?;
    chart
        .draw_series(
            planned
                .iter()
                .map(|p| Circle::new((p[0], p[1]), 6, PALETTE[0].filled())),
        )
        .map_err(plot_err)?
        .label("planned")
        .legend(|(x, y)| Circle::new((x, y), 5, PALETTE[0].filled()));
    chart
        .draw_series(
            reached
                .iter()
                .map(|p| Cross::new((p[0], p[1]), 6, PALETTE[1].stroke_width(2))),
        )
        .map_err(plot_err)?
        .label("reached")
        .legend(|(x, y)| Cross::new((x, y), 5, PALETTE[1].stroke_width(2)));
    for (a, b) in planned.iter().zip(reached) {
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(a[0], a[1]), (b[0], b[1])],
                BLACK.mix(0.4),
            )))
            .map_err(plot_err)?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .label_font((FONT, 16))
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(plot_err)?;
    root.present().map_err(plot_err)
}

/// Draws the closed curve r(φ) about the origin (mm) with its legend entry.
fn draw_loop(
    chart: &mut ChartContext<
        BitMapBackend,
        Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
    >,
    radius: impl Fn(f64) -> f64,
    color: RGBColor,
    label: &str,
) -> Result<(), CliError> {
    let curve = (0..=360).map(|k| {
        let phi = (k as f64).to_radians();
        (radius(phi) * phi.cos(), radius(phi) * phi.sin())
    });
    chart
        .draw_series(LineSeries::new(curve, color.stroke_width(2)))
        .map_err(plot_err)?
        .label(label)
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2)));
    Ok(())
}

/// The workspace's sections: for each direction the outer and inner radius against height,
/// and the circle's radius if one is asked for.
pub fn workspace(
    sections: &[crate::rl::workspace::Section],
    radius_mm: Option<f64>,
    out: &Path,
) -> Result<(), CliError> {
    let profile = |pick: fn(&crate::rl::workspace::Section) -> Option<[f64; 2]>, k: usize| {
        sections
            .iter()
            .filter_map(|s| pick(s).map(|r| (r[k], s.z_mm)))
            .collect::<Vec<_>>()
    };
    let mut series = vec![
        (
            "toward a tendon, outer".to_string(),
            profile(|s| s.tendon_mm, 1),
        ),
        (
            "toward a tendon, inner".to_string(),
            profile(|s| s.tendon_mm, 0),
        ),
        (
            "between two, outer".to_string(),
            profile(|s| s.between_mm, 1),
        ),
        (
            "between two, inner".to_string(),
            profile(|s| s.between_mm, 0),
        ),
    ];
    if let (Some(r), Some(lo), Some(hi)) = (radius_mm, sections.first(), sections.last()) {
        series.push((format!("r = {r} mm"), vec![(r, lo.z_mm), (r, hi.z_mm)]));
    }
    lines(
        &series,
        "radius from the axis (mm)",
        "z (mm)",
        None,
        false,
        out,
    )
}
