//! Following points closed loop, without reset: the Fig. 8 circle (`circle`) and any path
//! (`path`). The policy drives the tip to each point in turn, in the free-sphere scene, and
//! moves on when it is within its training tolerance or after the episode's 128 steps; a
//! point's error is the tip-target distance when it moves on. Both commands report the
//! same fields and write the same three files: `<name>.json`, `<name>.csv` and a top view
//! `<name>.png` of the planned and reached points.

use super::CliError;
use super::charts;
use crate::rl::Policy;
use crate::rl::evaluate::drive_to_target;
use crate::rl::tasks::{Task, nav_env};
use crate::util::{median, write_atomically};
use serde_json::{Value, json};
use std::path::Path;

/// One point of the route and what the policy made of it (the report's `points` rows).
#[derive(serde::Serialize)]
pub struct PointOutcome {
    /// Its place in the route.
    pub point: usize,
    /// The point (mm).
    pub planned_mm: [f64; 3],
    /// The tip when the policy moved on (mm).
    pub reached_mm: [f64; 3],
    /// The tip-point distance then (mm).
    pub error_mm: f64,
    /// Control steps spent on it.
    pub steps: u32,
    /// Reached within the tolerance.
    pub success: bool,
}

/// What following the points gave.
pub struct Followed {
    /// Every point, in order.
    pub points: Vec<PointOutcome>,
    /// The policy's training tolerance, at which it moves on (mm).
    pub tolerance_mm: f64,
    /// The workspace's outer radius at the points' height toward a tendon and between two,
    /// and its inner radius (mm), drawn in the plot when known (`circle --workspace`).
    pub reach_edge_mm: Option<[f64; 3]>,
}

/// Loads the policy at `dir` and checks that it acts in free space.
pub fn free_space_policy(dir: &Path) -> Result<Policy, CliError> {
    let policy = Policy::load(dir)?;
    policy
        .check_task(Task::FreeSphere)
        .map_err(|e| CliError::input(format!("--policy {}: {e}", dir.display())))?;
    Ok(policy)
}

/// Drives `policy` through `planned` in order, closed loop from the robot at rest.
pub fn follow(policy: &Policy, planned: Vec<[f64; 3]>) -> Result<Followed, CliError> {
    let tolerance_mm = policy.meta.tolerance_mm.unwrap_or(20.0);
    let mut env = nav_env(Task::FreeSphere, tolerance_mm, None)?;
    env.reset(0);
    let mut points = Vec::with_capacity(planned.len());
    for (k, p) in planned.into_iter().enumerate() {
        env.retarget(p);
        let o = drive_to_target(&mut env, policy, 0.0, 0, tolerance_mm, None);
        if let Some(e) = &o.error {
            return Err(CliError::run(format!("point {k}: simulation error: {e}")));
        }
        points.push(PointOutcome {
            point: k,
            planned_mm: p,
            reached_mm: o.final_tip_mm,
            error_mm: o.final_distance_mm,
            steps: o.steps,
            success: o.success,
        });
    }
    Ok(Followed {
        points,
        tolerance_mm,
        reach_edge_mm: None,
    })
}

impl Followed {
    /// Median error (mm).
    pub fn median_error_mm(&self) -> f64 {
        median(&self.errors())
    }

    /// Largest error (mm).
    pub fn max_error_mm(&self) -> f64 {
        self.errors().into_iter().fold(0.0, f64::max)
    }

    /// Points reached within the tolerance.
    pub fn successes(&self) -> usize {
        self.points.iter().filter(|p| p.success).count()
    }

    /// Every point's error (mm), in order.
    fn errors(&self) -> Vec<f64> {
        self.points.iter().map(|p| p.error_mm).collect()
    }

    /// The report: `head`'s fields (what was followed), then the errors and every point.
    pub fn report(&self, head: Value) -> Value {
        let mut report = head;
        report["tolerance_mm"] = json!(self.tolerance_mm);
        report["median_error_mm"] = json!(self.median_error_mm());
        report["max_error_mm"] = json!(self.max_error_mm());
        report["successes"] = json!(self.successes());
        report["points"] = json!(self.points);
        report
    }

    /// What the command prints, after writing the files into `out` if given: the report
    /// as JSON with `json`, else a line of `what` was followed and how well.
    pub fn output(
        &self,
        (name, what): (&str, &str),
        report: &Value,
        out: Option<&Path>,
        json: bool,
    ) -> Result<String, CliError> {
        if let Some(dir) = out {
            self.write(dir, name, report)?;
        }
        if json {
            return Ok(report.to_string());
        }
        Ok(format!(
            "{what}: median error {:.1} mm, max {:.1} mm, {} reached within {} mm{}",
            self.median_error_mm(),
            self.max_error_mm(),
            self.successes(),
            self.tolerance_mm,
            out.map_or(String::new(), |d| format!("; wrote {}", d.display()))
        ))
    }

    /// Writes `<name>.json` (the report), `<name>.csv` and `<name>.png` into `dir`.
    fn write(&self, dir: &Path, name: &str, report: &Value) -> Result<(), CliError> {
        super::create_out_dir(dir)?;
        write_atomically(
            &dir.join(format!("{name}.json")),
            serde_json::to_string_pretty(report).unwrap_or_default() + "\n",
        )?;
        let mut csv = String::from(
            "point,planned_x_mm,planned_y_mm,planned_z_mm,reached_x_mm,reached_y_mm,reached_z_mm,error_mm\n",
        );
        for o in &self.points {
            let (p, r) = (o.planned_mm, o.reached_mm);
            csv.push_str(&format!(
                "{},{},{},{},{},{},{},{}\n",
                o.point, p[0], p[1], p[2], r[0], r[1], r[2], o.error_mm
            ));
        }
        write_atomically(&dir.join(format!("{name}.csv")), &csv)?;
        let planned: Vec<[f64; 3]> = self.points.iter().map(|o| o.planned_mm).collect();
        let reached: Vec<[f64; 3]> = self.points.iter().map(|o| o.reached_mm).collect();
        charts::circle(
            &planned,
            &reached,
            self.reach_edge_mm,
            &dir.join(format!("{name}.png")),
        )
    }
}
