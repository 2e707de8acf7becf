//! The layers and the files' import graph, read from the sources.
//!
//! Layers go one way: `util` ← `sim` ← `rl` ← `render` (plain data, knows neither sim nor
//! rl) ← `app` ← `cli` / `main` ← `pybind` (the Python extension, above everything). Beside them, `validate` (the independent references the
//! FEM is checked against) may use `util` and the simulator's configuration types
//! (`sim::config`) and nothing else of the crate, so it shares no FEM code; only `cli` may
//! use it. Every `crate::…`, `super::…` and `self::…` path in a file
//! (in `use` statements, braces expanded, and inline in code) is resolved to the file that
//! defines it, following `pub use` re-exports of folder modules. A path into a forbidden
//! layer fails, and so does any cycle between files. External crates are checked by name:
//! the simulator uses no GPU, window, UI or learning crate; the learning code no GPU or UI
//! crate; the renderer no learning or UI-shell crate; the references no crate but nalgebra.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

const LAYERS: [&str; 8] = [
    "util", "sim", "validate", "rl", "render", "app", "cli", "pybind",
];

/// The layers each layer must not reach.
fn forbidden(layer: &str) -> &'static [&'static str] {
    match layer {
        "util" => &["sim", "validate", "rl", "render", "app", "cli", "pybind"],
        "sim" => &["validate", "rl", "render", "app", "cli", "pybind"],
        // Its `sim` paths are limited to `sim::config` by `validate_uses_only_sim_config`.
        "validate" => &["rl", "render", "app", "cli", "pybind"],
        "rl" => &["validate", "render", "app", "cli", "pybind"],
        "render" => &["sim", "validate", "rl", "app", "cli", "pybind"],
        "app" => &["validate", "cli", "pybind"],
        "cli" | "top" => &["pybind"],
        _ => &[],
    }
}

/// One source file: its module path from the crate root and its code without comments,
/// string literals or its `#[cfg(test)]` module.
struct Source {
    file: PathBuf,
    module: Vec<String>,
    code: String,
}

fn src_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

fn sources() -> Vec<Source> {
    let mut files = Vec::new();
    collect_rs(&src_dir().join(""), &mut files);
    files.sort();
    files
        .into_iter()
        .filter_map(|file| {
            let rel = file.strip_prefix(src_dir()).unwrap().to_path_buf();
            let module = module_of(&rel)?;
            let text = std::fs::read_to_string(&file).unwrap();
            Some(Source {
                file: rel,
                module,
                code: strip(&text),
            })
        })
        .collect()
}

fn collect_rs(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            collect_rs(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// `sim/world/mod.rs` → `[sim, world]`; `lib.rs` → `[]`; the binaries' files → `None`.
fn module_of(rel: &Path) -> Option<Vec<String>> {
    let parts: Vec<String> = rel
        .iter()
        .map(|p| p.to_string_lossy().into_owned())
        .collect();
    if parts.len() == 1 {
        return (parts[0] == "lib.rs").then(Vec::new);
    }
    let mut module = parts;
    let last = module.pop().unwrap();
    if last != "mod.rs" {
        module.push(last.trim_end_matches(".rs").to_string());
    }
    Some(module)
}

/// The file that defines module `module`, if there is one.
fn file_of(module: &[String]) -> Option<PathBuf> {
    if module.is_empty() {
        return Some(PathBuf::from("lib.rs"));
    }
    let joined: PathBuf = module.iter().collect();
    let flat = joined.with_extension("rs");
    let folder = joined.join("mod.rs");
    [flat, folder]
        .into_iter()
        .find(|f| src_dir().join(f).is_file())
}

/// Code without comments, string and char literals, and without the trailing
/// `#[cfg(test)]` module (its `super::*` is the file itself).
fn strip(text: &str) -> String {
    let text = match text.find("#[cfg(test)]\nmod ") {
        Some(i) => &text[..i],
        None => text,
    };
    let mut out = String::with_capacity(text.len());
    let b = text.as_bytes();
    let mut i = 0;
    while i < b.len() {
        if b[i..].starts_with(b"//") {
            while i < b.len() && b[i] != b'\n' {
                i += 1;
            }
        } else if b[i..].starts_with(b"/*") {
            i += 2;
            while i + 1 < b.len() && !b[i..].starts_with(b"*/") {
                i += 1;
            }
            i += 2;
        } else if b[i] == b'"' {
            i += 1;
            while i < b.len() && b[i] != b'"' {
                i += if b[i] == b'\\' { 2 } else { 1 };
            }
            i += 1;
            out.push_str("\"\"");
        } else if b[i..].starts_with(b"'\"'") {
            i += 3;
        } else {
            out.push(b[i] as char);
            i += 1;
        }
    }
    out
}

/// The paths of a `use` tree, braces expanded: `super::{a::B, c}` → `super::a::B`,
/// `super::c`.
fn expand_use(tree: &str) -> Vec<String> {
    // One space between words, none around the punctuation of the tree.
    let mut tree = tree.split_whitespace().collect::<Vec<_>>().join(" ");
    for p in ["::", "{", "}", ","] {
        tree = tree
            .replace(&format!(" {p}"), p)
            .replace(&format!("{p} "), p);
    }
    let Some(open) = tree.find('{') else {
        let path = tree.split(" as ").next().unwrap_or("").trim();
        return vec![path.trim_end_matches("::self").to_string()];
    };
    let prefix = &tree[..open];
    let inner = &tree[open + 1..tree.rfind('}').unwrap_or(tree.len())];
    let mut parts = Vec::new();
    let (mut depth, mut start) = (0, 0);
    for (i, c) in inner.char_indices() {
        match c {
            '{' => depth += 1,
            '}' => depth -= 1,
            ',' if depth == 0 => {
                parts.push(&inner[start..i]);
                start = i + 1;
            }
            _ => {}
        }
    }
    parts.push(&inner[start..]);
    parts
        .into_iter()
        .filter(|p| !p.is_empty())
        .flat_map(|p| {
            if p == "self" {
                vec![prefix.trim_end_matches("::").to_string()]
            } else {
                expand_use(&format!("{prefix}{p}"))
            }
        })
        .collect()
}

/// Every path a file names: its `use` trees (with whether they are `pub use`) and the
/// `crate::`/`super::`/`self::` paths inline in its code.
fn paths_in(code: &str) -> Vec<(String, bool)> {
    let mut out = Vec::new();
    let mut rest = code;
    let mut outside_use = String::new();
    while let Some(i) = find_word(rest, "use") {
        let is_pub =
            rest[..i].trim_end().ends_with("pub") || rest[..i].trim_end().ends_with("pub(crate)");
        outside_use.push_str(&rest[..i]);
        let Some(end) = rest[i..].find(';') else {
            break;
        };
        for p in expand_use(&rest[i + 3..i + end]) {
            out.push((p, is_pub));
        }
        rest = &rest[i + end + 1..];
    }
    outside_use.push_str(rest);
    let chars: Vec<char> = outside_use.chars().collect();
    let text: String = chars.iter().collect();
    for start in ["crate::", "super::", "self::"] {
        let mut from = 0;
        while let Some(k) = text[from..].find(start) {
            let at = from + k;
            let before = text[..at].chars().next_back();
            from = at + start.len();
            if before.is_some_and(|c| c.is_alphanumeric() || c == '_' || c == ':') {
                continue;
            }
            let path: String = text[at..]
                .chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_' || *c == ':')
                .collect();
            out.push((path.trim_end_matches(':').to_string(), false));
        }
    }
    out
}

/// Byte index of `word` standing alone (a keyword, not part of a name).
fn find_word(text: &str, word: &str) -> Option<usize> {
    let mut from = 0;
    while let Some(k) = text[from..].find(word) {
        let at = from + k;
        let before = text[..at].chars().next_back();
        let after = text[at + word.len()..].chars().next();
        let alone = |c: Option<char>| !c.is_some_and(|c| c.is_alphanumeric() || c == '_');
        if alone(before) && alone(after) {
            return Some(at);
        }
        from = at + word.len();
    }
    None
}

/// The absolute segments of `path` named in module `module` (`None`: an external crate).
fn absolute(path: &str, module: &[String]) -> Option<Vec<String>> {
    let segs: Vec<&str> = path.split("::").filter(|s| !s.is_empty()).collect();
    let mut abs: Vec<String>;
    let mut rest = &segs[..];
    match segs.first()? {
        &"crate" => {
            abs = Vec::new();
            rest = &segs[1..];
        }
        &"super" | &"self" => {
            abs = module.to_vec();
            while let Some(s) = rest.first() {
                match *s {
                    "super" => {
                        abs.pop()?;
                    }
                    "self" => {}
                    _ => break,
                }
                rest = &rest[1..];
            }
        }
        first => {
            // A name relative to this module: one of its child modules, or a crate.
            let mut child = module.to_vec();
            child.push(first.to_string());
            file_of(&child)?;
            abs = module.to_vec();
        }
    }
    abs.extend(rest.iter().map(|s| s.to_string()));
    Some(abs)
}

/// What a folder module re-exports: item name → the absolute path it comes from.
type Reexports = BTreeMap<Vec<String>, BTreeMap<String, Vec<String>>>;

fn reexports(sources: &[Source]) -> Reexports {
    let mut map = Reexports::new();
    for s in sources {
        for (path, is_pub) in paths_in(&s.code) {
            if !is_pub {
                continue;
            }
            if let Some(abs) = absolute(&path, &s.module) {
                let name = abs.last().cloned().unwrap_or_default();
                map.entry(s.module.clone()).or_default().insert(name, abs);
            }
        }
    }
    map
}

/// The file that defines what `abs` names: the deepest module file on the path, through
/// re-exports of folder modules.
fn resolve(abs: &[String], reexports: &Reexports, depth: usize) -> Option<PathBuf> {
    let mut deepest = None;
    for n in (0..=abs.len()).rev() {
        if let Some(f) = file_of(&abs[..n]) {
            deepest = Some((n, f));
            break;
        }
    }
    let (n, file) = deepest?;
    if n < abs.len() && depth < 8 {
        let item = &abs[n];
        if let Some(target) = reexports.get(&abs[..n]).and_then(|m| m.get(item)) {
            let mut next = target.clone();
            next.extend(abs[n + 1..].iter().cloned());
            if next != abs {
                return resolve(&next, reexports, depth + 1);
            }
        }
    }
    Some(file)
}

fn layer_of(file: &Path) -> String {
    file.iter()
        .next()
        .map(|p| p.to_string_lossy().into_owned())
        .filter(|p| LAYERS.contains(&p.as_str()))
        .unwrap_or_else(|| "top".into())
}

/// The dependency edges between files (a folder module's own `pub mod` and `pub use`
/// lines are its table of contents, not a dependency).
fn edges(sources: &[Source]) -> BTreeMap<PathBuf, BTreeSet<PathBuf>> {
    let reexports = reexports(sources);
    let mut graph: BTreeMap<PathBuf, BTreeSet<PathBuf>> = BTreeMap::new();
    for s in sources {
        let node = graph.entry(s.file.clone()).or_default();
        for (path, is_pub) in paths_in(&s.code) {
            if is_pub {
                continue;
            }
            let Some(abs) = absolute(&path, &s.module) else {
                continue;
            };
            if let Some(target) = resolve(&abs, &reexports, 0)
                && target != s.file
            {
                node.insert(target);
            }
        }
    }
    graph
}

#[test]
fn no_layer_reaches_a_layer_above_it() {
    let sources = sources();
    assert!(sources.len() > 40, "only {} source files", sources.len());
    let mut problems = Vec::new();
    for s in &sources {
        let layer = layer_of(&s.file);
        for (path, _) in paths_in(&s.code) {
            let Some(abs) = absolute(&path, &s.module) else {
                continue;
            };
            if let Some(target) = abs.first()
                && forbidden(&layer).contains(&target.as_str())
            {
                problems.push(format!("{}: {path}", s.file.display()));
            }
        }
    }
    assert!(
        problems.is_empty(),
        "paths into a layer above:\n{}",
        problems.join("\n")
    );
}

#[test]
fn validate_uses_only_sim_config() {
    // The references must not share the FEM's code: of the simulator, only its settings.
    let sources = sources();
    let reexports = reexports(&sources);
    let allowed = PathBuf::from("sim/config.rs");
    let (mut problems, mut seen) = (Vec::new(), 0);
    for s in sources.iter().filter(|s| layer_of(&s.file) == "validate") {
        for (path, _) in paths_in(&s.code) {
            let Some(abs) = absolute(&path, &s.module) else {
                continue;
            };
            if abs.first().is_none_or(|l| l != "sim") {
                continue;
            }
            seen += 1;
            let target = resolve(&abs, &reexports, 0);
            if target.as_ref() != Some(&allowed) {
                problems.push(format!("{}: {path} ({target:?})", s.file.display()));
            }
        }
    }
    // The references do read the simulator's settings: a check that sees none is blind.
    assert!(seen > 0, "no sim path found in validate");
    assert!(
        problems.is_empty(),
        "validate reaches into the simulator beyond sim::config:\n{}",
        problems.join("\n")
    );
}

#[test]
fn the_checker_sees_a_forbidden_path_and_a_cycle() {
    // The checks themselves, on code they must refuse: a path through `super::super`
    // into the CLI, and two files that use each other.
    let module: Vec<String> = vec!["app".into(), "core".into()];
    let abs = absolute("super::super::cli::CliError", &module).unwrap();
    assert_eq!(abs.first().map(String::as_str), Some("cli"));
    let uses = paths_in(
        "use super::{scenes::{self, Loaded}, ui::AppUi};\nfn f() { crate::rl::Task::parse(x) }",
    );
    let names: Vec<&str> = uses.iter().map(|(p, _)| p.as_str()).collect();
    assert_eq!(
        names,
        [
            "super::scenes",
            "super::scenes::Loaded",
            "super::ui::AppUi",
            "crate::rl::Task::parse"
        ]
    );
    let mut graph = BTreeMap::new();
    graph.insert(
        PathBuf::from("a.rs"),
        BTreeSet::from([PathBuf::from("b.rs")]),
    );
    graph.insert(
        PathBuf::from("b.rs"),
        BTreeSet::from([PathBuf::from("a.rs")]),
    );
    assert_eq!(cycles(&graph).len(), 1);
}

#[test]
fn no_import_cycle_between_files() {
    let sources = sources();
    let inline: Vec<String> = sources
        .iter()
        .filter(|s| find_inline_module(&s.code))
        .map(|s| s.file.display().to_string())
        .collect();
    assert!(
        inline.is_empty(),
        "inline modules (give each its own file so the graph sees it): {inline:?}"
    );
    let graph = edges(&sources);
    let found = cycles(&graph);
    let text: Vec<String> = found
        .iter()
        .map(|c| {
            c.iter()
                .map(|f| f.display().to_string())
                .collect::<Vec<_>>()
                .join(" ↔ ")
        })
        .collect();
    assert!(
        found.is_empty(),
        "import cycles between files:\n{}",
        text.join("\n")
    );
}

/// A `mod name {` block (other than the tests module, already cut).
fn find_inline_module(code: &str) -> bool {
    let mut rest = code;
    while let Some(i) = find_word(rest, "mod") {
        let after = &rest[i + 3..];
        let decl: String = after
            .chars()
            .take_while(|c| *c != ';' && *c != '{')
            .collect();
        if after[decl.len()..].starts_with('{') {
            return true;
        }
        rest = after;
    }
    false
}

/// The strongly connected components with more than one file (Tarjan).
fn cycles(graph: &BTreeMap<PathBuf, BTreeSet<PathBuf>>) -> Vec<Vec<PathBuf>> {
    struct Tarjan<'a> {
        graph: &'a BTreeMap<PathBuf, BTreeSet<PathBuf>>,
        index: BTreeMap<&'a PathBuf, usize>,
        low: BTreeMap<&'a PathBuf, usize>,
        stack: Vec<&'a PathBuf>,
        on_stack: BTreeSet<&'a PathBuf>,
        found: Vec<Vec<PathBuf>>,
    }
    impl<'a> Tarjan<'a> {
        fn visit(&mut self, v: &'a PathBuf) {
            let n = self.index.len();
            self.index.insert(v, n);
            self.low.insert(v, n);
            self.stack.push(v);
            self.on_stack.insert(v);
            for w in self.graph.get(v).into_iter().flatten() {
                if !self.graph.contains_key(w) {
                    continue;
                }
                if !self.index.contains_key(w) {
                    self.visit(w);
                    let low = self.low[v].min(self.low[w]);
                    self.low.insert(v, low);
                } else if self.on_stack.contains(w) {
                    let low = self.low[v].min(self.index[w]);
                    self.low.insert(v, low);
                }
            }
            if self.low[v] == self.index[v] {
                let mut component = Vec::new();
                while let Some(w) = self.stack.pop() {
                    self.on_stack.remove(w);
                    component.push(w.clone());
                    if w == v {
                        break;
                    }
                }
                if component.len() > 1 {
                    component.sort();
                    self.found.push(component);
                }
            }
        }
    }
    let mut t = Tarjan {
        graph,
        index: BTreeMap::new(),
        low: BTreeMap::new(),
        stack: Vec::new(),
        on_stack: BTreeSet::new(),
        found: Vec::new(),
    };
    for v in graph.keys() {
        if !t.index.contains_key(v) {
            t.visit(v);
        }
    }
    t.found
}

/// Fails when a file of `layer` names one of `crates`.
fn check_crates(layer: &str, crates: &[&str]) {
    for s in sources().iter().filter(|s| layer_of(&s.file) == layer) {
        for line in s.code.lines() {
            for name in crates {
                let used =
                    line.contains(&format!("{name}::")) || line.contains(&format!("use {name}"));
                assert!(!used, "{} uses {name}: {line}", s.file.display());
            }
        }
    }
}

#[test]
fn sim_uses_no_gpu_ui_or_learning_crate() {
    check_crates("sim", &["wgpu", "winit", "egui", "eframe", "burn", "clap"]);
}

#[test]
fn rl_uses_no_gpu_or_ui_crate() {
    check_crates("rl", &["wgpu", "winit", "egui", "eframe", "clap"]);
}

#[test]
fn validate_uses_no_crate_but_nalgebra() {
    check_crates(
        "validate",
        &[
            "faer",
            "parry3d",
            "thiserror",
            "serde",
            "rand",
            "burn",
            "glam",
            "wgpu",
            "winit",
            "egui",
            "eframe",
            "clap",
        ],
    );
}

#[test]
fn render_uses_no_learning_or_ui_shell_crate() {
    check_crates("render", &["burn", "egui", "winit", "eframe", "clap"]);
}

#[test]
fn only_the_python_binding_uses_pyo3() {
    for layer in [
        "util", "sim", "validate", "rl", "render", "app", "cli", "top",
    ] {
        check_crates(layer, &["pyo3"]);
    }
}

#[test]
fn no_source_file_is_longer_than_600_lines() {
    let mut long = Vec::new();
    let mut files = Vec::new();
    collect_rs(&src_dir(), &mut files);
    for f in files {
        let n = std::fs::read_to_string(&f).unwrap().lines().count();
        if n > 600 {
            long.push(format!("{}: {n} lines", f.display()));
        }
    }
    assert!(
        long.is_empty(),
        "files over 600 lines:\n{}",
        long.join("\n")
    );
}
