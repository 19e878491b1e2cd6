//! Helpers for the end-to-end tests: where the fixtures are, and the optional `../shared` data.
//!
//! Fixtures in `tests/fixtures` are part of the repository (credits in the README). Tests that need
//! the larger files of `../shared` find them through [`shared_dir`] and print that they skipped
//! when it is absent.

use std::path::PathBuf;

/// The repository's fixture folder.
pub fn fixtures() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("fixtures")
}

/// `../shared` beside the repository (or `$SVDAG_SHARED`), when present.
pub fn shared_dir() -> Option<PathBuf> {
    let dir = match std::env::var_os("SVDAG_SHARED") {
        Some(d) => PathBuf::from(d),
        None => PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../shared"),
    };
    dir.join("octree/expected.json").exists().then_some(dir)
}

/// `shared_dir()`, printing a skip notice for `test` when absent.
pub fn shared_or_skip(test: &str) -> Option<PathBuf> {
    let d = shared_dir();
    if d.is_none() {
        println!("SKIPPED {test}: ../shared (or $SVDAG_SHARED) is absent");
    }
    d
}

/// The figures `expected.json` gives for one `.octree` file.
#[derive(Debug, Clone)]
pub struct Expected {
    /// SVO nodes per level, voxels last.
    pub svo_nodes_per_level: Vec<u64>,
    /// DAG nodes per level.
    pub dag_nodes_per_level: Vec<u64>,
    /// Brick-encoding bytes of the SVO.
    pub svo_bytes: u64,
    /// Brick-encoding bytes of the DAG.
    pub dag_bytes: u64,
    /// Voxels.
    pub voxels: u64,
    /// Depth.
    pub depth: u32,
}

/// Reads `expected.json` (`name` as keyed there, e.g. `payload/bunny64_1.octree`).
pub fn expected(json_path: &std::path::Path, name: &str) -> Expected {
    let text = std::fs::read_to_string(json_path).expect("expected.json readable");
    let v: serde_json::Value = serde_json::from_str(&text).expect("expected.json parses");
    let e = &v[name];
    let list = |k: &str| e[k].as_array().expect(k).iter().map(|x| x.as_u64().expect("number")).collect();
    Expected {
        svo_nodes_per_level: list("svo_nodes_per_level"),
        dag_nodes_per_level: list("dag_nodes_per_level"),
        svo_bytes: e["brick_encoding_bytes"]["svo"].as_u64().expect("svo bytes"),
        dag_bytes: e["brick_encoding_bytes"]["dag"].as_u64().expect("dag bytes"),
        voxels: e["leaves_voxels"].as_u64().expect("voxels"),
        depth: e["depth"].as_u64().expect("depth") as u32,
    }
}
