//! The shipped policies can be reproduced from the committed code: the command each
//! `run.json` records, run for its first 2 updates (`--stop-after-updates 2` leaves the
//! budget and so the learning-rate schedule alone), writes the first 2 rows of its
//! `metrics.csv` again, timing columns aside. That holds bit for bit on a machine with the
//! CPU features and platform the run recorded; elsewhere the test prints what differs
//! instead of failing. The README gives π1's recorded command, the `rl` module's docs
//! every policy's. The 1 mm π1 was trained in a chain of runs, each started from the one
//! before in `runs/`; those ship under its `links/`, and each link is rerun from the
//! committed copy of the one before it.

mod common;
use common::{endonav, scratch};

use endonav::rl::run_folder::read_run_info;
use endonav::util::Provenance;
use std::path::Path;

/// The columns that time the run rather than say what it computed.
const TIMING: [&str; 2] = ["wall_s", "SPS"];

/// `metrics.csv`'s first `n` rows with the timing columns taken out, as text.
fn rows_without_timing(path: &Path, n: usize) -> Vec<String> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    lines
        .take(n)
        .map(|l| {
            l.split(',')
                .zip(&header)
                .filter(|(_, h)| !TIMING.contains(h))
                .map(|(v, h)| format!("{h}={v}"))
                .collect::<Vec<_>>()
                .join(" ")
        })
        .collect()
}

#[test]
fn the_shipped_pi1_reproduces_its_first_two_updates() {
    reproduces("π1", "assets/policies/pi1-free-cylinder", "README.md");
}

#[test]
fn the_shipped_pi2_reproduces_its_first_two_updates() {
    reproduces("π2", "assets/policies/pi2-free-sphere", "src/rl/mod.rs");
}

#[test]
fn the_shipped_pi3_reproduces_its_first_two_updates() {
    reproduces(
        "π3",
        "assets/policies/pi3-stomach-retrained",
        "src/rl/mod.rs",
    );
}

#[test]
fn the_shipped_pi4_reproduces_its_first_two_updates() {
    reproduces("π4", "assets/policies/pi4-stomach-direct", "src/rl/mod.rs");
}

#[test]
fn the_deep_stomach_pi3_reproduces_its_first_two_updates() {
    reproduces(
        "π3 (stomach-deep)",
        "assets/policies/pi3-stomach-deep",
        "src/rl/stomach_deep.rs",
    );
}

#[test]
fn the_deep_stomach_pi4_reproduces_its_first_two_updates() {
    reproduces(
        "π4 (stomach-deep)",
        "assets/policies/pi4-stomach-deep",
        "src/rl/stomach_deep.rs",
    );
}

#[test]
fn the_deep_stomach_pi3_trained_on_to_1m_steps_reproduces_its_first_two_updates() {
    reproduces(
        "π3 (stomach-deep, 1 M)",
        "assets/policies/pi3-stomach-deep-1m",
        "src/rl/stomach_deep.rs",
    );
}

#[test]
fn the_deep_stomach_pi4_trained_on_to_1m_steps_reproduces_its_first_two_updates() {
    reproduces(
        "π4 (stomach-deep, 1 M)",
        "assets/policies/pi4-stomach-deep-1m",
        "src/rl/stomach_deep.rs",
    );
}

#[test]
fn the_deep_stomach_pi3_trained_on_to_1_5m_steps_reproduces_its_first_two_updates() {
    reproduces(
        "π3 (stomach-deep, 1.5 M)",
        "assets/policies/pi3-stomach-deep-1.5m",
        "src/rl/stomach_deep.rs",
    );
}

#[test]
fn the_deep_stomach_pi4_trained_on_to_1_5m_steps_reproduces_its_first_two_updates() {
    reproduces(
        "π4 (stomach-deep, 1.5 M)",
        "assets/policies/pi4-stomach-deep-1.5m",
        "src/rl/stomach_deep.rs",
    );
}

#[test]
fn the_shipped_fig8_circle_policy_reproduces_its_first_two_updates() {
    reproduces("fig8", "assets/policies/fig8-free-circle", "src/rl/mod.rs");
}

/// The 1 mm π1 of `rl::precise`, trained in a chain of runs each from the one before.
const PRECISE: &str = "assets/policies/pi1-precise";

/// The chain's runs before the last, in order; each ships under `PRECISE/links/`.
const PRECISE_LINKS: [&str; 5] = [
    "pi1-1mm-frozen-long",
    "pi1-1mm-depth-chained",
    "pi1-1mm-depth-strong",
    "pi1-1mm-settle",
    "pi1-1mm-settle-long",
];

#[test]
fn the_precise_pi1_reproduces_its_first_two_updates() {
    reproduces("precise π1", PRECISE, "src/rl/precise.rs");
}

#[test]
fn every_link_of_the_precise_pi1_s_chain_reproduces_its_first_two_updates() {
    for link in PRECISE_LINKS {
        reproduces(
            link,
            &format!("{PRECISE}/links/{link}"),
            "src/rl/precise.rs",
        );
    }
}

/// A chain's run was started from `runs/NAME/policy`, which ships as `PRECISE/links/NAME`;
/// any other policy path is used as recorded.
fn committed_init(recorded: &str) -> String {
    let link = recorded
        .strip_prefix("runs/")
        .and_then(|rest| rest.strip_suffix("/policy"));
    match link {
        Some(name) if PRECISE_LINKS.contains(&name) => format!("{PRECISE}/links/{name}"),
        _ => recorded.to_string(),
    }
}

/// Runs the command `policy`'s `run.json` records for 2 updates and compares the rows;
/// `docs` (a file of the repository) must give that command.
fn reproduces(name: &str, policy: &str, docs: &str) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let shipped = root.join(policy);
    let info = read_run_info(&shipped).unwrap_or_else(|e| panic!("{name} ships no run.json: {e}"));
    let started = info
        .started
        .unwrap_or_else(|| panic!("{name}'s run.json records no command"));
    let args: Vec<String> = started.command[1..].to_vec();

    let text = std::fs::read_to_string(root.join(docs)).unwrap();
    let command = format!("endonav {}", args.join(" "));
    assert!(
        text.contains(&command),
        "{docs} does not give {name}'s recorded command `{command}`"
    );

    let out = scratch(&format!("reproduce-{policy}").replace('/', "-"));
    let mut rerun = args.clone();
    let at = rerun.iter().position(|a| a == "--out").unwrap() + 1;
    rerun[at] = out.join("run").to_str().unwrap().into();
    if let Some(at) = rerun.iter().position(|a| a == "--init-from") {
        rerun[at + 1] = committed_init(&rerun[at + 1]);
    }
    rerun.extend(["--stop-after-updates".into(), "2".into()]);
    let rerun: Vec<&str> = rerun.iter().map(String::as_str).collect();
    let (code, _, err) = endonav(&rerun);
    assert_eq!(code, 0, "{rerun:?}: {err}");

    let want = rows_without_timing(&shipped.join("metrics.csv"), 2);
    let got = rows_without_timing(&out.join("run/metrics.csv"), 2);
    assert_eq!(got.len(), 2, "the rerun wrote {} rows", got.len());
    let machine = Provenance::current().differences(&started);
    let hardware: Vec<&String> = machine
        .iter()
        .filter(|d| !d.starts_with("commit"))
        .collect();
    if got != want && !hardware.is_empty() {
        eprintln!(
            "{name}'s first 2 rows differ here; this machine is not the one it was trained on ({}):\n  shipped {want:?}\n  here    {got:?}",
            machine.join("; ")
        );
        return;
    }
    assert_eq!(
        got,
        want,
        "{name}'s first 2 updates do not reproduce ({}): the code they depend on changed since it was trained; retrain it with its recorded command",
        machine.join("; ")
    );
    let _ = std::fs::remove_dir_all(&out);
}
