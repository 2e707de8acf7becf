//! Triangle surfaces of rigid scenery (the stomach wall): reading and writing OBJ and STL,
//! and the checks a contact surface needs: no degenerate triangles, every edge shared by at
//! most two triangles with opposite directions (a consistent orientation), and, for a
//! closed surface, normals that point out of the enclosed volume.
//!
//! Coordinates are millimetres in the world frame, as every file users bring.

use crate::util::write_atomically;
use std::collections::HashMap;
use std::path::Path;

/// A triangle surface (mm, world frame), counter-clockwise seen from the side its normals
/// point to.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TriSurface {
    /// Vertex positions (mm).
    pub vertices_mm: Vec<[f64; 3]>,
    /// Triangles as vertex indices.
    pub triangles: Vec<[u32; 3]>,
}

/// What is wrong with a surface or its file.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum SurfaceError {
    /// The file could not be read or written.
    #[error("{0}")]
    Io(String),
    /// The file is not valid OBJ/STL.
    #[error("line {line}: {message}")]
    Parse {
        /// 1-based line number (0 for binary STL).
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// Nothing to work with.
    #[error("the surface has no triangles")]
    Empty,
    /// A triangle index points past the vertices.
    #[error("triangle {triangle} uses vertex {vertex}, but there are {count} vertices")]
    BadIndex {
        /// Triangle index.
        triangle: usize,
        /// Offending vertex index.
        vertex: u64,
        /// Number of vertices.
        count: usize,
    },
    /// A triangle has (nearly) no area.
    #[error("triangle {0} is degenerate (zero area)")]
    Degenerate(usize),
    /// Three or more triangles share an edge.
    #[error("edge {a}-{b} is shared by {count} triangles (non-manifold)")]
    NonManifold {
        /// Edge end.
        a: u32,
        /// Edge end.
        b: u32,
        /// Triangles on it.
        count: usize,
    },
    /// Two neighbours traverse their shared edge the same way.
    #[error(
        "triangles {0} and {1} have inconsistent orientation (their shared edge runs the same way in both)"
    )]
    InconsistentOrientation(usize, usize),
    /// A closed surface whose normals point inwards.
    #[error(
        "the normals point into the enclosed volume (signed volume {0:.1} mm³); flip the triangles"
    )]
    InwardNormals(f64),
}

impl TriSurface {
    /// Number of boundary edges (used by one triangle): 0 for a closed surface.
    pub fn boundary_edges(&self) -> usize {
        edge_uses(self).values().filter(|u| u.len() == 1).count()
    }

    /// Signed enclosed volume (mm³): positive when a closed surface's normals point out.
    pub fn signed_volume_mm3(&self) -> f64 {
        self.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| self.vertices_mm[i as usize]);
                (a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0])
                    + a[2] * (b[0] * c[1] - b[1] * c[0]))
                    / 6.0
            })
            .sum()
    }

    /// Checks indices, areas, manifoldness and consistent orientation, and for a closed
    /// surface that the normals point outwards.
    pub fn validate(&self) -> Result<(), SurfaceError> {
        if self.triangles.is_empty() {
            return Err(SurfaceError::Empty);
        }
        let n = self.vertices_mm.len();
        for (k, t) in self.triangles.iter().enumerate() {
            if let Some(&v) = t.iter().find(|&&v| v as usize >= n) {
                return Err(SurfaceError::BadIndex {
                    triangle: k,
                    vertex: u64::from(v),
                    count: n,
                });
            }
            if triangle_area(self, k) <= 1e-12 {
                return Err(SurfaceError::Degenerate(k));
            }
        }
        for ((a, b), uses) in edge_uses(self) {
            if uses.len() > 2 {
                return Err(SurfaceError::NonManifold {
                    a,
                    b,
                    count: uses.len(),
                });
            }
            if uses.len() == 2 && uses[0].1 == uses[1].1 {
                return Err(SurfaceError::InconsistentOrientation(uses[0].0, uses[1].0));
            }
        }
        if self.boundary_edges() == 0 {
            let v = self.signed_volume_mm3();
            if v < 0.0 {
                return Err(SurfaceError::InwardNormals(v));
            }
        }
        Ok(())
    }

    /// Writes Wavefront OBJ (mm), atomically (temporary file, then rename).
    pub fn write_obj(&self, path: &Path, comment: &str) -> Result<(), SurfaceError> {
        use std::fmt::Write;
        let mut s = String::new();
        for line in comment.lines() {
            let _ = writeln!(s, "# {line}");
        }
        for v in &self.vertices_mm {
            let _ = writeln!(s, "v {:.4} {:.4} {:.4}", v[0], v[1], v[2]);
        }
        for t in &self.triangles {
            let _ = writeln!(s, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1);
        }
        // FileError reads "cannot write <path>: <reason>".
        write_atomically(path, s).map_err(|e| SurfaceError::Io(e.to_string()))
    }

    /// Parses OBJ text (unvalidated).
    pub fn from_obj_str(text: &str) -> Result<Self, SurfaceError> {
        parse_obj(text)
    }

    /// Reads an OBJ or STL file (by extension; STL ASCII or binary), unvalidated.
    pub fn read(path: &Path) -> Result<Self, SurfaceError> {
        let bytes = std::fs::read(path)
            .map_err(|e| SurfaceError::Io(format!("cannot read {}: {e}", path.display())))?;
        let ext = path
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase())
            .unwrap_or_default();
        match ext.as_str() {
            "obj" => parse_obj(&String::from_utf8_lossy(&bytes)),
            "stl" => parse_stl(&bytes),
            other => Err(SurfaceError::Io(format!(
                "{}: unknown surface format '.{other}' (expected .obj or .stl)",
                path.display()
            ))),
        }
    }
}

fn triangle_area(s: &TriSurface, k: usize) -> f64 {
    let [a, b, c] = s.triangles[k].map(|i| s.vertices_mm[i as usize]);
    let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
    let n = [
        u[1] * v[2] - u[2] * v[1],
        u[2] * v[0] - u[0] * v[2],
        u[0] * v[1] - u[1] * v[0],
    ];
    0.5 * (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt()
}

/// For each undirected edge, the triangles on it and whether they run it forwards.
fn edge_uses(s: &TriSurface) -> HashMap<(u32, u32), Vec<(usize, bool)>> {
    let mut map: HashMap<(u32, u32), Vec<(usize, bool)>> = HashMap::new();
    for (k, t) in s.triangles.iter().enumerate() {
        for e in 0..3 {
            let (a, b) = (t[e], t[(e + 1) % 3]);
            let key = (a.min(b), a.max(b));
            map.entry(key).or_default().push((k, a < b));
        }
    }
    map
}

fn parse_obj(text: &str) -> Result<TriSurface, SurfaceError> {
    let mut s = TriSurface::default();
    for (i, raw) in text.lines().enumerate() {
        let line = raw.split('#').next().unwrap_or("").trim();
        let mut it = line.split_whitespace();
        let err = |message: String| SurfaceError::Parse {
            line: i + 1,
            message,
        };
        match it.next() {
            Some("v") => {
                let c: Vec<f64> = it
                    .take(3)
                    .map(|t| t.parse::<f64>().ok().filter(|x| x.is_finite()))
                    .collect::<Option<_>>()
                    .ok_or_else(|| err(format!("bad vertex '{line}'")))?;
                if c.len() != 3 {
                    return Err(err(format!("a vertex needs 3 coordinates: '{line}'")));
                }
                s.vertices_mm.push([c[0], c[1], c[2]]);
            }
            Some("f") => {
                let n = s.vertices_mm.len() as i64;
                let idx: Vec<u32> = it
                    .map(|t| {
                        // v, v/vt, v//vn, v/vt/vn; negative indices count from the end.
                        let v: i64 = t.split('/').next()?.parse().ok()?;
                        let v = if v < 0 { n + v } else { v - 1 };
                        u32::try_from(v).ok()
                    })
                    .collect::<Option<_>>()
                    .ok_or_else(|| err(format!("bad face '{line}'")))?;
                if idx.len() < 3 {
                    return Err(err(format!("a face needs 3 vertices: '{line}'")));
                }
                for k in 1..idx.len() - 1 {
                    s.triangles.push([idx[0], idx[k], idx[k + 1]]);
                }
            }
            _ => {} // normals, texture coordinates, groups, materials: not needed
        }
    }
    Ok(s)
}

fn parse_stl(bytes: &[u8]) -> Result<TriSurface, SurfaceError> {
    let binary_len = |n: usize| 84 + 50 * n;
    if bytes.len() >= 84 {
        let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as usize;
        if bytes.len() == binary_len(n) {
            return parse_stl_binary(bytes, n);
        }
    }
    if bytes.starts_with(b"solid") {
        return parse_stl_ascii(&String::from_utf8_lossy(bytes));
    }
    Err(SurfaceError::Parse {
        line: 0,
        message: "neither ASCII STL (starts with 'solid') nor binary STL of the declared size"
            .into(),
    })
}

/// Triangles with their corners; vertices are welded where they coincide exactly, as STL
/// stores every triangle's corners on their own.
fn welded(corners: Vec<[[f64; 3]; 3]>) -> TriSurface {
    let mut s = TriSurface::default();
    let mut index: HashMap<[u64; 3], u32> = HashMap::new();
    for tri in corners {
        let t = tri.map(|p| {
            *index.entry(p.map(f64::to_bits)).or_insert_with(|| {
                s.vertices_mm.push(p);
                (s.vertices_mm.len() - 1) as u32
            })
        });
        s.triangles.push(t);
    }
    s
}

fn parse_stl_binary(bytes: &[u8], n: usize) -> Result<TriSurface, SurfaceError> {
    let f = |o: usize| f32::from_le_bytes([bytes[o], bytes[o + 1], bytes[o + 2], bytes[o + 3]]);
    let mut corners = Vec::with_capacity(n);
    for k in 0..n {
        let base = 84 + 50 * k + 12; // skip the stored normal
        let tri: [[f64; 3]; 3] =
            [0, 1, 2].map(|c| [0, 1, 2].map(|d| f64::from(f(base + 12 * c + 4 * d))));
        if tri.iter().flatten().any(|v| !v.is_finite()) {
            return Err(SurfaceError::Parse {
                line: 0,
                message: format!("triangle {k} has a non-finite coordinate"),
            });
        }
        corners.push(tri);
    }
    Ok(welded(corners))
}

fn parse_stl_ascii(text: &str) -> Result<TriSurface, SurfaceError> {
    let mut corners = Vec::new();
    let mut current: Vec<[f64; 3]> = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let mut it = raw.split_whitespace();
        match it.next() {
            Some("vertex") => {
                let c: Vec<f64> = it
                    .map(|t| t.parse::<f64>().ok().filter(|x| x.is_finite()))
                    .collect::<Option<_>>()
                    .filter(|c: &Vec<f64>| c.len() == 3)
                    .ok_or_else(|| SurfaceError::Parse {
                        line: i + 1,
                        message: format!("bad vertex '{}'", raw.trim()),
                    })?;
                current.push([c[0], c[1], c[2]]);
            }
            Some("endfacet") => {
                if current.len() != 3 {
                    return Err(SurfaceError::Parse {
                        line: i + 1,
                        message: format!("a facet has {} vertices, not 3", current.len()),
                    });
                }
                corners.push([current[0], current[1], current[2]]);
                current.clear();
            }
            _ => {}
        }
    }
    Ok(welded(corners))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tetrahedron() -> TriSurface {
        TriSurface {
            vertices_mm: vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            triangles: vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
        }
    }

    #[test]
    fn a_closed_outward_tetrahedron_passes_and_flaws_are_named() {
        let t = tetrahedron();
        t.validate().unwrap();
        assert!((t.signed_volume_mm3() - 1.0 / 6.0).abs() < 1e-12);
        assert_eq!(t.boundary_edges(), 0);
        let mut flipped = t.clone();
        flipped.triangles.iter_mut().for_each(|f| f.swap(1, 2));
        assert!(matches!(
            flipped.validate(),
            Err(SurfaceError::InwardNormals(_))
        ));
        let mut one = t.clone();
        one.triangles[3].swap(1, 2);
        assert!(matches!(
            one.validate(),
            Err(SurfaceError::InconsistentOrientation(..))
        ));
        let mut open = t.clone();
        open.triangles.pop();
        open.validate().unwrap(); // open surfaces are allowed; orientation still checked
        assert_eq!(open.boundary_edges(), 3);
        let mut bad = t.clone();
        bad.triangles[0][2] = 9;
        assert!(matches!(bad.validate(), Err(SurfaceError::BadIndex { .. })));
    }

    #[test]
    fn obj_and_stl_read_back() {
        let dir = std::env::temp_dir().join(format!("endonav-surface-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let t = tetrahedron();
        let obj = dir.join("t.obj");
        t.write_obj(&obj, "test").unwrap();
        assert_eq!(TriSurface::read(&obj).unwrap(), t);
        // Quads, slashes and negative indices, as Blender writes them.
        std::fs::write(&obj, "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 3//1 4//1\nf -4/1/1 -2/1/1 -1/1/1\n").unwrap();
        let q = TriSurface::read(&obj).unwrap();
        assert_eq!(q.triangles, vec![[0, 1, 2], [0, 2, 3], [0, 2, 3]]);
        let mut ascii = String::from("solid t\n");
        for f in &t.triangles {
            ascii.push_str("facet normal 0 0 0\nouter loop\n");
            for &v in f {
                let p = t.vertices_mm[v as usize];
                ascii.push_str(&format!("vertex {} {} {}\n", p[0], p[1], p[2]));
            }
            ascii.push_str("endloop\nendfacet\n");
        }
        let stl = dir.join("t.stl");
        std::fs::write(&stl, &ascii).unwrap();
        let a = TriSurface::read(&stl).unwrap();
        a.validate().unwrap();
        assert_eq!(a.vertices_mm.len(), 4);
        let mut bin = vec![0u8; 80];
        bin.extend_from_slice(&4u32.to_le_bytes());
        for f in &t.triangles {
            bin.extend_from_slice(&[0u8; 12]);
            for &v in f {
                for c in t.vertices_mm[v as usize] {
                    bin.extend_from_slice(&(c as f32).to_le_bytes());
                }
            }
            bin.extend_from_slice(&[0u8; 2]);
        }
        std::fs::write(&stl, &bin).unwrap();
        let b = TriSurface::read(&stl).unwrap();
        assert_eq!(b.triangles, a.triangles);
        std::fs::write(&stl, b"garbage").unwrap();
        assert!(matches!(
            TriSurface::read(&stl),
            Err(SurfaceError::Parse { .. })
        ));
        std::fs::write(&obj, "v 0 0\n").unwrap();
        assert!(matches!(
            TriSurface::read(&obj),
            Err(SurfaceError::Parse { line: 1, .. })
        ));
        std::fs::remove_dir_all(&dir).ok();
    }
}
