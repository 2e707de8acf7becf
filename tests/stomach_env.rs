//! E_s as users rely on it: targets on the reachable wall, the shipped reach cache current
//! for the shipped mesh, long random runs in contact without failure, and user walls (OBJ
//! as Blender writes it) through the commands, with clear errors for unusable ones.

mod common;
use common::{endonav, scratch};

use endonav::rl::stomach_scene::{
    ReachCache, SHIPPED_PATH, StomachTask, fingerprint, load_wall, scene, shipped_obj, world_in,
};
use endonav::rl::{EnvConfig, NavEnv, TargetRegion};
use endonav::sim::surface::TriSurface;
use rand::{Rng, SeedableRng};

/// The shipped cache belongs to the shipped wall and to the current robot: its model (rest
/// nodes, elements) is in the fingerprint, so a change of element needs `endonav reach` run
/// again (the tet-era cache once passed for the wedge robot's).
#[test]
fn the_shipped_reach_cache_belongs_to_the_shipped_stomach() {
    let cache: ReachCache =
        serde_json::from_str(StomachTask::Upper.shipped_reach().unwrap()).unwrap();
    let surface = TriSurface::from_obj_str(shipped_obj().unwrap()).unwrap();
    let world = world_in(load_wall(None).unwrap(), SHIPPED_PATH, StomachTask::Upper).unwrap();
    assert_eq!(
        cache.fingerprint,
        fingerprint(&surface, world.model()),
        "regenerate it: endonav reach --stomach assets/stomach/stomach.obj"
    );
    assert!(cache.sweep.steps >= 100_000 && cache.sweep.radius_mm == 5.0);
    assert!((0.0..1.0).contains(&cache.share_of_wall) && cache.share_of_wall > 0.01);
}

#[test]
fn sampled_targets_lie_on_the_reachable_wall() {
    let scene = scene(None, StomachTask::Upper).unwrap();
    let wall = scene.world.obstacle().unwrap().clone();
    let region = TargetRegion::Wall(scene.targets.clone());
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(77);
    for _ in 0..500 {
        let p = region.sample(&mut rng);
        assert!(region.contains(p), "{p:?} is on a reachable triangle");
        let gap = wall.clearance(p).gap_mm;
        assert!(gap.abs() < 1e-3, "{p:?} is {gap} mm off the wall");
    }
}

#[test]
fn ten_thousand_random_steps_in_the_stomach_run_clean() {
    let scene = scene(None, StomachTask::Upper).unwrap();
    let env = NavEnv::new(
        scene.world,
        TargetRegion::Wall(scene.targets),
        EnvConfig::default(),
    );
    // Two threads of 5000 steps each, episodes of 128 with fresh targets.
    let results: Vec<(usize, f64)> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..2u64)
            .map(|t| {
                let mut env = env.clone();
                s.spawn(move || {
                    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(100 + t);
                    let (mut touching, mut deepest) = (0, 0.0f64);
                    let mut episode = 0;
                    env.reset(t * 1000);
                    for _ in 0..5000 {
                        let action = [0; 5].map(|_| rng.random_range(-1.0f32..=1.0));
                        let r = env.step(&action);
                        assert!(r.error.is_none(), "{:?}", r.error);
                        assert!(r.observation.iter().all(|v| v.is_finite()));
                        let contact = env.world().report().contact;
                        touching += usize::from(contact.count > 0);
                        deepest = deepest.max(contact.max_penetration_mm);
                        if r.terminated || r.truncated {
                            episode += 1;
                            env.reset(t * 1000 + episode);
                        }
                    }
                    (touching, deepest)
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    let touching: usize = results.iter().map(|r| r.0).sum();
    let deepest = results.iter().map(|r| r.1).fold(0.0, f64::max);
    eprintln!("steps with contact: {touching} of 10000, deepest penetration {deepest:.4} mm");
    assert!(
        touching > 100,
        "the random runs touch the wall ({touching} steps)"
    );
    assert!(deepest <= 0.5, "penetration {deepest} mm");
}

/// A room around the robot as Blender exports it: an object line, normals, quads with
/// `v//vn` references, faces wound so the normals face out of the room.
fn blender_room(min: [f64; 3], max: [f64; 3]) -> String {
    let mut text = String::from("# Blender 4.2\no Room\n");
    for k in 0..8 {
        let p = [0, 1, 2].map(|a| if k >> a & 1 == 1 { max[a] } else { min[a] });
        text += &format!("v {:.6} {:.6} {:.6}\n", p[0], p[1], p[2]);
    }
    text += "vn -1 0 0\nvn 1 0 0\nvn 0 -1 0\nvn 0 1 0\nvn 0 0 -1\nvn 0 0 1\ns 0\n";
    let quads = [
        [1, 5, 7, 3],
        [2, 4, 8, 6],
        [1, 2, 6, 5],
        [3, 7, 8, 4],
        [1, 3, 4, 2],
        [5, 6, 8, 7],
    ];
    for (n, q) in quads.iter().enumerate() {
        text += &format!(
            "f {}//{n1} {}//{n1} {}//{n1} {}//{n1}\n",
            q[0],
            q[1],
            q[2],
            q[3],
            n1 = n + 1
        );
    }
    text
}

#[test]
fn a_user_wall_trains_and_evaluates_and_unusable_walls_are_named() {
    let dir = scratch("user-wall");
    let room = dir.join("room.obj");
    std::fs::write(
        &room,
        blender_room([-40.0, -40.0, -210.0], [40.0, 40.0, 60.0]),
    )
    .unwrap();
    let (code, out, err) = endonav(&[
        "reach",
        "--stomach",
        room.to_str().unwrap(),
        "--steps",
        "512",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("reachable"), "{out}");
    assert!(dir.join("room.obj.reach.json").exists());
    let run = dir.join("run");
    let (code, _, err) = endonav(&[
        "train",
        "--env",
        "stomach",
        "--stomach",
        room.to_str().unwrap(),
        "--steps",
        "2048",
        "--out",
        run.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(!err.contains("sweeping"), "the cache was reused: {err}");
    let (code, out, err) = endonav(&[
        "eval",
        "--policy",
        run.join("policy").to_str().unwrap(),
        "--stomach",
        room.to_str().unwrap(),
        "--targets",
        "4",
        "--noise",
        "0",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let report: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(report["env"], "stomach");
    assert!(report["region"]["share_of_wall"].as_f64().unwrap() > 0.0);
    let load = &report["noise"]["0"]["wall_load"];
    assert!(
        load["max_penetration_mm"].as_f64().unwrap() <= 0.5,
        "{load}"
    );
    assert!(load["median_touching_share"].as_f64().is_some(), "{load}");

    let fails = |file: &str, text: &str, needle: &str| {
        let path = dir.join(file);
        std::fs::write(&path, text).unwrap();
        let (code, _, err) = endonav(&[
            "train",
            "--env",
            "stomach",
            "--stomach",
            path.to_str().unwrap(),
            "--steps",
            "10",
            "--out",
            dir.join("never").to_str().unwrap(),
        ]);
        assert_eq!(code, 2, "{file}: {err}");
        assert!(
            err.contains(needle) && !err.contains("panicked"),
            "{file}: {err}"
        );
    };
    fails("garbage.obj", "v 1 2\nf 1 2 3\n", "line 1");
    // One face turned inside out.
    let flipped = blender_room([-40.0, -40.0, -210.0], [40.0, 40.0, 60.0])
        .replace("f 1//1 5//1 7//1 3//1", "f 3//1 7//1 5//1 1//1");
    fails("flipped.obj", &flipped, "orient");
    // A room whose floor cuts through the hanging robot.
    fails(
        "low.obj",
        &blender_room([-40.0, -40.0, -80.0], [40.0, 40.0, 60.0]),
        "cannot enter",
    );
    fails("missing.obj", "", "no triangles");
    let (code, _, err) = endonav(&[
        "eval",
        "--policy",
        "assets/policies/pi1-free-cylinder",
        "--env",
        "free-cylinder",
        "--stomach",
        room.to_str().unwrap(),
    ]);
    assert!(code == 2 && err.contains("--stomach"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}
