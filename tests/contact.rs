//! Contact through `World::step`: the wall holds the robot within the penetration bound the
//! solver vouches for (and says when it cannot), and Coulomb friction sticks below its
//! bound and slides above it.

mod common;

use common::{cuboid_cavity, default_world};
use endonav::app::scene::{SceneStatics, scene_of};
use endonav::sim::contact::{ContactUnsure, Obstacle};
use endonav::sim::{Controls, World, WorldConfig};
use std::sync::Arc;

/// Deepest penetration (mm) of any robot surface node outside the box.
fn deepest_penetration_mm(world: &World, wall: &Obstacle) -> f64 {
    let model = world.model();
    model
        .free_surface_nodes(model.free_nodes(world.insert_mm()))
        .iter()
        .map(|&i| {
            let p = world.positions()[i] * 1e3;
            -wall.clearance([p.x, p.y, p.z]).gap_mm
        })
        .fold(0.0, f64::max)
}

/// The default robot inside a room whose floor is 5 mm below the hanging tip (z = -120 mm).
fn world_over_floor(config: WorldConfig) -> (World, Arc<Obstacle>) {
    let mut world = default_world(config);
    let room = cuboid_cavity(
        [-150.0, -150.0, -125.0],
        [150.0, 150.0, 60.0],
        0.0,
        [0.0; 3],
    );
    let wall = Arc::new(Obstacle::new(room).unwrap());
    world.set_obstacle(Some(wall.clone())).unwrap();
    (world, wall)
}

/// Inserting 80 mm at the fastest rate (5 mm per step) buckles the robot onto the floor.
const PUSH: Controls = Controls {
    tendon_mm: [2.0, 0.0, 0.0, 0.0],
    insert_mm: 80.0,
};

#[test]
fn pressing_into_a_floor_at_the_fastest_insertion_stays_outside() {
    let (mut world, wall) = world_over_floor(WorldConfig::default());
    let bound = world.model().config.contact.penetration_bound_mm;
    let mut worst: f64 = 0.0;
    for _ in 0..90 {
        let report = world.step(&PUSH).unwrap();
        worst = worst.max(deepest_penetration_mm(&world, &wall));
        assert!(report.contact.max_penetration_mm <= worst + 1e-9);
        assert_eq!(
            report.contact.unsure,
            ContactUnsure::default(),
            "{report:?}"
        );
    }
    assert!(worst <= bound, "penetration {worst} mm");
    // At rest on the floor the wall carries the robot: every contact pushes up, and the
    // reported points lie on the floor.
    let contacts = world.contacts();
    assert!(!contacts.is_empty(), "the robot lies on the floor");
    for c in contacts {
        assert!(c.normal[2] > 0.99, "{c:?}");
        assert!((c.point_mm[2] + 125.0).abs() < bound, "{c:?}");
    }
    let summary = world.report().contact;
    assert_eq!(summary.count, contacts.len());
    assert!(summary.total_force_n >= summary.max_force_n);

    // The renderer's scene data carries every contact point and force (the wall load the
    // app shows), and a smooth-shaded robot in its three sections.
    let scene = scene_of(&world, &SceneStatics::new(&world, None));
    assert!(scene.wall.is_some());
    assert_eq!(scene.contacts.len(), contacts.len());
    for (marker, c) in scene.contacts.iter().zip(contacts) {
        assert_eq!(marker.point_mm, c.point_mm.map(|v| v as f32));
        assert_eq!(marker.force_n, c.normal_force_n as f32);
    }
    assert!((f64::from(scene.wall_load_n()) - summary.total_force_n).abs() < 1e-5);
    let surface_nodes = &world.model().surface_nodes;
    for &i in surface_nodes {
        let n = scene.robot.normals[i];
        assert!(((n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt() - 1.0).abs() < 1e-5);
    }
    for section in 0..3 {
        assert!(
            surface_nodes
                .iter()
                .any(|&i| scene.robot.sections[i] == section)
        );
    }
    assert_eq!(scene.tendons.len(), 4);
    assert_eq!(scene.wall.as_ref().map(|w| w.triangles.len()), Some(12));
}

#[test]
fn a_solve_stopped_at_its_round_cap_is_reported_unsure() {
    // No re-solve and no margin: the first solve only holds the nodes whose free motion
    // already crossed the floor, so the buckling robot ends beyond it, and says so.
    let mut config = WorldConfig::default();
    config.contact.max_rounds = 0;
    config.contact.margin_mm = 0.0;
    let (mut world, wall) = world_over_floor(config);
    let mut total = ContactUnsure::default();
    let mut worst: f64 = 0.0;
    for _ in 0..30 {
        let report = world.step(&PUSH).unwrap();
        let unsure = report.contact.unsure;
        // The buckling turns points fast, so a step may be split (`sim::MAX_TURN_RAD`):
        // only the sub-steps of the accepted split count.
        let pieces = world.last_step_phases().substeps;
        assert!(unsure.substeps as usize <= pieces && unsure.capped_rounds <= unsure.substeps);
        total.add(&unsure);
        worst = worst.max(deepest_penetration_mm(&world, &wall));
    }
    assert!(total.capped_rounds > 0 && total.substeps > 0, "{total:?}");
    assert!(total.over_penetration > 0, "{total:?}");
    // The unresolved depth is the deepest node's, measured (within parry's f32).
    assert!(
        (total.unresolved_mm - worst).abs() < 1e-3,
        "{total:?} vs {worst} mm"
    );
}

#[test]
fn a_cavity_that_cannot_hold_the_robot_is_refused() {
    let mut world = default_world(WorldConfig::default());
    // The floor cuts through the hanging robot (tip at z = -120 mm).
    let room = cuboid_cavity(
        [-150.0, -150.0, -100.0],
        [150.0, 150.0, 60.0],
        0.0,
        [0.0; 3],
    );
    let err = world
        .set_obstacle(Some(Arc::new(Obstacle::new(room).unwrap())))
        .unwrap_err();
    assert!(err.to_string().contains("cannot enter"), "{err}");
    assert!(world.obstacle().is_none());
}

/// A stiff robot inserted at `tilt_deg` from the vertical onto a horizontal floor: the
/// insertion pushes the tip with a tangential-to-normal load ratio of tan(tilt). Returns
/// the tip's slide along the floor (mm) while the insertion goes on by `push_mm`, and the
/// median over those steps of the ratio of friction to normal force.
fn slide_under_slanted_push(friction: f64, tilt_deg: f64, push_mm: f64) -> (f64, f64) {
    let (s, c) = tilt_deg.to_radians().sin_cos();
    let mut config = WorldConfig::default();
    config.box_pose.axis = [s, 0.0, -c];
    config.material.young_modulus_pa = 50e6; // stiff: the push stays along the axis
    config.gravity_m_s2 = 0.0;
    config.insert_rate_mm_per_step = 0.25;
    config.contact.friction = friction;
    let mut world = default_world(config);
    let free_mm = world.model().config.box_pose.free_length_mm;
    let r_mm = world.model().radius_m * 1e3;
    // The floor 0.2 mm below the lowest point of the tilted distal face.
    let floor_z = -free_mm * c - r_mm * s - 0.2;
    let wall = cuboid_cavity(
        [-200.0, -200.0, floor_z],
        [200.0, 200.0, 100.0],
        0.0,
        [0.0; 3],
    );
    world
        .set_obstacle(Some(Arc::new(Obstacle::new(wall).unwrap())))
        .unwrap();
    let insert_to = |world: &mut World, insert_mm: f64, steps: usize| {
        let controls = Controls {
            tendon_mm: [0.0; 4],
            insert_mm,
        };
        common::hold(world, controls, steps);
    };
    // Bring the tip onto the floor and load it a little, then push on.
    let mut insert = 0.0;
    while world.contacts().is_empty() && insert < 5.0 {
        insert += 0.25;
        insert_to(&mut world, insert, 1);
    }
    assert!(
        !world.contacts().is_empty(),
        "the tip never reached the floor"
    );
    insert_to(&mut world, insert + 0.25, 5);
    let start = world.tip_mm()[0];
    let mut ratios = Vec::new();
    for k in 1..=(push_mm / 0.25) as usize {
        insert_to(&mut world, insert + 0.25 + 0.25 * k as f64, 1);
        let (mut tangential, mut normal) = (0.0, 0.0);
        for c in world.contacts() {
            tangential += c.friction_force_n.iter().map(|f| f * f).sum::<f64>().sqrt();
            normal += c.normal_force_n;
        }
        ratios.push(tangential / normal);
    }
    ratios.sort_by(f64::total_cmp);
    (world.tip_mm()[0] - start, ratios[ratios.len() / 2])
}

#[test]
fn friction_sticks_below_its_bound_and_slides_above_it() {
    // tan 3° = 0.05 is inside the friction cone of μ = 0.1: the tip holds, where without
    // friction it skids away.
    let (held, ratio) = slide_under_slanted_push(0.1, 3.0, 1.0);
    let (skid, _) = slide_under_slanted_push(0.0, 3.0, 1.0);
    assert!(
        held.abs() < 0.1 && skid > 2.0,
        "held {held} mm, skid {skid} mm"
    );
    assert!(ratio <= 0.1 + 1e-6, "friction {ratio} of the normal load");
    // tan 15° = 0.27 is outside it: the tip slides, with friction at its bound.
    let (slid, ratio) = slide_under_slanted_push(0.1, 15.0, 1.0);
    assert!(
        slid > 0.3 && slid > 10.0 * held.abs(),
        "slid {slid} mm, held {held} mm"
    );
    // The friction the implicit system applies is the lagged damping μ F_n / |v_t| of the
    // previous step times the solved velocity. Here the slide speeds up (0.11, 0.24, 0.52 mm
    // per step), so it exceeds the Coulomb bound by about the speed ratio: 0.19 of the load.
    // Capping it needs friction in the complementarity solve (a known limit).
    assert!(
        (0.1..=0.25).contains(&ratio),
        "sliding friction {ratio} of the normal load"
    );
}
