//! Twin of `shaders/symmetry.wgsl`: the 48 symmetries of the cube in the kernel's form (two small
//! tables and the composition by arithmetic), equal to the crate's `symmetry` module (tested).

/// Permutation `i` of the axes.
pub fn perm_of(i: u32) -> [u32; 3] {
    match i {
        0 => [0, 1, 2],
        1 => [0, 2, 1],
        2 => [1, 0, 2],
        3 => [1, 2, 0],
        4 => [2, 0, 1],
        _ => [2, 1, 0],
    }
}

/// The index of permutation `p`.
pub fn perm_index(p: [u32; 3]) -> u32 {
    if p[0] == 0 {
        return if p[1] == 1 { 0 } else { 1 };
    }
    if p[0] == 1 {
        return if p[1] == 0 { 2 } else { 3 };
    }
    if p[1] == 0 { 4 } else { 5 }
}

/// Bit `a` of `bits` as 0 or 1, for each axis.
pub fn axis_bits(bits: u32) -> [u32; 3] {
    [bits & 1, (bits >> 1) & 1, (bits >> 2) & 1]
}

/// Where each child slot goes under each symmetry, 3 bits a slot, slot 0 lowest (the WGSL's
/// table; tested against the definition).
pub const SLOT_MAPS: [u32; 48] = [
    0xfac688, 0xde54c1, 0xb3e21a, 0x977053, 0x688fac, 0x4c1de5, 0x21ab3e, 0x053977, 0xf9ab08, 0xdd3941, 0xb08f9a,
    0x941dd3, 0x6be22c, 0x4f7065, 0x22c6be, 0x0654f7, 0xf74650, 0xd3d419, 0xbe62c2, 0x9af08b, 0x650f74, 0x419d3d,
    0x2c2be6, 0x08b9af, 0xef2a60, 0xcbb829, 0xa60ef2, 0x829cbb, 0x7d6344, 0x59f10d, 0x3447d6, 0x10d59f, 0xf59d10,
    0xd10f59, 0xbcb982, 0x982bcb, 0x67d434, 0x43467d, 0x2ef0a6, 0x0a62ef, 0xee9ca0, 0xca0ee9, 0xa7b832, 0x832a7b,
    0x7cd584, 0x5847cd, 0x35f116, 0x11635f,
];

/// The inverse of each symmetry.
pub const INVERSES: [u32; 48] = [
    0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 12, 13, 10, 11, 14, 15, 16, 18, 17, 19, 20, 22, 21, 23, 32, 34, 36, 38, 33, 35, 37,
    39, 24, 28, 25, 29, 26, 30, 27, 31, 40, 44, 42, 46, 41, 45, 43, 47,
];

/// Where child slot `slot` goes under symmetry `sym`.
pub fn sym_slot(sym: u32, slot: u32) -> u32 {
    (SLOT_MAPS[sym as usize] >> (3 * slot)) & 7
}

/// First symmetry `a`, then `b`.
pub fn sym_then(a: u32, b: u32) -> u32 {
    let pa = perm_of(a / 8);
    let pb = perm_of(b / 8);
    let ra = axis_bits(a & 7);
    let rb = axis_bits(b & 7);
    let pc = [pa[pb[0] as usize], pa[pb[1] as usize], pa[pb[2] as usize]];
    let rc = [ra[pb[0] as usize] ^ rb[0], ra[pb[1] as usize] ^ rb[1], ra[pb[2] as usize] ^ rb[2]];
    perm_index(pc) * 8 + (rc[0] | (rc[1] << 1) | (rc[2] << 2))
}

/// The symmetry that undoes `a`.
pub fn sym_inverse(a: u32) -> u32 {
    INVERSES[a as usize]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::symmetry::{Symmetry, SymmetryGroup};

    #[test]
    fn the_arithmetic_equals_the_tables() {
        for a in SymmetryGroup::Full.members() {
            let ai = u32::from(a.index());
            for s in 0..8u8 {
                assert_eq!(sym_slot(ai, u32::from(s)), u32::from(a.slot(s)), "{a:?} slot {s}");
            }
            assert_eq!(sym_inverse(ai), u32::from(a.inverse().index()), "{a:?}");
            for b in SymmetryGroup::Full.members() {
                assert_eq!(sym_then(ai, u32::from(b.index())), u32::from(a.then(b).index()), "{a:?} then {b:?}");
            }
        }
        assert_eq!(Symmetry::IDENTITY.index(), 0);
    }
}
