//! Mesh loading and bad input of every kind: each case gets its typed error, never a panic.

mod common;

use common::*;
use svdag_core::{
    Depth, Error, GridFrame, Mesh, NoProgress, OctreeHeader, OctreeImport, OctreePaths, Reducer, SvdagFile, Svo,
    VoxelSet, WordBuffer, export_octree, import_octree, morton_encode, voxelize,
};
use svdag_core::{GltfBufferProblem, MeshProblem, OctreeProblem, SvdagFileProblem};

#[test]
fn gltf_in_all_three_containers_with_node_transforms() {
    let dir = tempdir();
    let bin = tetra_bin();
    write(dir.path(), "t.bin", &bin);
    let external = write(dir.path(), "external.gltf", tetra_json(Some("t.bin")));
    let uri = format!("data:application/octet-stream;base64,{}", base64(&bin));
    let embedded = write(dir.path(), "embedded.gltf", tetra_json(Some(&uri)));
    let glb = write(dir.path(), "binary.glb", tetra_glb());
    let mut meshes = Vec::new();
    for p in [&external, &embedded, &glb] {
        let m = Mesh::load(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        assert_eq!(m.triangles.len(), 4, "{}", p.display());
        let b = m.bounds();
        assert_eq!((b.min, b.max), ([20.0, 0.0, 0.0], [22.0, 2.0, 2.0]), "{}: transforms applied", p.display());
        meshes.push(m);
    }
    assert!(meshes.windows(2).all(|w| w[0] == w[1]));
}

#[test]
fn obj_with_several_objects_and_polygons() {
    let dir = tempdir();
    let obj = "o a\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\no b\nv 0 0 1\nv 1 0 1\nv 0 1 1\nf 5 6 7\n";
    let m = Mesh::load(write(dir.path(), "two.obj", obj)).expect("loads");
    assert_eq!(m.triangles.len(), 3, "a quad is two triangles, plus one");
    assert_eq!(m.positions.len(), 7);
}

#[test]
fn gltf_missing_buffer_is_a_mesh_error_naming_it() {
    let dir = tempdir();
    let p = write(dir.path(), "lost.gltf", tetra_json(Some("nowhere.bin")));
    match Mesh::load(&p) {
        Err(Error::Mesh {
            path,
            problem: MeshProblem::GltfBuffer { index: 0, uri, reason: GltfBufferProblem::Io(_) },
        }) => {
            assert_eq!(path, p);
            assert!(uri.ends_with("nowhere.bin"), "{uri}");
        }
        other => panic!("expected a mesh error, got {other:?}"),
    }
}

#[test]
fn malformed_gltf_and_unknown_extensions() {
    let dir = tempdir();
    let p = write(dir.path(), "broken.gltf", "{ not json");
    assert!(matches!(Mesh::load(&p), Err(Error::Mesh { problem: MeshProblem::Gltf(_), .. })));
    let p = write(dir.path(), "model.3mf", "solid");
    assert!(matches!(Mesh::load(&p), Err(Error::UnsupportedFormat { .. })));
    assert!(matches!(Mesh::load(dir.path().join("absent.obj")), Err(Error::Io { .. })));
}

#[test]
fn non_finite_vertices_are_rejected() {
    let dir = tempdir();
    for (name, bad) in [("nan.obj", "NaN"), ("inf.obj", "inf")] {
        let obj = format!("v 0 0 0\nv 1 0 0\nv 0 {bad} 0\nf 1 2 3\n");
        match Mesh::load(write(dir.path(), name, obj)) {
            Err(Error::NonFiniteVertex { index: 2, .. }) => {}
            other => panic!("{name}: expected NonFiniteVertex, got {other:?}"),
        }
    }
    let positions = vec![[0.0, 0.0, 0.0], [f32::INFINITY, 0.0, 0.0], [0.0, 1.0, 0.0]];
    assert!(matches!(Mesh::from_parts("x", positions, vec![[0, 1, 2]]), Err(Error::NonFiniteVertex { index: 1, .. })));
}

#[test]
fn empty_mesh_is_rejected() {
    let dir = tempdir();
    let p = write(dir.path(), "empty.obj", "# nothing\nv 0 0 0\n");
    assert!(matches!(Mesh::load(&p), Err(Error::EmptyMesh { .. })));
    let p = write(dir.path(), "empty.gltf", r#"{"asset":{"version":"2.0"},"scenes":[{"nodes":[]}],"scene":0}"#);
    assert!(matches!(Mesh::load(&p), Err(Error::EmptyMesh { .. })));
    assert!(matches!(
        Mesh::from_parts("x", vec![[0.0; 3]; 3], vec![[0, 1, 5]]),
        Err(Error::VertexIndexOutOfRange { index: 5, .. })
    ));
}

#[test]
fn depth_out_of_range() {
    assert!(matches!(Depth::new(0), Err(Error::DepthOutOfRange { depth: 0 })));
    assert!(matches!(Depth::new(1), Err(Error::DepthOutOfRange { depth: 1 })));
    assert!(matches!(Depth::new(22), Err(Error::DepthOutOfRange { depth: 22 })));
    let e = Depth::new(40).unwrap_err().to_string();
    assert!(e.contains("40") && e.contains("2..=21"), "{e}");
}

/// A small valid triple to tamper with.
fn exported(dir: &std::path::Path) -> (std::path::PathBuf, OctreeHeader) {
    let depth = Depth::new(4).unwrap();
    let codes = (0..40u32).map(|i| morton_encode(i % 16, (i * 7) % 16, (i * 3) % 16)).collect();
    let voxels = VoxelSet::from_unsorted(depth, codes).unwrap();
    let base = dir.join("small");
    let header = export_octree(&voxels, &base).expect("export");
    let back = import_octree(base.with_extension("octree")).expect("re-import");
    assert_eq!(back.voxels, voxels, "export + import is lossless");
    (base, header)
}

fn octree_problem(r: svdag_core::Result<OctreeImport>) -> OctreeProblem {
    match r {
        Err(Error::Octree { problem, .. }) => problem,
        other => panic!("expected an octree error, got {:?}", other.map(|i| i.header)),
    }
}

fn set_record(nodes: &std::path::Path, i: u64, f: impl FnOnce(&mut [u8])) {
    let mut b = std::fs::read(nodes).unwrap();
    f(&mut b[(i * 24) as usize..(i * 24 + 24) as usize]);
    std::fs::write(nodes, b).unwrap();
}

#[test]
fn octree_truncated_and_size_mismatch() {
    let dir = tempdir();
    let (base, h) = exported(dir.path());
    let paths = OctreePaths::new(&base);
    let full = std::fs::read(&paths.nodes).unwrap();
    std::fs::write(&paths.nodes, &full[..full.len() - 10]).unwrap();
    assert!(matches!(octree_problem(import_octree(&paths.header)), OctreeProblem::Truncated { .. }));
    std::fs::write(&paths.nodes, &full).unwrap();
    // A header whose n_nodes does not match the file size.
    let text = std::fs::read_to_string(&paths.header)
        .unwrap()
        .replace(&format!("n_nodes {}", h.n_nodes), &format!("n_nodes {}", h.n_nodes - 1));
    std::fs::write(&paths.header, text).unwrap();
    match octree_problem(import_octree(&paths.header)) {
        OctreeProblem::SizeMismatch { records, .. } => assert_eq!(records, h.n_nodes - 1),
        p => panic!("{p:?}"),
    }
}

#[test]
fn octree_bad_headers() {
    let dir = tempdir();
    let (base, _) = exported(dir.path());
    let paths = OctreePaths::new(&base);
    let good = std::fs::read_to_string(&paths.header).unwrap();
    for (text, want) in [
        ("hello", "BadHeader"),
        ("#octreeheader 2\ngridlength 16\nn_nodes 1\nn_data 2\nEND\n", "UnsupportedVersion"),
        (&good.replace("gridlength 16", "gridlength 17")[..], "BadGridLength"),
        (&good.replace("END", "")[..], "BadHeader"),
        (&good.replace("n_data 2", "")[..], "BadHeader"),
    ] {
        std::fs::write(&paths.header, text).unwrap();
        let p = octree_problem(import_octree(&paths.header));
        assert!(format!("{p:?}").starts_with(want), "{text:?}: got {p:?}");
    }
    // Unknown keys are skipped, and `end` may be lower case.
    std::fs::write(&paths.header, good.replace("END", "color 1\nend")).unwrap();
    import_octree(&paths.header).expect("unknown keys skipped");
}

#[test]
fn octree_bad_child_indices() {
    let dir = tempdir();
    let (base, h) = exported(dir.path());
    let paths = OctreePaths::new(&base);
    let root = h.n_nodes - 1;
    let good = std::fs::read(&paths.nodes).unwrap();
    let first_offset_slot = |rec: &[u8]| (16..24).find(|&k| rec[k] != 0xff).unwrap();
    // Out of range: base far beyond the node count.
    set_record(&paths.nodes, root, |r| r[8..16].copy_from_slice(&(h.n_nodes + 100).to_le_bytes()));
    assert!(
        matches!(octree_problem(import_octree(&paths.header)), OctreeProblem::ChildOutOfRange { node, .. } if node == root)
    );
    std::fs::write(&paths.nodes, &good).unwrap();
    // Forward: a child index after its parent. A level-1 node pointing at the root's index.
    let rec = &good[(root * 24) as usize..][..24];
    let slot = first_offset_slot(rec);
    let child = u64::from_le_bytes(rec[8..16].try_into().unwrap()) + u64::from(rec[slot]);
    set_record(&paths.nodes, child, |r| {
        r[8..16].copy_from_slice(&root.to_le_bytes());
        r[16..24].copy_from_slice(&[0, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff]);
    });
    assert!(matches!(octree_problem(import_octree(&paths.header)), OctreeProblem::ChildNotBeforeParent { .. }));
    std::fs::write(&paths.nodes, &good).unwrap();
    // Cyclic: the root as its own child.
    set_record(&paths.nodes, root, |r| {
        r[8..16].copy_from_slice(&root.to_le_bytes());
        r[16] = 0;
    });
    assert!(
        matches!(octree_problem(import_octree(&paths.header)), OctreeProblem::ChildNotBeforeParent { node, child, .. } if node == root && child == root)
    );
    std::fs::write(&paths.nodes, &good).unwrap();
    // Shared: two slots of the root pointing at one child.
    set_record(&paths.nodes, root, |r| {
        let s: Vec<usize> = (16..24).filter(|&k| r[k] != 0xff).collect();
        r[s[1]] = r[s[0]];
    });
    let p = octree_problem(import_octree(&paths.header));
    assert!(matches!(p, OctreeProblem::SharedNode { .. } | OctreeProblem::Unreachable { .. }), "{p:?}");
    std::fs::write(&paths.nodes, &good).unwrap();
    // A leaf above the voxel level: cut the root's children off.
    set_record(&paths.nodes, root, |r| r[16..24].fill(0xff));
    assert!(matches!(octree_problem(import_octree(&paths.header)), OctreeProblem::WrongLevel { level: 0, .. }));
    std::fs::write(&paths.nodes, &good).unwrap();
    // A leaf whose data index is outside the data file.
    set_record(&paths.nodes, 0, |r| r[0..8].copy_from_slice(&7u64.to_le_bytes()));
    assert!(matches!(octree_problem(import_octree(&paths.header)), OctreeProblem::DataOutOfRange { data: 7, .. }));
}

fn svdag_problem(r: svdag_core::Result<SvdagFile>) -> SvdagFileProblem {
    match r {
        Err(Error::SvdagFile { problem, .. }) => problem,
        other => panic!("expected an .svdag error, got {:?}", other.map(|f| f.voxels())),
    }
}

#[test]
fn svdag_round_trip_and_corruption() {
    let dir = tempdir();
    let mesh = Mesh::from_parts(
        "t",
        vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        vec![[0, 1, 2], [1, 2, 3]],
    )
    .unwrap();
    let depth = Depth::new(6).unwrap();
    let frame = GridFrame::enclosing(&mesh.bounds());
    let voxels = voxelize(&mesh, &frame, depth, &NoProgress).unwrap();
    let buffer = WordBuffer::from_dag(&Svo::build(&voxels).reduce(Reducer::Hash)).unwrap();
    let path = dir.path().join("t.svdag");
    let file = SvdagFile::new(frame, buffer);
    assert_eq!(file.voxels(), voxels.len() as u64, "the constructor counts the voxels");
    file.save(&path).unwrap();
    assert_eq!(listing(dir.path()), vec!["t.svdag"], "no temporary left behind");
    assert_eq!(SvdagFile::load(&path).unwrap(), file);
    let good = std::fs::read(&path).unwrap();
    let mut bad = good.clone();
    bad[0] = b'X';
    std::fs::write(&path, &bad).unwrap();
    assert_eq!(svdag_problem(SvdagFile::load(&path)), SvdagFileProblem::BadMagic);
    let mut bad = good.clone();
    bad[8] = 9;
    std::fs::write(&path, &bad).unwrap();
    assert_eq!(svdag_problem(SvdagFile::load(&path)), SvdagFileProblem::UnsupportedVersion { found: 9, supported: 3 });
    let mut bad = good.clone();
    let last = bad.len() - 1;
    bad[last] ^= 0x40;
    std::fs::write(&path, &bad).unwrap();
    assert!(matches!(svdag_problem(SvdagFile::load(&path)), SvdagFileProblem::ChecksumMismatch { .. }));
    std::fs::write(&path, &good[..good.len() - 4]).unwrap();
    assert!(matches!(svdag_problem(SvdagFile::load(&path)), SvdagFileProblem::SizeMismatch { .. }));
    std::fs::write(&path, &good[..5]).unwrap();
    assert_eq!(svdag_problem(SvdagFile::load(&path)), SvdagFileProblem::BadMagic);
    // A body that breaks the encoding, with a correct checksum: the structural check catches it.
    // A header whose voxel count disagrees with the body, with a correct checksum.
    let mut raw = good.clone();
    raw[56..64].copy_from_slice(&(voxels.len() as u64 + 1).to_le_bytes());
    let mut crc = crc32fast::Hasher::new();
    crc.update(&raw[..72]);
    crc.update(&raw[80..]);
    raw[72..76].copy_from_slice(&crc.finalize().to_le_bytes());
    std::fs::write(&path, &raw).unwrap();
    let n = voxels.len() as u64;
    assert_eq!(svdag_problem(SvdagFile::load(&path)), SvdagFileProblem::VoxelCountMismatch { header: n + 1, body: n });
    let mut words = file.buffer().words().to_vec();
    words[0] |= 0x100;
    let mut raw = good.clone();
    raw[80..84].copy_from_slice(&words[0].to_le_bytes());
    let mut crc = crc32fast::Hasher::new();
    crc.update(&raw[..72]);
    crc.update(&raw[80..]);
    raw[72..76].copy_from_slice(&crc.finalize().to_le_bytes());
    std::fs::write(&path, &raw).unwrap();
    assert!(matches!(
        svdag_problem(SvdagFile::load(&path)),
        SvdagFileProblem::Encoding(svdag_core::EncodingError::ReservedBits { node: 0, .. })
    ));
}

/// `build_bytes` (the browser's path: files without a folder) gives the model `build` gives for
/// the same file, for each format it takes; `.octree` (three files) and unknown names are refused.
#[test]
fn build_bytes_matches_build_for_every_format() {
    use svdag_core::{BuildOptions, ColourMode, StructureKind, build, build_bytes};
    let dir = tempdir();
    let options = BuildOptions { depth: Some(Depth::new(6).unwrap()), colours: ColourMode::None, ..Default::default() };
    let off = "OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 1 2\n3 0 1 3\n3 0 2 3\n3 1 2 3\n";
    let ply = "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n\
               element face 4\nproperty list uchar int vertex_indices\nend_header\n\
               0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 1 2\n3 0 1 3\n3 0 2 3\n3 1 2 3\n";
    let obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 2 4\nf 1 3 4\nf 2 3 4\n";
    let mut files: Vec<(&str, Vec<u8>)> = vec![
        ("t.off", off.into()),
        ("t.ply", ply.into()),
        ("t.obj", obj.into()),
        ("t.glb", tetra_glb()),
        (
            "bunny.obj",
            std::fs::read(concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/fixtures/models/bunny.obj")).unwrap(),
        ),
    ];
    let saved = build(write(dir.path(), "b.obj", &files[4].1), &options, &NoProgress).unwrap();
    let svdag_path = dir.path().join("b.svdag");
    saved.to_file(StructureKind::Tdag, &svdag_core::MemoryBudget::UNLIMITED).unwrap().save(&svdag_path).unwrap();
    files.push(("b.svdag", std::fs::read(&svdag_path).unwrap()));
    for (name, bytes) in &files {
        let from_path = build(write(dir.path(), name, bytes), &options, &NoProgress).unwrap();
        let from_bytes = build_bytes(name, bytes, &options, &NoProgress).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(from_bytes.dag(), from_path.dag(), "{name}");
        assert_eq!(from_bytes.stats().levels, from_path.stats().levels, "{name}");
    }
    assert!(matches!(build_bytes("x.octree", b"", &options, &NoProgress), Err(Error::UnsupportedFormat { .. })));
    assert!(build_bytes("x.doc", b"", &options, &NoProgress).is_err());
    let broken = build_bytes("b.svdag", &files[5].1[..100], &options, &NoProgress);
    assert!(matches!(broken, Err(Error::SvdagFile { .. })), "{broken:?}");
}
