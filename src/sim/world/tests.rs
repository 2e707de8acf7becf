//! Unit tests of the world: snapshots, the step's checks and the energy bookkeeping.

use super::*;
use crate::sim::RobotGeometry;

fn pulled_world() -> World {
    let mesh = RobotGeometry::default().build().unwrap();
    let mut world = World::new(WorldConfig::default(), &mesh).unwrap();
    let pull = Controls {
        tendon_mm: [2.0, 0.0, 0.0, 0.0],
        insert_mm: 10.0,
    };
    for _ in 0..5 {
        world.step(&pull).unwrap();
    }
    world
}

/// A NaN in one component of the state must stop the step, with the state kept: the
/// solve spreads it, and `f64::max` and `<=` ignore a NaN, so only a check of every
/// value sees it.
#[test]
fn a_nan_in_the_state_is_an_error_and_nothing_is_committed() {
    let pull = Controls {
        tendon_mm: [3.0, 0.0, 0.0, 0.0],
        insert_mm: 12.0,
    };
    for inject in ["velocity", "position"] {
        let mut world = pulled_world();
        let mut state = world.snapshot();
        // Node 0 is outside the box (free nodes come first); a node in the box gets its
        // prescribed motion and would not carry the NaN into the step.
        match inject {
            "velocity" => state.v[0].y = f64::NAN,
            _ => state.x[0].x = f64::NAN,
        }
        world.restore(&state);
        let error = world.step(&pull).expect_err("a NaN state must not step");
        assert!(
            matches!(error, SimError::Diverged { .. }),
            "{inject}: {error}"
        );
        let after = world.snapshot();
        assert_eq!(after.steps, state.steps, "{inject}: no step counted");
        assert_eq!(after.tendon_mm, state.tendon_mm, "{inject}: tendons kept");
        let spread = after.x[1..]
            .iter()
            .chain(&after.v[1..])
            .any(|p| !p.iter().all(|c| c.is_finite()));
        assert!(!spread, "{inject}: the NaN spread into the kept state");
    }
}

#[test]
fn a_nan_cable_command_is_refused_before_the_step() {
    let mut world = pulled_world();
    let before = world.snapshot();
    let nan = Controls {
        tendon_mm: [f64::NAN, 0.0, 0.0, 0.0],
        insert_mm: 10.0,
    };
    assert!(matches!(world.step(&nan), Err(SimError::Config(_))));
    assert_eq!(world.positions(), before.x.as_slice());
    assert_eq!(world.steps(), before.steps);
}

/// A constant sideways push on the tip's ring settles where the hanging robot's stiffness
/// balances it, and at rest the push's potential −f·x is what the energy counts: the
/// total barely moves once the motion has died out.
#[test]
fn an_external_force_pushes_the_robot_and_is_counted_in_the_energy() {
    let mesh = RobotGeometry::default().build().unwrap();
    let mut world = World::new(WorldConfig::default(), &mesh).unwrap();
    let slack = Controls {
        tendon_mm: [-7.0; 4],
        insert_mm: 0.0,
    };
    for _ in 0..60 {
        world.step(&slack).unwrap();
    }
    let before = world.tip_mm();
    // 10 mN along +x on node 0, a node of the distal face.
    world.set_external_forces(&[(0, [0.01, 0.0, 0.0])]).unwrap();
    for _ in 0..300 {
        world.step(&slack).unwrap();
    }
    let pushed = world.tip_mm();
    assert!(pushed[0] - before[0] > 1.0, "{before:?} → {pushed:?}");
    let e1 = world.energy();
    world.step(&slack).unwrap();
    let e2 = world.energy();
    assert!(e2.kinetic_j < 1e-6 * e2.elastic_j.abs().max(1e-9) + 1e-9);
    assert!((e2.total_j() - e1.total_j()).abs() < 1e-6 * e1.external_j.abs());
    assert!(
        world
            .set_external_forces(&[(usize::MAX, [0.0; 3])])
            .is_err()
    );
    assert!(
        world
            .set_external_forces(&[(0, [f64::NAN, 0.0, 0.0])])
            .is_err()
    );
    world.reset();
    assert!(world.external_forces().is_empty());
}

/// The sub-step compiled for AVX2 (taken on a CPU that has it) and the portable one give
/// the same state bit for bit under pulls, releases and insertion, the cables taut and
/// slack (on a CPU without AVX2 both runs take the portable path).
#[cfg(target_arch = "x86_64")]
#[test]
fn the_avx2_and_portable_substeps_agree_bit_for_bit() {
    let mesh = RobotGeometry::default().build().unwrap();
    let commands: Vec<Controls> = (0..60)
        .map(|k| {
            let t = k as f64 / 10.0;
            Controls {
                tendon_mm: [
                    5.0 * t.sin(),
                    3.0 * (0.7 * t).cos(),
                    -2.0,
                    4.0 * (1.3 * t).sin(),
                ],
                insert_mm: 20.0 * (0.4 * t).sin().abs(),
            }
        })
        .collect();
    let run = |portable: bool| {
        super::substep::FORCE_PORTABLE.set(portable);
        let mut world = World::new(WorldConfig::default(), &mesh).unwrap();
        for c in &commands {
            world.step(c).unwrap();
        }
        super::substep::FORCE_PORTABLE.set(false);
        world.snapshot()
    };
    let (cpu, portable) = (run(false), run(true));
    let bits = |s: &WorldState| -> Vec<u64> {
        s.x.iter()
            .chain(&s.v)
            .flat_map(|p| p.iter().map(|c| c.to_bits()))
            .collect()
    };
    assert!(
        bits(&cpu) == bits(&portable),
        "the two sub-steps' states differ"
    );
    assert!(
        cpu.tension_n.iter().any(|t| *t > 0.0),
        "no cable was taut at the end"
    );
}
