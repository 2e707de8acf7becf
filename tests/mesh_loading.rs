//! Gmsh MSH 4.1 loading: files written by Gmsh itself (tests/fixtures/make_gmsh_fixtures.py),
//! the same rod with one flaw each (make_robustness_fixtures.py) and small hand-written files.

mod common;

use endonav::sim::gmsh::{MIN_TET_QUALITY, load_robot, read_msh};
use endonav::sim::{Controls, TetMesh, World, WorldConfig};
use std::path::Path;

fn fixture(name: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures")
        .join(name)
}

#[test]
fn tiny_file_with_gapped_tags_loads() {
    let m = read_msh(&fixture("tiny_two_tets.msh")).unwrap();
    assert_eq!((m.nodes.len(), m.tets.len()), (5, 2));
    assert_eq!(m.tet_groups[0], vec!["body".to_string()]);
}

#[test]
fn malformed_files_get_clear_errors() {
    for (file, expected) in [
        ("bad_version.msh", "MSH version 5.0 is not supported"),
        ("binary_header.msh", "binary MSH files are not supported"),
        ("missing_elements.msh", "no $Elements section"),
        ("bad_node_index.msh", "refers to node 99"),
        ("gmsh_rod_v22.msh", "MSH version 2.2 is not supported"),
        ("does_not_exist.msh", "cannot read"),
    ] {
        let err = load_robot(&fixture(file)).expect_err(file).to_string();
        assert!(
            err.contains(expected),
            "{file}: '{err}' does not mention '{expected}'"
        );
    }
}

#[test]
fn gmsh_robot_with_physical_groups_becomes_a_robot() {
    let mesh = load_robot(&fixture("gmsh_robot_groups.msh")).unwrap();
    assert_eq!((mesh.nodes.len(), mesh.tets.len()), (1073, 3345));
    let mm = mesh.section_lengths_m.map(|l| l * 1e3);
    assert!(
        (mm[0] - 150.0).abs() < 0.05 && (mm[1] - 68.0).abs() < 0.05 && (mm[2] - 19.0).abs() < 0.05,
        "{mm:?}"
    );
    assert!(
        (mesh.radius_m * 1e3 - 5.9).abs() < 0.1,
        "radius {} mm",
        mesh.radius_m * 1e3
    );
    let mut world = World::new(WorldConfig::default(), &mesh).unwrap();
    let dir = world.model().tendon_dirs()[0];
    for k in 1..=150 {
        let t = (k as f64 / 60.0).min(1.0);
        world
            .step(&Controls {
                tendon_mm: [4.0 * t, -7.0, -7.0, -7.0],
                insert_mm: 0.0,
            })
            .unwrap();
    }
    let tip = world.tip_mm();
    let lateral = tip[0] * dir.x + tip[1] * dir.y + tip[2] * dir.z;
    println!("Gmsh robot: tip {tip:?}, {lateral:.2} mm toward tendon 0");
    assert!(
        lateral > 10.0,
        "tendon 0 does not bend the robot toward it: {lateral} mm"
    );
    // A taut cable meets its commanded displacement.
    assert!((world.cable_displacements_mm()[0] - 4.0).abs() < 0.05);
}

#[test]
fn gmsh_rod_without_groups_is_split_by_extents() {
    let mesh = load_robot(&fixture("gmsh_rod_nogroups.msh")).unwrap();
    assert_eq!(mesh.tets.len(), 1892);
    let mm = mesh.section_lengths_m.map(|l| l * 1e3);
    assert!(
        (mm[1] - 68.0).abs() < 1e-6 && (mm[2] - 19.0).abs() < 1e-6 && (mm[0] - 153.0).abs() < 0.1,
        "{mm:?}"
    );
    let mut world = World::new(WorldConfig::default(), &mesh).unwrap();
    let report = world.step(&Controls::default()).unwrap();
    // Hanging from the box: the tip is the free length below the exit.
    assert!(
        (report.tip_mm[2] + 120.0).abs() < 1.0,
        "{:?}",
        report.tip_mm
    );
}

/// Steps a world built from the mesh `n` times with the tendons slack; returns the tip (mm).
fn tip_after_steps(mesh: &TetMesh, n: usize) -> [f64; 3] {
    let mut world = World::new(WorldConfig::default(), mesh).unwrap();
    for _ in 0..n {
        world.step(&Controls::default()).unwrap();
    }
    world.tip_mm()
}

fn assert_close(a: [f64; 3], b: [f64; 3], tol: f64) {
    let d = (0..3).map(|k| (a[k] - b[k]).abs()).fold(0.0, f64::max);
    assert!(d < tol, "{a:?} vs {b:?}");
}

#[test]
fn nodes_used_by_no_tet_are_dropped_with_a_note() {
    let mesh = load_robot(&fixture("gmsh_rod_unused_nodes.msh")).unwrap();
    assert_eq!(
        mesh.notes,
        ["dropped 3 nodes used by no tet (Gmsh keeps geometry points)"]
    );
    let clean = load_robot(&fixture("gmsh_rod_nogroups.msh")).unwrap();
    assert!(clean.notes.is_empty(), "{:?}", clean.notes);
    // The point 30 mm off the axis plays no part in the robot's shape.
    assert_eq!(mesh.nodes.len(), clean.nodes.len());
    assert!(
        (mesh.radius_m - clean.radius_m).abs() < 1e-9,
        "radius {} mm",
        mesh.radius_m * 1e3
    );
    assert_close(tip_after_steps(&mesh, 3), tip_after_steps(&clean, 3), 1e-6);
}

#[test]
fn negatively_oriented_tets_are_reoriented_with_a_note() {
    let mesh = load_robot(&fixture("gmsh_rod_flipped_tets.msh")).unwrap();
    assert_eq!(
        mesh.notes,
        ["reoriented 379 negatively oriented tets (swapped two corners)"]
    );
    let clean = load_robot(&fixture("gmsh_rod_nogroups.msh")).unwrap();
    assert_close(tip_after_steps(&mesh, 3), tip_after_steps(&clean, 3), 1e-6);
    // The small hand-written file with one inverted tet loads too.
    let tiny = load_robot(&fixture("inverted_tet.msh")).unwrap();
    assert_eq!(
        tiny.notes,
        ["reoriented 1 negatively oriented tet (swapped two corners)"]
    );
}

#[test]
fn the_cli_prints_the_notes_once() {
    let (code, _, err) = common::endonav(&[
        "sim",
        "--mesh",
        "tests/fixtures/gmsh_rod_unused_nodes.msh",
        "--steps",
        "1",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(
        err.matches("dropped 3 nodes used by no tet").count(),
        1,
        "{err}"
    );
}

#[test]
fn a_sliver_is_refused_and_named() {
    let err = load_robot(&fixture("sliver_tet.msh"))
        .unwrap_err()
        .to_string();
    for expected in [
        "tet 1 (element 2, nodes [1, 3, 2, 9])",
        "at (0.50, 0.50, 0.01) mm",
        "is a sliver: quality 0.02",
        &format!("< {MIN_TET_QUALITY}"),
        "3 r_in / r_circ",
    ] {
        assert!(
            err.contains(expected),
            "'{err}' does not mention '{expected}'"
        );
    }
}

#[test]
fn gmsh_meshes_are_far_above_the_sliver_threshold() {
    for file in ["gmsh_robot_groups.msh", "gmsh_rod_nogroups.msh"] {
        let m = read_msh(&fixture(file)).unwrap();
        let worst = m
            .tets
            .iter()
            .map(|t| {
                let [a, b, c, d] = t.map(|i| m.nodes[i]);
                endonav::sim::mesh::radius_ratio(&a, &b, &c, &d)
            })
            .fold(1.0, f64::min);
        println!("{file}: worst tet quality {worst:.4}");
        assert!(worst > 4.0 * MIN_TET_QUALITY, "{file}: {worst}");
    }
}
