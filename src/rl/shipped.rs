//! The files endonav ships under `assets/` that the program itself reads: the stomach wall
//! and its reachable-wall cache, and the scenes' policies. The commands, the desktop app and
//! the Python module have them built in. The browser build does not: the page fetches each
//! file from beside the bundle (`web/index.html` copies them there) the first time a scene
//! needs it and hands it over (`provide`, in that build only), so the download a page
//! starts with stays small (the wall and the four policies are 2.4 MB, more than a third of
//! the bundle they would be in). A file is named by its path under `assets/`, as [`policy_files`] and
//! [`STOMACH_FILES`] give them.

/// The shipped stomach's wall and reachable-wall cache (of the `stomach` task, the app's
/// stomach scene), by their paths under `assets/`.
pub const STOMACH_FILES: [&str; 2] = ["stomach/stomach.obj", "stomach/stomach.obj.reach.json"];

/// The shipped stomach's reachable-wall cache of the `stomach-deep` task.
pub const STOMACH_DEEP_REACH: &str = "stomach/stomach.obj.reach-deep.json";

/// A shipped policy's `policy.json` and `model.bpk`, by their paths under `assets/`.
pub fn policy_files(name: &str) -> [String; 2] {
    [
        format!("policies/{name}/policy.json"),
        format!("policies/{name}/model.bpk"),
    ]
}

/// A shipped file's bytes, or why this build does not have it (the browser build before
/// the page fetched it).
pub fn bytes(path: &str) -> Result<&'static [u8], String> {
    file(path).ok_or_else(|| format!("assets/{path} is not loaded"))
}

/// A shipped text file, or why it cannot be read.
pub fn text(path: &str) -> Result<&'static str, String> {
    std::str::from_utf8(bytes(path)?).map_err(|e| format!("assets/{path}: {e}"))
}

/// Whether every one of `paths` is at hand.
pub fn has_all<S: AsRef<str>>(paths: &[S]) -> bool {
    paths.iter().all(|p| file(p.as_ref()).is_some())
}

#[cfg(not(target_arch = "wasm32"))]
macro_rules! built_in {
    ($($path:literal),* $(,)?) => {
        &[$(($path, include_bytes!(concat!("../../assets/", $path)).as_slice())),*]
    };
}

/// Every shipped file the program reads, built in (not in the browser build).
#[cfg(not(target_arch = "wasm32"))]
static BUILT_IN: &[(&str, &[u8])] = built_in!(
    "stomach/stomach.obj",
    "stomach/stomach.obj.reach.json",
    "stomach/stomach.obj.reach-deep.json",
    "policies/pi1-free-cylinder/policy.json",
    "policies/pi1-free-cylinder/model.bpk",
    "policies/pi2-free-sphere/policy.json",
    "policies/pi2-free-sphere/model.bpk",
    "policies/pi3-stomach-retrained/policy.json",
    "policies/pi3-stomach-retrained/model.bpk",
    "policies/pi3-stomach-deep-1.5m/policy.json",
    "policies/pi3-stomach-deep-1.5m/model.bpk",
    "policies/fig8-free-circle/policy.json",
    "policies/fig8-free-circle/model.bpk",
);

/// The files the page fetched so far (the browser build).
#[cfg(target_arch = "wasm32")]
static FETCHED: std::sync::Mutex<Vec<(String, &'static [u8])>> = std::sync::Mutex::new(Vec::new());

/// A shipped file's bytes, or `None` when this build does not have it (the browser build
/// before the page fetched it).
#[cfg(not(target_arch = "wasm32"))]
pub fn file(path: &str) -> Option<&'static [u8]> {
    BUILT_IN.iter().find(|(p, _)| *p == path).map(|(_, b)| *b)
}

/// A shipped file's bytes, or `None` when this build does not have it (the browser build
/// before the page fetched it).
#[cfg(target_arch = "wasm32")]
pub fn file(path: &str) -> Option<&'static [u8]> {
    let fetched = FETCHED.lock().unwrap_or_else(|p| p.into_inner());
    fetched.iter().find(|(p, _)| p == path).map(|(_, b)| *b)
}

/// Hands over a file the page fetched. The bytes live as long as the program, as built-in
/// ones do. (Natively every file is built in, and nothing calls this.)
#[cfg(target_arch = "wasm32")]
pub fn provide(path: &str, bytes: Vec<u8>) {
    let mut fetched = FETCHED.lock().unwrap_or_else(|p| p.into_inner());
    if !fetched.iter().any(|(p, _)| p == path) {
        fetched.push((path.to_string(), Vec::leak(bytes)));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_shipped_policy_and_the_stomach_are_built_in() {
        use crate::rl::Task;
        let tasks = [
            Task::FreeCylinder,
            Task::FreeSphere,
            Task::Stomach,
            Task::StomachDeep,
            Task::FreeCircle,
        ];
        for name in tasks.iter().filter_map(|t| t.shipped_policy()) {
            assert!(has_all(&policy_files(name)), "{name}");
        }
        assert!(has_all(&STOMACH_FILES));
        assert!(has_all(&[STOMACH_DEEP_REACH]));
        assert!(text(STOMACH_FILES[0]).unwrap().contains("\nf "));
        assert_eq!(file("policies/none/model.bpk"), None);
    }

    #[test]
    fn the_page_copies_every_built_in_file_beside_its_bundle() {
        let page = include_str!("../../web/index.html");
        for (path, _) in BUILT_IN {
            let dir = path.rsplit_once('/').map_or("", |(d, _)| d);
            let link = format!(
                r#"rel="copy-file" href="../assets/{path}" data-target-path="assets/{dir}""#
            );
            assert!(page.contains(&link), "web/index.html does not copy {path}");
        }
    }
}
