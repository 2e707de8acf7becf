//! `endonav circle`: the Fig. 8 task. The policy follows points on a horizontal circle
//! centred on the insertion axis (by default [`FIG8_CIRCLE`]: 40 mm at z = −108 mm, the
//! largest that fits the workspace with 2 mm to spare; the paper's 50 mm fits at no height)
//! closed loop, without reset (`follow`): it moves to the next point on success (the
//! policy's training tolerance) or after 128 steps. The error of a point is the tip-target
//! distance when the policy moves on. `--workspace FILE` (a `workspace.json` of
//! `endonav workspace`) adds the workspace's section at the circle's height: the report
//! gives its outer radius toward a tendon and between two, its inner radius (below which
//! the tip hangs lower than the section) and whether the circle fits between them, and
//! `circle.png` draws its edge.

use super::CliError;
use super::follow::{follow, free_space_policy};
use super::parse_finite;
use std::path::PathBuf;

pub use crate::rl::env::{Circle, FIG8_CIRCLE, circle_points};

/// Options of `endonav circle`.
#[derive(Clone, Debug, clap::Args)]
pub struct CircleArgs {
    /// Policy folder.
    #[arg(long)]
    pub policy: PathBuf,
    /// Circle radius in mm (horizontal, centred on the insertion axis; the paper's is 50).
    #[arg(long = "radius-mm", value_parser = parse_finite, default_value_t = FIG8_CIRCLE.radius_mm)]
    pub radius_mm: f64,
    /// Height of the circle's plane in mm.
    #[arg(long = "z-mm", value_parser = parse_finite, default_value_t = FIG8_CIRCLE.z_mm, allow_negative_numbers = true)]
    pub z_mm: f64,
    /// Number of points.
    #[arg(long, default_value_t = 20)]
    pub points: usize,
    /// Folder for circle.json, circle.csv and circle.png.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
    /// A `workspace.json` of `endonav workspace`: its section at the circle's height is
    /// reported and drawn.
    #[arg(long)]
    pub workspace: Option<PathBuf>,
}

/// Runs `endonav circle`.
pub fn run(args: &CircleArgs) -> Result<String, CliError> {
    if args.points == 0 || args.radius_mm.is_nan() || args.radius_mm <= 0.0 {
        return Err(CliError::input("--points and --radius-mm must be positive"));
    }
    let policy = free_space_policy(&args.policy)?;
    let section = args
        .workspace
        .as_deref()
        .map(|p| section_at(p, args.z_mm))
        .transpose()?;
    let circle = Circle {
        radius_mm: args.radius_mm,
        z_mm: args.z_mm,
    };
    let mut followed = follow(&policy, circle_points(circle, args.points))?;
    followed.reach_edge_mm = section
        .as_ref()
        .map(|s| [s.tendon_max_mm, s.between_max_mm, s.inner_mm]);
    let mut report = followed.report(serde_json::json!({
        "policy": args.policy.display().to_string(),
        "center_mm": [0.0, 0.0, args.z_mm],
        "radius_mm": args.radius_mm,
        "z_mm": args.z_mm,
        "plane": "horizontal (z = const)",
    }));
    if let Some(s) = &section {
        report["workspace_section"] = serde_json::json!({
            "file": s.file, "z_mm": s.z_mm, "toward_tendon_max_mm": s.tendon_max_mm,
            "between_max_mm": s.between_max_mm, "inner_mm": s.inner_mm,
            "circle_fits": args.radius_mm <= s.tendon_max_mm.min(s.between_max_mm)
                && args.radius_mm >= s.inner_mm,
        });
    }
    let what = format!(
        "{} points on the circle r = {} mm at z = {} mm",
        args.points, args.radius_mm, args.z_mm
    );
    followed.output(("circle", &what), &report, args.out.as_deref(), args.json)
}

/// The section of a workspace map nearest a height.
struct SectionAt {
    file: String,
    z_mm: f64,
    tendon_max_mm: f64,
    between_max_mm: f64,
    /// The larger of the two directions' smallest radii, inside which the tip is lower; 0
    /// where the straight robot reaches the height.
    inner_mm: f64,
}

/// Reads the section nearest `z_mm` from a `workspace.json`.
fn section_at(path: &std::path::Path, z_mm: f64) -> Result<SectionAt, CliError> {
    let bad = |why: String| CliError::input(format!("--workspace {}: {why}", path.display()));
    let text = std::fs::read_to_string(path).map_err(|e| bad(format!("cannot read it: {e}")))?;
    let map: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| bad(format!("not JSON: {e}")))?;
    let outer = |s: &serde_json::Value, key: &str| s[key][1].as_f64();
    let inner = |s: &serde_json::Value| {
        Some(
            s["tendon_mm"][0]
                .as_f64()?
                .max(s["between_mm"][0].as_f64()?),
        )
    };
    let nearest = map["sections"]
        .as_array()
        .ok_or_else(|| bad("no sections: not a workspace.json of endonav workspace".into()))?
        .iter()
        .filter_map(|s| {
            Some((
                s["z_mm"].as_f64()?,
                outer(s, "tendon_mm")?,
                outer(s, "between_mm")?,
                inner(s)?,
            ))
        })
        .min_by(|a, b| (a.0 - z_mm).abs().total_cmp(&(b.0 - z_mm).abs()))
        .ok_or_else(|| bad(format!("no section reaches z = {z_mm} mm")))?;
    // Between the straight robot's highest and lowest tips some insertion puts the tip on
    // the axis at this height, and bending from there fills the disc: the section has no
    // inner edge, however coarse the map's insertion steps.
    let (lowest, highest) = map["points"]
        .as_array()
        .into_iter()
        .flatten()
        .filter(|p| p["pull_mm"].as_f64() == Some(0.0))
        .filter_map(|p| p["tip_mm"][2].as_f64())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), z| {
            (lo.min(z), hi.max(z))
        });
    let inner_mm = if (lowest..=highest).contains(&nearest.0) {
        0.0
    } else {
        nearest.3
    };
    if (nearest.0 - z_mm).abs() > 5.0 {
        return Err(bad(format!(
            "its nearest section is at z = {} mm, not {z_mm}",
            nearest.0
        )));
    }
    Ok(SectionAt {
        file: path.display().to_string(),
        z_mm: nearest.0,
        tendon_max_mm: nearest.1,
        between_max_mm: nearest.2,
        inner_mm,
    })
}
