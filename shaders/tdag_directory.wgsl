// The TDAG variant's copy of the word buffer's directory — words 0 .. 3 + 46 B: the brick count,
// the interior levels and each level's descriptor with its class records (tdag.wgsl) — in a
// uniform buffer, one word in the x of each vec4 (a uniform array's stride is 16 bytes). Made by
// svdag_gpu's GpuWords::upload; TDAG_DIRECTORY_CAPACITY (the variant's constant) holds the
// directory of the deepest grid. Why a copy: a class record is read at every descent, and on
// lavapipe a storage read at a per-invocation index is a loop over the SIMD lanes with a bounds
// check and a branch for each lane, where a uniform read is one gather (BENCHMARKS.md, issue 10:
// TDAG/DAG 1.22–1.27 → 1.10–1.20 for shadow rays). The CPU twin reads the same words from the
// buffer (svdag_core::trace::tdag::tdag_record).

@group(0) @binding(16) var<uniform> tdag_directory: array<vec4<u32>, TDAG_DIRECTORY_CAPACITY>;

// Word `i` of the buffer, `i` within its directory.
fn tdag_record(i: u32) -> u32 {
    return tdag_directory[i].x;
}
