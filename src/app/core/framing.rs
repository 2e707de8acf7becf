//! Where things are in the 3D view: the target a click's ray picks in the scene's target
//! region ([`pick`]), and the cameras that frame a scene ([`default_camera`]) or the whole
//! robot. Geometry only, in millimetres: no state of the app.

use crate::render::Camera;
use crate::rl::reach::WallTargets;
use crate::rl::{NavEnv, TargetRegion};
use crate::util::units::m3_to_mm;
use glam::Vec3;

/// Picks a target along a ray (mm) in `env`'s region; returns it and how far it was
/// moved to land on the reachable wall (0 in free space).
pub fn pick(env: &NavEnv, origin: Vec3, dir: Vec3) -> Option<([f64; 3], f64)> {
    let o = origin.as_dvec3().to_array();
    let d = dir.as_dvec3().to_array();
    match env.region() {
        TargetRegion::Wall(targets) => pick_on_wall(env, targets, o, d),
        TargetRegion::CylinderSide {
            radius_mm,
            z_range_mm,
        } => pick_on_cylinder_side(*radius_mm, *z_range_mm, o, d),
        TargetRegion::Ball {
            center_mm,
            radius_mm,
        } => pick_in_ball(*center_mm, *radius_mm, o, d),
    }
}

/// The first wall the ray leaves the cavity through, snapped to the reachable wall.
fn pick_on_wall(
    env: &NavEnv,
    targets: &WallTargets,
    o: [f64; 3],
    d: [f64; 3],
) -> Option<([f64; 3], f64)> {
    let wall = env.world().obstacle()?;
    let (hit, _) = wall.first_exit(o, d, 1e5)?;
    let snapped = targets.nearest(hit);
    let moved = (0..3)
        .map(|k| (snapped[k] - hit[k]).powi(2))
        .sum::<f64>()
        .sqrt();
    Some((snapped, moved))
}

/// Where the ray meets the cylinder side `|(x, y)| = radius_mm` within its z range.
fn pick_on_cylinder_side(
    radius_mm: f64,
    z_range_mm: [f64; 2],
    o: [f64; 3],
    d: [f64; 3],
) -> Option<([f64; 3], f64)> {
    // |o_xy + t d_xy| = r: the nearest root in front inside the z range.
    let (a, b, c) = (
        d[0] * d[0] + d[1] * d[1],
        2.0 * (o[0] * d[0] + o[1] * d[1]),
        o[0] * o[0] + o[1] * o[1] - radius_mm * radius_mm,
    );
    let disc = b * b - 4.0 * a * c;
    if a < 1e-12 || disc < 0.0 {
        return None;
    }
    let roots = [
        (-b - disc.sqrt()) / (2.0 * a),
        (-b + disc.sqrt()) / (2.0 * a),
    ];
    roots.into_iter().filter(|&t| t > 0.0).find_map(|t| {
        let p = [o[0] + t * d[0], o[1] + t * d[1], o[2] + t * d[2]];
        (z_range_mm[0]..=z_range_mm[1])
            .contains(&p[2])
            .then_some((p, 0.0))
    })
}

/// The ray's point at the depth of the ball's centre, when it lies inside the ball.
fn pick_in_ball(
    center_mm: [f64; 3],
    radius_mm: f64,
    o: [f64; 3],
    d: [f64; 3],
) -> Option<([f64; 3], f64)> {
    let t = (0..3).map(|k| (center_mm[k] - o[k]) * d[k]).sum::<f64>();
    let p = [0, 1, 2].map(|k| o[k] + t * d[k]);
    let r = (0..3)
        .map(|k| (p[k] - center_mm[k]).powi(2))
        .sum::<f64>()
        .sqrt();
    (t > 0.0 && r <= radius_mm).then_some((p, 0.0))
}

/// The scene's default camera: the distal sections and the target region.
pub fn default_camera(env: &NavEnv) -> Camera {
    let (yaw, pitch) = (0.9, 0.25);
    match env.region() {
        // The reachable wall and the robot's free part: the region the targets come from.
        TargetRegion::Wall(targets) => {
            let (lo, hi) = targets.bounds();
            let (rlo, rhi) = bounds(env.world().positions().iter().filter_map(|p| {
                let mm: [f64; 3] = m3_to_mm((*p).into());
                (mm[2] < 0.0).then_some(mm)
            }));
            let f = |v: [f64; 3]| Vec3::from_array(v.map(|c| c as f32));
            Camera::framing_box(f(lo).min(rlo), f(hi).max(rhi), yaw, pitch)
        }
        // The free-space regions hang below the box (z = 0): frame from the box exit to
        // the region's bottom, so the distal sections and the region fill the view.
        TargetRegion::CylinderSide { z_range_mm, .. } => {
            let bottom = z_range_mm[0] as f32;
            Camera::framing(
                Vec3::new(0.0, 0.0, bottom / 2.0),
                -bottom / 2.0 + 10.0,
                yaw,
                pitch,
            )
        }
        TargetRegion::Ball {
            center_mm,
            radius_mm,
        } => {
            let bottom = (center_mm[2] - radius_mm) as f32;
            let c = Vec3::new(center_mm[0] as f32, center_mm[1] as f32, bottom / 2.0);
            Camera::framing(c, (-bottom / 2.0).max(*radius_mm as f32) + 10.0, yaw, pitch)
        }
    }
}

/// The camera in the distal face, as an endoscope's: at the face's centre looking along
/// the front end, `fov_x_deg` across a view of `aspect` (width / height). World +x, made
/// square to the tip's axis, is up in its picture (the robot does not twist, so that is
/// where tendon 0 pulls): the picture turns with the tip as a real endoscope's does.
pub fn tip_camera(env: &NavEnv, fov_x_deg: f32, aspect: f32) -> Camera {
    let tip = Vec3::from_array(env.world().tip_mm().map(|v| v as f32));
    let dir = Vec3::from_array(env.world().tip_dir().map(|v| v as f32)).normalize_or(Vec3::NEG_Z);
    let up = (Vec3::X - dir * dir.dot(Vec3::X)).normalize_or(Vec3::Y);
    let half_x = (fov_x_deg.clamp(1.0, 179.0).to_radians() / 2.0).tan();
    let fov_y = 2.0 * (half_x / aspect.max(1e-3)).atan();
    // Just ahead of the face, so the robot's own surface is behind the near plane.
    Camera::looking(tip + dir * TIP_CAMERA_AHEAD_MM, dir, up, fov_y)
}

/// How far ahead of the distal face the tip camera sits (mm).
pub const TIP_CAMERA_AHEAD_MM: f32 = 0.6;

/// A camera on the whole robot, keeping the current angles.
pub(super) fn robot_camera(env: &NavEnv, current: &Camera) -> Camera {
    let (lo, hi) = bounds(
        env.world()
            .positions()
            .iter()
            .map(|p| m3_to_mm((*p).into())),
    );
    Camera::framing_box(lo, hi, current.yaw, current.pitch)
}

/// The smallest box around `points` (mm).
fn bounds(points: impl Iterator<Item = [f64; 3]>) -> (Vec3, Vec3) {
    let mut lo = Vec3::splat(f32::MAX);
    let mut hi = Vec3::splat(f32::MIN);
    for p in points {
        let v = Vec3::from_array(p.map(|c| c as f32));
        lo = lo.min(v);
        hi = hi.max(v);
    }
    (lo, hi)
}
