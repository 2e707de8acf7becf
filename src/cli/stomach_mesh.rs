//! `endonav stomach-mesh`: writes the generated stomach surface as OBJ (mm, world frame),
//! the file shipped as `assets/stomach/stomach.obj`.

use super::CliError;
use super::parse_finite;
use crate::sim::stomach::StomachShape;
use std::path::PathBuf;

/// Options of `endonav stomach-mesh`.
#[derive(Clone, Debug, clap::Args)]
pub struct StomachMeshArgs {
    /// OBJ file to write.
    #[arg(long)]
    pub out: PathBuf,
    /// Grid spacing of the surface extraction in mm.
    #[arg(long = "cell-mm", value_parser = parse_finite, default_value = "4")]
    pub cell_mm: f64,
}

/// Runs `endonav stomach-mesh`.
pub fn run(args: &StomachMeshArgs) -> Result<String, CliError> {
    let (out, cell_mm) = (&args.out, args.cell_mm);
    if !(1.0..=20.0).contains(&cell_mm) {
        return Err(CliError::input(format!(
            "--cell-mm must be in [1, 20] mm, got {cell_mm}"
        )));
    }
    let surface = StomachShape::default().surface(cell_mm);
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
