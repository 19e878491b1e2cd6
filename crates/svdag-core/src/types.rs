//! The vocabulary: depths, levels, child slots and masks, node ids and bricks.
//!
//! - **Depth** `D`: the voxel grid has `2^D` cells a side. **Levels** count from the root
//!   (level 0) down to the voxels (level `D`).
//! - **Child slot** `k = x | y << 1 | z << 2` (bit 0 = x) of a child inside its parent, the same at
//!   every level; the root holds the most significant Morton digit.
//! - A **brick** is a node at level `D − 2`, a 4³ block of voxels stored as a 64-bit mask whose bit
//!   `slot(level D−1) * 8 + slot(level D)` is set for each voxel: the low 6 bits of the voxel's
//!   Morton code.

use crate::{Error, Result};

/// Octree depth `D`: the grid is `2^D` voxels along each axis, voxels are at level `D`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Depth(u8);

impl Depth {
    /// Smallest supported depth (a 4³ grid, which is one brick).
    pub const MIN: u32 = 2;
    /// Largest supported depth: Morton codes of `3 × 21` bits fit a `u64`.
    pub const MAX: u32 = 21;

    /// A depth, checked against [`Depth::MIN`]..=[`Depth::MAX`].
    pub fn new(depth: u32) -> Result<Self> {
        if (Self::MIN..=Self::MAX).contains(&depth) {
            Ok(Depth(depth as u8))
        } else {
            Err(Error::DepthOutOfRange { depth })
        }
    }

    /// The depth as a number.
    pub fn get(self) -> u32 {
        u32::from(self.0)
    }

    /// Grid side length `2^D`.
    pub fn grid(self) -> u64 {
        1u64 << self.0
    }

    /// The level of bricks, `D − 2`.
    pub fn brick_level(self) -> u32 {
        self.get() - 2
    }

    /// Number of Morton codes in the grid, `8^D`.
    pub fn cell_count(self) -> u64 {
        1u64 << (3 * u32::from(self.0))
    }
}

impl std::fmt::Display for Depth {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.0)
    }
}

/// A level of the octree: the root is level 0, the voxels of a depth-`D` structure level `D`.
///
/// Constructible only within `0..=`[`Depth::MAX`]; [`Depth::level`] also checks it against a
/// structure's depth.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Level(u8);

impl Level {
    /// The root's level.
    pub const ROOT: Level = Level(0);

    /// A level, checked against `0..=`[`Depth::MAX`].
    pub fn new(level: u32) -> Result<Self> {
        if level <= Depth::MAX {
            Ok(Level(level as u8))
        } else {
            Err(Error::LevelOutOfRange { level, depth: Depth::MAX })
        }
    }

    /// The level as a number.
    pub fn get(self) -> u32 {
        u32::from(self.0)
    }
}

impl std::fmt::Display for Level {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.0)
    }
}

impl Depth {
    /// `level` as a [`Level`] of a structure of this depth (`0..=D`).
    pub fn level(self, level: u32) -> Result<Level> {
        if level <= self.get() {
            Ok(Level(level as u8))
        } else {
            Err(Error::LevelOutOfRange { level, depth: self.get() })
        }
    }

    /// The voxel level, `D`.
    pub fn voxel_level(self) -> Level {
        Level(self.0)
    }
}

/// Which of the eight children a slot is: `x | y << 1 | z << 2`. Always below 8.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Octant(u8);

impl Octant {
    /// The eight octants in slot order.
    pub const ALL: [Octant; 8] =
        [Octant(0), Octant(1), Octant(2), Octant(3), Octant(4), Octant(5), Octant(6), Octant(7)];

    /// Slot `slot`, or `None` when it is 8 or more.
    pub fn new(slot: u8) -> Option<Self> {
        (slot < 8).then_some(Octant(slot))
    }

    /// The octant holding the given offset bits (only the lowest bit of each counts).
    pub fn from_xyz(x: u32, y: u32, z: u32) -> Self {
        Octant((x & 1 | (y & 1) << 1 | (z & 1) << 2) as u8)
    }

    /// The slot number, `0..8`.
    pub fn index(self) -> u8 {
        self.0
    }

    /// The offset bits `[x, y, z]`, each 0 or 1.
    pub fn xyz(self) -> [u32; 3] {
        let k = u32::from(self.0);
        [k & 1, (k >> 1) & 1, (k >> 2) & 1]
    }
}

/// Bit `k` set when child slot `k` is present.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ChildMask(pub u8);

impl ChildMask {
    /// Number of present children.
    pub fn count(self) -> u32 {
        self.0.count_ones()
    }

    /// Whether slot `slot` is present.
    pub fn has(self, slot: Octant) -> bool {
        self.0 >> slot.0 & 1 == 1
    }

    /// The rank of `slot` among the present children (how many present slots come before it).
    pub fn rank(self, slot: Octant) -> u32 {
        (u32::from(self.0) & ((1u32 << slot.0) - 1)).count_ones()
    }

    /// The present slots in ascending order.
    pub fn slots(self) -> impl Iterator<Item = Octant> {
        Octant::ALL.into_iter().filter(move |k| self.has(*k))
    }
}

/// Index of a node inside its level (of an SVO or a DAG).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct NodeId(pub u32);

impl NodeId {
    /// The index as `usize`.
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// A 4³ voxel brick: bit `slot(D−1) * 8 + slot(D)` set for every voxel.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Brick(pub u64);

impl Brick {
    /// Number of voxels in the brick.
    pub fn voxel_count(self) -> u32 {
        self.0.count_ones()
    }

    /// The bits of the brick's voxels (the low 6 bits of their Morton codes), ascending: one step
    /// a voxel (a test of each of the 64 bits mispredicted at every other one).
    pub(crate) fn voxel_bits(self) -> impl Iterator<Item = u32> {
        let mut rest = self.0;
        std::iter::from_fn(move || {
            (rest != 0).then(|| {
                let bit = rest.trailing_zeros();
                rest &= rest - 1;
                bit
            })
        })
    }

    /// The child mask of the level `D − 1` node in slot `slot` (its 8 voxels).
    pub fn octant(self, slot: Octant) -> ChildMask {
        ChildMask((self.0 >> (8 * u32::from(slot.0))) as u8)
    }

    /// The mask of the brick's level `D − 1` children.
    pub fn child_mask(self) -> ChildMask {
        let mut m = 0u8;
        for k in 0..8 {
            if (self.0 >> (8 * k)) & 0xff != 0 {
                m |= 1 << k;
            }
        }
        ChildMask(m)
    }

    /// The low and high 32-bit words, as stored in the word buffer (low word first).
    pub fn words(self) -> [u32; 2] {
        [self.0 as u32, (self.0 >> 32) as u32]
    }

    /// The brick from its two words, low word first.
    pub fn from_words(low: u32, high: u32) -> Self {
        Brick(u64::from(low) | u64::from(high) << 32)
    }
}

/// Which structure a word buffer holds. All three share the brick encoding (the TDAG's pointers
/// also carry a symmetry).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum StructureKind {
    /// A sparse voxel octree: every node stored, each with one parent.
    Svo,
    /// The minimal sparse voxel DAG: each distinct subtree stored once.
    Dag,
    /// The transform-aware DAG: each subtree stored once up to the 48 symmetries of the cube, each
    /// child reference carrying the symmetry that makes the real child of the stored one.
    Tdag,
}

impl std::fmt::Display for StructureKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            StructureKind::Svo => "svo",
            StructureKind::Dag => "dag",
            StructureKind::Tdag => "tdag",
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn depth_range() {
        assert!(matches!(Depth::new(1), Err(Error::DepthOutOfRange { depth: 1 })));
        assert!(matches!(Depth::new(22), Err(Error::DepthOutOfRange { depth: 22 })));
        assert_eq!(Depth::new(11).unwrap().grid(), 2048);
        let d = Depth::new(6).unwrap();
        assert!(d.level(6).is_ok());
        assert!(matches!(d.level(7), Err(Error::LevelOutOfRange { level: 7, depth: 6 })));
        assert!(Level::new(22).is_err());
    }

    #[test]
    fn mask_rank() {
        let m = ChildMask(0b1011_0010);
        assert_eq!(m.count(), 4);
        assert_eq!(m.rank(Octant::ALL[1]), 0);
        assert_eq!(m.rank(Octant::ALL[5]), 2);
        assert_eq!(m.slots().map(Octant::index).collect::<Vec<_>>(), vec![1, 4, 5, 7]);
        assert_eq!(Octant::new(8), None);
        assert_eq!(Octant::new(7).map(Octant::xyz), Some([1, 1, 1]));
        assert_eq!(Brick(0x0100_0000_0000_00ff).child_mask(), ChildMask(0b1000_0001));
    }
}
