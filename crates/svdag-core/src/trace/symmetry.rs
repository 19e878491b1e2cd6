//! Twin of `shaders/symmetry.wgsl`: the 48 symmetries of the cube in the kernel's form, equal to
//! the crate's `symmetry` module (tested).
//!
//! A traversal keeps, for the node it is in, the **slot map** from real (mirrored-ray) child slots
//! to stored ones: 3 bits a slot, slot 0 lowest. Every such map is affine over the slot's three
//! bits (a permutation of them, then reflections), so it is composed with a child's symmetry by a
//! handful of shifts and masks on all eight fields at once, and three of its fields determine it:
//! no table, no memory read (on lavapipe a table look-up a descent cost more than all of the
//! arithmetic, BENCHMARKS.md issue 10).

/// The inverse of permutation `i` of the axes (the crate's `symmetry` order) in 4 bits,
/// `inv[0] | inv[1] << 2` (`inv[2] = 3 −` both), for `i = 0..6` from the lowest bits.
pub const INVERSE_PERMS: u32 = 0x0069_2184;
/// Bit 0 of every 3-bit field of a slot map.
pub const SLOT_BIT0: u32 = 0x0024_9249;
/// The identity slot map (slot `s` to `s`).
pub const IDENTITY_MAP: u32 = 0x00fa_c688;

/// Where child slot `slot` goes under the slot map `map`.
pub fn map_slot(map: u32, slot: u32) -> u32 {
    (map >> (3 * slot)) & 7
}

/// The slot map of a child whose reference carries symmetry `sym`, from its parent's `map`: the
/// parent's map, then the inverse of `sym` (reflections `sym & 7` undone first, then the inverse
/// permutation gathers the bit planes).
pub fn child_map(map: u32, sym: u32) -> u32 {
    let x = map ^ ((sym & 7) * SLOT_BIT0);
    let p = (INVERSE_PERMS >> (4 * (sym >> 3))) & 15;
    let p0 = p & 3;
    let p1 = p >> 2;
    let p2 = 3 - p0 - p1;
    ((x >> p0) & SLOT_BIT0) | (((x >> p1) & SLOT_BIT0) << 1) | (((x >> p2) & SLOT_BIT0) << 2)
}

/// The 9 bits that determine a slot map (its fields for slots 0, 1 and 2), as the stack keeps it.
pub fn pack_map(map: u32) -> u32 {
    map & 0x1ff
}

/// The slot map that [`pack_map`] packed: field 0 is the reflection `f0`, fields 1 and 2 give the
/// images `m1`, `m2` of the x and y bits, and the z bit's is the remaining one (the linear part is
/// a permutation); the field of slot `s` is `f0 ^` the images of its set bits.
pub fn unpack_map(packed: u32) -> u32 {
    let f0 = packed & 7;
    let m1 = f0 ^ ((packed >> 3) & 7);
    let m2 = f0 ^ (packed >> 6);
    let m4 = 7 ^ m1 ^ m2;
    (f0 * SLOT_BIT0) ^ (m1 * 0x0020_8208) ^ (m2 * 0x0024_0240) ^ (m4 * 0x0024_9000)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::symmetry::{Symmetry, SymmetryGroup};

    /// The slot map of symmetry `t` from the definition.
    fn map_of(t: Symmetry) -> u32 {
        (0..8u8).map(|s| u32::from(t.slot(s)) << (3 * s)).sum()
    }

    #[test]
    fn the_kernel_maps_equal_the_definition() {
        assert_eq!(IDENTITY_MAP, map_of(Symmetry::IDENTITY));
        // Every map a walk reaches is the inverse of a composition: child symmetry `b` below a
        // node whose real node is `a` applied to the stored one.
        for a in SymmetryGroup::Full.members() {
            let map = map_of(a.inverse());
            assert_eq!(unpack_map(pack_map(map)), map, "{a:?}: the stack's 9 bits");
            for b in SymmetryGroup::Full.members() {
                assert_eq!(child_map(map, u32::from(b.index())), map_of(b.then(a).inverse()), "{b:?} below {a:?}");
            }
        }
        // A ray's mirror bits are a reflection of the root's map, and stay affine below it.
        for mirror in 0..8 {
            let root = IDENTITY_MAP ^ (mirror * SLOT_BIT0);
            for s in 0..8 {
                assert_eq!(map_slot(root, s), s ^ mirror);
            }
            for b in SymmetryGroup::Full.members() {
                let m = child_map(root, u32::from(b.index()));
                assert_eq!(unpack_map(pack_map(m)), m);
                for s in 0..8 {
                    assert_eq!(map_slot(m, s), u32::from(b.inverse().slot((s ^ mirror) as u8)));
                }
            }
        }
    }
}
