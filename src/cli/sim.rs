//! `endonav sim`: ramp the tendons and the insertion from rest over the first half of the
//! steps, hold them for the second half, and report the final state.

use super::{CliError, parse_finite, parse_four};
use crate::sim::{Controls, RobotGeometry, TetMesh, World, WorldConfig, gmsh};
use crate::util::units::m_to_mm;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The world and the ramp of `sim` and `render`.
#[derive(Debug, Clone, clap::Args)]
pub struct WorldArgs {
    /// Accumulated tendon values C1,C2,C3,C4 in mm (clamped to [-7, 7]), reached by a ramp
    /// over the first half of the steps.
    #[arg(long, value_parser = parse_four, default_value = "0,0,0,0", allow_hyphen_values = true)]
    pub cables: [f64; 4],
    /// Insertion in mm (clamped to the insertion range).
    #[arg(
        long = "insert",
        value_name = "INSERT",
        value_parser = parse_finite,
        default_value = "0",
        allow_hyphen_values = true
    )]
    pub insert_mm: f64,
    /// Gravity in m/s² along -z (0 switches it off).
    #[arg(
        long = "gravity",
        value_name = "GRAVITY",
        value_parser = parse_finite,
        default_value = "9.81",
        allow_hyphen_values = true
    )]
    pub gravity_m_s2: f64,
    /// Number of control steps, 1/30 s each (render --target: the most the policy gets).
    #[arg(long, default_value_t = 120)]
    pub steps: usize,
    /// A Gmsh MSH 4.1 ASCII tetrahedral mesh (mm) instead of the generated robot.
    #[arg(long)]
    pub mesh: Option<PathBuf>,
}

/// Options of `endonav sim`.
#[derive(Debug, Clone, clap::Args)]
pub struct SimArgs {
    /// The world and its ramp.
    #[command(flatten)]
    pub world: WorldArgs,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// Loads `--mesh PATH` or builds the default robot. What the loader changed in the file
/// (dropped nodes, reoriented tets) goes to stderr, once per load.
pub fn load_mesh(path: Option<&Path>) -> Result<TetMesh, CliError> {
    match path {
        Some(p) => {
            let mesh = gmsh::load_robot(p)
                .map_err(|e| CliError::input(format!("mesh {}: {e}", p.display())))?;
            for note in &mesh.notes {
                eprintln!("mesh {}: {note}", p.display());
            }
            Ok(mesh)
        }
        None => RobotGeometry::default()
            .build()
            .map_err(|e| CliError::run(format!("default mesh: {e}"))),
    }
}

/// Ramps the tendons and the insertion linearly from the world's state to `cables` and
/// `insert_mm` over the first half of `steps`, then holds them; `each` sees the world
/// after every step.
pub fn ramp(
    world: &mut World,
    cables: [f64; 4],
    insert_mm: f64,
    steps: usize,
    mut each: impl FnMut(&World),
) -> Result<(), CliError> {
    let ramp = (steps / 2).max(1);
    let insert0 = world.insert_mm();
    for k in 1..=steps {
        let t = (k as f64 / ramp as f64).min(1.0);
        let controls = Controls {
            tendon_mm: cables.map(|c| c * t),
            insert_mm: insert0 + (insert_mm - insert0) * t,
        };
        world.step(&controls)?;
        each(world);
    }
    Ok(())
}

/// Runs the command and returns what to print.
pub fn run(args: &SimArgs) -> Result<String, CliError> {
    let w = &args.world;
    if w.steps == 0 {
        return Err(CliError::input("--steps must be at least 1"));
    }
    let mesh = load_mesh(w.mesh.as_deref())?;
    let config = WorldConfig {
        gravity_m_s2: w.gravity_m_s2,
        ..WorldConfig::default()
    };
    let mut world = World::new(config.clone(), &mesh)?;
    let model = world.model().clone();
    let start = Instant::now();
    ramp(&mut world, w.cables, w.insert_mm, w.steps, |_| {})?;
    let wall = start.elapsed().as_secs_f64();
    let r = world.report();
    let m = &config.material;
    let b = &config.box_pose;
    let round = |v: f64| (v * 1e6).round() / 1e6 + 0.0; // + 0.0: no "-0.0" in reports
    let v3 = |v: nalgebra::Vector3<f64>| [round(v.x), round(v.y), round(v.z)];
    let out = serde_json::json!({
        "tip_mm": r.tip_mm.map(round),
        "tip_dir": r.tip_dir.map(round),
        "axis": v3(model.axis),
        "tendon_dirs": model.tendon_dirs().map(v3),
        "tendon_offset_mm": round(m_to_mm(model.tendon_offset_m)),
        "lumen_diameter_mm": round(m_to_mm(2.0 * model.lumen_radius_m)),
        "outer_diameter_mm": round(m_to_mm(2.0 * model.radius_m)),
        "tendon_values_mm": r.tendon_values_mm.map(round),
        "tendon_tension_n": r.tendon_tension_n.map(round),
        "section_lengths_mm": model.section_lengths_m.map(|l| round(m_to_mm(l))),
        "insert_mm": round(r.insert_mm),
        "insert_range_mm": b.insert_range_mm,
        "free_length_mm": round(b.free_length_mm + r.insert_mm),
        "free_length_at_insert0_mm": b.free_length_mm,
        "young_modulus_pa": m.young_modulus_pa,
        "poisson_ratio": m.poisson_ratio,
        "density_kg_m3": m.density_kg_m3,
        "damping": {"rayleigh_mass_per_s": m.rayleigh_mass_per_s, "rayleigh_stiffness_s": m.rayleigh_stiffness_s},
        "integrator": {"method": "theta", "theta": config.theta, "substeps": config.substeps},
        "gravity_m_s2": config.gravity_m_s2,
        "control_dt_s": config.control_dt_s,
        "nodes": model.rest.len(),
        "tets": model.elements.len(),
        "elements": {"count": model.cells.len(), "kind": if model.cells.iter().all(|c| c.points.iter().all(|p| p.corners.len() == 6)) { "wedge6" } else { "tet10" }},
        "steps": w.steps,
        "sim_time_s": round(r.sim_time_s),
        "wall_time_s": round(wall),
    });
    if args.json {
        return Ok(out.to_string());
    }
    Ok(format!(
        "endonav sim: {} nodes, {} tets, {} steps ({:.2} s simulated in {:.2} s)\n\
         tip          [{:.2}, {:.2}, {:.2}] mm, direction [{:.3}, {:.3}, {:.3}]\n\
         tendons      [{:.2}, {:.2}, {:.2}, {:.2}] mm, tensions [{:.3}, {:.3}, {:.3}, {:.3}] N\n\
         insertion    {:.2} mm (range {:?}), free length {:.1} mm",
        model.rest.len(),
        model.elements.len(),
        w.steps,
        r.sim_time_s,
        wall,
        r.tip_mm[0],
        r.tip_mm[1],
        r.tip_mm[2],
        r.tip_dir[0],
        r.tip_dir[1],
        r.tip_dir[2],
        r.tendon_values_mm[0],
        r.tendon_values_mm[1],
        r.tendon_values_mm[2],
        r.tendon_values_mm[3],
        r.tendon_tension_n[0],
        r.tendon_tension_n[1],
        r.tendon_tension_n[2],
        r.tendon_tension_n[3],
        r.insert_mm,
        b.insert_range_mm,
        b.free_length_mm + r.insert_mm
    ))
}
