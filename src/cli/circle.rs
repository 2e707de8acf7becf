//! `endonav circle`: the Fig. 8 task. The policy follows points on a horizontal circle
//! centred on the insertion axis at z = -150 mm (the centre of the free-sphere region)
//! closed loop, without reset: it moves to the next point on success (the policy's
//! training tolerance) or after 128 steps. The error of a point is the tip-target
//! distance when the policy moves on.

use super::CliError;
use super::plot;
use super::tasks::{Task, nav_env};
use super::train::write_atomically;
use crate::rl::Policy;
use crate::rl::evaluate::drive_to_target;
use crate::rl::policy_file::NAV_OBSERVATION_LAYOUT;
use std::path::PathBuf;

pub use crate::rl::evaluate::{CIRCLE_CENTER_MM, circle_points};

/// What `circle` was asked to do.
#[derive(Clone, Debug)]
pub struct CircleArgs {
    /// Policy folder.
    pub policy: PathBuf,
    /// Circle radius (mm).
    pub radius_mm: f64,
    /// Number of points.
    pub points: usize,
    /// Folder for the CSV, PNG and JSON.
    pub out: Option<PathBuf>,
    /// Print one JSON object.
    pub json: bool,
}

/// Runs `endonav circle`.
pub fn run(args: &CircleArgs) -> Result<String, CliError> {
    if args.points == 0 || args.radius_mm.is_nan() || args.radius_mm <= 0.0 {
        return Err(CliError::input("--points and --radius-mm must be positive"));
    }
    let policy = Policy::load(&args.policy).map_err(CliError::input)?;
    policy
        .check_layout(NAV_OBSERVATION_LAYOUT, 12, 5)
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
        let o = drive_to_target(&mut env, &policy, 0.0, 0);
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
    let median = super::eval::median(&errors);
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
        std::fs::create_dir_all(dir)
            .map_err(|e| CliError::input(format!("cannot create {}: {e}", dir.display())))?;
        write_atomically(
            &dir.join("circle.json"),
            &(serde_json::to_string_pretty(&report).unwrap_or_default() + "\n"),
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
        plot::circle(&planned, &reached, &dir.join("circle.png"))?;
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
