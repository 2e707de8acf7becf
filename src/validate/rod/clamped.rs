//! The rod problem: a [`ClampedRod`] clamped at s = 0 with a free length L, gravity at an
//! angle to its clamp axis, an optional [`TendonSpan`], and its discretisation into
//! elements whose nodes fall on the tendon's ends.
//!
//! Everything is in the rod frame: the clamp sits at the origin, its axis (the tangent at
//! s = 0) is +x, and the bending plane is the x–y plane with the tendon on the +y side, so
//! pulling it bends the rod toward +y (positive section angles).

use super::error::{RodError, check_range};
use super::section::RodSection;
use crate::util::units::mm_to_m;
use nalgebra::Vector2;

/// Length of the default robot's tendon section (mm), as `sim::generate` builds it.
pub const ENDONAV_TENDON_SECTION_MM: f64 = 68.0;
/// Length of the default robot's front end, past the tendon anchors (mm).
pub const ENDONAV_FRONT_MM: f64 = 19.0;

/// The sub-span [s_a, s_b] of the centre line that a tendon runs along at offset r (m).
/// The tendon is anchored at s_b; its path between s_a and s_b is what the command shortens.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TendonSpan {
    /// Arc length of the tendon's proximal end s_a (m).
    pub start_m: f64,
    /// Arc length of its anchor s_b (m).
    pub end_m: f64,
}

impl TendonSpan {
    /// The FEM robot's span for a free length L: the tendon section is the 68 mm ending 19 mm
    /// before the tip, so s_a = L − 87 mm and s_b = L − 19 mm.
    pub fn endonav(free_length_m: f64) -> Self {
        let front = mm_to_m(ENDONAV_FRONT_MM);
        let tendon = mm_to_m(ENDONAV_TENDON_SECTION_MM);
        Self {
            start_m: free_length_m - front - tendon,
            end_m: free_length_m - front,
        }
    }
}

/// A planar rod clamped at s = 0.
#[derive(Clone, Debug, PartialEq)]
pub struct ClampedRod {
    /// Its cross-section, the same along the whole length.
    pub section: RodSection,
    /// Free length L (m).
    pub length_m: f64,
    /// About how many elements: each of the stretches [0, s_a], [s_a, s_b], [s_b, L] gets its
    /// share, rounded, at least one, so that the tendon's ends are nodes.
    pub elements: usize,
    /// Gravitational acceleration g (m/s²), 0 for none.
    pub gravity_m_s2: f64,
    /// Angle α from the clamp axis to gravity (rad): 0 hangs straight down, π/2 is a
    /// horizontal cantilever sagging toward −y (away from the tendon), −π/2 sags toward the
    /// tendon, π stands upright.
    pub angle_to_gravity_rad: f64,
    /// The tendon, if there is one.
    pub tendon: Option<TendonSpan>,
}

/// The rod cut into elements: node arc lengths, element rest lengths, and which elements the
/// tendon runs along.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct Mesh {
    pub arc_length: Vec<f64>,
    pub element_length: Vec<f64>,
    pub tendon_element: Vec<bool>,
}

impl Mesh {
    /// Number of elements.
    pub fn elements(&self) -> usize {
        self.element_length.len()
    }

    /// Number of unknowns: (x, y, θ) of every node but the clamped one.
    pub fn dofs(&self) -> usize {
        3 * self.elements()
    }

    /// Global index of local DOF `k` (0..6) of element `e`, `None` at the clamp.
    pub fn global_dof(&self, e: usize, k: usize) -> Option<usize> {
        let node = e + k / 3;
        (node > 0).then(|| 3 * (node - 1) + k % 3)
    }

    /// Rest length of the tendon path ℓ₀ = s_b − s_a (m).
    pub fn tendon_rest_length(&self) -> f64 {
        let spans = self.element_length.iter().zip(&self.tendon_element);
        spans.filter(|(_, t)| **t).map(|(h, _)| h).sum()
    }
}

impl ClampedRod {
    /// A rod of length `length_m` in about `elements` elements, without gravity or tendon.
    pub fn new(section: RodSection, length_m: f64, elements: usize) -> Self {
        Self {
            section,
            length_m,
            elements,
            gravity_m_s2: 0.0,
            angle_to_gravity_rad: 0.0,
            tendon: None,
        }
    }

    /// The same rod under gravity `g_m_s2` at `angle_to_gravity_rad` from its clamp axis.
    pub fn with_gravity(mut self, g_m_s2: f64, angle_to_gravity_rad: f64) -> Self {
        self.gravity_m_s2 = g_m_s2;
        self.angle_to_gravity_rad = angle_to_gravity_rad;
        self
    }

    /// The same rod with a tendon along `span`.
    pub fn with_tendon(mut self, span: TendonSpan) -> Self {
        self.tendon = Some(span);
        self
    }

    /// Gravity's acceleration in the rod frame (m/s²).
    pub fn gravity_vector(&self) -> Vector2<f64> {
        let a = self.angle_to_gravity_rad;
        Vector2::new(a.cos(), -a.sin()) * self.gravity_m_s2
    }

    /// Checks the inputs and cuts the rod into elements.
    pub(super) fn mesh(&self) -> Result<Mesh, RodError> {
        self.section.validate()?;
        check_range("length_m", self.length_m, f64::MIN_POSITIVE, f64::MAX)?;
        check_range("elements", self.elements as f64, 1.0, 20_000.0)?;
        check_range("gravity_m_s2", self.gravity_m_s2, -1e6, 1e6)?;
        check_range(
            "angle_to_gravity_rad",
            self.angle_to_gravity_rad,
            -10.0,
            10.0,
        )?;
        let mut breaks = vec![0.0];
        if let Some(span) = self.tendon {
            self.check_tendon(&span)?;
            breaks.extend([span.start_m, span.end_m]);
        }
        breaks.push(self.length_m);
        let mut mesh = Mesh {
            arc_length: vec![0.0],
            element_length: Vec::new(),
            tendon_element: Vec::new(),
        };
        for (k, pair) in breaks.windows(2).enumerate() {
            self.cut_stretch(pair[0], pair[1], self.tendon.is_some() && k == 1, &mut mesh);
        }
        Ok(mesh)
    }

    fn check_tendon(&self, span: &TendonSpan) -> Result<(), RodError> {
        check_range("tendon start_m", span.start_m, 0.0, self.length_m)?;
        check_range("tendon end_m", span.end_m, span.start_m, self.length_m)?;
        if span.end_m <= span.start_m || self.section.tendon_offset_m <= 0.0 {
            return Err(RodError::Input(format!(
                "a tendon needs s_a < s_b and r > 0 (s_a = {} m, s_b = {} m, r = {} m)",
                span.start_m, span.end_m, self.section.tendon_offset_m
            )));
        }
        Ok(())
    }

    /// Appends equal elements over [from, to] (nothing for an empty stretch).
    fn cut_stretch(&self, from: f64, to: f64, tendon: bool, mesh: &mut Mesh) {
        let length = to - from;
        if length <= 0.0 {
            return;
        }
        let share = self.elements as f64 * length / self.length_m;
        let n = (share.round() as usize).max(1);
        for i in 1..=n {
            let s = if i == n {
                to
            } else {
                from + length * i as f64 / n as f64
            };
            mesh.element_length
                .push(s - mesh.arc_length.last().unwrap());
            mesh.arc_length.push(s);
            mesh.tendon_element.push(tendon);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::config::Material;

    fn section() -> RodSection {
        RodSection::solid_circle(&Material::default(), 5.9e-3, 4.5e-3).unwrap()
    }

    #[test]
    fn the_tendon_ends_fall_on_nodes() {
        let rod = ClampedRod::new(section(), 0.12, 100).with_tendon(TendonSpan::endonav(0.12));
        let mesh = rod.mesh().unwrap();
        let s = &mesh.arc_length;
        for target in [0.033, 0.101, 0.12] {
            assert!(s.iter().any(|v| (v - target).abs() < 1e-15), "{target}");
        }
        assert!((mesh.tendon_rest_length() - 0.068).abs() < 1e-15);
        assert_eq!(mesh.elements(), 100);
    }

    #[test]
    fn a_tendon_outside_the_rod_is_refused() {
        let rod = ClampedRod::new(section(), 0.05, 10).with_tendon(TendonSpan::endonav(0.05));
        assert!(matches!(rod.mesh(), Err(RodError::Input(_))));
    }
}
