// The brick encoding of svdag word buffers, as the GPU reads it.
//
// Defined once in Rust (svdag-core, module `encode`) and once here:
// - a node at level <= D-3: a header word whose low 8 bits are the child mask (the other bits
//   are zero), then one word index per present child, in slot order;
// - a node at level D-2: a 4^3 brick, two words holding a 64-bit voxel mask, low word first, bit
//   index slot(level D-1) * 8 + slot(level D);
// - child slot k = x | y << 1 | z << 2 at every level; the root is word 0.
// The SVO and the DAG share this layout, so one traversal serves both; the TDAG has its compact
// layout (tdag.wgsl).

const HEADER_MASK_BITS: u32 = 0xffu;

// The child mask held in a header word.
fn child_mask(header: u32) -> u32 {
    return header & HEADER_MASK_BITS;
}

// Whether slot `slot` is present in `mask`.
fn has_child(mask: u32, slot: u32) -> bool {
    return ((mask >> slot) & 1u) == 1u;
}

// The rank of `slot` among the present children: the child's pointer is at word node + 1 + rank.
fn child_rank(mask: u32, slot: u32) -> u32 {
    return countOneBits(mask & ((1u << slot) - 1u));
}

// The 8-bit child mask of the level D-1 node in slot `upper` of a brick.
fn brick_octant_mask(lo: u32, hi: u32, upper: u32) -> u32 {
    let w = select(lo, hi, upper >= 4u);
    return (w >> ((upper & 3u) * 8u)) & 0xffu;
}
