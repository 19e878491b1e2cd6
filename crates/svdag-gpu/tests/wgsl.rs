//! Every WGSL file validates with naga (alone where it stands alone, and in the kernel); the
//! constants and the `Params` layout agree with the Rust side.

use svdag_core::{Params, kernel};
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
    embedded.push("blit.wgsl".into());
    embedded.push("words_split.wgsl".into());
    embedded.push("attributes_none.wgsl".into());
    embedded.push("tdag_directory_none.wgsl".into());
    embedded.sort();
    assert_eq!(on_disk, embedded, "every .wgsl file in shaders/ is embedded (kernel or blit)");
    // Files without dependencies validate on their own; all of them together as the kernel.
    for name in ["encoding.wgsl", "params.wgsl", "symmetry.wgsl"] {
        let (_, src) = SHADERS.iter().find(|(n, _)| *n == name).expect("listed");
        validate(name, src);
    }
    validate("blit.wgsl", svdag_gpu::BLIT_WGSL);
    for split in [false, true] {
        for symmetric in [false, true] {
            for attributes in 0..4 {
                let name = format!("kernel (split {split}, symmetric {symmetric}, attributes {attributes})");
                let kernel = validate(&name, &svdag_gpu::kernel_wgsl(split, symmetric, attributes));
                assert!(kernel.entry_points.iter().any(|e| e.name == svdag_gpu::ENTRY_POINT));
            }
        }
    }
}

fn constant(module: &naga::Module, name: &str) -> naga::Literal {
    let (_, c) = module
        .constants
        .iter()
        .find(|(_, c)| c.name.as_deref() == Some(name))
        .unwrap_or_else(|| panic!("{name} defined in WGSL"));
    match module.global_expressions[c.init] {
        naga::Expression::Literal(l) => l,
        ref e => panic!("{name}: unexpected initialiser {e:?}"),
    }
}

#[test]
fn wgsl_constants_match_rust() {
    let m = validate("kernel", &svdag_gpu::kernel_wgsl(true, true, 3));
    use naga::Literal::{F32, U32};
    assert_eq!(constant(&m, "HEADER_MASK_BITS"), U32(svdag_gpu::HEADER_MASK_BITS));
    assert_eq!(constant(&m, "TDAG_DIRECTORY_WORDS"), U32(svdag_core::TDAG_DIRECTORY_WORDS));
    assert_eq!(constant(&m, "TDAG_DIRECTORY_CAPACITY"), U32(svdag_gpu::TDAG_DIRECTORY_CAPACITY));
    assert_eq!(constant(&m, "TDAG_LEVEL_WORDS"), U32(svdag_core::TDAG_LEVEL_WORDS));
    assert_eq!(constant(&m, "TDAG_SYMMETRY_BITS"), U32(svdag_core::TDAG_SYMMETRY_BITS));
    assert_eq!(constant(&m, "DESC_CLASSES"), U32(kernel::DESC_CLASSES));
    assert_eq!(constant(&m, "TDAG_CLASS_WORDS"), U32(kernel::TDAG_CLASS_WORDS));
    assert_eq!(constant(&m, "TDAG_CLASS_BITS"), U32(kernel::TDAG_CLASS_BITS));
    assert_eq!(constant(&m, "RECORD_START_BITS"), U32(kernel::RECORD_START_BITS));
    for (i, &w) in kernel::TDAG_CLASS_MASK_WORDS.iter().enumerate() {
        assert_eq!(constant(&m, &format!("TDAG_CLASS_MASKS_{i}")), U32(w), "class masks word {i}");
    }
    assert_eq!(constant(&m, "INVERSE_PERMS"), U32(kernel::INVERSE_PERMS));
    assert_eq!(constant(&m, "SLOT_BIT0"), U32(kernel::SLOT_BIT0));
    assert_eq!(constant(&m, "IDENTITY_MAP"), U32(kernel::IDENTITY_MAP));
    assert_eq!(constant(&m, "MISS"), U32(kernel::MISS));
    assert_eq!(constant(&m, "INSIDE"), U32(kernel::INSIDE));
    assert_eq!(constant(&m, "MAX_STEPS"), U32(kernel::MAX_STEPS));
    assert_eq!(constant(&m, "STACK_DEPTH"), U32(kernel::STACK_DEPTH as u32));
    assert_eq!(constant(&m, "MIN_DIR"), F32(kernel::MIN_DIR));
    assert_eq!(constant(&m, "ALBEDO"), F32(kernel::ALBEDO));
    assert_eq!(constant(&m, "SURFACE_OFFSET"), F32(kernel::SURFACE_OFFSET));
    assert_eq!(constant(&m, "TDAG_COUNT_ENTRY_WORDS"), U32(kernel::TDAG_COUNT_ENTRY_WORDS));
    assert_eq!(constant(&m, "ATTRIBUTE_COLOURS"), U32(kernel::ATTRIBUTE_COLOURS));
    assert_eq!(constant(&m, "COLOUR_DESCRIPTOR"), U32(kernel::COLOUR_DESCRIPTOR));
    assert_eq!(constant(&m, "NORMAL_DESCRIPTOR"), U32(kernel::NORMAL_DESCRIPTOR));
    assert_eq!(constant(&m, "ATTRIBUTE_NORMALS"), U32(kernel::ATTRIBUTE_NORMALS));
    assert_eq!(constant(&m, "COLOUR_BLOCK_VOXELS"), U32(kernel::COLOUR_BLOCK_VOXELS));
    assert_eq!(constant(&m, "BLOCK_RECORD_SHIFT"), U32(kernel::BLOCK_RECORD_SHIFT));
    assert_eq!(constant(&m, "BLOCK_RECORD_WIDTH_MASK"), U32(kernel::BLOCK_RECORD_WIDTH_MASK));
    assert_eq!(constant(&m, "ATTRIBUTE_HEADER_WORDS"), U32(svdag_core::ATTRIBUTE_HEADER_WORDS));
    assert_eq!(constant(&m, "ATTRIBUTE_DIRECTORY_WORDS"), U32(svdag_core::ATTRIBUTE_DIRECTORY_WORDS));
    for mode in svdag_core::ShadeMode::ALL {
        let name = format!("MODE_{}", mode.name().to_uppercase());
        assert_eq!(constant(&m, &name), U32(mode as u32), "{name}");
    }
}

#[test]
fn params_layout_matches_naga() {
    let m = validate("params.wgsl", svdag_gpu::PARAMS_WGSL);
    let (handle, ty) = m.types.iter().find(|(_, t)| t.name.as_deref() == Some("Params")).expect("struct Params");
    let naga::TypeInner::Struct { members, span } = &ty.inner else { panic!("Params is a struct") };
    let mut layouter = naga::proc::Layouter::default();
    layouter.update(m.to_ctx()).expect("layout");
    assert_eq!(layouter[handle].size, *span);
    assert_eq!(*span as usize, std::mem::size_of::<Params>(), "size of Params");
    let rust: [(&str, usize); 16] = [
        ("eye", std::mem::offset_of!(Params, eye)),
        ("forward", std::mem::offset_of!(Params, forward)),
        ("right", std::mem::offset_of!(Params, right)),
        ("up", std::mem::offset_of!(Params, up)),
        ("light", std::mem::offset_of!(Params, light)),
        ("size", std::mem::offset_of!(Params, size)),
        ("depth", std::mem::offset_of!(Params, depth)),
        ("max_level", std::mem::offset_of!(Params, max_level)),
        ("mode", std::mem::offset_of!(Params, mode)),
        ("ortho", std::mem::offset_of!(Params, ortho)),
        ("chunk_shift", std::mem::offset_of!(Params, chunk_shift)),
        ("ao_samples", std::mem::offset_of!(Params, ao_samples)),
        ("ao_radius", std::mem::offset_of!(Params, ao_radius)),
        ("seed", std::mem::offset_of!(Params, seed)),
        ("symmetric", std::mem::offset_of!(Params, symmetric)),
        ("attributes", std::mem::offset_of!(Params, attributes)),
    ];
    assert_eq!(members.len(), rust.len());
    for (member, (name, offset)) in members.iter().zip(rust) {
        assert_eq!(member.name.as_deref(), Some(name));
        assert_eq!(member.offset as usize, offset, "offset of {name}");
    }
    // And the bytes written are exactly the struct.
    let p = svdag_core::View::new(svdag_core::Camera::DEFAULT, 4, 4, svdag_core::ShadeMode::Shaded)
        .params(svdag_core::Depth::new(5).unwrap());
    assert_eq!(p.to_bytes().len(), *span as usize);
}

/// The loops (WGSL `loop` and `for`) in `block` and the blocks inside it.
fn loops_in(block: &naga::Block) -> usize {
    block
        .iter()
        .map(|statement| match statement {
            naga::Statement::Loop { body, continuing, .. } => 1 + loops_in(body) + loops_in(continuing),
            naga::Statement::Block(b) => loops_in(b),
            naga::Statement::If { accept, reject, .. } => loops_in(accept) + loops_in(reject),
            naga::Statement::Switch { cases, .. } => cases.iter().map(|c| loops_in(&c.body)).sum(),
            _ => 0,
        })
        .sum()
}

/// The kernel is compiled without wgpu's loop bounds (`kernel_module` in src/kernel.rs), whose
/// safety rests on every loop of it ending: its comment names each loop's bound. These are the
/// loops it names, function by function, in every variant; a loop added anywhere fails this
/// until its bound is checked and named there.
#[test]
fn the_kernels_loops_are_the_bounded_ones() {
    let named: &[(&str, usize)] = &[("trace", 2), ("rank_table_cell", 1), ("voxel_rank", 2), ("shade", 1)];
    for split in [false, true] {
        for symmetric in [false, true] {
            for attributes in 0..4 {
                let source = svdag_gpu::kernel_wgsl(split, symmetric, attributes);
                let module = naga::front::wgsl::parse_str(&source).expect("the kernel parses");
                let functions = module.functions.iter().map(|(_, f)| (f.name.as_deref().unwrap_or("?"), &f.body));
                let entries = module.entry_points.iter().map(|e| (e.name.as_str(), &e.function.body));
                for (name, body) in functions.chain(entries) {
                    let loops = loops_in(body);
                    let expected = named.iter().find(|(n, _)| *n == name).map_or(0, |&(_, n)| n);
                    assert_eq!(
                        loops, expected,
                        "`{name}` has {loops} loops where kernel_module's reason names {expected} (split {split}, \
                         symmetric {symmetric}, attributes {attributes}): check that a new loop ends, and name its bound there"
                    );
                }
            }
        }
    }
}
