//! The simulator must not depend on GPU, window, UI or learning crates, so that it builds
//! for wasm32 and tests fast.

#[test]
fn sim_uses_no_gpu_ui_or_learning_crate() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("src/sim");
    let forbidden = ["wgpu", "winit", "egui", "eframe", "burn"];
    let mut checked = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "rs") {
            let text = std::fs::read_to_string(&path).unwrap();
            for line in text.lines().filter(|l| !l.trim_start().starts_with("//")) {
                for crate_name in forbidden {
                    let used = line.contains(&format!("{crate_name}::"))
                        || line.contains(&format!("use {crate_name}"));
                    assert!(!used, "{} uses {crate_name}: {line}", path.display());
                }
            }
            checked += 1;
        }
    }
    assert!(checked >= 8, "only {checked} files found in src/sim");
}
