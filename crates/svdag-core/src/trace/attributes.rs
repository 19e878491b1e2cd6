//! Twin of `shaders/attributes.wgsl`: a hit's colour and normal, from the attribute buffer
//! (layout in the crate's `attribute_buffer` module and `docs/formats.md`) — the hit voxel's rank
//! found by the structure's voxel counts, then the colour and the normal at that rank decoded
//! from their words.

use super::encoding::{child_mask, child_rank};
use super::params::Params;
use super::shade::ALBEDO;
use super::symmetry::{child_map, map_slot};
use super::tdag::{TDAG_CLASS_BITS, TDAG_SYMMETRY_BITS, tdag_brick, tdag_child, tdag_node};
use super::words::word;
use super::{Hit, MISS, dot, scale};

/// Words of a TDAG level's entry in the counts table: its field width, then each of the 22
/// classes' first bit.
pub const TDAG_COUNT_ENTRY_WORDS: u32 = 1 + crate::TDAG_CLASSES;
/// Voxels of a block of the block-palette codec.
pub const COLOUR_BLOCK_VOXELS: u32 = crate::BLOCK_VOXELS as u32;
/// Low bits of a block record (the tracer's block layout) that hold the block's index width.
pub const BLOCK_RECORD_SHIFT: u32 = crate::colours::TRACER_RECORD_SHIFT;
/// The mask of those bits.
pub const BLOCK_RECORD_WIDTH_MASK: u32 = crate::colours::TRACER_RECORD_WIDTH_MASK;

/// `Params::attributes` bit: shade with the colours.
pub const ATTRIBUTE_COLOURS: u32 = 1;
/// `Params::attributes` bit: shade with the normals.
pub const ATTRIBUTE_NORMALS: u32 = 2;

/// Word `i` of the attribute buffer.
#[inline]
pub fn attribute_word(attributes: &[u32], i: u32) -> u32 {
    attributes[i as usize]
}

/// Header word `i` of the attribute buffer. The kernel reads this, [`attribute_first`] and
/// [`count_table`] from its uniform copy of the buffer's directory
/// ([`AttributeBuffer::directory`](crate::AttributeBuffer::directory)), the same words.
#[inline]
pub fn attribute_header(attributes: &[u32], i: u32) -> u32 {
    attribute_word(attributes, i)
}

/// The first word of the data described at header word `desc` (a palette's size).
#[inline]
pub fn attribute_first(attributes: &[u32], desc: u32) -> u32 {
    attribute_word(attributes, attribute_header(attributes, desc + 1))
}

/// Word `i` of the counts' table (at the counts' start).
#[inline]
pub fn count_table(attributes: &[u32], i: u32) -> u32 {
    attribute_word(attributes, attribute_header(attributes, 1) + i)
}

/// Bits that tell `n` values apart (0 for one value).
pub fn bits_for(n: u32) -> u32 {
    if n <= 1 { 0 } else { 32 - (n - 1).leading_zeros() }
}

/// The `w`-bit field (`w <= 32`) at bit `pos` of the region starting at word `base`.
pub fn attribute_bits(attributes: &[u32], base: u32, pos: u32, w: u32) -> u32 {
    if w == 0 {
        return 0;
    }
    let i = base + (pos >> 5);
    let s = pos & 31;
    let mut v = attribute_word(attributes, i) >> s;
    if s + w > 32 {
        v |= attribute_word(attributes, i + 1) << (32 - s);
    }
    v & (0xffff_ffff >> (32 - w))
}

/// The child slot of voxel (or node corner) `cell` at level `l` (the slot taken from level `l`
/// to `l + 1`).
pub fn slot_at(cell: [u32; 3], depth: u32, l: u32) -> u32 {
    let b = depth - 1 - l;
    (cell[0] >> b & 1) | (cell[1] >> b & 1) << 1 | (cell[2] >> b & 1) << 2
}

/// Set bits of the 64-bit mask `lo | hi << 32` below bit `b`.
pub fn ones_below(lo: u32, hi: u32, b: u32) -> u32 {
    if b < 32 {
        return (lo & ((1 << b) - 1)).count_ones();
    }
    lo.count_ones() + (hi & ((1 << (b - 32)) - 1)).count_ones()
}

/// Header word of the rank table's first word; the next holds its level.
pub const RANK_TABLE_HEADER: u32 = 12;

/// The entry of the rank table (at the table's level `k`) of the cell that holds `cell`, a voxel
/// or the corner of a node at `level`: the cell's Morton code, from the voxel's slots above `k`
/// (only those above `level`, for a node above the table's level: its first cell).
pub fn rank_table_cell(cell: [u32; 3], level: u32, depth: u32, k: u32) -> u32 {
    let mut code = 0u32;
    for l in 0..k {
        let s = if l < level { slot_at(cell, depth, l) } else { 0 };
        code = code << 3 | s;
    }
    code
}

/// The rank of the first voxel of the node at `level` whose corner is `cell` (the voxel itself
/// at `level == depth`), in the buffer's voxel order: the rank table's entry of its cell at the
/// table's level gives the voxels before that cell and the node there, then one count field a
/// level — an SVO's or DAG's at the pointer taken, a TDAG's (with `symmetric`) at the stored
/// reference its slot map leads to, whose voxels come in the stored order of the children — and
/// in the brick the set bits before the voxel's (stored bits, through the map, for a TDAG).
pub fn voxel_rank(words: &[u32], attributes: &[u32], cell: [u32; 3], level: u32, depth: u32, symmetric: u32) -> u32 {
    let brick_level = depth - 2;
    let counts = attribute_header(attributes, 1);
    let k = attribute_header(attributes, RANK_TABLE_HEADER + 1);
    let entry =
        attribute_header(attributes, RANK_TABLE_HEADER) + (2 + symmetric) * rank_table_cell(cell, level, depth, k);
    let mut rank = attribute_word(attributes, entry);
    if level <= k {
        return rank;
    }
    let mut node = attribute_word(attributes, entry + 1);
    let top = level.min(brick_level);
    if symmetric != 0 {
        let mut imap = attribute_word(attributes, entry + 2);
        if k < brick_level {
            let mut code = node;
            let [mut pos, mut mask, mut w] = tdag_node(words, k, code);
            for l in k..top {
                let class = code & ((1 << TDAG_CLASS_BITS) - 1);
                let local = code >> TDAG_CLASS_BITS;
                let r = child_rank(mask, map_slot(imap, slot_at(cell, depth, l)));
                let entry = l * TDAG_COUNT_ENTRY_WORDS;
                let cw = count_table(attributes, entry);
                let first = count_table(attributes, entry + 1 + class) + local * mask.count_ones() * cw;
                rank += attribute_bits(attributes, counts, first + r * cw, cw);
                let child = tdag_child(words, w, pos, r);
                if l + 1 < brick_level {
                    imap = child_map(imap, child & 63);
                    code = child >> TDAG_SYMMETRY_BITS;
                    [pos, mask, w] = tdag_node(words, l + 1, code);
                } else {
                    // An oriented brick: stored as its parent sees it.
                    node = tdag_brick(brick_level, child);
                }
            }
        }
        if level > brick_level {
            // The brick's voxels in stored bit order: its stored octants, each's stored voxels.
            let mut b = map_slot(imap, slot_at(cell, depth, brick_level)) * 8;
            if level == depth {
                b += map_slot(imap, slot_at(cell, depth, brick_level + 1));
            }
            rank += ones_below(word(words, node), word(words, node + 1), b);
        }
        return rank;
    }
    for l in k..top {
        let i = node + 1 + child_rank(child_mask(word(words, node)), slot_at(cell, depth, l));
        let cw = count_table(attributes, 2 * l + 1);
        rank += attribute_bits(attributes, counts, count_table(attributes, 2 * l).wrapping_add(i.wrapping_mul(cw)), cw);
        node = word(words, i);
    }
    if level > brick_level {
        let mut b = slot_at(cell, depth, brick_level) * 8;
        if level == depth {
            b += slot_at(cell, depth, brick_level + 1);
        }
        rank += ones_below(word(words, node), word(words, node + 1), b);
    }
    rank
}

/// Header word of the colours' descriptor.
pub const COLOUR_DESCRIPTOR: u32 = 2;
/// Header word of the normals' descriptor.
pub const NORMAL_DESCRIPTOR: u32 = 7;

/// The 24-bit value at rank `rank` of the values described at header word `desc` (codec 0
/// `Rgb8`, 1 `Palette`, 2 `BlockPalette` in the tracer's block layout, 3 raw 16-bit normal
/// codes; the start of the words; the region starts): a block palette's record holds a block of
/// one colour's value, else where the block's indices and values are and the indices' width.
pub fn attribute_value(attributes: &[u32], desc: u32, rank: u32) -> u32 {
    let codec = attribute_header(attributes, desc);
    let at = attribute_header(attributes, desc + 1);
    if codec == 0 {
        return attribute_bits(attributes, at, rank * 24, 24);
    }
    if codec == 3 {
        return attribute_bits(attributes, at, rank * 16, 16);
    }
    if codec == 1 {
        let pbits = bits_for(attribute_first(attributes, desc));
        let p = attribute_bits(attributes, at + attribute_header(attributes, desc + 2), rank * pbits, pbits);
        return attribute_word(attributes, at + 1 + p);
    }
    let record = attribute_word(attributes, at + attribute_header(attributes, desc + 2) + rank / COLOUR_BLOCK_VOXELS);
    let kbits = record & BLOCK_RECORD_WIDTH_MASK;
    if kbits == 0 {
        return record >> BLOCK_RECORD_SHIFT;
    }
    let block = at + attribute_header(attributes, desc + 3) + (record >> BLOCK_RECORD_SHIFT);
    let j = attribute_bits(attributes, block, (rank % COLOUR_BLOCK_VOXELS) * kbits, kbits);
    attribute_word(attributes, block + 2 * kbits + j)
}

/// The colour at rank `rank`, as `[0, 1]` sRGB values.
pub fn voxel_colour(attributes: &[u32], rank: u32) -> [f32; 3] {
    let c = attribute_value(attributes, COLOUR_DESCRIPTOR, rank);
    [(c >> 16) & 255, (c >> 8) & 255, c & 255].map(|x| x as f32 * (1.0 / 255.0))
}

/// The unit vector of a 16-bit octahedral code (the inverse of
/// [`encode_normal`](crate::encode_normal)): the square `[−1, 1]²` back onto the octahedron, its
/// outer triangles unfolded to the lower half, normalised.
pub fn decode_octahedral(code: u32) -> [f32; 3] {
    let u = (code & 255) as f32 * (2.0 / 255.0) - 1.0;
    let v = ((code >> 8) & 255) as f32 * (2.0 / 255.0) - 1.0;
    let mut n = [u, v, 1.0 - u.abs() - v.abs()];
    if n[2] < 0.0 {
        let x = n[0];
        n[0] = (1.0 - n[1].abs()) * sign_not_zero(x);
        n[1] = (1.0 - x.abs()) * sign_not_zero(n[1]);
    }
    scale(n, 1.0 / dot(n, n).sqrt())
}

/// 1 for `x >= 0`, else −1.
pub fn sign_not_zero(x: f32) -> f32 {
    if x >= 0.0 { 1.0 } else { -1.0 }
}

/// The normal of the voxel of rank `rank`.
pub fn voxel_normal(attributes: &[u32], rank: u32) -> [f32; 3] {
    decode_octahedral(attribute_value(attributes, NORMAL_DESCRIPTOR, rank) & 0xffff)
}

/// What a hit is shaded with: its albedo (the voxel's colour when the parameters ask for
/// colours, the grey [`ALBEDO`] otherwise) and its normal (the voxel's smooth normal when they ask
/// for normals, the entered face's `face` otherwise).
/// (The kernel masks `p.attributes` by its variant's constant `ATTRIBUTE_KINDS`, what its buffer
/// holds, which the host's [`AttributeBuffer::flags`](crate::AttributeBuffer::flags) never
/// exceed: the same bits.)
pub fn surface(words: &[u32], attributes: &[u32], p: &Params, hit: &Hit, face: [f32; 3]) -> Surface {
    let mut s = Surface { albedo: [ALBEDO; 3], normal: face };
    let wanted = p.attributes;
    if wanted == 0 || hit.level == MISS {
        return s;
    }
    let rank = voxel_rank(words, attributes, hit.cell, hit.level, p.depth, p.symmetric);
    if wanted & ATTRIBUTE_COLOURS != 0 {
        s.albedo = voxel_colour(attributes, rank);
    }
    if wanted & ATTRIBUTE_NORMALS != 0 {
        s.normal = voxel_normal(attributes, rank);
    }
    s
}

/// A hit's albedo and shading normal.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Surface {
    /// `[0, 1]` sRGB values.
    pub albedo: [f32; 3],
    /// A unit vector.
    pub normal: [f32; 3],
}
