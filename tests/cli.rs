//! The headless CLI as a user drives it: JSON fields, and clear errors with exit code 2.

mod common;
use common::endonav;

/// Runs a command that must succeed and print one JSON object.
fn json_of(args: &[&str]) -> serde_json::Value {
    let (code, out, err) = endonav(args);
    assert_eq!(code, 0, "{args:?}: {err}");
    serde_json::from_str(out.trim()).unwrap()
}

#[test]
fn sim_json_reports_the_documented_fields() {
    let v = json_of(&[
        "sim", "--cables", "2,0,0,0", "--insert", "10", "--steps", "20", "--json",
    ]);
    for key in [
        "tip_mm",
        "tip_dir",
        "axis",
        "tendon_dirs",
        "tendon_offset_mm",
        "lumen_diameter_mm",
        "tendon_values_mm",
        "tendon_tension_n",
        "section_lengths_mm",
        "insert_mm",
        "insert_range_mm",
        "free_length_mm",
        "young_modulus_pa",
        "poisson_ratio",
        "density_kg_m3",
        "damping",
        "nodes",
        "tets",
        "steps",
        "sim_time_s",
        "wall_time_s",
    ] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    assert_eq!(v["insert_mm"], 10.0);
    assert_eq!(v["tendon_values_mm"][0], 2.0);
    assert_eq!(v["axis"], serde_json::json!([0.0, 0.0, -1.0]));
}

#[test]
fn sim_reports_a_loaded_meshs_size() {
    let v = json_of(&[
        "sim",
        "--mesh",
        "tests/fixtures/gmsh_robot_groups.msh",
        "--steps",
        "2",
        "--json",
    ]);
    // The file's nodes and tets, and a node at the middle of each distinct edge: the
    // quadratic tets the loaded robot is integrated with.
    let msh =
        endonav::sim::gmsh::read_msh(std::path::Path::new("tests/fixtures/gmsh_robot_groups.msh"))
            .unwrap();
    let mut edges: Vec<[usize; 2]> = msh
        .tets
        .iter()
        .flat_map(|t| {
            [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)]
                .map(|(a, b)| [t[a].min(t[b]), t[a].max(t[b])])
        })
        .collect();
    edges.sort_unstable();
    edges.dedup();
    assert_eq!((msh.nodes.len(), msh.tets.len()), (1073, 3345));
    assert_eq!(v["nodes"].as_u64(), Some((1073 + edges.len()) as u64));
    assert_eq!(v["tets"].as_u64(), Some(3345));
    assert_eq!(v["elements"]["kind"], "tet10");
}

#[test]
fn bad_values_exit_with_code_2_and_a_message() {
    for (args, expected) in [
        (vec!["sim", "--cables", "1,2,3"], "4 comma-separated"),
        (vec!["sim", "--cables", "a,0,0,0"], "not a finite number"),
        (vec!["sim", "--insert", "nan"], "not a finite number"),
        (vec!["sim", "--steps", "-3"], "-3"),
        (vec!["sim", "--steps", "0"], "at least 1"),
        (vec!["sim", "--mesh", "nope.msh"], "cannot read"),
        (
            vec!["sim", "--mesh", "tests/fixtures/bad_version.msh"],
            "MSH version 5.0",
        ),
        (vec!["sim", "--gravity", "1e9"], "gravity"),
    ] {
        let (code, _, err) = endonav(&args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(
            err.contains(expected),
            "{args:?}: '{err}' lacks '{expected}'"
        );
        assert!(!err.contains("panicked"), "{args:?} panicked");
    }
}

#[test]
fn bench_json_smoke() {
    let v = json_of(&["bench", "--json", "--steps", "20"]);
    for key in [
        "step_ms_median",
        "step_ms_p95",
        "steps_per_s",
        "nodes",
        "tets",
    ] {
        assert!(v[key].as_f64().is_some(), "missing {key}");
    }
}

/// `validate --json` reports every group with its fields, and its exit code says whether
/// every figure met its tolerance (1 when one did not, never 2 on the default robot).
#[test]
fn validate_reports_each_figure_beside_its_reference() {
    let (code, out, err) = endonav(&["validate", "--json"]);
    assert!(code == 0 || code == 1, "exit {code}: {err}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).expect("one JSON object");
    let mut outside = false;
    for group in [
        "tendon_bending",
        "cantilever",
        "frequencies",
        "energy_drift",
        "swing_decay",
    ] {
        let rows = v[group]
            .as_array()
            .unwrap_or_else(|| panic!("{group}: {v}"));
        assert!(!rows.is_empty(), "{group} is empty");
        for row in rows {
            for key in ["case", "measured", "reference", "rel_error", "tolerance"] {
                assert!(!row[key].is_null(), "{group}: {key} missing in {row}");
            }
            outside |= row["rel_error"].as_f64() > row["tolerance"].as_f64();
        }
    }
    assert_eq!(code == 1, outside, "exit {code} vs the figures: {out}");
}

#[test]
fn validate_refuses_a_missing_mesh_with_code_2() {
    let (code, _, err) = endonav(&["validate", "--mesh", "no/such/robot.msh"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("robot.msh"), "{err}");
}
