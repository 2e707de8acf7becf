//! The app layer's one error type: what the frame loop, the scenes, the autotest scripts
//! and the renderer's start-up can fail with. The app shows it in its status line; the
//! command line turns it into a message and an exit code.

use crate::render::RenderError;
use crate::rl::RlError;
use crate::util::FileError;
use std::path::PathBuf;

/// What can go wrong in the app.
#[derive(Debug, thiserror::Error)]
pub enum AppError {
    /// A task, run folder or policy of the learning layer.
    #[error(transparent)]
    Rl(#[from] RlError),
    /// A file could not be read or written.
    #[error(transparent)]
    File(#[from] FileError),
    /// The renderer: no GPU adapter for the offscreen window, a failed readback, a view
    /// name that is none of the views.
    #[error(transparent)]
    Render(#[from] RenderError),
    /// A value the user typed that the app does not understand: a key or mode name, a
    /// frame count, a point (in an autotest script or a panel).
    #[error("{0}")]
    Input(String),
    /// One line of an autotest script that does not parse (`line` counts from 1).
    #[error("script line {line}: {source}")]
    ScriptLine {
        /// The line number.
        line: usize,
        /// Why it does not parse.
        source: Box<AppError>,
    },
    /// An autotest script file that cannot be read.
    #[error("--autotest {}: {source}", path.display())]
    ScriptUnreadable {
        /// The script's file.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// An autotest script file that does not parse.
    #[error("{}: {source}", path.display())]
    Script {
        /// The script's file.
        path: PathBuf,
        /// The line that does not parse.
        source: Box<AppError>,
    },
    /// The window of a windowed autotest was closed before its script ended, so there is
    /// no report.
    #[error("the window closed before the script ended: no autotest.json")]
    WindowClosed,
    /// The window could not be opened (no display, no driver for its surface).
    #[error("cannot open the window: {0}")]
    Window(String),
    /// The browser page lacks what the app needs (its canvas, WebGPU and WebGL2).
    #[error("{0}")]
    Page(String),
    /// A shipped policy (built in, or fetched by the page) that does not load.
    #[error("built-in {name}: {source}")]
    BuiltInPolicy {
        /// The policy's folder name in `assets/policies`.
        name: &'static str,
        /// Why it does not load.
        source: RlError,
    },
    /// The 3D view was asked for before a frame drew it.
    #[error("no 3D view drawn yet")]
    NoView,
    /// A command the app cannot carry out in its current state (nothing trained yet, a
    /// run of another scene, a click beside the target region).
    #[error("{0}")]
    Refused(String),
}

impl AppError {
    /// Whether the user's input caused it (exit code 2 at the command line).
    pub fn is_bad_input(&self) -> bool {
        match self {
            Self::Rl(e) => e.is_bad_input(),
            Self::Render(e) => e.is_bad_input(),
            Self::Input(_)
            | Self::ScriptLine { .. }
            | Self::ScriptUnreadable { .. }
            | Self::Script { .. }
            | Self::Refused(_) => true,
            Self::File(_)
            | Self::WindowClosed
            | Self::Window(_)
            | Self::Page(_)
            | Self::BuiltInPolicy { .. }
            | Self::NoView => false,
        }
    }
}
