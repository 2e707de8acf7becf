//! The mouse perturbation, as in MuJoCo's viewer: Ctrl+press grabs the robot's surface
//! point under the cursor, and while the mouse drags, a spring pulls that point (it moves
//! with the surface, as barycentric weights on its triangle's three nodes) toward the
//! mouse's point on the plane through the grabbed point that faces the camera. The
//! spring's force goes to the simulator as external forces shared equally by the nodes
//! of the robot's slice around the grabbed point (material coordinate within
//! [`GRAB_SLICE_MM`]), as a hand's grip spreads it: on the three nodes of one surface
//! triangle it would crush that element of the soft (1 MPa) body. It is updated before
//! every control step; a running policy keeps driving against it. Releasing the mouse
//! ends it.

use crate::render::Camera;
use crate::sim::World;
use crate::util::units::m3_to_mm;
use glam::DVec3;

/// Stiffness of the mouse spring (N/mm): about the free robot's lateral tip stiffness at
/// rest (3EI/L³ ≈ 0.0017 N/mm for 120 mm free), so a drag moves the tip about half way to
/// the mouse. The spring's force is held over each 1/30 s control step (explicit), and
/// three times this stiffness already makes the robot swing ever wider.
pub const GRAB_STIFFNESS_N_PER_MM: f64 = 0.0015;
/// The largest spring force (N): a firm push (it bends the free robot through 90°),
/// not one that tears the mesh apart.
pub const GRAB_MAX_FORCE_N: f64 = 0.2;
/// Half the length of the slice of robot that takes the spring's force (mm).
pub const GRAB_SLICE_MM: f64 = 4.0;

/// A grabbed surface point and where the mouse holds the spring's other end.
#[derive(Clone, Debug, PartialEq)]
pub struct Grab {
    nodes: [usize; 3],
    weights: [f64; 3],
    /// The nodes that share the force.
    slice: Vec<usize>,
    plane_point_mm: DVec3,
    plane_normal: DVec3,
    /// The spring's other end (mm).
    pub mouse_mm: [f64; 3],
}

impl Grab {
    /// Grabs the robot's surface under pixel `(x, y)` of a `viewport`, if the ray hits it.
    pub fn start(
        world: &World,
        camera: &Camera,
        x: f32,
        y: f32,
        viewport: [f32; 2],
    ) -> Option<Self> {
        let ray = camera.ray(x, y, viewport[0], viewport[1]);
        let (o, d) = (ray.origin.as_dvec3(), ray.dir.as_dvec3());
        let at = |i: usize| DVec3::from(m3_to_mm(world.positions()[i].into()));
        let (tri, t, w) = world
            .surface_triangles()
            .iter()
            .filter_map(|t| {
                let (dist, w) = ray_triangle(o, d, [at(t[0]), at(t[1]), at(t[2])])?;
                Some((*t, dist, w))
            })
            .min_by(|a, b| a.1.total_cmp(&b.1))?;
        let point = o + d * t;
        let s = &world.model().s;
        let s_grab: f64 = (0..3).map(|k| s[tri[k]] * w[k]).sum();
        let half_m = crate::util::units::mm_to_m(GRAB_SLICE_MM);
        let slice = (0..s.len())
            .filter(|&i| (s[i] - s_grab).abs() <= half_m)
            .collect();
        Some(Self {
            nodes: tri,
            weights: w,
            slice,
            plane_point_mm: point,
            plane_normal: -d,
            mouse_mm: point.to_array(),
        })
    }

    /// Moves the spring's other end to the mouse's point under pixel `(x, y)`.
    pub fn drag_to(&mut self, camera: &Camera, x: f32, y: f32, viewport: [f32; 2]) {
        let ray = camera.ray(x, y, viewport[0], viewport[1]);
        let (o, d) = (ray.origin.as_dvec3(), ray.dir.as_dvec3());
        let along = d.dot(self.plane_normal);
        if along.abs() > 1e-9 {
            let t = (self.plane_point_mm - o).dot(self.plane_normal) / along;
            self.mouse_mm = (o + d * t).to_array();
        }
    }

    /// The grabbed point as the robot holds it now (mm).
    pub fn anchor_mm(&self, world: &World) -> [f64; 3] {
        let x = world.positions();
        let p: DVec3 = (0..3)
            .map(|k| DVec3::from(m3_to_mm(x[self.nodes[k]].into())) * self.weights[k])
            .sum();
        p.to_array()
    }

    /// The spring's force on the robot (N): stiffness × stretch, at most
    /// [`GRAB_MAX_FORCE_N`].
    pub fn force_n(&self, world: &World) -> [f64; 3] {
        let stretch_mm = DVec3::from(self.mouse_mm) - DVec3::from(self.anchor_mm(world));
        let f = stretch_mm * GRAB_STIFFNESS_N_PER_MM;
        f.clamp_length_max(GRAB_MAX_FORCE_N).to_array()
    }

    /// The force shared equally by the slice's nodes.
    pub fn nodal_forces(&self, world: &World) -> Vec<(usize, [f64; 3])> {
        let share = DVec3::from(self.force_n(world)) / self.slice.len().max(1) as f64;
        self.slice.iter().map(|&i| (i, share.to_array())).collect()
    }
}

/// Where a ray (origin, unit direction; mm) first meets a triangle: the distance along it
/// and the barycentric weights of the hit (Möller–Trumbore).
fn ray_triangle(o: DVec3, d: DVec3, [a, b, c]: [DVec3; 3]) -> Option<(f64, [f64; 3])> {
    let (e1, e2) = (b - a, c - a);
    let p = d.cross(e2);
    let det = e1.dot(p);
    if det.abs() < 1e-12 {
        return None;
    }
    let s = o - a;
    let u = s.dot(p) / det;
    let q = s.cross(e1);
    let v = d.dot(q) / det;
    let t = e2.dot(q) / det;
    (u >= 0.0 && v >= 0.0 && u + v <= 1.0 && t > 0.0).then_some((t, [1.0 - u - v, u, v]))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_ray_through_a_triangle_hits_it_with_weights_that_rebuild_the_point() {
        let tri = [DVec3::ZERO, DVec3::X, DVec3::Y];
        let o = DVec3::new(0.2, 0.3, 5.0);
        let (t, w) = ray_triangle(o, DVec3::NEG_Z, tri).unwrap();
        assert!((t - 5.0).abs() < 1e-12);
        let p = tri[0] * w[0] + tri[1] * w[1] + tri[2] * w[2];
        assert!((p - DVec3::new(0.2, 0.3, 0.0)).length() < 1e-12);
        assert!(ray_triangle(DVec3::new(0.8, 0.8, 5.0), DVec3::NEG_Z, tri).is_none());
        assert!(
            ray_triangle(o, DVec3::Z, tri).is_none(),
            "behind the origin"
        );
    }
}
