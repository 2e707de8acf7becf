//! The `endonav` command line: with no subcommand it opens the interactive app (or runs
//! an autotest script through it); subcommands are the headless tools. This is the one
//! place where an error becomes a line on stderr and an exit code.

use clap::Parser;
use endonav::cli::args::{AppArgs, Cli, Command};
use endonav::cli::{self, CliError};

/// Prints a command's result; a closed pipe (`| head`) is not an error worth a panic.
fn print_out(text: &str) {
    use std::io::Write;
    let _ = writeln!(std::io::stdout(), "{text}");
}

/// Opens the app's window, or runs an autotest through it and returns its report.
fn run_app(app: &AppArgs) -> Result<Option<String>, CliError> {
    let stomach = app.stomach.as_deref();
    match (&app.autotest, &app.out) {
        (Some(script), Some(out)) => {
            let report = endonav::app::run_autotest(script, out, app.headless, app.scene, stomach)?;
            Ok(Some(report))
        }
        (Some(_), None) => Err(CliError::input("--autotest needs --out DIR")),
        _ => {
            endonav::app::run_window(app.scene, stomach)?;
            Ok(None)
        }
    }
}

/// Runs the command the line names: what to print, if anything.
fn run(cli: Cli) -> Result<Option<String>, CliError> {
    let text = match cli.command {
        None => return run_app(&cli.app),
        Some(Command::Render(args)) => cli::render::run(&args),
        Some(Command::Sim(args)) => cli::sim::run(&args),
        Some(Command::Bench(args)) => cli::bench::run(&args),
        Some(Command::Train(args)) => cli::train::run(&args),
        Some(Command::Eval(args)) => cli::eval::run(&args),
        Some(Command::Circle(args)) => cli::circle::run(&args),
        Some(Command::Path(args)) => cli::path::run(&args),
        Some(Command::StomachMesh(args)) => cli::stomach_mesh::run(&args),
        Some(Command::Reach(args)) => cli::reach::run(&args),
        Some(Command::Plot(args)) => cli::plot::run(&args),
        Some(Command::Validate(args)) => cli::validate::run(&args).and_then(|(text, passes)| {
            if passes {
                return Ok(text);
            }
            // The report is the user's evidence: print it before the failure.
            print_out(&text);
            Err(CliError::run(
                "validate: figures outside their tolerance (marked OUTSIDE, or rel_error > tolerance in the JSON)",
            ))
        }),
    }?;
    Ok(Some(text))
}

/// Parses the command line and runs the app or a command; exits non-zero on failure.
pub fn main() {
    let result = match Cli::try_parse() {
        Ok(cli) => run(cli),
        Err(e) if !e.use_stderr() => e.exit(), // --help, --version
        Err(e) => Err(CliError::from(e)),
    };
    match result {
        Ok(Some(text)) => print_out(&text),
        Ok(None) => {}
        Err(e) => {
            eprintln!("endonav: {e}");
            std::process::exit(e.code());
        }
    }
}
