//! `endonav workspace`: the quasi-static sweep behind the workspace's sections keeps the
//! robot's symmetry (a bend toward tendon 0 stays in that tendon's plane, a bend between
//! tendons 0 and 1 on their diagonal), its tip moves out as the pull rises and hangs on the
//! axis unpulled, one insertion lower for every millimetre inserted; the files are written,
//! `circle --workspace` reads the section at the circle's height, and bad input is refused
//! with exit code 2.

mod common;

use std::process::Command;

fn endonav() -> Command {
    Command::new(env!("CARGO_BIN_EXE_endonav"))
}

#[test]
fn the_workspace_sweep_keeps_the_robots_symmetry_and_writes_its_map() {
    let out = common::scratch("workspace");
    let run = endonav()
        .args([
            "workspace",
            "--insert-step-mm",
            "40",
            "--pull-step-mm",
            "1.75",
            "--json",
        ])
        .args(["--radius-mm", "30", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let summary: serde_json::Value = serde_json::from_slice(&run.stdout).unwrap();
    assert_eq!(summary["unsettled_points"], 0, "every hold settled");
    assert!(summary["fits_at_z_mm"].is_array());
    assert!(out.join("workspace.png").is_file());
    let full: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("workspace.json")).unwrap()).unwrap();
    let points = full["points"].as_array().unwrap();
    assert_eq!(
        points.len(),
        2 * 3 * 5,
        "2 directions × 3 insertions × 5 pulls"
    );
    let f = |v: &serde_json::Value| v.as_f64().unwrap();
    let mut last: Option<(f64, f64)> = None;
    for p in points {
        let tip: Vec<f64> = p["tip_mm"].as_array().unwrap().iter().map(f).collect();
        let (insert, pull, radius) = (f(&p["insert_mm"]), f(&p["pull_mm"]), f(&p["radius_mm"]));
        match p["direction"].as_str().unwrap() {
            "tendon" => assert!(tip[1].abs() < 0.01, "off tendon 0's plane: {p}"),
            _ => assert!((tip[0] + tip[1]).abs() < 0.01, "off the diagonal: {p}"),
        }
        if pull == 0.0 {
            // Hanging straight: on the axis, 120 mm below the box at insertion 0.
            assert!(radius < 0.5, "{p}");
            assert!((tip[2] + 120.0 + insert).abs() < 0.5, "{p}");
        } else if let Some((last_insert, last_radius)) = last {
            assert_eq!(last_insert, insert);
            assert!(
                radius > last_radius + 5.0,
                "the tip moves out with the pull: {p}"
            );
        }
        last = Some((insert, radius));
    }
    // The circle reads the map's section at its height: a 20 mm circle fits at z = -150 mm,
    // which the straight robot reaches (at insertion 30 mm, between this coarse map's 0 and
    // 40 mm), so the section has no inner edge.
    let circle = endonav()
        .args([
            "circle",
            "--policy",
            "assets/policies/pi2-free-sphere",
            "--radius-mm",
            "20",
            "--z-mm",
            "-150",
        ])
        .args(["--points", "4", "--json", "--workspace"])
        .arg(out.join("workspace.json"))
        .output()
        .unwrap();
    assert!(
        circle.status.success(),
        "{}",
        String::from_utf8_lossy(&circle.stderr)
    );
    let report: serde_json::Value = serde_json::from_slice(&circle.stdout).unwrap();
    let section = &report["workspace_section"];
    assert_eq!(section["z_mm"], -150.0, "{section}");
    assert!(f(&section["toward_tendon_max_mm"]) > 20.0, "{section}");
    assert_eq!(section["inner_mm"], 0.0, "{section}");
    assert_eq!(section["circle_fits"], true, "{section}");
    let bad = endonav()
        .args([
            "circle",
            "--policy",
            "assets/policies/pi2-free-sphere",
            "--workspace",
        ])
        .arg(out.join("workspace.png"))
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(2), "a PNG is not a workspace map");
    for (args, message) in [
        (["--pull-step-mm", "0"], "--pull-step-mm must be positive"),
        (
            ["--insert-step-mm=-1", "--json"],
            "--insert-step-mm must be positive",
        ),
    ] {
        let bad = endonav().arg("workspace").args(args).output().unwrap();
        assert_eq!(bad.status.code(), Some(2));
        assert!(String::from_utf8_lossy(&bad.stderr).contains(message));
    }
    let _ = std::fs::remove_dir_all(&out);
}

/// The default Fig. 8 circle is the largest the shipped map's sections hold with the circle
/// policy's 2 mm tolerance to spare on both edges (rounded down to the millimetre), and every
/// section of its training band holds its radius.
#[test]
fn the_default_circle_is_the_largest_that_fits_the_shipped_map_with_2_mm_to_spare() {
    use endonav::rl::env::FIG8_CIRCLE;
    let map: serde_json::Value = serde_json::from_slice(
        &std::fs::read(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/assets/workspace/workspace.json"
        ))
        .unwrap(),
    )
    .unwrap();
    // (z, innermost reach, outermost reach) over the two mapped directions (mm).
    let sections: Vec<(f64, f64, f64)> = map["sections"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|s| {
            let range = |k: &str| Some([s[k][0].as_f64()?, s[k][1].as_f64()?]);
            let (t, b) = (range("tendon_mm")?, range("between_mm")?);
            Some((s["z_mm"].as_f64()?, t[0].max(b[0]), t[1].min(b[1])))
        })
        .collect();
    let spare = 2.0;
    let largest = sections
        .iter()
        .filter(|(_, inner, outer)| outer - inner >= 2.0 * spare)
        .map(|(_, _, outer)| outer - spare)
        .fold(0.0, f64::max);
    let r = FIG8_CIRCLE.radius_mm;
    assert!(r <= largest && r > largest - 1.0, "largest {largest} mm");
    let at = |z: f64| {
        *sections
            .iter()
            .find(|s| (s.0 - z).abs() < 1e-9)
            .unwrap_or_else(|| panic!("no section at {z} mm"))
    };
    let (_, inner, outer) = at(FIG8_CIRCLE.z_mm);
    assert!(
        inner + spare <= r && r + spare <= outer,
        "{inner}..{outer} mm"
    );
    for dz in [-4.0, -2.0, 2.0, 4.0] {
        let (z, inner, outer) = at(FIG8_CIRCLE.z_mm + dz);
        assert!(
            inner < r && r < outer,
            "band section at {z} mm: {inner}..{outer}"
        );
    }
}
