//! The foundation under every layer: writing files atomically ([`fs`]), the summary
//! statistics the reports share ([`stats`]), the one place where millimetres become
//! metres and back ([`units`]), and where a result comes from ([`provenance`]). It depends on nothing else in the crate, so the simulator,
//! the learning code, the renderer and the app can all use it.

pub mod fs;
pub mod provenance;
pub mod stats;
pub mod units;

pub use fs::{FileError, write_atomically, write_dir_atomically};
pub use provenance::Provenance;
pub use stats::median;
