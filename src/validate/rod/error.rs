//! Why the rod reference refused an input or failed to solve: [`RodError`].
//!
//! Written out by hand (no derive crate) so the reference depends on nalgebra and std only.

use std::fmt;

/// Why a rod could not be built, solved or linearised.
#[derive(Clone, Debug, PartialEq)]
pub enum RodError {
    /// An input is not physical (a negative length, ν ≥ 0.5, a tendon span outside the rod…).
    Input(String),
    /// Newton's method did not reach equilibrium, even with the smallest load step.
    NotConverged(String),
    /// The tangent stiffness at the equilibrium is not positive definite (buckled or
    /// standing above its buckling load), so it has no real vibration modes.
    Unstable(String),
}

impl fmt::Display for RodError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RodError::Input(why) => write!(f, "non-physical rod input: {why}"),
            RodError::NotConverged(why) => write!(f, "Newton did not converge: {why}"),
            RodError::Unstable(why) => write!(f, "unstable equilibrium: {why}"),
        }
    }
}

impl std::error::Error for RodError {}

/// `Ok` when `value` is finite and within `[lo, hi]`, an [`RodError::Input`] naming it otherwise.
pub(super) fn check_range(name: &str, value: f64, lo: f64, hi: f64) -> Result<(), RodError> {
    if value.is_finite() && value >= lo && value <= hi {
        Ok(())
    } else {
        Err(RodError::Input(format!(
            "{name} = {value} is outside [{lo}, {hi}]"
        )))
    }
}
