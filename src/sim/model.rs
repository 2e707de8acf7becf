//! The immutable part of a simulated robot, shared by every [`World`](super::World) built
//! from it: nodes renumbered for the prefix solver, elements, lumped masses, cables, material
//! points for the tip, the placement in the world frame and the system matrix's sparsity
//! pattern (with its symbolic factorizations, cached per insertion). Each world assembles
//! and factorizes its own values.
//!
//! Placement: the mesh's material frame has its axis along +z with the proximal end at 0.
//! A material point (x_r, y_r, s) sits at `exit + (s - s_exit0) a + x_r e1 + y_r e2` at
//! insertion 0, where `a` is the box axis, `e1` the direction of tendon 0, `e2 = a × e1`, and
//! `s_exit0 = length - free_length`. Points with s at or below the exit coordinate
//! `s_exit0 - insert` are inside the box: they only slide along `a`.

use super::cell::Cell;
use super::config::WorldConfig;
pub use super::error::SimError;
use super::fem::{Element, lame};
use super::mesh::{Section, TetMesh};
use super::solver::SystemPattern;
use super::tendon::{Cable, MaterialPoint};
use crate::util::units::{m_to_mm, mm_to_m, mm3_to_m};
use nalgebra::Vector3;

/// One segment of a cable as a stencil of the system matrix (for its geometric stiffness).
#[derive(Debug, Clone)]
pub struct CableSegment {
    /// Stencil index in the system pattern.
    pub stencil: usize,
    /// The stencil's nodes.
    pub nodes: Vec<usize>,
    /// Weight of each node in p_{j+1} - p_j.
    pub weights: Vec<f64>,
}

/// Immutable robot data shared by worlds (see the module docs).
#[derive(Debug)]
pub struct RobotModel {
    /// The validated configuration.
    pub config: WorldConfig,
    /// Rest positions in the world frame at insertion 0 (m), world node order.
    pub rest: Vec<Vector3<f64>>,
    /// Material axial coordinate of each node (m), decreasing with the node index.
    pub s: Vec<f64>,
    /// Lumped node masses (kg).
    pub mass: Vec<f64>,
    /// The mesh's tets (world node order), for display and strain views: the integrator
    /// uses `cells`.
    pub elements: Vec<Element>,
    /// The finite elements of the integrator (wedges, or quadratic tets for loaded meshes),
    /// sorted by their smallest node index.
    pub cells: Vec<Cell>,
    /// Smallest node index of each cell.
    pub cell_min_node: Vec<usize>,
    /// Quadrature points of all cells (each has its own rotation in the world's state).
    pub point_count: usize,
    /// Boundary triangles (world node order), outward.
    pub surface: Vec<[usize; 3]>,
    /// Nodes on the boundary, ascending (so those outside the box are a prefix): the
    /// points that touch scenery.
    pub surface_nodes: Vec<usize>,
    /// The four tendons, in order of their angle k·90° from e1 about the axis.
    pub cables: Vec<Cable>,
    /// Per cable, per segment: the system stencil and the weights c with which the segment
    /// vector p_{j+1} - p_j = Σ c_a x_a combines the stencil's nodes.
    pub cable_segments: Vec<Vec<CableSegment>>,
    /// Centre of the distal face.
    pub tip: MaterialPoint,
    /// Centre of the cross-section where the front end starts.
    pub front_base: MaterialPoint,
    /// Box exit centre (m), axis `a` and lateral frame `e1`, `e2`.
    pub exit: Vector3<f64>,
    /// Insertion direction.
    pub axis: Vector3<f64>,
    /// Direction of tendon 0.
    pub e1: Vector3<f64>,
    /// Direction of tendon 1 (`axis × e1`).
    pub e2: Vector3<f64>,
    /// Material coordinate of the exit face at insertion 0 (m).
    pub s_exit0: f64,
    /// Total robot length (m).
    pub length_m: f64,
    /// Section lengths (m).
    pub section_lengths_m: [f64; 3],
    /// Outer radius and lumen radius (m).
    pub radius_m: f64,
    /// Lumen radius (m).
    pub lumen_radius_m: f64,
    /// Tendon distance from the axis actually used (m).
    pub tendon_offset_m: f64,
    /// Lamé parameters (Pa).
    pub mu: f64,
    /// Lamé λ (Pa).
    pub lambda: f64,
    /// The configured sub-step (`config.substeps` to a control step) and its coefficients.
    pub step: StepSize,
    /// Gravity acceleration vector (m/s²).
    pub gravity: Vector3<f64>,
    /// Nodes that can ever leave the box (the solver's size / 3).
    pub max_free_nodes: usize,
    /// Sparsity pattern of the system over the first `max_free_nodes` nodes.
    pub pattern: SystemPattern,
}

fn vec3(a: [f64; 3]) -> Vector3<f64> {
    Vector3::new(a[0], a[1], a[2])
}

impl RobotModel {
    /// Builds the model: renumbers, places, and precomputes masses, cables and the pattern.
    pub fn new(config: WorldConfig, mesh: &TetMesh) -> Result<Self, SimError> {
        config.validate()?;
        // A mesh without wedges is integrated with quadratic tets (see `cell`).
        let quadratic;
        let mesh = if mesh.prisms.is_empty() && mesh.tets10.is_empty() {
            quadratic = mesh.clone().with_edge_nodes();
            &quadratic
        } else {
            mesh
        };
        let length_m = mesh.length_m();
        let b = &config.box_pose;
        let free_max_m = mm_to_m(b.free_length_mm + b.insert_range_mm[1]);
        // 1e-4 m (0.1 mm): at least a sliver of the robot stays in the box.
        if free_max_m >= length_m - 1e-4 {
            return Err(SimError::Config(format!(
                "the robot is {:.1} mm long, but free_length_mm + insert_range_mm[1] = {:.1} mm would push it all out of the box",
                m_to_mm(length_m),
                m_to_mm(free_max_m)
            )));
        }
        let axis = vec3(b.axis).normalize();
        let t0 = vec3(b.tendon0_dir);
        let e1 = (t0 - axis * axis.dot(&t0)).normalize();
        let e2 = axis.cross(&e1);
        let exit = vec3(mm3_to_m(b.exit_mm));
        let s_exit0 = length_m - mm_to_m(b.free_length_mm);

        // Renumber nodes by decreasing axial coordinate: free nodes are then a prefix.
        let mut order: Vec<usize> = (0..mesh.nodes.len()).collect();
        order.sort_by(|&i, &j| mesh.nodes[j].z.total_cmp(&mesh.nodes[i].z).then(i.cmp(&j)));
        let mut new_index = vec![0; order.len()];
        for (k, &i) in order.iter().enumerate() {
            new_index[i] = k;
        }
        let place = |p: &Vector3<f64>| exit + axis * (p.z - s_exit0) + e1 * p.x + e2 * p.y;
        let rest: Vec<_> = order.iter().map(|&i| place(&mesh.nodes[i])).collect();
        let s: Vec<f64> = order.iter().map(|&i| mesh.nodes[i].z).collect();
        let robot_frame: Vec<_> = order.iter().map(|&i| mesh.nodes[i]).collect();

        let elements: Vec<Element> = mesh
            .tets
            .iter()
            .map(|t| Element::new(t.map(|i| new_index[i]), &rest))
            .collect();
        let cells = build_cells(mesh, &new_index, &rest)?;
        let cell_min_node: Vec<usize> = cells.iter().map(Cell::min_node).collect();
        let point_count = cells.iter().map(|c| c.points.len()).sum();
        let (mu, lambda) = lame(
            config.material.young_modulus_pa,
            config.material.poisson_ratio,
        );
        let mut mass = vec![0.0; rest.len()];
        for c in &cells {
            for (&n, v) in c.nodes.iter().zip(&c.node_volume_m3) {
                mass[n] += config.material.density_kg_m3 * v;
            }
        }
        if let Some(i) = mass.iter().position(|&m| m <= 0.0) {
            return Err(SimError::Mesh(format!(
                "node {i} belongs to no element (it would have no mass)"
            )));
        }
        let surface: Vec<[usize; 3]> = mesh
            .surface
            .iter()
            .map(|t| t.map(|i| new_index[i]))
            .collect();
        let mut surface_nodes: Vec<usize> = surface.iter().flatten().copied().collect();
        surface_nodes.sort_unstable();
        surface_nodes.dedup();

        let tendon_offset_m = mm_to_m(config.tendon_offset_mm).min(0.9 * mesh.radius_m);
        let [back, tendon, front] = mesh.section_lengths_m;
        // One cable point per axial element length of the tendon section (the layers of a
        // generated mesh): finer points would couple to two layers at once for no gain.
        let spacing =
            median_axial_extent(&robot_frame, &elements, &mesh.tet_sections, Section::Tendon)
                .max(MIN_CABLE_SPACING_M);
        // A generated mesh's layers lie in planes, so the thinnest slab holds one. An
        // unstructured mesh has no layers: a slab one element thick spreads each cable
        // point over its cross-section (coupled to the few nodes of a thin slab, the
        // cable's pull dented the 4 mm Gmsh rod and its bending fell 14-17 % short).
        let first_half_width = if mesh.prisms.is_empty() {
            0.5 * spacing
        } else {
            FIRST_SLAB_HALF_WIDTH_M
        };
        let locate_mat =
            |p: Vector3<f64>| section_point(&robot_frame, mesh.radius_m, first_half_width, p);
        let mut cables = Vec::new();
        let n_pts = ((tendon / spacing - 1e-6).ceil() as usize).max(2);
        for k in 0..4 {
            let angle = std::f64::consts::FRAC_PI_2 * k as f64;
            let (x, y) = (tendon_offset_m * angle.cos(), tendon_offset_m * angle.sin());
            let points = (0..=n_pts)
                .map(|j| locate_mat(Vector3::new(x, y, back + tendon * j as f64 / n_pts as f64)))
                .collect::<Result<Vec<_>, _>>()?;
            cables.push(Cable::new(points, &rest));
        }
        let tip = locate_mat(Vector3::new(0.0, 0.0, back + tendon + front))?;
        let front_base = locate_mat(Vector3::new(0.0, 0.0, back + tendon))?;

        let step = StepSize::new(&config, config.substeps);
        let s_exit_min = s_exit0 - mm_to_m(b.insert_range_mm[1]);
        let max_free_nodes = s.partition_point(|&si| si > s_exit_min + 1e-9);
        if max_free_nodes == 0 {
            return Err(SimError::Config(
                "no node of the robot is ever outside the box".into(),
            ));
        }
        let mut stencils: Vec<Vec<usize>> = cells.iter().map(|c| c.nodes.clone()).collect();
        let cable_segments = cables
            .iter()
            .map(|cable| {
                cable
                    .points
                    .windows(2)
                    .map(|pair| {
                        let mut nodes: Vec<usize> =
                            pair.iter().flat_map(|p| p.nodes.iter().copied()).collect();
                        nodes.sort_unstable();
                        nodes.dedup();
                        let mut weights = vec![0.0; nodes.len()];
                        for (sign, point) in [(-1.0, &pair[0]), (1.0, &pair[1])] {
                            for (n, w) in point.nodes.iter().zip(&point.weights) {
                                let a = nodes.binary_search(n).unwrap_or(0);
                                weights[a] += sign * w;
                            }
                        }
                        stencils.push(nodes.clone());
                        CableSegment {
                            stencil: stencils.len() - 1,
                            nodes,
                            weights,
                        }
                    })
                    .collect()
            })
            .collect();
        let pattern = SystemPattern::new(max_free_nodes, &stencils);
        Ok(Self {
            gravity: Vector3::new(0.0, 0.0, -config.gravity_m_s2),
            config,
            rest,
            s,
            mass,
            elements,
            cells,
            cell_min_node,
            point_count,
            surface,
            surface_nodes,
            cables,
            cable_segments,
            tip,
            front_base,
            exit,
            axis,
            e1,
            e2,
            s_exit0,
            length_m,
            section_lengths_m: mesh.section_lengths_m,
            radius_m: mesh.radius_m,
            lumen_radius_m: mesh.lumen_radius_m,
            tendon_offset_m,
            mu,
            lambda,
            step,
            max_free_nodes,
            pattern,
        })
    }

    /// Number of nodes outside the box at insertion `insert_mm`.
    pub fn free_nodes(&self, insert_mm: f64) -> usize {
        let s_exit = self.s_exit0 - mm_to_m(insert_mm);
        self.s
            .partition_point(|&si| si > s_exit + 1e-9)
            .min(self.max_free_nodes)
    }

    /// Surface nodes among the first `free` nodes (those outside the box).
    pub fn free_surface_nodes(&self, free: usize) -> &[usize] {
        &self.surface_nodes[..self.surface_nodes.partition_point(|&i| i < free)]
    }

    /// Number of cells (a prefix) with at least one node among the first `free` nodes.
    pub fn active_cells(&self, free: usize) -> usize {
        self.cell_min_node.partition_point(|&m| m < free)
    }

    /// Number of quadrature points (a prefix of the world's rotation list) of those cells.
    pub fn active_points(&self, free: usize) -> usize {
        self.cells[..self.active_cells(free)]
            .last()
            .map_or(0, |c| c.first_point + c.points.len())
    }

    /// Unit vectors from the axis toward each tendon in the rest pose.
    pub fn tendon_dirs(&self) -> [Vector3<f64>; 4] {
        [self.e1, self.e2, -self.e1, -self.e2]
    }
}

// Lengths in metres written as literals (not conversions from millimetres).

/// Smallest spacing of a cable's points (m; 0.5 mm), whatever the mesh's element length.
const MIN_CABLE_SPACING_M: f64 = 0.5e-3;

/// Half-width of the first slab searched for a material point's cross-section on a
/// generated mesh (m; 0.1 mm).
const FIRST_SLAB_HALF_WIDTH_M: f64 = 0.1e-3; // a literal in metres, not a conversion

/// The slab search gives up at this half-width (m; 20 mm).
const LAST_SLAB_HALF_WIDTH_M: f64 = 20e-3;

/// Axial extent assumed for a section with no tets of its own (m; 1.5 mm).
const FALLBACK_AXIAL_EXTENT_M: f64 = 1.5e-3;

/// Attaches a material point (robot frame `p`) to the cross-section of nodes around its
/// axial coordinate: the thinnest slab, from `first_half_width` (m) on, that holds at
/// least 8 nodes (one layer of a generated mesh), with linear-field-reproducing weights
/// (see [`MaterialPoint::coupling`]).
fn section_point(
    robot_frame: &[Vector3<f64>],
    radius: f64,
    first_half_width: f64,
    p: Vector3<f64>,
) -> Result<MaterialPoint, SimError> {
    let mut half_width = first_half_width;
    while half_width < LAST_SLAB_HALF_WIDTH_M {
        let nodes: Vec<usize> = (0..robot_frame.len())
            .filter(|&i| (robot_frame[i].z - p.z).abs() <= half_width)
            .collect();
        // Enough nodes, spread around the whole section (a disk of radius R has R/2).
        if nodes.len() >= 8 && MaterialPoint::section_spread(&nodes, robot_frame) >= 0.3 * radius {
            return Ok(MaterialPoint::coupling(nodes, robot_frame, &p));
        }
        half_width *= 1.5;
    }
    Err(SimError::Mesh(format!(
        "no cross-section of nodes near the material point ({:.2}, {:.2}, {:.2}) mm (tendon or tip)",
        m_to_mm(p.x),
        m_to_mm(p.y),
        m_to_mm(p.z)
    )))
}

/// Median extent along the axis of the tets of one section (m).
fn median_axial_extent(
    robot_frame: &[Vector3<f64>],
    elements: &[Element],
    sections: &[Section],
    section: Section,
) -> f64 {
    let mut extents: Vec<f64> = elements
        .iter()
        .zip(sections)
        .filter(|(_, s)| **s == section)
        .map(|(e, _)| {
            let z = e.nodes.map(|n| robot_frame[n].z);
            z.iter().copied().fold(f64::NEG_INFINITY, f64::max)
                - z.iter().copied().fold(f64::INFINITY, f64::min)
        })
        .collect();
    if extents.is_empty() {
        return FALLBACK_AXIAL_EXTENT_M;
    }
    // The middle element, not `util::median`'s mean of two: the extent of an element that
    // exists, which the patch grouping compares against.
    extents.sort_by(f64::total_cmp);
    extents[extents.len() / 2]
}

/// The integrator's cells in world node order, sorted by their smallest node, each with the
/// offset of its first quadrature point: the mesh's wedges if it has them, else its
/// quadratic tets.
fn build_cells(
    mesh: &TetMesh,
    new_index: &[usize],
    rest: &[Vector3<f64>],
) -> Result<Vec<Cell>, SimError> {
    let bad = |kind: &str, k: usize, det: f64| {
        SimError::Mesh(format!(
            "{kind} {k} is inverted or degenerate (Jacobian determinant {det:.3e} m^3)"
        ))
    };
    let mut cells = if mesh.prisms.is_empty() {
        mesh.tets10
            .iter()
            .zip(&mesh.tet_sections)
            .enumerate()
            .map(|(k, (nodes, section))| {
                Cell::tet10(nodes.map(|i| new_index[i]), rest, *section)
                    .map_err(|b| bad("tet", k, b.det))
            })
            .collect::<Result<Vec<_>, _>>()?
    } else {
        mesh.prisms
            .iter()
            .enumerate()
            .map(|(k, (nodes, section))| {
                Cell::prism(nodes.map(|i| new_index[i]), rest, *section)
                    .map_err(|b| bad("prism", k, b.det))
            })
            .collect::<Result<Vec<_>, _>>()?
    };
    cells.sort_by_key(Cell::min_node);
    let mut first = 0;
    for c in &mut cells {
        c.first_point = first;
        first += c.points.len();
    }
    Ok(cells)
}

/// A sub-step's length and the θ-method's coefficients that follow from it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepSize {
    /// Sub-step length (s).
    pub h: f64,
    /// Implicit coefficient β = θh of x_{n+1} = x_n + h(1 - θ) v_n + β v_{n+1}.
    pub beta: f64,
    /// Mass coefficient of the system matrix, 1 + βα.
    pub mass_coef: f64,
    /// Stiffness coefficient of the system matrix, β β_K + β².
    pub stiff_coef: f64,
}

impl StepSize {
    /// The sub-step of a control period split into `pieces`.
    pub fn new(config: &WorldConfig, pieces: usize) -> Self {
        let h = config.control_dt_s / pieces as f64;
        let beta = config.theta * h;
        Self {
            h,
            beta,
            mass_coef: 1.0 + beta * config.material.rayleigh_mass_per_s,
            stiff_coef: beta * config.material.rayleigh_stiffness_s + beta * beta,
        }
    }
}
