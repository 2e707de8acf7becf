//! The shipped stomach as the contact scene relies on it: a closed, consistently oriented
//! surface with outward normals at human scale, whose esophagus takes the robot from the
//! actuation box into the bag, and whose shipped OBJ is what the generator makes.

use endonav::sim::stomach::StomachShape;
use endonav::sim::surface::TriSurface;

/// Grid spacing of the shipped mesh (mm).
const CELL_MM: f64 = 4.0;

#[test]
fn the_stomach_is_watertight_outward_and_human_sized() {
    let shape = StomachShape::default();
    let s = shape.surface(CELL_MM);
    s.validate().unwrap();
    assert_eq!(s.boundary_edges(), 0, "watertight");
    let litres = s.signed_volume_mm3() / 1e6;
    let (lo, hi) = shape.bounds_mm();
    eprintln!(
        "stomach: {} vertices, {} triangles, {litres:.2} L, bounds {lo:?} .. {hi:?}",
        s.vertices_mm.len(),
        s.triangles.len()
    );
    assert!((0.6..1.6).contains(&litres), "volume {litres} L");
    // The robot (radius 5.9 mm) enters straight down the esophagus from inside the box.
    for k in 0..=140 {
        let z = 30.0 - k as f64;
        assert!(shape.field([0.0, 0.0, z]) < -4.0, "axis blocked at z = {z}");
    }
    // Straight below the cardia there is room; the body wall is within the bending reach.
    assert!(shape.field([0.0, 0.0, -150.0]) < -15.0);
    assert!(
        shape.field([40.0, 0.0, -140.0]) > 0.0,
        "the +x wall is within 40 mm"
    );
}

#[test]
fn the_shipped_obj_is_the_generated_stomach() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/stomach/stomach.obj");
    let shipped = TriSurface::read(std::path::Path::new(path)).unwrap();
    shipped.validate().unwrap();
    let made = StomachShape::default().surface(CELL_MM);
    assert_eq!(shipped.triangles, made.triangles);
    let worst = shipped
        .vertices_mm
        .iter()
        .zip(&made.vertices_mm)
        .map(|(a, b)| (0..3).map(|k| (a[k] - b[k]).abs()).fold(0.0, f64::max))
        .fold(0.0, f64::max);
    assert!(
        worst < 1e-3,
        "vertices differ by {worst} mm (regenerate with `endonav stomach-mesh`)"
    );
}
