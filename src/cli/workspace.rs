//! `endonav workspace`: the free-space workspace's horizontal sections (`rl::workspace`),
//! so that a circle's height and radius can be chosen where the robot can hold them. It
//! prints, for each height, the radii the tip can hold toward a tendon and between two,
//! and the largest horizontal circle about the axis, with its height; `--radius-mm R` also
//! lists the heights where a circle of radius R fits. `--out DIR` writes `workspace.json`
//! (settings, every quasi-static point, the sections) and `workspace.png` (the sections'
//! outer and inner radius against height, both directions).

use super::sim::load_mesh;
use super::{CliError, create_out_dir, parse_finite};
use crate::rl::environment::thread_count;
use crate::rl::workspace::{Section, WorkspaceSettings, sections, sweep};
use crate::sim::WorldConfig;
use std::path::PathBuf;

/// Options of `endonav workspace`.
#[derive(Clone, Debug, clap::Args)]
pub struct WorkspaceArgs {
    /// A Gmsh MSH 4.1 robot instead of the default one.
    #[arg(long)]
    pub mesh: Option<PathBuf>,
    /// Also list the heights where a circle of this radius fits (mm).
    #[arg(long = "radius-mm", value_parser = parse_finite)]
    pub radius_mm: Option<f64>,
    /// Spacing of the insertions (mm).
    #[arg(long = "insert-step-mm", value_parser = parse_finite, default_value = "2")]
    pub insert_step_mm: f64,
    /// Pull increment of the bending tendons (mm).
    #[arg(long = "pull-step-mm", value_parser = parse_finite, default_value = "0.5")]
    pub pull_step_mm: f64,
    /// Threads (0: all cores).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Folder for workspace.json and workspace.png.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print one JSON object (the sections and the largest circle, not the points).
    #[arg(long)]
    pub json: bool,
}

/// Runs `endonav workspace`.
pub fn run(args: &WorkspaceArgs) -> Result<String, CliError> {
    for (name, v) in [
        ("--insert-step-mm", args.insert_step_mm),
        ("--pull-step-mm", args.pull_step_mm),
    ] {
        if v <= 0.0 {
            return Err(CliError::input(format!("{name} must be positive")));
        }
    }
    let mesh = load_mesh(args.mesh.as_deref())?;
    let settings = WorkspaceSettings {
        insert_step_mm: args.insert_step_mm,
        pull_step_mm: args.pull_step_mm,
        ..WorkspaceSettings::default()
    };
    let start = std::time::Instant::now();
    let points = sweep(
        &mesh,
        &WorldConfig::default(),
        &settings,
        thread_count(args.threads),
    )?;
    let sections = sections(&points, settings.section_step_mm);
    let best = largest_circle(&sections);
    let fits: Option<Vec<f64>> = args.radius_mm.map(|r| {
        sections
            .iter()
            .filter(|s| {
                s.circle_range_mm()
                    .is_some_and(|[lo, hi]| lo <= r && r <= hi)
            })
            .map(|s| s.z_mm)
            .collect()
    });
    let unsettled = points
        .iter()
        .filter(|p| p.hold_steps >= settings.max_hold_steps)
        .count();
    let summary = serde_json::json!({
        "settings": settings,
        "points": points.len(),
        "unsettled_points": unsettled,
        "wall_s": start.elapsed().as_secs_f64(),
        "largest_circle": best.map(|(z, r)| serde_json::json!({"z_mm": z, "radius_mm": r})),
        "radius_mm": args.radius_mm,
        "fits_at_z_mm": fits,
        "sections": sections,
    });
    if let Some(dir) = &args.out {
        create_out_dir(dir)?;
        let mut full = summary.clone();
        full["points"] = serde_json::to_value(&points).unwrap_or_default();
        crate::util::fs::write_atomically(&dir.join("workspace.json"), full.to_string())
            .map_err(|e| CliError::input(e.to_string()))?;
        super::charts::workspace(&sections, args.radius_mm, &dir.join("workspace.png"))?;
    }
    if args.json {
        return Ok(summary.to_string());
    }
    Ok(text(
        &sections,
        best,
        args.radius_mm,
        summary["fits_at_z_mm"].as_array(),
    ))
}

/// The height and radius of the largest circle that fits a section: the section whose
/// range for a whole circle reaches furthest out.
fn largest_circle(sections: &[Section]) -> Option<(f64, f64)> {
    sections
        .iter()
        .filter_map(|s| s.circle_range_mm().map(|[_, hi]| (s.z_mm, hi)))
        .max_by(|a, b| a.1.total_cmp(&b.1))
}

fn text(
    sections: &[Section],
    best: Option<(f64, f64)>,
    radius_mm: Option<f64>,
    fits: Option<&Vec<serde_json::Value>>,
) -> String {
    let range =
        |r: Option<[f64; 2]>| r.map_or("—".to_string(), |[a, b]| format!("{a:5.1}–{b:5.1}"));
    let mut out = String::from(
        "endonav workspace: radii (mm) the tip holds at each height, quasi-static\n\
         z (mm)   toward a tendon   between two   a whole circle\n",
    );
    for s in sections.iter().filter(|s| (s.z_mm / 10.0).fract() == 0.0) {
        out += &format!(
            "{:7.1}   {:>15}   {:>11}   {:>14}\n",
            s.z_mm,
            range(s.tendon_mm),
            range(s.between_mm),
            range(s.circle_range_mm())
        );
    }
    out += &match best {
        Some((z, r)) => format!("largest horizontal circle: radius {r:.1} mm at z = {z:.1} mm"),
        None => "no horizontal circle fits".to_string(),
    };
    if let (Some(r), Some(fits)) = (radius_mm, fits) {
        out += &match (fits.first(), fits.last()) {
            (Some(a), Some(b)) => format!(
                "\na circle of radius {r} mm fits at z = {a} to {b} mm ({} heights)",
                fits.len()
            ),
            _ => format!("\na circle of radius {r} mm fits at no height"),
        };
    }
    out
}
