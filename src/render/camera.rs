//! An orbit camera in millimetres, z up (the robot hangs along -z): the view-projection
//! matrix for drawing, the screen projection of a point, and the pick ray through a pixel.
//! Pixels count from the top-left corner of the viewport. [`Camera::looking`] makes the
//! same camera look from a point along a direction with its own up (the tip camera, which
//! mostly looks straight down).

use glam::{Mat4, Vec3, Vec4};

/// Orbit camera around a focus point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// The point the camera looks at and orbits (mm).
    pub focus_mm: Vec3,
    /// Distance from the focus (mm).
    pub distance_mm: f32,
    /// Azimuth about +z (rad); 0 looks along -x.
    pub yaw: f32,
    /// Elevation above the horizontal (rad).
    pub pitch: f32,
    /// Vertical field of view (rad).
    pub fov_y: f32,
    /// The world direction that is up on screen (+z for the orbit cameras).
    pub up: Vec3,
}

/// A ray in the world (mm), `dir` unit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray {
    /// Start point (mm).
    pub origin: Vec3,
    /// Unit direction.
    pub dir: Vec3,
}

const PITCH_LIMIT: f32 = 1.55;

impl Camera {
    /// A camera that frames a sphere of `radius_mm` about `center_mm` from the given angles.
    pub fn framing(center_mm: Vec3, radius_mm: f32, yaw: f32, pitch: f32) -> Self {
        let fov_y = 40f32.to_radians();
        Self {
            focus_mm: center_mm,
            distance_mm: radius_mm.max(1.0) / (fov_y / 2.0).tan(),
            yaw,
            pitch,
            fov_y,
            up: Vec3::Z,
        }
    }

    /// A camera at `eye_mm` looking along `dir` (unit), with `up` (not along `dir`) up on
    /// screen and a vertical field of view `fov_y` (rad). It focuses 50 mm ahead, so its
    /// near plane is 0.5 mm from the eye.
    pub fn looking(eye_mm: Vec3, dir: Vec3, up: Vec3, fov_y: f32) -> Self {
        let distance_mm = 50.0;
        let back = -dir.normalize_or(Vec3::NEG_Z);
        Self {
            focus_mm: eye_mm - back * distance_mm,
            distance_mm,
            yaw: back.y.atan2(back.x),
            pitch: back.z.clamp(-1.0, 1.0).asin(),
            fov_y,
            up: up.normalize_or(Vec3::Z),
        }
    }

    /// A camera that frames the axis-aligned box `[lo, hi]`.
    pub fn framing_box(lo: Vec3, hi: Vec3, yaw: f32, pitch: f32) -> Self {
        Self::framing((lo + hi) / 2.0, (hi - lo).length() / 2.0, yaw, pitch)
    }

    /// The camera position (mm).
    pub fn eye(&self) -> Vec3 {
        let (sy, cy) = self.yaw.sin_cos();
        let (sp, cp) = self.pitch.sin_cos();
        self.focus_mm + self.distance_mm * Vec3::new(cp * cy, cp * sy, sp)
    }

    /// World to clip space for a viewport of the given aspect ratio (width / height).
    pub fn view_proj(&self, aspect: f32) -> Mat4 {
        let view = glam::camera::rh::view::look_at_mat4(self.eye(), self.focus_mm, self.up);
        // Near and far planes scale with the distance, so depth precision follows the zoom.
        let near = (self.distance_mm * 0.01).max(0.1);
        let far = self.distance_mm * 20.0 + 2000.0;
        glam::camera::rh::proj::directx::perspective(self.fov_y, aspect.max(1e-3), near, far) * view
    }

    /// Where `point_mm` lands in a `width`×`height` viewport (pixels), or `None` when it
    /// is behind the camera.
    pub fn project(&self, point_mm: Vec3, width: f32, height: f32) -> Option<[f32; 2]> {
        let clip = self.view_proj(width / height) * point_mm.extend(1.0);
        if clip.w <= 0.0 {
            return None;
        }
        let ndc = clip.truncate() / clip.w;
        Some([(ndc.x + 1.0) / 2.0 * width, (1.0 - ndc.y) / 2.0 * height])
    }

    /// The ray from the eye through pixel `(x, y)` of a `width`×`height` viewport.
    pub fn ray(&self, x: f32, y: f32, width: f32, height: f32) -> Ray {
        let inv = self.view_proj(width / height).inverse();
        let ndc_x = 2.0 * x / width - 1.0;
        let ndc_y = 1.0 - 2.0 * y / height;
        let unproject = |z: f32| {
            let p: Vec4 = inv * Vec4::new(ndc_x, ndc_y, z, 1.0);
            p.truncate() / p.w
        };
        let (near, far) = (unproject(0.0), unproject(1.0));
        Ray {
            origin: near,
            dir: (far - near).normalize(),
        }
    }

    /// The unit vector pointing right on screen (horizontal).
    pub fn right(&self) -> Vec3 {
        let forward = (self.focus_mm - self.eye()).normalize();
        forward.cross(self.up).normalize_or(Vec3::X)
    }

    /// Turns the camera by a mouse drag of `(dx, dy)` pixels.
    pub fn orbit(&mut self, dx: f32, dy: f32) {
        self.yaw -= dx * 0.008;
        self.pitch = (self.pitch + dy * 0.008).clamp(-PITCH_LIMIT, PITCH_LIMIT);
    }

    /// Moves the focus in the view plane by a drag of `(dx, dy)` pixels in a viewport
    /// `height` pixels high, so the point under the mouse follows it.
    pub fn pan(&mut self, dx: f32, dy: f32, height: f32) {
        let forward = (self.focus_mm - self.eye()).normalize();
        let right = self.right();
        let up = right.cross(forward);
        let mm_per_px = 2.0 * self.distance_mm * (self.fov_y / 2.0).tan() / height.max(1.0);
        self.focus_mm += (-dx * right + dy * up) * mm_per_px;
    }

    /// Zooms by `factor` (> 1 moves closer).
    pub fn zoom(&mut self, factor: f32) {
        self.distance_mm = (self.distance_mm / factor.max(1e-3)).clamp(5.0, 5000.0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_focus_projects_to_the_centre_and_the_ray_through_a_projection_hits_the_point() {
        let cam = Camera::framing(Vec3::new(0.0, 0.0, -150.0), 80.0, 0.7, 0.3);
        let c = cam.project(cam.focus_mm, 800.0, 600.0).unwrap();
        assert!((c[0] - 400.0).abs() < 1e-3 && (c[1] - 300.0).abs() < 1e-3);
        let p = Vec3::new(20.0, -10.0, -170.0);
        let [x, y] = cam.project(p, 800.0, 600.0).unwrap();
        let ray = cam.ray(x, y, 800.0, 600.0);
        let t = (p - ray.origin).dot(ray.dir);
        let miss = (ray.origin + t * ray.dir - p).length();
        assert!(miss < 1e-2, "ray misses by {miss} mm");
    }

    #[test]
    fn a_point_behind_the_camera_does_not_project() {
        let cam = Camera::framing(Vec3::ZERO, 10.0, 0.0, 0.0);
        let behind = cam.eye() + (cam.eye() - cam.focus_mm);
        assert!(cam.project(behind, 100.0, 100.0).is_none());
    }

    #[test]
    fn up_on_screen_is_up_in_the_world() {
        let cam = Camera::framing(Vec3::ZERO, 50.0, 0.3, 0.0);
        let high = cam
            .project(Vec3::new(0.0, 0.0, 10.0), 640.0, 480.0)
            .unwrap();
        assert!(high[1] < 240.0);
    }
}
