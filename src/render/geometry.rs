//! The CPU half of drawing: scene data and view options become flat lists of lit triangle
//! vertices and line vertices, grouped by how they are drawn (opaque, depth-tested lines,
//! translucent, lines over everything). No GPU here, so what a frame contains is testable.

use super::error::RenderError;
use super::scene::{BoxShape, RegionShape, RouteMarker, SceneData, TargetMarker};
use glam::Vec3;
use std::f32::consts::TAU;

/// What the robot is drawn as.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ViewMode {
    /// The smooth-shaded boundary surface.
    #[default]
    Surface,
    /// Every tet edge as a wireframe (over a faint surface).
    Tets,
    /// The tets on the far side of a plane facing the camera, coloured by strain.
    Cut,
}

impl ViewMode {
    /// All modes, in the order the view-mode key cycles them.
    pub const ALL: [ViewMode; 3] = [ViewMode::Surface, ViewMode::Tets, ViewMode::Cut];

    /// The command-line and panel name.
    pub fn name(self) -> &'static str {
        match self {
            ViewMode::Surface => "surface",
            ViewMode::Tets => "tets",
            ViewMode::Cut => "cut",
        }
    }

    /// Parses a `--view` value.
    pub fn parse(s: &str) -> Result<Self, RenderError> {
        Self::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| RenderError::UnknownView(s.to_string()))
    }

    /// The next mode in the cycle.
    pub fn next(self) -> Self {
        let i = Self::ALL.iter().position(|&m| m == self).unwrap_or(0);
        Self::ALL[(i + 1) % Self::ALL.len()]
    }
}

/// How to draw a scene, beyond the camera.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ViewOptions {
    /// Robot display mode.
    pub mode: ViewMode,
    /// The cut plane is moved this far towards the eye from the robot's centreline (mm).
    pub cut_offset_mm: f32,
    /// Strain at the top of the colour scale (the bottom is 0).
    pub strain_max: f32,
    /// Draw the wall.
    pub show_wall: bool,
    /// Draw the target region of a free-space scene.
    pub show_region: bool,
    /// Light and draw as an endoscope sees: the only light is a lamp at the eye, fading
    /// with distance, and the wall is opaque (the tip camera).
    pub endoscope: bool,
}

impl Default for ViewOptions {
    fn default() -> Self {
        Self {
            mode: ViewMode::Surface,
            cut_offset_mm: 0.0,
            strain_max: 0.01,
            show_wall: true,
            show_region: true,
            endoscope: false,
        }
    }
}

/// A lit triangle vertex; mirrors `VertexIn` of `shaders/mesh.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct MeshVertex {
    /// Position (mm).
    pub position: [f32; 3],
    /// Normal (any length; zero: face the camera).
    pub normal: [f32; 3],
    /// Linear RGBA.
    pub color: [f32; 4],
}

/// A line vertex; mirrors `VertexIn` of `shaders/line.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct LineVertex {
    /// Position (mm).
    pub position: [f32; 3],
    /// Linear RGBA.
    pub color: [f32; 4],
}

/// One frame's geometry, by draw pass. The wall is not here: it is static and kept on the
/// GPU by the renderer.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DrawList {
    /// Opaque triangles (depth written).
    pub opaque: Vec<MeshVertex>,
    /// Lines hidden by what is in front of them.
    pub lines: Vec<LineVertex>,
    /// Translucent triangles (blended, depth tested, not written).
    pub translucent: Vec<MeshVertex>,
    /// Lines drawn over everything (the tendons inside the robot, contact forces).
    pub overlay: Vec<LineVertex>,
}

/// Colours (linear RGB) of the back, tendon-driven and front sections.
pub const SECTION_COLORS: [[f32; 3]; 3] =
    [[0.30, 0.33, 0.40], [0.80, 0.42, 0.12], [0.18, 0.55, 0.62]];
/// Colours (linear RGB) of tendons 0..3.
pub const TENDON_COLORS: [[f32; 3]; 4] = [
    [1.0, 0.15, 0.15],
    [0.15, 0.85, 0.15],
    [0.25, 0.45, 1.0],
    [1.0, 0.80, 0.05],
];
/// Colour of the wall (linear RGB), and its opacity on the far side (the inner wall seen
/// through the cavity) and on the near side (seen from outside, mostly see-through).
pub const WALL_COLOR: [f32; 3] = [0.85, 0.45, 0.42];
/// Opacity of the far, inner side of the wall.
pub const WALL_FAR_ALPHA: f32 = 0.35;
/// Opacity of the near side of the wall.
pub const WALL_NEAR_ALPHA: f32 = 0.07;
const TRAIL_COLOR: [f32; 4] = [1.0, 0.9, 0.3, 1.0];
const CONTACT_COLOR: [f32; 4] = [1.0, 0.5, 0.0, 1.0];
const SPRING_COLOR: [f32; 4] = [0.95, 0.95, 1.0, 1.0];
const ROUTE_COLOR: [f32; 4] = [0.3, 0.85, 0.95, 1.0];
const BOX_COLOR: [f32; 4] = [0.45, 0.46, 0.50, 1.0];
const REGION_COLOR: [f32; 4] = [0.35, 0.65, 1.0, 0.10];
const REGION_LINE: [f32; 4] = [0.35, 0.65, 1.0, 0.9];
/// Contact force arrows: length per newton of normal force (mm/N), and the cap (mm).
const CONTACT_MM_PER_N: f32 = 1500.0;
const CONTACT_MAX_MM: f32 = 25.0;

/// A colour for `t` in [0, 1] on the strain scale (blue, cyan, green, yellow, red).
pub fn strain_color(t: f32) -> [f32; 3] {
    const STOPS: [[f32; 3]; 5] = [
        [0.05, 0.10, 0.60],
        [0.0, 0.60, 0.80],
        [0.10, 0.75, 0.20],
        [0.95, 0.85, 0.05],
        [0.90, 0.08, 0.05],
    ];
    let x = t.clamp(0.0, 1.0) * (STOPS.len() - 1) as f32;
    let i = (x.floor() as usize).min(STOPS.len() - 2);
    let f = x - i as f32;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    [0, 1, 2].map(|k| a[k] + (b[k] - a[k]) * f)
}

/// The top of the strain colour scale for these strains: their maximum rounded up to 1, 2
/// or 5 × 10^k, at least 1e-5 (so a robot at rest does not show noise as colour).
pub fn strain_scale(strain: &[f32]) -> f32 {
    let max = strain
        .iter()
        .copied()
        .filter(|s| s.is_finite())
        .fold(1e-5f32, f32::max);
    let decade = 10f32.powf(max.log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * decade)
        .find(|&v| v >= max * 0.9999)
        .unwrap_or(max)
}

fn rgba(c: [f32; 3], a: f32) -> [f32; 4] {
    [c[0], c[1], c[2], a]
}

fn v3(p: [f32; 3]) -> Vec3 {
    Vec3::from_array(p)
}

/// Builds one frame's geometry. `eye` and `focus` are the camera's (mm): the cut plane faces
/// the eye.
pub fn build(scene: &SceneData, options: &ViewOptions, eye: Vec3, focus: Vec3) -> DrawList {
    let mut out = DrawList::default();
    match options.mode {
        ViewMode::Surface => robot_surface(scene, 1.0, &mut out.opaque),
        ViewMode::Tets => {
            robot_surface(scene, 0.18, &mut out.translucent);
            tet_edges(scene, &mut out.lines);
        }
        ViewMode::Cut => cut_tets(scene, options, eye, focus, &mut out.opaque),
    }
    for (k, tendon) in scene.tendons.iter().enumerate() {
        let color = rgba(TENDON_COLORS[k % TENDON_COLORS.len()], 1.0);
        polyline(tendon, color, &mut out.overlay);
    }
    if let Some(b) = scene.actuation_box {
        actuation_box(&b, &mut out.opaque);
    }
    // A camera's picture has no trail and no spring in it.
    if !options.endoscope {
        polyline(&scene.tip_trail_mm, TRAIL_COLOR, &mut out.lines);
    }
    for c in &scene.contacts {
        let len = (c.force_n * CONTACT_MM_PER_N).clamp(3.0, CONTACT_MAX_MM);
        let tip = v3(c.point_mm) + v3(c.normal) * len;
        line(v3(c.point_mm), tip, CONTACT_COLOR, &mut out.overlay);
    }
    if let Some(r) = &scene.route {
        route(r, &mut out);
    }
    if let Some(t) = scene.target {
        target(&t, options.endoscope, &mut out);
    }
    if let Some(s) = scene.spring.filter(|_| !options.endoscope) {
        let (a, m) = (v3(s.anchor_mm), v3(s.mouse_mm));
        line(a, m, SPRING_COLOR, &mut out.overlay);
        sphere(a, 1.0, SPRING_COLOR, &mut out.opaque);
        sphere(m, 1.5, SPRING_COLOR, &mut out.opaque);
    }
    if options.show_region
        && let Some(r) = scene.region
    {
        region(&r, &mut out);
    }
    out
}

fn robot_surface(scene: &SceneData, alpha: f32, out: &mut Vec<MeshVertex>) {
    let robot = &scene.robot;
    for t in &robot.triangles {
        for &i in t {
            let i = i as usize;
            let section = robot.sections.get(i).copied().unwrap_or(1) as usize;
            out.push(MeshVertex {
                position: robot.positions_mm[i],
                normal: robot.normals[i],
                color: rgba(SECTION_COLORS[section.min(2)], alpha),
            });
        }
    }
}

fn tet_edges(scene: &SceneData, out: &mut Vec<LineVertex>) {
    let Some(topo) = &scene.tets else { return };
    let p = &scene.robot.positions_mm;
    for e in &topo.edges {
        let section = scene
            .robot
            .sections
            .get(e[0] as usize)
            .copied()
            .unwrap_or(1) as usize;
        let c = SECTION_COLORS[section.min(2)].map(|x| (x * 1.4).min(1.0));
        for &i in e {
            out.push(LineVertex {
                position: p[i as usize],
                color: rgba(c, 1.0),
            });
        }
    }
}

/// The tets on the far side of a vertical plane facing the eye, each face flat-shaded in
/// its tet's strain colour: the interior shows on the cut. The plane follows the robot's
/// centreline (each tet is tested against its own centreline point, so a bent robot is cut
/// lengthwise all along), or passes through the focus when no centreline is given.
fn cut_tets(
    scene: &SceneData,
    options: &ViewOptions,
    eye: Vec3,
    focus: Vec3,
    out: &mut Vec<MeshVertex>,
) {
    let Some(topo) = &scene.tets else { return };
    let p = &scene.robot.positions_mm;
    let mut normal = eye - focus;
    normal.z = 0.0; // a vertical plane: it cuts the hanging robot lengthwise
    let normal = normal.normalize_or(Vec3::Y);
    let scale = options.strain_max.max(1e-12);
    for (k, t) in topo.tets.iter().enumerate() {
        let c = t.map(|i| v3(p[i as usize]));
        let centroid = (c[0] + c[1] + c[2] + c[3]) / 4.0;
        let on_axis = scene.tet_axis_mm.get(k).map_or(focus, |a| v3(*a));
        if (centroid - on_axis).dot(normal) > options.cut_offset_mm {
            continue;
        }
        let strain = scene.tet_strain.get(k).copied().unwrap_or(0.0);
        let color = rgba(strain_color(strain / scale), 1.0);
        for [a, b, d] in [[0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]] {
            let n = (c[b] - c[a]).cross(c[d] - c[a]).normalize_or_zero();
            for v in [c[a], c[b], c[d]] {
                out.push(MeshVertex {
                    position: v.to_array(),
                    normal: n.to_array(),
                    color,
                });
            }
        }
    }
}

fn line(a: Vec3, b: Vec3, color: [f32; 4], out: &mut Vec<LineVertex>) {
    out.push(LineVertex {
        position: a.to_array(),
        color,
    });
    out.push(LineVertex {
        position: b.to_array(),
        color,
    });
}

fn polyline(points: &[[f32; 3]], color: [f32; 4], out: &mut Vec<LineVertex>) {
    for w in points.windows(2) {
        line(v3(w[0]), v3(w[1]), color, out);
    }
}

fn triangle(a: Vec3, b: Vec3, c: Vec3, color: [f32; 4], out: &mut Vec<MeshVertex>) {
    let n = (b - a).cross(c - a).normalize_or_zero().to_array();
    for v in [a, b, c] {
        out.push(MeshVertex {
            position: v.to_array(),
            normal: n,
            color,
        });
    }
}

fn quad(c: [Vec3; 4], color: [f32; 4], out: &mut Vec<MeshVertex>) {
    triangle(c[0], c[1], c[2], color, out);
    triangle(c[0], c[2], c[3], color, out);
}

/// Two unit vectors perpendicular to `axis` and to each other.
fn basis(axis: Vec3) -> (Vec3, Vec3) {
    let a = axis.normalize_or(Vec3::NEG_Z);
    let u = a.any_orthonormal_vector();
    (u, a.cross(u))
}

fn actuation_box(b: &BoxShape, out: &mut Vec<MeshVertex>) {
    let axis = v3(b.axis).normalize_or(Vec3::NEG_Z);
    let (u, w) = basis(axis);
    let h = b.width_mm / 2.0;
    let front = v3(b.exit_mm);
    let back = front - axis * b.length_mm;
    let corner = |base: Vec3, su: f32, sw: f32| base + u * (su * h) + w * (sw * h);
    let signs = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)];
    let f = signs.map(|(a, c)| corner(front, a, c));
    let k = signs.map(|(a, c)| corner(back, a, c));
    quad(f, BOX_COLOR, out);
    quad([k[3], k[2], k[1], k[0]], BOX_COLOR, out);
    for i in 0..4 {
        let j = (i + 1) % 4;
        quad([f[i], k[i], k[j], f[j]], BOX_COLOR, out);
    }
}

/// A UV sphere (outward normals).
fn sphere(center: Vec3, radius: f32, color: [f32; 4], out: &mut Vec<MeshVertex>) {
    const RINGS: usize = 12;
    const SEGMENTS: usize = 24;
    let point = |ring: usize, seg: usize| {
        let theta = std::f32::consts::PI * ring as f32 / RINGS as f32;
        let phi = TAU * seg as f32 / SEGMENTS as f32;
        Vec3::new(
            theta.sin() * phi.cos(),
            theta.sin() * phi.sin(),
            theta.cos(),
        )
    };
    for r in 0..RINGS {
        for s in 0..SEGMENTS {
            let n = [
                point(r, s),
                point(r + 1, s),
                point(r + 1, s + 1),
                point(r, s + 1),
            ];
            for tri in [[0, 1, 2], [0, 2, 3]] {
                for &i in &tri {
                    out.push(MeshVertex {
                        position: (center + n[i] * radius).to_array(),
                        normal: n[i].to_array(),
                        color,
                    });
                }
            }
        }
    }
}

fn circle(center: Vec3, radius: f32, axis: Vec3, color: [f32; 4], out: &mut Vec<LineVertex>) {
    let (u, w) = basis(axis);
    const N: usize = 48;
    let at = |i: usize| {
        let a = TAU * i as f32 / N as f32;
        center + radius * (a.cos() * u + a.sin() * w)
    };
    for i in 0..N {
        line(at(i), at(i + 1), color, out);
    }
}

/// The target point and its tolerance sphere (not in an endoscope's picture: from inside
/// it the sphere would tint everything).
/// The route as a line through its points, each a small ball; the points passed dimmer.
fn route(r: &RouteMarker, out: &mut DrawList) {
    polyline(&r.points_mm, ROUTE_COLOR, &mut out.lines);
    if let (true, Some(first), Some(last)) = (r.closed, r.points_mm.first(), r.points_mm.last()) {
        line(v3(*last), v3(*first), ROUTE_COLOR, &mut out.lines);
    }
    for (k, p) in r.points_mm.iter().enumerate() {
        let dim = if k < r.passed { 0.45 } else { 1.0 };
        let color = [
            ROUTE_COLOR[0] * dim,
            ROUTE_COLOR[1] * dim,
            ROUTE_COLOR[2] * dim,
            1.0,
        ];
        sphere(v3(*p), 2.0, color, &mut out.opaque);
    }
}

fn target(t: &TargetMarker, endoscope: bool, out: &mut DrawList) {
    let p = v3(t.position_mm);
    let tolerance = if t.reached {
        [0.2, 0.9, 0.3, 0.28]
    } else {
        [1.0, 0.85, 0.2, 0.22]
    };
    sphere(p, 1.2, [0.95, 0.05, 0.05, 1.0], &mut out.opaque);
    if !endoscope {
        sphere(p, t.tolerance_mm.max(0.1), tolerance, &mut out.translucent);
    }
}

fn region(r: &RegionShape, out: &mut DrawList) {
    match *r {
        RegionShape::CylinderSide {
            radius_mm,
            z_range_mm: [lo, hi],
        } => {
            const N: usize = 48;
            let at = |i: usize, z: f32| {
                let a = TAU * i as f32 / N as f32;
                Vec3::new(radius_mm * a.cos(), radius_mm * a.sin(), z)
            };
            for i in 0..N {
                quad(
                    [at(i, lo), at(i + 1, lo), at(i + 1, hi), at(i, hi)],
                    REGION_COLOR,
                    &mut out.translucent,
                );
            }
            for z in [lo, hi] {
                circle(
                    Vec3::new(0.0, 0.0, z),
                    radius_mm,
                    Vec3::Z,
                    REGION_LINE,
                    &mut out.lines,
                );
            }
        }
        RegionShape::Ball {
            center_mm,
            radius_mm,
        } => {
            let c = v3(center_mm);
            sphere(
                c,
                radius_mm,
                [REGION_COLOR[0], REGION_COLOR[1], REGION_COLOR[2], 0.06],
                &mut out.translucent,
            );
            for axis in [Vec3::X, Vec3::Y, Vec3::Z] {
                circle(c, radius_mm, axis, REGION_LINE, &mut out.lines);
            }
        }
    }
}

/// The wall's vertices at opacity `alpha`, drawn indexed by its triangles (built once per
/// wall by the renderer; shared vertices are shaded once).
pub fn wall_vertices(wall: &super::scene::WallMesh, alpha: f32) -> Vec<MeshVertex> {
    wall.positions_mm
        .iter()
        .zip(&wall.normals)
        .map(|(p, n)| MeshVertex {
            position: *p,
            normal: *n,
            color: rgba(WALL_COLOR, alpha),
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::scene::{RobotMesh, TetTopology};
    use std::sync::Arc;

    fn one_tet_scene() -> SceneData {
        let positions = vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
        ];
        let triangles = vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]];
        SceneData {
            robot: RobotMesh::new(positions, vec![2; 4], triangles),
            tets: Some(Arc::new(TetTopology::new(vec![[0, 1, 2, 3]]))),
            tet_strain: vec![0.02],
            ..SceneData::default()
        }
    }

    #[test]
    fn each_view_mode_draws_the_robot_its_own_way() {
        let scene = one_tet_scene();
        // The tet's centroid (y = 0.25) lies beyond the plane through the origin facing an
        // eye at -y.
        let eye = Vec3::new(0.0, -50.0, 0.0);
        let draw = |mode| {
            build(
                &scene,
                &ViewOptions {
                    mode,
                    ..Default::default()
                },
                eye,
                Vec3::ZERO,
            )
        };
        let surface = draw(ViewMode::Surface);
        assert_eq!(surface.opaque.len(), 12);
        assert!(surface.lines.is_empty());
        let tets = draw(ViewMode::Tets);
        assert_eq!(tets.lines.len(), 12, "six edges, two vertices each");
        assert_eq!(tets.translucent.len(), 12);
        let cut = draw(ViewMode::Cut);
        assert_eq!(
            cut.opaque.len(),
            12,
            "the tet's centroid is behind the plane"
        );
        assert_eq!(
            cut.opaque[0].color[..3],
            strain_color(1.0),
            "strain 0.02 above the 0.01 scale top"
        );
    }

    #[test]
    fn the_cut_drops_tets_on_the_camera_side() {
        let scene = one_tet_scene();
        let options = ViewOptions {
            mode: ViewMode::Cut,
            cut_offset_mm: -1.0,
            ..Default::default()
        };
        let cut = build(&scene, &options, Vec3::new(0.0, -50.0, 0.0), Vec3::ZERO);
        assert!(cut.opaque.is_empty());
    }

    #[test]
    fn the_strain_scale_runs_from_blue_to_red() {
        let (lo, hi) = (strain_color(0.0), strain_color(1.0));
        assert!(lo[2] > lo[0] && hi[0] > hi[2]);
        assert_eq!(strain_color(-1.0), lo);
        assert_eq!(strain_color(2.0), hi);
    }

    #[test]
    fn the_strain_scale_rounds_the_maximum_up() {
        let close = |a: f32, b: f32| (a - b).abs() <= 1e-6 * b;
        assert!(close(strain_scale(&[0.0031, 0.001]), 0.005));
        assert!(close(strain_scale(&[0.012]), 0.02));
        assert!(close(strain_scale(&[]), 1e-5));
    }

    #[test]
    fn view_modes_parse_and_cycle() {
        for m in ViewMode::ALL {
            assert_eq!(ViewMode::parse(m.name()).ok(), Some(m));
        }
        let e = ViewMode::parse("wire").unwrap_err();
        assert!(e.to_string().contains("surface, tets or cut") && e.is_bad_input());
        assert_eq!(ViewMode::Cut.next(), ViewMode::Surface);
    }
}
