//! Headless commands: `sim`, `bench`, `train`, `eval`, `circle` and `plot`. Argument
//! errors exit with code 2 and a one-line message naming the problem.
//!
//! [`tasks`], [`stomach`] and [`run_folder`] are the task catalogue and the run files that
//! the app shares with the commands; they are the only parts built for the web.

pub mod run_folder;
pub mod stomach;
pub mod tasks;

#[cfg(not(target_arch = "wasm32"))]
pub mod bench;
#[cfg(not(target_arch = "wasm32"))]
pub mod circle;
#[cfg(not(target_arch = "wasm32"))]
pub mod eval;
#[cfg(not(target_arch = "wasm32"))]
pub mod plot;
#[cfg(not(target_arch = "wasm32"))]
pub mod render;
#[cfg(not(target_arch = "wasm32"))]
pub mod sim;
#[cfg(not(target_arch = "wasm32"))]
pub mod train;

use crate::sim::{RobotGeometry, TetMesh, gmsh};
use std::path::Path;

/// A command failure: the message and the process exit code.
#[derive(Debug)]
pub struct CliError {
    /// What went wrong, in one line.
    pub message: String,
    /// Exit code (2 for bad input, 1 for a failure while running).
    pub code: i32,
}

impl std::fmt::Display for CliError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

impl CliError {
    /// Bad input from the user (exit code 2).
    pub fn input(message: impl Into<String>) -> Self {
        Self {
            message: message.into(),
            code: 2,
        }
    }
    /// A failure while running (exit code 1).
    pub fn run(message: impl Into<String>) -> Self {
        Self {
            message: message.into(),
            code: 1,
        }
    }
}

/// Loads `--mesh PATH` or builds the default robot.
pub fn load_mesh(path: Option<&Path>) -> Result<TetMesh, CliError> {
    match path {
        Some(p) => {
            gmsh::load_robot(p).map_err(|e| CliError::input(format!("mesh {}: {e}", p.display())))
        }
        None => RobotGeometry::default()
            .build()
            .map_err(|e| CliError::run(format!("default mesh: {e}"))),
    }
}

/// `endonav stomach-mesh`: writes the generated stomach as OBJ (mm, world frame).
pub fn stomach_mesh(out: &Path, cell_mm: f64) -> Result<String, CliError> {
    if !(1.0..=20.0).contains(&cell_mm) {
        return Err(CliError::input(format!(
            "--cell-mm must be in [1, 20] mm, got {cell_mm}"
        )));
    }
    let shape = crate::sim::stomach::StomachShape::default();
    let surface = shape.surface(cell_mm);
    surface
        .validate()
        .map_err(|e| CliError::run(format!("generated stomach: {e}")))?;
    let comment = format!(
        "endonav simplified stomach (src/sim/stomach.rs), mm, world frame, cell {cell_mm} mm\n\
         closed, normals out of the cavity; regenerate: endonav stomach-mesh --out {} --cell-mm {cell_mm}",
        out.display()
    );
    surface
        .write_obj(out, &comment)
        .map_err(|e| CliError::input(e.to_string()))?;
    Ok(format!(
        "wrote {}: {} vertices, {} triangles, {:.2} L",
        out.display(),
        surface.vertices_mm.len(),
        surface.triangles.len(),
        surface.signed_volume_mm3() / 1e6
    ))
}

/// Parses "a,b,c,d" into four finite numbers.
pub fn parse_four(s: &str) -> Result<[f64; 4], String> {
    let v: Vec<&str> = s.split(',').map(str::trim).collect();
    if v.len() != 4 {
        return Err(format!(
            "expected 4 comma-separated values, got {} in '{s}'",
            v.len()
        ));
    }
    let mut out = [0.0; 4];
    for (o, t) in out.iter_mut().zip(&v) {
        *o = t
            .parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or_else(|| format!("'{t}' is not a finite number"))?;
    }
    Ok(out)
}

/// Parses a finite number.
pub fn parse_finite(s: &str) -> Result<f64, String> {
    s.trim()
        .parse::<f64>()
        .ok()
        .filter(|x| x.is_finite())
        .ok_or_else(|| format!("'{s}' is not a finite number"))
}
