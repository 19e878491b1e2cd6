//! Transform-aware merging (issue 10, first part): the minimal DAG reduced further by merging
//! nodes that are equal up to a symmetry of the cube.
//!
//! - Levels are processed bottom-up, as in [`crate::Svo::reduce`]. Every node of the DAG is
//!   brought to its **canonical form**: the smallest key (child mask, then `(child id, child
//!   symmetry)` in slot order) among its images under the symmetries of the group; bricks the
//!   smallest 64-bit mask. Nodes with the same canonical form are stored once.
//! - A **reference** is `(id, symmetry)`: the real node is the symmetry applied to the stored one.
//!   Applying symmetry `T` to a node moves child slot `s` to `T.slot(s)` and turns child reference
//!   `(c, t)` into `(c, t.then(T))`.
//! - The root is stored as it is (its symmetry is the identity), so a word buffer needs no root
//!   symmetry; only the references below it carry one.
//! - A node equal to an image of itself (its **stabilizer** holds more than the identity: most
//!   bricks of a few voxels, symmetric shapes) is made of its stored form by several symmetries;
//!   a reference always carries the smallest, so that equal nodes have equal keys and the TDAG is
//!   minimal under the group (the word buffer's checker tests it, level by level).
//! - The result is lossless: [`TdagLevels::expand_codes`] (a slow reference walk) gives the voxels
//!   back, tested on random sets and real models against the DAG's expansion.

use crate::symmetry::{Symmetry, SymmetryGroup};
use crate::tree::NodeLevels;
use crate::{Dag, Depth, NodeId};
use rayon::prelude::*;
use rustc_hash::FxHashMap;

/// The transform-aware DAG of a minimal DAG: merged under all 48 symmetries of the cube (measured to
/// pay at every level; see BENCHMARKS.md, issue 10).
///
/// ```
/// use svdag_core::{Depth, Reducer, Svo, Tdag, VoxelSet, WordBuffer};
/// // Voxel (1, 0, 0) and its mirror image (6, 0, 0) in an 8³ grid: two bricks in the DAG, one here.
/// let voxels = VoxelSet::from_unsorted(Depth::new(3)?, vec![1, 72])?;
/// let dag = Svo::build(&voxels).reduce(Reducer::Hash);
/// let tdag = Tdag::from_dag(&dag);
/// assert_eq!((dag.levels().bricks().len(), tdag.brick_count()), (2, 1));
/// assert_eq!(WordBuffer::from_tdag(&tdag)?.expand(), voxels);
/// # Ok::<(), svdag_core::Error>(())
/// ```
#[derive(Clone, Debug)]
pub struct Tdag(pub(crate) TdagLevels);

impl Tdag {
    /// Merges the nodes of `dag` that are equal up to a symmetry of the cube.
    pub fn from_dag(dag: &Dag) -> Tdag {
        Tdag(reduce(dag.levels(), SymmetryGroup::Full))
    }

    /// The depth.
    pub fn depth(&self) -> Depth {
        self.0.depth
    }

    /// Stored nodes at each level `0..=D−2` (bricks last).
    pub fn level_counts(&self) -> Vec<u64> {
        self.0.level_counts()
    }

    /// Stored bricks.
    pub fn brick_count(&self) -> usize {
        self.0.bricks.len()
    }

    /// Bytes of its word buffer ([`WordBuffer::from_tdag`](crate::WordBuffer::from_tdag)); for a
    /// TDAG past the layout's limits, the bytes it would take.
    pub fn bytes(&self) -> u64 {
        4 * crate::tdag_layout::plan(&self.0).words()
    }

    /// Distinct 2³ voxel masks up to symmetry (the TDAG's level `D − 1`, counted like the DAG's).
    pub fn distinct_octants(&self) -> u64 {
        let members: Vec<Symmetry> = SymmetryGroup::Full.members().collect();
        let mut seen = [false; 256];
        for b in &self.0.bricks {
            for k in 0..8 {
                let m = (b >> (8 * k)) as u8;
                if m != 0 {
                    seen[usize::from(members.iter().map(|t| t.mask(m)).min().expect("48 members"))] = true;
                }
            }
        }
        seen.iter().filter(|&&x| x).count() as u64
    }
}

/// A reference to a stored node: its id in the next level and the symmetry that makes the real
/// child of it.
pub(crate) type Ref = (u32, Symmetry);

/// One stored interior node: the child mask and the references of the present children, in slot
/// order.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) struct TNode {
    pub(crate) mask: u8,
    pub(crate) children: Vec<Ref>,
}

/// A transform-aware DAG, level by level.
#[derive(Clone, Debug)]
pub(crate) struct TdagLevels {
    pub(crate) depth: Depth,
    #[allow(dead_code)] // which group merged it, for the measurements
    pub(crate) group: SymmetryGroup,
    /// Levels `0..D−2`.
    pub(crate) interior: Vec<Vec<TNode>>,
    /// Level `D − 2`, canonical masks.
    pub(crate) bricks: Vec<u64>,
}

/// A node's key: its mask, then each child's `(id, symmetry)` in slot order, as one bit string
/// read from the most significant bit of word 0 on (8 bits of mask, then 38 bits a child: 32 of
/// id, 6 of symmetry; unused children 0), so that comparing keys compares those tuples in that
/// order, for every `u32` id.
type Key = [u64; 5];

/// Bits of one child in a [`Key`].
const KEY_CHILD_BITS: u32 = 38;

/// The key of a node with `mask` whose children, in slot order, have the fields `children`
/// (`id << 6 | symmetry`).
fn key(mask: u8, children: &[u64]) -> Key {
    let mut k = [0u64; 5];
    put_field(&mut k, 0, 8, u64::from(mask));
    for (i, &child) in children.iter().enumerate() {
        put_field(&mut k, 8 + i as u32 * KEY_CHILD_BITS, KEY_CHILD_BITS, child);
    }
    k
}

/// Child `i`'s stored node and symmetry in `k`.
fn key_child(k: &Key, i: usize) -> (u32, Symmetry) {
    let v = field(k, 8 + i as u32 * KEY_CHILD_BITS, KEY_CHILD_BITS);
    ((v >> 6) as u32, Symmetry::from_index((v & 63) as u8))
}

/// Writes the `bits`-bit `value` at bit `at` of `k` (bit 0: word 0's most significant).
fn put_field(k: &mut Key, at: u32, bits: u32, value: u64) {
    let (word, offset) = ((at / 64) as usize, at % 64);
    let end = offset + bits;
    if end <= 64 {
        k[word] |= value << (64 - end);
    } else {
        k[word] |= value >> (end - 64);
        k[word + 1] |= value << (128 - end);
    }
}

/// The `bits`-bit field at bit `at` of `k`.
fn field(k: &Key, at: u32, bits: u32) -> u64 {
    let (word, offset) = ((at / 64) as usize, at % 64);
    let end = offset + bits;
    let mask = (1u64 << bits) - 1;
    if end <= 64 { k[word] >> (64 - end) & mask } else { (k[word] << (end - 64) | k[word + 1] >> (128 - end)) & mask }
}

/// Nodes canonicalised at once: bounds the memory of a level's candidates.
const CHUNK: usize = 1 << 20;

/// A set of symmetries, bit `i` for symmetry `i`.
type SymSet = u64;

/// A child as the merge reads it: its slot, the stored node and symmetry of its reference, and
/// that node's stabilizer.
type Kid = (u8, u32, Symmetry, SymSet);

/// The symmetries of `set`.
fn members_of(set: SymSet) -> impl Iterator<Item = Symmetry> {
    // Set bit by set bit: most sets hold one symmetry.
    std::iter::successors((set != 0).then_some(set), |&rest| {
        let rest = rest & (rest - 1);
        (rest != 0).then_some(rest)
    })
    .map(|rest| Symmetry::from_index(rest.trailing_zeros() as u8))
}

/// The normal form of a reference `(c, s)` to a stored node whose **stabilizer** (the symmetries
/// that map it onto itself) is `stab`: every `g then s`, `g` in `stab`, makes the same real node,
/// and the smallest is the one stored, so that equal nodes have equal keys.
fn normalize(stab: SymSet, s: Symmetry) -> Symmetry {
    if stab == 1 {
        return s; // only the identity: the usual case
    }
    members_of(stab).map(|g| g.then(s)).min().expect("a stabilizer holds the identity")
}

/// The stabilizer of a stored node, from `hits`, the symmetries that map one of its real
/// occurrences `n` onto it, and `t0` one of them: `t0⁻¹ then t` for each `t`.
fn stabilizer(hits: SymSet, t0: Symmetry) -> SymSet {
    members_of(hits).fold(0, |set, t| set | 1 << t0.inverse().then(t).index())
}

/// The reference to a real node: the stored node `id` and the smallest symmetry that makes the
/// real node of it (`t⁻¹` for every `t` among `hits`, those that map the real node onto it).
fn reference(id: u32, hits: SymSet) -> Ref {
    (id, members_of(hits).map(Symmetry::inverse).min().expect("a node has its canonical form"))
}

/// The stored node a key describes.
fn node_of_key(k: &Key) -> TNode {
    let mask = field(k, 0, 8) as u8;
    TNode { mask, children: (0..mask.count_ones() as usize).map(|i| key_child(k, i)).collect() }
}

/// A node's smallest image under `group`: its [`Key`], the first symmetry of `group` that gives
/// it and the set of all that do. `kids` are its children (slot order); `candidates` is scratch.
///
/// The mask leads the key, so only the symmetries that give the smallest mask can give the
/// smallest key; the key then compares child by child, so the smallest is found position by
/// position among the candidates still tied (most nodes leave one after the first child), and
/// those tied to the end are the symmetries that give it.
fn smallest_image(
    mask: u8,
    kids: &[Kid],
    group: &[Symmetry],
    candidates: &mut Vec<(Symmetry, [u8; 8])>,
) -> (Key, Symmetry, SymSet) {
    let least = group.iter().map(|t| t.mask(mask)).min().expect("a group is not empty");
    // Each candidate's children in the order of their new slots: `order[p]` is the kid at
    // position `p` of its key.
    candidates.clear();
    for &t in group.iter().filter(|t| t.mask(mask) == least) {
        let mut order = [0u8; 8];
        for (j, &(slot, ..)) in kids.iter().enumerate() {
            let rank = (u32::from(least) & ((1u32 << t.slot(slot)) - 1)).count_ones();
            order[rank as usize] = j as u8;
        }
        candidates.push((t, order));
    }
    let mut alive = candidates.len();
    let mut fields = [0u64; 8];
    let mut values = [0u64; 48];
    for (p, field) in fields.iter_mut().enumerate().take(kids.len()) {
        let mut least_value = u64::MAX;
        for (value, &(t, order)) in values.iter_mut().zip(&candidates[..alive]) {
            let (_, cid, ct, stab) = kids[order[p] as usize];
            *value = u64::from(cid) << 6 | u64::from(normalize(stab, ct.then(t)).index());
            least_value = least_value.min(*value);
        }
        // The tied candidates stay, in the group's order.
        let mut kept = 0;
        for c in 0..alive {
            if values[c] == least_value {
                candidates[kept] = candidates[c];
                kept += 1;
            }
        }
        alive = kept;
        *field = least_value;
    }
    let hits = candidates[..alive].iter().fold(0, |set, &(t, _)| set | 1 << t.index());
    (key(least, &fields[..kids.len()]), candidates[0].0, hits)
}

/// Reduces the minimal DAG `dag` under `group`.
pub(crate) fn reduce(dag: &NodeLevels, group: SymmetryGroup) -> TdagLevels {
    reduce_in_chunks(dag, group, CHUNK)
}

/// [`reduce`], canonicalising `chunk` nodes of a level at once (the same TDAG for every `chunk`).
fn reduce_in_chunks(dag: &NodeLevels, group: SymmetryGroup, chunk_len: usize) -> TdagLevels {
    let members: Vec<Symmetry> = group.members().collect();
    let identity = [Symmetry::IDENTITY];
    let bl = dag.depth().brick_level() as usize;
    // Bricks: the smallest image, with every symmetry that gives it (the root stays as it is).
    let brick_members: &[Symmetry] = if bl == 0 { &identity } else { &members };
    let canonical: Vec<(u64, Symmetry, SymSet)> = dag
        .bricks()
        .par_iter()
        .map(|b| {
            // Each image once (eight table look-ups each), then the least and who gives it.
            let mut images = [0u64; 48];
            for (image, t) in images.iter_mut().zip(brick_members) {
                *image = t.brick(b.0);
            }
            let images = &images[..brick_members.len()];
            let least = *images.iter().min().expect("a group is not empty");
            let hits: SymSet =
                images.iter().enumerate().filter(|&(_, &m)| m == least).fold(0, |set, (i, _)| set | 1 << i);
            (least, Symmetry::from_index(hits.trailing_zeros() as u8), hits)
        })
        .collect();
    let mut brick_ids: FxHashMap<u64, u32> = FxHashMap::default();
    let mut bricks = Vec::new();
    // The stabilizer of each stored node of the level below.
    let mut stabs: Vec<SymSet> = Vec::new();
    let mut below: Vec<Ref> = canonical
        .into_iter()
        .map(|(c, t0, hits)| {
            let next = bricks.len() as u32;
            let id = *brick_ids.entry(c).or_insert(next);
            if id == next {
                bricks.push(c);
                stabs.push(stabilizer(hits, t0));
            }
            reference(id, hits)
        })
        .collect();
    let mut interior = Vec::with_capacity(bl);
    for (l, level) in dag.interior_levels().iter().enumerate().rev() {
        let group_here: &[Symmetry] = if l == 0 { &identity } else { &members };
        // Each node's smallest image and the symmetries that give it, on all cores, a chunk at a
        // time; then ids in node order.
        let mut ids: FxHashMap<Key, u32> = FxHashMap::default();
        let mut stored: Vec<TNode> = Vec::new();
        let mut stored_stabs: Vec<SymSet> = Vec::new();
        let mut refs: Vec<Ref> = Vec::with_capacity(level.len());
        for chunk in (0..level.len()).step_by(chunk_len) {
            let best: Vec<(Key, Symmetry, SymSet)> = (chunk..(chunk + chunk_len).min(level.len()))
                .into_par_iter()
                .map_init(
                    || (Vec::with_capacity(8), Vec::with_capacity(48)),
                    |(kids, candidates): &mut (Vec<Kid>, Vec<(Symmetry, [u8; 8])>), i| {
                        let id = NodeId(i as u32);
                        let mask = level.mask(id);
                        // The children's references and stabilizers, read once for all candidates.
                        kids.clear();
                        for (slot, c) in mask.slots().zip(level.children(id)) {
                            let (cid, ct) = below[c.index()];
                            kids.push((slot.index(), cid, ct, stabs[cid as usize]));
                        }
                        smallest_image(mask.0, kids, group_here, candidates)
                    },
                )
                .collect();
            // Equal keys by the partitioned hash of the DAG's reducer (on all cores, classes in
            // the order of their first member). A level of several chunks also keeps a table of
            // its chunks' distinct keys, which gives each class its level-wide id.
            let (local, firsts) = crate::tree::classes_by_hash(best.len(), |i| best[i].0, &crate::NoProgress)
                .unwrap_or_else(|_| unreachable!("NoProgress never cancels"));
            // The classes first met in this chunk, and each class's id in the level.
            let (new_firsts, level_ids): (Vec<u32>, Vec<u32>) = if level.len() <= chunk_len {
                let ids = (0..firsts.len() as u32).collect();
                (firsts, ids)
            } else {
                let mut new_firsts = Vec::new();
                let level_ids = firsts
                    .iter()
                    .map(|&f| {
                        let next = (stored.len() + new_firsts.len()) as u32;
                        let id = *ids.entry(best[f as usize].0).or_insert(next);
                        if id == next {
                            new_firsts.push(f);
                        }
                        id
                    })
                    .collect();
                (new_firsts, level_ids)
            };
            let first_of = |f: &u32| &best[*f as usize];
            stored.par_extend(new_firsts.par_iter().map(|f| node_of_key(&first_of(f).0)));
            stored_stabs.par_extend(new_firsts.par_iter().map(|f| stabilizer(first_of(f).2, first_of(f).1)));
            refs.par_extend(
                local.par_iter().zip(&best).map(|(&c, &(_, _, hits))| reference(level_ids[c as usize], hits)),
            );
        }
        below = refs;
        stabs = stored_stabs;
        interior.push(stored);
    }
    interior.reverse();
    debug_assert!(below.first().is_none_or(|&(_, t)| t == Symmetry::IDENTITY), "the root is stored as it is");
    TdagLevels { depth: dag.depth(), group, interior, bricks }
}

impl TdagLevels {
    /// Stored nodes per level `0..=D−2`.
    pub(crate) fn level_counts(&self) -> Vec<u64> {
        self.interior.iter().map(|l| l.len() as u64).chain([self.bricks.len() as u64]).collect()
    }

    #[cfg_attr(not(test), allow(dead_code))]
    /// Bytes of the brick encoding with each pointer word also holding its symmetry (as a DAG of
    /// the same nodes would take): the size before the compact layout, for the measurements.
    pub(crate) fn plain_bytes(&self) -> u64 {
        let interior: u64 = self.interior.iter().flatten().map(|n| 1 + n.children.len() as u64).sum();
        4 * (interior + 2 * self.bricks.len() as u64)
    }

    #[cfg_attr(not(test), allow(dead_code))]
    /// The voxels, by a slow reference walk that applies every symmetry on the way down.
    pub(crate) fn expand_codes(&self) -> Vec<u64> {
        let bl = self.depth.brick_level() as usize;
        let mut out = Vec::new();
        if bl == 0 {
            emit(self.bricks.first().copied().unwrap_or(0), 0, &mut out);
        } else if !self.interior[0].is_empty() {
            let mut stack: Vec<(usize, u32, Symmetry, u64)> = vec![(0, 0, Symmetry::IDENTITY, 0)];
            while let Some((level, id, acc, prefix)) = stack.pop() {
                let node = &self.interior[level][id as usize];
                let slots = (0..8u8).filter(|s| node.mask >> s & 1 == 1);
                for (s, &(c, t)) in slots.zip(&node.children) {
                    let real = acc.slot(s);
                    let child = t.then(acc);
                    let path = prefix << 3 | u64::from(real);
                    if level + 1 == bl {
                        emit(child.brick(self.bricks[c as usize]), path, &mut out);
                    } else {
                        stack.push((level + 1, c, child, path));
                    }
                }
            }
        }
        out.sort_unstable();
        out
    }
}

#[cfg_attr(not(test), allow(dead_code))]
fn emit(mask: u64, prefix: u64, out: &mut Vec<u64>) {
    let mut m = mask;
    while m != 0 {
        out.push(prefix << 6 | u64::from(m.trailing_zeros()));
        m &= m - 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The smallest image found child by child equals the one found by making every candidate's
    /// whole key and keeping the least (the merge as first written), ties and all: random
    /// children with repeated ids, symmetric stabilizers and every mask, under both groups.
    #[test]
    fn smallest_image_equals_the_least_of_all_keys() {
        let mut next = crate::test_support::xorshift(0x9e37_79b9_7f4a_7c15);
        let full: Vec<Symmetry> = SymmetryGroup::Full.members().collect();
        let mirrors: Vec<Symmetry> = SymmetryGroup::Mirrors.members().collect();
        let stabs = [1u64, stabilizer(0b11, Symmetry::IDENTITY), stabilizer(u64::MAX >> 16, Symmetry::IDENTITY)];
        let mut scratch = Vec::new();
        for round in 0..20_000 {
            let mask = (next() as u8).max(1);
            let ids = 1 + next() % 3; // few ids: ties between candidates are common
            let kids: Vec<Kid> = (0..8u8)
                .filter(|s| mask >> s & 1 == 1)
                .map(|slot| {
                    let r = next();
                    let t =
                        if r >> 8 & 1 == 0 { Symmetry::IDENTITY } else { Symmetry::from_index((r >> 16) as u8 % 48) };
                    (slot, (r % ids) as u32, t, stabs[(r >> 32) as usize % stabs.len()])
                })
                .collect();
            let group = if round % 4 == 0 { &mirrors } else { &full };
            let least = group.iter().map(|t| t.mask(mask)).min().unwrap();
            let mut best: Option<(Key, Symmetry, SymSet)> = None;
            for &t in group.iter().filter(|t| t.mask(mask) == least) {
                let mut children: Vec<(u8, u64)> = kids
                    .iter()
                    .map(|&(slot, cid, ct, stab)| {
                        (t.slot(slot), u64::from(cid) << 6 | u64::from(normalize(stab, ct.then(t)).index()))
                    })
                    .collect();
                children.sort_unstable_by_key(|&(s, _)| s);
                let fields: Vec<u64> = children.iter().map(|&(_, f)| f).collect();
                let k = key(least, &fields);
                match &mut best {
                    Some(b) if k == b.0 => b.2 |= 1 << t.index(),
                    Some(b) if k > b.0 => {}
                    _ => best = Some((k, t, 1 << t.index())),
                }
            }
            assert_eq!(smallest_image(mask, &kids, group, &mut scratch), best.unwrap(), "mask {mask:#010b}");
        }
    }

    #[test]
    fn keys_order_as_their_tuples_and_hold_every_id() {
        let mut next = crate::test_support::xorshift(0x2545_f491_4f6c_dd1d);
        let ids = [0u32, 1, (1 << 26) - 1, 1 << 26, 1 << 31, u32::MAX];
        let mut keyed = Vec::new();
        for _ in 0..2000 {
            let mask = (next() as u8).max(1);
            let children: Vec<(u8, Ref)> = (0..mask.count_ones() as u8)
                .map(|slot| {
                    let r = next();
                    let id = if r & 1 == 0 { ids[(r >> 1) as usize % ids.len()] } else { (r >> 8) as u32 };
                    (slot, (id, Symmetry::from_index(((r >> 40) % 48) as u8)))
                })
                .collect();
            let fields: Vec<u64> =
                children.iter().map(|&(_, (id, t))| u64::from(id) << 6 | u64::from(t.index())).collect();
            let k = key(mask, &fields);
            assert_eq!(field(&k, 0, 8) as u8, mask);
            for (i, &(_, (id, t))) in children.iter().enumerate() {
                assert_eq!(key_child(&k, i), (id, t));
            }
            let tuple: Vec<(u32, u8)> = children.iter().map(|&(_, (id, t))| (id, t.index())).collect();
            keyed.push((k, (mask, tuple)));
        }
        for pair in keyed.windows(2) {
            let (a, b) = (&pair[0], &pair[1]);
            // Tuples compare child by child; a missing child counts as (0, 0), as in the key.
            let pad = |t: &(u8, Vec<(u32, u8)>)| {
                let mut v = t.1.clone();
                v.resize(8, (0, 0));
                (t.0, v)
            };
            assert_eq!(a.0.cmp(&b.0), pad(&a.1).cmp(&pad(&b.1)));
        }
    }
    use crate::{GridFrame, Mesh, NoProgress, Reducer, Svo, VoxelSet, voxelize};

    fn check(voxels: &VoxelSet, label: &str) -> Vec<(SymmetryGroup, u64, u64)> {
        let dag = Svo::build(voxels).reduce(Reducer::Hash);
        let mut out = Vec::new();
        let mut last = u64::MAX;
        for group in [SymmetryGroup::Identity, SymmetryGroup::Mirrors, SymmetryGroup::Full] {
            let t = reduce(dag.levels(), group);
            assert_eq!(t.expand_codes(), voxels.codes(), "{label} {group:?}: lossless");
            let nodes: u64 = t.level_counts().iter().sum();
            if group == SymmetryGroup::Identity {
                let dag_nodes: u64 = (0..=voxels.depth().brick_level()).map(|l| dag.levels().level_len(l) as u64).sum();
                assert_eq!(nodes, dag_nodes, "{label}: the identity group is the DAG");
            }
            assert!(nodes <= last, "{label}: a larger group never stores more nodes");
            last = nodes;
            out.push((group, nodes, t.plain_bytes()));
        }
        out
    }

    #[test]
    fn merging_under_symmetries_is_lossless_and_never_larger() {
        let mut x = 12345u64;
        for d in [2u32, 3, 5, 7] {
            let depth = Depth::new(d).unwrap();
            for n in [1usize, 5, 300] {
                let codes = (0..n)
                    .map(|_| {
                        x = x.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
                        (x >> 20) % depth.cell_count()
                    })
                    .collect();
                check(&VoxelSet::from_unsorted(depth, codes).unwrap(), &format!("random d{d} n{n}"));
            }
        }
        // A lopsided shape in the left half of the grid and its mirror image in the right half:
        // the halves merge under the mirrors, not as they are.
        let depth = Depth::new(4).unwrap();
        let shape = [[1, 2, 3], [2, 2, 3], [2, 5, 1], [6, 0, 7], [0, 9, 12], [5, 14, 2]];
        let codes: Vec<u64> = shape
            .iter()
            .flat_map(|&[x, y, z]| [crate::morton::encode(x, y, z), crate::morton::encode(15 - x, y, z)])
            .collect();
        let counts = check(&VoxelSet::from_unsorted(depth, codes).unwrap(), "mirrored line");
        assert!(counts[1].1 < counts[0].1, "{counts:?}");
    }

    /// The voxels of stored node `id` at `level`, in its stored orientation, as coordinates in
    /// its cube, sorted.
    fn subtree(t: &TdagLevels, level: usize, id: u32) -> Vec<[u32; 3]> {
        let bl = t.depth.brick_level() as usize;
        let mut out = Vec::new();
        if level == bl {
            let b = t.bricks[id as usize];
            for bit in 0..64u32 {
                if b >> bit & 1 == 1 {
                    let (hi, lo) = (bit >> 3, bit & 7);
                    out.push([0, 1, 2].map(|a| (hi >> a & 1) * 2 + (lo >> a & 1)));
                }
            }
        } else {
            let half = 1u32 << (t.depth.get() as usize - level - 1);
            let node = &t.interior[level][id as usize];
            let slots = (0..8u8).filter(|s| node.mask >> s & 1 == 1);
            for (slot, &(c, sym)) in slots.zip(&node.children) {
                for p in subtree(t, level + 1, c) {
                    let q = sym.apply(p, half);
                    out.push([0, 1, 2].map(|a| q[a] + (u32::from(slot) >> a & 1) * half));
                }
            }
        }
        out.sort_unstable();
        out
    }

    #[test]
    fn no_two_stored_nodes_are_images_of_each_other() {
        // Small grids, so that every subtree can be expanded: the TDAG is minimal under the 48
        // symmetries (the references' normal form lets self-symmetric children merge too).
        let mut x = 777u64;
        for (d, n) in [(4u32, 40usize), (5, 300), (6, 900)] {
            let depth = Depth::new(d).unwrap();
            let codes = (0..n)
                .map(|_| {
                    x = x.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
                    (x >> 20) % depth.cell_count()
                })
                .collect();
            let voxels = VoxelSet::from_unsorted(depth, codes).unwrap();
            let t = reduce(Svo::build(&voxels).reduce(Reducer::Hash).levels(), SymmetryGroup::Full);
            for level in 1..=depth.brick_level() as usize {
                let count = t.interior.get(level).map_or(t.bricks.len(), Vec::len);
                let side = 1u32 << (d as usize - level);
                let sets: Vec<Vec<[u32; 3]>> = (0..count as u32).map(|i| subtree(&t, level, i)).collect();
                let index: FxHashMap<&Vec<[u32; 3]>, usize> = sets.iter().enumerate().map(|(i, v)| (v, i)).collect();
                assert_eq!(index.len(), count, "d{d} level {level}: two stored nodes hold the same voxels");
                for (i, set) in sets.iter().enumerate() {
                    for g in SymmetryGroup::Full.members() {
                        let mut image: Vec<[u32; 3]> = set.iter().map(|&p| g.apply(p, side)).collect();
                        image.sort_unstable();
                        if let Some(&j) = index.get(&image) {
                            assert_eq!(i, j, "d{d} level {level}: node {j} is node {i} under {g:?}");
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn bunny_shrinks_under_symmetries() {
        let mesh = Mesh::load(concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/fixtures/models/bunny.obj")).unwrap();
        let depth = Depth::new(8).unwrap();
        let voxels = voxelize(&mesh, &GridFrame::enclosing(&mesh.bounds()), depth, &NoProgress).unwrap();
        for (group, nodes, bytes) in check(&voxels, "bunny 256³") {
            println!("bunny 256³ {group:?}: {nodes} nodes, {bytes} bytes");
        }
        // Levels canonicalised a few nodes at a time share their table of keys: the same TDAG.
        let dag = Svo::build(&voxels).reduce(Reducer::Hash);
        let whole = reduce(dag.levels(), SymmetryGroup::Full);
        for chunk_len in [1, 7, 1000] {
            let chunked = reduce_in_chunks(dag.levels(), SymmetryGroup::Full, chunk_len);
            assert_eq!((&chunked.interior, &chunked.bricks), (&whole.interior, &whole.bricks), "chunks of {chunk_len}");
        }
    }

    /// Node counts and plain bytes of each group for the bunny (and the shared dragon when present)
    /// at 2048³: `cargo test -p svdag-core --release --lib tdag::tests::measure -- --ignored --nocapture`.
    #[test]
    #[ignore = "a measurement, minutes in a debug build"]
    fn measure() {
        let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");
        for (name, path) in [
            ("bunny", format!("{root}/tests/fixtures/models/bunny.obj")),
            ("dragon", format!("{root}/../shared/models/dragon.obj")),
        ] {
            let Ok(mesh) = Mesh::load(&path) else {
                println!("{name}: skipped ({path} absent)");
                continue;
            };
            for d in [11u32, 12] {
                let depth = Depth::new(d).unwrap();
                let frame = GridFrame::enclosing(&mesh.bounds());
                let voxels = voxelize(&mesh, &frame, depth, &NoProgress).unwrap();
                let dag = Svo::build(&voxels).reduce(Reducer::Hash);
                for group in [SymmetryGroup::Identity, SymmetryGroup::Mirrors, SymmetryGroup::Full] {
                    let start = web_time::Instant::now();
                    let t = reduce(dag.levels(), group);
                    let merged = start.elapsed().as_secs_f64();
                    let nodes: u64 = t.level_counts().iter().sum();
                    let plan = crate::tdag_layout::plan(&t);
                    let planned = start.elapsed().as_secs_f64() - merged;
                    let compact = (4 * plan.words(), plan.check_fits().is_ok());
                    println!(
                        "{name} {}³ {group:?}: {nodes} nodes (per level {:?}), {} plain bytes, {compact:?} compact, merge {merged:.2} s, plan {planned:.3} s",
                        depth.grid(),
                        t.level_counts(),
                        t.plain_bytes(),
                    );
                    if group == SymmetryGroup::Full {
                        let start = web_time::Instant::now();
                        let words = crate::tdag_layout::write(&t, &plan);
                        let written = start.elapsed().as_secs_f64();
                        println!("  {}; write {written:.3} s ({} words)", plan.describe(), words.len());
                    }
                }
            }
        }
    }
}
