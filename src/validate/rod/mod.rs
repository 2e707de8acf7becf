//! A planar geometrically exact rod (Reissner's, or the planar Cosserat rod): extension,
//! shear and bending at large rotations, with its own solver. It is the reference the
//! FEM robot is checked against and uses none of the FEM's code.
//!
//! - [`RodSection`]: E, ν, ρ (a [`Material`](crate::sim::config::Material)), A, I, the shear
//!   correction κ and the tendon offset r; from a solid circle or from a measured A and I.
//! - [`ClampedRod`]: clamped at s = 0, free length L, gravity at an angle to the clamp axis,
//!   an optional [`TendonSpan`] [s_a, s_b], discretised into about N elements.
//! - [`ClampedRod::solve_statics`]: the equilibrium under gravity and a tendon shortened by
//!   Δ (displacement control, pull only), by Newton with load stepping: a
//!   [`StaticSolution`] with centre line, section angles, tip and tension.
//! - [`ClampedRod::modes`]: the linearised modes about an equilibrium, K_t φ = ω² M φ with
//!   the geometric (gravity and tension) stiffness and translational and rotary inertia,
//!   each flagged bending or axial; [`rayleigh_damping_ratio`] and [`decay_per_period`]
//!   turn Rayleigh damping into a mode's amplitude ratio per period, with β_K on the whole
//!   tangent or, as the FEM applies it, on the material stiffness only
//!   ([`DampedStiffness`]).
//! - [`robot`]: the default endonav robot's figures.
//!
//! # Discretisation
//!
//! Linear two-node elements with (x, y, θ) at every node and one-point (midpoint) strains
//! (Simo and Vu-Quoc 1986), which do not lock in shear. The elastic energy of an element
//! of rest length h is h/2 (EA ε² + κGA γ² + EI κ²). A uniform-strain state (a circular arc,
//! stretched and sheared uniformly) is represented exactly at any element count, and the
//! tendon's path over an element is the offset curve of that state, of length
//! h √((1 + ε − rκ)² + γ²). So a pure tendon load (no gravity) gives exactly
//! θ = Δ / (r + I/(A r)) at every N, and otherwise the error falls as 1/N² (the tests show
//! both). N = 200 puts statics and the lowest modes within 1e-4 of the converged values.
//!
//! # Units and frame
//!
//! SI throughout (m, kg, s, N, Pa, rad, Hz). The rod frame has the clamp at the origin, its
//! axis along +x and the tendon on the +y side of the bending plane; gravity lies in that
//! plane at an angle α from the clamp axis (see [`ClampedRod::angle_to_gravity_rad`]).

mod assembly;
mod clamped;
mod error;
mod kinematics;
mod linsolve;
mod modes;
pub mod robot;
mod section;
mod statics;

pub use clamped::{ClampedRod, ENDONAV_FRONT_MM, ENDONAV_TENDON_SECTION_MM, TendonSpan};
pub use error::RodError;
pub use modes::{DampedStiffness, Mode, ModeKind, decay_per_period, rayleigh_damping_ratio};
pub use robot::{EndonavFigures, endonav_figures};
pub use section::{RodSection, solid_circle_shear_correction};
pub use statics::StaticSolution;
