//! Loader for Gmsh MSH 4.1 ASCII tetrahedral meshes (the mesher the paper used).
//!
//! Files as Gmsh writes them: one node block per entity of every dimension, element blocks
//! of every type (points, lines, triangles before the tets) with tags running across types,
//! trailing spaces, and tags that need not be contiguous. Only linear tets (type 4) are
//! used. MSH 2.2 and binary files are refused with a message naming the version.
//!
//! Before a file becomes a robot it is cleaned (`gmsh/clean.rs`), and every change is told
//! to the user through [`TetMesh::notes`] (the command line prints them to stderr):
//! - nodes used by no tet (Gmsh keeps the geometry's points) are dropped;
//! - negatively oriented tets are reoriented by swapping two corners;
//! - slivers are refused: a tet whose quality, the normalised radius ratio 3 r_in / r_circ
//!   (Gmsh's "gamma", 1 for a regular tet), is below [`MIN_TET_QUALITY`] = 0.05. The error
//!   names the worst one by its index, element and node tags in the file, its quality and
//!   its centroid in the file's millimetres. Gmsh's optimiser keeps its meshes far above
//!   that: the shipped rods' worst tets are 0.31 and 0.33.
//!
//! A loaded mesh becomes a robot like the generated one ([`robot_from_msh`]):
//! - Units: the file is in millimetres.
//! - Axis: the principal axis of the nodes (largest spread). With physical volumes named
//!   `back`, `tendon`, `front`, it points from the back to the front and each tet's section
//!   is its group. Otherwise it is signed so its largest component is positive, the
//!   proximal end is at the lowest coordinate along it, the front end is the distal 19 mm
//!   and the tendon section the 68 mm before it, as in the paper (scaled down
//!   proportionally for meshes shorter than 1.5 × 87 mm).
//! - Elements: the robot's model gives each tet a node at the middle of each edge and
//!   integrates it as a quadratic tet (`cell`), the counterpart of the generated mesh's
//!   wedges against locking in bending.
//! - Lateral frame: tendon 0 points along the file's +x projected off the axis (+y when the
//!   axis is close to x); the axis passes through the centre of the lateral bounding box.

mod clean;

pub use clean::{MIN_TET_QUALITY, Sliver};

use super::mesh::{MeshError, Section, TetMesh};
use crate::util::units::{m_to_mm, mm_to_m};
use nalgebra::{Matrix3, Vector3};
use std::collections::HashMap;

/// The raw content of an MSH 4.1 file that endonav uses (millimetres).
#[derive(Debug, Clone)]
pub struct MshFile {
    /// Node coordinates (mm), in file order.
    pub nodes: Vec<Vector3<f64>>,
    /// Each node's tag in the file (tags may have gaps), for messages.
    pub node_tags: Vec<usize>,
    /// Tets as indices into `nodes`, corners in file order.
    pub tets: Vec<[usize; 4]>,
    /// Each tet's element tag in the file, for messages.
    pub tet_tags: Vec<usize>,
    /// Physical group names of each tet's volume entity.
    pub tet_groups: Vec<Vec<String>>,
}

/// Why a mesh file could not be read.
#[derive(Debug, thiserror::Error)]
pub enum MshError {
    /// The file could not be opened.
    #[error("cannot read {path}: {source}")]
    Io {
        /// The path.
        path: String,
        /// The OS error.
        source: std::io::Error,
    },
    /// The file is not an MSH 4.1 ASCII file or is malformed.
    #[error("line {line}: {message}")]
    Format {
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// A tet is too flat to simulate (see [`MIN_TET_QUALITY`]).
    #[error(transparent)]
    Sliver(#[from] Sliver),
    /// The elements do not form a valid mesh.
    #[error(transparent)]
    Mesh(#[from] MeshError),
}

struct Lines<'a> {
    lines: Vec<&'a str>,
    pos: usize,
}

impl<'a> Lines<'a> {
    fn err<T>(&self, message: impl Into<String>) -> Result<T, MshError> {
        Err(MshError::Format {
            line: self.pos.max(1),
            message: message.into(),
        })
    }
    fn next(&mut self, what: &str) -> Result<&'a str, MshError> {
        match self.lines.get(self.pos) {
            Some(l) => {
                self.pos += 1;
                Ok(l.trim())
            }
            None => self.err(format!("unexpected end of file while reading {what}")),
        }
    }
    fn numbers<T: std::str::FromStr>(&mut self, what: &str) -> Result<Vec<T>, MshError> {
        let line = self.next(what)?;
        line.split_whitespace()
            .map(|t| t.parse::<T>())
            .collect::<Result<Vec<_>, _>>()
            .or_else(|_| self.err(format!("expected numbers in {what}, found '{line}'")))
    }
    fn expect(&mut self, tag: &str) -> Result<(), MshError> {
        let line = self.next(tag)?;
        if line != tag {
            self.err(format!("expected {tag}, found '{line}'"))
        } else {
            Ok(())
        }
    }
}

fn need(v: &[usize], n: usize, l: &Lines, what: &str) -> Result<(), MshError> {
    if v.len() < n {
        l.err(format!(
            "{what}: expected at least {n} values, found {}",
            v.len()
        ))
    } else {
        Ok(())
    }
}

/// Parses MSH 4.1 ASCII text.
pub fn parse_msh(text: &str) -> Result<MshFile, MshError> {
    let mut l = Lines {
        lines: text.lines().collect(),
        pos: 0,
    };
    let mut names: HashMap<(i32, i32), String> = HashMap::new();
    let mut volume_groups: HashMap<i32, Vec<i32>> = HashMap::new();
    let mut node_index: HashMap<usize, usize> = HashMap::new();
    let mut nodes = Vec::new();
    let mut node_tags = Vec::new();
    let mut tets = Vec::new();
    let mut tet_tags = Vec::new();
    let mut tet_entity = Vec::new();
    let (mut seen_format, mut seen_nodes, mut seen_elements) = (false, false, false);
    while l.pos < l.lines.len() {
        let line = l.next("a section")?;
        match line {
            "" => {}
            "$MeshFormat" => {
                let header = l.next("$MeshFormat")?;
                let f: Vec<&str> = header.split_whitespace().collect();
                if f.len() < 3 {
                    return l.err(format!("malformed $MeshFormat '{header}'"));
                }
                if f[0] != "4.1" {
                    return l.err(format!(
                        "MSH version {} is not supported: endonav reads MSH 4.1 ASCII (in Gmsh: File > Export, or `gmsh -save -format msh41`)",
                        f[0]
                    ));
                }
                if f[1] != "0" {
                    return l.err("binary MSH files are not supported: save as MSH 4.1 ASCII (Mesh.Binary = 0)");
                }
                l.expect("$EndMeshFormat")?;
                seen_format = true;
            }
            "$PhysicalNames" => {
                let n = l.numbers::<usize>("$PhysicalNames")?;
                need(&n, 1, &l, "$PhysicalNames")?;
                for _ in 0..n[0] {
                    let entry = l.next("a physical name")?;
                    let mut parts = entry.splitn(3, char::is_whitespace);
                    let (Some(d), Some(t), Some(name)) = (parts.next(), parts.next(), parts.next())
                    else {
                        return l.err(format!("malformed physical name '{entry}'"));
                    };
                    let (Ok(d), Ok(t)) = (d.parse::<i32>(), t.parse::<i32>()) else {
                        return l.err(format!("malformed physical name '{entry}'"));
                    };
                    names.insert((d, t), name.trim().trim_matches('"').to_string());
                }
                l.expect("$EndPhysicalNames")?;
            }
            "$Entities" => {
                let counts = l.numbers::<usize>("$Entities")?;
                need(&counts, 4, &l, "$Entities")?;
                for (dim, &count) in counts.iter().take(4).enumerate() {
                    for _ in 0..count {
                        let v = l.numbers::<f64>("an entity")?;
                        // Points: tag x y z nPhys phys...; others: tag 6 bbox values nPhys phys...
                        let at = if dim == 0 { 4 } else { 7 };
                        if v.len() <= at {
                            return l.err("malformed entity line");
                        }
                        let n_phys = v[at] as usize;
                        if v.len() < at + 1 + n_phys {
                            return l.err("entity line lists fewer physical tags than it declares");
                        }
                        if dim == 3 {
                            volume_groups.insert(
                                v[0] as i32,
                                v[at + 1..at + 1 + n_phys]
                                    .iter()
                                    .map(|&t| t as i32)
                                    .collect(),
                            );
                        }
                    }
                }
                l.expect("$EndEntities")?;
            }
            "$Nodes" => {
                let h = l.numbers::<usize>("$Nodes")?;
                need(&h, 4, &l, "$Nodes header")?;
                for _ in 0..h[0] {
                    let b = l.numbers::<usize>("a node block header")?;
                    need(&b, 4, &l, "node block header")?;
                    if b[2] != 0 {
                        return l.err("parametric node coordinates are not supported");
                    }
                    let tags = (0..b[3])
                        .map(|_| l.numbers::<usize>("node tags"))
                        .collect::<Result<Vec<_>, _>>()?;
                    for t in tags {
                        need(&t, 1, &l, "node tag")?;
                        let c = l.numbers::<f64>("node coordinates")?;
                        if c.len() < 3 || !c.iter().all(|x| x.is_finite()) {
                            return l.err("node coordinates must be three finite numbers");
                        }
                        if node_index.insert(t[0], nodes.len()).is_some() {
                            return l.err(format!("node tag {} appears twice", t[0]));
                        }
                        nodes.push(Vector3::new(c[0], c[1], c[2]));
                        node_tags.push(t[0]);
                    }
                }
                l.expect("$EndNodes")?;
                seen_nodes = true;
            }
            "$Elements" => {
                let h = l.numbers::<usize>("$Elements")?;
                need(&h, 4, &l, "$Elements header")?;
                for _ in 0..h[0] {
                    let b = l.numbers::<i64>("an element block header")?;
                    if b.len() < 4 || b[3] < 0 {
                        return l.err("malformed element block header");
                    }
                    for _ in 0..b[3] {
                        let e = l.numbers::<usize>("an element")?;
                        if b[2] != 4 {
                            continue; // not a linear tet: points, lines, triangles, ...
                        }
                        need(&e, 5, &l, "tet element")?;
                        let mut tet = [0; 4];
                        for k in 0..4 {
                            match node_index.get(&e[k + 1]) {
                                Some(&i) => tet[k] = i,
                                None => {
                                    return l.err(format!(
                                        "element {} refers to node {}, which is not in $Nodes",
                                        e[0],
                                        e[k + 1]
                                    ));
                                }
                            }
                        }
                        tets.push(tet);
                        tet_tags.push(e[0]);
                        tet_entity.push(b[1] as i32);
                    }
                }
                l.expect("$EndElements")?;
                seen_elements = true;
            }
            other if other.starts_with('$') => {
                // Unknown section (e.g. $NodeData): skip to its end.
                let end = format!("$End{}", &other[1..]);
                while l.next(&end)? != end {}
            }
            other => return l.err(format!("unexpected line '{other}'")),
        }
    }
    for (seen, what) in [
        (seen_format, "$MeshFormat"),
        (seen_nodes, "$Nodes"),
        (seen_elements, "$Elements"),
    ] {
        if !seen {
            return Err(MshError::Format {
                line: l.lines.len(),
                message: format!("the file has no {what} section"),
            });
        }
    }
    if tets.is_empty() {
        return Err(MshError::Format {
            line: l.lines.len(),
            message: "the file has no tetrahedra (element type 4)".into(),
        });
    }
    let tet_groups = tet_entity
        .iter()
        .map(|ent| {
            volume_groups
                .get(ent)
                .map(|tags| {
                    tags.iter()
                        .filter_map(|t| names.get(&(3, *t)).cloned())
                        .collect()
                })
                .unwrap_or_default()
        })
        .collect();
    Ok(MshFile {
        nodes,
        node_tags,
        tets,
        tet_tags,
        tet_groups,
    })
}

/// Reads and parses a file.
pub fn read_msh(path: &std::path::Path) -> Result<MshFile, MshError> {
    let text = std::fs::read_to_string(path).map_err(|source| MshError::Io {
        path: path.display().to_string(),
        source,
    })?;
    parse_msh(&text)
}

fn section_of(groups: &[String]) -> Option<Section> {
    groups
        .iter()
        .find_map(|g| match g.to_ascii_lowercase().as_str() {
            "back" => Some(Section::Back),
            "tendon" => Some(Section::Tendon),
            "front" => Some(Section::Front),
            _ => None,
        })
}

/// Turns a parsed file into a robot mesh in the material frame (see the module docs).
///
/// The file is cleaned first: slivers are refused, negatively oriented tets reoriented and
/// unused nodes dropped; the mesh's `notes` say what changed.
pub fn robot_from_msh(msh: &MshFile) -> Result<TetMesh, MshError> {
    let mut msh = msh.clone();
    let notes = clean::clean(
        &mut msh.nodes,
        &mut msh.node_tags,
        &mut msh.tets,
        &msh.tet_tags,
    )?;
    let mut mesh = robot_from_clean_msh(&msh)?;
    mesh.notes = notes;
    Ok(mesh)
}

fn robot_from_clean_msh(msh: &MshFile) -> Result<TetMesh, MshError> {
    let sections: Vec<Option<Section>> = msh
        .tets
        .iter()
        .zip(&msh.tet_groups)
        .map(|(_, g)| section_of(g))
        .collect();
    let grouped = sections.iter().all(|s| s.is_some());
    let pts: Vec<Vector3<f64>> = msh.nodes.iter().map(|p| p.map(mm_to_m)).collect();
    let centroid = pts.iter().sum::<Vector3<f64>>() / pts.len() as f64;
    let tet_centroid = |t: &[usize; 4]| t.iter().map(|&i| pts[i]).sum::<Vector3<f64>>() / 4.0;
    let mean_of = |s: Section| {
        let c: Vec<_> = msh
            .tets
            .iter()
            .zip(&sections)
            .filter(|(_, x)| **x == Some(s))
            .map(|(t, _)| tet_centroid(t))
            .collect();
        (!c.is_empty()).then(|| c.iter().sum::<Vector3<f64>>() / c.len() as f64)
    };
    // Direction: the principal axis; with groups, signed to point from the back to the front.
    let mut axis = principal_axis(&pts, &centroid);
    if let (true, Some(b), Some(f)) = (grouped, mean_of(Section::Back), mean_of(Section::Front))
        && (f - b).dot(&axis) < 0.0
    {
        axis = -axis;
    }
    let reference = if axis.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let e1 = (reference - axis * axis.dot(&reference)).normalize();
    let e2 = axis.cross(&e1);
    let along: Vec<f64> = pts.iter().map(|p| (p - centroid).dot(&axis)).collect();
    let s0 = along.iter().copied().fold(f64::INFINITY, f64::min);
    // Centre the axis on the lateral bounding box (the node centroid of an unstructured
    // mesh sits slightly off a cylinder's axis).
    let lateral: Vec<(f64, f64)> = pts
        .iter()
        .map(|p| ((p - centroid).dot(&e1), (p - centroid).dot(&e2)))
        .collect();
    let mid = |f: fn(&(f64, f64)) -> f64| {
        let (lo, hi) = lateral
            .iter()
            .map(f)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(v), b.max(v))
            });
        0.5 * (lo + hi)
    };
    let (cx, cy) = (mid(|l| l.0), mid(|l| l.1));
    let nodes: Vec<Vector3<f64>> = lateral
        .iter()
        .zip(&along)
        .map(|(l, a)| Vector3::new(l.0 - cx, l.1 - cy, a - s0))
        .collect();
    let length = nodes.iter().map(|p| p.z).fold(0.0, f64::max);
    let radial: Vec<f64> = nodes.iter().map(|p| p.xy().norm()).collect();
    let radius = radial.iter().copied().fold(0.0, f64::max);
    let lumen = radial.iter().copied().fold(f64::INFINITY, f64::min);
    let lumen_radius = if lumen > 0.25 * radius { lumen } else { 0.0 };

    let (tet_sections, lengths) = if grouped {
        let max_z = |s: Section| {
            msh.tets
                .iter()
                .zip(&sections)
                .filter(|(_, x)| **x == Some(s))
                .flat_map(|(t, _)| t.iter().map(|&i| nodes[i].z))
                .fold(0.0, f64::max)
        };
        let back = max_z(Section::Back);
        let tendon = max_z(Section::Tendon) - back;
        (
            sections
                .into_iter()
                .map(|s| s.unwrap_or(Section::Back))
                .collect(),
            [back, tendon, length - back - tendon],
        )
    } else {
        let paper = 0.087;
        let scale = if length < 1.5 * paper {
            length / (1.5 * paper)
        } else {
            1.0
        };
        let (front, tendon) = (0.019 * scale, 0.068 * scale);
        let back = length - front - tendon;
        let secs = msh
            .tets
            .iter()
            .map(|t| {
                let z = t.iter().map(|&i| nodes[i].z).sum::<f64>() / 4.0;
                if z < back {
                    Section::Back
                } else if z < back + tendon {
                    Section::Tendon
                } else {
                    Section::Front
                }
            })
            .collect();
        (secs, [back, tendon, front])
    };
    if lengths.iter().any(|&l| l <= 0.0) {
        return Err(MeshError::Invalid(format!(
            "section lengths back/tendon/front = {:.1}/{:.1}/{:.1} mm: each must be positive",
            m_to_mm(lengths[0]),
            m_to_mm(lengths[1]),
            m_to_mm(lengths[2])
        ))
        .into());
    }
    Ok(TetMesh::new(
        nodes,
        msh.tets.clone(),
        tet_sections,
        lengths,
        radius,
        lumen_radius,
    )?)
}

fn principal_axis(pts: &[Vector3<f64>], c: &Vector3<f64>) -> Vector3<f64> {
    let mut cov = Matrix3::zeros();
    for p in pts {
        let d = p - c;
        cov += d * d.transpose();
    }
    let eig = cov.symmetric_eigen();
    let k = eig.eigenvalues.imax();
    let mut a: Vector3<f64> = eig.eigenvectors.column(k).into();
    if a[a.iamax()] < 0.0 {
        a = -a;
    }
    a
}

/// Reads an MSH 4.1 file as a robot mesh.
pub fn load_robot(path: &std::path::Path) -> Result<TetMesh, MshError> {
    robot_from_msh(&read_msh(path)?)
}
