//! The app's frame loop driven without a window: keys, clicks and training frames go in
//! through the same `AppCore::frame` the window calls, with a simulated clock.

mod common;

use endonav::app::core::{AppCore, Clock, Command, FrameInput, Mode};
use endonav::app::keys;
use endonav::render::Camera;
use endonav::rl::TargetRegion;
use endonav::rl::Task;
use glam::Vec3;
use std::cell::Cell;
use std::time::Duration;

/// A clock that moves forward by `tick` every time it is read: each trainer slice then
/// "costs" one tick, whatever the machine.
struct TickClock {
    now: Cell<Duration>,
    tick: Duration,
}

impl TickClock {
    fn new(tick_ms: u64) -> Self {
        Self {
            now: Cell::new(Duration::ZERO),
            tick: Duration::from_millis(tick_ms),
        }
    }
}

impl Clock for TickClock {
    fn now(&self) -> Duration {
        let t = self.now.get() + self.tick;
        self.now.set(t);
        t
    }
}

const VIEW: [f32; 2] = [800.0, 600.0];

fn frame(
    core: &mut AppCore,
    clock: &dyn Clock,
    keys: endonav::app::core::HeldKeys,
    commands: Vec<Command>,
) {
    let input = FrameInput {
        dt_s: 1.0 / 30.0,
        keys,
        commands,
        viewport_px: VIEW,
    };
    core.frame(&input, clock);
}

/// The free-cylinder scene in teleoperation, after one frame.
fn teleop_core(clock: &dyn Clock) -> AppCore {
    let mut core = AppCore::new(Task::FreeCylinder, None).unwrap();
    frame(
        &mut core,
        clock,
        Default::default(),
        vec![Command::SetMode(Mode::Teleop)],
    );
    core
}

#[test]
fn holding_a_tendons_key_bends_the_tip_toward_that_tendon() {
    // The documented pull keys, in tendon order.
    let pull_keys = [egui::Key::Q, egui::Key::W, egui::Key::E, egui::Key::R];
    let clock = TickClock::new(1);
    for (k, key) in pull_keys.into_iter().enumerate() {
        let mut core = teleop_core(&clock);
        let start = core.scene.env.world().tip_mm();
        let dir = core.scene.env.world().model().tendon_dirs()[k];
        let held = keys::held(|pressed| pressed == key);
        for _ in 0..30 {
            frame(&mut core, &clock, held, Vec::new());
        }
        let tip = core.scene.env.world().tip_mm();
        let moved = [0, 1, 2].map(|i| tip[i] - start[i]);
        let along = moved[0] * dir.x + moved[1] * dir.y + moved[2] * dir.z;
        let lateral = (moved[0].powi(2) + moved[1].powi(2) - along.powi(2))
            .max(0.0)
            .sqrt();
        assert!(
            along > 10.0 && lateral < 0.2 * along,
            "tendon {k} ({key:?}): tip moved {moved:?}, {along:.1} mm toward the tendon"
        );
        let values = core.scene.env.world().tendon_values_mm();
        assert!(
            (values[k] - 7.0).abs() < 1e-9,
            "30 steps of 0.5 mm clamp at 7 mm: {values:?}"
        );
    }
}

#[test]
fn a_click_on_a_wall_points_projection_sets_the_target_there() {
    let mut core = AppCore::new(Task::Stomach, None).unwrap();
    let clock = TickClock::new(1);
    let TargetRegion::Wall(targets) = core.scene.env.region().clone() else {
        panic!("the stomach's targets are on its wall")
    };
    let wall = core.scene.env.world().obstacle().unwrap().clone();
    let mut rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(77);
    let mut checked = 0;
    for _ in 0..200 {
        if checked == 6 {
            break;
        }
        let p = targets.sample(&mut rng);
        // Look at the point from 15 mm inside the stomach, straight at the wall: along the
        // outward normal of the triangle it lies on.
        let surface = wall.surface();
        let corners = surface
            .triangles
            .iter()
            .map(|t| t.map(|i| surface.vertices_mm[i as usize]))
            .find(|c| endonav::rl::reach::point_triangle_distance(p, c) < 1e-6)
            .unwrap();
        let v = corners.map(|c| Vec3::new(c[0] as f32, c[1] as f32, c[2] as f32));
        let out = (v[1] - v[0]).cross(v[2] - v[0]).normalize();
        let mut camera = Camera::framing(Vec3::from_array(p.map(|v| v as f32)), 5.0, 0.0, 0.0);
        camera.distance_mm = 15.0;
        camera.yaw = (-out.y).atan2(-out.x);
        camera.pitch = (-out.z).clamp(-1.0, 1.0).asin();
        if camera.pitch.abs() > 1.4 {
            continue; // the orbit camera cannot look straight up or down
        }
        core.camera = camera;
        let [x, y] = camera.project(camera.focus_mm, VIEW[0], VIEW[1]).unwrap();
        frame(
            &mut core,
            &clock,
            Default::default(),
            vec![Command::Click { x, y }],
        );
        let t = core.scene.env.target_mm();
        let miss = (0..3).map(|k| (t[k] - p[k]).powi(2)).sum::<f64>().sqrt();
        assert!(miss < 1.0, "clicked {p:?}, target {t:?} ({miss:.3} mm off)");
        checked += 1;
    }
    assert_eq!(checked, 6, "only {checked} points checked");
    // The pick in policy mode hands the target to π3.
    assert!(core.policy_running(), "{}", core.status);
}

#[test]
fn a_click_on_the_free_space_cylinder_sets_the_target_on_its_side() {
    let mut core = AppCore::new(Task::FreeCylinder, None).unwrap();
    let clock = TickClock::new(1);
    let p = Vec3::new(0.0, 25.0, -150.0); // on the side facing the default camera
    let [x, y] = core.camera.project(p, VIEW[0], VIEW[1]).unwrap();
    frame(
        &mut core,
        &clock,
        Default::default(),
        vec![Command::Click { x, y }],
    );
    let t = core.scene.env.target_mm();
    let miss = (Vec3::new(t[0] as f32, t[1] as f32, t[2] as f32) - p).length();
    assert!(miss < 1.0, "target {t:?}, {miss} mm from the clicked point");
    // A click past the region is refused with a message, the target unchanged.
    frame(
        &mut core,
        &clock,
        Default::default(),
        vec![Command::Click { x: 2.0, y: 2.0 }],
    );
    assert_eq!(core.scene.env.target_mm(), t);
    assert!(core.status.contains("missed"), "{}", core.status);
}

#[test]
fn training_frames_respect_the_budget_to_one_slice_and_match_the_train_command() {
    let dir = common::scratch("app-train");
    let steps = 2048;
    let seed = 7;
    let mut core = AppCore::new(Task::FreeCylinder, None).unwrap();
    core.train_seed = seed;
    core.train_steps = steps;
    core.train_budget_auto = false;
    core.train_budget = Duration::from_millis(20);
    core.train_on_worker = false; // the frame runs the slices: its budget is checked
    // Each clock read advances 3 ms: a 20 ms budget fits ceil(20 / 3) = 7 slices.
    let clock = TickClock::new(3);
    frame(
        &mut core,
        &clock,
        Default::default(),
        vec![Command::StartTraining { from_policy: false }],
    );
    let mut frames = 1;
    let mut last_step = core.training.as_ref().unwrap().progress.global_step;
    let mut stalled = 0;
    while core.training.as_ref().unwrap().running {
        frame(&mut core, &clock, Default::default(), Vec::new());
        frames += 1;
        let t = &core.training.as_ref().unwrap().progress;
        let spent = core.last_frame.train_s;
        // The budget is overshot by at most one slice (3 ms), plus the frame's own read.
        assert!(
            spent <= 0.020 + 0.003 + 0.003 + 1e-9,
            "frame {frames} spent {spent} s"
        );
        // 7 environment steps a frame: a vector step of 8 completes at least every second
        // collecting frame.
        stalled = if t.global_step > last_step || !t.collecting {
            0
        } else {
            stalled + 1
        };
        assert!(stalled < 2, "frame {frames}: no progress");
        last_step = t.global_step;
        assert!(frames < 2000, "training did not finish");
    }
    let session = core.training.as_ref().unwrap();
    assert_eq!(session.progress.global_step, steps);
    assert_eq!(
        session.metrics.len(),
        1,
        "one update of 2048 steps gives one plot point"
    );

    assert_matches_headless_run(&dir.join("run"), &session.metrics);
    // Saved from the app, the run is a run folder: `train --resume` continues it, and the
    // app loads it back as a paused training run with its plots.
    let saved = dir.join("app-run");
    frame(
        &mut core,
        &clock,
        Default::default(),
        vec![Command::SaveRun(saved.clone())],
    );
    for f in [
        "run.json",
        "metrics.csv",
        "checkpoint/state.json",
        "policy/policy.json",
    ] {
        assert!(saved.join(f).is_file(), "{f} missing: {}", core.status);
    }
    let mut reloaded = AppCore::new(Task::FreeCylinder, None).unwrap();
    frame(
        &mut reloaded,
        &clock,
        Default::default(),
        vec![Command::Load(saved.clone())],
    );
    let resumed = reloaded
        .training
        .as_ref()
        .expect("a run folder resumes training");
    assert_eq!(
        (resumed.progress.global_step, resumed.metrics.len()),
        (steps, 1)
    );
    assert!(!resumed.running);
    let (code, _, err) = common::endonav(&[
        "train",
        "--resume",
        saved.to_str().unwrap(),
        "--steps",
        "4096",
    ]);
    assert_eq!(code, 0, "{err}");
    let csv = std::fs::read_to_string(saved.join("metrics.csv")).unwrap();
    assert_eq!(csv.lines().count(), 3, "header and two updates:\n{csv}");

    // The trained policy can drive at once.
    frame(
        &mut core,
        &clock,
        Default::default(),
        vec![Command::UseTrainedPolicy, Command::RandomTarget],
    );
    assert_eq!(core.mode, Mode::Policy);
    assert!(core.policy_running());
    let _ = std::fs::remove_dir_all(&dir);
}

/// `endonav train --env free-cylinder --steps 2048 --seed 7` gives the app's `metrics`,
/// timing columns aside.
fn assert_matches_headless_run(out: &std::path::Path, metrics: &[endonav::rl::UpdateMetrics]) {
    let (code, _, err) = common::endonav(&[
        "train",
        "--env",
        "free-cylinder",
        "--steps",
        "2048",
        "--seed",
        "7",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let csv = std::fs::read_to_string(out.join("metrics.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let headless: Vec<&str> = csv.lines().nth(1).unwrap().split(',').collect();
    let app_csv = endonav::rl::metrics::to_csv(&metrics[..1]);
    let app: Vec<&str> = app_csv.lines().nth(1).unwrap().split(',').collect();
    for ((name, a), b) in header.iter().zip(&app).zip(&headless) {
        if *name == "wall_s" || *name == "SPS" {
            continue; // timing
        }
        assert_eq!(a, b, "{name}: app {a} vs train {b}");
    }
}

#[test]
fn training_on_the_worker_thread_matches_the_train_command_and_pauses_outside_training() {
    let dir = common::scratch("app-train-worker");
    let mut core = AppCore::new(Task::FreeCylinder, None).unwrap();
    core.train_seed = 7;
    core.train_steps = 2048;
    assert!(core.train_on_worker, "natively the worker trains");
    let clock = endonav::app::core::SystemClock::default();
    frame(
        &mut core,
        &clock,
        Default::default(),
        vec![Command::StartTraining { from_policy: false }],
    );
    assert!(core.training.as_ref().unwrap().on_worker());
    // Outside training mode the worker holds between two slices.
    frame(
        &mut core,
        &clock,
        Default::default(),
        vec![Command::SetMode(Mode::Teleop)],
    );
    // (the slice in flight when it was told may still finish)
    std::thread::sleep(Duration::from_millis(200));
    let slices = || core.training.as_ref().unwrap().trainer().slices_run();
    let held = slices();
    std::thread::sleep(Duration::from_millis(200));
    assert_eq!(slices(), held);
    frame(
        &mut core,
        &clock,
        Default::default(),
        vec![Command::SetMode(Mode::Training)],
    );
    let mut frames = 0;
    while core.training.as_ref().unwrap().running {
        std::thread::sleep(Duration::from_millis(30));
        frame(&mut core, &clock, Default::default(), Vec::new());
        frames += 1;
        assert!(frames < 20_000, "training did not finish");
    }
    let session = core.training.as_ref().unwrap();
    assert_eq!(session.progress.global_step, 2048);
    assert_eq!(session.metrics.len(), 1);
    assert_eq!(
        session.view_env.world().steps(),
        session.trainer().envs()[0].world().steps(),
        "the view shows the first training environment"
    );
    assert_matches_headless_run(&dir.join("run"), &session.metrics);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn pause_single_step_and_speed_follow_the_keys() {
    let mut core = AppCore::new(Task::FreeSphere, None).unwrap();
    let clock = TickClock::new(1);
    let press = |k| keys::pressed(k).unwrap();
    frame(
        &mut core,
        &clock,
        Default::default(),
        vec![press(egui::Key::Space)],
    );
    let steps = core.scene.env.world().steps();
    frame(&mut core, &clock, Default::default(), Vec::new());
    assert_eq!(core.scene.env.world().steps(), steps, "paused");
    frame(
        &mut core,
        &clock,
        Default::default(),
        vec![press(egui::Key::ArrowRight)],
    );
    assert_eq!(core.scene.env.world().steps(), steps + 1, "one step");
    frame(
        &mut core,
        &clock,
        Default::default(),
        vec![press(egui::Key::Space), press(egui::Key::Equals)],
    );
    assert_eq!(core.speed, 2.0);
    let before = core.scene.env.world().steps();
    frame(&mut core, &clock, Default::default(), Vec::new());
    assert_eq!(
        core.scene.env.world().steps(),
        before + 2,
        "two control steps per 1/30 s at speed 2"
    );
    frame(
        &mut core,
        &clock,
        Default::default(),
        vec![press(egui::Key::F1), press(egui::Key::V)],
    );
    assert!(core.help);
    assert_eq!(core.view.mode, endonav::render::ViewMode::Tets);
}

/// Shift+click adds waypoints: the policy drives to each in the order they were added,
/// each where a plain click on the same pixel would have put the target, and reports the
/// route when the last is done.
#[test]
fn shift_clicked_waypoints_are_followed_in_order() {
    let clock = TickClock::new(1);
    let points = [
        Vec3::new(0.0, 25.0, -150.0),
        Vec3::new(20.0, 5.0, -150.0),
        Vec3::new(-20.0, -10.0, -150.0),
    ];
    let mut reference = AppCore::new(Task::FreeSphere, None).unwrap();
    let pixels: Vec<[f32; 2]> = points
        .iter()
        .map(|p| reference.camera.project(*p, VIEW[0], VIEW[1]).unwrap())
        .collect();
    let picked: Vec<[f64; 3]> = pixels
        .iter()
        .map(|&[x, y]| {
            frame(
                &mut reference,
                &clock,
                Default::default(),
                vec![Command::Click { x, y }],
            );
            reference.scene.env.target_mm()
        })
        .collect();

    let mut core = AppCore::new(Task::FreeSphere, None).unwrap();
    let mut commands = vec![Command::SetMode(Mode::Policy)];
    commands.extend(pixels.iter().map(|&[x, y]| Command::AddWaypoint { x, y }));
    frame(&mut core, &clock, Default::default(), commands);
    assert!(core.policy_running(), "{}", core.status);
    // The view draws the route: every waypoint, those already left behind counted.
    let drawn = |core: &AppCore| core.scene_data().route.expect("the route is drawn");
    let as_f32 = |p: &[f64; 3]| p.map(|v| v as f32);
    assert_eq!(
        drawn(&core).points_mm,
        picked.iter().map(as_f32).collect::<Vec<_>>()
    );
    let mut visited = vec![core.scene.env.target_mm()];
    for _ in 0..3 * 130 {
        if !core.policy_running() {
            break;
        }
        let passed = visited.len() - 1;
        assert_eq!(drawn(&core).passed, passed, "points left behind");
        frame(&mut core, &clock, Default::default(), Vec::new());
        let t = core.scene.env.target_mm();
        if visited.last() != Some(&t) {
            visited.push(t);
        }
    }
    assert!(
        core.scene_data().route.is_none(),
        "a finished route is not drawn"
    );
    assert!(
        !core.policy_running(),
        "the route did not end: {}",
        core.status
    );
    assert_eq!(
        visited, picked,
        "the waypoints, in the order they were added"
    );
    assert!(
        core.status.starts_with("waypoints: 3 points"),
        "{}",
        core.status
    );
}

#[test]
fn a_mouse_spring_pulls_the_tip_and_the_shown_force_is_the_springs() {
    use endonav::app::core::grab::GRAB_STIFFNESS_N_PER_MM;
    let clock = TickClock::new(1);
    let mut core = teleop_core(&clock);
    let rest_tip = Vec3::from_array(core.scene.env.world().tip_mm().map(|v| v as f32));
    // Grab the robot 8 mm above its tip and drag 30 mm to the view's right.
    let on_axis = rest_tip + Vec3::new(0.0, 0.0, 8.0);
    let [x0, y0] = core.camera.project(on_axis, VIEW[0], VIEW[1]).unwrap();
    let pull = core.camera.right();
    let [x1, y1] = core
        .camera
        .project(on_axis + pull * 30.0, VIEW[0], VIEW[1])
        .unwrap();
    frame(
        &mut core,
        &clock,
        Default::default(),
        vec![
            Command::GrabStart { x: x0, y: y0 },
            Command::GrabMove { x: x1, y: y1 },
        ],
    );
    assert!(core.grab.is_some(), "nothing grabbed: {}", core.status);
    for _ in 0..90 {
        frame(&mut core, &clock, Default::default(), Vec::new());
    }
    let world = core.scene.env.world();
    let tip = Vec3::from_array(world.tip_mm().map(|v| v as f32));
    let moved = (tip - rest_tip).dot(pull);
    assert!(moved > 5.0, "the tip moved {moved:.2} mm toward the pull");

    // The force shown is the spring's: stiffness × the stretch from the grabbed point,
    // which rides on the robot's surface (within 1 mm of a surface node's circle).
    let shown = core.grab_force_n().unwrap();
    let grab = core.grab.as_ref().unwrap();
    let anchor = grab.anchor_mm(world);
    let stretch = (0..3)
        .map(|k| (grab.mouse_mm[k] - anchor[k]).powi(2))
        .sum::<f64>()
        .sqrt();
    let newtons = shown.iter().map(|c| c * c).sum::<f64>().sqrt();
    assert!(
        (newtons - GRAB_STIFFNESS_N_PER_MM * stretch).abs() < 1e-9,
        "shown {newtons} N for a {stretch:.2} mm stretch"
    );
    let nearest_node_mm = world
        .positions()
        .iter()
        .map(|p| {
            let p = [p.x * 1e3, p.y * 1e3, p.z * 1e3];
            (0..3)
                .map(|k| (p[k] - anchor[k]).powi(2))
                .sum::<f64>()
                .sqrt()
        })
        .fold(f64::INFINITY, f64::min);
    assert!(
        nearest_node_mm < 4.0,
        "the grabbed point is {nearest_node_mm:.2} mm off the mesh"
    );
    // What the simulator applied in the last step sums to the force shown (the robot has
    // settled, so the state the two were taken at differs little).
    let applied = world
        .external_forces()
        .iter()
        .fold([0.0; 3], |s, (_, f)| [s[0] + f.x, s[1] + f.y, s[2] + f.z]);
    let gap = (0..3)
        .map(|k| (applied[k] - shown[k]).powi(2))
        .sum::<f64>()
        .sqrt();
    assert!(
        gap < 0.02 * newtons,
        "applied {applied:?} N, shown {shown:?} N"
    );

    // Letting go ends the push and the robot springs back.
    frame(
        &mut core,
        &clock,
        Default::default(),
        vec![Command::GrabEnd],
    );
    for _ in 0..90 {
        frame(&mut core, &clock, Default::default(), Vec::new());
    }
    let world = core.scene.env.world();
    assert!(world.external_forces().is_empty());
    let back = Vec3::from_array(world.tip_mm().map(|v| v as f32));
    assert!(
        (back - rest_tip).length() < 0.3 * moved,
        "the tip stayed {:.2} mm away",
        (back - rest_tip).length()
    );
}

/// The circle button in a free scene traces Fig. 8 with the shipped circle policy at its
/// 2 mm, whatever the scene's own policy (π2 moves on at 20 mm): the route's median and
/// largest error are those `endonav circle` reports for that policy.
#[test]
fn the_circle_button_traces_fig8_with_the_circle_policy_as_the_circle_command_does() {
    let clock = TickClock::new(1);
    let mut core = AppCore::new(Task::FreeSphere, None).unwrap();
    frame(
        &mut core,
        &clock,
        Default::default(),
        vec![Command::SetMode(Mode::Policy), Command::Circle],
    );
    assert!(core.policy_running(), "{}", core.status);
    for _ in 0..20 * 130 {
        if !core.policy_running() {
            break;
        }
        frame(&mut core, &clock, Default::default(), Vec::new());
    }
    assert!(
        !core.policy_running(),
        "the circle did not end: {}",
        core.status
    );
    let cli = std::process::Command::new(env!("CARGO_BIN_EXE_endonav"))
        .args([
            "circle",
            "--policy",
            "assets/policies/fig8-free-circle",
            "--json",
        ])
        .output()
        .unwrap();
    assert!(
        cli.status.success(),
        "{}",
        String::from_utf8_lossy(&cli.stderr)
    );
    let report: serde_json::Value = serde_json::from_slice(&cli.stdout).unwrap();
    let mm = |k: &str| report[k].as_f64().unwrap();
    let expected = format!(
        "Fig. 8 circle: 20 points, median error {:.1} mm, max {:.1} mm",
        mm("median_error_mm"),
        mm("max_error_mm")
    );
    assert_eq!(core.status, expected);
    assert_eq!(mm("tolerance_mm"), 2.0);
}
