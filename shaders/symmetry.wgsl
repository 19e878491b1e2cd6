// The 48 symmetries of the cube, as the TDAG's child references carry them (defined in Rust in
// svdag-core's `symmetry` module, mirrored by svdag_core::trace::symmetry function by function).
// A symmetry is an axis permutation followed by reflections, index perm * 8 + reflection bits:
// q[a] = p[perm[a]], then q[a] flipped where reflection bit a is set. 0 is the identity.
// A traversal keeps, for the node it is in, the slot map from real (mirrored-ray) child slots to
// stored ones: 3 bits a slot, slot 0 lowest. Every such map is affine over the slot's three bits,
// so it is composed with a child's symmetry by shifts and masks on all eight fields at once, and
// three of its fields determine it: no table, no memory read (on lavapipe a table look-up a
// descent cost more than all of the arithmetic).

// The inverse of permutation `i` of the axes in 4 bits, inv[0] | inv[1] << 2 (inv[2] = 3 - both),
// for i = 0..6 from the lowest bits.
const INVERSE_PERMS: u32 = 0x692184u;
// Bit 0 of every 3-bit field of a slot map.
const SLOT_BIT0: u32 = 0x249249u;
// The identity slot map.
const IDENTITY_MAP: u32 = 0xfac688u;

// Where child slot `slot` goes under the slot map `map`.
fn map_slot(map: u32, slot: u32) -> u32 {
    return (map >> (3u * slot)) & 7u;
}

// The slot map of a child whose reference carries symmetry `sym`, from its parent's `map`: the
// parent's map, then the inverse of `sym` (reflections undone first, then the inverse
// permutation gathers the bit planes).
fn child_map(map: u32, sym: u32) -> u32 {
    let x = map ^ ((sym & 7u) * SLOT_BIT0);
    let p = (INVERSE_PERMS >> (4u * (sym >> 3u))) & 15u;
    let p0 = p & 3u;
    let p1 = p >> 2u;
    let p2 = 3u - p0 - p1;
    return ((x >> p0) & SLOT_BIT0) | (((x >> p1) & SLOT_BIT0) << 1u) | (((x >> p2) & SLOT_BIT0) << 2u);
}

// The 9 bits that determine a slot map (its fields for slots 0, 1 and 2), as the stack keeps it.
fn pack_map(map: u32) -> u32 {
    return map & 0x1ffu;
}

// The slot map that pack_map packed: field 0 is the reflection f0, fields 1 and 2 give the images
// m1, m2 of the x and y bits, the z bit's is the remaining one; the field of slot s is f0 ^ the
// images of its set bits.
fn unpack_map(packed: u32) -> u32 {
    let f0 = packed & 7u;
    let m1 = f0 ^ ((packed >> 3u) & 7u);
    let m2 = f0 ^ (packed >> 6u);
    let m4 = 7u ^ m1 ^ m2;
    return (f0 * SLOT_BIT0) ^ (m1 * 0x208208u) ^ (m2 * 0x240240u) ^ (m4 * 0x249000u);
}
