//! The brick encoding: one `u32` word buffer that the GPU traverses and the `.svdag` file stores.
//!
//! Layout (Kämpe et al. 2013, §3, with 4³ leaf bricks):
//! - a node at level `≤ D − 3` is a **header word** whose low 8 bits are the child mask (the other
//!   bits are reserved and zero), followed by one **pointer** word per present child, in slot
//!   order: the word index of that child;
//! - a node at level `D − 2` is a **brick**: two words holding its 64-bit voxel mask, low word first;
//! - nodes are laid out level by level, root first at word 0, each level's nodes in id order, so
//!   every pointer leads forward into the next level and the levels tile the buffer without gaps.
//!
//! The SVO and the DAG share this layout; the SVO stores every node, the DAG each distinct subtree
//! once. "Bytes" of a structure means `4 ×` its word count.

use crate::error::EncodingError;
use crate::progress::Progress;
use crate::symmetry::Symmetry;
use crate::tdag::Tdag;
use crate::tdag_layout::{self, TDAG_SYMMETRY_BITS};
use crate::trace::kernel::{tdag_brick, tdag_child, tdag_node, tdag_root};
use crate::tree::{Dag, InteriorLevel, NodeLevels, Svo};
use crate::{Brick, ChildMask, Depth, Error, NodeId, Result, StructureKind, VoxelSet, morton};
use rayon::prelude::*;
use rustc_hash::FxHashMap;

/// Low bits of a header word that hold the child mask.
pub const HEADER_MASK_BITS: u32 = 0xff;

/// An encoded SVO or DAG: the word buffer with its depth and kind.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct WordBuffer {
    depth: Depth,
    kind: StructureKind,
    words: Vec<u32>,
}

/// Where the nodes of each level start, as found by [`WordBuffer::validate`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Layout {
    /// For each level `0..=D−2`, the word index of each node, ascending (in a TDAG the interior
    /// levels' entries are bit positions, `32 ×` the word index plus the bit, in ordinal order).
    pub node_starts: Vec<Vec<u32>>,
}

impl WordBuffer {
    /// Encodes an SVO.
    ///
    /// ```
    /// use svdag_core::{Depth, StructureKind, Svo, VoxelSet, WordBuffer};
    /// let voxels = VoxelSet::from_unsorted(Depth::new(4)?, vec![0, 7, 300])?;
    /// let svo = WordBuffer::from_svo(&Svo::build(&voxels))?;
    /// assert_eq!(svo.kind(), StructureKind::Svo);
    /// assert_eq!(svo.expand(), voxels);
    /// # Ok::<(), svdag_core::Error>(())
    /// ```
    pub fn from_svo(svo: &Svo) -> Result<Self> {
        Self::encode(svo.levels(), StructureKind::Svo, &crate::NoProgress)
    }

    /// Encodes a DAG.
    pub fn from_dag(dag: &Dag) -> Result<Self> {
        Self::encode(dag.levels(), StructureKind::Dag, &crate::NoProgress)
    }

    /// Encodes a transform-aware DAG in its compact layout (`docs/formats.md`): level
    /// descriptors, nodes grouped by child mask and found by their code, bit-packed child
    /// references (code and symmetry; from the last interior level, an oriented brick's index).
    /// [`Error::TooLargeForTdag`] past [`TDAG_MAX_WORDS`](crate::TDAG_MAX_WORDS) words or
    /// [`TDAG_MAX_CLASS_NODES`](crate::TDAG_MAX_CLASS_NODES) nodes in one class of a level.
    pub fn from_tdag(tdag: &Tdag) -> Result<Self> {
        let plan = tdag_layout::plan(&tdag.0);
        plan.check_fits()?;
        let words = tdag_layout::write(&tdag.0, &plan);
        Ok(WordBuffer { depth: tdag.depth(), kind: StructureKind::Tdag, words })
    }

    /// Encodes levels, polling `progress` for cancellation at every level.
    pub(crate) fn encode(levels: &NodeLevels, kind: StructureKind, progress: &dyn Progress) -> Result<Self> {
        let depth = levels.depth();
        let bl = depth.brick_level();
        // Word offset of every node, level by level.
        let mut starts: Vec<Vec<u32>> = Vec::with_capacity(bl as usize + 1);
        let mut cursor: u64 = 0;
        let too_large = |words: u64| Error::TooLarge { words };
        for level in levels.interior_levels() {
            let mut s = Vec::with_capacity(level.len());
            for m in level.masks() {
                s.push(u32::try_from(cursor).map_err(|_| too_large(cursor))?);
                cursor += 1 + u64::from(m.count());
            }
            starts.push(s);
        }
        let brick_start = cursor;
        let total = cursor + 2 * levels.bricks().len() as u64;
        if total > u64::from(u32::MAX) {
            return Err(too_large(total));
        }
        starts.push((0..levels.bricks().len() as u64).map(|i| (brick_start + 2 * i) as u32).collect());
        let mut words = vec![0u32; total as usize];
        let mut head = &mut words[..];
        for (l, level) in levels.interior_levels().iter().enumerate() {
            if progress.cancelled() {
                return Err(Error::Cancelled);
            }
            let next = &starts[l + 1];
            let len = level.len() + level.pointer_count();
            let (chunk, rest) = head.split_at_mut(len);
            let mut w = 0;
            for i in 0..level.len() {
                let id = NodeId(i as u32);
                chunk[w] = u32::from(level.mask(id).0);
                w += 1;
                for c in level.children(id) {
                    chunk[w] = next[c.index()];
                    w += 1;
                }
            }
            head = rest;
        }
        head.par_chunks_mut(2).zip(levels.bricks().par_iter()).for_each(|(w, b)| w.copy_from_slice(&b.words()));
        Ok(WordBuffer { depth, kind, words })
    }

    /// A buffer from raw words, checked with [`WordBuffer::validate`].
    pub fn from_words(depth: Depth, kind: StructureKind, words: Vec<u32>) -> Result<Self, EncodingError> {
        Ok(Self::from_words_with_layout(depth, kind, words)?.0)
    }

    /// [`from_words`](Self::from_words), also returning the layout the check found (for a count
    /// that needs no second walk).
    pub(crate) fn from_words_with_layout(
        depth: Depth,
        kind: StructureKind,
        words: Vec<u32>,
    ) -> Result<(Self, Layout), EncodingError> {
        let buffer = WordBuffer { depth, kind, words };
        let layout = buffer.validate()?;
        Ok((buffer, layout))
    }

    /// The depth.
    pub fn depth(&self) -> Depth {
        self.depth
    }

    /// SVO or DAG.
    pub fn kind(&self) -> StructureKind {
        self.kind
    }

    /// The words.
    pub fn words(&self) -> &[u32] {
        &self.words
    }

    /// The words, by value.
    pub fn into_words(self) -> Vec<u32> {
        self.words
    }

    /// Size in bytes, `4 ×` the word count.
    pub fn bytes(&self) -> u64 {
        4 * self.words.len() as u64
    }

    /// Checks the structure: every node inside the buffer, reserved header bits zero, no empty node
    /// but an empty root, the levels tiling the buffer in order with every node referenced; for an
    /// SVO every node has one parent, for a DAG no level holds two identical nodes (so it is
    /// minimal). Returns where each level's nodes start.
    pub fn validate(&self) -> Result<Layout, EncodingError> {
        self.walk(true)
    }

    /// Where each level's nodes start, without the kind checks of [`validate`](Self::validate)
    /// (a `WordBuffer` was checked when it was made).
    pub(crate) fn layout(&self) -> Layout {
        if self.kind == StructureKind::Tdag {
            return self.walk(false).expect("a WordBuffer is valid");
        }
        self.trusted_layout()
    }

    /// [`layout`](Self::layout) of an SVO or DAG buffer by one linear scan: in a valid buffer each
    /// level's nodes follow the level above's, in order, and the last of them is the one its
    /// greatest pointer names (the walk of [`validate`](Self::validate) sorts every level's
    /// pointers to find that out, which decoding a bunny 2048³ DAG spent 40–60 ms on).
    fn trusted_layout(&self) -> Layout {
        let words = &self.words;
        let bl = self.depth.brick_level();
        let mut node_starts: Vec<Vec<u32>> = Vec::with_capacity(bl as usize + 1);
        let (mut cursor, mut last) = (0usize, Some(0u32));
        for level in 0..=bl {
            let mut starts = Vec::new();
            let mut next_last: Option<u32> = None;
            if let Some(last) = last {
                loop {
                    let node = cursor as u32;
                    starts.push(node);
                    if level < bl {
                        let n = words[cursor].count_ones() as usize;
                        let children = &words[cursor + 1..cursor + 1 + n];
                        next_last = next_last.max(children.iter().copied().max());
                        cursor += 1 + n;
                    } else {
                        cursor += 2;
                    }
                    if node == last {
                        break;
                    }
                }
            }
            node_starts.push(starts);
            last = next_last;
        }
        debug_assert_eq!(cursor, words.len(), "the levels tile a valid buffer");
        Layout { node_starts }
    }

    /// The level-by-level walk behind [`validate`](Self::validate); `kind_checks` adds the SVO's
    /// one-parent and the DAG's distinct-nodes checks, the costly part, which a buffer that was
    /// checked when it was made does not need again.
    fn walk(&self, kind_checks: bool) -> Result<Layout, EncodingError> {
        if self.kind == StructureKind::Tdag {
            return tdag_layout::check(&self.words, self.depth, kind_checks);
        }
        let words = &self.words;
        let len = words.len();
        let bl = self.depth.brick_level();
        let mut node_starts: Vec<Vec<u32>> = Vec::with_capacity(bl as usize + 1);
        let mut targets: Vec<u32> = vec![0];
        let mut cursor: u64 = 0;
        for level in 0..=bl {
            // The targets of the level above, sorted, must be exactly the tiling from `cursor`.
            targets.par_sort_unstable();
            if kind_checks
                && self.kind == StructureKind::Svo
                && let Some(w) = targets.windows(2).find(|w| w[0] == w[1])
            {
                return Err(EncodingError::SharedSvoNode { node: w[0], level });
            }
            targets.dedup();
            let mut next_targets = Vec::new();
            for &t in &targets {
                if u64::from(t) != cursor {
                    return Err(EncodingError::BadLayout { level, expected: cursor, found: u64::from(t) });
                }
                let node = t;
                if level < bl {
                    let header = *words.get(t as usize).ok_or(EncodingError::Truncated { node, level, len })?;
                    if header & !HEADER_MASK_BITS != 0 {
                        return Err(EncodingError::ReservedBits { node, level, header });
                    }
                    let n = header.count_ones() as usize;
                    if n == 0 && level != 0 {
                        return Err(EncodingError::EmptyNode { node, level });
                    }
                    let end = t as usize + 1 + n;
                    if end > len {
                        return Err(EncodingError::Truncated { node, level, len });
                    }
                    next_targets.extend_from_slice(&words[t as usize + 1..end]);
                    cursor = end as u64;
                } else {
                    let end = t as usize + 2;
                    if end > len {
                        return Err(EncodingError::Truncated { node, level, len });
                    }
                    if words[t as usize] == 0 && words[t as usize + 1] == 0 && level != 0 {
                        return Err(EncodingError::EmptyNode { node, level });
                    }
                    cursor = end as u64;
                }
            }
            if kind_checks && self.kind == StructureKind::Dag {
                check_distinct(words, &targets, level, level < bl)?;
            }
            node_starts.push(std::mem::replace(&mut targets, next_targets));
            if targets.is_empty() && level < bl {
                // An empty root: nothing below it.
                for _ in level + 1..=bl {
                    node_starts.push(Vec::new());
                }
                break;
            }
        }
        if (cursor as usize) < len {
            return Err(EncodingError::TrailingWords { extra: len - cursor as usize });
        }
        Ok(Layout { node_starts })
    }

    /// The voxel set the structure holds: every brick bit, with the path to it, in Morton order.
    ///
    /// This allocates 8 bytes a voxel; [`voxels`](Self::voxels) visits them without a list.
    pub fn expand(&self) -> VoxelSet {
        if self.kind == StructureKind::Tdag {
            let codes = self.voxels().collect();
            return VoxelSet::from_sorted(self.depth, codes).expect("a valid buffer expands to sorted codes");
        }
        let words = &self.words;
        let bl = self.depth.brick_level();
        // Split the walk at a level with enough subtrees for both cores, then walk each in order.
        let split = bl.min(2);
        let mut frontier: Vec<(u32, u64)> = vec![(0, 0)];
        for _ in 0..split {
            let mut next = Vec::new();
            for &(node, prefix) in &frontier {
                let header = words[node as usize];
                for (rank, slot) in ChildMask(header as u8).slots().enumerate() {
                    next.push((words[node as usize + 1 + rank], prefix << 3 | u64::from(slot.index())));
                }
            }
            frontier = next;
        }
        let parts: Vec<Vec<u64>> = frontier
            .par_iter()
            .map(|&(node, prefix)| Voxels::below(words, split, bl, node, prefix).collect())
            .collect();
        let codes: Vec<u64> = parts.concat();
        VoxelSet::from_sorted(self.depth, codes).expect("a valid buffer expands to sorted codes")
    }

    /// The Morton codes of the voxels, ascending, visited one at a time (memory: one stack entry
    /// a level).
    ///
    /// ```
    /// use svdag_core::{Depth, Reducer, Svo, VoxelSet, WordBuffer, morton_decode};
    /// let voxels = VoxelSet::from_unsorted(Depth::new(5)?, vec![9, 1000, 32767])?;
    /// let dag = WordBuffer::from_dag(&Svo::build(&voxels).reduce(Reducer::Hash))?;
    /// assert_eq!(dag.voxels().collect::<Vec<u64>>(), voxels.codes());
    /// assert_eq!(dag.voxels().map(morton_decode).last(), Some([31, 31, 31]));
    /// # Ok::<(), svdag_core::Error>(())
    /// ```
    pub fn voxels(&self) -> Voxels<'_> {
        Voxels::of(self)
    }

    /// Whether voxel `[x, y, z]` is set; coordinates outside the `2^D` grid are not.
    ///
    /// ```
    /// use svdag_core::{Depth, Reducer, Svo, VoxelSet, WordBuffer, morton_encode};
    /// let voxels = VoxelSet::from_unsorted(Depth::new(6)?, vec![morton_encode(3, 40, 63)])?;
    /// let dag = WordBuffer::from_dag(&Svo::build(&voxels).reduce(Reducer::Hash))?;
    /// assert!(dag.contains([3, 40, 63]));
    /// assert!(!dag.contains([3, 40, 62]));
    /// assert!(!dag.contains([3, 40, 64])); // outside the 64³ grid
    /// # Ok::<(), svdag_core::Error>(())
    /// ```
    pub fn contains(&self, voxel: [u32; 3]) -> bool {
        let grid = self.depth.grid();
        if voxel.iter().any(|&c| u64::from(c) >= grid) {
            return false;
        }
        let code = morton::encode(voxel[0], voxel[1], voxel[2]);
        let d = self.depth.get();
        let words = &self.words;
        let slot_at = |level: u32| ((code >> (3 * (d - 1 - level))) & 7) as u8;
        let brick_bit = |node: usize, bit: usize| words[node + bit / 32] >> (bit % 32) & 1 == 1;
        if self.kind == StructureKind::Tdag {
            // The real node is `acc` applied to the stored one.
            let mut acc = Symmetry::IDENTITY;
            let mut child = 0u32; // the root's code
            for level in 0..self.depth.brick_level() {
                let [pos, mask, w] = if level == 0 { tdag_root(words) } else { tdag_node(words, level, child) };
                let slot = u32::from(acc.inverse().slot(slot_at(level)));
                if mask >> slot & 1 == 0 {
                    return false;
                }
                let v = tdag_child(words, w, pos, (mask & ((1 << slot) - 1)).count_ones());
                if level + 1 == self.depth.brick_level() {
                    child = v; // an oriented brick: no symmetry of its own
                } else {
                    acc = Symmetry::from_index((v & 63) as u8).then(acc);
                    child = v >> TDAG_SYMMETRY_BITS;
                }
            }
            let bit = acc.inverse().brick(1 << (code & 63)).trailing_zeros() as usize;
            return brick_bit(tdag_brick(self.depth.brick_level(), child) as usize, bit);
        }
        let mut node = 0usize;
        for level in 0..self.depth.brick_level() {
            let slot = u32::from(slot_at(level));
            let mask = words[node] & HEADER_MASK_BITS;
            if mask >> slot & 1 == 0 {
                return false;
            }
            node = words[node + 1 + (mask & ((1 << slot) - 1)).count_ones() as usize] as usize;
        }
        brick_bit(node, (code & 63) as usize)
    }

    /// The number of voxels the structure holds, counted through the number of paths to each
    /// stored node (no expansion: linear in the stored nodes).
    pub fn voxel_count(&self) -> u64 {
        self.voxel_count_in(&self.layout())
    }

    /// [`voxel_count`](Self::voxel_count) over the buffer's own layout.
    pub(crate) fn voxel_count_in(&self, layout: &Layout) -> u64 {
        if self.kind == StructureKind::Tdag {
            return tdag_layout::voxel_count(&self.words, self.depth);
        }
        let words = &self.words;
        let bl = self.depth.brick_level() as usize;
        let mut mult: Vec<u64> = vec![1; layout.node_starts[0].len()];
        for l in 0..bl {
            let mut below = vec![0u64; layout.node_starts[l + 1].len()];
            let next = StartRanks::new(&layout.node_starts[l + 1]);
            for (&s, &m) in layout.node_starts[l].iter().zip(&mult) {
                let s = s as usize;
                let n = (words[s] & HEADER_MASK_BITS).count_ones() as usize;
                for &ptr in &words[s + 1..s + 1 + n] {
                    let i = next.rank(ptr);
                    below[i] = below[i].saturating_add(m);
                }
            }
            mult = below;
        }
        layout.node_starts[bl]
            .iter()
            .zip(&mult)
            .map(|(&s, &m)| {
                let b = Brick::from_words(words[s as usize], words[s as usize + 1]);
                m.saturating_mul(u64::from(b.voxel_count()))
            })
            .fold(0u64, u64::saturating_add)
    }

    /// Decodes the buffer back into levels. Every `WordBuffer` was checked when it was made
    /// (encoded, or [`from_words`](Self::from_words)), so only the layout walk runs again.
    pub fn decode(&self) -> Result<NodeLevels, EncodingError> {
        if self.kind == StructureKind::Tdag {
            // Its references carry symmetries that plain levels cannot hold.
            return Err(EncodingError::WrongKind { expected: StructureKind::Dag, found: self.kind });
        }
        let layout = self.layout();
        let bl = self.depth.brick_level() as usize;
        let words = &self.words;
        let mut interior = Vec::with_capacity(bl);
        for l in 0..bl {
            // The next level's starts are sorted (validate lays levels out in order), so a child's
            // id is the rank of its word index among them.
            let next = StartRanks::new(&layout.node_starts[l + 1]);
            let id_of = |ptr: u32| NodeId(next.rank(ptr) as u32);
            let mut starts = vec![0u32];
            let mut kids = Vec::new();
            let mut masks = Vec::new();
            for &s in &layout.node_starts[l] {
                let mask = ChildMask(words[s as usize] as u8);
                masks.push(mask);
                for r in 0..mask.count() as usize {
                    kids.push(id_of(words[s as usize + 1 + r]));
                }
                starts.push(kids.len() as u32);
            }
            interior.push(InteriorLevel::from_raw(masks, starts, kids));
        }
        let bricks = layout.node_starts[bl]
            .iter()
            .map(|&s| Brick::from_words(words[s as usize], words[s as usize + 1]))
            .collect();
        Ok(NodeLevels::from_parts(self.depth, interior, bricks))
    }

    /// Decodes an SVO buffer ([`EncodingError::WrongKind`] for a DAG buffer).
    pub fn decode_svo(&self) -> Result<Svo, EncodingError> {
        self.expect_kind(StructureKind::Svo)?;
        Ok(Svo::from_levels(self.decode()?))
    }

    /// Decodes a DAG buffer ([`EncodingError::WrongKind`] for an SVO buffer).
    pub fn decode_dag(&self) -> Result<Dag, EncodingError> {
        self.expect_kind(StructureKind::Dag)?;
        Ok(Dag::from_levels(self.decode()?))
    }

    fn expect_kind(&self, expected: StructureKind) -> Result<(), EncodingError> {
        if self.kind == expected { Ok(()) } else { Err(EncodingError::WrongKind { expected, found: self.kind }) }
    }
}

fn check_distinct(words: &[u32], starts: &[u32], level: u32, interior: bool) -> Result<(), EncodingError> {
    let mut seen: FxHashMap<&[u32], u32> = FxHashMap::with_capacity_and_hasher(starts.len(), Default::default());
    for &s in starts {
        let s_us = s as usize;
        let size = if interior { 1 + words[s_us].count_ones() as usize } else { 2 };
        if let Some(&first) = seen.get(&words[s_us..s_us + size]) {
            return Err(EncodingError::DuplicateDagNode { first, second: s, level });
        }
        seen.insert(&words[s_us..s_us + size], s);
    }
    Ok(())
}

/// The voxels of a word buffer as ascending Morton codes, from [`WordBuffer::voxels`].
#[derive(Clone, Debug)]
pub struct Voxels<'a> {
    words: &'a [u32],
    /// Whether the buffer is a TDAG (compact layout, references carrying symmetries).
    symmetric: bool,
    brick_level: u32,
    /// Interior nodes being visited, innermost last.
    stack: Vec<Visit>,
    /// The brick being read out: its path prefix and the real bits not yet yielded.
    brick: (u64, u64),
}

/// An interior node being visited by [`Voxels`].
#[derive(Clone, Copy, Debug)]
struct Visit {
    /// Word index (a TDAG: bit position of the node's references).
    node: u32,
    /// Stored child mask.
    mask: u8,
    /// A TDAG node's reference width.
    width: u32,
    level: u32,
    /// Path from the root.
    prefix: u64,
    /// Real slots not yet visited.
    pending: u8,
    /// The symmetry that makes the real node of the stored one.
    acc: Symmetry,
}

impl<'a> Voxels<'a> {
    /// Every voxel of `buffer`.
    fn of(buffer: &'a WordBuffer) -> Self {
        let words = &buffer.words[..];
        let bl = buffer.depth.brick_level();
        if buffer.kind != StructureKind::Tdag {
            return Self::below(words, 0, bl, 0, 0);
        }
        let mut v = Voxels { words, symmetric: true, brick_level: bl, stack: Vec::with_capacity(24), brick: (0, 0) };
        if bl == 0 {
            let b = tdag_brick(0, 0) as usize;
            v.brick = (0, Brick::from_words(words[b], words[b + 1]).0);
        } else {
            let [node, mask, width] = tdag_root(words);
            let mask = mask as u8;
            v.stack.push(Visit { node, mask, width, level: 0, prefix: 0, pending: mask, acc: Symmetry::IDENTITY });
        }
        v
    }

    /// The voxels below node `node` at `level` of an SVO or DAG, whose path from the root is
    /// `prefix`.
    fn below(words: &'a [u32], level: u32, brick_level: u32, node: u32, prefix: u64) -> Self {
        let mut v = Voxels { words, symmetric: false, brick_level, stack: Vec::with_capacity(24), brick: (0, 0) };
        if level == brick_level {
            v.brick = (prefix, Brick::from_words(words[node as usize], words[node as usize + 1]).0);
        } else {
            let mask = (words[node as usize] & HEADER_MASK_BITS) as u8;
            v.stack.push(Visit { node, mask, width: 0, level, prefix, pending: mask, acc: Symmetry::IDENTITY });
        }
        v
    }
}

impl Iterator for Voxels<'_> {
    type Item = u64;

    fn next(&mut self) -> Option<u64> {
        loop {
            let (prefix, bits) = &mut self.brick;
            if *bits != 0 {
                let bit = bits.trailing_zeros();
                *bits &= *bits - 1;
                return Some(*prefix << 6 | u64::from(bit));
            }
            let top = self.stack.last_mut()?;
            let at = *top;
            if at.pending == 0 {
                self.stack.pop();
                continue;
            }
            let real = at.pending.trailing_zeros() as u8;
            top.pending &= at.pending - 1;
            let path = at.prefix << 3 | u64::from(real);
            let last = at.level + 1 == self.brick_level;
            let words = self.words;
            if !self.symmetric {
                let rank = (u32::from(at.mask) & ((1 << real) - 1)).count_ones();
                let c = words[(at.node + 1 + rank) as usize];
                if last {
                    self.brick = (path, Brick::from_words(words[c as usize], words[c as usize + 1]).0);
                } else {
                    let mask = (words[c as usize] & HEADER_MASK_BITS) as u8;
                    let v = Visit {
                        node: c,
                        mask,
                        width: 0,
                        level: at.level + 1,
                        prefix: path,
                        pending: mask,
                        acc: at.acc,
                    };
                    self.stack.push(v);
                }
                continue;
            }
            let slot = at.acc.inverse().slot(real);
            let rank = (u32::from(at.mask) & ((1 << slot) - 1)).count_ones();
            let v = tdag_child(words, at.width, at.node, rank);
            if last {
                // An oriented brick: stored as its parent sees it.
                let b = tdag_brick(self.brick_level, v) as usize;
                self.brick = (path, at.acc.brick(Brick::from_words(words[b], words[b + 1]).0));
            } else {
                let (child, acc) = (v >> TDAG_SYMMETRY_BITS, Symmetry::from_index((v & 63) as u8).then(at.acc));
                let [node, mask, width] = tdag_node(words, at.level + 1, child);
                let mask = mask as u8;
                let v = Visit { node, mask, width, level: at.level + 1, prefix: path, pending: acc.mask(mask), acc };
                self.stack.push(v);
            }
        }
    }
}

/// The rank of a node's first word among a level's sorted node starts, in constant time: a bit a
/// word of the level's span, set at each start, with its ranks ([`RankedBits`]; about a tenth of a
/// byte a word: a binary search a pointer was most of a large file's load).
struct StartRanks {
    base: u32,
    starts: crate::rank::RankedBits,
}

impl StartRanks {
    fn new(starts: &[u32]) -> StartRanks {
        let base = starts.first().copied().unwrap_or(0);
        let span = starts.last().map_or(0, |&l| (l - base) as usize + 1);
        StartRanks {
            base,
            starts: crate::rank::RankedBits::of_positions(starts.iter().map(|&s| (s - base) as usize), span),
        }
    }

    /// The rank of `start`, which must be one of the starts (a validated pointer).
    fn rank(&self, start: u32) -> usize {
        let o = (start - self.base) as usize;
        debug_assert!(self.starts.contains(o), "a validated pointer names a node start");
        self.starts.rank(o) as usize
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Depth, Reducer, VoxelSet};
    use proptest::prelude::*;

    /// The linear scan finds the same node starts as the validating walk, for SVOs and DAGs.
    fn same_layouts(depth: u32, codes: Vec<u64>) {
        let depth = Depth::new(depth).unwrap();
        let cells = depth.grid().pow(3);
        let codes: Vec<u64> = codes.into_iter().map(|c| c % cells).collect();
        let svo = Svo::build(&VoxelSet::from_unsorted(depth, codes).unwrap());
        for buffer in [WordBuffer::from_svo(&svo).unwrap(), WordBuffer::from_dag(&svo.reduce(Reducer::Hash)).unwrap()] {
            assert_eq!(buffer.trusted_layout().node_starts, buffer.walk(false).unwrap().node_starts);
        }
    }

    #[test]
    fn trusted_layout_of_empty_and_tiny_grids() {
        for depth in 2..=5 {
            same_layouts(depth, Vec::new());
            same_layouts(depth, vec![0]);
            same_layouts(depth, (0..64).collect());
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]
        #[test]
        fn trusted_layout_equals_the_walk(depth in 2u32..=8, codes in prop::collection::vec(any::<u64>(), 0..600)) {
            same_layouts(depth, codes);
        }
    }
}
