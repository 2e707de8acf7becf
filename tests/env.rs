//! The navigation MDP (Eqs. 5–7): observation layout, action scaling, reward, episode ends,
//! target regions and deterministic parallel stepping.

mod common;
use common::default_world;
use endonav::rl::{EnvConfig, NavEnv, TargetRegion, step_parallel};
use endonav::sim::{Controls, RobotGeometry, World, WorldConfig};

fn env(region: TargetRegion) -> NavEnv {
    NavEnv::new(
        default_world(WorldConfig::default()),
        region,
        EnvConfig::default(),
    )
}

#[test]
fn observation_is_eq5_and_actions_are_scaled_and_clamped() {
    let mut e = env(TargetRegion::free_cylinder());
    let obs = e.reset(7);
    assert!(
        (obs[2] + 120.0).abs() < 0.1 && obs[0].abs() < 1e-3,
        "tip {obs:?}"
    );
    assert!(obs[3..8].iter().all(|&v| v == 0.0) && obs[11] == 0.0);
    assert!(e.region().contains(e.target_mm()));
    assert_eq!([obs[8], obs[9], obs[10]], e.target_mm().map(|v| v as f32));
    let mut last = None;
    for _ in 0..20 {
        last = Some(e.step(&[1.0, -3.0, 0.0, 0.25, 1.0]));
    }
    let obs = last.unwrap().observation;
    assert_eq!(
        obs[3], 7.0,
        "tendon 0 accumulates 0.5 mm per step and clamps at 7"
    );
    assert_eq!(obs[4], -7.0, "actions are clipped to [-1, 1]");
    assert_eq!(obs[6], 2.5);
    assert_eq!(obs[7], 2.0, "last axial motion (mm)");
    assert_eq!(obs[11], 20.0);
    assert_eq!(e.world().insert_mm(), 40.0);
}

#[test]
fn reward_is_eq7_and_success_terminates() {
    let mut e = env(TargetRegion::free_cylinder());
    e.reset(1);
    let r = e.step(&[0.0; 5]);
    assert!(!r.terminated && !r.success);
    assert!(
        (r.reward - (-8.0 * r.distance_mm - 1.0)).abs() < 1e-9,
        "{r:?}"
    );
    // A target at the tip is reached at once: Rf - μ1 d - μ2 Re.
    e.set_target(e.world().tip_mm());
    let r = e.step(&[0.0; 5]);
    assert!(r.terminated && r.success && !r.truncated);
    assert!((r.reward - (1000.0 - 8.0 * r.distance_mm - 2.0)).abs() < 1e-9);
}

/// The shaped approach term: a reaching step at distance d inside the tolerance T earns
/// w (T - d) on top of Eq. 7; the steps that do not reach earn nothing more.
#[test]
fn the_depth_reward_pays_for_arriving_inside_the_tolerance() {
    let w = 500.0;
    let mut e = env(TargetRegion::free_cylinder()).with_shaping(w, 0);
    e.reset(1);
    let r = e.step(&[0.0; 5]);
    assert!(!r.success);
    assert!(
        (r.reward - (-8.0 * r.distance_mm - 1.0)).abs() < 1e-9,
        "{r:?}"
    );
    let tip = e.world().tip_mm();
    e.set_target([tip[0] + 1.0, tip[1], tip[2]]);
    let r = e.step(&[0.0; 5]);
    assert!(
        r.success && r.distance_mm > 0.5 && r.distance_mm < 1.5,
        "{r:?}"
    );
    let shaped = w * (3.0 - r.distance_mm);
    assert!((r.reward - (1000.0 + shaped - 8.0 * r.distance_mm - 2.0)).abs() < 1e-9);
}

/// Settle steps: an episode that enters the tolerance goes on until the tip has stayed
/// inside that many more steps in a row; leaving starts the count again; Rf is paid once,
/// at the step that ends it, the approach term on every step inside.
#[test]
fn with_settle_steps_the_episode_ends_after_the_tip_stays_inside() {
    let w = 100.0;
    let mut e = env(TargetRegion::free_cylinder()).with_shaping(w, 2);
    e.reset(1);
    e.set_target(e.world().tip_mm());
    let eq7 = |r: &endonav::rl::StepResult, step: f64| -8.0 * r.distance_mm - step;
    for step in 1..=2 {
        let r = e.step(&[0.0; 5]);
        assert!(r.distance_mm < 1.0 && !r.terminated && !r.success, "{r:?}");
        let expected = eq7(&r, f64::from(step)) + w * (3.0 - r.distance_mm);
        assert!((r.reward - expected).abs() < 1e-9, "step {step}: {r:?}");
    }
    // Out of the ball for one step: the count starts again.
    let tip = e.world().tip_mm();
    e.set_target([tip[0] + 10.0, tip[1], tip[2]]);
    let r = e.step(&[0.0; 5]);
    assert!(
        !r.success && (r.reward - eq7(&r, 3.0)).abs() < 1e-9,
        "{r:?}"
    );
    e.set_target(tip);
    for step in 4..=6 {
        let r = e.step(&[0.0; 5]);
        let last = step == 6;
        assert_eq!(
            (r.terminated, r.success),
            (last, last),
            "step {step}: {r:?}"
        );
        let rf = if last { 1000.0 } else { 0.0 };
        let expected = rf + eq7(&r, f64::from(step)) + w * (3.0 - r.distance_mm);
        assert!((r.reward - expected).abs() < 1e-9, "step {step}: {r:?}");
    }
}

#[test]
fn step_limit_truncates() {
    let mut e = env(TargetRegion::free_sphere());
    e.reset(3);
    e.set_target([500.0, 0.0, 0.0]); // unreachable
    for k in 1..=128 {
        let r = e.step(&[0.0; 5]);
        assert_eq!(r.truncated, k == 128, "step {k}");
        assert!(!r.terminated);
    }
}

/// With `chain_episodes`, the trainer's episode that reached its target hands the robot on
/// to the next, as the Fig. 8 circle goes from point to point; at most that many in a row, a
/// truncated episode hands on a robot at rest, and `reset` always starts at rest.
#[test]
fn chained_episodes_start_where_the_last_reached_its_target() {
    let config = EnvConfig {
        tolerance_mm: 1e6, // every step reaches its target
        chain_episodes: 2,
        ..EnvConfig::default()
    };
    let mut e = NavEnv::new(
        default_world(WorldConfig::default()),
        TargetRegion::free_cylinder(),
        config,
    );
    let rest = e.reset(1);
    let mut targets = vec![e.target_mm()];
    for k in 1..=3 {
        let r = e.step(&[1.0, 0.0, 0.0, 0.0, 1.0]);
        assert!(r.terminated && r.success);
        let obs = e.next_episode(1 + k);
        targets.push(e.target_mm());
        if k <= 2 {
            assert_eq!(
                obs[..3],
                r.observation[..3],
                "episode {k}: the tip as it ended"
            );
            assert_eq!(obs[3], 0.5 * k as f32, "episode {k}: tendon 0 as it ended");
            assert_eq!(e.world().insert_mm(), 2.0 * k as f64);
        } else {
            assert_eq!(obs[..8], rest[..8], "the third in a row starts at rest");
        }
        assert_eq!((obs[7], obs[11]), (0.0, 0.0), "a fresh episode's counters");
    }
    assert!(
        targets.windows(2).all(|t| t[0] != t[1]),
        "each episode a new target"
    );
    let chained = |config: EnvConfig| {
        let config = EnvConfig {
            chain_episodes: 2,
            ..config
        };
        let world = default_world(WorldConfig::default());
        let mut e = NavEnv::new(world, TargetRegion::free_cylinder(), config);
        e.reset(1);
        e
    };
    // A truncated episode (the step limit) hands on a robot at rest.
    let mut e = chained(EnvConfig {
        tolerance_mm: 0.0,
        max_steps: 1,
        ..EnvConfig::default()
    });
    assert!(e.step(&[1.0, 0.0, 0.0, 0.0, 1.0]).truncated);
    assert_eq!(e.next_episode(2)[..8], rest[..8]);
    // `reset` (evaluations, the app) starts at rest after a success too.
    let mut e = chained(EnvConfig {
        tolerance_mm: 1e6,
        ..EnvConfig::default()
    });
    assert!(e.step(&[1.0, 0.0, 0.0, 0.0, 1.0]).success);
    assert_eq!(e.reset(2)[..8], rest[..8]);
}

#[test]
fn regions_match_the_workspace() {
    // Static lateral reach at full pull, at both insertion limits.
    let mut reach = Vec::new();
    for insert in [0.0, 80.0] {
        let mut w = default_world(WorldConfig::default());
        for k in 1..=160 {
            let t = (k as f64 / 80.0).min(1.0);
            w.step(&Controls {
                tendon_mm: [7.0 * t, -7.0, -7.0, -7.0],
                insert_mm: insert * t,
            })
            .unwrap();
        }
        let tip = w.tip_mm();
        reach.push((tip[0] * tip[0] + tip[1] * tip[1]).sqrt());
    }
    println!("static lateral reach at full pull: {reach:?} mm");
    let TargetRegion::CylinderSide { radius_mm, .. } = TargetRegion::free_cylinder() else {
        unreachable!()
    };
    assert!(radius_mm >= 0.5 * reach[0].max(reach[1]) && radius_mm <= reach[0].min(reach[1]));
    let sphere = TargetRegion::free_sphere();
    for k in 0..20 {
        let a = std::f64::consts::TAU * k as f64 / 20.0;
        assert!(
            sphere.contains([50.0 * a.cos(), 50.0 * a.sin(), -150.0]),
            "Fig. 8 circle point {k}"
        );
    }
    let mut rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(5);
    for region in [
        TargetRegion::free_cylinder(),
        sphere,
        TargetRegion::free_circle(),
    ] {
        for _ in 0..200 {
            assert!(region.contains(region.sample(&mut rng)));
        }
    }
}

#[test]
fn parallel_stepping_is_deterministic() {
    let base = env(TargetRegion::free_cylinder());
    let run = |threads: usize| {
        let mut envs: Vec<NavEnv> = (0..4).map(|_| base.clone()).collect();
        for (i, e) in envs.iter_mut().enumerate() {
            e.reset(100 + i as u64);
        }
        let mut out = Vec::new();
        for s in 0..15 {
            let actions: Vec<_> = (0..4)
                .map(|i| vec![((i + s) % 3) as f32 - 1.0, 0.5, -0.5, 0.2, 1.0])
                .collect();
            out.push(step_parallel(&mut envs, &actions, threads));
        }
        out
    };
    assert_eq!(run(1), run(2));
}

#[test]
fn a_simulation_error_truncates_with_its_reason() {
    let mut config = WorldConfig::default();
    config.material.young_modulus_pa = 1e5;
    config.gravity_m_s2 = 1000.0;
    let world = World::new(config, &RobotGeometry::default().build().unwrap()).unwrap();
    let mut e = NavEnv::new(world, TargetRegion::free_cylinder(), EnvConfig::default());
    e.reset(0);
    for _ in 0..128 {
        let r = e.step(&[1.0, -1.0, 1.0, -1.0, 1.0]);
        if let Some(reason) = &r.error {
            assert!(r.truncated && !r.terminated && !r.success);
            println!("episode truncated: {reason}");
            return;
        }
    }
    panic!("the absurd material did not diverge");
}

/// The evaluation's shortcut against the definition: one episode run to the smallest
/// tolerance gives, for every larger tolerance T, the outcome of the episode that ends at
/// T, run on its own with the same target and noise (the paper's success at T); with
/// settle steps too, where an episode ends once the tip has stayed inside.
#[test]
fn one_episode_to_the_smallest_tolerance_is_every_tolerance_s_episode() {
    for settle_steps in [0, 2] {
        one_episode_is_every_tolerance_s(settle_steps);
    }
}

fn one_episode_is_every_tolerance_s(settle_steps: u32) {
    use endonav::rl::Policy;
    use endonav::rl::evaluate::drive_to_target;
    use rand::SeedableRng;
    let policy = Policy::load(std::path::Path::new("assets/policies/pi1-free-cylinder")).unwrap();
    let ending_at = |tolerance_mm: f64| {
        let config = EnvConfig {
            tolerance_mm,
            settle_steps,
            ..EnvConfig::default()
        };
        NavEnv::new(
            default_world(WorldConfig::default()),
            TargetRegion::free_cylinder(),
            config,
        )
    };
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    let mut outcomes_seen = [0; 2];
    for k in 0..3 {
        let mut run = ending_at(0.5);
        let target = run.region().sample(&mut rng);
        let noise_seed = 100 + k;
        run.reset(0);
        run.set_target(target);
        let all = drive_to_target(&mut run, &policy, 30.0, noise_seed, 3.0, None);
        for tolerance in [0.5, 1.0, 2.0, 3.0, 5.0] {
            let mut own = ending_at(tolerance);
            own.reset(0);
            own.set_target(target);
            let alone = drive_to_target(&mut own, &policy, 30.0, noise_seed, tolerance, None);
            assert_eq!(
                all.success_at(tolerance),
                alone.success,
                "target {k}, {tolerance} mm, settle {settle_steps}"
            );
            outcomes_seen[usize::from(alone.success)] += 1;
            assert_eq!(
                alone.distances_mm,
                all.distances_mm[..alone.distances_mm.len()]
            );
            if tolerance == 3.0 {
                // The reported fields are those of the episode ending at 3 mm.
                assert_eq!(
                    (all.steps, all.final_distance_mm, all.final_tip_mm),
                    (alone.steps, alone.final_distance_mm, alone.final_tip_mm)
                );
            }
        }
    }
    // Both outcomes occur, so the comparison covers successes and failures.
    assert!(
        outcomes_seen.iter().all(|&n| n > 0),
        "settle {settle_steps}: {outcomes_seen:?}"
    );
}
