// The word buffer, bound as up to twelve ranges of 2^chunk_shift words each (the kernel variant
// for structures larger than one binding; see words.wgsl): storage bindings are
// limited in size (128 MiB on lavapipe/llvmpipe), buffers far less (2 GiB there), so a large
// structure is one buffer seen through several bindings (12 × 128 MiB = 1.5 GiB on lavapipe).
// Unused bindings repeat the first range. With the hits buffer the kernel needs 13 storage
// buffers per stage (lavapipe: 32, llvmpipe GL: 16, desktop GPUs: more).
@group(0) @binding(1) var<storage, read> words0: array<u32>;
@group(0) @binding(2) var<storage, read> words1: array<u32>;
@group(0) @binding(3) var<storage, read> words2: array<u32>;
@group(0) @binding(4) var<storage, read> words3: array<u32>;
@group(0) @binding(5) var<storage, read> words4: array<u32>;
@group(0) @binding(6) var<storage, read> words5: array<u32>;
@group(0) @binding(7) var<storage, read> words6: array<u32>;
@group(0) @binding(8) var<storage, read> words7: array<u32>;
@group(0) @binding(9) var<storage, read> words8: array<u32>;
@group(0) @binding(10) var<storage, read> words9: array<u32>;
@group(0) @binding(11) var<storage, read> words10: array<u32>;
@group(0) @binding(12) var<storage, read> words11: array<u32>;

// Word `i` of the buffer.
fn word(i: u32) -> u32 {
    let range = i >> params.chunk_shift;
    let j = i & ((1u << params.chunk_shift) - 1u);
    switch range {
        case 0u: { return words0[j]; }
        case 1u: { return words1[j]; }
        case 2u: { return words2[j]; }
        case 3u: { return words3[j]; }
        case 4u: { return words4[j]; }
        case 5u: { return words5[j]; }
        case 6u: { return words6[j]; }
        case 7u: { return words7[j]; }
        case 8u: { return words8[j]; }
        case 9u: { return words9[j]; }
        case 10u: { return words10[j]; }
        default: { return words11[j]; }
    }
}
