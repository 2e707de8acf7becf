//! `endonav render`: step a scene's world as `sim` does (ramp the tendons and the
//! insertion over the first half of the steps, hold them), or run a policy toward a
//! target from rest through the app's frame loop, then draw the final state offscreen
//! through the app's own window code (the panels under `--ui`, the view alone otherwise,
//! with the strain colour bar in the cut view) and write a PNG. No window is opened.

use super::CliError;
use super::parse_point;
use super::sim::{WorldArgs, load_mesh};
use crate::app::core::{AppCore, Command, FrameInput, Mode, SystemClock};
use crate::app::headless::HeadlessApp;
use crate::app::scene::SceneStatics;
use crate::app::scenes::load_policy;
use crate::app::ui::AppUi;
use crate::render::ViewMode;
use crate::rl::{NavEnv, Task};
use crate::sim::WorldConfig;
use std::path::PathBuf;

/// Options of `endonav render`.
#[derive(Debug, Clone, clap::Args)]
pub struct RenderArgs {
    /// Scene: free-cylinder, free-sphere, stomach or stomach-deep.
    #[arg(long, value_parser = Task::parse_scene, default_value = "free-cylinder")]
    pub scene: Task,
    /// The world and its ramp (without `--target`).
    #[command(flatten)]
    pub world: WorldArgs,
    /// A stomach wall (OBJ or STL, mm) for the stomach scenes.
    #[arg(long)]
    pub stomach: Option<PathBuf>,
    /// Policy folder that drives to --target (default: the scene's shipped policy).
    #[arg(long)]
    pub policy: Option<PathBuf>,
    /// Target X,Y,Z in mm: the policy drives the tip there from rest.
    #[arg(long = "target", value_name = "TARGET", value_parser = parse_point, allow_hyphen_values = true)]
    pub target_mm: Option<[f64; 3]>,
    /// Robot view: surface, tets or cut.
    #[arg(long, value_parser = ViewMode::parse, default_value = "surface")]
    pub view: ViewMode,
    /// Draw the app's panels around the 3D view.
    #[arg(long)]
    pub ui: bool,
    /// Camera of the 3D view: scene (the scene's default camera) or tip (the camera in
    /// the distal face, lit by its lamp, as an endoscope sees).
    #[arg(long, value_parser = ["scene", "tip"], default_value = "scene")]
    pub camera: String,
    /// The tip camera's horizontal field of view in degrees.
    #[arg(long = "fov-deg", value_parser = parse_fov, default_value_t = 120.0)]
    pub fov_deg: f32,
    /// Image width in pixels.
    #[arg(long = "width", value_name = "WIDTH", default_value_t = 1280)]
    pub width_px: u32,
    /// Image height in pixels.
    #[arg(long = "height", value_name = "HEIGHT", default_value_t = 800)]
    pub height_px: u32,
    /// Output PNG.
    #[arg(long)]
    pub out: PathBuf,
}

/// Parses a field of view: 1 to 179 degrees.
fn parse_fov(s: &str) -> Result<f32, String> {
    match s.trim().parse::<f32>() {
        Ok(v) if (1.0..=179.0).contains(&v) => Ok(v),
        _ => Err(format!(
            "'{s}' is not a field of view in degrees (1 to 179)"
        )),
    }
}

/// Runs the command and returns what to print.
pub fn run(args: &RenderArgs) -> Result<String, CliError> {
    if args.world.steps == 0 {
        return Err(CliError::input("--steps must be at least 1"));
    }
    if !(16..=8192).contains(&args.width_px) || !(16..=8192).contains(&args.height_px) {
        return Err(CliError::input(
            "--width and --height must be 16..8192 pixels",
        ));
    }
    if args.ui && (args.width_px < 640 || args.height_px < 400) {
        return Err(CliError::input(
            "--ui needs at least 640×400 pixels (the side panel alone is 270 wide)",
        ));
    }
    if args.stomach.is_some() && !args.scene.is_stomach() {
        return Err(CliError::input(format!(
            "--stomach only applies to --scene stomach or stomach-deep, not {}",
            args.scene.name()
        )));
    }
    if args.target_mm.is_some() && (args.world.cables != [0.0; 4] || args.world.insert_mm != 0.0) {
        return Err(CliError::input(
            "--cables and --insert ramp the robot without a policy; with --target the policy drives from rest",
        ));
    }
    if args.policy.is_some() && args.target_mm.is_none() {
        return Err(CliError::input("--policy needs --target X,Y,Z"));
    }
    let mut core = AppCore::new(args.scene, args.stomach.as_deref())?;
    if args.world.mesh.is_some() || args.world.gravity_m_s2 != WorldConfig::default().gravity_m_s2 {
        replace_world(&mut core, args)?;
    }
    if let Some(p) = &args.policy {
        let policy = load_policy(p, args.scene)
            .map_err(|e| CliError::input(format!("--policy {}: {e}", p.display())))?;
        core.scene.policy = Some(policy);
    }
    match args.target_mm {
        Some(t) => drive_policy(&mut core, t, args.world.steps)?,
        None => {
            let trail = ramp(&mut core.scene.env, args)?;
            core.set_trail(&trail);
            core.show_target = false;
        }
    }
    core.paused = true;
    core.view.mode = args.view;
    core.tip.main = args.camera == "tip";
    core.tip.fov_deg = args.fov_deg;
    draw(core, args)
}

/// Rebuilds the scene's world with the user's mesh and gravity (same wall and region).
fn replace_world(core: &mut AppCore, args: &RenderArgs) -> Result<(), CliError> {
    let mesh = load_mesh(args.world.mesh.as_deref())?;
    let config = WorldConfig {
        gravity_m_s2: args.world.gravity_m_s2,
        ..WorldConfig::default()
    };
    let mut env = crate::rl::tasks::with_world(&core.scene.env, config, &mesh)?;
    env.reset(0);
    core.scene.statics = SceneStatics::new(env.world(), Some(env.region()));
    core.scene.env = env;
    Ok(())
}

/// `sim`'s ramp on the environment's world; the environment is rebuilt around the result.
fn ramp(env: &mut NavEnv, args: &RenderArgs) -> Result<Vec<[f32; 3]>, CliError> {
    let mut world = env.world().clone();
    let mut trail = Vec::new();
    super::sim::ramp(
        &mut world,
        args.world.cables,
        args.world.insert_mm,
        args.world.steps,
        |w| {
            trail.push(w.tip_mm().map(|v| v as f32));
        },
    )?;
    *env = NavEnv::new(world, env.region().clone(), env.config().clone());
    Ok(trail)
}

/// The policy from rest toward `target`, through the app's own frame loop (one control
/// step a frame), until it is reached or `steps` run out.
fn drive_policy(core: &mut AppCore, target: [f64; 3], steps: usize) -> Result<(), CliError> {
    if core.scene.policy.is_none() {
        return Err(CliError::input(format!(
            "{}: no policy to drive with",
            core.scene.policy_source
        )));
    }
    let clock = SystemClock::default();
    let dt_s = core.scene.env.world().model().config.control_dt_s;
    let mut input = FrameInput {
        dt_s,
        commands: vec![
            Command::SetMode(Mode::Policy),
            Command::ResetRobot,
            Command::SetTarget(target),
        ],
        ..FrameInput::default()
    };
    for _ in 0..steps {
        core.frame(&input, &clock);
        input.commands.clear();
        if !core.policy_running() {
            break;
        }
    }
    if core.status.starts_with("simulation error") {
        return Err(CliError::run(core.status.clone()));
    }
    Ok(())
}

fn summary(core: &AppCore, args: &RenderArgs, adapter: &str, size: [u32; 2]) -> String {
    let round = |v: f64| (v * 1e3).round() / 1e3;
    let env = &core.scene.env;
    let mut out = serde_json::json!({
        "out": args.out.display().to_string(),
        "scene": args.scene.name(),
        "view": args.view.name(),
        "camera": args.camera,
        "ui": args.ui,
        "size_px": size,
        "adapter": adapter,
        "steps": env.world().steps(),
        "tip_mm": env.world().tip_mm().map(round),
        "tendons_mm": env.world().tendon_values_mm().map(round),
        "insert_mm": round(env.world().insert_mm()),
    });
    if args.camera == "tip" {
        out["fov_deg"] = serde_json::json!(args.fov_deg);
    }
    if args.target_mm.is_some() {
        out["target_mm"] = serde_json::json!(env.target_mm().map(round));
        out["distance_mm"] = serde_json::json!(round(core.distance_mm()));
    }
    serde_json::to_string_pretty(&out).unwrap_or_default()
}

/// Draws the app's window offscreen: the panels and the view, or the view alone.
fn draw(core: AppCore, args: &RenderArgs) -> Result<String, CliError> {
    let mut app = AppUi::new(core);
    app.fixed_dt_s = Some(0.0);
    app.view_only = !args.ui;
    app.render_scale = Some(1.0);
    let mut headless = HeadlessApp::new(app, args.width_px, args.height_px)?;
    let clock = SystemClock::default();
    // The first frame lays the panels out; the second draws the view at its final size.
    headless.frame(&clock);
    headless.frame(&clock);
    let (w, h, rgba) = headless.read_window()?;
    crate::app::save_png(&args.out, w, h, &rgba)?;
    Ok(summary(
        &headless.app.core,
        args,
        headless.adapter(),
        [w, h],
    ))
}
