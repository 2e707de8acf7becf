//! The `stomach-deep` task as users rely on it: the robot goes down into the body of the
//! stomach and lies along its wall, the targets sit the body's radius plus 1 mm off the
//! wall, and the shipped reachable set is current and has settled (a sweep twice as long
//! adds under 1 % to its area).

mod common;
use common::endonav;

use endonav::rl::TargetRegion;
use endonav::rl::stomach_scene::{
    ReachCache, SHIPPED_PATH, StomachTask, fingerprint, load_wall, scene, shipped_obj, world_in,
};
use endonav::sim::surface::TriSurface;
use endonav::sim::{Controls, RobotGeometry};
use rand::SeedableRng;

/// The default robot's radius (mm).
fn body_radius_mm() -> f64 {
    RobotGeometry::default().diameter_mm / 2.0
}

#[test]
fn the_shipped_deep_reach_cache_is_current_and_settled() {
    let cache: ReachCache =
        serde_json::from_str(StomachTask::Deep.shipped_reach().unwrap()).unwrap();
    let surface = TriSurface::from_obj_str(shipped_obj().unwrap()).unwrap();
    let world = world_in(load_wall(None).unwrap(), SHIPPED_PATH, StomachTask::Deep).unwrap();
    assert_eq!(
        cache.fingerprint,
        fingerprint(&surface, world.model()),
        "regenerate it: endonav reach --env stomach-deep --stomach assets/stomach/stomach.obj"
    );
    assert_eq!(cache.sweep.target_inset_mm, body_radius_mm() + 1.0);
    assert_eq!(cache.sweep, StomachTask::Deep.sweep());
    let [.., half, all] = cache.coverage.as_slice() else {
        panic!("the cache has no coverage curve");
    };
    // The criterion: doubling the sweep adds under 1 % to the set's area (shrinking
    // it, as sampling noise at the 1 % threshold can, is no growth).
    let growth = all.share_of_wall / half.share_of_wall - 1.0;
    assert!(
        growth < 0.01,
        "doubling the sweep from {} to {} steps grew the reachable area by {:.2} %",
        half.steps,
        all.steps,
        100.0 * growth
    );
}

#[test]
fn deep_targets_sit_a_body_radius_and_1_mm_off_the_wall() {
    let scene = scene(None, StomachTask::Deep).unwrap();
    let wall = scene.world.obstacle().unwrap().clone();
    let region = TargetRegion::Wall(scene.targets.clone());
    let inset = StomachTask::Deep.target_inset_mm();
    assert_eq!(inset, body_radius_mm() + 1.0);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(31);
    let n = 1000;
    let mut at_inset = 0;
    for _ in 0..n {
        let p = region.sample(&mut rng);
        assert!(region.contains(p));
        let gap = wall.clearance(p).gap_mm;
        // Inside the cavity, never further from the wall than the moved wall target, and
        // with room for the body around it (a target in a fold is dropped).
        assert!(
            gap > body_radius_mm() - 1.0 && gap <= inset + 1e-3,
            "{p:?} is {gap} mm from the wall"
        );
        at_inset += usize::from((gap - inset).abs() < 0.05);
    }
    // Where the wall is smooth on the scale of the inset, the nearest wall point is the
    // one the target was moved from.
    assert!(at_inset * 10 >= n * 9, "{at_inset} of {n} at the inset");
}

#[test]
fn pushed_all_the_way_in_the_robot_lies_along_the_wall() {
    let mut world = world_in(load_wall(None).unwrap(), SHIPPED_PATH, StomachTask::Deep).unwrap();
    let [_, deepest] = world.model().config.box_pose.insert_range_mm;
    assert_eq!(deepest, 200.0);
    let mut insert_mm = 0.0;
    let mut report = world.report();
    for _ in 0..130 {
        insert_mm = (insert_mm + 2.0_f64).min(deepest);
        report = world
            .step(&Controls {
                tendon_mm: [0.0; 4],
                insert_mm,
            })
            .unwrap();
    }
    let contact = report.contact;
    assert_eq!(report.insert_mm, deepest);
    assert!(!contact.unsure.any(), "{:?}", contact.unsure);
    assert!(contact.max_penetration_mm <= 0.05, "{contact:?}");
    // Straight, the tip would be 320 mm below the box, 90 mm beyond the stomach's floor:
    // the robot must bend against the wall, held at several nodes along its length.
    let points: Vec<[f64; 3]> = world.contacts().iter().map(|c| c.point_mm).collect();
    let spread = points
        .iter()
        .flat_map(|a| {
            points
                .iter()
                .map(move |b| (0..3).map(|k| (a[k] - b[k]).powi(2)).sum::<f64>().sqrt())
        })
        .fold(0.0, f64::max);
    eprintln!(
        "{} contacts over {spread:.1} mm, {:.3} N in all, tip at {:?}",
        points.len(),
        contact.total_force_n,
        report.tip_mm
    );
    assert!(
        points.len() >= 5 && spread >= 30.0,
        "{} contacts over {spread} mm",
        points.len()
    );
}

#[test]
fn reach_names_a_task_without_a_wall() {
    let (code, _, err) = endonav(&["reach", "--env", "free-sphere", "--steps", "128"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("free-sphere has no wall"), "{err}");
}
