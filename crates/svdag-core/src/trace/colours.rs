//! Twin of `shaders/colours.wgsl`: a hit's colour, from the colour buffer (layout in the crate's
//! `colour_buffer` module and `docs/formats.md`) — the hit voxel's rank found by the structure's
//! voxel counts, then the colour at that rank decoded from the codec's words.

use super::encoding::{brick_octant_mask, child_mask, child_rank, has_child};
use super::params::Params;
use super::shade::ALBEDO;
use super::symmetry::{IDENTITY_MAP, child_map, map_slot};
use super::tdag::{TDAG_CLASS_BITS, TDAG_SYMMETRY_BITS, tdag_brick, tdag_child, tdag_node, tdag_root};
use super::words::word;
use super::{Hit, MISS};

/// Words of a TDAG level's entry in the counts table: its field width, then each of the 22
/// classes' first bit.
pub const TDAG_COUNT_ENTRY_WORDS: u32 = 1 + crate::TDAG_CLASSES;
/// Voxels of a block of the block-palette codec.
pub const COLOUR_BLOCK_VOXELS: u32 = crate::BLOCK_VOXELS as u32;

/// Word `i` of the colour buffer.
#[inline]
pub fn colour_word(colours: &[u32], i: u32) -> u32 {
    colours[i as usize]
}

/// Bits that tell `n` values apart (0 for one value).
pub fn bits_for(n: u32) -> u32 {
    if n <= 1 { 0 } else { 32 - (n - 1).leading_zeros() }
}

/// The `w`-bit field (`w <= 32`) at bit `pos` of the region starting at word `base`.
pub fn colour_bits(colours: &[u32], base: u32, pos: u32, w: u32) -> u32 {
    if w == 0 {
        return 0;
    }
    let i = base + (pos >> 5);
    let s = pos & 31;
    let mut v = colour_word(colours, i) >> s;
    if s + w > 32 {
        v |= colour_word(colours, i + 1) << (32 - s);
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

/// The rank of the first voxel of the node at `level` whose corner is `cell` (the voxel itself
/// at `level == depth`): an SVO's or DAG's pointer counts, one field a level; a TDAG's (with
/// `symmetric`) child counts, added over the real slots below the voxel's through the slot map.
pub fn voxel_rank(words: &[u32], colours: &[u32], cell: [u32; 3], level: u32, depth: u32, symmetric: u32) -> u32 {
    let brick_level = depth - 2;
    let counts = colour_word(colours, 2);
    let mut rank = 0u32;
    let mut node = 0u32;
    let mut imap = IDENTITY_MAP;
    let top = level.min(brick_level);
    if symmetric != 0 {
        if brick_level > 0 {
            let [mut pos, mut mask, mut w] = tdag_root(words);
            let mut class = 0u32;
            let mut local = 0u32;
            for l in 0..top {
                let s = slot_at(cell, depth, l);
                let entry = counts + l * TDAG_COUNT_ENTRY_WORDS;
                let cw = colour_word(colours, entry);
                let first = colour_word(colours, entry + 1 + class) + local * mask.count_ones() * cw;
                for r in 0..s {
                    let stored = map_slot(imap, r);
                    if has_child(mask, stored) {
                        rank += colour_bits(colours, counts, first + child_rank(mask, stored) * cw, cw);
                    }
                }
                let child = tdag_child(words, w, pos, child_rank(mask, map_slot(imap, s)));
                if l + 1 < brick_level {
                    imap = child_map(imap, child & 63);
                    let code = child >> TDAG_SYMMETRY_BITS;
                    class = code & ((1 << TDAG_CLASS_BITS) - 1);
                    local = code >> TDAG_CLASS_BITS;
                    [pos, mask, w] = tdag_node(words, l + 1, code);
                } else {
                    // An oriented brick: stored as its parent sees it.
                    node = tdag_brick(brick_level, child);
                }
            }
        } else {
            node = tdag_brick(0, 0);
        }
        if level > brick_level {
            let (lo, hi) = (word(words, node), word(words, node + 1));
            let upper = slot_at(cell, depth, brick_level);
            for r in 0..upper {
                rank += brick_octant_mask(lo, hi, map_slot(imap, r)).count_ones();
            }
            if level == depth {
                let m = brick_octant_mask(lo, hi, map_slot(imap, upper));
                for v in 0..slot_at(cell, depth, brick_level + 1) {
                    rank += u32::from(has_child(m, map_slot(imap, v)));
                }
            }
        }
        return rank;
    }
    for l in 0..top {
        let i = node + 1 + child_rank(child_mask(word(words, node)), slot_at(cell, depth, l));
        let cw = colour_word(colours, counts + 2 * l + 1);
        rank += colour_bits(colours, counts, colour_word(colours, counts + 2 * l).wrapping_add(i.wrapping_mul(cw)), cw);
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

/// The colour at rank `rank`, decoded by the buffer's codec (0 `Rgb8`, 1 `Palette`, 2
/// `BlockPalette`), as `[0, 1]` sRGB values.
pub fn voxel_colour(colours: &[u32], rank: u32) -> [f32; 3] {
    let codec = colour_word(colours, 0);
    let at = colour_word(colours, 3);
    let c = if codec == 0 {
        colour_bits(colours, at, rank * 24, 24)
    } else {
        let pbits = bits_for(colour_word(colours, at));
        let p = if codec == 1 {
            colour_bits(colours, at + colour_word(colours, 4), rank * pbits, pbits)
        } else {
            let record = at + colour_word(colours, 4) + 3 * (rank / COLOUR_BLOCK_VOXELS);
            let kbits = bits_for(colour_word(colours, record + 2));
            let j = colour_bits(
                colours,
                at + colour_word(colours, 6),
                colour_word(colours, record + 1) + (rank % COLOUR_BLOCK_VOXELS) * kbits,
                kbits,
            );
            colour_bits(colours, at + colour_word(colours, 5), colour_word(colours, record) + j * pbits, pbits)
        };
        colour_word(colours, at + 1 + p)
    };
    [(c >> 16) & 255, (c >> 8) & 255, c & 255].map(|x| x as f32 * (1.0 / 255.0))
}

/// The albedo a hit is shaded with: its voxel's colour when the parameters ask for colours
/// (`p.colours`), the grey [`ALBEDO`] otherwise.
pub fn surface_albedo(words: &[u32], colours: &[u32], p: &Params, hit: &Hit) -> [f32; 3] {
    if p.colours == 0 || hit.level == MISS {
        return [ALBEDO; 3];
    }
    voxel_colour(colours, voxel_rank(words, colours, hit.cell, hit.level, p.depth, p.symmetric))
}
