// The word buffer, bound as up to four ranges of 2^chunk_shift words each: storage bindings are
// limited in size (128 MiB on lavapipe/llvmpipe), buffers far less, so a large structure is one
// buffer seen through several bindings. Unused bindings repeat the first range.
@group(0) @binding(1) var<storage, read> words0: array<u32>;
@group(0) @binding(2) var<storage, read> words1: array<u32>;
@group(0) @binding(3) var<storage, read> words2: array<u32>;
@group(0) @binding(4) var<storage, read> words3: array<u32>;

// Word `i` of the buffer.
fn word(i: u32) -> u32 {
    let range = i >> params.chunk_shift;
    let j = i & ((1u << params.chunk_shift) - 1u);
    switch range {
        case 0u: { return words0[j]; }
        case 1u: { return words1[j]; }
        case 2u: { return words2[j]; }
        default: { return words3[j]; }
    }
}
