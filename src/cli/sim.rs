//! `endonav sim`: ramp the tendons and the insertion from rest over the first half of the
//! steps, hold them for the second half, and report the final state.

use super::{CliError, load_mesh};
use crate::sim::{Controls, World, WorldConfig};
use std::path::PathBuf;
use std::time::Instant;

/// Options of `endonav sim`.
#[derive(Debug, Clone)]
pub struct SimArgs {
    /// Target accumulated tendon values (mm).
    pub cables: [f64; 4],
    /// Target insertion (mm).
    pub insert_mm: f64,
    /// Gravity (m/s²), along -z.
    pub gravity: f64,
    /// Control steps.
    pub steps: usize,
    /// Optional Gmsh mesh.
    pub mesh: Option<PathBuf>,
    /// Print JSON.
    pub json: bool,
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
        world
            .step(&controls)
            .map_err(|e| CliError::run(e.to_string()))?;
        each(world);
    }
    Ok(())
}

/// Runs the command and returns what to print.
pub fn run(args: &SimArgs) -> Result<String, CliError> {
    if args.steps == 0 {
        return Err(CliError::input("--steps must be at least 1"));
    }
    let mesh = load_mesh(args.mesh.as_deref())?;
    let config = WorldConfig {
        gravity_m_s2: args.gravity,
        ..WorldConfig::default()
    };
    let mut world =
        World::new(config.clone(), &mesh).map_err(|e| CliError::input(e.to_string()))?;
    let model = world.model().clone();
    let start = Instant::now();
    ramp(&mut world, args.cables, args.insert_mm, args.steps, |_| {})?;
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
        "tendon_offset_mm": round(model.tendon_offset_m * 1e3),
        "lumen_diameter_mm": round(2e3 * model.lumen_radius_m),
        "outer_diameter_mm": round(2e3 * model.radius_m),
        "tendon_values_mm": r.tendon_values_mm.map(round),
        "tendon_tension_n": r.tendon_tension_n.map(round),
        "section_lengths_mm": model.section_lengths_m.map(|l| round(l * 1e3)),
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
        "steps": args.steps,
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
        args.steps,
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
