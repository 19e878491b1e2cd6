//! The TDAG's compact word buffer (issue 10): the encoder from [`TdagLevels`] and the checker of
//! raw words. The kernel reads it through `shaders/tdag.wgsl` (twin: `trace/tdag.rs`).
//!
//! Terms (the full layout is in `docs/formats.md`):
//! - a **class** is the set of a level's nodes that share one child mask. A level's nodes are
//!   stored class by class (masks ascending), so all nodes of a class have the same size and a node
//!   needs no pointer: it is found from its **code**, its class in the level's low class bits and
//!   its index within the class above them, at bit `32 start(c) + index · popcount(mask(c)) · w`.
//!   Canonical masks under the 48 symmetries fall into at most 22 classes; a level has room for
//!   [`TDAG_MAX_CLASSES`]. (A first version numbered nodes level-wide and found the class by a
//!   binary search: 5 dependent reads a descent made the kernel 2.5 × slower on lavapipe.)
//! - a **reference** is a `w`-bit field, `w` fixed per level: the child's code shifted left by
//!   [`TDAG_SYMMETRY_BITS`] or'ed with its symmetry; from the last interior level, the index of an
//!   **oriented brick**: the bricks are stored in each orientation their parents use (each
//!   distinct 64-bit mask once), so the reference needs no symmetry and the traversal composes
//!   none at the most frequent descent. Measured against a table of distinct (brick, symmetry)
//!   pairs and canonical bricks, it costs 1–2 % of the bytes (BENCHMARKS.md, issue 10).
//! - a node's **ordinal** is its position in the level, class by class: what the checker and the
//!   counts number nodes by.

use crate::error::{EncodingError, TdagProblem};
use crate::tdag::TdagLevels;
use crate::trace::kernel::{tdag_child, tdag_node};
use crate::{Depth, Error, Layout};
use rustc_hash::{FxHashMap, FxHashSet};

/// Words before the level descriptors: the brick count, the number of interior levels `D − 2`
/// and a reserved zero word.
pub const TDAG_DIRECTORY_WORDS: u32 = 3;
/// Mask classes a level's descriptor has room for.
pub const TDAG_MAX_CLASSES: u32 = 32;
/// Words of one class record in a descriptor: first word, form (child mask in bits 0–7, the
/// level's reference width in bits 8–15, the next level's class bits in bits 16–18), node count.
pub const TDAG_CLASS_WORDS: u32 = 3;
/// Words of one interior level's descriptor.
pub const TDAG_LEVEL_WORDS: u32 = DESC_CLASSES + TDAG_CLASS_WORDS * TDAG_MAX_CLASSES;
/// Bits of a symmetry in a child reference (`0..48`).
pub const TDAG_SYMMETRY_BITS: u32 = 6;
/// Most words a TDAG holds: every bit position must fit 32 bits.
pub const TDAG_MAX_WORDS: u64 = 1 << 27;
/// Most nodes a TDAG level holds: a child's code and symmetry must fit 32 bits.
pub const TDAG_MAX_LEVEL_NODES: u64 = 1 << (32 - TDAG_SYMMETRY_BITS);

// Offsets inside a level descriptor.
/// The info word: reference width (bits 0–7), class count (bits 16–23), class bits of a code
/// (bits 24–28).
pub const DESC_INFO: u32 = 0;
/// Nodes of the level.
pub const DESC_NODES: u32 = 1;
/// The class records: first word, form, node count (zero past the last class).
pub const DESC_CLASSES: u32 = 2;
/// Bits of the info word that carry a field.
const INFO_FIELDS: u32 = 0xff | 0xff << 16 | 31 << 24;

/// Bits that tell `n` values apart (0 for one value).
fn bits_for(n: u64) -> u32 {
    if n <= 1 { 0 } else { 64 - (n - 1).leading_zeros() }
}

/// How a level's nodes are coded: its class bits and the width of a code.
fn code_bits(class_counts: impl Iterator<Item = u64> + Clone) -> (u32, u32) {
    let class_bits = bits_for(class_counts.clone().count() as u64);
    (class_bits, bits_for(class_counts.max().unwrap_or(0)) + class_bits)
}

/// The reference width of level `l` of `levels` interior levels: below the last, a code of the
/// next level (`next_code_bits`) and a symmetry; from the last, an oriented brick's index.
fn ref_bits(l: usize, levels: usize, next_code_bits: u32, bricks: u64) -> u32 {
    if l + 1 < levels { next_code_bits + TDAG_SYMMETRY_BITS } else { bits_for(bricks).max(1) }
}

/// What one interior level becomes.
struct LevelPlan {
    /// Stored node ids in their new order (class by class).
    order: Vec<u32>,
    /// Each class: mask, first ordinal, node count.
    classes: Vec<(u8, u32, u32)>,
    class_bits: u32,
    /// Reference width.
    ref_bits: u32,
}

/// The whole layout before any word is written.
pub(crate) struct Plan {
    levels: Vec<LevelPlan>,
    /// The code of every stored id, per interior level.
    codes: Vec<Vec<u32>>,
    /// The oriented bricks, and the index of each (canonical brick, symmetry) the last interior
    /// level references.
    bricks: Vec<u64>,
    brick_index: FxHashMap<(u32, u8), u32>,
    total_words: u64,
    /// Whether it fits the layout's limits (words, nodes a level, classes a level).
    fits: bool,
}

impl Plan {
    /// Words of the encoded buffer (what it would take, where it does not fit).
    pub(crate) fn words(&self) -> u64 {
        self.total_words
    }

    /// [`Error::TooLargeForTdag`] unless the layout's limits hold.
    pub(crate) fn check_fits(&self) -> Result<(), Error> {
        if self.fits { Ok(()) } else { Err(Error::TooLargeForTdag { words: self.total_words }) }
    }

    #[cfg(test)]
    /// Per level: classes and reference width; the oriented bricks.
    pub(crate) fn describe(&self) -> String {
        let parts: Vec<String> = self
            .levels
            .iter()
            .enumerate()
            .map(|(l, lp)| format!("l{l}: {} classes, {} bits", lp.classes.len(), lp.ref_bits))
            .collect();
        format!("{}; {} oriented bricks", parts.join("; "), self.bricks.len())
    }

    /// The value a reference to `(child, symmetry)` from level `l` holds.
    fn value(&self, l: usize, &(child, s): &(u32, crate::symmetry::Symmetry)) -> u32 {
        match self.codes.get(l + 1) {
            Some(codes) => codes[child as usize] << TDAG_SYMMETRY_BITS | u32::from(s.index()),
            None => self.brick_index[&(child, s.index())],
        }
    }
}

/// Lays `t` out: classes, codes and reference widths per level, the oriented bricks.
pub(crate) fn plan(t: &TdagLevels) -> Plan {
    let bl = t.interior.len();
    let mut fits = true;
    let mut levels = Vec::with_capacity(bl);
    let mut codes = Vec::with_capacity(bl);
    let mut code_widths = Vec::with_capacity(bl);
    for level in &t.interior {
        fits &= level.len() as u64 <= TDAG_MAX_LEVEL_NODES;
        let mut order: Vec<u32> = (0..level.len() as u32).collect();
        order.sort_by_key(|&i| level[i as usize].mask); // stable: first occurrence within a class
        let mut classes: Vec<(u8, u32, u32)> = Vec::new();
        for (new, &old) in order.iter().enumerate() {
            let m = level[old as usize].mask;
            match classes.last_mut() {
                Some(last) if last.0 == m => last.2 += 1,
                _ => classes.push((m, new as u32, 1)),
            }
        }
        // Canonical masks fall into 22 classes; only a level merged under a smaller group (the
        // measurements) could hold more.
        fits &= classes.len() as u32 <= TDAG_MAX_CLASSES;
        let (class_bits, width) = code_bits(classes.iter().map(|c| u64::from(c.2)));
        fits &= width <= 32 - TDAG_SYMMETRY_BITS;
        let mut code = vec![0u32; order.len()];
        for (c, &(_, first, count)) in classes.iter().enumerate() {
            for local in 0..count {
                code[order[(first + local) as usize] as usize] = local << class_bits | c as u32;
            }
        }
        codes.push(code);
        code_widths.push(width);
        levels.push(LevelPlan { order, classes, class_bits, ref_bits: 0 });
    }
    // The oriented bricks, in the order the last interior level first references them.
    let mut bricks = Vec::new();
    let mut brick_index: FxHashMap<(u32, u8), u32> = FxHashMap::default();
    if let (Some(last), Some(lp)) = (t.interior.last(), levels.last()) {
        let mut by_mask: FxHashMap<u64, u32> = FxHashMap::default();
        for &old in &lp.order {
            for &(b, s) in &last[old as usize].children {
                brick_index.entry((b, s.index())).or_insert_with(|| {
                    let mask = s.brick(t.bricks[b as usize]);
                    *by_mask.entry(mask).or_insert_with(|| {
                        bricks.push(mask);
                        bricks.len() as u32 - 1
                    })
                });
            }
        }
    } else {
        bricks = t.bricks.clone(); // depth 2: the root is the brick, as it is
    }
    fits &= bricks.len() as u64 <= TDAG_MAX_LEVEL_NODES;
    let mut total = u64::from(TDAG_DIRECTORY_WORDS) + u64::from(TDAG_LEVEL_WORDS) * bl as u64 + 2 * bricks.len() as u64;
    for (l, lp) in levels.iter_mut().enumerate() {
        lp.ref_bits = ref_bits(l, bl, code_widths.get(l + 1).copied().unwrap_or(0), bricks.len() as u64);
        total += lp
            .classes
            .iter()
            .map(|&(m, _, n)| (u64::from(n) * u64::from(m.count_ones()) * u64::from(lp.ref_bits)).div_ceil(32))
            .sum::<u64>();
    }
    fits &= total <= TDAG_MAX_WORDS;
    Plan { levels, codes, bricks, brick_index, total_words: total, fits }
}

/// Appends bit fields to words, least significant bit first.
struct BitWriter<'a> {
    words: &'a mut Vec<u32>,
    /// Bits used in the last word (0 = start a new one).
    used: u32,
}

impl BitWriter<'_> {
    fn push(&mut self, value: u32, w: u32) {
        debug_assert!(w == 32 || value >> w == 0);
        if self.used == 0 {
            self.words.push(0);
        }
        let last = self.words.len() - 1;
        self.words[last] |= value << self.used;
        if self.used + w > 32 {
            self.words.push(value >> (32 - self.used));
        }
        self.used = (self.used + w) % 32;
    }
}

/// Encodes `t` by `plan`, which must fit ([`Plan::check_fits`]).
pub(crate) fn write(t: &TdagLevels, plan: &Plan) -> Vec<u32> {
    debug_assert!(plan.fits);
    let bl = t.interior.len();
    let mut words = vec![0u32; (TDAG_DIRECTORY_WORDS + TDAG_LEVEL_WORDS * bl as u32) as usize];
    words.reserve(plan.total_words as usize - words.len());
    words[0] = plan.bricks.len() as u32;
    words[1] = bl as u32;
    for &b in &plan.bricks {
        words.extend([b as u32, (b >> 32) as u32]);
    }
    for (l, lp) in plan.levels.iter().enumerate() {
        let d = (TDAG_DIRECTORY_WORDS + TDAG_LEVEL_WORDS * l as u32) as usize;
        let level = &t.interior[l];
        words[d + DESC_INFO as usize] = lp.ref_bits | (lp.classes.len() as u32) << 16 | lp.class_bits << 24;
        let next_class_bits = plan.levels.get(l + 1).map_or(0, |n| n.class_bits);
        words[d + DESC_NODES as usize] = level.len() as u32;
        for (c, &(mask, first, count)) in lp.classes.iter().enumerate() {
            let record = d + (DESC_CLASSES + TDAG_CLASS_WORDS * c as u32) as usize;
            words[record] = words.len() as u32;
            words[record + 1] = u32::from(mask) | lp.ref_bits << 8 | next_class_bits << 16;
            words[record + 2] = count;
            let mut bw = BitWriter { words: &mut words, used: 0 };
            for &old in &lp.order[first as usize..(first + count) as usize] {
                for r in &level[old as usize].children {
                    bw.push(plan.value(l, r), lp.ref_bits);
                }
            }
        }
    }
    debug_assert_eq!(words.len() as u64, plan.total_words);
    words
}

/// One interior level of a buffer, as its descriptor says.
struct LevelView {
    w: u32,
    class_bits: u32,
    /// mask, node count, first word
    classes: Vec<(u8, u32, u32)>,
}

impl LevelView {
    /// The ordinal of each class's first node.
    fn firsts(&self) -> Vec<u32> {
        self.classes.iter().scan(0u32, |acc, c| Some(std::mem::replace(acc, *acc + c.1))).collect()
    }

    /// The nodes of the level.
    fn len(&self) -> u64 {
        self.classes.iter().map(|c| u64::from(c.1)).sum()
    }

    /// The ordinal of the node with code `code`, if there is one.
    fn ordinal(&self, firsts: &[u32], code: u32) -> Option<u32> {
        let class = code & ((1u32 << self.class_bits) - 1);
        let local = code >> self.class_bits;
        let (_, count, _) = *self.classes.get(class as usize)?;
        (local < count).then(|| firsts[class as usize] + local)
    }

    /// The codes of the level's nodes, in ordinal order.
    fn codes(&self) -> impl Iterator<Item = u32> + '_ {
        self.classes
            .iter()
            .enumerate()
            .flat_map(move |(c, &(_, count, _))| (0..count).map(move |i| i << self.class_bits | c as u32))
    }
}

/// The descriptors of a buffer whose directory [`check`] passed.
fn views(words: &[u32], bl: u32) -> Vec<LevelView> {
    (0..bl)
        .map(|l| {
            let d = (TDAG_DIRECTORY_WORDS + TDAG_LEVEL_WORDS * l) as usize;
            let info = words[d];
            let classes = (0..(info >> 16) & 0xff)
                .map(|c| {
                    let r = d + (DESC_CLASSES + TDAG_CLASS_WORDS * c) as usize;
                    ((words[r + 1] & 0xff) as u8, words[r + 2], words[r])
                })
                .collect();
            LevelView { w: info & 0xff, class_bits: (info >> 24) & 31, classes }
        })
        .collect()
}

/// Checks raw words as a TDAG of `depth`: the directory and every descriptor in range, the bricks
/// and the class regions tiling the buffer in order, the reference widths the ones the levels
/// need, every reference leading to a node of the next level (with a symmetry among the 48) or to
/// a brick, every node and brick referenced, padding bits zero, no empty node but an empty root,
/// and with `distinct` no level holding two identical nodes or bricks. Returns where the nodes
/// start, in ordinal order (interior levels: bit positions; the bricks: word indices).
pub(crate) fn check(words: &[u32], depth: Depth, distinct: bool) -> Result<Layout, EncodingError> {
    let bl = depth.brick_level();
    let len = words.len() as u64;
    let bad = |level: u32, problem: TdagProblem| EncodingError::BadTdag { level, problem };
    if len > TDAG_MAX_WORDS {
        return Err(bad(0, TdagProblem::TooManyWords { words: len }));
    }
    let dir_end = u64::from(TDAG_DIRECTORY_WORDS) + u64::from(TDAG_LEVEL_WORDS) * u64::from(bl);
    if len < dir_end {
        return Err(bad(0, TdagProblem::Directory { len, needed: dir_end }));
    }
    if words[1] != bl {
        return Err(bad(0, TdagProblem::LevelCount { found: words[1], expected: bl }));
    }
    if words[2] != 0 {
        return Err(bad(0, TdagProblem::ReservedBits { info: words[2] }));
    }
    let brick_count = u64::from(words[0]);
    if bl == 0 && brick_count != 1 {
        return Err(bad(0, TdagProblem::NodeCount { found: brick_count, expected: 1 }));
    }
    let mut cursor = dir_end + 2 * brick_count;
    if cursor > len {
        return Err(bad(bl, TdagProblem::Truncated { needed: cursor, len }));
    }
    // The descriptors, and the tiling of the buffer they describe.
    for l in 0..bl {
        let d = (TDAG_DIRECTORY_WORDS + TDAG_LEVEL_WORDS * l) as usize;
        let desc = &words[d..d + TDAG_LEVEL_WORDS as usize];
        let info = desc[DESC_INFO as usize];
        let (w, class_count) = (info & 0xff, (info >> 16) & 0xff);
        if info & !INFO_FIELDS != 0 {
            return Err(bad(l, TdagProblem::ReservedBits { info }));
        }
        let nodes = desc[DESC_NODES as usize];
        // The class bits of the next level's codes, which each class record repeats.
        let next_class_bits = if l + 1 < bl {
            let next = (TDAG_DIRECTORY_WORDS + TDAG_LEVEL_WORDS * (l + 1)) as usize;
            (words[next] >> 24) & 31
        } else {
            0
        };
        if l == 0 && nodes != 1 {
            return Err(bad(l, TdagProblem::NodeCount { found: u64::from(nodes), expected: 1 }));
        }
        if class_count > TDAG_MAX_CLASSES || (nodes == 0) != (class_count == 0) {
            return Err(bad(l, TdagProblem::ClassCount { classes: class_count, nodes }));
        }
        let mut total = 0u64;
        let mut last_mask: Option<u32> = None;
        for c in 0..TDAG_MAX_CLASSES {
            let r = (DESC_CLASSES + TDAG_CLASS_WORDS * c) as usize;
            let (start, mask, count) = (desc[r], desc[r + 1], desc[r + 2]);
            if c >= class_count {
                if (start, mask, count) != (0, 0, 0) {
                    return Err(bad(l, TdagProblem::UnusedClass { class: c }));
                }
                continue;
            }
            let (form, mask) = (mask, mask & 0xff);
            let ascending = last_mask.is_none_or(|m| m < mask);
            if count == 0 || form >> 8 != w | next_class_bits << 8 || !ascending || (mask == 0 && l != 0) {
                return Err(bad(l, TdagProblem::Class { class: c }));
            }
            if u64::from(start) != cursor {
                return Err(bad(l, TdagProblem::Misplaced { what: "class", expected: cursor, found: start }));
            }
            last_mask = Some(mask);
            total += u64::from(count);
            cursor += (u64::from(count) * u64::from(mask.count_ones()) * u64::from(w)).div_ceil(32);
            if cursor > len {
                return Err(bad(l, TdagProblem::Truncated { needed: cursor, len }));
            }
        }
        if total != u64::from(nodes) {
            return Err(bad(l, TdagProblem::NodeCount { found: total, expected: u64::from(nodes) }));
        }
        let counts = (0..class_count).map(|c| u64::from(desc[(DESC_CLASSES + TDAG_CLASS_WORDS * c + 2) as usize]));
        let (expected_bits, code_width) = code_bits(counts);
        if (info >> 24) & 31 != expected_bits || code_width > 32 - TDAG_SYMMETRY_BITS {
            return Err(bad(l, TdagProblem::ClassCount { classes: class_count, nodes }));
        }
    }
    if cursor < len {
        return Err(EncodingError::TrailingWords { extra: (len - cursor) as usize });
    }
    // The widths, then every reference.
    let levels = views(words, bl);
    let firsts: Vec<Vec<u32>> = levels.iter().map(LevelView::firsts).collect();
    let mut node_starts: Vec<Vec<u32>> = Vec::with_capacity(bl as usize + 1);
    for l in 0..bl as usize {
        let lv = &levels[l];
        let next = levels.get(l + 1);
        let next_code_bits = next.map_or(0, |n| code_bits(n.classes.iter().map(|c| u64::from(c.1))).1);
        let needed = ref_bits(l, bl as usize, next_code_bits, brick_count);
        if lv.w != needed {
            return Err(bad(l as u32, TdagProblem::RefBits { found: lv.w, expected: needed }));
        }
        // The ordinal of the node (or the brick) a reference leads to, if any.
        let target = |v: u32| match next {
            Some(n) => n.ordinal(&firsts[l + 1], v >> TDAG_SYMMETRY_BITS).filter(|_| v & 63 < 48),
            None => (u64::from(v) < brick_count).then_some(v),
        };
        let below = next.map_or(brick_count, LevelView::len);
        let mut referenced = vec![false; below as usize];
        let mut seen: FxHashSet<(u32, Vec<u32>)> = FxHashSet::default();
        let mut starts = Vec::with_capacity(lv.len() as usize);
        for (ordinal, code) in lv.codes().enumerate() {
            let [pos, mask, info] = tdag_node(words, l as u32, code, lv.class_bits);
            starts.push(pos);
            let refs: Vec<u32> = (0..mask.count_ones()).map(|r| tdag_child(words, info, pos, r)).collect();
            for (r, &v) in refs.iter().enumerate() {
                let Some(child) = target(v) else {
                    return Err(bad(
                        l as u32,
                        TdagProblem::Reference { node: ordinal as u32, rank: r as u32, value: v },
                    ));
                };
                referenced[child as usize] = true;
            }
            if distinct && !seen.insert((mask, refs)) {
                return Err(bad(l as u32, TdagProblem::DuplicateNode { node: ordinal as u32 }));
            }
        }
        // The bits after each class's last reference, to the end of its last word.
        for &(mask, count, start) in &lv.classes {
            let used = u64::from(count) * u64::from(mask.count_ones()) * u64::from(lv.w);
            if used % 32 != 0 && words[start as usize + (used / 32) as usize] >> (used % 32) != 0 {
                return Err(bad(l as u32, TdagProblem::Padding));
            }
        }
        if let Some(node) = referenced.iter().position(|&r| !r) {
            return Err(bad(l as u32 + 1, TdagProblem::Unreferenced { node: node as u32 }));
        }
        node_starts.push(starts);
    }
    let brick_start = dir_end as u32;
    let brick_words = &words[brick_start as usize..(dir_end + 2 * brick_count) as usize];
    let mut seen: FxHashSet<u64> = FxHashSet::default();
    for (i, b) in brick_words.chunks_exact(2).enumerate() {
        let mask = u64::from(b[0]) | u64::from(b[1]) << 32;
        if mask == 0 && bl != 0 {
            return Err(EncodingError::EmptyNode { node: brick_start + 2 * i as u32, level: bl });
        }
        if distinct && !seen.insert(mask) {
            return Err(bad(bl, TdagProblem::DuplicateNode { node: i as u32 }));
        }
    }
    node_starts.push((0..brick_count as u32).map(|i| brick_start + 2 * i).collect());
    Ok(Layout { node_starts })
}

/// The voxels of a buffer that [`check`] passed, counted through the number of paths to each
/// stored node (the symmetries do not change counts).
pub(crate) fn voxel_count(words: &[u32], depth: Depth) -> u64 {
    let bl = depth.brick_level();
    let levels = views(words, bl);
    let firsts: Vec<Vec<u32>> = levels.iter().map(LevelView::firsts).collect();
    let mut mult: Vec<u64> = vec![1];
    for (l, lv) in levels.iter().enumerate() {
        let next = levels.get(l + 1);
        let mut below = vec![0u64; next.map_or(words[0] as usize, |n| n.len() as usize)];
        for (code, &m) in lv.codes().zip(&mult) {
            let [pos, mask, info] = tdag_node(words, l as u32, code, lv.class_bits);
            for r in 0..mask.count_ones() {
                let v = tdag_child(words, info, pos, r);
                let i = next.map_or(Some(v), |n| n.ordinal(&firsts[l + 1], v >> TDAG_SYMMETRY_BITS));
                let i = i.expect("a checked buffer") as usize;
                below[i] = below[i].saturating_add(m);
            }
        }
        mult = below;
    }
    let start = (TDAG_DIRECTORY_WORDS + TDAG_LEVEL_WORDS * bl) as usize;
    words[start..start + 2 * words[0] as usize]
        .chunks_exact(2)
        .zip(&mult)
        .map(|(b, &m)| m.saturating_mul(u64::from(b[0].count_ones() + b[1].count_ones())))
        .fold(0u64, u64::saturating_add)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trace::kernel::read_bits;
    use crate::{Reducer, Svo, Tdag, VoxelSet, WordBuffer};

    #[test]
    fn bit_fields_read_back_at_every_width_and_offset() {
        let mut x = 99u64;
        let mut fields = Vec::new();
        let mut words = Vec::new();
        let mut w = BitWriter { words: &mut words, used: 0 };
        let mut pos = 0u32;
        for width in (1..=32u32).chain((1..=32).rev()).cycle().take(700) {
            x = x.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1442695040888963407);
            let v = (x >> 32) as u32 & (u32::MAX >> (32 - width));
            w.push(v, width);
            fields.push((pos, width, v));
            pos += width;
        }
        for (pos, width, v) in fields {
            assert_eq!(read_bits(&words, pos, width), v, "{width} bits at {pos}");
        }
    }

    fn sample() -> (Depth, Vec<u32>) {
        let mut x = 5u64;
        let depth = Depth::new(6).unwrap();
        let codes = (0..400)
            .map(|_| {
                x = x.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
                (x >> 20) % depth.cell_count()
            })
            .collect();
        let voxels = VoxelSet::from_unsorted(depth, codes).unwrap();
        let tdag = Tdag::from_dag(&Svo::build(&voxels).reduce(Reducer::Hash));
        (depth, WordBuffer::from_tdag(&tdag).unwrap().into_words())
    }

    fn problem(depth: Depth, words: &[u32]) -> TdagProblem {
        match check(words, depth, true) {
            Err(EncodingError::BadTdag { problem, .. }) => problem,
            other => panic!("expected a TDAG problem, got {other:?}"),
        }
    }

    #[test]
    fn the_checker_names_each_broken_part() {
        let (depth, words) = sample();
        check(&words, depth, true).unwrap();
        let d1 = (TDAG_DIRECTORY_WORDS + TDAG_LEVEL_WORDS) as usize;
        let root_refs = words[(TDAG_DIRECTORY_WORDS + DESC_CLASSES) as usize] as usize;
        let reserved = 2;
        let edit = |f: &dyn Fn(&mut Vec<u32>)| {
            let mut w = words.clone();
            f(&mut w);
            w
        };
        // The root's first reference names symmetry 63.
        let w = edit(&|w| w[root_refs] |= 63);
        assert!(matches!(problem(depth, &w), TdagProblem::Reference { node: 0, rank: 0, .. }));
        // Another reference width.
        let w = edit(&|w| w[d1] += 1);
        // (the class records repeat it, so the first class is found wrong first)
        assert!(matches!(problem(depth, &w), TdagProblem::Class { class: 0 }));
        // Another level count, and a directory cut short.
        assert!(matches!(problem(depth, &edit(&|w| w[1] = 7)), TdagProblem::LevelCount { found: 7, expected: 4 }));
        assert!(matches!(problem(depth, &words[..50]), TdagProblem::Directory { .. }));
        // One brick more than there are (the first class is then misplaced); a reserved word set;
        // a word after the last class.
        assert!(matches!(problem(depth, &edit(&|w| w[0] += 1)), TdagProblem::Misplaced { what: "class", .. }));
        assert!(matches!(problem(depth, &edit(&|w| w[reserved] = 1)), TdagProblem::ReservedBits { info: 1 }));
        assert!(matches!(check(&edit(&|w| w.push(0)), depth, true), Err(EncodingError::TrailingWords { extra: 1 })));
        // A reserved descriptor bit; an unused class entry that is not blank.
        assert!(matches!(problem(depth, &edit(&|w| w[d1] |= 1 << 30)), TdagProblem::ReservedBits { .. }));
        let last_class = d1 + (DESC_CLASSES + TDAG_CLASS_WORDS * (TDAG_MAX_CLASSES - 1) + 2) as usize;
        assert!(matches!(problem(depth, &edit(&|w| w[last_class] = 3)), TdagProblem::UnusedClass { class: 31 }));
        // Every prefix fails cleanly (no panic), and so does every single flipped bit.
        for n in 0..words.len() {
            assert!(check(&words[..n], depth, true).is_err(), "prefix of {n} words");
        }
        for i in 0..words.len() {
            for b in 0..32 {
                let w = edit(&|w| w[i] ^= 1 << b);
                let _ = check(&w, depth, true);
            }
        }
    }
}
