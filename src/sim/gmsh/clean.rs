//! Cleanup of a Gmsh file's nodes and tets before they become a robot.
//!
//! Gmsh files are valid meshes with a few habits the simulator cannot take as they are:
//! - Nodes used by no tet (Gmsh keeps the geometry's points, and a curve or surface saved
//!   without its volume): they would have no mass, so they are dropped and the tets
//!   renumbered.
//! - Tets listed with a negative orientation (other writers, or files transformed by a
//!   mirror): two corners are swapped.
//! - Slivers, tets so flat that their stiffness swamps the step's matrix: refused, naming
//!   the worst one. Quality is the normalised radius ratio 3 r_in / r_circ
//!   ([`radius_ratio`], Gmsh's "gamma", 1 for a regular tet); a tet below
//!   [`MIN_TET_QUALITY`] is a sliver. Gmsh's optimiser (on by default) keeps its meshes'
//!   minimum well above that.
//!
//! Every change is counted and described in one sentence for the user.

use crate::sim::mesh::{radius_ratio, signed_volume};
use nalgebra::Vector3;

/// Tets whose quality (3 r_in / r_circ, Gmsh's gamma) is below this are refused as slivers.
pub const MIN_TET_QUALITY: f64 = 0.05;

/// The worst tet of a file with slivers, named as in the file.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error(
    "tet {tet} (element {element}, nodes {nodes:?}) at ({:.2}, {:.2}, {:.2}) mm is a sliver: \
     quality {quality:.4} < {threshold} (quality = 3 r_in / r_circ, Gmsh's gamma, 1 for a \
     regular tet; tets below it: {count}). Remesh with Gmsh's optimiser on \
     (Mesh.Optimize = 1) or fix the geometry there",
    centre_mm[0], centre_mm[1], centre_mm[2], threshold = MIN_TET_QUALITY
)]
pub struct Sliver {
    /// Index of the tet among the file's tets (0-based, file order).
    pub tet: usize,
    /// Its element tag in the file.
    pub element: usize,
    /// Its corner node tags in the file.
    pub nodes: [usize; 4],
    /// Its quality.
    pub quality: f64,
    /// Its centroid in the file's coordinates (mm).
    pub centre_mm: [f64; 3],
    /// How many tets of the file are below the threshold.
    pub count: usize,
}

/// Cleans the file's nodes and tets in place (see the module docs); returns the notes.
pub fn clean(
    nodes: &mut Vec<Vector3<f64>>,
    node_tags: &mut Vec<usize>,
    tets: &mut [[usize; 4]],
    tet_tags: &[usize],
) -> Result<Vec<String>, Sliver> {
    refuse_slivers(nodes, node_tags, tets, tet_tags)?;
    let mut notes = Vec::new();
    let flipped = reorient(nodes, tets);
    if flipped > 0 {
        notes.push(format!(
            "reoriented {flipped} negatively oriented {} (swapped two corners)",
            plural(flipped, "tet")
        ));
    }
    let dropped = drop_unused_nodes(nodes, node_tags, tets);
    if dropped > 0 {
        notes.push(format!(
            "dropped {dropped} {} used by no tet (Gmsh keeps geometry points)",
            plural(dropped, "node")
        ));
    }
    Ok(notes)
}

fn plural(n: usize, word: &str) -> String {
    if n == 1 {
        word.to_string()
    } else {
        format!("{word}s")
    }
}

/// Refuses the file when any tet is below [`MIN_TET_QUALITY`], naming the worst.
fn refuse_slivers(
    nodes: &[Vector3<f64>],
    node_tags: &[usize],
    tets: &[[usize; 4]],
    tet_tags: &[usize],
) -> Result<(), Sliver> {
    let quality: Vec<f64> = tets
        .iter()
        .map(|t| {
            let [a, b, c, d] = t.map(|i| nodes[i]);
            radius_ratio(&a, &b, &c, &d)
        })
        .collect();
    let count = quality.iter().filter(|&&q| q < MIN_TET_QUALITY).count();
    if count == 0 {
        return Ok(());
    }
    let (tet, &q) = quality
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(b.1))
        .expect("a file has tets");
    let centre = tets[tet].iter().map(|&i| nodes[i]).sum::<Vector3<f64>>() / 4.0;
    Err(Sliver {
        tet,
        element: tet_tags[tet],
        nodes: tets[tet].map(|i| node_tags[i]),
        quality: q,
        centre_mm: centre.into(),
        count,
    })
}

/// Swaps the second and third corners of each negatively oriented tet; returns how many.
fn reorient(nodes: &[Vector3<f64>], tets: &mut [[usize; 4]]) -> usize {
    let mut flipped = 0;
    for t in tets.iter_mut() {
        let [a, b, c, d] = t.map(|i| nodes[i]);
        if signed_volume(&a, &b, &c, &d) < 0.0 {
            t.swap(1, 2);
            flipped += 1;
        }
    }
    flipped
}

/// Drops the nodes no tet uses, keeping the others in file order, and renumbers the tets;
/// returns how many were dropped.
fn drop_unused_nodes(
    nodes: &mut Vec<Vector3<f64>>,
    node_tags: &mut Vec<usize>,
    tets: &mut [[usize; 4]],
) -> usize {
    let mut used = vec![false; nodes.len()];
    for &n in tets.iter().flatten() {
        used[n] = true;
    }
    let mut new_index = vec![usize::MAX; nodes.len()];
    let mut kept = 0;
    for (old, _) in used.iter().enumerate().filter(|(_, u)| **u) {
        new_index[old] = kept;
        nodes[kept] = nodes[old];
        node_tags[kept] = node_tags[old];
        kept += 1;
    }
    let dropped = nodes.len() - kept;
    nodes.truncate(kept);
    node_tags.truncate(kept);
    for n in tets.iter_mut().flatten() {
        *n = new_index[*n];
    }
    dropped
}

#[cfg(test)]
mod tests {
    use super::*;

    fn corner_tet() -> Vec<Vector3<f64>> {
        vec![Vector3::zeros(), Vector3::x(), Vector3::y(), Vector3::z()]
    }

    #[test]
    fn unused_nodes_are_dropped_and_tets_renumbered() {
        let mut nodes = corner_tet();
        nodes.insert(1, Vector3::new(9.0, 9.0, 9.0));
        let mut tags = vec![10, 11, 12, 13, 14];
        let mut tets = [[0, 2, 3, 4]];
        let notes = clean(&mut nodes, &mut tags, &mut tets, &[1]).unwrap();
        assert_eq!(
            notes,
            ["dropped 1 node used by no tet (Gmsh keeps geometry points)"]
        );
        assert_eq!(tags, [10, 12, 13, 14]);
        assert_eq!(tets, [[0, 1, 2, 3]]);
        assert_eq!(nodes, corner_tet());
    }

    #[test]
    fn negative_tets_are_swapped() {
        let mut nodes = corner_tet();
        let mut tets = [[0, 2, 1, 3], [0, 1, 2, 3]];
        let notes = clean(&mut nodes, &mut vec![1, 2, 3, 4], &mut tets, &[5, 6]).unwrap();
        assert_eq!(notes.len(), 1, "{notes:?}");
        assert!(notes[0].starts_with("reoriented 1 negatively oriented tet "));
        for t in tets {
            let [a, b, c, d] = t.map(|i| nodes[i]);
            assert!(signed_volume(&a, &b, &c, &d) > 0.0);
        }
    }

    #[test]
    fn the_worst_sliver_is_named_by_its_file_tags() {
        let mut nodes = corner_tet();
        nodes.push(Vector3::new(1.0, 1.0, 0.001));
        let mut tets = [[0, 1, 2, 3], [0, 1, 4, 2]];
        let err = clean(&mut nodes, &mut vec![7, 8, 9, 10, 11], &mut tets, &[20, 21]).unwrap_err();
        assert_eq!((err.tet, err.element, err.nodes), (1, 21, [7, 8, 11, 9]));
        assert_eq!(err.count, 1);
        assert!(err.quality < 0.01, "{}", err.quality);
    }
}
