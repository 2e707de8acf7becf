//! Gmsh MSH 4.1 loading: files written by Gmsh itself (tests/fixtures/make_gmsh_fixtures.py)
//! and small hand-written malformed files.

use endonav::sim::gmsh::{load_robot, read_msh};
use endonav::sim::{Controls, World, WorldConfig};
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
        ("inverted_tet.msh", "inverted"),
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
