//! Twin of `shaders/tdag.wgsl`: reading the TDAG's compact word buffer (layout in
//! `docs/formats.md` and the crate's `tdag_layout` module): level descriptors, bit-packed child
//! references of a fixed width per level, nodes found from their class and their index in it,
//! oriented bricks.

use super::words::word;
pub use crate::tdag_layout::{
    DESC_CLASSES, TDAG_CLASS_BITS, TDAG_CLASS_MASK_WORDS, TDAG_CLASS_WORDS, TDAG_DIRECTORY_WORDS, TDAG_LEVEL_WORDS,
    TDAG_SYMMETRY_BITS,
};

/// Bits of a class record that hold its first word; the level's reference width less one is
/// above them.
pub const RECORD_START_BITS: u32 = 27;

/// Word `i` of the buffer's directory (its first `tdag_level(B)` words): twin of
/// `tdag_directory.wgsl`'s, which reads them from a uniform copy (a storage read at a
/// per-invocation index costs lavapipe a loop over the SIMD lanes); here the buffer itself.
pub fn tdag_record(words: &[u32], i: u32) -> u32 {
    word(words, i)
}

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

/// The child mask of class `class` below the root: the canonical masks in ascending order, four
/// to a word (`TDAG_CLASS_MASK_WORDS`), chosen by arithmetic rather than a memory read.
pub fn tdag_class_mask(class: u32) -> u32 {
    let q = (class >> 2).min(5);
    (TDAG_CLASS_MASK_WORDS[q as usize] >> (8 * (class & 3))) & 0xff
}

/// The bit position of the first child reference (x), the child mask (y) and the reference width
/// (z) of a node of class record `record` with index `local` in its class, mask `mask`.
fn node_at(record: u32, local: u32, mask: u32) -> [u32; 3] {
    let w = (record >> RECORD_START_BITS) + 1;
    let start = record & ((1 << RECORD_START_BITS) - 1);
    [start * 32 + local * mask.count_ones() * w, mask, w]
}

/// The root (level 0): its references start where class 0 of level 0 does; its mask is in the
/// level's info word (bits 8–15), as it is the one node not brought to a canonical form.
pub fn tdag_root(words: &[u32]) -> [u32; 3] {
    let d = tdag_level(0);
    node_at(tdag_record(words, d + DESC_CLASSES), 0, (tdag_record(words, d) >> 8) & 0xff)
}

/// Node `code` of interior level `l >= 1` (its class in the low [`TDAG_CLASS_BITS`], its index in
/// the class above them): the bit position of its first child reference, its child mask and the
/// level's reference width. All nodes of a class have the same size, so no pointer is stored; one
/// read of the class record, the mask from the class.
pub fn tdag_node(words: &[u32], l: u32, code: u32) -> [u32; 3] {
    let class = code & ((1 << TDAG_CLASS_BITS) - 1);
    let record = tdag_record(words, tdag_level(l) + DESC_CLASSES + TDAG_CLASS_WORDS * class);
    node_at(record, code >> TDAG_CLASS_BITS, tdag_class_mask(class))
}

/// Child reference `rank` of the node whose references start at bit `pos` and are `w` bits wide:
/// the child's code shifted left by 6, or'ed with its symmetry; from the last interior level, the
/// index of an oriented brick.
pub fn tdag_child(words: &[u32], w: u32, pos: u32, rank: u32) -> u32 {
    read_bits(words, pos + rank * w, w)
}

/// Word index of oriented brick `i` (the bricks follow the descriptors of the `brick_level`
/// interior levels).
pub fn tdag_brick(brick_level: u32, i: u32) -> u32 {
    tdag_level(brick_level) + 2 * i
}
