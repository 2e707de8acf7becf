//! `train`, `eval`, `circle` and `plot` as a user drives them: the files a run folder
//! holds, resuming, Ctrl+C, the JSON shapes, and clear errors (exit code 2) on bad input.

mod common;
use common::{endonav, scratch};

use std::path::Path;
use std::process::Command;

fn ok(args: &[&str]) -> String {
    let (code, out, err) = endonav(args);
    assert_eq!(code, 0, "{args:?}: {err}");
    out
}

fn fails_with(args: &[&str], needle: &str) {
    let (code, _, err) = endonav(args);
    assert_eq!(code, 2, "{args:?} should fail with code 2: {err}");
    assert!(
        err.contains(needle),
        "{args:?}: '{err}' does not name '{needle}'"
    );
    assert!(!err.contains("panicked"), "{args:?} panicked: {err}");
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn metric_updates(run: &Path) -> Vec<u64> {
    let text = std::fs::read_to_string(run.join("metrics.csv")).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap();
    for name in [
        "global_step",
        "episodic_return",
        "episodic_length",
        "success_rate",
        "final_distance_mm",
        "value_loss",
        "policy_loss",
        "entropy",
        "approx_kl",
        "clipfrac",
        "explained_variance",
        "SPS",
    ] {
        assert!(
            header.split(',').any(|h| h == name),
            "no {name} in {header}"
        );
    }
    lines
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect()
}

const TINY: &str =
    "num_envs = 2\nnum_steps = 64\nminibatch_size = 64\nupdate_epochs = 1\ncheckpoint_every = 1\n";

#[test]
fn a_run_folder_resumes_and_plots() {
    let dir = scratch("run");
    let config = dir.join("tiny.toml");
    std::fs::write(&config, TINY).unwrap();
    let run = dir.join("run");
    let out = ok(&[
        "train",
        "--env",
        "pendulum",
        "--config",
        s(&config),
        "--out",
        s(&run),
        "--steps",
        "256",
    ]);
    assert!(out.contains("done after 2 updates"), "{out}");
    for f in [
        "run.json",
        "metrics.csv",
        "checkpoint/state.json",
        "checkpoint/model.bpk",
        "checkpoint/optimizer.bpk",
        "policy/policy.json",
        "policy/model.bpk",
        "training.png",
    ] {
        assert!(run.join(f).is_file(), "missing {f}");
    }
    assert_eq!(metric_updates(&run), vec![1, 2]);
    // The same folder again is refused rather than overwritten.
    fails_with(
        &[
            "train",
            "--env",
            "pendulum",
            "--out",
            s(&run),
            "--steps",
            "256",
        ],
        "--resume",
    );
    // Resuming continues the update count with a larger budget.
    let out = ok(&["train", "--resume", s(&run), "--steps", "512"]);
    assert!(out.contains("done after 4 updates"), "{out}");
    assert_eq!(metric_updates(&run), vec![1, 2, 3, 4]);
    // run.json says how the run was started and resumed, and from which build.
    let info: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("run.json")).unwrap()).unwrap();
    let command = |p: &serde_json::Value| -> Vec<String> {
        p["command"]
            .as_array()
            .unwrap()
            .iter()
            .map(|a| a.as_str().unwrap().to_string())
            .collect()
    };
    assert_eq!(command(&info["started"])[1..3], ["train", "--env"]);
    let resumed = info["resumed"].as_array().unwrap();
    assert_eq!(resumed.len(), 1);
    assert_eq!(
        command(&resumed[0])[1..],
        ["train", "--resume", s(&run), "--steps", "512"]
    );
    let commit = info["started"]["commit"].as_str().unwrap();
    assert!(
        commit == "unknown"
            || (commit.len() == 40 && commit.chars().all(|c| c.is_ascii_hexdigit())),
        "{commit}"
    );
    let png = dir.join("curves.png");
    ok(&[
        "plot",
        "--metrics",
        s(&run.join("metrics.csv")),
        "--out",
        s(&png),
    ]);
    assert_eq!(&std::fs::read(&png).unwrap()[..4], b"\x89PNG");
    fails_with(
        &[
            "plot",
            "--metrics",
            s(&dir.join("none.csv")),
            "--out",
            s(&png),
        ],
        "none.csv",
    );
    // A pendulum policy is not a navigation policy.
    fails_with(
        &[
            "eval",
            "--policy",
            s(&run.join("policy")),
            "--env",
            "free-cylinder",
            "--targets",
            "2",
        ],
        "observations",
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[cfg(unix)]
#[test]
fn ctrl_c_writes_a_checkpoint_that_resumes() {
    let dir = scratch("sigint");
    let config = dir.join("tiny.toml");
    std::fs::write(&config, TINY).unwrap();
    let run = dir.join("run");
    // The flag overrides the settings' checkpoint_every = 1.
    let child = Command::new(env!("CARGO_BIN_EXE_endonav"))
        .args([
            "train",
            "--env",
            "pendulum",
            "--config",
            s(&config),
            "--checkpoint-every",
            "1000",
            "--out",
            s(&run),
            "--steps",
            "100000000",
        ])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let start = std::time::Instant::now();
    while std::fs::read_to_string(run.join("metrics.csv")).map_or(0, |t| t.lines().count()) < 3 {
        assert!(start.elapsed().as_secs() < 120, "no progress");
        std::thread::sleep(std::time::Duration::from_millis(100));
    }
    assert!(
        !run.join("checkpoint").exists(),
        "no checkpoint before Ctrl+C at this interval"
    );
    Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success(), "exit {:?}", out.status);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("interrupted"), "{text}");
    let done = metric_updates(&run).len();
    assert!(run.join("checkpoint/state.json").is_file() && run.join("policy/model.bpk").is_file());
    // The rollout in flight left nothing behind: the statistics count the first observations
    // (one per environment) and one per step taken in the updates done, 2 × 64 each.
    let state: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("checkpoint/state.json")).unwrap())
            .unwrap();
    assert_eq!(state["global_step"], done as u64 * 128);
    let count = state["obs_norm"]["count"].as_f64().unwrap();
    assert!(
        (count - (2.0 + done as f64 * 128.0)).abs() < 1e-3,
        "count {count}"
    );
    let out = ok(&[
        "train",
        "--resume",
        s(&run),
        "--steps",
        &((done as u64 + 1) * 128).to_string(),
    ]);
    assert!(
        out.contains(&format!("done after {} updates", done + 1)),
        "{out}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_navigation_policy_trains_evaluates_and_follows_the_circle() {
    let dir = scratch("nav");
    let run = dir.join("run");
    // Two updates of the default settings (8 environments × 256 steps).
    let out = ok(&[
        "train",
        "--env",
        "free-cylinder",
        "--out",
        s(&run),
        "--steps",
        "4096",
        "--seed",
        "3",
    ]);
    assert!(out.contains("done after 2 updates"), "{out}");
    // On one thread instead of every core, the first update is the same, timing aside.
    let one = dir.join("one-thread");
    ok(&[
        "train",
        "--env",
        "free-cylinder",
        "--out",
        s(&one),
        "--steps",
        "4096",
        "--seed",
        "3",
        "--threads",
        "1",
        "--stop-after-updates",
        "1",
    ]);
    let row = |run: &Path| -> Vec<String> {
        let csv = std::fs::read_to_string(run.join("metrics.csv")).unwrap();
        let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
        let values = csv.lines().nth(1).unwrap().split(',');
        header
            .iter()
            .zip(values)
            .filter(|(h, _)| !matches!(**h, "wall_s" | "SPS"))
            .map(|(h, v)| format!("{h}={v}"))
            .collect()
    };
    assert_eq!(row(&one), row(&run));
    let meta: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("policy/policy.json")).unwrap())
            .unwrap();
    assert_eq!(meta["task"], "free-cylinder");
    assert_eq!(meta["tolerance_mm"], 3.0);
    assert_eq!(meta["obs_norm"]["mean"].as_array().unwrap().len(), 12);
    assert_eq!(meta["env"]["region"]["radius_mm"], 25.0);

    let policy = run.join("policy");
    let eval_dir = dir.join("eval");
    // Six targets at noise 0 and 30 %, with the given extra arguments, as JSON.
    let eval = |extra: &[&str]| -> serde_json::Value {
        let mut args = vec![
            "eval",
            "--policy",
            s(&policy),
            "--targets",
            "6",
            "--noise",
            "0,30",
            "--tolerances",
            "3,20,200",
            "--json",
        ];
        args.extend_from_slice(extra);
        serde_json::from_str(ok(&args).trim()).unwrap()
    };
    let v = eval(&["--out", s(&eval_dir)]);
    assert_eq!(v["targets"], 6);
    assert_eq!(v["region"]["shape"], "cylinder_side");
    let keys: Vec<&String> = v["noise"].as_object().unwrap().keys().collect();
    assert_eq!(keys, ["0", "30"]);
    let by_tol = v["noise"]["0"]["success_rate_by_tolerance"]
        .as_object()
        .unwrap();
    assert_eq!(by_tol.keys().collect::<Vec<_>>(), ["3", "20", "200"]);
    // A tolerance is met no later than a tighter one on the same targets and noise.
    let rate = |k: &str| by_tol[k].as_f64().unwrap();
    assert!(
        rate("3") <= rate("20") && rate("20") <= rate("200"),
        "{by_tol:?}"
    );
    assert!(
        v["noise"]["30"]["median_final_distance_mm"]
            .as_f64()
            .unwrap()
            > 0.0
    );
    for f in [
        "eval.json",
        "success_vs_tolerance.csv",
        "success_vs_tolerance.png",
        "final_distance.csv",
        "final_distance_density.png",
    ] {
        assert!(eval_dir.join(f).is_file(), "missing {f}");
    }
    // The same seed gives the same evaluation, on every core or on one.
    assert_eq!(v["noise"], eval(&[])["noise"]);
    assert_eq!(v["noise"], eval(&["--threads", "1"])["noise"]);

    let out = ok(&[
        "circle",
        "--policy",
        s(&policy),
        "--points",
        "3",
        "--out",
        s(&dir.join("circle")),
        "--json",
    ]);
    let c: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    let points = c["points"].as_array().unwrap();
    assert_eq!(points.len(), 3);
    // Each error is the distance from the planned point, on the circle, to the reached one.
    let vec3 = |v: &serde_json::Value| -> Vec<f64> {
        v.as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect()
    };
    let centre = vec3(&c["center_mm"]);
    let radius = c["radius_mm"].as_f64().unwrap();
    let mut errors: Vec<f64> = points
        .iter()
        .map(|p| {
            let (planned, reached) = (vec3(&p["planned_mm"]), vec3(&p["reached_mm"]));
            let from_centre =
                ((planned[0] - centre[0]).powi(2) + (planned[1] - centre[1]).powi(2)).sqrt();
            assert!((from_centre - radius).abs() < 1e-9 && (planned[2] - centre[2]).abs() < 1e-9);
            let distance = (0..3)
                .map(|i| (planned[i] - reached[i]).powi(2))
                .sum::<f64>()
                .sqrt();
            let error = p["error_mm"].as_f64().unwrap();
            assert!(
                (error - distance).abs() < 1e-9,
                "error {error} vs distance {distance}"
            );
            error
        })
        .collect();
    errors.sort_by(f64::total_cmp);
    assert_eq!(c["median_error_mm"].as_f64().unwrap(), errors[1]);
    assert!(dir.join("circle/circle.png").is_file());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bad_input_is_named_with_exit_code_2() {
    let dir = scratch("bad");
    fails_with(
        &[
            "train",
            "--env",
            "moon",
            "--out",
            s(&dir.join("r")),
            "--steps",
            "10",
        ],
        "moon",
    );
    fails_with(
        &["train", "--env", "pendulum", "--out", s(&dir.join("r"))],
        "--steps",
    );
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, "learning_rate = \"fast\"\n").unwrap();
    fails_with(
        &[
            "train",
            "--env",
            "pendulum",
            "--config",
            s(&bad),
            "--out",
            s(&dir.join("r")),
            "--steps",
            "10",
        ],
        "bad.toml",
    );
    std::fs::write(&bad, "num_envz = 3\n").unwrap();
    fails_with(
        &[
            "train",
            "--env",
            "pendulum",
            "--config",
            s(&bad),
            "--out",
            s(&dir.join("r")),
            "--steps",
            "10",
        ],
        "num_envz",
    );
    fails_with(&["eval", "--policy", s(&dir.join("nothing"))], "nothing");
    fails_with(
        &[
            "eval",
            "--policy",
            s(&dir.join("nothing")),
            "--noise",
            "1,x",
        ],
        "--noise",
    );
    fails_with(
        &[
            "eval",
            "--policy",
            s(&dir.join("nothing")),
            "--tolerances",
            "-3",
        ],
        "--tolerances",
    );
    let fake = dir.join("fake");
    std::fs::create_dir_all(&fake).unwrap();
    std::fs::write(fake.join("policy.json"), "{\"format\": 3}").unwrap();
    fails_with(&["eval", "--policy", s(&fake)], "policy.json");
    fails_with(
        &[
            "train",
            "--resume",
            s(&dir.join("nothing")),
            "--steps",
            "10",
        ],
        "run.json",
    );
    fails_with(
        &[
            "train",
            "--env",
            "free-cylinder",
            "--init-from",
            s(&fake),
            "--out",
            s(&dir.join("r")),
            "--steps",
            "10",
        ],
        "policy.json",
    );
    fails_with(
        &[
            "train",
            "--env",
            "pendulum",
            "--tolerance-mm",
            "-1",
            "--out",
            "x",
            "--steps",
            "1",
        ],
        "tolerance",
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// `eval --settle-steps`: the episode goes on after the tip enters a tolerance, so success
/// at any tolerance can only drop and episodes only lengthen; without the flag it is the
/// policy's own training value (0 for the shipped π1: the paper's episode).
#[test]
fn eval_counts_success_once_the_tip_has_settled() {
    let eval = |extra: &[&str]| -> serde_json::Value {
        let mut args = vec![
            "eval",
            "--policy",
            "assets/policies/pi1-free-cylinder",
            "--targets",
            "6",
            "--noise",
            "30",
            "--tolerances",
            "1,3,5",
            "--tolerance-mm",
            "5",
            "--json",
        ];
        args.extend_from_slice(extra);
        serde_json::from_str(&ok(&args)).unwrap()
    };
    let paper = eval(&[]);
    assert_eq!(paper["settle_steps"], 0);
    assert_eq!(paper["noise"], eval(&["--settle-steps", "0"])["noise"]);
    let settled = eval(&["--settle-steps", "3"]);
    assert_eq!(settled["settle_steps"], 3);
    let (p, q) = (&paper["noise"]["30"], &settled["noise"]["30"]);
    for tol in ["1", "3", "5"] {
        let rate = |r: &serde_json::Value| r["success_rate_by_tolerance"][tol].as_f64().unwrap();
        assert!(rate(q) <= rate(p), "{tol} mm: {q} against {p}");
    }
    assert!(q["mean_steps"].as_f64().unwrap() > p["mean_steps"].as_f64().unwrap());
    fails_with(
        &[
            "eval",
            "--policy",
            "assets/policies/pi1-free-cylinder",
            "--settle-steps",
            "-1",
        ],
        "settle-steps",
    );
}
