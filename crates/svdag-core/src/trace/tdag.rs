//! Twin of `shaders/tdag.wgsl`: reading the TDAG's compact word buffer (layout in
//! `docs/formats.md` and the crate's `tdag_layout` module): level descriptors, bit-packed child
//! references of a fixed width per level, nodes found from their class and their index in it,
//! oriented bricks.

use super::words::word;
pub use crate::tdag_layout::{
    DESC_CLASSES, TDAG_CLASS_WORDS, TDAG_DIRECTORY_WORDS, TDAG_LEVEL_WORDS, TDAG_SYMMETRY_BITS,
};

/// Word index of the descriptor of interior level `l`.
pub fn tdag_level(l: u32) -> u32 {
    TDAG_DIRECTORY_WORDS + l * TDAG_LEVEL_WORDS
}

/// The `w`-bit value (`1 <= w <= 32`) that starts at bit `pos` of the buffer (bit `b` is bit
/// `b % 32` of word `b / 32`; values may straddle two words).
pub fn read_bits(words: &[u32], pos: u32, w: u32) -> u32 {
    let i = pos >> 5;
    let s = pos & 31;
    let mut v = word(words, i) >> s;
    if s + w > 32 {
        v |= word(words, i + 1) << (32 - s);
    }
    v & (0xffff_ffff >> (32 - w))
}

/// Node `code` of interior level `l`, whose codes have `class_bits` class bits (its parent's
/// info word says how many): the bit position of its first child reference, its child mask and
/// its info word (the level's reference width in bits 0–7, the class bits of the next level's
/// codes in bits 8–10). All nodes of a class have the same size, so no pointer is stored; the
/// class record holds everything the descent needs, two reads.
pub fn tdag_node(words: &[u32], l: u32, code: u32, class_bits: u32) -> [u32; 3] {
    let node_class = code & ((1 << class_bits) - 1);
    let local = code >> class_bits;
    let record = tdag_level(l) + DESC_CLASSES + TDAG_CLASS_WORDS * node_class;
    let form = word(words, record + 1);
    let mask = form & 0xff;
    let w = (form >> 8) & 0xff;
    [word(words, record) * 32 + local * mask.count_ones() * w, mask, form >> 8]
}

/// The class bits of the next level's codes, from a node's info word.
pub fn tdag_next_class_bits(info: u32) -> u32 {
    (info >> 8) & 7
}

/// Child reference `rank` of the node whose references start at bit `pos` (`info`: its level's
/// info word): the child's code shifted left by 6, or'ed with its symmetry; from the last interior
/// level, the index of an oriented brick.
pub fn tdag_child(words: &[u32], info: u32, pos: u32, rank: u32) -> u32 {
    let w = info & 0xff;
    read_bits(words, pos + rank * w, w)
}

/// Word index of oriented brick `i` (the bricks follow the descriptors of the `brick_level`
/// interior levels).
pub fn tdag_brick(brick_level: u32, i: u32) -> u32 {
    tdag_level(brick_level) + 2 * i
}
