//! `endonav validate [--mesh M.msh] [--json] [--implicit-stress]`: the simulator against
//! the independent rod reference (`validate::rod`), on the default robot or on a user's
//! mesh, each figure beside its reference with the relative error and the tolerance it
//! must meet.
//!
//! - `tendon_bending`: one tendon pulled by Δ (the others released, gravity off), the tip
//!   angle against the rod's (5 %).
//! - `cantilever`: the robot held horizontally with 87 mm free (or less on a short mesh),
//!   sagging under gravity: the tip's sag against the rod's (5 %).
//! - `frequencies`: the two lowest bending frequencies of the hanging robot at the shortest
//!   and longest free length, from the linearised eigenproblem (5 %).
//! - `energy_drift`: damping 0, released from tendon 0 at 4 mm, 10 s at the control period,
//!   for Young's moduli of 0.1, 1 and 10 MPa:
//!   the largest |E(t) − E(0)| with E measured from the static hanging pose, against E(0)
//!   (`rel_error` is that fraction), at θ = 0.5 (1 %) and at the configured θ, where the
//!   figure is the largest growth of E over one first-mode period (1 %).
//! - `swing_decay`: the same release at full insertion with the default damping: the
//!   amplitude ratio per period against the rod's first bending mode with the same damping
//!   (`rel_error` is the absolute difference, 0.05), and the period (5 %).
//!
//! The rod's area, second moment and tendon offset come from the mesh: A and I from the
//! exact integrals over the tets of the tendon section (I about the axis normal to tendon
//! 0's direction), the offset from the model. The command exits with 1 when a figure is
//! outside its tolerance, 2 on bad input. Every case starts from the default
//! configuration, or with `--implicit-stress` from the one with the full tangent.

use super::CliError;
use super::sim::load_mesh;
use crate::sim::mesh::Section;
use crate::sim::{Controls, Material, TetMesh, World, WorldConfig};
use crate::util::units::{m_to_mm, mm_to_m};
use crate::validate::rod::{ClampedRod, DampedStiffness, ModeKind, RodSection, TendonSpan};
use std::path::PathBuf;

/// Options of `endonav validate`.
#[derive(Debug, Clone, clap::Args)]
pub struct ValidateArgs {
    /// A Gmsh MSH 4.1 robot to check instead of the default one.
    #[arg(long)]
    pub mesh: Option<PathBuf>,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
    /// Take the stress part of the stiffness implicitly (`WorldConfig::implicit_stress`).
    #[arg(long)]
    pub implicit_stress: bool,
}

/// One figure beside its reference.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Comparison {
    /// What was measured.
    pub case: String,
    /// The simulator's figure.
    pub measured: f64,
    /// The reference's figure.
    pub reference: f64,
    /// |measured − reference| / |reference| (for `energy_drift`: the drift over E(0)).
    pub rel_error: f64,
    /// The largest `rel_error` allowed.
    pub tolerance: f64,
}

impl Comparison {
    fn new(case: String, measured: f64, reference: f64, tolerance: f64) -> Self {
        Self {
            case,
            measured,
            reference,
            rel_error: ((measured - reference) / reference).abs(),
            tolerance,
        }
    }

    /// Whether the figure meets its tolerance.
    pub fn passes(&self) -> bool {
        self.rel_error <= self.tolerance
    }
}

/// Every comparison, by group.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Report {
    /// Tip angle of one pulled tendon.
    pub tendon_bending: Vec<Comparison>,
    /// Horizontal sag under gravity.
    pub cantilever: Vec<Comparison>,
    /// Hanging bending frequencies.
    pub frequencies: Vec<Comparison>,
    /// Energy drift without damping.
    pub energy_drift: Vec<Comparison>,
    /// The released swing's decay and period with the default damping.
    pub swing_decay: Vec<Comparison>,
}

impl Report {
    fn all(&self) -> impl Iterator<Item = &Comparison> {
        self.tendon_bending
            .iter()
            .chain(&self.cantilever)
            .chain(&self.frequencies)
            .chain(&self.energy_drift)
            .chain(&self.swing_decay)
    }
}

/// The cross-section of the rod reference, from the mesh's tendon section: area A (m²) and
/// second moment I (m⁴) about the axis normal to tendon 0's direction (the mesh frame's x).
pub fn mesh_section(mesh: &TetMesh) -> Result<(f64, f64), CliError> {
    let (mut volume, mut second) = (0.0, 0.0);
    for (t, s) in mesh.tets.iter().zip(&mesh.tet_sections) {
        if *s != Section::Tendon {
            continue;
        }
        let p = t.map(|i| mesh.nodes[i]);
        let v = crate::sim::mesh::signed_volume(&p[0], &p[1], &p[2], &p[3]).abs();
        // ∫ x² dV over a tet is V/20 (Σ x_i² + (Σ x_i)²).
        let sum: f64 = p.iter().map(|q| q.x).sum();
        let squares: f64 = p.iter().map(|q| q.x * q.x).sum();
        volume += v;
        second += v / 20.0 * (squares + sum * sum);
    }
    let length = mesh.section_lengths_m[1];
    if volume <= 0.0 || length <= 0.0 {
        return Err(CliError::input(
            "the mesh has no tendon section to take the rod's cross-section from",
        ));
    }
    Ok((volume / length, second / length))
}

/// The length (m) of the world's robot outside the box as the mesh holds it: from its
/// tip to the last layer of nodes in the box (the clamp), which a mesh's layers may put a
/// little below the configured exit.
fn clamped_length_m(world: &World) -> f64 {
    let m = world.model();
    let s_exit = m.s_exit0 - mm_to_m(world.insert_mm());
    let clamp =
        m.s.iter()
            .copied()
            .filter(|&s| s <= s_exit + 1e-9)
            .fold(f64::NEG_INFINITY, f64::max);
    m.length_m - clamp.max(0.0)
}

/// The rod reference of a robot of `free_length_m`, with the mesh's section.
fn rod_of(
    config: &WorldConfig,
    section: (f64, f64),
    offset_m: f64,
    free_m: f64,
) -> Result<ClampedRod, CliError> {
    let s = RodSection::from_area_inertia(&config.material, section.0, section.1, offset_m)
        .map_err(|e| CliError::input(format!("rod reference: {e}")))?;
    Ok(ClampedRod::new(s, free_m, 200))
}

fn run_err(what: &str) -> impl Fn(String) -> CliError + '_ {
    move |e| CliError::run(format!("{what}: {e}"))
}

/// Holds `controls` for `steps` steps.
fn hold(world: &mut World, controls: Controls, steps: usize) -> Result<(), CliError> {
    for _ in 0..steps {
        world
            .step(&controls)
            .map_err(|e| CliError::run(e.to_string()))?;
    }
    Ok(())
}

/// Angle (rad) between the front end and the insertion axis.
fn tip_angle(world: &World) -> f64 {
    let d = world.tip_dir();
    let a = world.model().axis;
    (d[0] * a.x + d[1] * a.y + d[2] * a.z)
        .clamp(-1.0, 1.0)
        .acos()
}

/// Tendon bending at Δ = 0.5, 2, 4 and 7 mm, tendons 0 to 3 in turn. The pull is a step
/// from rest and the reference is static, so the robot is damped ten times the default to
/// settle within the hold (damping does not move the equilibrium): at the default damping the
/// loaded Gmsh robot was still 22 % short after 230 steps (0.49 rad against the 0.63 rad a
/// slow ramp reaches).
pub fn tendon_bending(
    mesh: &TetMesh,
    section: (f64, f64),
    base: &WorldConfig,
) -> Result<Vec<Comparison>, CliError> {
    let mut config = WorldConfig {
        gravity_m_s2: 0.0,
        ..base.clone()
    };
    config.material.rayleigh_stiffness_s = 0.05; // settle: only the statics matter
    let mut world = World::new(config.clone(), mesh).map_err(|e| CliError::input(e.to_string()))?;
    let free = clamped_length_m(&world);
    let rod = rod_of(&config, section, world.model().tendon_offset_m, free)?
        .with_tendon(TendonSpan::endonav(free));
    let mut rows = Vec::new();
    for (tendon, delta_mm) in [(0, 0.5), (1, 2.0), (2, 4.0), (3, 7.0)] {
        world.reset();
        let mut pull = [-7.0; 4];
        pull[tendon] = delta_mm;
        let controls = Controls {
            tendon_mm: pull,
            insert_mm: 0.0,
        };
        hold(&mut world, controls, 150 + 20 * delta_mm as usize)?;
        let reference = rod
            .solve_statics(mm_to_m(delta_mm))
            .map_err(|e| run_err("rod")(e.to_string()))?
            .tip_angle_rad();
        rows.push(Comparison::new(
            format!("tendon {tendon}, Δ = {delta_mm} mm: tip angle (rad)"),
            tip_angle(&world),
            reference,
            0.05,
        ));
    }
    Ok(rows)
}

/// The horizontal cantilever's sag.
pub fn cantilever(
    mesh: &TetMesh,
    section: (f64, f64),
    base: &WorldConfig,
) -> Result<Vec<Comparison>, CliError> {
    // 87 mm keeps the sag near a tenth of the length; a short mesh keeps 10 mm clamped.
    let length_mm = 87.0f64.min(m_to_mm(mesh.length_m()) - 10.0);
    let mut config = base.clone();
    config.box_pose.axis = [1.0, 0.0, 0.0];
    config.box_pose.tendon0_dir = [0.0, 0.0, 1.0];
    config.box_pose.free_length_mm = length_mm;
    config.box_pose.insert_range_mm = [0.0, 0.0];
    config.material.rayleigh_stiffness_s = 0.05; // settle quickly: only the statics matter
    let mut world = World::new(config.clone(), mesh).map_err(|e| CliError::input(e.to_string()))?;
    let slack = Controls {
        tendon_mm: [-7.0; 4],
        insert_mm: 0.0,
    };
    hold(&mut world, slack, 150)?;
    let sag_mm = -world.tip_mm()[2];
    let rod = rod_of(&config, section, 0.0, clamped_length_m(&world))?
        .with_gravity(config.gravity_m_s2, std::f64::consts::FRAC_PI_2);
    let reference = -m_to_mm(
        rod.solve_statics(0.0)
            .map_err(|e| run_err("rod")(e.to_string()))?
            .tip_m()
            .y,
    );
    Ok(vec![Comparison::new(
        format!("{length_mm:.0} mm horizontal, sag under gravity (mm)"),
        sag_mm,
        reference,
        0.05,
    )])
}

/// The hanging robot's two lowest bending frequencies at both ends of the insertion range.
pub fn frequencies(
    mesh: &TetMesh,
    section: (f64, f64),
    base: &WorldConfig,
) -> Result<Vec<Comparison>, CliError> {
    let mut config = base.clone();
    config.material.rayleigh_stiffness_s = 0.05; // settle to the hanging pose quickly
    let mut world = World::new(config.clone(), mesh).map_err(|e| CliError::input(e.to_string()))?;
    let mut rows = Vec::new();
    for insert_mm in config.box_pose.insert_range_mm {
        world.reset();
        let slack = Controls {
            tendon_mm: [-7.0; 4],
            insert_mm,
        };
        hold(&mut world, slack, 200)?;
        let measured = world
            .bending_frequencies_hz(2)
            .map_err(|e| CliError::run(e.to_string()))?;
        let free_m = clamped_length_m(&world);
        let rod = rod_of(&config, section, 0.0, free_m)?.with_gravity(config.gravity_m_s2, 0.0);
        let rod_err = run_err("rod");
        let hanging = rod.solve_statics(0.0).map_err(|e| rod_err(e.to_string()))?;
        let reference = rod
            .bending_frequencies_hz(&hanging, 2)
            .map_err(|e| rod_err(e.to_string()))?;
        for (k, (m, r)) in measured.iter().zip(&reference).enumerate() {
            rows.push(Comparison::new(
                format!(
                    "hanging, {:.0} mm free: bending mode {} (Hz)",
                    m_to_mm(free_m),
                    k + 1
                ),
                *m,
                *r,
                0.05,
            ));
        }
    }
    Ok(rows)
}

/// The released swing with the default damping: bent by tendon 0 at 4 mm at full
/// insertion, let go at once, the tip's lateral swing decays per period as the rod's first
/// bending mode does with the same damping (β_K on the material stiffness, as the FEM
/// damps; α on the mass). Rows: the amplitude ratio per period (`rel_error` is the absolute
/// difference of the ratios, tolerance 0.05) and the period (5 %).
pub fn swing_decay(
    mesh: &TetMesh,
    section: (f64, f64),
    base: &WorldConfig,
) -> Result<Vec<Comparison>, CliError> {
    let config = WorldConfig {
        // Released at once: the motor lets go of the cable in one step.
        tendon_rate_mm_per_step: 20.0,
        ..base.clone()
    };
    let mut world = World::new(config.clone(), mesh).map_err(|e| CliError::input(e.to_string()))?;
    let insert_mm = config.box_pose.insert_range_mm[1];
    for k in 1..=90 {
        let t = (k as f64 / 45.0).min(1.0);
        let bend = Controls {
            tendon_mm: [4.0 * t, -7.0, -7.0, -7.0],
            insert_mm: insert_mm * t,
        };
        hold(&mut world, bend, 1)?;
    }
    let dir = world.model().tendon_dirs()[0];
    let slack = Controls {
        tendon_mm: [-7.0; 4],
        insert_mm,
    };
    let mut lateral = Vec::new();
    for _ in 0..240 {
        hold(&mut world, slack, 1)?;
        let tip = world.tip_mm();
        lateral.push(tip[0] * dir[0] + tip[1] * dir[1] + tip[2] * dir[2]);
    }
    let (period_steps, ratio) = swing_of(&lateral)
        .ok_or_else(|| CliError::run("the released robot does not swing".to_string()))?;
    let period_s = period_steps * config.control_dt_s;
    let free_m = clamped_length_m(&world);
    let rod = rod_of(&config, section, 0.0, free_m)?.with_gravity(config.gravity_m_s2, 0.0);
    let rod_err = run_err("rod");
    let hanging = rod.solve_statics(0.0).map_err(|e| rod_err(e.to_string()))?;
    let modes = rod.modes(&hanging).map_err(|e| rod_err(e.to_string()))?;
    let first = modes
        .iter()
        .find(|m| m.kind == ModeKind::Bending)
        .ok_or_else(|| rod_err("no bending mode".to_string()))?;
    let reference = first
        .decay_per_period(&config.material, DampedStiffness::Material)
        .ok_or_else(|| rod_err("the first mode is overdamped".to_string()))?;
    let free_mm = m_to_mm(free_m);
    let mut decay = Comparison::new(
        format!("released, {free_mm:.0} mm free: amplitude ratio per period"),
        ratio,
        reference,
        0.05,
    );
    decay.rel_error = (ratio - reference).abs();
    let period = Comparison::new(
        format!("released, {free_mm:.0} mm free: period (s)"),
        period_s,
        1.0 / first.frequency_hz,
        0.05,
    );
    Ok(vec![decay, period])
}

/// The period (in samples) and the amplitude ratio over one period of a decaying swing
/// `lateral`, about the mean of its second half; `None` with fewer than six crossings.
fn swing_of(lateral: &[f64]) -> Option<(f64, f64)> {
    let half = lateral.len() / 2;
    let mean = lateral[half..].iter().sum::<f64>() / (lateral.len() - half) as f64;
    let crossings: Vec<f64> = (1..lateral.len())
        .filter(|&k| (lateral[k - 1] - mean) * (lateral[k] - mean) < 0.0)
        .map(|k| k as f64 - (lateral[k] - mean) / (lateral[k] - lateral[k - 1]))
        .collect();
    if crossings.len() < 6 {
        return None;
    }
    // The largest excursion between two crossings.
    let peak = |a: f64, b: f64| {
        let (a, b) = (
            a.ceil() as usize,
            (b.floor() as usize).min(lateral.len() - 1),
        );
        lateral[a.min(b)..=b]
            .iter()
            .map(|v| (v - mean).abs())
            .fold(0.0, f64::max)
    };
    let period = (crossings[5] - crossings[1]) / 2.0;
    let ratio = peak(crossings[3], crossings[4]) / peak(crossings[1], crossings[2]);
    Some((period, ratio))
}

/// Energy drift without damping after a release from tendon 0 at 4 mm, for Young's moduli
/// of 100 kPa, 1 MPa and 10 MPa (the range the integrator is checked for).
pub fn energy_drift(mesh: &TetMesh, base: &WorldConfig) -> Result<Vec<Comparison>, CliError> {
    let mut rows = Vec::new();
    for young_pa in [1e5, 1e6, 1e7] {
        rows.extend(energy_drift_at(mesh, young_pa, base)?);
    }
    Ok(rows)
}

/// [`energy_drift`] at one Young's modulus (Pa): at θ = 0.5, the largest |E(t) − E(0)|; at
/// the configured θ, the largest growth of E over one first-mode period; each against E(0)
/// with a tolerance of 1 %.
pub fn energy_drift_at(
    mesh: &TetMesh,
    young_pa: f64,
    base: &WorldConfig,
) -> Result<Vec<Comparison>, CliError> {
    let configured = base.theta;
    let mut rows = Vec::new();
    for theta in [0.5, configured] {
        let (e0, drift, growth, diverged) = release_energy(mesh, theta, young_pa, base)?;
        // A run that diverged fails its figure, with the time it lasted.
        let lasted = diverged.map_or(String::new(), |t| format!(", diverged after {t:.2} s"));
        let e_mpa = young_pa / 1e6; // Pa → MPa
        let (what, measured, rel) = if theta == 0.5 {
            ("largest |E(t) − E(0)| over 10 s", drift, drift / e0)
        } else {
            (
                "largest growth of E over one period in 10 s",
                growth,
                growth.max(0.0) / e0,
            )
        };
        let mut row = Comparison::new(
            format!("E = {e_mpa} MPa, θ = {theta}: {what} (J){lasted}"),
            measured,
            e0,
            0.01,
        );
        row.rel_error = if diverged.is_some() { f64::MAX } else { rel };
        rows.push(row);
    }
    Ok(rows)
}

/// E(0), the largest |E(t) − E(0)|, the largest growth of E over one first-mode period
/// and, if the run diverged, when (s), for a release from tendon 0 at 4 mm with damping 0
/// at `theta` with Young's modulus `young_pa`; E from the static hanging pose.
fn release_energy(
    mesh: &TetMesh,
    theta: f64,
    young_pa: f64,
    base: &WorldConfig,
) -> Result<(f64, f64, f64, Option<f64>), CliError> {
    let build =
        |config: WorldConfig| World::new(config, mesh).map_err(|e| CliError::input(e.to_string()));
    let settle = WorldConfig {
        material: Material {
            young_modulus_pa: young_pa,
            rayleigh_stiffness_s: 0.05,
            ..Material::default()
        },
        ..base.clone()
    };
    let slack = Controls {
        tendon_mm: [-7.0; 4],
        insert_mm: 0.0,
    };
    let mut hanging = build(settle.clone())?;
    hold(&mut hanging, slack, 200)?;
    let e_hang = hanging.energy().total_j();
    let period_s = 1.0
        / hanging
            .bending_frequencies_hz(1)
            .map_err(|e| CliError::run(e.to_string()))?
            .first()
            .copied()
            .unwrap_or(1.0);
    let mut bent = build(settle)?;
    let pull = Controls {
        tendon_mm: [4.0, -7.0, -7.0, -7.0],
        insert_mm: 0.0,
    };
    hold(&mut bent, pull, 300)?;
    let free = WorldConfig {
        theta,
        material: Material {
            young_modulus_pa: young_pa,
            rayleigh_mass_per_s: 0.0,
            rayleigh_stiffness_s: 0.0,
            ..Material::default()
        },
        // Released at once: the motor lets go of the cable in one step.
        tendon_rate_mm_per_step: 20.0,
        ..base.clone()
    };
    let mut world = build(free.clone())?;
    world.restore(&bent.snapshot());
    let e0 = world.energy().total_j() - e_hang;
    let steps = (10.0 / free.control_dt_s).round() as usize;
    let per_period = ((period_s / free.control_dt_s).round() as usize).max(1);
    let mut energy = vec![e0];
    let mut diverged = None;
    for k in 0..steps {
        if world.step(&slack).is_err() {
            diverged = Some(k as f64 * free.control_dt_s);
            break;
        }
        energy.push(world.energy().total_j() - e_hang);
    }
    let drift = energy.iter().map(|e| (e - e0).abs()).fold(0.0, f64::max);
    let growth = energy
        .windows(per_period + 1)
        .map(|w| w[per_period] - w[0])
        .fold(f64::NEG_INFINITY, f64::max);
    Ok((e0, drift, growth, diverged))
}

/// Runs `endonav validate`: the report as text or JSON, and whether every figure passes.
pub fn run(args: &ValidateArgs) -> Result<(String, bool), CliError> {
    let mesh = load_mesh(args.mesh.as_deref())?;
    let section = mesh_section(&mesh)?;
    let base = WorldConfig {
        implicit_stress: args.implicit_stress,
        ..WorldConfig::default()
    };
    let report = Report {
        tendon_bending: tendon_bending(&mesh, section, &base)?,
        cantilever: cantilever(&mesh, section, &base)?,
        frequencies: frequencies(&mesh, section, &base)?,
        energy_drift: energy_drift(&mesh, &base)?,
        swing_decay: swing_decay(&mesh, section, &base)?,
    };
    let passes = report.all().all(Comparison::passes);
    if args.json {
        return Ok((serde_json::to_string(&report).unwrap_or_default(), passes));
    }
    let mut out = format!(
        "endonav validate: {} against the rod reference (A = {:.2} mm², I = {:.2} mm⁴)\n",
        args.mesh
            .as_ref()
            .map_or("the default robot".into(), |p| p.display().to_string()),
        section.0 * 1e6,  // m² → mm²
        section.1 * 1e12  // m⁴ → mm⁴
    );
    for (group, rows) in [
        ("tendon_bending", &report.tendon_bending),
        ("cantilever", &report.cantilever),
        ("frequencies", &report.frequencies),
        ("energy_drift", &report.energy_drift),
        ("swing_decay", &report.swing_decay),
    ] {
        out.push_str(&format!("{group}\n"));
        for r in rows {
            out.push_str(&format!(
                "  {:<58} {:>10.4} vs {:>10.4}  error {:>6.2} % (tolerance {:.0} %) {}\n",
                r.case,
                r.measured,
                r.reference,
                100.0 * r.rel_error,
                100.0 * r.tolerance,
                if r.passes() { "ok" } else { "OUTSIDE" }
            ));
        }
    }
    Ok((out, passes))
}
