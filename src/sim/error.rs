//! Why the simulator refuses a robot or a step: [`SimError`] for whatever reaches a caller,
//! and [`Divergence`] for what a failed sub-step detected (it becomes the `reason` of
//! [`SimError::Diverged`], with the step at which it happened).
//!
//! The meshes, surfaces and Gmsh files have their own errors next to their parsers
//! (`MeshError`, `SurfaceError`, `MshError`).

/// Why a robot could not be built or stepped.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum SimError {
    /// The configuration is invalid.
    #[error("invalid configuration: {0}")]
    Config(String),
    /// The mesh cannot be used as a robot.
    #[error("unusable mesh: {0}")]
    Mesh(String),
    /// The scenery cannot hold the robot (for example its entry is too narrow).
    #[error("unusable scene: {0}")]
    Scene(String),
    /// The simulation diverged; the world keeps its last good state.
    #[error("simulation diverged at step {step}: {reason}")]
    Diverged {
        /// Control step at which it happened.
        step: u64,
        /// What was detected (a [`Divergence`], as text).
        reason: String,
    },
}

/// What made a sub-step fail. The world then restores the state it had before the control
/// step and reports [`SimError::Diverged`].
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum Divergence {
    /// A new position, velocity or constraint impulse is not a finite number.
    #[error("a position, velocity or tension became NaN")]
    NotFinite,
    /// A node moves faster than any real motion of the robot could (100 m/s).
    #[error("exploding energy: a node moves at {speed_m_s:.0} m/s")]
    Exploding {
        /// The fastest node's speed (m/s).
        speed_m_s: f64,
    },
    /// An element turned inside out.
    #[error("element {element} inverted (det F = {det:.3})")]
    Inverted {
        /// Element index (model order).
        element: usize,
        /// Determinant of its deformation gradient (not positive).
        det: f64,
    },
    /// faer could not analyse the system matrix's sparsity pattern (its own report).
    #[error("symbolic Cholesky failed: {0}")]
    Symbolic(String),
    /// The assembled system matrix has no Cholesky factor (faer's report).
    #[error("the system matrix is not positive definite ({0})")]
    NotPositiveDefinite(String),
}
