//! `endonav path` as a user drives it: a points file as spreadsheets and other tools write
//! them (header, semicolons, CRLF, comments) is followed in order, every error is the
//! distance from the point in the file to the tip, and bad files are named with exit
//! code 2. The default policy (π1) follows the README's square within its tolerance.

mod common;
use common::{endonav, scratch};

fn vec3(v: &serde_json::Value) -> [f64; 3] {
    let a: Vec<f64> = v
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    [a[0], a[1], a[2]]
}

#[test]
fn a_points_file_is_followed_in_order_and_reported() {
    let dir = scratch("path");
    let file = dir.join("points.csv");
    let points = [
        [20.0, 0.0, -150.0],
        [0.0, 25.0, -140.0],
        [-15.0, -10.0, -165.0],
        [10.0, -20.0, -150.0],
    ];
    let mut text = String::from("X;Y;Z\r\n# four points, mm\r\n");
    for p in &points {
        text.push_str(&format!("{};{};{}\r\n", p[0], p[1], p[2]));
    }
    std::fs::write(&file, text).unwrap();
    let out_dir = dir.join("out");
    let (code, out, err) = endonav(&[
        "path",
        "--points",
        file.to_str().unwrap(),
        "--out",
        out_dir.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let report: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    let rows = report["points"].as_array().unwrap();
    assert_eq!(rows.len(), points.len());
    let tolerance = report["tolerance_mm"].as_f64().unwrap();
    let mut errors = Vec::new();
    for (row, p) in rows.iter().zip(&points) {
        assert_eq!(vec3(&row["planned_mm"]), *p, "the file's points, in order");
        let reached = vec3(&row["reached_mm"]);
        let distance = (0..3)
            .map(|i| (p[i] - reached[i]).powi(2))
            .sum::<f64>()
            .sqrt();
        let error = row["error_mm"].as_f64().unwrap();
        assert!((error - distance).abs() < 1e-9, "{error} vs {distance}");
        assert_eq!(row["success"] == true, error <= tolerance, "{row}");
        errors.push(error);
    }
    errors.sort_by(f64::total_cmp);
    let median = 0.5 * (errors[1] + errors[2]);
    assert!((report["median_error_mm"].as_f64().unwrap() - median).abs() < 1e-12);
    assert_eq!(report["max_error_mm"].as_f64().unwrap(), errors[3]);
    for f in ["path.json", "path.csv", "path.png"] {
        assert!(out_dir.join(f).is_file(), "missing {f}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bad_points_files_are_named_with_exit_code_2() {
    let dir = scratch("path-bad");
    let cases = [
        ("two.csv", "x,y,z\n1,2,-150\n3,4\n", "line 3"),
        ("empty.csv", "x,y,z\n\n# nothing\n", "no points"),
        ("nan.csv", "0,0,-150\n0,nan,-150\n", "line 2"),
        ("far.csv", "0,0,-1e9\n", "line 1"),
    ];
    for (name, text, needle) in cases {
        let file = dir.join(name);
        std::fs::write(&file, text).unwrap();
        let (code, _, err) = endonav(&["path", "--points", file.to_str().unwrap()]);
        assert_eq!(code, 2, "{name}: {err}");
        assert!(err.contains(needle) && err.contains(name), "{name}: {err}");
        assert!(!err.contains("panicked"), "{name}: {err}");
    }
    let (code, _, err) = endonav(&["path", "--points", "no/such/file.csv"]);
    assert!(code == 2 && err.contains("no/such/file.csv"), "{err}");
    let file = dir.join("ok.csv");
    std::fs::write(&file, "0,0,-150\n").unwrap();
    let (code, _, err) = endonav(&[
        "path",
        "--points",
        file.to_str().unwrap(),
        "--policy",
        "no/such/policy",
    ]);
    assert!(code == 2 && err.contains("no/such/policy"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}

/// The README's example with the default policy: π1 moves on at its 3 mm tolerance, so at
/// least half of the square's points must be reached within it (a median error inside
/// the tolerance). With π2, the old default, every point was left up to 20 mm off.
#[test]
fn the_default_policy_follows_the_readme_square_within_its_tolerance() {
    let (code, out, err) = endonav(&["path", "--points", "assets/paths/square.csv", "--json"]);
    assert_eq!(code, 0, "{err}");
    let report: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    let policy = report["policy"].as_str().unwrap();
    assert!(policy.ends_with("pi1-free-cylinder"), "{policy}");
    let tolerance = report["tolerance_mm"].as_f64().unwrap();
    assert_eq!(tolerance, 3.0);
    let median = report["median_error_mm"].as_f64().unwrap();
    assert!(median <= tolerance, "median error {median} mm");
}
