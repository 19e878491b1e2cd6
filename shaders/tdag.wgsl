// Reading the TDAG's compact word buffer (defined in Rust in svdag-core's `tdag_layout` module,
// layout in docs/formats.md; mirrored by svdag_core::trace::tdag function by function):
// - words 0..3: the brick count, the interior levels B = D-2, a reserved zero;
// - a 46-word descriptor per interior level l at word 3 + 46 l: the info word (reference width w
//   in bits 0-7; at the root level the root's child mask in bits 8-15), the level's node count,
//   then per class (the 22 canonical child masks, ascending) its record (first word in bits 0-26,
//   w - 1 in bits 27-31) and its node count;
//   (the kernel reads words 0 .. 3 + 46 B from their uniform copy, tdag_directory.wgsl);
// - the oriented bricks at word 3 + 46 B, two words each;
// - each level's nodes class by class, each popcount(mask) references of w bits, bit-packed (bit
//   b is bit b % 32 of word b / 32): child code << 6 | symmetry (a child's code: its class in the
//   low 5 bits, then its index in the class); from the last interior level, an oriented brick's
//   index.

const TDAG_DIRECTORY_WORDS: u32 = 3u;
const TDAG_LEVEL_WORDS: u32 = 46u;
const TDAG_CLASS_WORDS: u32 = 2u;
const TDAG_CLASS_BITS: u32 = 5u;
const TDAG_SYMMETRY_BITS: u32 = 6u;
const DESC_CLASSES: u32 = 2u;
const RECORD_START_BITS: u32 = 27u;
// The 22 canonical child masks, ascending, four to a word.
const TDAG_CLASS_MASKS_0: u32 = 0x06030100u;
const TDAG_CLASS_MASKS_1: u32 = 0x17160f07u;
const TDAG_CLASS_MASKS_2: u32 = 0x1e1b1918u;
const TDAG_CLASS_MASKS_3: u32 = 0x3f3d3c1fu;
const TDAG_CLASS_MASKS_4: u32 = 0x7e6f6b69u;
const TDAG_CLASS_MASKS_5: u32 = 0x0000ff7fu;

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

// The child mask of class `c` below the root, chosen by arithmetic rather than a memory
// read (a read a descent is what the kernel pays for on lavapipe; the arithmetic is nearly free).
fn tdag_class_mask(c: u32) -> u32 {
    let q = min(c >> 2u, 5u);
    var v = select(TDAG_CLASS_MASKS_0, TDAG_CLASS_MASKS_1, q == 1u);
    v = select(v, TDAG_CLASS_MASKS_2, q == 2u);
    v = select(v, TDAG_CLASS_MASKS_3, q == 3u);
    v = select(v, TDAG_CLASS_MASKS_4, q == 4u);
    v = select(v, TDAG_CLASS_MASKS_5, q == 5u);
    return (v >> (8u * (c & 3u))) & 0xffu;
}

// The bit position of the first child reference (x), the child mask (y) and the reference width
// (z) of a node of class record `record` with index `local` in its class, mask `mask`.
fn node_at(record: u32, local: u32, mask: u32) -> vec3<u32> {
    let w = (record >> RECORD_START_BITS) + 1u;
    let start = record & ((1u << RECORD_START_BITS) - 1u);
    return vec3<u32>(start * 32u + local * countOneBits(mask) * w, mask, w);
}

// The root (level 0): its references start where class 0 of level 0 does; its mask is in the
// level's info word (bits 8-15), as it is the one node not brought to a canonical form.
fn tdag_root() -> vec3<u32> {
    let d = tdag_level(0u);
    return node_at(tdag_record(d + DESC_CLASSES), 0u, (tdag_record(d) >> 8u) & 0xffu);
}

// Node `code` of interior level `l` >= 1 (its class in the low TDAG_CLASS_BITS, its index in the
// class above them): the bit position of its first child reference, its child mask and the
// level's reference width; one read of the class record (from the uniform directory,
// tdag_directory.wgsl), the mask from the class.
fn tdag_node(l: u32, code: u32) -> vec3<u32> {
    let c = code & ((1u << TDAG_CLASS_BITS) - 1u);
    let record = tdag_record(tdag_level(l) + DESC_CLASSES + TDAG_CLASS_WORDS * c);
    return node_at(record, code >> TDAG_CLASS_BITS, tdag_class_mask(c));
}

// Child reference `rank` of the node whose references start at bit `pos` and are `w` bits wide:
// the child's code shifted left by 6, or'ed with its symmetry; from the last interior level, the
// index of an oriented brick.
fn tdag_child(w: u32, pos: u32, rank: u32) -> u32 {
    return read_bits(pos + rank * w, w);
}

// Word index of oriented brick `i` (the bricks follow the descriptors of the `brick_level`
// interior levels).
fn tdag_brick(brick_level: u32, i: u32) -> u32 {
    return tdag_level(brick_level) + 2u * i;
}
