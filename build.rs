//! Records the commit the binary is built from, and whether the tree had changes, for the
//! provenance that `train` writes into `run.json` (`util::provenance`). Outside a git
//! checkout (a source tarball) both are "unknown".

use std::process::Command;

fn git(args: &[&str]) -> Option<String> {
    let out = Command::new("git").args(args).output().ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}

fn main() {
    let commit = git(&["rev-parse", "HEAD"]).unwrap_or_else(|| "unknown".into());
    let dirty = match git(&["status", "--porcelain", "--untracked-files=no"]) {
        Some(s) if s.is_empty() => "false",
        Some(_) => "true",
        None => "unknown",
    };
    println!("cargo:rustc-env=ENDONAV_COMMIT={commit}");
    println!("cargo:rustc-env=ENDONAV_DIRTY={dirty}");
    // A commit, a checkout or an edit changes what the lines above print.
    for path in [".git/HEAD", ".git/index", ".git/refs", "src", "Cargo.toml"] {
        println!("cargo:rerun-if-changed={path}");
    }
}
