// A hit's colour from the colour buffer (defined in Rust in svdag-core's `colour_buffer` module,
// layout in docs/formats.md; mirrored by svdag_core::trace::colours function by function): the
// hit voxel's rank (its index in Morton order) found from the structure's voxel counts, then the
// colour at that rank decoded from the codec's words. Only the coloured variant of the kernel
// has this file and its binding; the others have colours_none.wgsl.
// - words 0..7: codec (0 rgb8, 1 palette, 2 block palette), voxel count, start of the counts,
//   start of the colours, the codec's three region starts (relative to the colours), zero;
// - counts: bit fields of one width a level, through a table at their start (bit positions
//   relative to the counts' first word);
// - SVO/DAG counts: per interior level two table words (the level's bit position less its first
//   word times the width, wrapping; the width), then per word of the level a field: at a
//   pointer word the voxels of the node's children in lower slots (one field a level);
// - TDAG counts: per interior level 23 table words (the width, each class's first bit), then per
//   stored child reference its voxels; the walk adds those of the real slots below the voxel's
//   through the slot map.

@group(0) @binding(15) var<storage, read> colour_words: array<u32>;

const TDAG_COUNT_ENTRY_WORDS: u32 = 23u;
const COLOUR_BLOCK_VOXELS: u32 = 64u;

// Word `i` of the colour buffer.
fn colour_word(i: u32) -> u32 {
    return colour_words[i];
}

// Bits that tell `n` values apart (0 for one value).
fn bits_for(n: u32) -> u32 {
    if (n <= 1u) { return 0u; }
    return 32u - countLeadingZeros(n - 1u);
}

// The `w`-bit field (w <= 32) at bit `pos` of the region starting at word `base`.
fn colour_bits(base: u32, pos: u32, w: u32) -> u32 {
    if (w == 0u) { return 0u; }
    let i = base + (pos >> 5u);
    let s = pos & 31u;
    var v = colour_word(i) >> s;
    if (s + w > 32u) {
        v = v | (colour_word(i + 1u) << (32u - s));
    }
    return v & (0xffffffffu >> (32u - w));
}

// The child slot of voxel (or node corner) `cell` at level `l` (the slot taken from level `l`
// to `l + 1`).
fn slot_at(cell: vec3<u32>, depth: u32, l: u32) -> u32 {
    let b = depth - 1u - l;
    return ((cell.x >> b) & 1u) | (((cell.y >> b) & 1u) << 1u) | (((cell.z >> b) & 1u) << 2u);
}

// Set bits of the 64-bit mask lo | hi << 32 below bit `b`.
fn ones_below(lo: u32, hi: u32, b: u32) -> u32 {
    if (b < 32u) {
        return countOneBits(lo & ((1u << b) - 1u));
    }
    return countOneBits(lo) + countOneBits(hi & ((1u << (b - 32u)) - 1u));
}

// The rank of the first voxel of the node at `level` whose corner is `cell` (the voxel itself at
// level == depth): an SVO's or DAG's pointer counts, one field a level; a TDAG's (`symmetric`)
// child counts, added over the real slots below the voxel's through the slot map.
fn voxel_rank(cell: vec3<u32>, level: u32, depth: u32, symmetric: u32) -> u32 {
    let brick_level = depth - 2u;
    let counts = colour_word(2u);
    var rank = 0u;
    var node = 0u;
    var imap = IDENTITY_MAP;
    let top = min(level, brick_level);
    if (symmetric != 0u) {
        if (brick_level > 0u) {
            var n = tdag_root();
            var node_class = 0u;
            var in_class = 0u;
            for (var l = 0u; l < top; l = l + 1u) {
                let s = slot_at(cell, depth, l);
                let entry = counts + l * TDAG_COUNT_ENTRY_WORDS;
                let cw = colour_word(entry);
                let first = colour_word(entry + 1u + node_class) + in_class * countOneBits(n.y) * cw;
                for (var r = 0u; r < s; r = r + 1u) {
                    let stored = map_slot(imap, r);
                    if (has_child(n.y, stored)) {
                        rank = rank + colour_bits(counts, first + child_rank(n.y, stored) * cw, cw);
                    }
                }
                let child = tdag_child(n.z, n.x, child_rank(n.y, map_slot(imap, s)));
                if (l + 1u < brick_level) {
                    imap = child_map(imap, child & 63u);
                    let code = child >> TDAG_SYMMETRY_BITS;
                    node_class = code & ((1u << TDAG_CLASS_BITS) - 1u);
                    in_class = code >> TDAG_CLASS_BITS;
                    n = tdag_node(l + 1u, code);
                } else {
                    // An oriented brick: stored as its parent sees it.
                    node = tdag_brick(brick_level, child);
                }
            }
        } else {
            node = tdag_brick(0u, 0u);
        }
        if (level > brick_level) {
            let lo = word(node);
            let hi = word(node + 1u);
            let upper = slot_at(cell, depth, brick_level);
            for (var r = 0u; r < upper; r = r + 1u) {
                rank = rank + countOneBits(brick_octant_mask(lo, hi, map_slot(imap, r)));
            }
            if (level == depth) {
                let m = brick_octant_mask(lo, hi, map_slot(imap, upper));
                let lower = slot_at(cell, depth, brick_level + 1u);
                for (var v = 0u; v < lower; v = v + 1u) {
                    rank = rank + select(0u, 1u, has_child(m, map_slot(imap, v)));
                }
            }
        }
        return rank;
    }
    for (var l = 0u; l < top; l = l + 1u) {
        let i = node + 1u + child_rank(child_mask(word(node)), slot_at(cell, depth, l));
        let cw = colour_word(counts + 2u * l + 1u);
        rank = rank + colour_bits(counts, colour_word(counts + 2u * l) + i * cw, cw);
        node = word(i);
    }
    if (level > brick_level) {
        var b = slot_at(cell, depth, brick_level) * 8u;
        if (level == depth) {
            b = b + slot_at(cell, depth, brick_level + 1u);
        }
        rank = rank + ones_below(word(node), word(node + 1u), b);
    }
    return rank;
}

// The colour at rank `rank`, decoded by the buffer's codec, as [0, 1] sRGB values.
fn voxel_colour(rank: u32) -> vec3<f32> {
    let codec = colour_word(0u);
    let at = colour_word(3u);
    var c = 0u;
    if (codec == 0u) {
        c = colour_bits(at, rank * 24u, 24u);
    } else {
        let pbits = bits_for(colour_word(at));
        var p = 0u;
        if (codec == 1u) {
            p = colour_bits(at + colour_word(4u), rank * pbits, pbits);
        } else {
            let record = at + colour_word(4u) + 3u * (rank / COLOUR_BLOCK_VOXELS);
            let kbits = bits_for(colour_word(record + 2u));
            let j = colour_bits(at + colour_word(6u), colour_word(record + 1u) + (rank % COLOUR_BLOCK_VOXELS) * kbits, kbits);
            p = colour_bits(at + colour_word(5u), colour_word(record) + j * pbits, pbits);
        }
        c = colour_word(at + 1u + p);
    }
    return vec3<f32>(f32((c >> 16u) & 255u), f32((c >> 8u) & 255u), f32(c & 255u)) * (1.0 / 255.0);
}

// The albedo a hit is shaded with: its voxel's colour when the parameters ask for colours, the
// grey ALBEDO otherwise.
fn surface_albedo(hit: Hit) -> vec3<f32> {
    if (params.colours == 0u || hit.level == MISS) {
        return vec3<f32>(ALBEDO);
    }
    return voxel_colour(voxel_rank(hit.cell, hit.level, params.depth, SYMMETRIC));
}
