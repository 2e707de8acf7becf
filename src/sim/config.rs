//! Validated simulation settings, with the physical defaults endonav documents.
//!
//! Material: the paper gives Young's modulus "1000" in SOFA scene units; this group's SOFA
//! scenes use millimetres, kilograms and seconds, in which a pressure unit is 1 kPa, so the
//! paper's figure reads as E = 1 MPa: a soft medical silicone. Poisson ratio 0.45 as in the
//! paper, density 1100 kg/m³ (silicone elastomers are 1050–1200). Damping is Rayleigh:
//! a small mass-proportional part (air drag) and a stiffness-proportional part (material
//! viscosity, about 3 % of critical at the hanging robot's first swing mode); it is physical,
//! not a stabiliser. The θ-method's θ = 0.65 keeps the integrator's own damping below it.

use super::error::SimError;
use serde::{Deserialize, Serialize};

/// Material of the robot body.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Material {
    /// Young's modulus (Pa).
    pub young_modulus_pa: f64,
    /// Poisson ratio.
    pub poisson_ratio: f64,
    /// Density (kg/m³).
    pub density_kg_m3: f64,
    /// Rayleigh damping, mass-proportional coefficient α (1/s).
    pub rayleigh_mass_per_s: f64,
    /// Rayleigh damping, stiffness-proportional coefficient β_K (s).
    pub rayleigh_stiffness_s: f64,
}

impl Default for Material {
    fn default() -> Self {
        Self {
            young_modulus_pa: 1.0e6,
            poisson_ratio: 0.45,
            density_kg_m3: 1100.0,
            rayleigh_mass_per_s: 0.1,
            rayleigh_stiffness_s: 0.005,
        }
    }
}

/// Pose of the actuation box and the insertion limits (world frame, mm).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BoxPose {
    /// Centre of the box's exit face (mm). The world origin by default.
    pub exit_mm: [f64; 3],
    /// Insertion direction (unit after normalisation): the robot leaves the box along it.
    pub axis: [f64; 3],
    /// Direction of tendon 0 in the rest pose (projected perpendicular to `axis`).
    pub tendon0_dir: [f64; 3],
    /// Robot length outside the box at insertion 0 (mm).
    pub free_length_mm: f64,
    /// Limits of the insertion command (mm); positive pushes the robot out.
    pub insert_range_mm: [f64; 2],
    /// Length of the box along its axis, for drawing (mm).
    pub length_mm: f64,
    /// Width of the box, for drawing (mm).
    pub width_mm: f64,
}

impl Default for BoxPose {
    fn default() -> Self {
        Self {
            exit_mm: [0.0, 0.0, 0.0],
            axis: [0.0, 0.0, -1.0],
            tendon0_dir: [1.0, 0.0, 0.0],
            free_length_mm: 120.0,
            insert_range_mm: [0.0, 80.0],
            length_mm: 60.0,
            width_mm: 30.0,
        }
    }
}

/// The softest Young's modulus a world accepts (Pa): the integrator's energy behaviour is
/// checked from 100 kPa to 10 MPa (`endonav validate`). At 100 kPa the hanging robot
/// stretches by about 2 % at the clamp (ρ g L / E with L = 0.2 m); the paper's literal
/// "1000" read in pascals would stretch it by more than 200 %, beyond what a small-strain
/// material law means.
pub const SOFTEST_YOUNG_MODULUS_PA: f64 = 1e5;

/// Everything that defines a simulated robot besides its mesh.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct WorldConfig {
    /// Body material.
    pub material: Material,
    /// Gravity along -z (m/s²); 0 switches it off.
    pub gravity_m_s2: f64,
    /// Simulated time of one control step (s).
    pub control_dt_s: f64,
    /// Integrator sub-steps per control step.
    pub substeps: usize,
    /// Implicitness θ of the θ-method in [0.5, 1]: 1 is backward Euler (robust, strongly
    /// dissipative), lower values damp less (see `world`).
    pub theta: f64,
    /// Whether the cells' stress (geometric) stiffness and the turn of the taut cables'
    /// forces are implicit in the step (the full tangent), rather than explicit with the
    /// rotations frozen at the step's start (SOFA's linearly implicit step, the default).
    /// Off by default until the policies are retrained on it (see `world`). Left out of the
    /// serialized configuration when off, so run folders from before it keep matching.
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub implicit_stress: bool,

    /// Tendon distance from the axis (mm).
    pub tendon_offset_mm: f64,
    /// Limit of each tendon's accumulated value (mm): values are clamped to [-limit, limit].
    pub tendon_limit_mm: f64,
    /// Fastest tendon change per control step (mm); commands beyond it are approached over
    /// several steps, as a motor would.
    pub tendon_rate_mm_per_step: f64,
    /// Fastest insertion change per control step (mm).
    pub insert_rate_mm_per_step: f64,
    /// Actuation box and insertion.
    #[serde(rename = "box")]
    pub box_pose: BoxPose,
    /// Contact with rigid scenery (used once a world has an obstacle).
    pub contact: ContactConfig,
}

/// How the robot's surface touches rigid scenery (see `world`'s contact notes).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ContactConfig {
    /// Coulomb friction coefficient (0.1 in the authors' SOFA scene).
    pub friction: f64,
    /// Surface nodes whose predicted clearance is below this become contact candidates (mm).
    /// Nodes that still end a step beyond the wall are added and the step re-solved, so this
    /// only trades work between the two.
    pub margin_mm: f64,
    /// Tangential speed below which friction is a stiff viscous stick (mm/s): a node held
    /// below the friction bound creeps at most at this speed times load / bound.
    pub stick_speed_mm_s: f64,
    /// Constraint re-solves per sub-step after the first, for nodes that still end beyond
    /// the wall. A sub-step that needs more is reported unsure (`ContactUnsure`).
    // This and the next are left out of the serialized configuration at their defaults, so
    // the reach caches fingerprinted on it (and the run folders) from before they existed
    // keep matching.
    #[serde(skip_serializing_if = "is_default_rounds")]
    pub max_rounds: usize,
    /// Penetration the solve vouches for (mm): a node that ends a sub-step deeper beyond the
    /// wall triggers a re-solve, and past the round cap the sub-step is reported unsure.
    /// The solver achieves 0.004 mm pressing into a floor at the fastest insertion.
    #[serde(skip_serializing_if = "is_default_bound")]
    pub penetration_bound_mm: f64,
}

/// Default of `ContactConfig::max_rounds`.
pub const MAX_CONTACT_ROUNDS: usize = 3;
/// Default of `ContactConfig::penetration_bound_mm` (mm).
pub const PENETRATION_BOUND_MM: f64 = 0.05;

fn is_default_rounds(v: &usize) -> bool {
    *v == MAX_CONTACT_ROUNDS
}

fn is_default_bound(v: &f64) -> bool {
    *v == PENETRATION_BOUND_MM
}

impl Default for ContactConfig {
    fn default() -> Self {
        Self {
            friction: 0.1,
            margin_mm: 1.0,
            stick_speed_mm_s: 0.05,
            max_rounds: MAX_CONTACT_ROUNDS,
            penetration_bound_mm: PENETRATION_BOUND_MM,
        }
    }
}

impl Default for WorldConfig {
    fn default() -> Self {
        Self {
            material: Material::default(),
            gravity_m_s2: 9.81,
            control_dt_s: 1.0 / 30.0,
            substeps: 1,
            theta: 0.65,
            implicit_stress: false,

            tendon_offset_mm: 4.5,
            tendon_limit_mm: 7.0,
            tendon_rate_mm_per_step: 1.0,
            insert_rate_mm_per_step: 5.0,
            box_pose: BoxPose::default(),
            contact: ContactConfig::default(),
        }
    }
}

impl WorldConfig {
    /// Checks every value; the error ([`SimError::Config`]) names the first bad one.
    pub fn validate(&self) -> Result<(), SimError> {
        self.check_ranges()?;
        if !(1..=64).contains(&self.substeps) {
            return Err(SimError::Config(format!(
                "substeps = {} is outside 1..=64",
                self.substeps
            )));
        }
        self.box_pose.validate()
    }

    /// Every number within its plausible range.
    fn check_ranges(&self) -> Result<(), SimError> {
        let m = &self.material;
        let c = &self.contact;
        // Plausibility bounds, each in its setting's own unit: the 1e3s are limits, not
        // unit conversions.
        let checks: [(&str, f64, f64, f64); 17] = [
            ("contact.friction", c.friction, 0.0, 10.0),
            ("contact.margin_mm", c.margin_mm, 0.0, 100.0),
            ("contact.stick_speed_mm_s", c.stick_speed_mm_s, 1e-6, 1e3),
            ("contact.max_rounds", c.max_rounds as f64, 0.0, 100.0),
            (
                "contact.penetration_bound_mm",
                c.penetration_bound_mm,
                1e-6,
                10.0,
            ),
            (
                "material.young_modulus_pa",
                m.young_modulus_pa,
                SOFTEST_YOUNG_MODULUS_PA,
                1e12,
            ),
            ("material.poisson_ratio", m.poisson_ratio, 0.0, 0.4999),
            ("material.density_kg_m3", m.density_kg_m3, 1.0, 1e5),
            (
                "material.rayleigh_mass_per_s",
                m.rayleigh_mass_per_s,
                0.0,
                1e3,
            ),
            (
                "material.rayleigh_stiffness_s",
                m.rayleigh_stiffness_s,
                0.0,
                1.0,
            ),
            ("gravity_m_s2", self.gravity_m_s2, -1e3, 1e3),
            ("control_dt_s", self.control_dt_s, 1e-5, 1.0),
            ("theta", self.theta, 0.5, 1.0),
            ("tendon_offset_mm", self.tendon_offset_mm, 0.0, 1e3),
            ("tendon_limit_mm", self.tendon_limit_mm, 0.0, 1e3),
            (
                "tendon_rate_mm_per_step",
                self.tendon_rate_mm_per_step,
                1e-6,
                1e3,
            ),
            (
                "insert_rate_mm_per_step",
                self.insert_rate_mm_per_step,
                0.0,
                1e4,
            ),
        ];
        if m.young_modulus_pa < SOFTEST_YOUNG_MODULUS_PA {
            return Err(SimError::Config(format!(
                "material.young_modulus_pa = {} Pa is softer than {SOFTEST_YOUNG_MODULUS_PA} Pa, \
                 the softest material the integrator is checked for (the paper's literal \
                 1000 would stretch the hanging robot by more than 200 %)",
                m.young_modulus_pa
            )));
        }
        for (name, v, lo, hi) in checks {
            if !(v.is_finite() && v >= lo && v <= hi) {
                return Err(SimError::Config(format!(
                    "{name} = {v} is outside [{lo}, {hi}]"
                )));
            }
        }
        Ok(())
    }
}

impl BoxPose {
    /// A usable axis, tendon direction and insertion range.
    fn validate(&self) -> Result<(), SimError> {
        let b = self;
        let norm = |v: [f64; 3]| v.iter().map(|c| c * c).sum::<f64>().sqrt();
        if !b
            .axis
            .iter()
            .chain(&b.exit_mm)
            .chain(&b.tendon0_dir)
            .all(|c| c.is_finite())
            || norm(b.axis) < 1e-9
        {
            return Err(SimError::Config(
                "box.axis must be a non-zero vector and box.exit_mm finite".into(),
            ));
        }
        let a = b.axis.map(|c| c / norm(b.axis));
        let along: f64 = a.iter().zip(&b.tendon0_dir).map(|(x, y)| x * y).sum();
        let perp = [0, 1, 2].map(|i| b.tendon0_dir[i] - along * a[i]);
        if norm(perp) < 1e-6 {
            return Err(SimError::Config(
                "box.tendon0_dir must not be parallel to box.axis".into(),
            ));
        }
        let [lo, hi] = b.insert_range_mm;
        if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
            return Err(SimError::Config(format!(
                "box.insert_range_mm [{lo}, {hi}] must be finite with min <= max"
            )));
        }
        if !(b.free_length_mm.is_finite() && b.free_length_mm + lo > 0.0) {
            return Err(SimError::Config(format!(
                "box.free_length_mm + insert_range_mm[0] must be positive, got {}",
                b.free_length_mm + lo
            )));
        }
        Ok(())
    }
}
