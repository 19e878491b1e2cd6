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

// Where child slot `slot` goes under symmetry `sym`.
fn sym_slot(sym: u32, slot: u32) -> u32 {
    let p = perm_of(sym / 8u);
    let c = axis_bits(slot);
    let q = vec3<u32>(c[p.x], c[p.y], c[p.z]) ^ axis_bits(sym & 7u);
    return q.x | (q.y << 1u) | (q.z << 2u);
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
    let pa = perm_of(a / 8u);
    let ra = axis_bits(a & 7u);
    var inv = vec3<u32>(0u);
    inv[pa.x] = 0u;
    inv[pa.y] = 1u;
    inv[pa.z] = 2u;
    let r = vec3<u32>(ra[inv.x], ra[inv.y], ra[inv.z]);
    return perm_index(inv) * 8u + (r.x | (r.y << 1u) | (r.z << 2u));
}
