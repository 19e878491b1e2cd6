//! Every WGSL file parses and validates with naga; its constants agree with the Rust encoder's.

use svdag_gpu::SHADERS;

fn validate(name: &str, source: &str) -> naga::Module {
    let module = naga::front::wgsl::parse_str(source)
        .unwrap_or_else(|e| panic!("{name} does not parse:\n{}", e.emit_to_string_with_path(source, name)));
    naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::all())
        .validate(&module)
        .unwrap_or_else(|e| panic!("{name} does not validate:\n{}", e.emit_to_string_with_path(source, name)));
    module
}

#[test]
fn every_shader_validates() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shaders");
    let mut on_disk: Vec<String> = std::fs::read_dir(&dir)
        .expect("shaders/ exists")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".wgsl"))
        .collect();
    on_disk.sort();
    let mut embedded: Vec<String> = SHADERS.iter().map(|(n, _)| n.to_string()).collect();
    embedded.sort();
    assert_eq!(on_disk, embedded, "every .wgsl file in shaders/ is embedded in svdag-gpu");
    for (name, source) in SHADERS {
        validate(name, source);
    }
}

#[test]
fn wgsl_constants_match_rust() {
    let module = validate("encoding.wgsl", svdag_gpu::ENCODING_WGSL);
    let (_, c) = module
        .constants
        .iter()
        .find(|(_, c)| c.name.as_deref() == Some("HEADER_MASK_BITS"))
        .expect("HEADER_MASK_BITS defined in WGSL");
    let value = match module.global_expressions[c.init] {
        naga::Expression::Literal(naga::Literal::U32(v)) => v,
        ref e => panic!("unexpected initialiser {e:?}"),
    };
    assert_eq!(value, svdag_gpu::HEADER_MASK_BITS);
}
