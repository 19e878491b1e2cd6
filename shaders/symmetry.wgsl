// The 48 symmetries of the cube, as the TDAG's child references carry them (defined in Rust in
// svdag-core's `symmetry` module, mirrored by svdag_core::trace::symmetry function by function).
// A symmetry is an axis permutation followed by reflections, index perm * 8 + reflection bits:
// q[a] = p[perm[a]], then q[a] flipped where reflection bit a is set. 0 is the identity.

// Permutation `i` of the axes.
fn perm_of(i: u32) -> vec3<u32> {
    switch (i) {
        case 0u: { return vec3<u32>(0u, 1u, 2u); }
        case 1u: { return vec3<u32>(0u, 2u, 1u); }
        case 2u: { return vec3<u32>(1u, 0u, 2u); }
        case 3u: { return vec3<u32>(1u, 2u, 0u); }
        case 4u: { return vec3<u32>(2u, 0u, 1u); }
        default: { return vec3<u32>(2u, 1u, 0u); }
    }
}

// The index of permutation `p`.
fn perm_index(p: vec3<u32>) -> u32 {
    if (p.x == 0u) { return select(1u, 0u, p.y == 1u); }
    if (p.x == 1u) { return select(3u, 2u, p.y == 0u); }
    return select(5u, 4u, p.y == 0u);
}

// Bit `a` of `bits` as 0 or 1, for each axis.
fn axis_bits(bits: u32) -> vec3<u32> {
    return vec3<u32>(bits & 1u, (bits >> 1u) & 1u, (bits >> 2u) & 1u);
}

// Where each child slot goes under each symmetry, 3 bits a slot, slot 0 lowest: a table, so that
// a step of the traversal costs one read (the arithmetic made the TDAG 1.7x slower than the DAG on
// lavapipe). Generated from the definition above; svdag_core tests it against the tables.
var<private> SLOT_MAPS: array<u32, 48> = array<u32, 48>(
    0xfac688u, 0xde54c1u, 0xb3e21au, 0x977053u, 0x688facu, 0x4c1de5u,
    0x21ab3eu, 0x053977u, 0xf9ab08u, 0xdd3941u, 0xb08f9au, 0x941dd3u,
    0x6be22cu, 0x4f7065u, 0x22c6beu, 0x0654f7u, 0xf74650u, 0xd3d419u,
    0xbe62c2u, 0x9af08bu, 0x650f74u, 0x419d3du, 0x2c2be6u, 0x08b9afu,
    0xef2a60u, 0xcbb829u, 0xa60ef2u, 0x829cbbu, 0x7d6344u, 0x59f10du,
    0x3447d6u, 0x10d59fu, 0xf59d10u, 0xd10f59u, 0xbcb982u, 0x982bcbu,
    0x67d434u, 0x43467du, 0x2ef0a6u, 0x0a62efu, 0xee9ca0u, 0xca0ee9u,
    0xa7b832u, 0x832a7bu, 0x7cd584u, 0x5847cdu, 0x35f116u, 0x11635fu
);

// The inverse of each symmetry.
var<private> INVERSES: array<u32, 48> = array<u32, 48>(
    0u, 1u, 2u, 3u, 4u, 5u, 6u, 7u, 8u, 9u, 12u, 13u, 10u, 11u, 14u, 15u, 16u, 18u, 17u, 19u, 20u, 22u, 21u, 23u, 32u, 34u, 36u, 38u, 33u, 35u, 37u, 39u, 24u, 28u, 25u, 29u, 26u, 30u, 27u, 31u, 40u, 44u, 42u, 46u, 41u, 45u, 43u, 47u
);

// Where child slot `slot` goes under symmetry `sym`.
fn sym_slot(sym: u32, slot: u32) -> u32 {
    return (SLOT_MAPS[sym] >> (3u * slot)) & 7u;
}

// First symmetry `a`, then `b`.
fn sym_then(a: u32, b: u32) -> u32 {
    let pa = perm_of(a / 8u);
    let pb = perm_of(b / 8u);
    let ra = axis_bits(a & 7u);
    let rb = axis_bits(b & 7u);
    let pc = vec3<u32>(pa[pb.x], pa[pb.y], pa[pb.z]);
    let rc = vec3<u32>(ra[pb.x], ra[pb.y], ra[pb.z]) ^ rb;
    return perm_index(pc) * 8u + (rc.x | (rc.y << 1u) | (rc.z << 2u));
}

// The symmetry that undoes `a`.
fn sym_inverse(a: u32) -> u32 {
    return INVERSES[a];
}
