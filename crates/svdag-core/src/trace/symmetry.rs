//! Twin of `shaders/symmetry.wgsl`: the 48 symmetries of the cube in the kernel's form (tables of
//! slot maps, the composition by shifts), equal to the crate's `symmetry` module (tested).

/// Permutation `i` of the axes in 4 bits, `perm[0] | perm[1] << 2` (`perm[2] = 3 −` both), for
/// `i = 0..6` from the lowest bits.
pub const PERMS: u32 = 0x0062_9184;
/// The index of the permutation whose 4-bit form is `k`, 3 bits at bit `3 (perm[0] + 4 perm[1])`.
pub const PERM_INDEX: u32 = 0x1914_0110;

/// The slot map (where each child slot goes, 3 bits a slot, slot 0 lowest) of the inverse of each
/// symmetry (the WGSL's table; tested against the definition).
pub const INVERSE_MAPS: [u32; 48] = [
    0xfac688, 0xde54c1, 0xb3e21a, 0x977053, 0x688fac, 0x4c1de5, 0x21ab3e, 0x053977, 0xf9ab08, 0xdd3941, 0x6be22c,
    0x4f7065, 0xb08f9a, 0x941dd3, 0x22c6be, 0x0654f7, 0xf74650, 0xbe62c2, 0xd3d419, 0x9af08b, 0x650f74, 0x2c2be6,
    0x419d3d, 0x08b9af, 0xf59d10, 0xbcb982, 0x67d434, 0x2ef0a6, 0xd10f59, 0x982bcb, 0x43467d, 0x0a62ef, 0xef2a60,
    0x7d6344, 0xcbb829, 0x59f10d, 0xa60ef2, 0x3447d6, 0x829cbb, 0x10d59f, 0xee9ca0, 0x7cd584, 0xa7b832, 0x35f116,
    0xca0ee9, 0x5847cd, 0x832a7b, 0x11635f,
];

/// The slot map of the inverse of symmetry `sym`, which a traversal keeps for the node it is in.
pub fn inverse_map(sym: u32) -> u32 {
    INVERSE_MAPS[sym as usize]
}

/// Where child slot `slot` goes under the slot map `map`.
pub fn map_slot(map: u32, slot: u32) -> u32 {
    (map >> (3 * slot)) & 7
}

/// First symmetry `a`, then `b`: permutation `pa∘pb`, reflections `ra` moved by `pb`, then `rb`.
pub fn sym_then(a: u32, b: u32) -> u32 {
    let pa = (PERMS >> (4 * (a >> 3))) & 15;
    let pb = (PERMS >> (4 * (b >> 3))) & 15;
    let pa_all = pa | ((3 - (pa & 3) - (pa >> 2)) << 4);
    let pb0 = pb & 3;
    let pb1 = pb >> 2;
    let pb2 = 3 - pb0 - pb1;
    let pc0 = (pa_all >> (2 * pb0)) & 3;
    let pc1 = (pa_all >> (2 * pb1)) & 3;
    let ra = a & 7;
    let rc = (((ra >> pb0) & 1) | (((ra >> pb1) & 1) << 1) | (((ra >> pb2) & 1) << 2)) ^ (b & 7);
    ((PERM_INDEX >> (3 * (pc0 + 4 * pc1))) & 7) * 8 + rc
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::symmetry::{Symmetry, SymmetryGroup};

    #[test]
    fn the_kernel_tables_equal_the_definition() {
        for a in SymmetryGroup::Full.members() {
            let ai = u32::from(a.index());
            for s in 0..8u8 {
                assert_eq!(map_slot(inverse_map(ai), u32::from(s)), u32::from(a.inverse().slot(s)), "{a:?}⁻¹ slot {s}");
            }
            for b in SymmetryGroup::Full.members() {
                assert_eq!(sym_then(ai, u32::from(b.index())), u32::from(a.then(b).index()), "{a:?} then {b:?}");
            }
        }
        assert_eq!(Symmetry::IDENTITY.index(), 0);
    }
}
