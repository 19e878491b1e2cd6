//! A voxel set: the sorted, distinct Morton codes of the filled cells of a `2^D` grid.
//!
//! This is the interchange form of the whole pipeline: the voxelizer and the `.octree` importer
//! produce it, the SVO is built from it, and `expand` of any word buffer gives it back, so two
//! structures hold the same voxels exactly when their voxel sets are equal.

use crate::error::VoxelProblem;
use crate::{Depth, Result};
use rayon::prelude::*;
use std::path::Path;

/// The filled cells of a `2^D` grid as strictly increasing Morton codes.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct VoxelSet {
    depth: Depth,
    codes: Vec<u64>,
}

impl VoxelSet {
    /// An empty set.
    pub fn empty(depth: Depth) -> Self {
        VoxelSet { depth, codes: Vec::new() }
    }

    /// A set from codes that must already be strictly increasing and inside the grid.
    pub fn from_sorted(depth: Depth, codes: Vec<u64>) -> Result<Self> {
        if let Some(i) = codes.windows(2).position(|w| w[0] >= w[1]) {
            return Err(VoxelProblem::NotIncreasing { index: i, first: codes[i], second: codes[i + 1] }.into());
        }
        if let Some(&last) = codes.last()
            && last >= depth.cell_count()
        {
            return Err(VoxelProblem::OutsideGrid { code: last, grid: depth.grid() }.into());
        }
        Ok(VoxelSet { depth, codes })
    }

    /// A set from codes that are strictly increasing and inside the grid by construction (the
    /// voxelizer's), unchecked in release builds: the check is a pass over every code.
    pub(crate) fn from_sorted_trusted(depth: Depth, codes: Vec<u64>) -> Self {
        debug_assert!(codes.windows(2).all(|w| w[0] < w[1]) && codes.last().is_none_or(|&c| c < depth.cell_count()));
        VoxelSet { depth, codes }
    }

    /// A set from codes in any order, duplicates allowed.
    pub fn from_unsorted(depth: Depth, mut codes: Vec<u64>) -> Result<Self> {
        codes.par_sort_unstable();
        codes.dedup();
        Self::from_sorted(depth, codes)
    }

    /// The grid depth.
    pub fn depth(&self) -> Depth {
        self.depth
    }

    /// The codes, strictly increasing.
    pub fn codes(&self) -> &[u64] {
        &self.codes
    }

    /// Number of voxels.
    pub fn len(&self) -> usize {
        self.codes.len()
    }

    /// Whether the set holds no voxel.
    pub fn is_empty(&self) -> bool {
        self.codes.is_empty()
    }

    /// The codes, by value.
    pub fn into_codes(self) -> Vec<u64> {
        self.codes
    }

    /// Writes the codes as a voxel-list file: one little-endian `u64` a voxel, ascending, nothing
    /// else (see `docs/formats.md`). Written atomically.
    pub fn save_codes(&self, path: impl AsRef<Path>) -> Result<()> {
        crate::fsutil::write_atomically(path, |w| {
            for chunk in self.codes.chunks(1 << 16) {
                let bytes: Vec<u8> = chunk.iter().flat_map(|c| c.to_le_bytes()).collect();
                w.write_all(&bytes)?;
            }
            Ok(())
        })
    }

    /// Number of codes in exactly one of the two sets (the symmetric difference), by a merge.
    pub fn difference_count(&self, other: &VoxelSet) -> usize {
        let (a, b) = (&self.codes, &other.codes);
        let (mut i, mut j, mut diff) = (0, 0, 0);
        while i < a.len() && j < b.len() {
            match a[i].cmp(&b[j]) {
                std::cmp::Ordering::Less => {
                    diff += 1;
                    i += 1
                }
                std::cmp::Ordering::Greater => {
                    diff += 1;
                    j += 1
                }
                std::cmp::Ordering::Equal => {
                    i += 1;
                    j += 1
                }
            }
        }
        diff + (a.len() - i) + (b.len() - j)
    }
}
