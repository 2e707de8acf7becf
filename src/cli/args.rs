//! The `endonav` command line as clap reads it: the app's options at the top, and one
//! subcommand per headless tool, each holding its command's own options struct.

use super::bench::BenchArgs;
use super::circle::CircleArgs;
use super::eval::EvalArgs;
use super::path::PathArgs;
use super::plot::PlotArgs;
use super::reach::ReachArgs;
use super::render::RenderArgs;
use super::replay::ReplayArgs;
use super::sim::SimArgs;
use super::stomach_mesh::StomachMeshArgs;
use super::train::TrainArgs;
use super::validate::ValidateArgs;
use super::workspace::WorkspaceArgs;
use crate::rl::Task;
use clap::{Parser, Subcommand};
use std::path::PathBuf;

/// The whole command line: a subcommand, or the app's options.
#[derive(Debug, Parser)]
#[command(
    name = "endonav",
    version,
    about = "FEM simulator of a tendon-driven flexible robotic endoscope"
)]
pub struct Cli {
    /// The headless tool to run; without one the app opens.
    #[command(subcommand)]
    pub command: Option<Command>,
    /// What the app opens with, or the autotest it runs.
    #[command(flatten)]
    pub app: AppArgs,
}

/// Options of the interactive app (no subcommand).
#[derive(Debug, Clone, clap::Args)]
pub struct AppArgs {
    /// Drive the app through this script (see `tests/autotest/`), then exit.
    #[arg(long)]
    pub autotest: Option<PathBuf>,
    /// Folder for the autotest's screenshots and autotest.json.
    #[arg(long, requires = "autotest")]
    pub out: Option<PathBuf>,
    /// Run the autotest without a window (offscreen rendering).
    #[arg(long, requires = "autotest")]
    pub headless: bool,
    /// Scene the app opens: free-cylinder, free-sphere, stomach or stomach-deep.
    #[arg(long, value_parser = Task::parse_scene, default_value = "free-cylinder")]
    pub scene: Task,
    /// A stomach wall (OBJ or STL, mm) for the stomach scenes instead of the shipped one.
    #[arg(long)]
    pub stomach: Option<PathBuf>,
}

/// The headless tools. Each variant's doc comment is its line in `endonav --help`.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Draw a scene offscreen to PNG: ramp as `sim` does, or drive a policy to a target.
    Render(RenderArgs),
    /// Ramp tendons and insertion from rest over the first half of the steps, hold, report.
    Sim(SimArgs),
    /// Median and p95 wall time of one control step under random RL-scale commands.
    Bench(BenchArgs),
    /// Train a policy with PPO, headless, on all cores.
    Train(TrainArgs),
    /// Evaluate a policy: success versus tolerance and final distances under action noise.
    Eval(EvalArgs),
    /// The Fig. 8 task: follow points on a circle closed loop, without reset.
    Circle(CircleArgs),
    /// Follow any path (a CSV of x,y,z points in mm) closed loop, as the circle is followed.
    Path(PathArgs),
    /// Write the generated stomach surface (the shipped assets/stomach/stomach.obj).
    StomachMesh(StomachMeshArgs),
    /// Sweep the robot inside a stomach and cache the wall it can reach
    /// (<mesh>.reach.json), which --env stomach draws its targets from.
    // The doc comment is also clap's help text, which shows `<mesh>` as written.
    #[allow(rustdoc::invalid_html_tags)]
    Reach(ReachArgs),
    /// Map the free-space workspace's horizontal sections: the radii the tip can hold at
    /// each height, and the largest horizontal circle about the axis.
    Workspace(WorkspaceArgs),
    /// Plot training curves (episodic return and success rate) of one or more runs, redraw
    /// an evaluation's plots, or compare evaluations' success versus tolerance.
    Plot(PlotArgs),
    /// Replay a recording (eval --record, the app, an autotest) headless, bit for bit on
    /// the recording's machine kind; optionally draw its frames.
    Replay(ReplayArgs),
    /// Check the simulator against the independent rod reference (tendon bending,
    /// cantilever, hanging frequencies, energy drift), on the default robot or --mesh.
    Validate(ValidateArgs),
}
