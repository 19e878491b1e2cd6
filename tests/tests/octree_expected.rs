//! Every figure of `expected.json` (written by an independent reader of ooc_svo_builder files)
//! reproduced exactly: SVO and DAG nodes per level and brick-encoding bytes, with both reducers.

use std::path::Path;
use svdag_core::{Reducer, Stats, Svo, Timings, WordBuffer, import_octree};
use svdag_tests::{expected, fixtures, shared_or_skip};

fn check(octree: &Path, expected_json: &Path, name: &str) {
    let e = expected(expected_json, name);
    let import = import_octree(octree).unwrap_or_else(|err| panic!("{name}: {err}"));
    assert_eq!(import.voxels.depth().get(), e.depth, "{name}: depth");
    assert_eq!(import.voxels.len() as u64, e.voxels, "{name}: voxels");
    let svo = Svo::build(&import.voxels);
    let dag = svo.reduce(Reducer::Hash);
    let stats = Stats::of_dag(name, &dag, Timings::default());
    let svo_levels: Vec<u64> = stats.levels.iter().map(|l| l.svo_nodes).collect();
    let dag_levels: Vec<u64> = stats.levels.iter().map(|l| l.dag_nodes).collect();
    assert_eq!(svo_levels, e.svo_nodes_per_level, "{name}: SVO nodes per level");
    assert_eq!(dag_levels, e.dag_nodes_per_level, "{name}: DAG nodes per level");
    assert_eq!(stats.svo.nodes, import.header.n_nodes, "{name}: SVO nodes = records in the file");
    assert_eq!(stats.svo.bytes, e.svo_bytes, "{name}: SVO bytes");
    assert_eq!(stats.dag.bytes, e.dag_bytes, "{name}: DAG bytes");
    // The encoded buffers have exactly the sizes the statistics claim.
    let svo_words = WordBuffer::from_svo(&svo).expect("encode svo");
    let dag_words = WordBuffer::from_dag(&dag).expect("encode dag");
    assert_eq!(svo_words.bytes(), e.svo_bytes, "{name}: encoded SVO bytes");
    assert_eq!(dag_words.bytes(), e.dag_bytes, "{name}: encoded DAG bytes");
    // And the sort reducer gives the same DAG, word for word.
    let sorted = WordBuffer::from_dag(&svo.reduce(Reducer::Sort)).expect("encode");
    assert_eq!(sorted, dag_words, "{name}: sort reducer differs from hash reducer");
    println!("{name}: {} voxels, SVO {} B, DAG {} B — all figures match", e.voxels, e.svo_bytes, e.dag_bytes);
}

#[test]
fn bundled_octrees_match_expected_figures() {
    let dir = fixtures().join("octree");
    let json = dir.join("expected.json");
    for name in ["bunny64_1.octree", "bunny128_1.octree", "payload/bunny64_1.octree"] {
        check(&dir.join(name), &json, name);
    }
}

#[test]
fn shared_octrees_match_expected_figures() {
    let Some(shared) = shared_or_skip("shared_octrees_match_expected_figures") else { return };
    let dir = shared.join("octree");
    let json = dir.join("expected.json");
    for name in [
        "bunny64_1.octree",
        "bunny128_1.octree",
        "bunny256_1.octree",
        "bunny512_1.octree",
        "payload/bunny64_1.octree",
        "payload/bunny128_1.octree",
    ] {
        check(&dir.join(name), &json, name);
    }
}

#[test]
fn payload_records_are_read_in_voxel_order() {
    let import = import_octree(fixtures().join("octree/payload/bunny64_1.octree")).expect("import");
    let payload = import.payload.expect("a payload file has payload");
    assert_eq!(payload.len(), import.voxels.len());
    // Normals written by the peer are unit vectors.
    for p in &payload {
        let len = p.normal.iter().map(|c| c * c).sum::<f32>().sqrt();
        assert!((len - 1.0).abs() < 1e-3, "normal {:?}", p.normal);
    }
    let geometry = import_octree(fixtures().join("octree/bunny64_1.octree")).expect("import");
    assert!(geometry.payload.is_none());
    assert_eq!(geometry.voxels, import.voxels, "payload and geometry files hold the same voxels");
}
