// The 48 symmetries of the cube, as the TDAG's child references carry them (defined in Rust in
// svdag-core's `symmetry` module, mirrored by svdag_core::trace::symmetry function by function).
// A symmetry is an axis permutation followed by reflections, index perm * 8 + reflection bits:
// q[a] = p[perm[a]], then q[a] flipped where reflection bit a is set. 0 is the identity.

// Permutation `i` of the axes in 4 bits, perm[0] | perm[1] << 2 (perm[2] = 3 - both), for
// i = 0..6 from the lowest bits: composition by shifts, no branch (a switch over the
// permutations cost every descent a divergent branch).
const PERMS: u32 = 0x629184u;
// The index of the permutation whose 4-bit form is k, 3 bits at bit 3 (k & 3) + 12 (k >> 2):
// the 4-bit form's perm[0] + 4 perm[1].
const PERM_INDEX: u32 = 0x19140110u;

// The slot map (where each child slot goes, 3 bits a slot, slot 0 lowest) of the inverse of each
// symmetry, generated from the definition in Rust and tested against it: what a traversal keeps
// for the node it is in, so that the stored slot of real slot r is one shift away.
var<private> INVERSE_MAPS: array<u32, 48> = array<u32, 48>(
    0xfac688u, 0xde54c1u, 0xb3e21au, 0x977053u, 0x688facu, 0x4c1de5u, 0x21ab3eu, 0x053977u,
    0xf9ab08u, 0xdd3941u, 0x6be22cu, 0x4f7065u, 0xb08f9au, 0x941dd3u, 0x22c6beu, 0x0654f7u,
    0xf74650u, 0xbe62c2u, 0xd3d419u, 0x9af08bu, 0x650f74u, 0x2c2be6u, 0x419d3du, 0x08b9afu,
    0xf59d10u, 0xbcb982u, 0x67d434u, 0x2ef0a6u, 0xd10f59u, 0x982bcbu, 0x43467du, 0x0a62efu,
    0xef2a60u, 0x7d6344u, 0xcbb829u, 0x59f10du, 0xa60ef2u, 0x3447d6u, 0x829cbbu, 0x10d59fu,
    0xee9ca0u, 0x7cd584u, 0xa7b832u, 0x35f116u, 0xca0ee9u, 0x5847cdu, 0x832a7bu, 0x11635fu
);

// The slot map of the inverse of symmetry `sym`.
fn inverse_map(sym: u32) -> u32 {
    return INVERSE_MAPS[sym];
}

// Where child slot `slot` goes under the slot map `map`.
fn map_slot(map: u32, slot: u32) -> u32 {
    return (map >> (3u * slot)) & 7u;
}

// First symmetry `a`, then `b`: permutation pa∘pb, reflections ra moved by pb, then rb.
fn sym_then(a: u32, b: u32) -> u32 {
    let pa = (PERMS >> (4u * (a >> 3u))) & 15u;
    let pb = (PERMS >> (4u * (b >> 3u))) & 15u;
    let pa_all = pa | ((3u - (pa & 3u) - (pa >> 2u)) << 4u);
    let pb0 = pb & 3u;
    let pb1 = pb >> 2u;
    let pb2 = 3u - pb0 - pb1;
    let pc0 = (pa_all >> (2u * pb0)) & 3u;
    let pc1 = (pa_all >> (2u * pb1)) & 3u;
    let ra = a & 7u;
    let rc = (((ra >> pb0) & 1u) | (((ra >> pb1) & 1u) << 1u) | (((ra >> pb2) & 1u) << 2u)) ^ (b & 7u);
    return ((PERM_INDEX >> (3u * (pc0 + 4u * pc1))) & 7u) * 8u + rc;
}
