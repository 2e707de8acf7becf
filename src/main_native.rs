//! The `endonav` command line: with no subcommand it opens the interactive app (or runs
//! an autotest script through it); subcommands are the headless tools.

use clap::{Parser, Subcommand};
use endonav::app::scenes::SceneKind;
use endonav::cli::tasks::{Task, parse_tolerance};
use endonav::cli::{self, parse_finite, parse_four};
use endonav::render::ViewMode;
use std::path::PathBuf;

#[derive(Parser)]
#[command(
    name = "endonav",
    version,
    about = "FEM simulator of a tendon-driven flexible robotic endoscope"
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    /// Drive the app through this script (see `tests/autotest/`), then exit.
    #[arg(long)]
    autotest: Option<PathBuf>,
    /// Folder for the autotest's screenshots and autotest.json.
    #[arg(long, requires = "autotest")]
    out: Option<PathBuf>,
    /// Run the autotest without a window (offscreen rendering).
    #[arg(long, requires = "autotest")]
    headless: bool,
    /// Scene the app opens: free-cylinder, free-sphere or stomach.
    #[arg(long, value_parser = SceneKind::parse, default_value = "free-cylinder")]
    scene: SceneKind,
    /// A stomach wall (OBJ or STL, mm) for the stomach scene instead of the shipped one.
    #[arg(long)]
    stomach: Option<PathBuf>,
}

/// The world and the ramp of `sim` and `render`.
#[derive(clap::Args)]
struct WorldArgs {
    /// Accumulated tendon values C1,C2,C3,C4 in mm (clamped to [-7, 7]), reached by a ramp
    /// over the first half of the steps.
    #[arg(long, value_parser = parse_four, default_value = "0,0,0,0", allow_hyphen_values = true)]
    cables: [f64; 4],
    /// Insertion in mm (clamped to the insertion range).
    #[arg(long, value_parser = parse_finite, default_value = "0", allow_hyphen_values = true)]
    insert: f64,
    /// Gravity in m/s² along -z (0 switches it off).
    #[arg(long, value_parser = parse_finite, default_value = "9.81", allow_hyphen_values = true)]
    gravity: f64,
    /// Number of control steps, 1/30 s each (render --target: the most the policy gets).
    #[arg(long, default_value_t = 120)]
    steps: usize,
    /// A Gmsh MSH 4.1 ASCII tetrahedral mesh (mm) instead of the generated robot.
    #[arg(long)]
    mesh: Option<PathBuf>,
}

#[derive(Subcommand)]
enum Command {
    /// Draw a scene offscreen to PNG: ramp as `sim` does, or drive a policy to a target.
    Render {
        /// Scene: free-cylinder, free-sphere or stomach.
        #[arg(long, value_parser = SceneKind::parse, default_value = "free-cylinder")]
        scene: SceneKind,
        #[command(flatten)]
        world: WorldArgs,
        /// A stomach wall (OBJ or STL, mm) for the stomach scene.
        #[arg(long)]
        stomach: Option<PathBuf>,
        /// Policy folder that drives to --target (default: the scene's shipped policy).
        #[arg(long)]
        policy: Option<PathBuf>,
        /// Target X,Y,Z in mm: the policy drives the tip there from rest.
        #[arg(long, value_parser = parse_point, allow_hyphen_values = true)]
        target: Option<[f64; 3]>,
        /// Robot view: surface, tets or cut.
        #[arg(long, value_parser = ViewMode::parse, default_value = "surface")]
        view: ViewMode,
        /// Draw the app's panels around the 3D view.
        #[arg(long)]
        ui: bool,
        /// Image width in pixels.
        #[arg(long, default_value_t = 1280)]
        width: u32,
        /// Image height in pixels.
        #[arg(long, default_value_t = 800)]
        height: u32,
        /// Output PNG.
        #[arg(long)]
        out: PathBuf,
    },
    /// Ramp tendons and insertion from rest over the first half of the steps, hold, report.
    Sim {
        #[command(flatten)]
        world: WorldArgs,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// Median and p95 wall time of one control step under random RL-scale commands.
    Bench {
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
        /// Timed steps (after 50 warm-up steps).
        #[arg(long, default_value_t = 500)]
        steps: usize,
        /// Seed of the random command sequence.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Also time the PPO trainer's smallest slices (one update, about 10 s).
        #[arg(long)]
        trainer: bool,
        /// free (default), or stomach: contact against free space under the same commands.
        #[arg(long)]
        scene: Option<String>,
    },
    /// Train a policy with PPO, headless, on all cores.
    Train {
        /// Task: free-cylinder, free-sphere, stomach or pendulum (the PPO sanity check).
        #[arg(long, value_parser = Task::parse)]
        env: Option<Task>,
        /// Run folder: metrics.csv, checkpoint/, policy/, training.png.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Seed of the run.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Stop after this many environment steps.
        #[arg(long)]
        steps: Option<u64>,
        /// Stop after this many episodes.
        #[arg(long)]
        episodes: Option<u64>,
        /// Success tolerance in mm (default 3 for free-cylinder, 20 for free-sphere, 5 for stomach).
        #[arg(long = "tolerance-mm", value_parser = parse_tolerance, allow_hyphen_values = true)]
        tolerance_mm: Option<f64>,
        /// Start from this trained policy (the paper's retrain strategy).
        #[arg(long = "init-from")]
        init_from: Option<PathBuf>,
        /// Continue the interrupted run in this folder.
        #[arg(long)]
        resume: Option<PathBuf>,
        /// TOML file overriding PPO settings.
        #[arg(long)]
        config: Option<PathBuf>,
        /// Stomach wall for --env stomach: an OBJ or STL in mm, world frame, normals out of
        /// the cavity (default: the shipped assets/stomach/stomach.obj).
        #[arg(long)]
        stomach: Option<PathBuf>,
    },
    /// Evaluate a policy: success versus tolerance and final distances under action noise.
    Eval {
        /// Policy folder (as written by train, or one in assets/policies).
        #[arg(long)]
        policy: PathBuf,
        /// Task (default: the one the policy was trained on).
        #[arg(long, value_parser = Task::parse)]
        env: Option<Task>,
        /// Number of fresh targets (the same at every noise level).
        #[arg(long, default_value_t = 100)]
        targets: usize,
        /// Seed of the targets and the noise.
        #[arg(long, default_value_t = 2024)]
        seed: u64,
        /// Maximum action disturbance in percent, comma-separated.
        #[arg(long, default_value = "0,15,30,45,60", allow_hyphen_values = true)]
        noise: String,
        /// Success tolerances in mm, comma-separated.
        #[arg(long, default_value = "1,2,3,5,10,20", allow_hyphen_values = true)]
        tolerances: String,
        /// Tolerance that ends an episode, mm (default: the policy's training tolerance).
        #[arg(long = "tolerance-mm", value_parser = parse_tolerance, allow_hyphen_values = true)]
        tolerance_mm: Option<f64>,
        /// Folder for eval.json, CSV tables and PNG plots.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
        /// Stomach wall for --env stomach: an OBJ or STL in mm, world frame, normals out of
        /// the cavity (default: the shipped assets/stomach/stomach.obj).
        #[arg(long)]
        stomach: Option<PathBuf>,
    },
    /// The Fig. 8 task: follow points on a circle closed loop, without reset.
    Circle {
        /// Policy folder.
        #[arg(long)]
        policy: PathBuf,
        /// Circle radius in mm (centre (0, 0, -150) mm, horizontal).
        #[arg(long = "radius-mm", value_parser = parse_finite, default_value = "50")]
        radius_mm: f64,
        /// Number of points.
        #[arg(long, default_value_t = 20)]
        points: usize,
        /// Folder for circle.json, circle.csv and circle.png.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// Write the generated stomach surface (the shipped assets/stomach/stomach.obj).
    StomachMesh {
        /// OBJ file to write.
        #[arg(long)]
        out: PathBuf,
        /// Grid spacing of the surface extraction in mm.
        #[arg(long = "cell-mm", value_parser = parse_finite, default_value = "4")]
        cell_mm: f64,
    },
    /// Sweep the robot inside a stomach and cache the wall it can reach
    /// (<mesh>.reach.json), which --env stomach draws its targets from.
    Reach {
        /// Stomach wall (OBJ or STL, mm).
        #[arg(long, default_value = "assets/stomach/stomach.obj")]
        stomach: PathBuf,
        /// Simulated steps of the sweep.
        #[arg(long, default_value_t = 100_000)]
        steps: usize,
        /// Seed of the sweep.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Threads (0: all cores).
        #[arg(long, default_value_t = 0)]
        threads: usize,
    },
    /// Plot training curves (episodic return and success rate) of one or more runs, redraw
    /// an evaluation's plots, or compare evaluations' success versus tolerance.
    Plot {
        /// metrics.csv of a run, or LABEL=CSV,LABEL=CSV for several runs in one figure.
        #[arg(long)]
        metrics: Option<String>,
        /// PNG to write (with --metrics or --compare).
        #[arg(long)]
        out: Option<PathBuf>,
        /// An eval --out folder whose PNGs to redraw from its CSVs.
        #[arg(long)]
        eval: Option<PathBuf>,
        /// LABEL=DIR,LABEL=DIR: eval --out folders to compare at noise 0 (also writes the
        /// table as CSV beside the PNG).
        #[arg(long)]
        compare: Option<String>,
    },
}

/// Prints a command's result; a closed pipe (`| head`) is not an error worth a panic.
fn print_out(text: &str) {
    use std::io::Write;
    let _ = writeln!(std::io::stdout(), "{text}");
}

/// Parses X,Y,Z (mm).
fn parse_point(s: &str) -> Result<[f64; 3], String> {
    let v: Vec<f64> = s
        .split(',')
        .map(|c| parse_finite(c.trim()))
        .collect::<Result<_, _>>()?;
    let p = <[f64; 3]>::try_from(v).map_err(|_| format!("'{s}' is not X,Y,Z"))?;
    let limit = endonav::app::autotest::MAX_COORD_MM;
    if p.iter().any(|c| c.abs() > limit) {
        return Err(format!("'{s}' is beyond ±{limit} mm"));
    }
    Ok(p)
}

/// Parses the command line and runs the app or a command; exits non-zero on failure.
pub fn main() {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) if !e.use_stderr() => e.exit(), // --help, --version
        Err(e) => {
            // One line naming the problem, as for every other bad input: clap's first
            // paragraph (a missing argument's name is on the lines after the first).
            let text = e.to_string();
            let first: Vec<&str> = text
                .lines()
                .skip_while(|l| l.trim().is_empty())
                .take_while(|l| !l.trim().is_empty())
                .map(str::trim)
                .collect();
            let line = if first.is_empty() {
                "invalid arguments".to_string()
            } else {
                first.join(" ")
            };
            eprintln!("endonav: {}", line.trim_start_matches("error: "));
            std::process::exit(2);
        }
    };
    let Some(command) = cli.command else {
        let result = match (&cli.autotest, &cli.out) {
            (Some(script), Some(out)) => endonav::app::run_autotest(
                script,
                out,
                cli.headless,
                cli.scene,
                cli.stomach.as_deref(),
            )
            .map(|report| print_out(&report)),
            (Some(_), None) => Err("--autotest needs --out DIR".to_string()),
            _ => endonav::app::run_window(cli.scene, cli.stomach.as_deref()),
        };
        if let Err(e) = result {
            eprintln!("endonav: {e}");
            std::process::exit(2);
        }
        return;
    };
    let result = match command {
        Command::Render {
            scene,
            world:
                WorldArgs {
                    cables,
                    insert,
                    gravity,
                    steps,
                    mesh,
                },
            stomach,
            policy,
            target,
            view,
            ui,
            width,
            height,
            out,
        } => cli::render::run(&cli::render::RenderArgs {
            scene,
            cables,
            insert_mm: insert,
            gravity,
            steps,
            mesh,
            stomach,
            policy,
            target,
            view,
            ui,
            width,
            height,
            out,
        }),
        Command::Sim {
            world:
                WorldArgs {
                    cables,
                    insert,
                    gravity,
                    steps,
                    mesh,
                },
            json,
        } => cli::sim::run(&cli::sim::SimArgs {
            cables,
            insert_mm: insert,
            gravity,
            steps,
            mesh,
            json,
        }),
        Command::Bench {
            json,
            steps,
            seed,
            trainer,
            scene,
        } => cli::bench::run(json, steps, seed, trainer, scene.as_deref()),
        Command::Train {
            env,
            out,
            seed,
            steps,
            episodes,
            tolerance_mm,
            init_from,
            resume,
            config,
            stomach,
        } => cli::train::run(&cli::train::TrainArgs {
            env,
            out,
            seed,
            steps,
            episodes,
            tolerance_mm,
            init_from,
            resume,
            config,
            stomach,
        }),
        Command::Reach {
            stomach,
            steps,
            seed,
            threads,
        } => cli::stomach::reach_command(&stomach, steps, seed, threads),
        Command::Plot {
            metrics,
            out,
            eval,
            compare,
        } => cli::plot::run(
            metrics.as_deref(),
            out.as_deref(),
            eval.as_deref(),
            compare.as_deref(),
        ),
        Command::StomachMesh { out, cell_mm } => cli::stomach_mesh(&out, cell_mm),
        Command::Eval {
            policy,
            env,
            targets,
            seed,
            noise,
            tolerances,
            tolerance_mm,
            out,
            json,
            stomach,
        } => cli::eval::run(&cli::eval::EvalArgs {
            policy,
            env,
            targets,
            seed,
            noise,
            tolerances,
            tolerance_mm,
            out,
            json,
            stomach,
        }),
        Command::Circle {
            policy,
            radius_mm,
            points,
            out,
            json,
        } => cli::circle::run(&cli::circle::CircleArgs {
            policy,
            radius_mm,
            points,
            out,
            json,
        }),
    };
    match result {
        Ok(text) => print_out(&text),
        Err(e) => {
            eprintln!("endonav: {}", e.message);
            std::process::exit(e.code);
        }
    }
}
