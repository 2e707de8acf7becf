//! The `endonav` command line: headless simulation and benchmarks.

use clap::{Parser, Subcommand};
use endonav::cli::{self, parse_finite, parse_four};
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
}

#[derive(Subcommand)]
enum Command {
    /// Ramp tendons and insertion from rest over the first half of the steps, hold, report.
    Sim {
        /// Accumulated tendon values C1,C2,C3,C4 in mm (clamped to [-7, 7]).
        #[arg(long, value_parser = parse_four, default_value = "0,0,0,0", allow_hyphen_values = true)]
        cables: [f64; 4],
        /// Insertion in mm (clamped to the insertion range).
        #[arg(long, value_parser = parse_finite, default_value = "0", allow_hyphen_values = true)]
        insert: f64,
        /// Gravity in m/s² along -z (0 switches it off).
        #[arg(long, value_parser = parse_finite, default_value = "9.81", allow_hyphen_values = true)]
        gravity: f64,
        /// Number of control steps (1/30 s each).
        #[arg(long, default_value_t = 120)]
        steps: usize,
        /// A Gmsh MSH 4.1 ASCII tetrahedral mesh (mm) instead of the generated robot.
        #[arg(long)]
        mesh: Option<PathBuf>,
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
    },
}

fn main() {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) if !e.use_stderr() => e.exit(), // --help, --version
        Err(e) => {
            // One line naming the problem, as for every other bad input.
            let text = e.to_string();
            let line = text
                .lines()
                .find(|l| !l.trim().is_empty())
                .unwrap_or("invalid arguments");
            eprintln!("endonav: {}", line.trim_start_matches("error: "));
            std::process::exit(2);
        }
    };
    let Some(command) = cli.command else {
        // The interactive app is not built yet: show what the headless commands do.
        use clap::CommandFactory;
        let _ = Cli::command().print_help();
        return;
    };
    let result = match command {
        Command::Sim {
            cables,
            insert,
            gravity,
            steps,
            mesh,
            json,
        } => cli::sim::run(&cli::sim::SimArgs {
            cables,
            insert_mm: insert,
            gravity,
            steps,
            mesh,
            json,
        }),
        Command::Bench { json, steps, seed } => cli::bench::run(json, steps, seed),
    };
    match result {
        Ok(text) => println!("{text}"),
        Err(e) => {
            eprintln!("endonav: {}", e.message);
            std::process::exit(e.code);
        }
    }
}
