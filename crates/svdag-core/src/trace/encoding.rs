//! Twin of `shaders/encoding.wgsl`: decoding header words, child ranks and bricks.

/// The child mask held in a header word.
pub fn child_mask(header: u32) -> u32 {
    header & crate::encode::HEADER_MASK_BITS
}

/// Whether slot `slot` is present in `mask`.
pub fn has_child(mask: u32, slot: u32) -> bool {
    (mask >> slot) & 1 == 1
}

/// The rank of `slot` among the present children.
pub fn child_rank(mask: u32, slot: u32) -> u32 {
    (mask & ((1 << slot) - 1)).count_ones()
}

/// The 8-bit mask of the level `D − 1` node in slot `upper` of a brick.
pub fn brick_octant_mask(lo: u32, hi: u32, upper: u32) -> u32 {
    let w = if upper >= 4 { hi } else { lo };
    (w >> ((upper & 3) * 8)) & 0xff
}
