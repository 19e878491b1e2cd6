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
use crate::tree::{Dag, InteriorLevel, NodeLevels, Svo};
use crate::{Brick, ChildMask, Depth, Error, NodeId, Octant, Result, StructureKind, VoxelSet};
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
    /// For each level `0..=D−2`, the word index of each node, ascending.
    pub node_starts: Vec<Vec<u32>>,
}

impl WordBuffer {
    /// Encodes an SVO.
    pub fn from_svo(svo: &Svo) -> Result<Self> {
        Self::encode(svo.levels(), StructureKind::Svo)
    }

    /// Encodes a DAG.
    pub fn from_dag(dag: &Dag) -> Result<Self> {
        Self::encode(dag.levels(), StructureKind::Dag)
    }

    fn encode(levels: &NodeLevels, kind: StructureKind) -> Result<Self> {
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
        let buffer = WordBuffer { depth, kind, words };
        buffer.validate()?;
        Ok(buffer)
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

    /// The level-by-level walk behind [`validate`](Self::validate); `kind_checks` adds the SVO's
    /// one-parent and the DAG's distinct-nodes checks, the costly part, which a buffer that was
    /// checked when it was made does not need again.
    fn walk(&self, kind_checks: bool) -> Result<Layout, EncodingError> {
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
    pub fn expand(&self) -> VoxelSet {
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
                    next.push((words[node as usize + 1 + rank], prefix << 3 | u64::from(slot.0)));
                }
            }
            frontier = next;
        }
        let parts: Vec<Vec<u64>> = frontier
            .par_iter()
            .map(|&(node, prefix)| {
                let mut out = Vec::new();
                let mut stack = vec![(node, split, prefix)];
                while let Some((node, level, prefix)) = stack.pop() {
                    if level == bl {
                        let b = Brick::from_words(words[node as usize], words[node as usize + 1]);
                        let mut m = b.0;
                        while m != 0 {
                            let bit = m.trailing_zeros();
                            out.push(prefix << 6 | u64::from(bit));
                            m &= m - 1;
                        }
                    } else {
                        let mask = ChildMask(words[node as usize] as u8);
                        // Pushed in reverse so that slots pop in ascending (Morton) order.
                        for slot in (0..8u8).rev().map(Octant).filter(|&s| mask.has(s)) {
                            let child = words[node as usize + 1 + mask.rank(slot) as usize];
                            stack.push((child, level + 1, prefix << 3 | u64::from(slot.0)));
                        }
                    }
                }
                out
            })
            .collect();
        let codes: Vec<u64> = parts.concat();
        VoxelSet::from_sorted(self.depth, codes).expect("a valid buffer expands to sorted codes")
    }

    /// Decodes the buffer back into levels. Every `WordBuffer` was checked when it was made
    /// (encoded, or [`from_words`](Self::from_words)), so only the layout walk runs again.
    pub fn decode(&self) -> Result<NodeLevels, EncodingError> {
        let layout = self.walk(false)?;
        let bl = self.depth.brick_level() as usize;
        let words = &self.words;
        let mut interior = Vec::with_capacity(bl);
        for l in 0..bl {
            let next = &layout.node_starts[l + 1];
            // `next` is sorted (validate lays levels out in order), so a child's id is the rank of
            // its word index there.
            let id_of = |ptr: u32| NodeId(next.binary_search(&ptr).expect("validated pointer") as u32);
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

    /// Decodes an SVO buffer.
    pub fn decode_svo(&self) -> Result<Svo, EncodingError> {
        assert_eq!(self.kind, StructureKind::Svo, "decode_svo on a DAG buffer");
        Ok(Svo::from_levels(self.decode()?))
    }

    /// Decodes a DAG buffer.
    pub fn decode_dag(&self) -> Result<Dag, EncodingError> {
        assert_eq!(self.kind, StructureKind::Dag, "decode_dag on an SVO buffer");
        Ok(Dag::from_levels(self.decode()?))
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
