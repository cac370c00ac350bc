//! Every WGSL file parses and validates with naga, with its imports resolved. Needs no GPU.

use closeup::gpu::shaders;

#[test]
fn every_shader_file_is_registered_and_valid() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders");
    let mut checked = 0;
    for entry in std::fs::read_dir(&dir).expect("shaders/ exists") {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) != Some("wgsl") {
            continue;
        }
        let stem = path.file_stem().unwrap().to_str().unwrap().to_string();
        let on_disk = std::fs::read_to_string(&path).unwrap();
        let embedded = shaders::PASSES
            .iter()
            .find(|(n, _)| *n == stem)
            .unwrap_or_else(|| panic!("{stem}.wgsl is not registered in gpu::shaders::PASSES"));
        assert_eq!(embedded.1, on_disk, "{stem}: embedded source differs");
        let source = shaders::load(&stem).unwrap_or_else(|e| panic!("{stem}: {e}"));
        validate(&stem, &source);
        checked += 1;
    }
    assert_eq!(
        checked,
        shaders::PASSES.len(),
        "a registered shader has no file"
    );
    assert!(checked > 0);
}

#[test]
fn shared_files_are_registered() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders/shared");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).expect("shaders/shared exists") {
        let path = entry.unwrap().path();
        let stem = path.file_stem().unwrap().to_str().unwrap().to_string();
        let on_disk = std::fs::read_to_string(&path).unwrap();
        let found = shaders::SHARED.iter().find(|(s, _)| *s == stem);
        assert_eq!(
            found.map(|f| f.1),
            Some(on_disk.as_str()),
            "{stem} not registered"
        );
        n += 1;
    }
    assert_eq!(n, shaders::SHARED.len());
}

fn validate(name: &str, source: &str) {
    let module = naga::front::wgsl::parse_str(source)
        .unwrap_or_else(|e| panic!("{name}: {}", e.emit_to_string(source)));
    naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::default(),
    )
    .validate(&module)
    .unwrap_or_else(|e| panic!("{name}: {}", e.emit_to_string(source)));
}
