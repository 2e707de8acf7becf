//! The default endonav robot as a rod, and the reference figures the FEM is checked
//! against: [`endonav_figures`].
//!
//! The robot is Ø11.8 mm and solid, with the simulator's default material (E = 1 MPa,
//! ν = 0.45, ρ = 1100 kg/m³, Rayleigh α = 0.1 /s, β_K = 0.005 s), tendon offset r = 4.5 mm
//! and gravity 9.81 m/s² (`WorldConfig::default()`), and a tendon along the 68 mm that end
//! 19 mm before the tip.

use super::{ClampedRod, DampedStiffness, ModeKind, RodError, RodSection, TendonSpan};
use crate::sim::config::WorldConfig;
use crate::util::units::{m_to_mm, mm_to_m};
use std::f64::consts::FRAC_PI_2;
use std::fmt;

/// Outer diameter of the default robot (mm), as `sim::generate` builds it.
pub const ENDONAV_DIAMETER_MM: f64 = 11.8;

/// The default robot's cross-section.
pub fn endonav_section() -> Result<RodSection, RodError> {
    let config = WorldConfig::default();
    RodSection::solid_circle(
        &config.material,
        mm_to_m(ENDONAV_DIAMETER_MM) / 2.0,
        mm_to_m(config.tendon_offset_mm),
    )
}

/// The default robot hanging straight down with free length `free_length_m`, its tendon in
/// place, in about `elements` elements.
pub fn endonav_hanging_rod(free_length_m: f64, elements: usize) -> Result<ClampedRod, RodError> {
    let rod = ClampedRod::new(endonav_section()?, free_length_m, elements);
    let gravity = WorldConfig::default().gravity_m_s2;
    Ok(rod
        .with_gravity(gravity, 0.0)
        .with_tendon(TendonSpan::endonav(free_length_m)))
}

/// The hanging robot's lowest modes at one free length.
#[derive(Clone, Debug, PartialEq)]
pub struct HangingFigures {
    /// Free length L (m).
    pub free_length_m: f64,
    /// The two lowest bending frequencies, hanging under gravity, tendons slack (Hz).
    pub bending_hz: Vec<f64>,
    /// The same without gravity (Hz).
    pub without_gravity_hz: Vec<f64>,
    /// The first bending mode's amplitude ratio per period under the default damping, with
    /// β_K on the whole tangent stiffness (ζ = α/(2ω) + β_K ω/2).
    pub first_mode_decay_tangent: Option<f64>,
    /// The same with β_K on the material stiffness only, as the FEM damps.
    pub first_mode_decay_material: Option<f64>,
    /// The first bending mode's share of material (not gravity) stiffness.
    pub first_mode_material_fraction: f64,
    /// The lowest axial frequency, hanging (Hz).
    pub first_axial_hz: f64,
}

/// The tendon's bending at one shortening, free length 120 mm.
#[derive(Clone, Debug, PartialEq)]
pub struct TendonFigures {
    /// Δ (m).
    pub shortening_m: f64,
    /// Tip angle without gravity (rad).
    pub tip_angle_rad: f64,
    /// θ = Δ/(r + I/(A r)) (rad).
    pub closed_form_rad: f64,
    /// Tension without gravity (N).
    pub tension_n: f64,
    /// Tip angle hanging under gravity (rad).
    pub hanging_tip_angle_rad: f64,
    /// Tension hanging under gravity (N).
    pub hanging_tension_n: f64,
}

/// The reference figures of the default robot.
#[derive(Clone, Debug, PartialEq)]
pub struct EndonavFigures {
    /// Elements used (about).
    pub elements: usize,
    /// Hanging modes at free lengths 120 and 200 mm.
    pub hanging: Vec<HangingFigures>,
    /// Sag (downward tip deflection) of the 87 mm horizontal cantilever under gravity (m).
    pub cantilever_sag_m: f64,
    /// Its Euler–Bernoulli small-deflection value q L⁴/(8 E I) (m).
    pub cantilever_euler_bernoulli_m: f64,
    /// Euler–Bernoulli plus Timoshenko shear, + q L²/(2 κ G A) (m).
    pub cantilever_timoshenko_m: f64,
    /// Tendon bending at Δ = 0.5, 1, …, 7 mm, free length 120 mm.
    pub tendon: Vec<TendonFigures>,
}

/// Computes the figures with about `elements` elements per rod (200 is converged to 1e-4).
pub fn endonav_figures(elements: usize) -> Result<EndonavFigures, RodError> {
    let hanging = [120.0, 200.0]
        .map(|mm| hanging_figures(mm_to_m(mm), elements))
        .into_iter()
        .collect::<Result<_, _>>()?;
    let (sag, eb, timoshenko) = cantilever(elements)?;
    let shortenings_mm = [0.5, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0];
    let tendon = shortenings_mm
        .iter()
        .map(|mm| tendon_figures(mm_to_m(*mm), elements))
        .collect::<Result<_, _>>()?;
    Ok(EndonavFigures {
        elements,
        hanging,
        cantilever_sag_m: sag,
        cantilever_euler_bernoulli_m: eb,
        cantilever_timoshenko_m: timoshenko,
        tendon,
    })
}

fn hanging_figures(free_length_m: f64, elements: usize) -> Result<HangingFigures, RodError> {
    // Tendons slack: the bare rod.
    let rod = ClampedRod::new(endonav_section()?, free_length_m, elements)
        .with_gravity(WorldConfig::default().gravity_m_s2, 0.0);
    let modes = rod.modes(&rod.solve_statics(0.0)?)?;
    let bending: Vec<_> = modes
        .iter()
        .filter(|m| m.kind == ModeKind::Bending)
        .collect();
    let first_axial = modes.iter().find(|m| m.kind == ModeKind::Axial);
    let free = rod.clone().with_gravity(0.0, 0.0);
    let (first, material) = (bending[0], &rod.section.material);
    Ok(HangingFigures {
        free_length_m,
        bending_hz: bending.iter().take(2).map(|m| m.frequency_hz).collect(),
        without_gravity_hz: free.bending_frequencies_hz(&free.solve_statics(0.0)?, 2)?,
        first_mode_decay_tangent: first.decay_per_period(material, DampedStiffness::Tangent),
        first_mode_decay_material: first.decay_per_period(material, DampedStiffness::Material),
        first_mode_material_fraction: first.material_fraction,
        first_axial_hz: first_axial.map_or(f64::NAN, |m| m.frequency_hz),
    })
}

/// (sag, Euler–Bernoulli, Euler–Bernoulli + shear) of the 87 mm horizontal cantilever.
fn cantilever(elements: usize) -> Result<(f64, f64, f64), RodError> {
    let length = mm_to_m(ENDONAV_TENDON_SECTION_MM_PLUS_FRONT);
    let section = endonav_section()?;
    let g = WorldConfig::default().gravity_m_s2;
    let rod = ClampedRod::new(section.clone(), length, elements).with_gravity(g, FRAC_PI_2);
    let sag = -rod.solve_statics(0.0)?.tip_m().y;
    let q = section.mass_per_length_kg_m() * g;
    let eb = q * length.powi(4) / (8.0 * section.bending_stiffness_n_m2());
    Ok((
        sag,
        eb,
        eb + q * length * length / (2.0 * section.shear_stiffness_n()),
    ))
}

/// The cantilever of the FEM's locking check: the tendon section and the front end.
const ENDONAV_TENDON_SECTION_MM_PLUS_FRONT: f64 =
    super::ENDONAV_TENDON_SECTION_MM + super::ENDONAV_FRONT_MM;

fn tendon_figures(shortening_m: f64, elements: usize) -> Result<TendonFigures, RodError> {
    let hanging = endonav_hanging_rod(mm_to_m(120.0), elements)?;
    let weightless = hanging.clone().with_gravity(0.0, 0.0);
    let (free, heavy) = (
        weightless.solve_statics(shortening_m)?,
        hanging.solve_statics(shortening_m)?,
    );
    Ok(TendonFigures {
        shortening_m,
        tip_angle_rad: free.tip_angle_rad(),
        closed_form_rad: hanging.section.tendon_bending_closed_form_rad(shortening_m),
        tension_n: free.tension_n,
        hanging_tip_angle_rad: heavy.tip_angle_rad(),
        hanging_tension_n: heavy.tension_n,
    })
}

impl fmt::Display for EndonavFigures {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "default endonav robot as a rod ({} elements)",
            self.elements
        )?;
        for h in &self.hanging {
            let tangent = h.first_mode_decay_tangent.unwrap_or(f64::NAN);
            let material = h.first_mode_decay_material.unwrap_or(f64::NAN);
            writeln!(
                f,
                "hanging L = {:.0} mm: bending {:.4}, {:.4} Hz (no gravity {:.4}, {:.4} Hz); \
                 first axial {:.2} Hz; mode 1 amplitude per period ×{tangent:.3} (β_K on K_t), \
                 ×{material:.3} (β_K on material stiffness, {:.0} % of K_t)",
                m_to_mm(h.free_length_m),
                h.bending_hz[0],
                h.bending_hz[1],
                h.without_gravity_hz[0],
                h.without_gravity_hz[1],
                h.first_axial_hz,
                100.0 * h.first_mode_material_fraction,
            )?;
        }
        writeln!(
            f,
            "87 mm horizontal cantilever sag {:.3} mm (Euler–Bernoulli {:.3}, + shear {:.3})",
            m_to_mm(self.cantilever_sag_m),
            m_to_mm(self.cantilever_euler_bernoulli_m),
            m_to_mm(self.cantilever_timoshenko_m),
        )?;
        writeln!(
            f,
            "tendon, L = 120 mm: Δ (mm), tip angle (rad) no gravity / closed form / hanging, T (N) no gravity / hanging"
        )?;
        for t in &self.tendon {
            writeln!(
                f,
                "  {:.1}  {:.4} / {:.4} / {:.4}   {:.4} / {:.4}",
                m_to_mm(t.shortening_m),
                t.tip_angle_rad,
                t.closed_form_rad,
                t.hanging_tip_angle_rad,
                t.tension_n,
                t.hanging_tension_n,
            )?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::generate::RobotGeometry;
    use crate::validate::rod::{ENDONAV_FRONT_MM, ENDONAV_TENDON_SECTION_MM};

    #[test]
    fn the_constants_are_the_generated_robot_s() {
        let g = RobotGeometry::default();
        assert_eq!(
            (g.diameter_mm, g.tendon_mm, g.front_mm),
            (
                ENDONAV_DIAMETER_MM,
                ENDONAV_TENDON_SECTION_MM,
                ENDONAV_FRONT_MM
            )
        );
    }

    #[test]
    fn default_robot_figures() {
        // `cargo test --release --lib validate::rod::robot -- --nocapture` prints them.
        let figures = endonav_figures(200).unwrap();
        println!("{figures}");
        for t in &figures.tendon {
            assert!((t.tip_angle_rad / t.closed_form_rad - 1.0).abs() < 1e-9);
        }
        let h = &figures.hanging;
        assert!(h[0].bending_hz[0] > h[0].without_gravity_hz[0]);
        assert!(h[1].bending_hz[0] > h[1].without_gravity_hz[0]);
        let c = &figures;
        assert!(c.cantilever_sag_m > 0.9 * c.cantilever_timoshenko_m);
    }
}
