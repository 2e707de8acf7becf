//! endonav: a tendon-driven flexible robotic endoscope simulated with real FEM.
//!
//! Layers (each depends only on those before it): [`sim`] is the simulator (FEM, tendons,
//! insertion; no GPU, UI or learning crate), [`rl`] the navigation environments on it,
//! [`render`] draws plain scene data and knows neither, [`app`] glues them, and [`cli`] holds
//! the headless commands.
#![warn(missing_docs)]

pub mod app;
pub mod render;
pub mod rl;
pub mod sim;

pub mod cli;
