//! Validation of the simulation core against the independent rod reference
//! (`validate::rod`, through `endonav validate`'s comparisons) and physical expectations.
//! Each test prints what it measured, so `cargo test --release -- --nocapture` shows the
//! figures quoted in the README.

mod common;
use common::{default_world, dot, hold, polygon_section};
use endonav::cli::validate::{
    cantilever, energy_drift_at, frequencies, swing_decay, tendon_bending,
};
use endonav::sim::{Controls, RobotGeometry, World, WorldConfig};
use endonav::util::units::mm_to_m;

fn tip_angle(world: &World) -> f64 {
    let axis = world.model().axis;
    dot(world.tip_dir(), axis).clamp(-1.0, 1.0).acos()
}

/// The cantilever and the tendon bending of a Gmsh robot against the rod with its own
/// section (A and I from its tets), each within `endonav validate`'s 5 %.
fn loaded_robot_matches_the_rod(file: &str) {
    let path = std::path::Path::new("tests/fixtures").join(file);
    let mesh = endonav::sim::gmsh::load_robot(&path).unwrap();
    let section = endonav::cli::validate::mesh_section(&mesh).unwrap();
    let rows = cantilever(&mesh, section, &WorldConfig::default())
        .unwrap()
        .into_iter()
        .chain(tendon_bending(&mesh, section, &WorldConfig::default()).unwrap());
    for row in rows {
        println!(
            "{file}: {}: {:.4}, rod {:.4}, ratio {:.3}",
            row.case,
            row.measured,
            row.reference,
            row.measured / row.reference
        );
        assert!(row.passes(), "{file}: {row:?}");
    }
}

/// Validation 1d. The shipped Gmsh robot (1073 nodes, 3345 linear tets with physical
/// groups), integrated as quadratic tets, does not lock: its linear tets, grouped three by
/// three under one dilatation, were 29 % stiff in the cantilever and 8–9.5 % short in
/// tendon bending.
#[test]
fn a_gmsh_robot_does_not_lock() {
    loaded_robot_matches_the_rod("gmsh_robot_groups.msh");
}

/// Validation 1d. The 4 mm Gmsh rod without groups (sections by extents) likewise; its
/// linear tets reached 0.71 of Euler–Bernoulli.
#[test]
fn the_4_mm_gmsh_rod_does_not_lock() {
    loaded_robot_matches_the_rod("gmsh_rod_nogroups.msh");
}

/// Validation 1. One tendon shortened by Δ (the others released, so they stay slack, gravity
/// off) bends the tendon section toward it, in its plane, by the rod reference's angle
/// (`validate::rod`: θ = Δ / (r + I / (A r)) for this load, up to large angles), within
/// 5 %: tendons 0 to 3 at Δ = 0.5, 2, 4 and 7 mm (`endonav validate`'s cases). The 5 % is
/// the bound for an element that does not lock; the linear tets were 7–9 % short.
#[test]
fn tendon_bending_matches_the_rod_reference() {
    let mesh = RobotGeometry::default().build().unwrap();
    let section = polygon_section(12, mesh.radius_m);
    for row in tendon_bending(&mesh, section, &WorldConfig::default()).unwrap() {
        println!(
            "{}: {:.4}, rod {:.4}, ratio {:.3}",
            row.case,
            row.measured,
            row.reference,
            row.measured / row.reference
        );
        assert!(row.rel_error < 0.05, "{row:?}");
    }
    // The direction: toward the pulled tendon, in its plane.
    let config = WorldConfig {
        gravity_m_s2: 0.0,
        ..WorldConfig::default()
    };
    let mut world = default_world(config);
    let dirs = world.model().tendon_dirs();
    for tendon in 0..4 {
        world.reset();
        let mut pull = [-7.0; 4];
        pull[tendon] = 3.0;
        hold(
            &mut world,
            Controls {
                tendon_mm: pull,
                insert_mm: 0.0,
            },
            150,
        );
        let tip = world.tip_mm();
        let toward = dot(tip, dirs[tendon]);
        let sideways = dot(tip, dirs[(tendon + 1) % 4]).abs();
        assert!(toward > 5.0, "tendon {tendon} bends away: {tip:?}");
        assert!(
            sideways < 0.01 * toward,
            "tendon {tendon} leaves its plane: {tip:?}"
        );
    }
}

/// Validation 2. A horizontal cantilever of 87 mm under its own weight (sag about a tenth of
/// its length) sags within 5 % of the rod reference at the default resolution, and
/// refining the mesh axially and across the radius brings it closer (`endonav validate`'s
/// case, on each mesh with its own polygon's A and I).
#[test]
fn cantilever_sags_like_the_rod_reference() {
    let mut errors = Vec::new();
    for (rings, segments, spacing) in [(1, 12, 2.0), (1, 12, 1.0), (3, 6, 1.0)] {
        let geometry = RobotGeometry {
            back_mm: 10.0,
            rings,
            segments,
            fine_spacing_mm: spacing,
            growth: 1.0,
            max_spacing_mm: spacing,
            ..RobotGeometry::default()
        };
        let mesh = geometry.build().unwrap();
        let section = polygon_section(rings * segments, mesh.radius_m);
        let row = cantilever(&mesh, section, &WorldConfig::default())
            .unwrap()
            .remove(0);
        println!(
            "cantilever rings {rings} segments {segments} spacing {spacing} mm ({} nodes): {}: {:.3} mm, rod {:.3} mm, ratio {:.3}",
            mesh.nodes.len(),
            row.case,
            row.measured,
            row.reference,
            row.measured / row.reference
        );
        errors.push(row.rel_error);
    }
    assert!(errors[0] < 0.05, "default resolution: {:.3} off", errors[0]);
    assert!(
        errors[2] < errors[0],
        "refinement does not approach the rod: {errors:?}"
    );
}

/// Validation 2b. The first two bending frequencies of the hanging robot (free length 120
/// and 200 mm), from its linearised eigenproblem about the hanging pose, within 5 % of the
/// rod reference's (gravity on, tendons slack, x/y pairs counted once).
#[test]
fn hanging_frequencies_match_the_rod_reference() {
    let mesh = RobotGeometry::default().build().unwrap();
    let rows = frequencies(
        &mesh,
        polygon_section(12, mesh.radius_m),
        &WorldConfig::default(),
    )
    .unwrap();
    assert_eq!(rows.len(), 4, "{rows:?}");
    for row in rows {
        println!(
            "{}: {:.3}, rod {:.3}",
            row.case, row.measured, row.reference
        );
        assert!(row.rel_error < 0.05, "{row:?}");
    }
}

/// Validation 3. Equal pulls on opposite tendons do not bend; tendons k and k+2 give mirror images.
#[test]
fn opposite_tendons_are_symmetric() {
    let mut world = default_world(WorldConfig::default());
    hold(
        &mut world,
        Controls {
            tendon_mm: [3.0, -7.0, 3.0, -7.0],
            insert_mm: 0.0,
        },
        120,
    );
    let theta = tip_angle(&world);
    println!("equal pulls on tendons 0 and 2: tip angle {theta:.2e} rad");
    assert!(theta < 1e-3);
    let dirs = world.model().tendon_dirs();
    // From rest, pull one tendon by 4 mm (the others released) and hold.
    let tip_after_pull = |world: &mut World, tendon: usize| {
        let mut pull = [-7.0; 4];
        pull[tendon] = 4.0;
        world.reset();
        hold(
            world,
            Controls {
                tendon_mm: pull,
                insert_mm: 0.0,
            },
            120,
        );
        world.tip_mm()
    };
    for (k, dir) in dirs.iter().enumerate().take(2) {
        let a = tip_after_pull(&mut world, k);
        let b = tip_after_pull(&mut world, k + 2);
        let (la, lb) = (dot(a, *dir), dot(b, *dir));
        println!(
            "tendon {k}: {la:.3} mm, tendon {}: {lb:.3} mm along tendon {k}'s direction",
            k + 2
        );
        assert!(
            la > 5.0 && (la + lb).abs() < 0.02 * la,
            "not mirror images: {a:?} vs {b:?}"
        );
        assert!((a[2] - b[2]).abs() < 0.02 * la);
    }
}

/// The most kinetic + elastic energy random commands can give the default robot, from the
/// rod of the same section (A, I of the meshed 12-gon), not from the FEM (J). The cables
/// are displacement-controlled and move at most 1 mm per step, so what they store is at
/// most the static energy ½ T·Δ of the worst corner of [-7, 7]⁴ (the taut set solving
/// C T = Δ with T ≥ 0, C_ij = L_t (r² cos(φ_i − φ_j) / EI + 1 / EA)); gravity can turn at
/// most m g ℓ of the free part into motion (its centre of mass falls less than ℓ); the box
/// adds the kinetic energy of the whole robot at the insertion rate. 0.084 J by default.
fn random_command_energy_bound_j(world: &World) -> f64 {
    use nalgebra::{DMatrix, DVector};
    let m = world.model();
    let cfg = &m.config;
    let (area, inertia) = polygon_section(12, m.radius_m);
    let e = cfg.material.young_modulus_pa;
    let (r, l_t) = (m.tendon_offset_m, m.section_lengths_m[1]);
    let delta = mm_to_m(cfg.tendon_limit_mm);
    let compliance = |i: usize, j: usize| {
        let angle = std::f64::consts::FRAC_PI_2 * (i as f64 - j as f64);
        l_t * (r * r * angle.cos() / (e * inertia) + 1.0 / (e * area))
    };
    let mut cables_j: f64 = 0.0;
    for set in 1..16usize {
        let taut: Vec<usize> = (0..4).filter(|k| set & (1 << k) != 0).collect();
        let c = DMatrix::from_fn(taut.len(), taut.len(), |a, b| compliance(taut[a], taut[b]));
        let tension = c
            .lu()
            .solve(&DVector::from_element(taut.len(), delta))
            .unwrap();
        if tension.iter().all(|&t| t >= 0.0) {
            cables_j = cables_j.max(0.5 * tension.sum() * delta);
        }
    }
    let line_mass = cfg.material.density_kg_m3 * area;
    let [_, max_insert_mm] = cfg.box_pose.insert_range_mm;
    let free_length = mm_to_m(cfg.box_pose.free_length_mm + max_insert_mm);
    let gravity_j = line_mass * free_length * cfg.gravity_m_s2.abs() * free_length;
    let box_speed = mm_to_m(cfg.insert_rate_mm_per_step) / cfg.control_dt_s;
    let box_j = 0.5 * line_mass * m.length_m * box_speed * box_speed;
    cables_j + gravity_j + box_j
}

/// Ten thousand random commands from seed 42, every 50th a jump to extremes (every tendon at
/// ±7, the insertion at a limit); returns the largest kinetic + elastic energy over the
/// steps (J), sampled at every step. Panics on an error or a non-finite tip.
fn random_commands_largest_energy_j(world: &mut World) -> f64 {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(42);
    let [lo, hi] = world.model().config.box_pose.insert_range_mm;
    let mut max_energy: f64 = 0.0;
    let mut controls = Controls::default();
    for step in 0..10_000 {
        if step % 50 == 0 {
            controls.tendon_mm =
                [0, 1, 2, 3].map(|_| if rng.random_bool(0.5) { 7.0 } else { -7.0 });
            controls.insert_mm = if rng.random_bool(0.5) { hi } else { lo };
        } else {
            for t in &mut controls.tendon_mm {
                *t = (*t + rng.random_range(-1.0..1.0)).clamp(-7.0, 7.0);
            }
            controls.insert_mm = (controls.insert_mm + rng.random_range(-3.0..3.0)).clamp(lo, hi);
        }
        let report = world
            .step(&controls)
            .unwrap_or_else(|e| panic!("step {step}: {e}"));
        assert!(report.tip_mm.iter().all(|v| v.is_finite()));
        let (kinetic, elastic) = world.energies_j();
        max_energy = max_energy.max(kinetic + elastic);
    }
    max_energy
}

/// Validation 4. Ten thousand random commands, extremes included, without NaN or error.
#[test]
fn random_commands_stay_stable() {
    let mut world = default_world(WorldConfig::default());
    let max_energy = random_commands_largest_energy_j(&mut world);
    println!("10 000 random steps: largest kinetic + elastic energy {max_energy:.4} J");
}

/// Issue 14, point 7: the energy of those steps stays below the rod's bound
/// ([`random_command_energy_bound_j`]). Without the turn-limited sub-steps of
/// `World::step` it reached 1.41 J: at step 1165, with three cables taut, points near the
/// tendons' anchor turned 0.53 rad in one step (the tip's direction 0.09 rad), and the
/// frozen rotations took that turn along its tangent, dilating the free part (det F up to
/// 1.34). The same step in 8 sub-steps turns them 0.34 rad and stores 0.023 J.
#[test]
fn random_command_energy_stays_within_the_rods_bound() {
    let mut world = default_world(WorldConfig::default());
    let max_energy = random_commands_largest_energy_j(&mut world);
    let bound = random_command_energy_bound_j(&world);
    println!("largest kinetic + elastic energy {max_energy:.4} J, rod bound {bound:.4} J");
    assert!(max_energy < bound, "energy grew to {max_energy} J");
}

/// Validation 5. Insertion moves a straight robot's tip along the axis; nodes inside the box stay on it.
#[test]
fn insertion_moves_the_tip_along_the_axis() {
    let mut world = default_world(WorldConfig::default());
    hold(&mut world, Controls::default(), 30);
    let before = world.tip_mm();
    let x = 40.0;
    hold(
        &mut world,
        Controls {
            tendon_mm: [0.0; 4],
            insert_mm: x,
        },
        60,
    );
    let after = world.tip_mm();
    let moved = [0, 1, 2].map(|k| after[k] - before[k]);
    let along = dot(moved, world.model().axis);
    println!("insert {x} mm: tip moved {along:.3} mm along the axis, {moved:?}");
    assert!((along - x).abs() < 0.02 * x);
    let m = world.model().clone();
    let free = m.free_nodes(world.insert_mm());
    for i in free..m.rest.len() {
        let expected = m.rest[i] + m.axis * (x * 1e-3);
        assert!(
            (world.positions()[i] - expected).norm() < 1e-12,
            "node {i} in the box left its track"
        );
    }
}

/// The released robot swings about its hanging pose at the rod's first bending period
/// (`validate::rod`, the same free length and section), within 5 %: the rod's modes are
/// within 1.5 % of the FEM's linearised ones, and the θ-method at the control period shifts
/// the period by about (ωh)²/12, 1 %.
#[test]
fn released_robot_swings_at_the_rods_period() {
    let mesh = RobotGeometry::default().build().unwrap();
    let section = polygon_section(12, mesh.radius_m);
    let rows = swing_decay(&mesh, section, &WorldConfig::default()).unwrap();
    for row in &rows {
        println!(
            "{}: {:.4}, rod {:.4}",
            row.case, row.measured, row.reference
        );
    }
    let period = rows
        .iter()
        .find(|r| r.case.ends_with("period (s)"))
        .unwrap();
    assert!(period.passes(), "{period:?}");
}

/// With the default damping the swing decays per period as the rod's first mode with the
/// same damping, within 0.05 (issue 14, point 2). Open: the frozen rotations leave the
/// stress stiffness explicit, which feeds energy back into the swing; measured 0.98
/// against the rod's 0.90. `cargo test --release --test validation -- --ignored` runs it.
#[test]
#[ignore = "open: the explicit stress stiffness offsets the damping (0.98 per period, rod 0.90)"]
fn released_robot_decays_like_the_rod() {
    let mesh = RobotGeometry::default().build().unwrap();
    let section = polygon_section(12, mesh.radius_m);
    let rows = swing_decay(&mesh, section, &WorldConfig::default()).unwrap();
    let decay = rows.iter().find(|r| r.case.contains("ratio")).unwrap();
    println!(
        "{}: {:.4}, rod {:.4}",
        decay.case, decay.measured, decay.reference
    );
    assert!(decay.passes(), "{decay:?}");
}

/// Without damping, released from tendon 0 at 4 mm, the default material at the default θ
/// never gains more than 1 % of E(0) over a first-mode period in 10 s (E from the static
/// hanging pose; `endonav validate`'s energy case).
#[test]
fn undamped_energy_does_not_grow_at_the_default_setting() {
    let mesh = RobotGeometry::default().build().unwrap();
    let rows = energy_drift_at(
        &mesh,
        WorldConfig::default().material.young_modulus_pa,
        &WorldConfig::default(),
    )
    .unwrap();
    let default = rows.last().unwrap();
    println!(
        "{}: {:.3e} J against E(0) {:.3e} J",
        default.case, default.measured, default.reference
    );
    assert!(default.passes(), "{default:?}");
}

/// With the stress stiffness implicit (`WorldConfig::implicit_stress`), the default θ never
/// gains more than 1 % of E(0) over a period at any modulus from 100 kPa to 10 MPa, where
/// the explicit stress stiffness gains 2.7 E(0) at 100 kPa and 0.85 E(0) at 10 MPa. An
/// undamped body cannot gain energy once the cable has let go, so the bound is physical.
#[test]
fn implicit_stress_stiffness_never_gains_energy_at_the_default_theta() {
    let mesh = RobotGeometry::default().build().unwrap();
    let implicit = WorldConfig {
        implicit_stress: true,
        ..WorldConfig::default()
    };
    let rows = endonav::cli::validate::energy_drift(&mesh, &implicit).unwrap();
    let configured: Vec<_> = rows
        .iter()
        .filter(|r| r.case.contains(&format!("θ = {}:", implicit.theta)))
        .collect();
    assert_eq!(configured.len(), 3, "{rows:?}");
    for row in &configured {
        println!(
            "{}: {:.3e} J against E(0) {:.3e} J",
            row.case, row.measured, row.reference
        );
        assert!(row.passes(), "{row:?}");
    }
}

/// The same for every θ allowed and from 100 kPa to 10 MPa, and energy kept within 1 % at
/// θ = 0.5 (issue 14, point 2). Open: with the stress stiffness explicit, θ = 0.5 diverges
/// within a second at every modulus, and θ = 0.65 diverges at 100 kPa and gains energy at
/// 10 MPa.
#[test]
#[ignore = "open: the explicit stress stiffness makes θ = 0.5, 0.1 MPa and 10 MPa gain energy"]
fn undamped_energy_is_kept_for_every_setting() {
    let mesh = RobotGeometry::default().build().unwrap();
    let rows = endonav::cli::validate::energy_drift(&mesh, &WorldConfig::default()).unwrap();
    for row in &rows {
        println!(
            "{}: {:.3e} J against E(0) {:.3e} J",
            row.case, row.measured, row.reference
        );
    }
    assert!(rows.iter().all(|r| r.passes()), "{rows:?}");
}
