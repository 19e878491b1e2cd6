//! Twin of `shaders/symmetry.wgsl`: the 48 symmetries of the cube by arithmetic (the kernel has
//! no tables), equal to the crate's `symmetry` tables (tested).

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

/// Where child slot `slot` goes under symmetry `sym`.
pub fn sym_slot(sym: u32, slot: u32) -> u32 {
    let p = perm_of(sym / 8);
    let c = axis_bits(slot);
    let r = axis_bits(sym & 7);
    let q = [c[p[0] as usize] ^ r[0], c[p[1] as usize] ^ r[1], c[p[2] as usize] ^ r[2]];
    q[0] | (q[1] << 1) | (q[2] << 2)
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
    let pa = perm_of(a / 8);
    let ra = axis_bits(a & 7);
    let mut inv = [0u32; 3];
    inv[pa[0] as usize] = 0;
    inv[pa[1] as usize] = 1;
    inv[pa[2] as usize] = 2;
    let r = [ra[inv[0] as usize], ra[inv[1] as usize], ra[inv[2] as usize]];
    perm_index(inv) * 8 + (r[0] | (r[1] << 1) | (r[2] << 2))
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
