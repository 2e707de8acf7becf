//! `endonav circle`: the Fig. 8 task. The policy follows points on a horizontal circle
//! centred on the insertion axis at z = -150 mm (the centre of the free-sphere region)
//! closed loop, without reset (`follow`): it moves to the next point on success (the
//! policy's training tolerance) or after 128 steps. The error of a point is the tip-target
//! distance when the policy moves on.

use super::CliError;
use super::follow::{follow, free_space_policy};
use super::parse_finite;
use std::path::PathBuf;

pub use crate::rl::evaluate::{CIRCLE_CENTER_MM, circle_points};

/// Options of `endonav circle`.
#[derive(Clone, Debug, clap::Args)]
pub struct CircleArgs {
    /// Policy folder.
    #[arg(long)]
    pub policy: PathBuf,
    /// Circle radius in mm (centre (0, 0, -150) mm, horizontal).
    #[arg(long = "radius-mm", value_parser = parse_finite, default_value = "50")]
    pub radius_mm: f64,
    /// Number of points.
    #[arg(long, default_value_t = 20)]
    pub points: usize,
    /// Folder for circle.json, circle.csv and circle.png.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// Runs `endonav circle`.
pub fn run(args: &CircleArgs) -> Result<String, CliError> {
    if args.points == 0 || args.radius_mm.is_nan() || args.radius_mm <= 0.0 {
        return Err(CliError::input("--points and --radius-mm must be positive"));
    }
    let policy = free_space_policy(&args.policy)?;
    let followed = follow(&policy, circle_points(args.radius_mm, args.points))?;
    let report = followed.report(serde_json::json!({
        "policy": args.policy.display().to_string(),
        "center_mm": CIRCLE_CENTER_MM,
        "radius_mm": args.radius_mm,
        "z_mm": CIRCLE_CENTER_MM[2],
        "plane": "horizontal (z = const)",
    }));
    let what = format!(
        "{} points on the circle r = {} mm at z = {} mm",
        args.points, args.radius_mm, CIRCLE_CENTER_MM[2]
    );
    followed.output(("circle", &what), &report, args.out.as_deref(), args.json)
}
