//! Every WGSL file in `shaders/` parses and validates with naga on the CPU, and each one
//! is the one the renderer compiles.

use endonav::render::shaders::SHADERS;

#[test]
fn every_wgsl_file_validates_and_is_used_by_the_renderer() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders");
    let mut files = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "wgsl") {
            continue;
        }
        let name = path.file_name().unwrap().to_str().unwrap().to_string();
        let source = std::fs::read_to_string(&path).unwrap();
        let module = naga::front::wgsl::parse_str(&source)
            .unwrap_or_else(|e| panic!("{name}: {}", e.emit_to_string(&source)));
        naga::valid::Validator::new(
            naga::valid::ValidationFlags::all(),
            naga::valid::Capabilities::empty(),
        )
        .validate(&module)
        .unwrap_or_else(|e| panic!("{name}: {e:?}"));
        let vertex = module
            .entry_points
            .iter()
            .any(|e| e.stage == naga::ShaderStage::Vertex);
        let fragment = module
            .entry_points
            .iter()
            .any(|e| e.stage == naga::ShaderStage::Fragment);
        assert!(
            vertex && fragment,
            "{name} lacks a vertex or fragment entry point"
        );
        assert!(
            SHADERS.iter().any(|(n, s)| *n == name && *s == source),
            "{name} is not the source the renderer compiles"
        );
        files += 1;
    }
    assert_eq!(
        files,
        SHADERS.len(),
        "a shader in SHADERS has no file, or the reverse"
    );
}
