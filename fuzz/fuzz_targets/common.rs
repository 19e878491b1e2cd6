// Shared by the fuzz targets: a scratch folder on tmpfs and the budget every target runs under.
#![allow(dead_code)]

use std::path::PathBuf;
use svdag_core::MemoryBudget;

/// 256 MiB: a blow-up past it is a typed refusal, and libFuzzer's -rss_limit_mb catches the rest.
pub fn budget() -> MemoryBudget {
    MemoryBudget::bytes(256 << 20)
}

/// A folder of this process for scratch files (tmpfs when there is one).
pub fn scratch() -> PathBuf {
    let base = if std::path::Path::new("/dev/shm").is_dir() { PathBuf::from("/dev/shm") } else { std::env::temp_dir() };
    let dir = base.join(format!("svdag-fuzz-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("scratch folder");
    dir
}

/// Exercises a loaded DAG or SVO buffer the way the tools do: count, query, walk.
pub fn exercise(buffer: &svdag_core::WordBuffer) {
    let n = buffer.voxel_count();
    let g = buffer.depth().grid() as u32;
    for c in [[0, 0, 0], [g - 1, g / 2, 1], [g, 0, 0]] {
        let _ = buffer.contains(c);
    }
    let walked = buffer.voxels().take(10_000).count() as u64;
    assert!(walked <= n, "the walk yields no more voxels than the count");
    if n <= 100_000 {
        assert_eq!(buffer.voxels().count() as u64, n);
    }
}
