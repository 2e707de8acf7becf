//! Recordings and `endonav replay`: an autotest session (teleoperation, the mouse spring, a
//! policy run to a clicked target) and an evaluation episode replay to the recorded tip
//! trajectory bit for bit; live training replays by its slice schedule; frames come out as
//! PNGs and as a GIF; a damaged file, one of another version and a file that is not a
//! recording are refused with exit code 2.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

fn endonav() -> Command {
    Command::new(env!("CARGO_BIN_EXE_endonav"))
}

fn replay_json(file: &Path, extra: &[&str]) -> serde_json::Value {
    let out = endonav()
        .arg("replay")
        .arg(file)
        .args(extra)
        .arg("--json")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "replay {}: {}",
        file.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

/// Runs an autotest script headless into `out`; returns its report.
fn autotest(script: &Path, out: &Path) -> serde_json::Value {
    let status = endonav()
        .arg("--autotest")
        .arg(script)
        .arg("--out")
        .arg(out)
        .arg("--headless")
        .output()
        .unwrap();
    assert!(
        status.status.success(),
        "{}",
        String::from_utf8_lossy(&status.stderr)
    );
    serde_json::from_slice(&std::fs::read(out.join("autotest.json")).unwrap()).unwrap()
}

#[test]
fn an_autotest_session_replays_bit_for_bit() {
    let dir = common::scratch("replay-session");
    let script = dir.join("session.txt");
    std::fs::write(
        &script,
        "size 640 400\nmode teleop\nframes 2\ngrab-point 0,0,-112\ndrag-point -20,15,-112\n\
         frames 30\nrelease\nhold Q+ArrowUp 20\nmode policy\nclick-point 0,25,-150\nwait-policy 128\n",
    )
    .unwrap();
    let report = autotest(&script, &dir.join("out"));
    let recording = PathBuf::from(report["recordings"][0].as_str().unwrap());
    let text = std::fs::read_to_string(&recording).unwrap();
    assert!(
        text.contains("\"forces_n\""),
        "the spring's forces are recorded"
    );
    let log = report["log"].as_array().unwrap();
    let final_tip = &log.last().unwrap()["tip_mm"];
    let r = replay_json(&recording, &[]);
    assert_eq!(r["matches_recording"], true, "{r}");
    assert_eq!(r["max_tip_deviation_mm"], 0.0);
    let steps = log.last().unwrap()["sim_steps"].as_u64().unwrap();
    assert!(r["steps"].as_u64().unwrap() >= steps, "{r}");
    // The autotest's log rounds to 0.1 µm.
    for k in 0..3 {
        let (a, b) = (
            r["final_tip_mm"][k].as_f64().unwrap(),
            final_tip[k].as_f64().unwrap(),
        );
        assert!((a - b).abs() < 1e-3, "final tip {a} replayed, {b} logged");
    }

    // The app's "open recording" plays it back through the frame loop, bit for bit: one
    // control step a frame from the frame that opens it, and the frame after the last
    // step ends it.
    let play = dir.join("play.txt");
    let frames = r["steps"].as_u64().unwrap();
    std::fs::write(
        &play,
        format!(
            "size 640 400\nopen-recording {}\nframes {frames}\n",
            recording.display()
        ),
    )
    .unwrap();
    let played = autotest(&play, &dir.join("play"));
    let last = played["log"].as_array().unwrap().last().unwrap().clone();
    assert!(
        last["status"].as_str().unwrap().contains("bit for bit"),
        "{}",
        last["status"]
    );
    assert_eq!(last["tip_mm"], *final_tip);

    // Frames: every 40th step as PNG, and the whole replay as a GIF.
    let frames = dir.join("frames");
    replay_json(
        &recording,
        &[
            "--out",
            frames.to_str().unwrap(),
            "--every",
            "40",
            "--width",
            "160",
            "--height",
            "120",
        ],
    );
    let pngs = std::fs::read_dir(&frames).unwrap().count();
    assert_eq!(pngs as u64, r["steps"].as_u64().unwrap().div_ceil(40));
    let gif = dir.join("gif");
    replay_json(
        &recording,
        &[
            "--out",
            gif.to_str().unwrap(),
            "--gif",
            "--every",
            "10",
            "--width",
            "160",
            "--height",
            "120",
        ],
    );
    let bytes = std::fs::read(gif.join("replay.gif")).unwrap();
    assert!(bytes.starts_with(b"GIF89a") && bytes.len() > 1000);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn an_evaluation_episode_replays_bit_for_bit_and_bad_files_are_refused() {
    let dir = common::scratch("replay-eval");
    let recs = dir.join("recs");
    let out = endonav()
        .args([
            "eval",
            "--policy",
            "assets/policies/pi1-free-cylinder",
            "--targets",
            "1",
            "--noise",
            "30",
            "--seed",
            "77",
            "--json",
            "--record",
        ])
        .arg(&recs)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let file = recs.join("noise-30-target-00000.json");
    let r = replay_json(&file, &[]);
    assert_eq!(r["matches_recording"], true, "{r}");

    let text = std::fs::read_to_string(&file).unwrap();
    // Edited in place, so that only the one number differs from what was written.
    let target = text.find("\"target_mm\":[").unwrap() + "\"target_mm\":[".len();
    let end = target + text[target..].find(',').unwrap();
    let damaged = dir.join("damaged.json");
    std::fs::write(&damaged, format!("{}12.5{}", &text[..target], &text[end..])).unwrap();
    let mut json: serde_json::Value = serde_json::from_str(&text).unwrap();
    json["version"] = serde_json::json!(99);
    let newer = dir.join("newer.json");
    std::fs::write(&newer, json.to_string()).unwrap();
    let cases = [
        (damaged, "checksum does not match"),
        (newer, "format version 99"),
        (
            PathBuf::from("assets/configs/navigation.toml"),
            "not a recording",
        ),
        (dir.join("missing.json"), "cannot read it"),
    ];
    for (path, message) in cases {
        let out = endonav().arg("replay").arg(&path).output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{}: {stderr}", path.display());
        assert!(stderr.contains(message), "{}: {stderr}", path.display());
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// Live training in an autotest (a run from scratch, then one retraining the loaded policy)
/// is recorded by its slice schedule, and `endonav replay` reproduces the first training
/// environment's tip after every frame bit for bit; a schedule off by one slice does not.
#[test]
fn live_training_replays_by_its_slice_schedule() {
    let dir = common::scratch("replay-training");
    let script = dir.join("training.txt");
    std::fs::write(
        &script,
        "size 320 200\nframes 2\ntrain-scratch 30\nframes 2\ntrain 20\n",
    )
    .unwrap();
    let report = autotest(&script, &dir.join("out"));
    let file = PathBuf::from(report["recordings"][0].as_str().unwrap());
    let mut recording: endonav::rl::recording::Recording =
        serde_json::from_str(&std::fs::read_to_string(&file).unwrap()).unwrap();
    let runs = &recording.training;
    assert_eq!(runs.len(), 2, "two training runs recorded");
    assert_eq!(runs[0].init_policy, None);
    assert!(
        runs[1].init_policy.is_some(),
        "the retraining names its policy"
    );
    assert!(runs[0].slices.len() >= 30 && runs[1].slices.len() >= 20);
    let frames = runs[0].slices.len() + runs[1].slices.len();

    let r = replay_json(&file, &[]);
    assert_eq!(r["matches_recording"], true, "{r}");
    assert_eq!(r["training_frames"].as_u64(), Some(frames as u64), "{r}");

    // The first run with its first frame given one slice more is another run.
    recording.training.truncate(1);
    recording.training[0].slices[0] += 1;
    let shifted = endonav::rl::recording::replay_training(&recording, &|_| unreachable!()).unwrap();
    assert!(!shifted.matches, "a shifted schedule must not match");
    assert!(shifted.max_tip_deviation_mm > 0.0);
    let _ = std::fs::remove_dir_all(&dir);
}

/// A recording written by an earlier build (the page's example, recorded at 1ef2478, before
/// fields with defaults were added to the settings it holds) still loads and replays to
/// its recorded tip trajectory bit for bit.
#[test]
fn a_recording_from_an_earlier_build_replays() {
    let r = replay_json(Path::new("web/example-recording.json"), &[]);
    assert_eq!(r["matches_recording"], true, "{r}");
    assert_eq!(r["steps"], 21, "{r}");
}
