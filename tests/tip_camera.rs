//! The tip camera through the app's frame loop, drawn offscreen: a target on the tip's
//! axis is at the centre of its picture, one 30° off the axis towards the picture's right
//! lands where a 120° horizontal field of view puts it, in the picture-in-picture and in
//! the main view (`render --camera tip`) alike.

use endonav::app::core::{AppCore, Command, FrameInput, Mode, SystemClock};
use endonav::app::headless::HeadlessApp;
use endonav::app::keys;
use endonav::app::ui::AppUi;
use endonav::rl::Task;
use glam::DVec3;

/// The centroid (pixels) of the target's red in an RGBA picture, and how many pixels.
fn red_centroid(width: u32, rgba: &[u8]) -> Option<([f64; 2], usize)> {
    let (mut sx, mut sy, mut n) = (0.0, 0.0, 0usize);
    for (i, p) in rgba.chunks_exact(4).enumerate() {
        let [r, g, b] = [p[0], p[1], p[2]].map(i32::from);
        if r > 150 && g < 70 && b < 70 {
            sx += (i as u32 % width) as f64 + 0.5;
            sy += (i as u32 / width) as f64 + 0.5;
            n += 1;
        }
    }
    (n > 0).then(|| ([sx / n as f64, sy / n as f64], n))
}

/// A robot bent sideways and inserted by holding keys through the app's frame loop.
fn bent_robot() -> AppCore {
    let mut core = AppCore::new(Task::FreeSphere, None).unwrap();
    let clock = SystemClock::default();
    let mut input = FrameInput {
        dt_s: 1.0 / 30.0,
        commands: vec![Command::SetMode(Mode::Teleop)],
        viewport_px: [800.0, 600.0],
        ..FrameInput::default()
    };
    // Tendons 0 and 3 (Q, R) and insertion (Up): the tip turns towards +x+y and down.
    let held = [egui::Key::Q, egui::Key::R, egui::Key::ArrowUp];
    input.keys = keys::held(|k| held.contains(&k));
    for _ in 0..14 {
        core.frame(&input, &clock);
        input.commands.clear();
    }
    core.paused = true;
    core
}

/// Where the target shows in the tip camera's picture (pixels from its centre, as a share
/// of the picture's width) with the target `ahead_mm` along the tip's axis and `right_mm`
/// towards the picture's right.
fn target_offset(core: AppCore, ahead_mm: f64, right_mm: f64, pip: bool) -> [f64; 2] {
    let world = core.scene.env.world();
    let tip = DVec3::from_array(world.tip_mm());
    let dir = DVec3::from_array(world.tip_dir()).normalize();
    // The documented orientation: world +x, made square to the axis, is up.
    let up = (DVec3::X - dir * dir.dot(DVec3::X)).normalize();
    let right = dir.cross(up);
    assert!(
        dir.z > -0.97,
        "the tip must look sideways too, not straight down: {dir:?}"
    );
    let target = tip + dir * ahead_mm + right * right_mm;
    let mut core = core;
    core.scene.env.set_target(target.to_array());
    core.tip.shown = pip;
    core.tip.main = !pip;
    let mut app = AppUi::new(core);
    app.fixed_dt_s = Some(0.0);
    app.view_only = true;
    app.render_scale = Some(1.0);
    let mut headless = HeadlessApp::new(app, 960, 640).unwrap();
    let clock = SystemClock::default();
    // The first frame lays the view out; the second draws it at its final size.
    headless.frame(&clock);
    headless.frame(&clock);
    let (w, h, rgba) = if pip {
        headless.read_tip_view().unwrap()
    } else {
        headless.read_view().unwrap()
    };
    let (c, n) = red_centroid(w, &rgba).expect("the target is in the picture");
    assert!(n >= 8, "the target covers {n} pixels");
    eprintln!("pip {pip}: target at {:?} of {w}×{h}, {n} pixels", c);
    [
        (c[0] - f64::from(w) / 2.0) / f64::from(w),
        (c[1] - f64::from(h) / 2.0) / f64::from(w),
    ]
}

#[test]
fn a_target_on_the_tips_axis_is_at_the_centre_of_the_tip_cameras_picture() {
    for pip in [true, false] {
        let [dx, dy] = target_offset(bent_robot(), 30.0, 0.0, pip);
        assert!(
            dx.hypot(dy) <= 0.02,
            "pip {pip}: the target 30 mm ahead is {dx:.4}, {dy:.4} of the width off centre"
        );
    }
}

#[test]
fn a_target_30_degrees_off_the_axis_lands_where_the_field_of_view_puts_it() {
    // At 30° off the axis, with 60° to the picture's edge (120° across), the pinhole puts
    // it tan 30° / tan 60° = 1/3 of the half-width right of the centre.
    let expected = (30f64.to_radians().tan() / 60f64.to_radians().tan()) / 2.0;
    for pip in [true, false] {
        let ahead = 30.0;
        let [dx, dy] = target_offset(bent_robot(), ahead, ahead * 30f64.to_radians().tan(), pip);
        assert!(
            (dx - expected).abs() <= 0.02 && dy.abs() <= 0.02,
            "pip {pip}: at {dx:.4}, {dy:.4} of the width from the centre, expected {expected:.4}, 0"
        );
    }
}
