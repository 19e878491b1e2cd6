// A hit's colour from the colour buffer (defined in Rust in svdag-core's `attribute_buffer` module,
// layout in docs/formats.md; mirrored by svdag_core::trace::attributes function by function): the
// hit voxel's rank (its index in the buffer's voxel order: Morton order for an SVO or a DAG; for a
// TDAG the rank table's cells in Morton order, each cell's voxels in the TDAG's stored order)
// found from the structure's voxel counts, then the colour at that rank decoded from the codec's
// words. Only the coloured variant of the kernel has this file and its binding; the others have
// attributes_none.wgsl.
// - words 0..13, the header: the voxel count, the start of the counts, the colours' and the
//   normals' descriptors (codec: 0 rgb8, 1 palette, 2 block palette, 3 raw 16-bit; the start of
//   its words; the codec's three region starts, relative to them), the rank table's start and
//   level k;
// - counts: bit fields of one width a level, through a table at their start (bit positions
//   relative to the counts' first word; width 0 above level k, whose fields are never read);
// - SVO/DAG counts: per interior level two table words (the level's bit position less its first
//   word times the width, wrapping; the width), then per word of the level a field: at a
//   pointer word the voxels of the node's children in lower slots (one field a level);
// - TDAG counts: per interior level 23 table words (the width, each class's first bit), then per
//   stored child reference the voxels of the references stored before it in its node (one field
//   a level, at the reference the slot map leads to);
// - the rank table: per cell of level k in Morton order, the voxels before it and the node the
//   walk reaches there (SVO/DAG: its word; TDAG: its child code, or an oriented brick's word at
//   the brick level, and the slot map), where a hit's walk starts.

@group(0) @binding(15) var<storage, read> attribute_words: array<u32>;
// The buffer's directory, the words read at the same place for every pixel, in a uniform copy
// (svdag_core's AttributeBuffer::directory), one word in the x of each vec4: the header, the first
// word of the colours' and of the normals' data, the counts' table. Why: on lavapipe a storage
// read at a per-invocation index is a loop over the SIMD lanes with a bounds check and a branch
// each, a uniform read one gather (BENCHMARKS.md, issue 11).
@group(0) @binding(17) var<uniform> attribute_directory: array<vec4<u32>, ATTRIBUTE_DIRECTORY_WORDS>;

const TDAG_COUNT_ENTRY_WORDS: u32 = 23u;
const ATTRIBUTE_COLOURS: u32 = 1u;
const ATTRIBUTE_NORMALS: u32 = 2u;
const COLOUR_BLOCK_VOXELS: u32 = 64u;
const BLOCK_RECORD_SHIFT: u32 = 3u;
const BLOCK_RECORD_WIDTH_MASK: u32 = 7u;
const ATTRIBUTE_HEADER_WORDS: u32 = 14u;

// Word `i` of the attribute buffer.
fn attribute_word(i: u32) -> u32 {
    return attribute_words[i];
}

// Header word `i` of the attribute buffer, from the directory.
fn attribute_header(i: u32) -> u32 {
    return attribute_directory[i].x;
}

// The first word of the data described at header word `desc` (a palette's size), from the
// directory.
fn attribute_first(desc: u32) -> u32 {
    return attribute_directory[ATTRIBUTE_HEADER_WORDS + select(0u, 1u, desc == NORMAL_DESCRIPTOR)].x;
}

// Word `i` of the counts' table, from the directory.
fn count_table(i: u32) -> u32 {
    return attribute_directory[ATTRIBUTE_HEADER_WORDS + 2u + i].x;
}

// Bits that tell `n` values apart (0 for one value).
fn bits_for(n: u32) -> u32 {
    if (n <= 1u) { return 0u; }
    return 32u - countLeadingZeros(n - 1u);
}

// The `w`-bit field (w <= 32) at bit `pos` of the region starting at word `base`.
fn attribute_bits(base: u32, pos: u32, w: u32) -> u32 {
    if (w == 0u) { return 0u; }
    let i = base + (pos >> 5u);
    let s = pos & 31u;
    var v = attribute_word(i) >> s;
    if (s + w > 32u) {
        v = v | (attribute_word(i + 1u) << (32u - s));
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

// Header word of the rank table's first word; the next holds its level.
const RANK_TABLE_HEADER: u32 = 12u;

// The entry of the rank table (at the table's level `k`) of the cell that holds `cell`, a voxel
// or the corner of a node at `level`: the cell's Morton code, from the voxel's slots above `k`
// (only those above `level`, for a node above the table's level: its first cell).
fn rank_table_cell(cell: vec3<u32>, level: u32, depth: u32, k: u32) -> u32 {
    var code = 0u;
    for (var l = 0u; l < k; l = l + 1u) {
        let s = select(0u, slot_at(cell, depth, l), l < level);
        code = (code << 3u) | s;
    }
    return code;
}

// The rank of the first voxel of the node at `level` whose corner is `cell` (the voxel itself at
// level == depth), in the buffer's voxel order: the rank table's entry of its cell at the
// table's level gives the voxels before that cell and the node there, then one count field a
// level — an SVO's or DAG's at the pointer taken, a TDAG's (`symmetric`) at the stored reference
// its slot map leads to, whose voxels come in the stored order of the children — and in the
// brick the set bits before the voxel's (stored bits, through the map, for a TDAG).
fn voxel_rank(cell: vec3<u32>, level: u32, depth: u32, symmetric: u32) -> u32 {
    let brick_level = depth - 2u;
    let counts = attribute_header(1u);
    let k = attribute_header(RANK_TABLE_HEADER + 1u);
    let entry = attribute_header(RANK_TABLE_HEADER) + (2u + symmetric) * rank_table_cell(cell, level, depth, k);
    var rank = attribute_word(entry);
    if (level <= k) {
        return rank;
    }
    var node = attribute_word(entry + 1u);
    let top = min(level, brick_level);
    if (symmetric != 0u) {
        var imap = attribute_word(entry + 2u);
        if (k < brick_level) {
            var code = node;
            var n = tdag_node(k, code);
            for (var l = k; l < top; l = l + 1u) {
                let node_class = code & ((1u << TDAG_CLASS_BITS) - 1u);
                let in_class = code >> TDAG_CLASS_BITS;
                let r = child_rank(n.y, map_slot(imap, slot_at(cell, depth, l)));
                let entry = l * TDAG_COUNT_ENTRY_WORDS;
                let cw = count_table(entry);
                let first = count_table(entry + 1u + node_class) + in_class * countOneBits(n.y) * cw;
                rank = rank + attribute_bits(counts, first + r * cw, cw);
                let child = tdag_child(n.z, n.x, r);
                if (l + 1u < brick_level) {
                    imap = child_map(imap, child & 63u);
                    code = child >> TDAG_SYMMETRY_BITS;
                    n = tdag_node(l + 1u, code);
                } else {
                    // An oriented brick: stored as its parent sees it.
                    node = tdag_brick(brick_level, child);
                }
            }
        }
        if (level > brick_level) {
            // The brick's voxels in stored bit order: its stored octants, each's stored voxels.
            var b = map_slot(imap, slot_at(cell, depth, brick_level)) * 8u;
            if (level == depth) {
                b = b + map_slot(imap, slot_at(cell, depth, brick_level + 1u));
            }
            rank = rank + ones_below(word(node), word(node + 1u), b);
        }
        return rank;
    }
    for (var l = k; l < top; l = l + 1u) {
        let i = node + 1u + child_rank(child_mask(word(node)), slot_at(cell, depth, l));
        let cw = count_table(2u * l + 1u);
        rank = rank + attribute_bits(counts, count_table(2u * l) + i * cw, cw);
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

const COLOUR_DESCRIPTOR: u32 = 2u;
const NORMAL_DESCRIPTOR: u32 = 7u;

// The 24-bit value at rank `rank` of the values described at header word `desc` (codec 0 rgb8,
// 1 palette, 2 block palette in the tracer's block layout, 3 raw 16-bit normal codes; the start
// of the words; the region starts): a block palette's record holds a block of one colour's
// value, else where the block's indices and values are and the indices' width.
fn attribute_value(desc: u32, rank: u32) -> u32 {
    let codec = attribute_header(desc);
    let at = attribute_header(desc + 1u);
    if (codec == 0u) {
        return attribute_bits(at, rank * 24u, 24u);
    }
    if (codec == 3u) {
        return attribute_bits(at, rank * 16u, 16u);
    }
    if (codec == 1u) {
        let pbits = bits_for(attribute_first(desc));
        let p = attribute_bits(at + attribute_header(desc + 2u), rank * pbits, pbits);
        return attribute_word(at + 1u + p);
    }
    let record = attribute_word(at + attribute_header(desc + 2u) + rank / COLOUR_BLOCK_VOXELS);
    let kbits = record & BLOCK_RECORD_WIDTH_MASK;
    if (kbits == 0u) {
        return record >> BLOCK_RECORD_SHIFT;
    }
    let block = at + attribute_header(desc + 3u) + (record >> BLOCK_RECORD_SHIFT);
    let j = attribute_bits(block, (rank % COLOUR_BLOCK_VOXELS) * kbits, kbits);
    return attribute_word(block + 2u * kbits + j);
}

// The colour at rank `rank`, as [0, 1] sRGB values.
fn voxel_colour(rank: u32) -> vec3<f32> {
    let c = attribute_value(COLOUR_DESCRIPTOR, rank);
    return vec3<f32>(f32((c >> 16u) & 255u), f32((c >> 8u) & 255u), f32(c & 255u)) * (1.0 / 255.0);
}

// 1 for x >= 0, else -1.
fn sign_not_zero(x: f32) -> f32 {
    return select(-1.0, 1.0, x >= 0.0);
}

// The unit vector of a 16-bit octahedral code: the square [-1, 1]^2 back onto the octahedron,
// its outer triangles unfolded to the lower half, normalised.
fn decode_octahedral(code: u32) -> vec3<f32> {
    let u = f32(code & 255u) * (2.0 / 255.0) - 1.0;
    let v = f32((code >> 8u) & 255u) * (2.0 / 255.0) - 1.0;
    var n = vec3<f32>(u, v, 1.0 - abs(u) - abs(v));
    if (n.z < 0.0) {
        let x = n.x;
        n.x = (1.0 - abs(n.y)) * sign_not_zero(x);
        n.y = (1.0 - abs(x)) * sign_not_zero(n.y);
    }
    return n * (1.0 / sqrt(dot(n, n)));
}

// The normal of the voxel of rank `rank`.
fn voxel_normal(rank: u32) -> vec3<f32> {
    return decode_octahedral(attribute_value(NORMAL_DESCRIPTOR, rank) & 0xffffu);
}

// What a hit is shaded with: its albedo (the voxel's colour when the parameters ask for colours,
// the grey ALBEDO otherwise) and its normal (the voxel's smooth normal when they ask for
// normals, the entered face's `face` otherwise).
// The variant's constant ATTRIBUTE_KINDS (what the buffer holds) masks the parameter, so that a
// variant carries no code for an attribute its buffer lacks (the host never sets those bits; the
// mask lets the compiler drop the branch).
fn surface(hit: Hit, face: vec3<f32>) -> Surface {
    var s = Surface(vec3<f32>(ALBEDO), face);
    let wanted = params.attributes & ATTRIBUTE_KINDS;
    if (wanted == 0u || hit.level == MISS) {
        return s;
    }
    let rank = voxel_rank(hit.cell, hit.level, params.depth, SYMMETRIC);
    if ((wanted & ATTRIBUTE_COLOURS) != 0u) {
        s.albedo = voxel_colour(rank);
    }
    if ((wanted & ATTRIBUTE_NORMALS) != 0u) {
        s.normal = voxel_normal(rank);
    }
    return s;
}
