//! The whole command line as one call: parse the arguments, run the app or a command,
//! print its result, and turn an error into one line on stderr and an exit code. The
//! `endonav` binary and the Python package's `endonav` command both end here, so they
//! behave the same; this is the only place where an error becomes an exit code.

use super::CliError;
use super::args::{AppArgs, Cli, Command};
use clap::Parser;
use std::ffi::OsString;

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
            let report = crate::app::run_autotest(script, out, app.headless, app.scene, stomach)?;
            Ok(Some(report))
        }
        (Some(_), None) => Err(CliError::input("--autotest needs --out DIR")),
        _ => {
            crate::app::run_window(app.scene, stomach)?;
            Ok(None)
        }
    }
}

/// Runs the command the line names: what to print, if anything.
fn run(cli: Cli) -> Result<Option<String>, CliError> {
    let text = match cli.command {
        None => return run_app(&cli.app),
        Some(Command::Render(args)) => super::render::run(&args),
        Some(Command::Sim(args)) => super::sim::run(&args),
        Some(Command::Bench(args)) => super::bench::run(&args),
        Some(Command::Train(args)) => super::train::run(&args),
        Some(Command::Eval(args)) => super::eval::run(&args),
        Some(Command::Circle(args)) => super::circle::run(&args),
        Some(Command::Path(args)) => super::path::run(&args),
        Some(Command::StomachMesh(args)) => super::stomach_mesh::run(&args),
        Some(Command::Reach(args)) => super::reach::run(&args),
        Some(Command::Workspace(args)) => super::workspace::run(&args),
        Some(Command::Plot(args)) => super::plot::run(&args),
        Some(Command::Replay(args)) => super::replay::run(&args),
        Some(Command::Validate(args)) => super::validate::run(&args).and_then(|(text, passes)| {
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

/// Runs the command line `args` (the program name first) and returns the exit code: 0,
/// 2 for bad input, 1 for a failure while running. `--help` and `--version` print and
/// return 0.
pub fn main_with_args<I, T>(args: I) -> i32
where
    I: IntoIterator<Item = T>,
    T: Into<OsString> + Clone,
{
    let result = match Cli::try_parse_from(args) {
        Ok(cli) => run(cli),
        Err(e) if !e.use_stderr() => {
            let _ = e.print();
            return 0;
        }
        Err(e) => Err(CliError::from(e)),
    };
    match result {
        Ok(Some(text)) => {
            print_out(&text);
            0
        }
        Ok(None) => 0,
        Err(e) => {
            eprintln!("endonav: {e}");
            e.code()
        }
    }
}
