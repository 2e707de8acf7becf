//! Layers: the simulator depends on no GPU, window, UI or learning crate (so it builds for
//! wasm32 and tests fast); the RL layer on no GPU or UI crate.

fn check_layer(layer: &str, forbidden: &[&str], min_files: usize) {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(layer);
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
    assert!(
        checked >= min_files,
        "only {checked} files found in {layer}"
    );
}

#[test]
fn sim_uses_no_gpu_ui_or_learning_crate() {
    check_layer("src/sim", &["wgpu", "winit", "egui", "eframe", "burn"], 8);
}

#[test]
fn rl_uses_no_gpu_or_ui_crate() {
    check_layer("src/rl", &["wgpu", "winit", "egui", "eframe"], 2);
}

#[test]
fn render_knows_neither_the_simulator_nor_the_learning_code() {
    check_layer(
        "src/render",
        &[
            "crate::sim",
            "crate::rl",
            "crate::app",
            "burn",
            "egui",
            "winit",
            "eframe",
        ],
        2,
    );
}
