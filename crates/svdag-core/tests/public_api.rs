//! What a tool outside the workspace does with the crate, through its root re-exports alone (an
//! integration test sees only the public API): build a model from a mesh, query voxels, iterate
//! them, verify, save and load.

use svdag_core::{
    BuildOptions, Depth, GridFrame, MemoryBudget, Mesh, NoProgress, StructureKind, SvdagFile, build, build_mesh,
    morton_decode, morton_encode, verify,
};

const BUNNY: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/fixtures/models/bunny.obj");

/// A small deterministic generator (no dependency) for the samples.
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
        self.0 >> 11
    }
}

#[test]
fn build_query_iterate_verify_save_load() {
    let depth = Depth::new(8).unwrap();
    let model = build(BUNNY, &BuildOptions { depth: Some(depth), ..Default::default() }, &NoProgress).unwrap();
    let dag = model.dag();
    let voxels = dag.expand();
    assert_eq!(voxels.len() as u64, model.stats().voxels);

    // `contains` agrees with the expansion on a random sample of set voxels and of random cells.
    let mut rng = Lcg(7);
    for _ in 0..2000 {
        let code = voxels.codes()[(rng.next() % voxels.len() as u64) as usize];
        assert!(dag.contains(morton_decode(code)), "set voxel {code}");
    }
    let (mut empty, mut set) = (0, 0);
    for _ in 0..20_000 {
        let code = rng.next() % depth.cell_count();
        let expected = voxels.codes().binary_search(&code).is_ok();
        assert_eq!(dag.contains(morton_decode(code)), expected, "cell {code}");
        if expected { set += 1 } else { empty += 1 }
    }
    assert!(empty > 10_000 && set > 0, "the sample holds both: {empty} empty, {set} set");
    // Outside the grid: false, never a panic.
    for c in [[256, 0, 0], [0, 256, 0], [0, 0, u32::MAX]] {
        assert!(!dag.contains(c));
    }

    // The iterator visits exactly the expansion, in order, with no list.
    assert!(dag.voxels().eq(voxels.codes().iter().copied()));
    let svo = model.svo_buffer(&MemoryBudget::UNLIMITED).unwrap();
    assert_eq!(svo.kind(), StructureKind::Svo);
    assert!(svo.voxels().eq(voxels.codes().iter().copied()));
    assert_eq!(svo.voxel_count(), dag.voxel_count());

    // World → voxel: the centre of a set voxel maps back onto it.
    let frame = model.frame();
    let [x, y, z] = morton_decode(voxels.codes()[voxels.len() / 2]);
    let size = frame.voxel_size(depth);
    let centre = [x, y, z].map(|c| f64::from(c) + 0.5);
    let world = [0, 1, 2].map(|k| frame.origin[k] + centre[k] * size);
    assert_eq!(frame.voxel_at(depth, world), Some([x, y, z]));
    assert!(dag.contains(frame.voxel_at(depth, world).unwrap()));
    assert_eq!(frame.voxel_at(depth, [frame.origin[0] - size, world[1], world[2]]), None);

    let report = verify(&model, None, &MemoryBudget::UNLIMITED).unwrap();
    assert!(report.passed() && report.lossless() && report.minimal() && report.canonical(), "{report:?}");

    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bunny.svdag");
    let file = model.to_file(StructureKind::Dag, &MemoryBudget::UNLIMITED).unwrap();
    assert_eq!(file.voxels(), voxels.len() as u64);
    file.save(&path).unwrap();
    let loaded = SvdagFile::load(&path).unwrap();
    assert_eq!(loaded, file);
    let reloaded = build(&path, &BuildOptions::default(), &NoProgress).unwrap();
    assert_eq!(reloaded.dag(), dag);
    let report = verify(&reloaded, Some(&loaded), &MemoryBudget::UNLIMITED).unwrap();
    assert!(report.passed(), "{report:?}");
    assert_eq!(report.header_voxels, Some(voxels.len() as u64));
}

#[test]
fn a_tampered_structure_fails_verification_not_with_a_panic() {
    // An SVO file whose header is canonical but whose SVO is passed off as the DAG of another model.
    let depth = Depth::new(5).unwrap();
    let mesh = Mesh::load(BUNNY).unwrap();
    let model =
        build_mesh("bunny", mesh, &BuildOptions { depth: Some(depth), ..Default::default() }, &NoProgress).unwrap();
    let other = build_mesh(
        "tri",
        Mesh::from_parts("tri", vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 1.0]], vec![[0, 1, 2]]).unwrap(),
        &BuildOptions { depth: Some(depth), ..Default::default() },
        &NoProgress,
    )
    .unwrap();
    let foreign = SvdagFile::new(GridFrame::UNIT, other.dag().clone());
    let report = verify(&model, Some(&foreign), &MemoryBudget::UNLIMITED).unwrap();
    assert!(!report.passed() && !report.canonical());
    assert!(report.lossless() && report.minimal(), "the model itself is fine");
    assert!(!model.dag().contains([0, 0, 0]) || model.dag().contains(morton_decode(morton_encode(0, 0, 0))));
}

#[test]
fn two_hundred_thousand_copies_of_one_large_triangle_fit() {
    // Today's estimate must bound voxels by the grid: 200 000 copies of one triangle set the voxels
    // of one triangle.
    let mut positions = Vec::new();
    let mut triangles = Vec::new();
    for i in 0..200_000u32 {
        positions.extend([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 1.0]]);
        triangles.push([3 * i, 3 * i + 1, 3 * i + 2]);
    }
    let mesh = Mesh::from_parts("copies", positions, triangles).unwrap();
    let depth = Depth::new(6).unwrap();
    let e = svdag_core::estimate(&mesh, &GridFrame::enclosing(&mesh.bounds()), depth, 11);
    println!("estimate: {} voxels, {} MB in memory", e.voxels, e.in_memory_bytes >> 20);
    assert!(e.voxels <= depth.cell_count());
    assert!(e.in_memory_bytes < 64 << 20, "close to the ~28 MB it needs: {} MB", e.in_memory_bytes >> 20);
    let options = BuildOptions { depth: Some(depth), budget: MemoryBudget::bytes(256 << 20), ..Default::default() };
    let model = build_mesh("copies", mesh, &options, &NoProgress).expect("builds without force");
    assert!(model.stats().voxels > 0);
}
