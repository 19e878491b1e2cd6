//! Hostile inputs and outputs, each class found by probing the tool: every one is a typed error,
//! never a panic, an abort, unbounded memory or a half-written file; and the valid extremes still
//! work.

mod common;

use common::*;
use std::path::Path;
use svdag_core::{
    BuildOptions, Depth, Error, GltfBufferProblem, GltfPrimitiveProblem, Limit, MemoryBudget, Mesh, MeshProblem,
    NoProgress, OctreeProblem, ParseError, StructureKind, SvdagFile, SvdagFileProblem, VoxelSet, WordBuffer, build,
    export_octree, import_octree,
};

fn gltf_with(dir: &Path, name: &str, edit: impl FnOnce(String) -> String) -> std::path::PathBuf {
    let uri = format!("data:application/octet-stream;base64,{}", base64(&tetra_bin()));
    write(dir, name, edit(tetra_json(Some(&uri))))
}

fn mesh_problem(r: svdag_core::Result<Mesh>) -> MeshProblem {
    match r {
        Err(Error::Mesh { problem, .. }) => problem,
        other => panic!("expected a mesh error, got {:?}", other.map(|m| m.triangles.len())),
    }
}

#[test]
fn gltf_accessors_are_checked_before_they_are_read() {
    let dir = tempdir();
    // Indices naming a FLOAT accessor.
    let p = gltf_with(dir.path(), "float.gltf", |j| j.replace(r#""indices":1"#, r#""indices":0"#));
    assert!(matches!(
        mesh_problem(Mesh::load(&p)),
        MeshProblem::GltfPrimitive { reason: GltfPrimitiveProblem::BadAccessor { accessor: 0, .. }, .. }
    ));
    // Indices naming an accessor past the end of the list.
    let p = gltf_with(dir.path(), "past.gltf", |j| j.replace(r#""indices":1"#, r#""indices":7"#));
    assert!(matches!(
        mesh_problem(Mesh::load(&p)),
        MeshProblem::GltfPrimitive { reason: GltfPrimitiveProblem::BadReference { what: "accessor", index: 7 }, .. }
    ));
    // A count that runs past the buffer view.
    let p = gltf_with(dir.path(), "count.gltf", |j| j.replace(r#""count":12"#, r#""count":13"#));
    assert!(matches!(
        mesh_problem(Mesh::load(&p)),
        MeshProblem::GltfPrimitive { reason: GltfPrimitiveProblem::BadAccessor { accessor: 1, .. }, .. }
    ));
    // A buffer view past its buffer, and one naming a buffer that does not exist.
    let p = gltf_with(dir.path(), "view.gltf", |j| {
        j.replace(r#""byteOffset":48,"byteLength":24"#, r#""byteOffset":60,"byteLength":24"#)
    });
    assert!(matches!(mesh_problem(Mesh::load(&p)), MeshProblem::GltfPrimitive { .. }));
    let p = gltf_with(dir.path(), "buffer.gltf", |j| {
        j.replace(r#"{"buffer":0,"byteOffset":0"#, r#"{"buffer":3,"byteOffset":0"#)
    });
    assert!(matches!(
        mesh_problem(Mesh::load(&p)),
        MeshProblem::GltfPrimitive { reason: GltfPrimitiveProblem::BadReference { what: "buffer", index: 3 }, .. }
    ));
    // A node or mesh that does not exist.
    let p = gltf_with(dir.path(), "node.gltf", |j| j.replace(r#""children":[1]"#, r#""children":[9]"#));
    assert!(matches!(mesh_problem(Mesh::load(&p)), MeshProblem::GltfIndex { what: "node", index: 9 }));
    let p = gltf_with(dir.path(), "mesh.gltf", |j| j.replace(r#""mesh":0"#, r#""mesh":4"#));
    assert!(matches!(mesh_problem(Mesh::load(&p)), MeshProblem::GltfIndex { what: "mesh", index: 4 }));
}

#[test]
fn gltf_node_cycles_are_refused_and_deep_chains_load() {
    let dir = tempdir();
    for (name, children) in [("self.gltf", "[1]"), ("twice.gltf", "[1,1]"), ("loop.gltf", "[0]")] {
        let p = gltf_with(dir.path(), name, |j| {
            j.replace(
                r#"{"translation":[10,0,0],"mesh":0}"#,
                &format!(r#"{{"translation":[10,0,0],"mesh":0,"children":{children}}}"#),
            )
        });
        assert!(matches!(mesh_problem(Mesh::load(&p)), MeshProblem::GltfNodeCycle { .. }), "{name}");
    }
    // A chain of 100 000 nodes, the mesh at its end: valid, and loaded.
    let n = 100_000;
    let nodes: Vec<String> = (0..n)
        .map(|i| if i + 1 < n { format!(r#"{{"children":[{}]}}"#, i + 1) } else { r#"{"mesh":0}"#.into() })
        .collect();
    let p = gltf_with(dir.path(), "chain.gltf", |j| {
        let old = r#""nodes":[{"scale":[2,2,2],"children":[1]},{"translation":[10,0,0],"mesh":0}]"#;
        assert!(j.contains(old));
        j.replace(old, &format!(r#""nodes":[{}]"#, nodes.join(",")))
    });
    assert_eq!(Mesh::load(&p).unwrap().triangles.len(), 4);
}

#[test]
fn instancing_is_capped_by_the_triangle_limit() {
    let dir = tempdir();
    // 40 instances of the mesh under one node: 160 triangles.
    let kids: Vec<String> = (0..40).map(|_| "1".to_string()).collect();
    let p = gltf_with(dir.path(), "many.gltf", |j| {
        j.replace(r#""children":[1]"#, &format!(r#""children":[{}]"#, kids.join(",")))
    });
    assert_eq!(Mesh::load(&p).unwrap().triangles.len(), 160);
    let budget = MemoryBudget::bytes(100 * Limit::TRIANGLE_BYTES);
    let r = Mesh::load_within(&p, &budget);
    assert!(matches!(r, Err(Error::LimitExceeded { limit: Limit::Triangles, max: 100, .. })), "{:?}", r.err());
}

#[test]
fn buffer_uris_that_leave_the_folder_or_name_devices_are_refused() {
    let dir = tempdir();
    for uri in ["/dev/zero", "../../etc/passwd", "sub/../../x.bin"] {
        let p = write(dir.path(), "u.gltf", tetra_json(Some(uri)));
        assert!(
            matches!(
                mesh_problem(Mesh::load(&p)),
                MeshProblem::GltfBuffer { reason: GltfBufferProblem::OutsideFolder, .. }
            ),
            "{uri}"
        );
    }
    #[cfg(unix)]
    {
        std::os::unix::fs::symlink("/dev/zero", dir.path().join("zero.bin")).unwrap();
        let p = write(dir.path(), "z.gltf", tetra_json(Some("zero.bin")));
        assert!(matches!(
            mesh_problem(Mesh::load(&p)),
            MeshProblem::GltfBuffer { reason: GltfBufferProblem::NotARegularFile, .. }
        ));
        std::os::unix::fs::symlink("/dev/zero", dir.path().join("zero.obj")).unwrap();
        assert!(matches!(Mesh::load(dir.path().join("zero.obj")), Err(Error::NotARegularFile { .. })));
    }
    // A file larger than the budget is refused before it is read.
    let p = write(dir.path(), "big.obj", "v 0 0 0\n".repeat(1000));
    assert!(matches!(
        Mesh::load_within(&p, &MemoryBudget::bytes(100)),
        Err(Error::LimitExceeded { limit: Limit::InputFileBytes, .. })
    ));
}

/// A valid DAG at depth 21 whose every node is full and shares its one child: 173 words that stand
/// for 2^63 voxels.
fn full_dag_words() -> Vec<u32> {
    let depth = Depth::new(21).unwrap();
    let mut words = Vec::new();
    for level in 0..depth.brick_level() {
        let next = 9 * (level + 1);
        words.push(0xff);
        words.extend(std::iter::repeat_n(next, 8));
    }
    words.extend([u32::MAX, u32::MAX]);
    words
}

#[test]
fn a_tiny_file_of_2_pow_63_voxels_is_refused_by_the_budget_not_expanded() {
    let depth = Depth::new(21).unwrap();
    let dag = WordBuffer::from_words(depth, StructureKind::Dag, full_dag_words()).unwrap();
    assert_eq!(dag.voxel_count(), 1 << 63);
    assert!(dag.contains([2_097_151, 0, 1_234_567]));
    let dir = tempdir();
    let path = dir.path().join("full.svdag");
    SvdagFile::new(svdag_core::GridFrame::UNIT, dag).save(&path).unwrap();
    assert!(std::fs::metadata(&path).unwrap().len() < 800);
    let model = build(&path, &BuildOptions::default(), &NoProgress).unwrap();
    assert_eq!(model.stats().voxels, 1 << 63);
    let budget = MemoryBudget::bytes(1 << 30);
    assert!(matches!(model.voxel_set(&budget), Err(Error::OverBudget { .. })));
    assert!(matches!(model.svo_buffer(&budget), Err(Error::OverBudget { .. })));
    assert!(matches!(svdag_core::verify(&model, None, &budget), Err(Error::OverBudget { .. })));
}

/// A DAG read from a file is small beside its TDAG (made for the statistics): that is checked
/// against the budget too, before it is merged (a 128K³ file made `stats` run out of memory).
#[test]
fn the_statistics_tdag_of_a_file_is_made_within_the_budget() {
    let options = BuildOptions { depth: Some(Depth::new(10).unwrap()), ..BuildOptions::default() };
    let model = svdag_core::build_mesh("bunny", bunny_mesh(), &options, &NoProgress).unwrap();
    let dir = tempdir();
    let path = dir.path().join("bunny.svdag");
    model.to_file(StructureKind::Dag, &MemoryBudget::UNLIMITED).unwrap().save(&path).unwrap();
    let within = |bytes| {
        build(&path, &BuildOptions { budget: MemoryBudget::bytes(bytes), ..BuildOptions::default() }, &NoProgress)
    };
    // The file itself fits in far less than the TDAG's estimate, which grows with the DAG's nodes.
    let needed = match within(8 << 20) {
        Err(Error::OverBudget { work: svdag_core::BudgetedWork::Tdag, needed_bytes, .. }) => needed_bytes,
        other => panic!("expected the TDAG over budget, got {:?}", other.map(|m| m.stats().tdag)),
    };
    assert!(needed >= 64 * model.stats().dag.nodes, "{needed} bytes for {} nodes", model.stats().dag.nodes);
    assert!(matches!(within(needed - 1), Err(Error::OverBudget { .. })));
    assert_eq!(within(needed).unwrap().stats().tdag, model.stats().tdag);
}

#[test]
fn svdag_headers_that_announce_huge_bodies_are_refused_before_allocating() {
    let dir = tempdir();
    let path = dir.path().join("t.svdag");
    let voxels = VoxelSet::from_unsorted(Depth::new(4).unwrap(), vec![1, 2, 3]).unwrap();
    let dag = WordBuffer::from_dag(&svdag_core::Svo::build(&voxels).reduce(svdag_core::Reducer::Hash)).unwrap();
    SvdagFile::new(svdag_core::GridFrame::UNIT, dag).save(&path).unwrap();
    let good = std::fs::read(&path).unwrap();
    // A sparse file whose size matches a header of 2^33 words (32 GiB).
    let words: u64 = 1 << 33;
    let mut bad = good[..80].to_vec();
    bad[64..72].copy_from_slice(&words.to_le_bytes());
    std::fs::write(&path, &bad).unwrap();
    std::fs::OpenOptions::new().write(true).open(&path).unwrap().set_len(80 + 4 * words).unwrap();
    let r = SvdagFile::load_within(&path, &MemoryBudget::bytes(1 << 30));
    assert!(matches!(r, Err(Error::LimitExceeded { .. })), "{:?}", r.err());
    // Reserved bytes and unknown flags must be zero (they are not under the checksum's
    // protection alone); the colour or normal flag without its section is a short section.
    let mut bad = good.clone();
    bad[20] = 1;
    let crc = crc32fast::hash(&[&bad[..72], &bad[80..]].concat());
    bad[72..76].copy_from_slice(&crc.to_le_bytes());
    std::fs::write(&path, &bad).unwrap();
    assert!(matches!(
        SvdagFile::load(&path),
        Err(Error::SvdagFile { problem: SvdagFileProblem::BadColours("the colour section is cut short"), .. })
    ));
    // The normal flag likewise.
    let mut bad = good.clone();
    bad[20] = 2;
    let crc = crc32fast::hash(&[&bad[..72], &bad[80..]].concat());
    bad[72..76].copy_from_slice(&crc.to_le_bytes());
    std::fs::write(&path, &bad).unwrap();
    assert!(matches!(
        SvdagFile::load(&path),
        Err(Error::SvdagFile { problem: SvdagFileProblem::BadNormals("the normal section is cut short"), .. })
    ));
    for (at, value) in [(20, 4), (23, 0x80), (77, 1)] {
        let mut bad = good.clone();
        bad[at] = value;
        std::fs::write(&path, &bad).unwrap();
        assert!(matches!(
            SvdagFile::load(&path),
            Err(Error::SvdagFile { problem: SvdagFileProblem::ReservedNotZero, .. })
        ));
    }
}

#[test]
fn octree_headers_with_huge_counts_do_not_overflow() {
    let dir = tempdir();
    let voxels = VoxelSet::from_unsorted(Depth::new(4).unwrap(), vec![1, 2, 3]).unwrap();
    let base = dir.path().join("o");
    export_octree(&voxels, &base).unwrap();
    let header = base.with_extension("octree");
    for (key, value) in [("n_data 2", "n_data 18446744073709551615"), ("n_nodes", "n_nodes 4294967295 x")] {
        let text = std::fs::read_to_string(&header).unwrap();
        let edited =
            text.lines().map(|l| if l.starts_with(key) { value.to_owned() } else { l.to_owned() }).collect::<Vec<_>>();
        std::fs::write(&header, edited.join("\n")).unwrap();
        match import_octree(&header) {
            Err(Error::Octree { problem, .. }) => {
                assert!(matches!(problem, OctreeProblem::Truncated { .. } | OctreeProblem::BadHeader(_)), "{problem:?}")
            }
            other => panic!("{key}: {:?}", other.map(|i| i.header)),
        }
        export_octree(&voxels, &base).unwrap();
    }
}

#[test]
fn degenerate_cameras_are_refused() {
    for (s, ok) in [
        ("0,0,2,0,0,0,0,1,0,45", true),
        ("0,0,2,0,0,0,0,0,1,45", false), // up along the view
        ("0,0,2,0,0,0,0,0,0,45", false), // no up
        ("1,1,1,1,1,1,0,1,0,45", false), // eye at the target
    ] {
        let r = svdag_core::Camera::parse_perspective(s);
        assert_eq!(r.is_ok(), ok, "{s}: {r:?}");
        if !ok {
            assert_eq!(r.unwrap_err(), ParseError::CameraDegenerate);
        }
    }
}

#[test]
fn outputs_never_replace_devices_keep_modes_and_leave_old_triples_whole() {
    let dir = tempdir();
    // Devices and folders are never written through.
    assert!(matches!(
        svdag_core::write_atomically("/dev/null", |w| w.write_all(b"x")),
        Err(Error::NotARegularFile { .. })
    ));
    let null = std::fs::metadata("/dev/null").unwrap();
    assert!(!null.is_file(), "/dev/null is still a device");
    // A missing folder is named as such, with the path asked for.
    let missing = dir.path().join("nowhere/out.svdag");
    let e = svdag_core::write_atomically(&missing, |w| w.write_all(b"x")).unwrap_err();
    let text = e.to_string();
    assert!(text.contains("nowhere/out.svdag:") && !text.contains(".out.svdag."), "{text}");
    // A replaced file keeps its mode.
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let p = dir.path().join("mode.bin");
        std::fs::write(&p, b"old").unwrap();
        std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o640)).unwrap();
        svdag_core::write_atomically(&p, |w| w.write_all(b"new")).unwrap();
        assert_eq!(std::fs::metadata(&p).unwrap().permissions().mode() & 0o777, 0o640);
        assert_eq!(std::fs::read(&p).unwrap(), b"new");
    }
    // A failed export leaves the old triple whole, and nothing else.
    let voxels = VoxelSet::from_unsorted(Depth::new(4).unwrap(), vec![1, 2, 3]).unwrap();
    let base = dir.path().join("t");
    export_octree(&voxels, &base).unwrap();
    let old: Vec<Vec<u8>> =
        ["octree", "octreenodes"].iter().map(|e| std::fs::read(base.with_extension(e)).unwrap()).collect();
    std::fs::remove_file(base.with_extension("octreedata")).unwrap();
    std::fs::create_dir(base.with_extension("octreedata")).unwrap();
    let other = VoxelSet::from_unsorted(Depth::new(4).unwrap(), vec![7, 8]).unwrap();
    assert!(export_octree(&other, &base).is_err());
    for (e, bytes) in ["octree", "octreenodes"].iter().zip(&old) {
        assert_eq!(&std::fs::read(base.with_extension(e)).unwrap(), bytes, "{e} untouched");
    }
    let left = listing(dir.path());
    assert!(left.iter().all(|n| !n.ends_with(".tmp")), "{left:?}");
}

#[test]
fn the_valid_extremes_still_work() {
    let dir = tempdir();
    // Negative (relative) OBJ indices.
    let p = write(dir.path(), "neg.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf -4 -3 -2\nf -3 -2 -1\n");
    assert_eq!(Mesh::load(&p).unwrap().triangles.len(), 2);
}
