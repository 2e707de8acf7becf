//! The command line's one error type. Every error of the layers below converts into it
//! with `?`, keeping its message; [`CliError::code`] says whether the user's input caused
//! it (exit code 2) or something failed while running (exit code 1). `main` prints it as
//! one line, `endonav: <message>`, and exits with that code: the only place that does.

use crate::app::error::AppError;
use crate::rl::RlError;
use crate::sim::SimError;
use crate::util::FileError;

/// Why a command (or the app it started) failed.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// An argument the command's own checks refuse (exit code 2).
    #[error("{0}")]
    Input(String),
    /// A failure while running that the command detects itself (exit code 1).
    #[error("{0}")]
    Run(String),
    /// A task, trainer, run folder or policy of the learning layer.
    #[error(transparent)]
    Rl(#[from] RlError),
    /// A file that could not be read or written.
    #[error(transparent)]
    File(#[from] FileError),
    /// A world that could not be built or stepped.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// The interactive app, its autotest or its offscreen renderer.
    #[error(transparent)]
    App(#[from] AppError),
}

impl CliError {
    /// Bad input from the user (exit code 2).
    pub fn input(message: impl Into<String>) -> Self {
        Self::Input(message.into())
    }

    /// A failure while running (exit code 1).
    pub fn run(message: impl Into<String>) -> Self {
        Self::Run(message.into())
    }

    /// Whether the user's input caused it, rather than a failure while running.
    pub fn is_bad_input(&self) -> bool {
        match self {
            Self::Input(_) => true,
            Self::Run(_) | Self::File(_) => false,
            Self::Rl(e) => e.is_bad_input(),
            Self::App(e) => e.is_bad_input(),
            // A configuration, mesh or scene the world refuses came from the user's
            // arguments; a diverged step is a failure while running.
            Self::Sim(e) => !matches!(e, SimError::Diverged { .. }),
        }
    }

    /// The process exit code: 2 for bad input, 1 for a failure while running.
    pub fn code(&self) -> i32 {
        if self.is_bad_input() { 2 } else { 1 }
    }
}

/// A command line clap cannot parse: its first paragraph as one line (a missing
/// argument's name is on the lines after the first), without clap's `error: ` prefix.
impl From<clap::Error> for CliError {
    fn from(e: clap::Error) -> Self {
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
        Self::input(line.trim_start_matches("error: "))
    }
}
