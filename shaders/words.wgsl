// The word buffer in one storage binding: the kernel variant for structures within the
// adapter's binding size (128 MiB on lavapipe/llvmpipe). Larger ones use words_split.wgsl,
// which defines the same `word` over twelve bindings; each extra binding costs every invocation
// (on lavapipe twelve make the kernel almost twice as slow), so the split variant is only used
// when needed.
@group(0) @binding(1) var<storage, read> words0: array<u32>;

// Word `i` of the buffer.
fn word(i: u32) -> u32 {
    return words0[i];
}
