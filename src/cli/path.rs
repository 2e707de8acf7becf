//! `endonav path`: any path, followed as the Fig. 8 circle is (`follow`). The points come
//! from a CSV file, one point per line as x,y,z in mm in the world frame (the insertion
//! axis is z, the box at z = 0, the workspace below it), separated by commas, semicolons
//! or spaces; a first line that is not numbers is a header, and blank lines and lines
//! starting with `#` are skipped. The policy is the shipped π1 (3 mm, the app's first
//! policy) unless `--policy` names another free-space one.
//!
//! Why π1 and not π2: a policy moves on to the next point at its training tolerance, so
//! π2 (20 mm) leaves every point up to 20 mm off. On `assets/paths/square.csv` (a 60 mm
//! square at z = −150 mm) π1 follows at a median error of 2.7 mm (max 11.1 mm, 6 of 8
//! points within 3 mm) where π2 follows at 17.5 mm (max 18.5), measured at commit
//! `6ac5aaa` with `endonav path --points assets/paths/square.csv --policy
//! assets/policies/pi1-free-cylinder` (and `pi2-free-sphere`). π1 was trained on the side
//! of a cylinder (25 mm radius, z from −190 to −115 mm) and carries over to points near
//! it; points far from it (the square's corners, 42 mm off the axis) are where it misses.

use super::CliError;
use super::follow::{follow, free_space_policy};
use super::parse_point;
use crate::rl::Task;
use std::path::{Path, PathBuf};

/// Options of `endonav path`.
#[derive(Clone, Debug, clap::Args)]
pub struct PathArgs {
    /// CSV file of points, x,y,z in mm per line, followed in order.
    #[arg(long)]
    pub points: PathBuf,
    /// Policy folder (default: the shipped π1, `assets/policies/pi1-free-cylinder`).
    #[arg(long)]
    pub policy: Option<PathBuf>,
    /// Folder for path.json, path.csv and path.png.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// Runs `endonav path`.
pub fn run(args: &PathArgs) -> Result<String, CliError> {
    let planned = read_points(&args.points)?;
    let dir = args.policy.clone().unwrap_or_else(|| {
        let name = Task::FreeCylinder.shipped_policy().unwrap_or_default();
        crate::app::scenes::assets_dir().join("policies").join(name)
    });
    let policy = free_space_policy(&dir)?;
    let followed = follow(&policy, planned)?;
    let report = followed.report(serde_json::json!({
        "policy": dir.display().to_string(),
        "points_file": args.points.display().to_string(),
    }));
    let what = format!(
        "{} points of {}",
        followed.points.len(),
        args.points.display()
    );
    followed.output(("path", &what), &report, args.out.as_deref(), args.json)
}

/// The points of a CSV file (see the module docs); every problem names the file and line.
pub fn read_points(path: &Path) -> Result<Vec<[f64; 3]>, CliError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| CliError::input(format!("--points {}: {e}", path.display())))?;
    let mut points = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let line = line.trim().trim_start_matches('\u{feff}');
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        // Commas as written, or the semicolons and spaces other tools write.
        let fields: Vec<&str> = line
            .split(|c: char| c == ',' || c == ';' || c.is_whitespace())
            .filter(|f| !f.is_empty())
            .collect();
        match parse_point(&fields.join(",")) {
            Ok(p) => points.push(p),
            // A header: the first line with something in it, with no number in it.
            Err(_) if points.is_empty() && !line.chars().any(|c| c.is_ascii_digit()) => {}
            Err(e) => {
                return Err(CliError::input(format!(
                    "--points {} line {}: {e}",
                    path.display(),
                    i + 1
                )));
            }
        }
    }
    if points.is_empty() {
        return Err(CliError::input(format!(
            "--points {}: no points (one x,y,z in mm per line)",
            path.display()
        )));
    }
    Ok(points)
}
