//! Level-by-level octrees: the [`Svo`] built from a voxel set and the minimal [`Dag`] it reduces to.
//!
//! Both are stored as [`NodeLevels`]: for each level `0..D−2` the interior nodes (a child mask and
//! the ids of the present children in the next level, in slot order), and at level `D − 2` the 4³
//! [`Brick`]s, which fold levels `D − 1` and `D` into one 64-bit mask. In the SVO every node has one
//! parent and the nodes of a level are in Morton order; in the DAG each distinct subtree is stored
//! once, in the order of its first occurrence in a depth-first walk. Because both reducers assign
//! ids in that same canonical order, their output is identical, node for node.

use crate::progress::Progress;
use crate::{Brick, ChildMask, Depth, Error, NoProgress, NodeId, Result, VoxelSet};
use rayon::prelude::*;
use rustc_hash::FxHashMap;

/// The interior nodes of one level above the bricks.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct InteriorLevel {
    masks: Vec<ChildMask>,
    /// `child_start[i]..child_start[i + 1]` is node `i`'s range in `children`.
    child_start: Vec<u32>,
    children: Vec<NodeId>,
}

impl InteriorLevel {
    pub(crate) fn new() -> Self {
        InteriorLevel { masks: Vec::new(), child_start: vec![0], children: Vec::new() }
    }

    /// Assembles a level from its arrays (`child_start` has one entry more than `masks`).
    pub(crate) fn from_raw(masks: Vec<ChildMask>, child_start: Vec<u32>, children: Vec<NodeId>) -> Self {
        debug_assert_eq!(child_start.len(), masks.len() + 1);
        InteriorLevel { masks, child_start, children }
    }

    pub(crate) fn push(&mut self, mask: ChildMask, children: &[NodeId]) {
        debug_assert_eq!(mask.count() as usize, children.len());
        self.masks.push(mask);
        self.children.extend_from_slice(children);
        self.child_start.push(self.children.len() as u32);
    }

    /// Number of nodes in the level.
    pub fn len(&self) -> usize {
        self.masks.len()
    }

    /// Whether the level has no node.
    pub fn is_empty(&self) -> bool {
        self.masks.is_empty()
    }

    /// The child mask of node `id`.
    pub fn mask(&self, id: NodeId) -> ChildMask {
        self.masks[id.index()]
    }

    /// The present children of node `id`, in slot order, as ids in the next level.
    pub fn children(&self, id: NodeId) -> &[NodeId] {
        let i = id.index();
        &self.children[self.child_start[i] as usize..self.child_start[i + 1] as usize]
    }

    /// Total number of child pointers in the level.
    pub fn pointer_count(&self) -> usize {
        self.children.len()
    }

    /// All child masks, one a node.
    pub fn masks(&self) -> &[ChildMask] {
        &self.masks
    }
}

/// An octree stored level by level; the common form of [`Svo`] and [`Dag`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct NodeLevels {
    depth: Depth,
    /// Levels `0..D−2`.
    interior: Vec<InteriorLevel>,
    /// Level `D − 2`.
    bricks: Vec<Brick>,
}

impl NodeLevels {
    /// Assembles levels; used by the decoder, which has checked the structure already.
    pub(crate) fn from_parts(depth: Depth, interior: Vec<InteriorLevel>, bricks: Vec<Brick>) -> Self {
        debug_assert_eq!(interior.len() as u32, depth.brick_level());
        NodeLevels { depth, interior, bricks }
    }

    /// The depth `D`.
    pub fn depth(&self) -> Depth {
        self.depth
    }

    /// The interior level `level` (`level < D − 2`).
    pub fn interior(&self, level: u32) -> &InteriorLevel {
        &self.interior[level as usize]
    }

    /// All interior levels, root first.
    pub fn interior_levels(&self) -> &[InteriorLevel] {
        &self.interior
    }

    /// The bricks (level `D − 2`).
    pub fn bricks(&self) -> &[Brick] {
        &self.bricks
    }

    /// Number of stored nodes at `level` for `level <= D − 2`.
    pub fn level_len(&self, level: u32) -> usize {
        if level < self.depth.brick_level() { self.interior[level as usize].len() } else { self.bricks.len() }
    }

    /// Whether the structure holds no voxel.
    pub fn is_empty(&self) -> bool {
        self.bricks.is_empty() || self.bricks.iter().all(|b| b.0 == 0)
    }

    /// For every stored node, how many times it occurs in the tree it stands for (the number of
    /// paths from the root to it): 1 everywhere in an SVO. Levels `0..=D−2`.
    pub fn multiplicities(&self) -> Vec<Vec<u64>> {
        let bl = self.depth.brick_level() as usize;
        let mut out: Vec<Vec<u64>> = (0..=bl).map(|l| vec![0u64; self.level_len(l as u32)]).collect();
        if let Some(root) = out[0].first_mut() {
            *root = 1;
        }
        for l in 0..bl {
            let (upper, lower) = out.split_at_mut(l + 1);
            let (parents, kids) = (&upper[l], &mut lower[0]);
            let level = &self.interior[l];
            for (i, &m) in parents.iter().enumerate() {
                for c in level.children(NodeId(i as u32)) {
                    kids[c.index()] = kids[c.index()].saturating_add(m);
                }
            }
        }
        out
    }
}

/// Groups sorted, distinct prefixes at one level into their parents one level up.
/// Returns the parents' prefixes, their child masks and each parent's first child index.
pub(crate) fn group_parents(prefixes: &[u64]) -> (Vec<u64>, Vec<ChildMask>, Vec<u32>) {
    let mut parents = Vec::with_capacity(prefixes.len() / 2 + 1);
    let mut masks = Vec::with_capacity(prefixes.len() / 2 + 1);
    let mut first = Vec::with_capacity(prefixes.len() / 2 + 1);
    for (i, &p) in prefixes.iter().enumerate() {
        let parent = p >> 3;
        let bit = 1u8 << (p & 7);
        if parents.last() == Some(&parent) {
            *masks.last_mut().expect("a parent was pushed") |= bit;
        } else {
            parents.push(parent);
            masks.push(bit);
            first.push(i as u32);
        }
    }
    (parents, masks.into_iter().map(ChildMask).collect(), first)
}

/// A sparse voxel octree: every non-empty node stored, levels in Morton order.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Svo(NodeLevels);

impl Svo {
    /// Builds the SVO of a voxel set, level by level from the bricks up.
    ///
    /// ```
    /// use svdag_core::{Depth, Svo, VoxelSet};
    /// let voxels = VoxelSet::from_unsorted(Depth::new(4)?, vec![0, 1, 64, 4095])?;
    /// let svo = Svo::build(&voxels);
    /// assert_eq!(svo.levels().level_len(0), 1);
    /// assert_eq!(svo.levels().bricks().len(), 3);
    /// # Ok::<(), svdag_core::Error>(())
    /// ```
    pub fn build(voxels: &VoxelSet) -> Svo {
        Self::build_cancellable(voxels, &NoProgress).unwrap_or_else(|_| unreachable!("NoProgress never cancels"))
    }

    /// [`Svo::build`], polling `progress` for cancellation every level and every 2^16 voxels.
    pub(crate) fn build_cancellable(voxels: &VoxelSet, progress: &dyn Progress) -> Result<Svo> {
        let depth = voxels.depth();
        let codes = voxels.codes();
        if codes.is_empty() {
            return Ok(Svo(empty_levels(depth)));
        }
        let (prefixes, bricks) = bricks_of_codes(codes, progress)?;
        Self::from_bricks(depth, prefixes, bricks, progress)
    }

    /// [`Svo::build_cancellable`] from the voxels' bricks in order, as the voxelizer hands them
    /// over (`(code >> 6, mask)`, in parts one after the other, none empty).
    pub(crate) fn from_brick_parts(depth: Depth, parts: &[Vec<(u64, u64)>], progress: &dyn Progress) -> Result<Svo> {
        let prefixes: Vec<u64> = parts.iter().flatten().map(|&(p, _)| p).collect();
        if prefixes.is_empty() {
            return Ok(Svo(empty_levels(depth)));
        }
        let bricks: Vec<Brick> = parts.iter().flatten().map(|&(_, m)| Brick(m)).collect();
        debug_assert!(prefixes.windows(2).all(|w| w[0] < w[1]) && bricks.iter().all(|b| b.0 != 0));
        Self::from_bricks(depth, prefixes, bricks, progress)
    }

    /// The levels above the bricks, grouped from the bricks' sorted prefixes.
    fn from_bricks(depth: Depth, prefixes: Vec<u64>, bricks: Vec<Brick>, progress: &dyn Progress) -> Result<Svo> {
        let bl = depth.brick_level();
        let mut interior = Vec::with_capacity(bl as usize);
        let mut below = prefixes;
        for _ in 0..bl {
            if progress.cancelled() {
                return Err(Error::Cancelled);
            }
            let (parents, masks, first) = group_parents(&below);
            let mut level =
                InteriorLevel { masks, child_start: first, children: (0..below.len() as u32).map(NodeId).collect() };
            level.child_start.push(below.len() as u32);
            interior.push(level);
            below = parents;
        }
        interior.reverse();
        Ok(Svo(NodeLevels { depth, interior, bricks }))
    }

    /// Wraps levels known to form a tree (each node one parent).
    pub(crate) fn from_levels(levels: NodeLevels) -> Svo {
        Svo(levels)
    }

    /// The levels.
    pub fn levels(&self) -> &NodeLevels {
        &self.0
    }

    /// The depth.
    pub fn depth(&self) -> Depth {
        self.0.depth
    }

    /// Reduces the SVO to the minimal DAG with the chosen algorithm.
    ///
    /// ```
    /// use svdag_core::{Depth, Reducer, Svo, VoxelSet};
    /// // Two identical 4³ bricks in an 8³ grid: the DAG stores the brick once.
    /// let voxels = VoxelSet::from_unsorted(Depth::new(3)?, vec![5, 64 + 5])?;
    /// let svo = Svo::build(&voxels);
    /// let dag = svo.reduce(Reducer::Hash);
    /// assert_eq!((svo.levels().bricks().len(), dag.levels().bricks().len()), (2, 1));
    /// assert_eq!(dag, svo.reduce(Reducer::Sort));
    /// # Ok::<(), svdag_core::Error>(())
    /// ```
    pub fn reduce(&self, reducer: Reducer) -> Dag {
        self.reduce_cancellable(reducer, &NoProgress).unwrap_or_else(|_| unreachable!("NoProgress never cancels"))
    }

    /// [`Svo::reduce`], polling `progress` for cancellation every level and every 2^16 nodes.
    pub(crate) fn reduce_cancellable(&self, reducer: Reducer, progress: &dyn Progress) -> Result<Dag> {
        Ok(Dag(reduce_levels(&self.0, reducer, progress)?))
    }
}

fn empty_levels(depth: Depth) -> NodeLevels {
    let bl = depth.brick_level();
    let mut interior: Vec<InteriorLevel> = (0..bl).map(|_| InteriorLevel::new()).collect();
    let bricks = if bl == 0 {
        vec![Brick(0)]
    } else {
        interior[0].push(ChildMask(0), &[]);
        Vec::new()
    };
    NodeLevels { depth, interior, bricks }
}

/// The unique minimal sparse voxel DAG: each distinct subtree stored once, in first-occurrence order.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Dag(NodeLevels);

impl Dag {
    /// The levels.
    pub fn levels(&self) -> &NodeLevels {
        &self.0
    }

    /// The depth.
    pub fn depth(&self) -> Depth {
        self.0.depth
    }

    /// Wraps levels known to be minimal and in canonical order.
    pub(crate) fn from_levels(levels: NodeLevels) -> Dag {
        Dag(levels)
    }

    /// The minimal DAG of any octree or DAG given as levels (merges whatever is still mergeable).
    pub fn reduce_levels(levels: &NodeLevels, reducer: Reducer) -> Dag {
        Dag(reduce_levels(levels, reducer, &NoProgress).unwrap_or_else(|_| unreachable!("NoProgress never cancels")))
    }
}

/// The algorithm that finds identical subtrees. Both give the same DAG, word for word.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Reducer {
    /// Per level, sort the nodes by content and group equal neighbours (the original SVDAG tool and
    /// Kämpe et al. 2013); parallel sort.
    Sort,
    /// Per level, hash the nodes into partitions small enough for the caches and look each up in
    /// its partition's table, the partitions on all cores.
    #[default]
    Hash,
}

impl std::str::FromStr for Reducer {
    type Err = crate::ParseError;
    fn from_str(s: &str) -> std::result::Result<Self, crate::ParseError> {
        match s {
            "sort" => Ok(Reducer::Sort),
            "hash" => Ok(Reducer::Hash),
            _ => Err(crate::ParseError::UnknownName { what: "reducer", found: s.into(), expected: "sort or hash" }),
        }
    }
}

/// Sorted codes grouped into their 4³ bricks: the bricks' prefixes (`code >> 6`) and masks (bit
/// `code & 63` set for each voxel), in order; polls `progress` for cancellation every 2^16 codes.
pub(crate) fn bricks_of_codes(codes: &[u64], progress: &dyn Progress) -> Result<(Vec<u64>, Vec<Brick>)> {
    let mut prefixes: Vec<u64> = Vec::with_capacity(codes.len() / 8 + 1);
    let mut bricks: Vec<Brick> = Vec::with_capacity(codes.len() / 8 + 1);
    for (i, &c) in codes.iter().enumerate() {
        if i & 0xffff == 0 && progress.cancelled() {
            return Err(Error::Cancelled);
        }
        let p = c >> 6;
        let bit = 1u64 << (c & 63);
        if prefixes.last() == Some(&p) {
            bricks.last_mut().expect("a brick was pushed").0 |= bit;
        } else {
            prefixes.push(p);
            bricks.push(Brick(bit));
        }
    }
    Ok((prefixes, bricks))
}

/// A node's identity within its level once its children are canonical: mask, then child ids.
pub(crate) type NodeKey = [u32; 9];

/// The key of a node with `mask` whose children have the canonical ids `children`, in slot order.
pub(crate) fn node_key(mask: ChildMask, children: impl IntoIterator<Item = u32>) -> NodeKey {
    let mut key = [0u32; 9];
    key[0] = u32::from(mask.0);
    for (k, c) in key[1..].iter_mut().zip(children) {
        *k = c;
    }
    key
}

/// Keys a partition of [`classes_by_hash`] holds on average: few enough that its table (40-byte
/// entries for interior nodes) stays in one core's L2 cache. One table for a whole level (16 MB
/// for the bunny's 898 K bricks at 2048³) missed the caches at almost every probe.
const PARTITION_KEYS: usize = 8192;

/// Canonical ids from content keys: `remap[i]` is the id of node `i`'s class (nodes with equal
/// `key_of`), where classes are numbered in the order of their first member. Returns `remap` and
/// the first member of each class.
///
/// The keys are hashed into partitions by a hash of their own (equal keys share one), in index
/// order; the partitions are deduplicated on all cores, each in a small hash table that tells
/// every key its class's first member; the classes are then numbered by their first members.
/// The result is the same for any partition and thread count.
pub(crate) fn classes_by_hash<K: std::hash::Hash + Eq + Copy + Send + Sync>(
    n: usize,
    key_of: impl Fn(usize) -> K + Sync,
    progress: &dyn Progress,
) -> Result<(Vec<u32>, Vec<u32>)> {
    use std::hash::BuildHasher;
    use std::sync::atomic::{AtomicU32, Ordering::Relaxed};
    let partitions = (n / PARTITION_KEYS).next_power_of_two().min(1024);
    let partition_of = |key: &K| {
        // A second mix of the table's hash, so that the top bits that pick a partition are not
        // the ones its table takes its tags from.
        let h = rustc_hash::FxBuildHasher.hash_one(key);
        let h = (h ^ (h >> 31)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        ((u128::from(h ^ (h >> 29)) * partitions as u128) >> 64) as usize
    };
    // Each chunk of nodes sorts its keys into the partitions, keeping their order.
    let chunk_len = n.div_ceil(rayon::current_num_threads() * 4).max(1 << 14);
    let chunks: Vec<Vec<Vec<(K, u32)>>> = (0..n.div_ceil(chunk_len))
        .into_par_iter()
        .map(|c| {
            if progress.cancelled() {
                return Err(Error::Cancelled);
            }
            let range = c * chunk_len..n.min((c + 1) * chunk_len);
            let expected = range.len() / partitions;
            let mut parts: Vec<Vec<(K, u32)>> =
                (0..partitions).map(|_| Vec::with_capacity(expected + expected / 4 + 4)).collect();
            for i in range {
                let key = key_of(i);
                parts[partition_of(&key)].push((key, i as u32));
            }
            Ok(parts)
        })
        .collect::<Result<_>>()?;
    // `first[i]`: the first member of node `i`'s class (each node is written by its partition).
    let first: Vec<AtomicU32> = (0..n).map(|_| AtomicU32::new(0)).collect();
    (0..partitions).into_par_iter().try_for_each(|p| {
        if progress.cancelled() {
            return Err(Error::Cancelled);
        }
        let len: usize = chunks.iter().map(|parts| parts[p].len()).sum();
        let mut table: FxHashMap<K, u32> = FxHashMap::with_capacity_and_hasher(len / 4 + 16, Default::default());
        for &(key, i) in chunks.iter().flat_map(|parts| &parts[p]) {
            first[i as usize].store(*table.entry(key).or_insert(i), Relaxed);
        }
        Ok(())
    })?;
    drop(chunks);
    Ok(number_classes(first.into_iter().map(AtomicU32::into_inner).collect()))
}

/// `remap` and the first members of the classes, from `first[i]`, the first member of node `i`'s
/// class: classes are numbered in the order of their first members.
fn number_classes(first: Vec<u32>) -> (Vec<u32>, Vec<u32>) {
    let firsts: Vec<u32> = (0..first.len() as u32).into_par_iter().filter(|&i| first[i as usize] == i).collect();
    let mut id_of_first = vec![0u32; first.len()];
    for (id, &f) in firsts.iter().enumerate() {
        id_of_first[f as usize] = id as u32;
    }
    let remap = first.par_iter().map(|&f| id_of_first[f as usize]).collect();
    (remap, firsts)
}

/// The same classes as [`classes_by_hash`], found by sorting `(key, index)` pairs.
fn classes_by_sort<K: Ord + Send + Copy>(mut pairs: Vec<(K, u32)>) -> (Vec<u32>, Vec<u32>) {
    let n = pairs.len();
    pairs.par_sort_unstable();
    // The first member of a class is the smallest index of its run of equal keys.
    let mut rep = vec![0u32; n];
    let mut start = 0;
    while start < n {
        let mut end = start + 1;
        while end < n && pairs[end].0 == pairs[start].0 {
            end += 1;
        }
        let first = pairs[start].1;
        for p in &pairs[start..end] {
            rep[p.1 as usize] = first;
        }
        start = end;
    }
    drop(pairs);
    number_classes(rep)
}

fn reduce_levels(levels: &NodeLevels, reducer: Reducer, progress: &dyn Progress) -> Result<NodeLevels> {
    let depth = levels.depth;
    let bricks = &levels.bricks;
    if progress.cancelled() {
        return Err(Error::Cancelled);
    }
    let (mut remap, firsts) = match reducer {
        Reducer::Hash => classes_by_hash(bricks.len(), |i| bricks[i], progress)?,
        Reducer::Sort => classes_by_sort(bricks.par_iter().enumerate().map(|(i, b)| (*b, i as u32)).collect()),
    };
    let dag_bricks: Vec<Brick> = firsts.iter().map(|&i| bricks[i as usize]).collect();
    let mut interior = Vec::with_capacity(levels.interior.len());
    for level in levels.interior.iter().rev() {
        if progress.cancelled() {
            return Err(Error::Cancelled);
        }
        let n = level.len();
        let key_of =
            |i: usize| node_key(level.masks[i], level.children(NodeId(i as u32)).iter().map(|c| remap[c.index()]));
        let (next_remap, firsts) = match reducer {
            Reducer::Hash => classes_by_hash(n, key_of, progress)?,
            Reducer::Sort => classes_by_sort((0..n).into_par_iter().map(|i| (key_of(i), i as u32)).collect()),
        };
        let mut out = InteriorLevel::new();
        let mut kids: Vec<NodeId> = Vec::with_capacity(8);
        for &i in &firsts {
            kids.clear();
            kids.extend(level.children(NodeId(i)).iter().map(|c| NodeId(remap[c.index()])));
            out.push(level.masks[i as usize], &kids);
        }
        interior.push(out);
        remap = next_remap;
    }
    interior.reverse();
    Ok(NodeLevels { depth, interior, bricks: dag_bricks })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The partitioned hash classes equal the sorted ones, with several partitions and chunks,
    /// few and many distinct keys, and with a cancelling progress.
    #[test]
    fn hash_classes_equal_sort_classes() {
        for (n, distinct) in [(0usize, 1u64), (1, 1), (1000, 7), (70_000, 50), (70_000, 60_000), (200_000, 1 << 40)] {
            let keys: Vec<u64> =
                (0..n as u64).map(|i| (i.wrapping_mul(0x9e37_79b9_7f4a_7c15) >> 7) % distinct).collect();
            let by_hash = classes_by_hash(n, |i| keys[i], &NoProgress).unwrap();
            let by_sort = classes_by_sort(keys.iter().enumerate().map(|(i, &k)| (k, i as u32)).collect());
            assert_eq!(by_hash, by_sort, "{n} keys, {distinct} distinct");
            if n > PARTITION_KEYS {
                assert!(by_hash.1.len() > 1);
            }
        }
        struct Cancelled;
        impl Progress for Cancelled {
            fn cancelled(&self) -> bool {
                true
            }
        }
        assert!(matches!(classes_by_hash(100, |i| i as u64, &Cancelled), Err(Error::Cancelled)));
    }
}
