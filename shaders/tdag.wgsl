// Reading the TDAG's compact word buffer (defined in Rust in svdag-core's `tdag_layout` module,
// layout in docs/formats.md; mirrored by svdag_core::trace::tdag function by function):
// - words 0..3: the brick count, the interior levels B = D-2, a reserved zero;
// - a 98-word descriptor per interior level l at word 3 + 98 l: the info word (reference width
//   w in bits 0-7, class count bits 16-23, class bits bits 24-28), the level's node count, then
//   per class its first word, its form (child mask in bits 0-7, w in bits 8-15, the next level's
//   class bits in bits 16-18) and its node count;
// - the oriented bricks at word 3 + 98 B, two words each;
// - each level's nodes class by class, each popcount(mask) references of w bits, bit-packed (bit
//   b is bit b % 32 of word b / 32): child code << 6 | symmetry (a child's code: its class in the
//   low class bits of its level, then its index in the class); from the last interior level, an
//   oriented brick's index.

const TDAG_DIRECTORY_WORDS: u32 = 3u;
const TDAG_LEVEL_WORDS: u32 = 98u;
const TDAG_CLASS_WORDS: u32 = 3u;
const TDAG_SYMMETRY_BITS: u32 = 6u;
const DESC_CLASSES: u32 = 2u;

// Word index of the descriptor of interior level `l`.
fn tdag_level(l: u32) -> u32 {
    return TDAG_DIRECTORY_WORDS + l * TDAG_LEVEL_WORDS;
}

// The w-bit value (1 <= w <= 32) that starts at bit `pos` of the buffer. Both words are read
// without a branch; the second is used only when the value straddles, so that a read one past
// the end (the last reference of the last class) is harmless under wgpu's bounds checks. The
// Rust twin reads the second only when it is used, which gives the same value.
fn read_bits(pos: u32, w: u32) -> u32 {
    let i = pos >> 5u;
    let s = pos & 31u;
    let lo = word(i) >> s;
    let hi = word(i + 1u);
    let v = select(lo, lo | (hi << (32u - s)), s + w > 32u);
    return v & (0xffffffffu >> (32u - w));
}

// Node `code` of interior level `l`, whose codes have `class_bits` class bits (its parent's
// info word says how many): the bit position of its first child reference (x), its child mask
// (y) and its info word (z: the level's reference width in bits 0-7, the class bits of the next
// level's codes in bits 8-10), from the two words of its class record that the descent needs.
fn tdag_node(l: u32, code: u32, class_bits: u32) -> vec3<u32> {
    let node_class = code & ((1u << class_bits) - 1u);
    let local = code >> class_bits;
    let record = tdag_level(l) + DESC_CLASSES + TDAG_CLASS_WORDS * node_class;
    let form = word(record + 1u);
    let mask = form & 0xffu;
    let w = (form >> 8u) & 0xffu;
    return vec3<u32>(word(record) * 32u + local * countOneBits(mask) * w, mask, form >> 8u);
}

// The class bits of the next level's codes, from a node's info word.
fn tdag_next_class_bits(info: u32) -> u32 {
    return (info >> 8u) & 7u;
}

// Child reference `rank` of the node whose references start at bit `pos` (`info`: its level's
// info word): the child's code shifted left by 6, or'ed with its symmetry; from the last interior
// level, the index of an oriented brick.
fn tdag_child(info: u32, pos: u32, rank: u32) -> u32 {
    let w = info & 0xffu;
    return read_bits(pos + rank * w, w);
}

// Word index of oriented brick `i` (the bricks follow the descriptors of the `brick_level`
// interior levels).
fn tdag_brick(brick_level: u32, i: u32) -> u32 {
    return tdag_level(brick_level) + 2u * i;
}
