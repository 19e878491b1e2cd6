//! The 48 symmetries of the cube, acting on child slots, on 4³ brick masks and on each other —
//! the groundwork of the transform-aware DAG (issue 10).
//!
//! - A **symmetry** is an axis permutation followed by reflections: `q[a] = p[perm[a]]`, then
//!   `q[a] = n − 1 − q[a]` for every axis `a` whose reflection bit is set. Index `perm * 8 +
//!   reflections`, so indices `0..8` are the pure mirrors (SSVDAG's group) and `0` is the identity.
//! - Applied to a node it moves child slot `s` to [`Symmetry::slot`]`(s)` and transforms every
//!   child by the same symmetry; applied to a brick it permutes the 64 mask bits
//!   ([`Symmetry::brick`], eight table look-ups).
//! - `a.then(b)` is "first `a`, then `b`"; every symmetry has an inverse.
//!
//! Everything is checked against the slow definition on coordinates in the tests.

use std::sync::OnceLock;

/// The axis permutations, in index order.
const PERMS: [[usize; 3]; 6] = [[0, 1, 2], [0, 2, 1], [1, 0, 2], [1, 2, 0], [2, 0, 1], [2, 1, 0]];

/// One of the 48 symmetries of the cube.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub(crate) struct Symmetry(u8);

/// A subgroup of the symmetries that a structure merges under.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[allow(dead_code)] // the TDAG of issue 10 chooses among them by measurement
pub(crate) enum SymmetryGroup {
    /// The identity alone: the plain minimal DAG.
    Identity,
    /// The 8 reflections along x, y and z (SSVDAG).
    Mirrors,
    /// All 48: reflections and axis permutations.
    Full,
}

impl SymmetryGroup {
    /// The members, identity first.
    pub(crate) fn members(self) -> impl Iterator<Item = Symmetry> {
        let n = match self {
            SymmetryGroup::Identity => 1,
            SymmetryGroup::Mirrors => 8,
            SymmetryGroup::Full => 48,
        };
        (0..n).map(Symmetry)
    }
}

struct Tables {
    slot: [[u8; 8]; 48],
    /// `mask[t][m]`: child mask `m` transformed.
    mask: Vec<[u8; 256]>,
    then: [[u8; 48]; 48],
    inverse: [u8; 48],
    /// `brick[t][byte][value]`: the bits that byte `byte` of a mask holding `value` maps to.
    brick: Vec<[[u64; 256]; 8]>,
}

fn tables() -> &'static Tables {
    static TABLES: OnceLock<Tables> = OnceLock::new();
    TABLES.get_or_init(|| {
        let mut slot = [[0u8; 8]; 48];
        for (t, row) in slot.iter_mut().enumerate() {
            for (s, out) in row.iter_mut().enumerate() {
                *out = slot_of(Symmetry(t as u8).apply(slot_xyz(s as u8), 2));
            }
        }
        // Composition by its action on the 4³ brick coordinates (which tells all 48 apart).
        let image = |f: &dyn Fn([u32; 3]) -> [u32; 3]| -> Vec<[u32; 3]> { (0..64).map(|b| f(bit_xyz(b))).collect() };
        let images: Vec<Vec<[u32; 3]>> = (0..48).map(|t| image(&|p| Symmetry(t).apply(p, 4))).collect();
        let mut then = [[0u8; 48]; 48];
        for a in 0..48u8 {
            for b in 0..48u8 {
                let both = image(&|p| Symmetry(b).apply(Symmetry(a).apply(p, 4), 4));
                then[a as usize][b as usize] = images.iter().position(|i| *i == both).expect("a group") as u8;
            }
        }
        let mut inverse = [0u8; 48];
        for a in 0..48 {
            inverse[a] = (0..48u8).find(|&b| then[a][b as usize] == 0).expect("an inverse");
        }
        let mut brick = vec![[[0u64; 256]; 8]; 48];
        for (t, bytes) in brick.iter_mut().enumerate() {
            for (k, table) in bytes.iter_mut().enumerate() {
                for (value, out) in table.iter_mut().enumerate() {
                    for bit in 0..8 {
                        if value >> bit & 1 == 1 {
                            let to = bit_of(Symmetry(t as u8).apply(bit_xyz(8 * k as u32 + bit), 4));
                            *out |= 1 << to;
                        }
                    }
                }
            }
        }
        let mask = (0..48)
            .map(|t| {
                let mut row = [0u8; 256];
                for (m, out) in row.iter_mut().enumerate() {
                    *out = (0..8).filter(|s| m >> s & 1 == 1).fold(0, |acc, s| acc | 1 << slot[t][s]);
                }
                row
            })
            .collect();
        Tables { slot, mask, then, inverse, brick }
    })
}

/// The offset bits of child slot `s`.
fn slot_xyz(s: u8) -> [u32; 3] {
    [u32::from(s) & 1, u32::from(s) >> 1 & 1, u32::from(s) >> 2 & 1]
}

fn slot_of(p: [u32; 3]) -> u8 {
    (p[0] | p[1] << 1 | p[2] << 2) as u8
}

/// The voxel of brick bit `bit` (`slot(D−1) * 8 + slot(D)`), coordinates in `0..4`.
fn bit_xyz(bit: u32) -> [u32; 3] {
    let (hi, lo) = (slot_xyz((bit >> 3) as u8), slot_xyz((bit & 7) as u8));
    [hi[0] * 2 + lo[0], hi[1] * 2 + lo[1], hi[2] * 2 + lo[2]]
}

fn bit_of(p: [u32; 3]) -> u32 {
    u32::from(slot_of(p.map(|c| c >> 1))) * 8 + u32::from(slot_of(p.map(|c| c & 1)))
}

#[allow(dead_code)] // used by the TDAG of issue 10 and its tests
impl Symmetry {
    /// The identity.
    pub(crate) const IDENTITY: Symmetry = Symmetry(0);

    /// The symmetry of index `index` (below 48; larger ones are taken modulo 48).
    pub(crate) fn from_index(index: u8) -> Symmetry {
        Symmetry(index % 48)
    }

    /// The index, `0..48`.
    pub(crate) fn index(self) -> u8 {
        self.0
    }

    /// The symmetry applied to point `p` of an `n`-wide cube (the slow definition).
    pub(crate) fn apply(self, p: [u32; 3], n: u32) -> [u32; 3] {
        let perm = PERMS[usize::from(self.0 / 8)];
        let mut q = [p[perm[0]], p[perm[1]], p[perm[2]]];
        for (a, c) in q.iter_mut().enumerate() {
            if self.0 >> a & 1 == 1 {
                *c = n - 1 - *c;
            }
        }
        q
    }

    /// Where child slot `s` goes.
    pub(crate) fn slot(self, s: u8) -> u8 {
        tables().slot[usize::from(self.0)][usize::from(s)]
    }

    /// First `self`, then `next`.
    pub(crate) fn then(self, next: Symmetry) -> Symmetry {
        Symmetry(tables().then[usize::from(self.0)][usize::from(next.0)])
    }

    /// The symmetry that undoes this one.
    pub(crate) fn inverse(self) -> Symmetry {
        Symmetry(tables().inverse[usize::from(self.0)])
    }

    /// A 4³ brick mask transformed.
    pub(crate) fn brick(self, mask: u64) -> u64 {
        let t = &tables().brick[usize::from(self.0)];
        let mut out = 0;
        for (k, table) in t.iter().enumerate() {
            out |= table[(mask >> (8 * k) & 0xff) as usize];
        }
        out
    }

    /// A child mask transformed (its bits are slots).
    pub(crate) fn mask(self, mask: u8) -> u8 {
        tables().mask[usize::from(self.0)][usize::from(mask)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The slow reference: a brick transformed voxel by voxel through coordinates.
    fn brick_slow(t: Symmetry, mask: u64) -> u64 {
        (0..64).filter(|b| mask >> b & 1 == 1).fold(0, |m, b| m | 1 << bit_of(t.apply(bit_xyz(b), 4)))
    }

    #[test]
    fn the_tdag_classes_are_the_orbits_of_child_masks() {
        let minima: std::collections::BTreeSet<u8> =
            (0..=255u8).map(|m| SymmetryGroup::Full.members().map(|t| t.mask(m)).min().expect("48")).collect();
        assert_eq!(minima.into_iter().collect::<Vec<_>>(), crate::TDAG_CLASS_MASKS);
    }

    #[test]
    fn every_symmetry_against_the_slow_definition() {
        let mut x = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x
        };
        let all: Vec<Symmetry> = SymmetryGroup::Full.members().collect();
        let lopsided = next();
        let distinct: std::collections::HashSet<u64> = all.iter().map(|t| t.brick(lopsided)).collect();
        assert_eq!(distinct.len(), 48, "the 48 symmetries act differently on a random brick");
        for &t in &all {
            for _ in 0..200 {
                let m = next();
                assert_eq!(t.brick(m), brick_slow(t, m), "{t:?}");
                assert_eq!(t.brick(m).count_ones(), m.count_ones());
                assert_eq!(t.inverse().brick(t.brick(m)), m);
            }
            for s in 0..8u8 {
                assert_eq!(t.slot(s), slot_of(t.apply(slot_xyz(s), 2)));
            }
            for m in 0..=255u8 {
                let slow = (0..8).filter(|s| m >> s & 1 == 1).fold(0u8, |a, s| a | 1 << t.slot(s));
                assert_eq!(t.mask(m), slow);
            }
            for &u in &all {
                let m = next();
                assert_eq!(t.then(u).brick(m), u.brick(t.brick(m)), "{t:?} then {u:?}");
            }
        }
        assert_eq!(Symmetry::IDENTITY.brick(12345), 12345);
        // The mirrors are closed under composition (a subgroup), as the TDAG needs.
        let mirrors: Vec<Symmetry> = SymmetryGroup::Mirrors.members().collect();
        for &a in &mirrors {
            for &b in &mirrors {
                assert!(mirrors.contains(&a.then(b)));
            }
        }
        // A node's children move with their slots: the slot map agrees with the brick map on the
        // 2³ blocks of a brick.
        for &t in &all {
            for s in 0..8u8 {
                let block = 0xffu64 << (8 * s);
                assert_eq!(t.brick(block), 0xffu64 << (8 * t.slot(s)));
            }
        }
    }
}
