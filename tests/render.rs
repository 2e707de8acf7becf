//! Offscreen rendering on whatever adapter wgpu finds (Mesa's lavapipe on a machine without
//! a GPU: `apt-get install mesa-vulkan-drivers`): the robot and the stomach appear where
//! the camera projects them, a bent robot's tip shows where the straight one's did not,
//! and the headless app's autotest drives the whole stack.

mod common;

use endonav::app::core::AppCore;
use endonav::render::canvas::COLOR_FORMAT;
use endonav::render::gpu::BACKGROUND;
use endonav::render::headless::HeadlessGpu;
use endonav::render::{Camera, Canvas, Renderer, SceneData, ViewOptions};
use endonav::rl::Task;
use endonav::sim::Controls;
use glam::Vec3;

const W: u32 = 640;
const H: u32 = 480;

struct Image {
    rgba: Vec<u8>,
    width: u32,
    height: u32,
}

impl Image {
    fn at(&self, x: f32, y: f32) -> [i32; 3] {
        let (x, y) = (x.round() as u32, y.round() as u32);
        assert!(
            x < self.width && y < self.height,
            "pixel ({x}, {y}) is outside the image"
        );
        let i = ((y * self.width + x) * 4) as usize;
        [0, 1, 2].map(|k| i32::from(self.rgba[i + k]))
    }
}

fn gpu() -> HeadlessGpu {
    HeadlessGpu::new().unwrap_or_else(|e| panic!("{e}"))
}

fn render(gpu: &HeadlessGpu, scene: &SceneData, camera: &Camera) -> Image {
    let canvas = Canvas::new(&gpu.device, W, H);
    let mut renderer = Renderer::new(&gpu.device, COLOR_FORMAT);
    let mut encoder = gpu.device.create_command_encoder(&Default::default());
    renderer.draw(
        &gpu.device,
        &gpu.queue,
        &mut encoder,
        &canvas,
        scene,
        camera,
        &ViewOptions::default(),
    );
    gpu.queue.submit([encoder.finish()]);
    Image {
        rgba: canvas.read_rgba(&gpu.device, &gpu.queue).unwrap(),
        width: W,
        height: H,
    }
}

fn background() -> [i32; 3] {
    BACKGROUND.map(|c| (c * 255.0).round() as i32)
}

fn near(a: [i32; 3], b: [i32; 3], tol: i32) -> bool {
    (0..3).all(|k| (a[k] - b[k]).abs() <= tol)
}

fn project(camera: &Camera, p: [f64; 3]) -> [f32; 2] {
    camera
        .project(
            Vec3::new(p[0] as f32, p[1] as f32, p[2] as f32),
            W as f32,
            H as f32,
        )
        .unwrap()
}

#[test]
fn the_robot_appears_where_the_camera_projects_it() {
    let gpu = gpu();
    let mut core = AppCore::new(Task::FreeCylinder, None).unwrap();
    core.show_target = false;
    let scene = core.scene_data();
    let img = render(&gpu, &scene, &core.camera);
    // The straight robot hangs from the box exit (z = 0) to its tip at z = -120 mm; the
    // front section is the last 19 mm, the tendon-driven one the 68 mm before it.
    let [fx, fy] = project(&core.camera, [0.0, 0.0, -110.0]);
    let front = img.at(fx, fy);
    assert!(
        front[1] > front[0] + 30 && front[2] > front[0] + 30,
        "front section {front:?} is not teal"
    );
    let [tx, ty] = project(&core.camera, [0.0, 0.0, -60.0]);
    let tendon = img.at(tx, ty);
    assert!(
        tendon[0] > tendon[2] + 60,
        "tendon section {tendon:?} is not orange"
    );
    // Beside the robot (7 mm off its axis, past its 5.9 mm radius) is background.
    let side = Vec3::new(0.0, 0.0, -60.0) + core.camera.right() * 9.0;
    let [sx, sy] = core.camera.project(side, W as f32, H as f32).unwrap();
    assert!(
        near(img.at(sx, sy), background(), 3),
        "beside the robot: {:?}",
        img.at(sx, sy)
    );
    assert!(
        near(img.at(3.0, 3.0), background(), 3),
        "corner: {:?}",
        img.at(3.0, 3.0)
    );
}

#[test]
fn the_stomach_wall_appears_around_the_robot() {
    let gpu = gpu();
    let mut core = AppCore::new(Task::Stomach, None).unwrap();
    core.show_target = false;
    let scene = core.scene_data();
    let img = render(&gpu, &scene, &core.camera);
    let wall = scene.wall.as_ref().unwrap();
    let step = wall.positions_mm.len() / 60;
    let mut tinted = 0;
    let mut total = 0;
    for p in wall.positions_mm.iter().step_by(step.max(1)) {
        let [x, y] = project(&core.camera, p.map(f64::from));
        if x < 1.0 || y < 1.0 || x > (W - 2) as f32 || y > (H - 2) as f32 {
            continue;
        }
        let c = img.at(x, y);
        total += 1;
        if c[0] > c[2] + 8 && !near(c, background(), 3) {
            tinted += 1;
        }
    }
    assert!(total >= 40, "only {total} wall points in view");
    assert!(
        tinted * 10 >= total * 9,
        "{tinted} of {total} wall points show the wall's colour"
    );
    // The robot inside shows through the near wall, still teal at its front section.
    let tip = core.scene.env.world().tip_mm();
    let [x, y] = project(&core.camera, [tip[0], tip[1], tip[2] + 8.0]);
    let c = img.at(x, y);
    assert!(
        c[1] > c[0] && c[2] > c[0],
        "robot front section through the wall: {c:?}"
    );
}

#[test]
fn renders_with_tendon_0_at_0_and_5_mm_differ_at_the_projected_tip() {
    let gpu = gpu();
    let mut core = AppCore::new(Task::FreeCylinder, None).unwrap();
    core.show_target = false;
    let camera = core.camera;
    let straight = render(&gpu, &core.scene_data(), &camera);
    let mut world = core.scene.env.world().clone();
    common::hold(
        &mut world,
        Controls {
            tendon_mm: [5.0, 0.0, 0.0, 0.0],
            insert_mm: 0.0,
        },
        60,
    );
    let bent_tip = world.tip_mm();
    assert!(bent_tip[0] > 15.0, "tendon 0 bends toward +x: {bent_tip:?}");
    core.scene.env = endonav::rl::NavEnv::new(
        world,
        core.scene.env.region().clone(),
        core.scene.env.config().clone(),
    );
    let bent = render(&gpu, &core.scene_data(), &camera);
    // Just inside the bent tip, along the robot.
    let [x, y] = project(&camera, [bent_tip[0] - 3.0, bent_tip[1], bent_tip[2] + 4.0]);
    let (mut diff, mut n) = (0, 0);
    for dy in -2..=2 {
        for dx in -2..=2 {
            let (a, b) = (
                straight.at(x + dx as f32, y + dy as f32),
                bent.at(x + dx as f32, y + dy as f32),
            );
            diff += (0..3).map(|k| (a[k] - b[k]).abs()).sum::<i32>();
            n += 1;
        }
    }
    assert!(
        diff / n > 60,
        "mean difference {} at the bent tip",
        diff / n
    );
    assert_eq!(
        straight.at(3.0, 3.0),
        bent.at(3.0, 3.0),
        "the corner is the same"
    );
}

/// Runs `endonav --autotest SCRIPT --headless` into a scratch folder; its report.
fn headless_autotest(script: &str, name: &str) -> (std::path::PathBuf, serde_json::Value) {
    let dir = common::scratch(name);
    let (code, _, err) = common::endonav(&[
        "--autotest",
        script,
        "--out",
        dir.to_str().unwrap(),
        "--headless",
    ]);
    assert_eq!(code, 0, "{err}");
    let text = std::fs::read_to_string(dir.join("autotest.json")).unwrap();
    (dir, serde_json::from_str(&text).unwrap())
}

/// The autotest log's first entry whose instruction starts with `prefix`.
fn log_entry<'a>(log: &'a [serde_json::Value], prefix: &str) -> &'a serde_json::Value {
    log.iter()
        .find(|e| e["instruction"].as_str().unwrap().starts_with(prefix))
        .unwrap_or_else(|| panic!("no log entry for {prefix}"))
}

/// How far (mm) an entry's target is from `point`.
fn target_miss_mm(entry: &serde_json::Value, point: [f64; 3]) -> f64 {
    point
        .iter()
        .enumerate()
        .map(|(i, p)| (entry["target_mm"][i].as_f64().unwrap() - p).powi(2))
        .sum::<f64>()
        .sqrt()
}

#[test]
fn the_headless_app_runs_the_autotest_script_with_every_effect() {
    let (dir, report) = headless_autotest("tests/autotest/smoke.txt", "autotest");
    let log = report["log"].as_array().unwrap();
    let after = |prefix: &str| log_entry(log, prefix);
    // Holding W (tendon 1, at -y) bends the tip toward -y.
    let tip_y = after("hold W")["tip_mm"][1].as_f64().unwrap();
    assert!(tip_y < -10.0, "tip y after holding W: {tip_y}");
    // The clicked cylinder point becomes the target and π1 reaches it.
    let target = &after("click-point")["target_mm"];
    assert!((target[1].as_f64().unwrap() - 25.0).abs() < 1.0, "{target}");
    let reached = after("wait-policy");
    assert!(reached["distance_mm"].as_f64().unwrap() < 3.0, "{reached}");
    // Training frames advance the trainer.
    let train = &after("train")["training"];
    assert!(train["global_step"].as_u64().unwrap() > 0, "{train}");
    for shot in report["screenshots"].as_array().unwrap() {
        let file = std::fs::File::open(shot.as_str().unwrap()).unwrap();
        let mut reader = png::Decoder::new(std::io::BufReader::new(file))
            .read_info()
            .unwrap();
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut buf).unwrap();
        let px = &buf[..info.buffer_size()];
        let distinct: std::collections::BTreeSet<&[u8]> = px.chunks(4).step_by(97).collect();
        assert!(
            distinct.len() > 50,
            "{shot} looks blank ({} colours)",
            distinct.len()
        );
    }
    assert!(report["frame_time"]["median_ms"].as_f64().unwrap() > 0.0);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_click_in_the_deep_stomach_scene_sets_a_target_off_the_wall_that_its_policy_approaches() {
    let (dir, report) = headless_autotest("tests/autotest/stomach-deep.txt", "autotest-deep");
    let log = report["log"].as_array().unwrap();
    let at = |prefix: &str| log_entry(log, prefix);
    let clicked = at("click-point");
    assert_eq!(clicked["scene"], "stomach-deep");
    assert!(
        clicked["status"]
            .as_str()
            .unwrap()
            .contains("pi3-stomach-deep-1.5m"),
        "{clicked}"
    );
    // The target is the reachable triangle nearest the click, moved R + 1 = 6.9 mm inward
    // along its normal: 6.9 mm from the clicked wall point, give or take the distance to
    // that triangle's centre, within one edge of the wall mesh (median 2.2 mm).
    let off_wall = target_miss_mm(clicked, [-45.48, 7.55, -189.31]);
    assert!(
        (off_wall - 6.9).abs() < 2.2,
        "the target is {off_wall} mm from the clicked wall point"
    );
    let reached = at("wait-policy");
    assert_eq!(reached["policy_running"], false, "{reached}");
    assert!(
        reached["distance_mm"].as_f64().unwrap() < clicked["distance_mm"].as_f64().unwrap(),
        "the policy did not approach the target: {clicked} → {reached}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_browser_autotest_script_has_its_effects_in_the_headless_app_too() {
    // web/test.sh runs web/autotest.txt in Chromium and checks these effects there; the
    // same script runs here natively, so a change that breaks it fails without a browser.
    let (dir, report) = headless_autotest("web/autotest.txt", "web-autotest");
    let log = report["log"].as_array().unwrap();
    let at = |instruction: &str| {
        log.iter()
            .find(|e| e["instruction"] == instruction)
            .unwrap_or_else(|| panic!("no log entry for {instruction}"))
    };
    let num = |e: &serde_json::Value, key: &str| e[key].as_f64().unwrap();
    let dy = at("hold W 30")["tip_mm"][1].as_f64().unwrap()
        - at("frames 5")["tip_mm"][1].as_f64().unwrap();
    assert!(dy < -5.0, "W bends the tip toward -y: {dy} mm");
    assert!(num(at("bench 300"), "bench_steps_per_s") > 30.0);
    let clicked = at("click-point 10.71,-33.84,-133.21");
    assert_eq!(clicked["scene"], "stomach");
    let miss = target_miss_mm(clicked, [10.71, -33.84, -133.21]);
    assert!(
        miss < 3.0,
        "the click's target is {miss} mm from the wall point"
    );
    let reached = at("wait-policy 200");
    assert_eq!(reached["policy_running"], false, "{reached}");
    // The click drives the policy toward the wall point. How close it gets is the
    // policy's accuracy, which `eval` measures.
    assert!(
        num(reached, "distance_mm") < num(clicked, "distance_mm"),
        "the policy did not approach the target: {clicked} → {reached}"
    );
    let trained = |e: &serde_json::Value| e["training"]["global_step"].as_u64().unwrap();
    assert!(trained(at("train 200")) > 0);
    // Hidden, the training environment is not drawn and training goes on.
    assert!(trained(at("frames 60")) > trained(at("train 200")));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn one_app_frame_is_one_control_step_even_when_egui_reruns_its_pass() {
    // The first frames lay out grids, for which egui discards a pass and runs it again.
    let core = AppCore::new(Task::FreeCylinder, None).unwrap();
    let mut app = endonav::app::ui::AppUi::new(core);
    app.fixed_dt_s = Some(1.0 / 30.0);
    let mut headless = endonav::app::headless::HeadlessApp::new(app, 1280, 800).unwrap();
    let clock = endonav::app::core::SystemClock::default();
    for n in 1..=3 {
        headless.frame(&clock);
        assert_eq!(
            headless.app.core.scene.env.world().steps(),
            n,
            "after frame {n}"
        );
    }
    assert_eq!(
        headless.app.frame_intervals_s.len(),
        2,
        "one interval between each frame"
    );
}
