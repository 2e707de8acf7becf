//! The `endonav` command line on the desktop: with no subcommand it opens the interactive
//! app (or runs an autotest script through it); subcommands are the headless tools. The
//! work is [`endonav::cli::entry`]'s, which the Python package's command shares.

/// Runs the command line and exits with its code.
pub fn main() {
    let code = endonav::cli::entry::main_with_args(std::env::args_os());
    if code != 0 {
        std::process::exit(code);
    }
}
