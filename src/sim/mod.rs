//! The simulator: volumetric FEM of the tendon-driven endoscope, with no GPU, UI or learning
//! dependency, so it builds for wasm32 and tests fast.
//!
//! Units are SI inside (metres, kilograms, seconds); reports and controls use millimetres,
//! as the paper does. The world frame has its origin at the centre of the actuation box's
//! exit face, z up, gravity along -z; by default the robot hangs down (insertion axis -z).
//!
//! - [`mesh`]: validated tet meshes in the robot's material frame, with surface extraction.
//! - [`generate`]: the paper's robot as a graded layered tet mesh.
//! - [`gmsh`]: loader for Gmsh MSH 4.1 ASCII files.
//! - [`fem`]: corotational linear tetrahedra.
//! - [`tendon`]: cables through the mesh and their pull-only complementarity solve.
//! - [`lcp`]: the complementarity solve of cables and contacts together.
//! - [`solver`]: the per-step sparse factorization and its prefix solves.
//! - [`surface`]: triangle surfaces of rigid scenery (OBJ, STL) and their checks.
//! - [`stomach`]: the generated simplified stomach.
//! - [`contact`]: wall clearance and ray picking against rigid scenery (parry3d).
//! - [`config`], [`model`], [`world`]: settings, shared robot data, and the stepping world.

pub mod config;
pub mod contact;
pub mod fem;
pub mod generate;
pub mod gmsh;
pub mod lcp;
pub mod mesh;
pub mod model;
pub mod solver;
pub mod stomach;
pub mod surface;
pub mod tendon;
pub mod world;

pub use config::{BoxPose, ContactConfig, Material, WorldConfig};
pub use generate::RobotGeometry;
pub use mesh::{MeshError, Section, TetMesh};
pub use model::{RobotModel, SimError};
pub use world::{Controls, StepReport, World, WorldState};
