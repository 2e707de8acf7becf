//! Rigid scenery the robot can touch (the stomach wall), answered by parry3d: the signed
//! clearance of a point from the wall with the closest wall point and normal, and the
//! first wall hit of a ray from inside (the app's target picking).
//!
//! The surface's normals point out of the cavity (as [`super::stomach`] makes them and as
//! [`TriSurface::validate`] checks for closed files), so parry's pseudo-normal
//! inside test calls the cavity "inside". Queries work in millimetres, in f32 as parry
//! does: at these scales that resolves 1e-5 mm.
//!
//! [`World`](super::World) resolves contacts against an [`Obstacle`] inside its implicit
//! step and reports them as [`Contact`]s; the per-step pieces it uses (the cached clearance
//! probe, the constraint candidates and the lagged friction) are at the end of this file.

use super::config::ContactConfig;
use super::surface::{SurfaceError, TriSurface};
use crate::util::units::{m_to_mm, m3_to_mm, mm_to_m};
use nalgebra::{Matrix3, Vector3};
use parry3d::math::{Pose, Vector};
use parry3d::query::{PointQuery, Ray, RayCast, RayCullingMode};
use parry3d::shape::{TriMesh, TriMeshFlags};

/// Where a point is relative to the wall.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Clearance {
    /// Distance to the wall (mm): positive inside the cavity, negative beyond the wall.
    pub gap_mm: f64,
    /// Closest wall point (mm).
    pub wall_point_mm: [f64; 3],
    /// Unit wall normal at that point, pointing into the cavity (the direction a contact
    /// pushes the robot).
    pub inward_normal: [f64; 3],
}

/// One robot surface node held by the wall in the last step.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Contact {
    /// Node index (world node order).
    pub node: usize,
    /// Node position after the step (mm).
    pub point_mm: [f64; 3],
    /// Unit wall normal into the cavity: the direction the wall pushes.
    pub normal: [f64; 3],
    /// Normal force on the robot (N), the step's impulse over its duration.
    pub normal_force_n: f64,
    /// Friction force on the robot (N), tangential.
    pub friction_force_n: [f64; 3],
    /// Clearance after the step (mm): negative is penetration.
    pub gap_mm: f64,
}

/// Where one step's contact solve could not vouch for its result, counted over the step's
/// sub-steps (all zero for a step the solver resolved). A sub-step is unsure when its
/// constraint solve stopped at its round cap (`ContactConfig::max_rounds`) with a node still
/// beyond the wall, when a complementarity solve stopped at its pivot cap, or when it ended
/// with a node deeper beyond the wall than `ContactConfig::penetration_bound_mm`. The step
/// is still taken: these flag it, so that a caller can count, log or refuse it.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct ContactUnsure {
    /// Sub-steps with any of the conditions below.
    pub substeps: u32,
    /// Sub-steps whose re-solves stopped at the round cap with a node still beyond the wall
    /// (by more than the re-solve threshold).
    pub capped_rounds: u32,
    /// Complementarity solves (any round) that stopped at their pivot cap.
    pub lcp_capped: u32,
    /// Sub-steps that ended with a penetration above the bound.
    pub over_penetration: u32,
    /// Deepest penetration a sub-step left unresolved (mm): a node the solve left beyond
    /// the wall by more than the re-solve threshold; 0 when none.
    pub unresolved_mm: f64,
}

impl ContactUnsure {
    /// Whether anything was unsure.
    pub fn any(&self) -> bool {
        self.substeps > 0
    }

    /// Adds another count (a sub-step's, a step's, an episode's).
    pub fn add(&mut self, other: &Self) {
        self.substeps += other.substeps;
        self.capped_rounds += other.capped_rounds;
        self.lcp_capped += other.lcp_capped;
        self.over_penetration += other.over_penetration;
        self.unresolved_mm = self.unresolved_mm.max(other.unresolved_mm);
    }
}

/// The wall load of one step, for logs and displays.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct ContactSummary {
    /// Nodes pushed by the wall.
    pub count: usize,
    /// Sum of the normal forces (N).
    pub total_force_n: f64,
    /// Largest normal force on one node (N).
    pub max_force_n: f64,
    /// Deepest penetration after the step (mm), 0 when none: over the contacts and any
    /// node the solve left beyond the wall.
    pub max_penetration_mm: f64,
    /// What the step's contact solve could not vouch for.
    pub unsure: ContactUnsure,
}

impl ContactSummary {
    /// Sums a step's contacts, with its sub-steps' unsure counts.
    pub fn of(contacts: &[Contact], unsure: ContactUnsure) -> Self {
        Self {
            count: contacts.len(),
            total_force_n: contacts.iter().map(|c| c.normal_force_n).sum(),
            max_force_n: contacts
                .iter()
                .map(|c| c.normal_force_n)
                .fold(0.0, f64::max),
            max_penetration_mm: contacts
                .iter()
                .map(|c| -c.gap_mm)
                .fold(unsure.unresolved_mm, f64::max),
            unsure,
        }
    }
}

/// A rigid wall for contact and picking.
#[derive(Clone)]
pub struct Obstacle {
    surface: TriSurface,
    mesh: TriMesh,
}

impl std::fmt::Debug for Obstacle {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Obstacle")
            .field("vertices", &self.surface.vertices_mm.len())
            .field("triangles", &self.surface.triangles.len())
            .finish()
    }
}

fn vector(p: [f64; 3]) -> Vector {
    Vector::new(p[0] as f32, p[1] as f32, p[2] as f32)
}

fn array(v: Vector) -> [f64; 3] {
    [f64::from(v.x), f64::from(v.y), f64::from(v.z)]
}

impl Obstacle {
    /// A wall from a validated surface (closed, or open at its entries).
    pub fn new(surface: TriSurface) -> Result<Self, SurfaceError> {
        surface.validate()?;
        let vertices = surface.vertices_mm.iter().map(|p| vector(*p)).collect();
        let mesh = TriMesh::with_flags(vertices, surface.triangles.clone(), TriMeshFlags::ORIENTED)
            .map_err(|e| SurfaceError::Io(format!("contact mesh: {e:?}")))?;
        Ok(Self { surface, mesh })
    }

    /// The wall's triangles (for drawing and sampling).
    pub fn surface(&self) -> &TriSurface {
        &self.surface
    }

    /// Signed clearance of a point (mm) from the wall.
    pub fn clearance(&self, p_mm: [f64; 3]) -> Clearance {
        let p = vector(p_mm);
        let proj = self.mesh.project_point(&Pose::IDENTITY, p, false);
        let wall = array(proj.point);
        let d = [0, 1, 2].map(|k| wall[k] - p_mm[k]);
        let dist = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        let sign = if proj.is_inside { 1.0 } else { -1.0 };
        // Inside, the wall lies ahead along +d, so the push is -d; beyond it, +d.
        let toward = if dist > 1e-9 {
            d.map(|v| -sign * v / dist)
        } else {
            [0.0, 0.0, 0.0]
        };
        Clearance {
            gap_mm: sign * dist,
            wall_point_mm: wall,
            inward_normal: toward,
        }
    }

    /// The first wall point hit by a ray (mm) within `max_mm`, and its distance.
    pub fn first_hit(
        &self,
        origin_mm: [f64; 3],
        dir: [f64; 3],
        max_mm: f64,
    ) -> Option<([f64; 3], f64)> {
        cast(origin_mm, dir, |ray| {
            self.mesh
                .cast_ray(&Pose::IDENTITY, ray, max_mm as f32, false)
        })
    }

    /// The first wall point where a ray (mm) leaves the cavity within `max_mm`: the first
    /// wall seen from inside (faces whose outward normal points along the ray; walls the
    /// ray enters through are passed), and its distance. A pick from a camera outside the
    /// stomach lands on the far, inner side of the wall.
    pub fn first_exit(
        &self,
        origin_mm: [f64; 3],
        dir: [f64; 3],
        max_mm: f64,
    ) -> Option<([f64; 3], f64)> {
        cast(origin_mm, dir, |ray| {
            let culling = RayCullingMode::IgnoreFrontfaces;
            let hit =
                self.mesh
                    .cast_ray_with_culling(&Pose::IDENTITY, ray, max_mm as f32, culling)?;
            Some(hit.time_of_impact)
        })
    }
}

/// Casts a ray (mm; `dir` of any non-zero length) with `hit`, which returns the distance
/// along the unit ray; gives the point and the distance.
fn cast(
    origin_mm: [f64; 3],
    dir: [f64; 3],
    hit: impl FnOnce(&Ray) -> Option<f32>,
) -> Option<([f64; 3], f64)> {
    let len = (dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]).sqrt();
    if len < 1e-12 {
        return None;
    }
    let unit = dir.map(|v| v / len);
    let t = f64::from(hit(&Ray::new(vector(origin_mm), vector(unit)))?);
    Some(([0, 1, 2].map(|k| origin_mm[k] + t * unit[k]), t))
}

// ---- Per-step contact constraints, used by `World::step` (in SI units). ----

/// The last exact clearance query of a node: since clearance is 1-Lipschitz, it bounds the
/// clearance anywhere near, so most nodes skip the query.
#[derive(Clone, Copy, Debug)]
pub(crate) struct WallSample {
    pub(crate) at_m: Vector3<f64>,
    pub(crate) gap_m: f64,
}

impl WallSample {
    pub(crate) const UNKNOWN: Self = Self {
        at_m: Vector3::new(0.0, 0.0, 0.0),
        gap_m: f64::NEG_INFINITY,
    };
}

/// A contact constraint of one step: node `node` keeps g + nᵀ(x - p) ≥ 0.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Candidate {
    pub(crate) node: usize,
    pub(crate) p_m: Vector3<f64>,
    pub(crate) gap_m: f64,
    pub(crate) normal: Vector3<f64>,
}

/// Tangential friction damping C of one node (N·s/m), from the last step's contact.
#[derive(Clone, Copy, Debug)]
pub(crate) struct FrictionDamping {
    pub(crate) node: usize,
    pub(crate) normal: Vector3<f64>,
    pub(crate) damping: Matrix3<f64>,
}

/// Lagged regularised Coulomb friction: C = μ F_n / max(|v_t|, v_stick) (I - n nᵀ) at each
/// last-step contact of a node outside the box.
pub(crate) fn lagged_friction(
    contacts: &[Contact],
    v: &[Vector3<f64>],
    free: usize,
    config: &ContactConfig,
) -> Vec<FrictionDamping> {
    let stick_speed = mm_to_m(config.stick_speed_mm_s);
    contacts
        .iter()
        .filter(|c| c.node < free)
        .filter_map(|c| {
            let n = Vector3::from(c.normal);
            let v_t = v[c.node] - n * n.dot(&v[c.node]);
            let coef = config.friction * c.normal_force_n / v_t.norm().max(stick_speed);
            (coef > 0.0).then(|| FrictionDamping {
                node: c.node,
                normal: n,
                damping: (Matrix3::identity() - n * n.transpose()) * coef,
            })
        })
        .collect()
}

/// Exact clearance (mm) at `p` (m), from the node's sample when it was taken there (the
/// end-of-step check often just queried it), else queried and kept.
pub(crate) fn clearance_at(wall: &Obstacle, sample: &mut WallSample, p: Vector3<f64>) -> f64 {
    if sample.at_m != p {
        *sample = WallSample {
            at_m: p,
            gap_m: mm_to_m(wall.clearance(mm(&p)).gap_mm),
        };
    }
    m_to_mm(sample.gap_m)
}

/// A position (m) in mm.
pub(crate) fn mm(p: &Vector3<f64>) -> [f64; 3] {
    m3_to_mm((*p).into())
}

/// Node `node`'s clearance constraint, linearised at `p`, if its clearance there is below
/// `threshold` (m). The wall is queried only when the node's cached sample cannot rule that
/// out; 1 µm of slack covers parry's f32 arithmetic, so the cache never changes the outcome.
pub(crate) fn probe(
    wall: &Obstacle,
    sample: &mut WallSample,
    node: usize,
    p: Vector3<f64>,
    threshold: f64,
) -> Option<Candidate> {
    if sample.gap_m - (p - sample.at_m).norm() - 1e-6 >= threshold {
        return None;
    }
    let c = wall.clearance(mm(&p));
    *sample = WallSample {
        at_m: p,
        gap_m: mm_to_m(c.gap_mm),
    };
    (sample.gap_m < threshold).then(|| Candidate {
        node,
        p_m: p,
        gap_m: sample.gap_m,
        normal: Vector3::from(c.inward_normal),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::stomach::StomachShape;

    #[test]
    fn clearance_follows_the_stomach_field_and_rays_hit_the_wall() {
        let shape = StomachShape::default();
        let wall = Obstacle::new(shape.surface(4.0)).unwrap();
        for p in [
            [0.0, 0.0, -150.0],
            [4.0, 0.0, 10.0], // off the tube's axis, where every direction is closest
            [20.0, 0.0, -140.0],
            [40.0, 0.0, -140.0],
            [-30.0, 10.0, -200.0],
            [90.0, 30.0, -100.0],
        ] {
            let c = wall.clearance(p);
            // The field is a distance up to the blend and the facets.
            let f = shape.field(p);
            assert!(
                (c.gap_mm + f).abs() < 3.0,
                "{p:?}: gap {} vs field {f}",
                c.gap_mm
            );
            let step = c.inward_normal.map(|v| v * 0.5);
            let q = [0, 1, 2].map(|k| p[k] + step[k]);
            assert!(
                wall.clearance(q).gap_mm > c.gap_mm,
                "{p:?}: the normal points inwards"
            );
        }
        // From the middle of the body, a ray along +x meets the wall near x = 25 mm.
        let (hit, t) = wall
            .first_hit([0.0, 0.0, -130.0], [1.0, 0.0, 0.0], 500.0)
            .unwrap();
        assert!(
            (hit[0] - t).abs() < 1e-6 && (15.0..35.0).contains(&t),
            "hit {hit:?}"
        );
        assert!(
            wall.first_hit([0.0, 0.0, -130.0], [1.0, 0.0, 0.0], 5.0)
                .is_none()
        );
        // From outside, the ray passes the wall it enters and stops where it leaves.
        let outside = [-200.0, 0.0, -130.0];
        let ray_mm = 1000.0; // the ray's length, not a conversion
        let (enter, _) = wall.first_hit(outside, [1.0, 0.0, 0.0], ray_mm).unwrap();
        let (leave, _) = wall.first_exit(outside, [1.0, 0.0, 0.0], ray_mm).unwrap();
        assert!(
            enter[0] < 0.0 && (hit[0] - leave[0]).abs() < 1e-3, // mm: a tolerance
            "{enter:?} {leave:?}"
        );
        assert_eq!(
            wall.first_exit([0.0, 0.0, -130.0], [1.0, 0.0, 0.0], 500.0)
                .map(|h| h.0),
            Some(hit)
        );
    }
}
