//! The World as plain data: snapshots, determinism, Send, divergence reporting.

mod common;
use common::{default_world, hold};
use endonav::sim::{Controls, RobotGeometry, SimError, World, WorldConfig};

#[test]
fn snapshot_restore_replays_bit_identically() {
    let mut world = default_world(WorldConfig::default());
    let pull = Controls {
        tendon_mm: [3.0, -2.0, 0.0, 1.0],
        insert_mm: 10.0,
    };
    hold(&mut world, pull, 20);
    let snap = world.snapshot();
    hold(&mut world, pull, 10);
    let a = world.positions().to_vec();
    world.restore(&snap);
    hold(&mut world, pull, 10);
    assert_eq!(a, world.positions());
    world.reset();
    assert_eq!(world.steps(), 0);
    let tip = world.tip_mm();
    assert!(
        tip[0].abs() < 1e-9 && tip[1].abs() < 1e-9 && (tip[2] + 120.0).abs() < 1e-9,
        "reset returns to rest: {tip:?}"
    );
}

#[test]
fn worlds_are_send_and_share_a_model() {
    fn assert_send<T: Send>() {}
    assert_send::<World>();
    let world = default_world(WorldConfig::default());
    let clones: Vec<World> = (0..4)
        .map(|_| World::from_model(world.model().clone()))
        .collect();
    let handles: Vec<_> = clones
        .into_iter()
        .map(|mut w| {
            std::thread::spawn(move || {
                hold(
                    &mut w,
                    Controls {
                        tendon_mm: [2.0, 0.0, 0.0, 0.0],
                        insert_mm: 0.0,
                    },
                    10,
                );
                w.tip_mm()
            })
        })
        .collect();
    let tips: Vec<_> = handles.into_iter().map(|h| h.join().unwrap()).collect();
    assert!(
        tips.windows(2).all(|t| t[0] == t[1]),
        "same commands, different results: {tips:?}"
    );
}

#[test]
fn divergence_is_an_error_not_a_panic() {
    let mut config = WorldConfig::default();
    config.material.young_modulus_pa = 1e5; // the softest allowed, under 100 g: the robot collapses
    config.gravity_m_s2 = 1000.0;
    let mesh = RobotGeometry::default().build().unwrap();
    let mut world = World::new(config, &mesh).unwrap();
    let mut error = None;
    for _ in 0..300 {
        match world.step(&Controls {
            tendon_mm: [7.0, -7.0, 7.0, -7.0],
            insert_mm: 80.0,
        }) {
            Ok(_) => {}
            Err(e) => {
                error = Some(e);
                break;
            }
        }
    }
    let Some(SimError::Diverged { reason, .. }) = error else {
        panic!("expected a divergence, got {error:?}")
    };
    println!("divergence reported: {reason}");
    assert!(
        world.tip_mm().iter().all(|v| v.is_finite()),
        "the world keeps its last good state"
    );
}

#[test]
fn bad_configuration_is_rejected() {
    let mesh = RobotGeometry::default().build().unwrap();
    let mut config = WorldConfig::default();
    config.material.poisson_ratio = 0.5;
    assert!(
        matches!(World::new(config, &mesh), Err(SimError::Config(m)) if m.contains("poisson_ratio"))
    );
    // The paper's literal E = 1000 read in pascals: refused, naming the softest allowed.
    let mut config = WorldConfig::default();
    config.material.young_modulus_pa = 1000.0;
    assert!(
        matches!(World::new(config, &mesh), Err(SimError::Config(m)) if m.contains("young_modulus_pa") && m.contains("100000 Pa"))
    );
    let mut config = WorldConfig::default();
    config.box_pose.free_length_mm = 2000.0;
    assert!(
        matches!(World::new(config, &mesh), Err(SimError::Config(m)) if m.contains("out of the box"))
    );
}
