//! `endonav circle`: the Fig. 8 task. The policy follows points on a horizontal circle
//! centred on the insertion axis at z = -150 mm (the centre of the free-sphere region)
//! closed loop, without reset: it moves to the next point on success (the policy's
//! training tolerance) or after 128 steps. The error of a point is the tip-target
//! distance when the policy moves on.

use super::CliError;
use super::charts;
use super::parse_finite;
use crate::rl::Policy;
use crate::rl::evaluate::drive_to_target;
use crate::rl::tasks::{Task, nav_env};
use crate::util::{median, write_atomically};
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
    let policy = Policy::load(&args.policy)?;
    policy
        .check_task(Task::FreeSphere)
        .map_err(|e| CliError::input(format!("--policy {}: {e}", args.policy.display())))?;
    let tolerance_mm = policy.meta.tolerance_mm.unwrap_or(20.0);
    let mut env = nav_env(Task::FreeSphere, tolerance_mm, None)?;
    env.reset(0);
    let planned = circle_points(args.radius_mm, args.points);
    let mut reached = Vec::new();
    let mut rows = Vec::new();
    let mut errors = Vec::new();
    for (k, p) in planned.iter().enumerate() {
        env.retarget(*p);
        let o = drive_to_target(&mut env, &policy, 0.0, 0, tolerance_mm);
        if let Some(e) = &o.error {
            return Err(CliError::run(format!("point {k}: simulation error: {e}")));
        }
        reached.push(o.final_tip_mm);
        errors.push(o.final_distance_mm);
        rows.push(serde_json::json!({
            "point": k,
            "planned_mm": p,
            "reached_mm": o.final_tip_mm,
            "error_mm": o.final_distance_mm,
            "steps": o.steps,
            "success": o.success,
        }));
    }
    let n = errors.len();
    let median = median(&errors);
    let max = errors.iter().copied().fold(0.0, f64::max);
    let report = serde_json::json!({
        "policy": args.policy.display().to_string(),
        "center_mm": CIRCLE_CENTER_MM,
        "radius_mm": args.radius_mm,
        "plane": "horizontal (z = const)",
        "tolerance_mm": tolerance_mm,
        "median_error_mm": median,
        "max_error_mm": max,
        "successes": rows.iter().filter(|r| r["success"] == true).count(),
        "points": rows,
    });
    if let Some(dir) = &args.out {
        super::create_out_dir(dir)?;
        write_atomically(
            &dir.join("circle.json"),
            serde_json::to_string_pretty(&report).unwrap_or_default() + "\n",
        )?;
        let mut csv = String::from(
            "point,planned_x_mm,planned_y_mm,planned_z_mm,reached_x_mm,reached_y_mm,reached_z_mm,error_mm\n",
        );
        for (k, (p, r)) in planned.iter().zip(&reached).enumerate() {
            csv.push_str(&format!(
                "{k},{},{},{},{},{},{},{}\n",
                p[0], p[1], p[2], r[0], r[1], r[2], errors[k]
            ));
        }
        write_atomically(&dir.join("circle.csv"), &csv)?;
        charts::circle(&planned, &reached, &dir.join("circle.png"))?;
    }
    if args.json {
        return Ok(report.to_string());
    }
    Ok(format!(
        "{} points on the circle r = {} mm at z = {} mm: median error {:.1} mm, max {:.1} mm, {} reached within {} mm{}",
        n,
        args.radius_mm,
        CIRCLE_CENTER_MM[2],
        median,
        max,
        report["successes"],
        tolerance_mm,
        args.out
            .as_ref()
            .map_or(String::new(), |d| format!("; wrote {}", d.display()))
    ))
}
