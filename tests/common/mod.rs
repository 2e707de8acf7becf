//! Helpers shared by the integration tests.
#![allow(dead_code)]

use endonav::sim::{Controls, RobotGeometry, World, WorldConfig};

/// The default robot with the given configuration.
pub fn default_world(config: WorldConfig) -> World {
    let mesh = RobotGeometry::default().build().expect("default mesh");
    World::new(config, &mesh).expect("default world")
}

/// Steps `n` times with fixed controls.
pub fn hold(world: &mut World, controls: Controls, n: usize) {
    for _ in 0..n {
        world.step(&controls).expect("step");
    }
}

/// Area (m²) and second moment about a diameter (m⁴) of a regular n-gon of circumradius r,
/// from its triangles (the cross-section the generator actually meshes).
pub fn polygon_section(n: usize, r: f64) -> (f64, f64) {
    let (mut a, mut i) = (0.0, 0.0);
    for k in 0..n {
        let (t0, t1) = (
            std::f64::consts::TAU * k as f64 / n as f64,
            std::f64::consts::TAU * (k + 1) as f64 / n as f64,
        );
        let (x1, y1, x2, y2) = (r * t0.cos(), r * t0.sin(), r * t1.cos(), r * t1.sin());
        let at = 0.5 * (x1 * y2 - x2 * y1);
        a += at;
        i += at / 6.0 * (x1 * x1 + x2 * x2 + x1 * x2);
    }
    (a, i)
}

pub fn dot(a: [f64; 3], b: nalgebra::Vector3<f64>) -> f64 {
    a[0] * b.x + a[1] * b.y + a[2] * b.z
}

/// Runs the `endonav` binary in the repository root: (exit code, stdout, stderr).
pub fn endonav(args: &[&str]) -> (i32, String, String) {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_endonav"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into(),
        String::from_utf8_lossy(&out.stderr).into(),
    )
}

/// A closed box cavity (mm) with outward normals, its vertices rotated by `tilt_deg` about
/// the x axis through `pivot_mm`: a room whose floor can be inclined.
pub fn cuboid_cavity(
    min: [f64; 3],
    max: [f64; 3],
    tilt_deg: f64,
    pivot_mm: [f64; 3],
) -> endonav::sim::surface::TriSurface {
    let (s, c) = tilt_deg.to_radians().sin_cos();
    let vertices_mm = (0..8)
        .map(|k| {
            let p = [0, 1, 2].map(|a| if k >> a & 1 == 1 { max[a] } else { min[a] });
            let (y, z) = (p[1] - pivot_mm[1], p[2] - pivot_mm[2]);
            [
                p[0],
                pivot_mm[1] + c * y - s * z,
                pivot_mm[2] + s * y + c * z,
            ]
        })
        .collect();
    // Faces as corner quads (bit 0 = x, 1 = y, 2 = z), counter-clockwise seen from outside.
    let quads: [[u32; 4]; 6] = [
        [0, 4, 6, 2], // -x
        [1, 3, 7, 5], // +x
        [0, 1, 5, 4], // -y
        [2, 6, 7, 3], // +y
        [0, 2, 3, 1], // -z
        [4, 5, 7, 6], // +z
    ];
    let triangles = quads
        .iter()
        .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
        .collect();
    endonav::sim::surface::TriSurface {
        vertices_mm,
        triangles,
    }
}

/// An empty scratch folder for one test run.
pub fn scratch(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("endonav-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}
