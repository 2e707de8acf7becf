//! The rod's cross-section: material, area, second moment, shear correction and tendon
//! offset, with the stiffnesses and inertias per unit length the rod needs (SI units).
//!
//! A solid circle gets the Timoshenko shear correction κ = 6(1+ν)/(7+6ν) (Cowper 1966); a
//! section given by its area and second moment (for instance measured from a user's
//! polygonal mesh) gets the same default, which is close for any compact, nearly round
//! section, and [`RodSection::with_shear_correction`] sets another.

use super::error::{RodError, check_range};
use crate::sim::config::Material;
use std::f64::consts::PI;

/// A homogeneous cross-section of the rod.
#[derive(Clone, Debug, PartialEq)]
pub struct RodSection {
    /// Young's modulus, Poisson ratio, density and Rayleigh damping, as the FEM reads them.
    pub material: Material,
    /// Area A (m²).
    pub area_m2: f64,
    /// Second moment of area I about the bending axis (m⁴).
    pub second_moment_m4: f64,
    /// Shear correction factor κ of the Timoshenko shear stiffness κ G A.
    pub shear_correction: f64,
    /// Distance r of the tendon from the centre line, in the bending plane (m).
    pub tendon_offset_m: f64,
}

/// Cowper's shear correction of a solid circle, κ = 6(1+ν)/(7+6ν).
pub fn solid_circle_shear_correction(poisson_ratio: f64) -> f64 {
    6.0 * (1.0 + poisson_ratio) / (7.0 + 6.0 * poisson_ratio)
}

impl RodSection {
    /// A solid circle of `radius_m`: A = πR², I = πR⁴/4, κ = 6(1+ν)/(7+6ν).
    pub fn solid_circle(
        material: &Material,
        radius_m: f64,
        tendon_offset_m: f64,
    ) -> Result<Self, RodError> {
        check_range("radius_m", radius_m, f64::MIN_POSITIVE, f64::MAX)?;
        let area = PI * radius_m * radius_m;
        Self::from_area_inertia(
            material,
            area,
            area * radius_m * radius_m / 4.0,
            tendon_offset_m,
        )
    }

    /// A section given by its area A (m²) and second moment I (m⁴), with the solid circle's
    /// shear correction.
    pub fn from_area_inertia(
        material: &Material,
        area_m2: f64,
        second_moment_m4: f64,
        tendon_offset_m: f64,
    ) -> Result<Self, RodError> {
        let section = Self {
            material: material.clone(),
            area_m2,
            second_moment_m4,
            shear_correction: solid_circle_shear_correction(material.poisson_ratio),
            tendon_offset_m,
        };
        section.validate()?;
        Ok(section)
    }

    /// The same section with shear correction `kappa` (0 < κ ≤ 1).
    pub fn with_shear_correction(mut self, kappa: f64) -> Result<Self, RodError> {
        self.shear_correction = kappa;
        self.validate()?;
        Ok(self)
    }

    /// Checks that every number is physical.
    pub fn validate(&self) -> Result<(), RodError> {
        let m = &self.material;
        check_range(
            "young_modulus_pa",
            m.young_modulus_pa,
            f64::MIN_POSITIVE,
            f64::MAX,
        )?;
        // ν = 0.5 would make the shear modulus E/3 still finite, but the FEM refuses it too.
        check_range("poisson_ratio", m.poisson_ratio, -0.999, 0.4999)?;
        check_range(
            "density_kg_m3",
            m.density_kg_m3,
            f64::MIN_POSITIVE,
            f64::MAX,
        )?;
        check_range("area_m2", self.area_m2, f64::MIN_POSITIVE, f64::MAX)?;
        check_range(
            "second_moment_m4",
            self.second_moment_m4,
            f64::MIN_POSITIVE,
            f64::MAX,
        )?;
        check_range(
            "shear_correction",
            self.shear_correction,
            f64::MIN_POSITIVE,
            1.0,
        )?;
        check_range("tendon_offset_m", self.tendon_offset_m, 0.0, f64::MAX)
    }

    /// Shear modulus G = E / (2(1+ν)) (Pa).
    pub fn shear_modulus_pa(&self) -> f64 {
        self.material.young_modulus_pa / (2.0 * (1.0 + self.material.poisson_ratio))
    }

    /// Axial stiffness E A (N).
    pub fn axial_stiffness_n(&self) -> f64 {
        self.material.young_modulus_pa * self.area_m2
    }

    /// Shear stiffness κ G A (N).
    pub fn shear_stiffness_n(&self) -> f64 {
        self.shear_correction * self.shear_modulus_pa() * self.area_m2
    }

    /// Bending stiffness E I (N m²).
    pub fn bending_stiffness_n_m2(&self) -> f64 {
        self.material.young_modulus_pa * self.second_moment_m4
    }

    /// Mass per unit length ρ A (kg/m).
    pub fn mass_per_length_kg_m(&self) -> f64 {
        self.material.density_kg_m3 * self.area_m2
    }

    /// Rotary inertia per unit length ρ I (kg m).
    pub fn rotary_inertia_per_length_kg_m(&self) -> f64 {
        self.material.density_kg_m3 * self.second_moment_m4
    }

    /// The rod reference's tendon bending angle for a pure tendon load (no gravity):
    /// θ = Δ / (r + I/(A r)) for a tendon path shortened by `shortening_m` (rad).
    pub fn tendon_bending_closed_form_rad(&self, shortening_m: f64) -> f64 {
        let r = self.tendon_offset_m;
        shortening_m.max(0.0) / (r + self.second_moment_m4 / (self.area_m2 * r))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_solid_circle_has_the_textbook_properties() {
        let s = RodSection::solid_circle(&Material::default(), 5.9e-3, 4.5e-3).unwrap();
        assert!((s.second_moment_m4 / s.area_m2 - 5.9e-3_f64.powi(2) / 4.0).abs() < 1e-18);
        // Cowper's κ for ν = 0.3 is 0.886; for ν = 0.45, 8.7/9.7.
        assert!((solid_circle_shear_correction(0.3) - 0.8864).abs() < 1e-4);
        assert!((s.shear_correction - 8.7 / 9.7).abs() < 1e-12);
        assert!((s.shear_modulus_pa() - 1e6 / 2.9).abs() < 1e-6);
    }

    #[test]
    fn non_physical_sections_are_refused() {
        let m = Material::default();
        assert!(RodSection::solid_circle(&m, -1.0, 0.0).is_err());
        assert!(RodSection::from_area_inertia(&m, 1e-4, 0.0, 0.0).is_err());
        let bad_nu = Material {
            poisson_ratio: 0.5,
            ..m.clone()
        };
        assert!(RodSection::solid_circle(&bad_nu, 1e-3, 0.0).is_err());
        let s = RodSection::solid_circle(&m, 1e-3, 0.0).unwrap();
        assert!(s.with_shear_correction(1.5).is_err());
    }
}
