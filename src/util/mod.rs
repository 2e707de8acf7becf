//! The foundation under every layer: writing files atomically ([`fs`]), the summary
//! statistics the reports share ([`stats`]) and the one place where millimetres become
//! metres and back ([`units`]). It depends on nothing else in the crate, so the simulator,
//! the learning code, the renderer and the app can all use it.

pub mod fs;
pub mod stats;
pub mod units;

pub use fs::{FileError, write_atomically, write_dir_atomically};
pub use stats::median;
