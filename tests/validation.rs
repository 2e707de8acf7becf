//! Validation of the simulation core against analytic references (issue: simulation core).
//! Each test prints what it measured, so `cargo test --release -- --nocapture` shows the
//! figures quoted in the README.

mod common;
use common::{default_world, dot, hold, polygon_section};
use endonav::sim::{Controls, RobotGeometry, World, WorldConfig};

fn tip_angle(world: &World) -> f64 {
    let axis = world.model().axis;
    dot(world.tip_dir(), axis).clamp(-1.0, 1.0).acos()
}

/// Validation 1. One tendon shortened by Δ (the others released, so they stay slack) bends
/// the tendon section toward it, in its plane, by θ = Δ / (r + I / (A r)).
#[test]
fn tendon_bending_matches_the_elastic_rod() {
    let config = WorldConfig {
        gravity_m_s2: 0.0,
        ..WorldConfig::default()
    };
    let mut world = default_world(config);
    let (r, radius) = (world.model().tendon_offset_m, world.model().radius_m);
    let (a, i) = polygon_section(12, radius);
    let dirs = world.model().tendon_dirs();
    for (delta_mm, tolerance) in [(1.0, 0.10), (3.0, 0.10), (7.0, 0.20)] {
        world.reset();
        hold(
            &mut world,
            Controls {
                tendon_mm: [delta_mm, -7.0, -7.0, -7.0],
                insert_mm: 0.0,
            },
            200,
        );
        let theta = tip_angle(&world);
        let reference = delta_mm * 1e-3 / (r + i / (a * r));
        let tip = world.tip_mm();
        let toward = dot(tip, dirs[0]);
        let sideways = dot(tip, dirs[1]).abs();
        println!(
            "tendon Δ = {delta_mm} mm: θ = {theta:.4} rad, rod reference {reference:.4}, ratio {:.3}; tip lateral {toward:.2} mm toward, {sideways:.3} mm sideways",
            theta / reference
        );
        assert!(toward > 0.0, "bends away from the pulled tendon");
        assert!(sideways < 0.01 * toward, "leaves the tendon's plane");
        assert!(
            (theta / reference - 1.0).abs() < tolerance,
            "θ {theta} vs reference {reference}"
        );
    }
}

/// Validation 2. A cantilever under its own weight converges toward Euler–Bernoulli from above (stiff)
/// under refinement, within 10 % at the finest mesh.
#[test]
fn cantilever_converges_to_euler_bernoulli() {
    let length_mm = 87.0;
    let mut config = WorldConfig::default();
    config.box_pose.axis = [1.0, 0.0, 0.0];
    config.box_pose.tendon0_dir = [0.0, 0.0, 1.0];
    config.box_pose.free_length_mm = length_mm;
    config.box_pose.insert_range_mm = [0.0, 0.0];
    config.material.rayleigh_stiffness_s = 0.05; // settle quickly: only the statics matter
    let slack = Controls {
        tendon_mm: [-7.0; 4],
        insert_mm: 0.0,
    };
    let mut ratios = Vec::new();
    for (rings, segments, spacing) in [
        (1, 12, 3.0),
        (1, 12, 1.5),
        (2, 6, 1.5),
        (3, 6, 1.5),
        (4, 6, 1.5),
    ] {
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
        let mut world = World::new(config.clone(), &mesh).unwrap();
        hold(&mut world, slack, 150);
        let sag = -world.tip_mm()[2] * 1e-3;
        let (a, i) = polygon_section(rings * segments, mesh.radius_m);
        let q = config.material.density_kg_m3 * config.gravity_m_s2 * a;
        let eb = q * (length_mm * 1e-3f64).powi(4) / (8.0 * config.material.young_modulus_pa * i);
        println!(
            "cantilever rings {rings} segments {segments} spacing {spacing} mm ({} nodes): sag {:.3} mm, Euler-Bernoulli {:.3} mm, ratio {:.3}",
            mesh.nodes.len(),
            sag * 1e3,
            eb * 1e3,
            sag / eb
        );
        ratios.push(sag / eb);
    }
    assert!(
        ratios.windows(2).all(|w| w[1] > w[0]),
        "does not converge monotonically: {ratios:?}"
    );
    let finest = *ratios.last().unwrap();
    assert!(
        (finest - 1.0).abs() < 0.10,
        "finest mesh is {finest:.3} of Euler-Bernoulli"
    );
    println!(
        "default cross-section error: {:.1} %",
        (1.0 - ratios[1]) * 100.0
    );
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

/// Validation 4. Ten thousand random commands, extremes included, without NaN or error; energy bounded.
#[test]
fn random_commands_stay_stable() {
    use rand::{Rng, SeedableRng};
    let mut world = default_world(WorldConfig::default());
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(42);
    let [lo, hi] = world.model().config.box_pose.insert_range_mm;
    let mut max_energy: f64 = 0.0;
    let mut controls = Controls::default();
    for step in 0..10_000 {
        if step % 50 == 0 {
            // Jump to extremes: every tendon at ±7 and the insertion at a limit.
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
        if step % 100 == 0 {
            let (kinetic, elastic) = world.energies_j();
            max_energy = max_energy.max(kinetic + elastic);
        }
    }
    println!("10 000 random steps: largest kinetic + elastic energy {max_energy:.4} J");
    assert!(max_energy < 0.5, "energy grew to {max_energy} J");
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

/// Bends the robot with tendon 0 at full insertion, releases it, and returns the swing's
/// period (s) and the amplitude ratio over one period, from the tip's lateral motion.
fn release_swing(config: WorldConfig) -> (f64, f64) {
    let mut world = default_world(config);
    for k in 1..=90 {
        let t = (k as f64 / 45.0).min(1.0);
        world
            .step(&Controls {
                tendon_mm: [6.0 * t, -7.0, -7.0, -7.0],
                insert_mm: 80.0 * t,
            })
            .unwrap();
    }
    // Release: the tendon goes slack at once (a released motor), the body springs back.
    let dir = world.model().tendon_dirs()[0];
    let mut lateral = Vec::new();
    for _ in 0..240 {
        world
            .step(&Controls {
                tendon_mm: [-7.0; 4],
                insert_mm: 80.0,
            })
            .unwrap();
        lateral.push(dot(world.tip_mm(), dir));
    }
    let mean = lateral[120..].iter().sum::<f64>() / 120.0;
    let crossings: Vec<f64> = (1..lateral.len())
        .filter(|&k| (lateral[k - 1] - mean) * (lateral[k] - mean) < 0.0)
        .map(|k| k as f64 - (lateral[k] - mean) / (lateral[k] - lateral[k - 1]))
        .collect();
    assert!(
        crossings.len() >= 6,
        "the released robot does not swing: {} crossings",
        crossings.len()
    );
    let peak = |a: f64, b: f64| {
        let (a, b) = (
            a.max(0.0) as usize,
            (b.ceil() as usize).min(lateral.len() - 1),
        );
        lateral[a.min(b)..=b]
            .iter()
            .map(|v| (v - mean).abs())
            .fold(0.0, f64::max)
    };
    let dt = world.model().config.control_dt_s;
    let period = (crossings[5] - crossings[1]) / 2.0 * dt;
    let ratio = peak(crossings[3], crossings[4]) / peak(crossings[1], crossings[2]);
    (period, ratio)
}

/// The robot is dynamic: bent by a tendon, then released, it swings about its hanging pose.
/// Its decay is physical: at the control period it matches a time-converged reference (8
/// sub-steps, θ = 0.55, nearly free of numerical damping) within 0.1 per period, where
/// backward Euler at the control period loses about half the amplitude per period.
#[test]
fn released_robot_swings_with_physical_damping() {
    let (period, ratio) = release_swing(WorldConfig::default());
    let reference = WorldConfig {
        substeps: 8,
        theta: 0.55,
        ..WorldConfig::default()
    };
    let (ref_period, ref_ratio) = release_swing(reference);
    let (be_period, be_ratio) = release_swing(WorldConfig {
        theta: 1.0,
        ..WorldConfig::default()
    });
    println!(
        "released swing (free length 200 mm): default period {period:.3} s, amplitude ratio per period {ratio:.2}; reference {ref_period:.3} s, {ref_ratio:.2}; backward Euler {be_period:.3} s, {be_ratio:.2}"
    );
    assert!(ratio < 1.0, "the swing does not decay");
    assert!(
        (ratio - ref_ratio).abs() < 0.1,
        "decay {ratio:.2} vs reference {ref_ratio:.2}"
    );
    assert!(
        (period / ref_period - 1.0).abs() < 0.15,
        "period {period:.3} vs reference {ref_period:.3}"
    );
}
