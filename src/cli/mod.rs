//! Headless commands (native only): `sim`, `bench`, `train`, `eval`, `circle`, `path`, `plot`,
//! `reach`, `render`, `replay`, `stomach-mesh` and `validate`, and the command line that selects them
//! ([`args`]). Each command's file holds its options struct (the clap arguments) and its
//! `run`, which returns the text to print or a [`CliError`]. Every error of the layers
//! below reaches the user through that type, once, as one line naming the problem and an
//! exit code: 2 for bad input, 1 for a failure while running ([`entry`]).

pub mod args;
pub mod bench;
pub mod charts;
pub mod circle;
pub mod entry;
pub mod error;
pub mod eval;
pub mod follow;
pub mod parse;
pub mod path;
pub mod plot;
pub mod reach;
pub mod render;
pub mod replay;
pub mod sim;
pub mod stomach_mesh;
pub mod train;
pub mod validate;
pub mod workspace;

pub use error::CliError;
pub use parse::{parse_finite, parse_four, parse_point};

/// Creates an output folder the user named (`--out`): one that cannot be created is bad
/// input (exit code 2), as any wrong path is.
pub fn create_out_dir(dir: &std::path::Path) -> Result<(), CliError> {
    crate::util::fs::create_dir(dir).map_err(|e| CliError::input(e.to_string()))
}
