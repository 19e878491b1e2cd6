//! The TDAG's compact word buffer (issue 10): the encoder from [`TdagLevels`] and the checker of
//! raw words. The kernel reads it through `shaders/tdag.wgsl` (twin: `trace/tdag.rs`).
//!
//! Terms (the full layout is in `docs/formats.md`):
//! - a **class** is the set of a level's nodes that share one child mask. Below the root every
//!   stored node is in canonical form, so its mask is one of the [`TDAG_CLASS_MASKS`], the
//!   smallest masks of the 22 orbits of the 48 symmetries; a level's nodes are stored class by
//!   class (masks ascending), so all nodes of a class have the same size and a node needs no
//!   pointer: it is found from its **code**, its class in the low [`TDAG_CLASS_BITS`] and its index
//!   within the class above them, at bit `32 start(c) + index · popcount(mask(c)) · w`. The class
//!   numbers are the same at every level, so the kernel knows a class's mask without reading it
//!   and a descent reads one word, the class record (a first version numbered nodes level-wide
//!   and found the class by a binary search: 5 dependent reads a descent made the kernel 2.5 ×
//!   slower on lavapipe; per-level class numbers with the mask in a second record word cost a
//!   read more). The root, the one node not brought to a canonical form, keeps its mask in its
//!   level's info word.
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
use crate::trace::kernel::{RECORD_START_BITS, tdag_child, tdag_node, tdag_root};
use crate::{Depth, Error, Layout};
use rustc_hash::{FxHashMap, FxHashSet};

/// Words before the level descriptors: the brick count, the number of interior levels `D − 2`
/// and a reserved zero word.
pub const TDAG_DIRECTORY_WORDS: u32 = 3;
/// The child masks of the classes, in class order: the smallest mask of each orbit of the 48
/// symmetries, ascending (the `symmetry` module's tests derive them).
pub const TDAG_CLASS_MASKS: [u8; 22] =
    [0, 1, 3, 6, 7, 15, 22, 23, 24, 25, 27, 30, 31, 60, 61, 63, 105, 107, 111, 126, 127, 255];
/// Classes a level's descriptor holds, [`TDAG_CLASS_MASKS`]`.len()`.
pub const TDAG_CLASSES: u32 = TDAG_CLASS_MASKS.len() as u32;
/// Low bits of a node's code that hold its class.
pub const TDAG_CLASS_BITS: u32 = 5;
/// [`TDAG_CLASS_MASKS`] four to a word, lowest byte first: the constants the kernel picks a
/// class's mask from.
pub const TDAG_CLASS_MASK_WORDS: [u32; 6] = {
    let mut w = [0u32; 6];
    let mut c = 0;
    while c < TDAG_CLASS_MASKS.len() {
        w[c / 4] |= (TDAG_CLASS_MASKS[c] as u32) << (8 * (c % 4));
        c += 1;
    }
    w
};
/// Words of one class record in a descriptor: the record (first word in bits 0–26, the level's
/// reference width less one in bits 27–31) and the node count.
pub const TDAG_CLASS_WORDS: u32 = 2;
/// Words of one interior level's descriptor.
pub const TDAG_LEVEL_WORDS: u32 = DESC_CLASSES + TDAG_CLASS_WORDS * TDAG_CLASSES;
/// Bits of a symmetry in a child reference (`0..48`).
pub const TDAG_SYMMETRY_BITS: u32 = 6;
/// Most words a TDAG holds: every bit position must fit 32 bits (and every first word the 27
/// bits of a class record).
pub const TDAG_MAX_WORDS: u64 = 1 << 27;
/// Most nodes one class of a TDAG level holds: a child's code (index and class) and symmetry
/// must fit 32 bits.
pub const TDAG_MAX_CLASS_NODES: u64 = 1 << (32 - TDAG_SYMMETRY_BITS - TDAG_CLASS_BITS);

// Offsets inside a level descriptor.
/// The info word: reference width (bits 0–7); at the root level, the root's child mask (bits
/// 8–15).
pub const DESC_INFO: u32 = 0;
/// Nodes of the level.
pub const DESC_NODES: u32 = 1;
/// The class records, two words each.
pub const DESC_CLASSES: u32 = 2;

/// Bits that tell `n` values apart (0 for one value).
fn bits_for(n: u64) -> u32 {
    if n <= 1 { 0 } else { 64 - (n - 1).leading_zeros() }
}

/// The class of a child mask below the root.
fn class_of(mask: u8) -> Option<u32> {
    TDAG_CLASS_MASKS.binary_search(&mask).ok().map(|c| c as u32)
}

/// The width of a level's codes, from its class sizes.
fn code_bits(class_counts: impl Iterator<Item = u64>) -> u32 {
    bits_for(class_counts.max().unwrap_or(0)) + TDAG_CLASS_BITS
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
    /// Each of the [`TDAG_CLASSES`] classes: mask, first ordinal, node count (at the root level,
    /// class 0 holds the root whatever its mask).
    classes: Vec<(u8, u32, u32)>,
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
    /// Whether it fits the layout's limits (words, nodes a class) and every mask below the root
    /// is canonical (the `measure` test also plans structures merged under smaller groups).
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
            .map(|(l, lp)| {
                format!("l{l}: {} classes, {} bits", lp.classes.iter().filter(|c| c.2 > 0).count(), lp.ref_bits)
            })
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
    for (l, level) in t.interior.iter().enumerate() {
        // Each node's class: below the root, that of its (canonical) mask.
        let class: Vec<u32> = level
            .iter()
            .map(|n| {
                let c = if l == 0 { Some(0) } else { class_of(n.mask) };
                fits &= c.is_some();
                c.unwrap_or(0)
            })
            .collect();
        let mut order: Vec<u32> = (0..level.len() as u32).collect();
        order.sort_by_key(|&i| class[i as usize]); // stable: first occurrence within a class
        let mut counts = [0u32; TDAG_CLASSES as usize];
        for &c in &class {
            counts[c as usize] += 1;
        }
        let mut classes: Vec<(u8, u32, u32)> = Vec::with_capacity(TDAG_CLASSES as usize);
        let mut first = 0u32;
        for (&m, &count) in TDAG_CLASS_MASKS.iter().zip(&counts) {
            let m = if l == 0 { level.first().map_or(0, |n| n.mask) } else { m };
            classes.push((m, first, count));
            first += count;
        }
        let largest = classes.iter().map(|c| u64::from(c.2)).max().unwrap_or(0);
        fits &= largest <= TDAG_MAX_CLASS_NODES;
        let width = code_bits(classes.iter().map(|c| u64::from(c.2)));
        let mut code = vec![0u32; order.len()];
        for (c, &(_, first, count)) in classes.iter().enumerate() {
            for local in 0..count {
                code[order[(first + local) as usize] as usize] = local << TDAG_CLASS_BITS | c as u32;
            }
        }
        codes.push(code);
        code_widths.push(width);
        levels.push(LevelPlan { order, classes, ref_bits: 0 });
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
        let root_mask = if l == 0 { u32::from(lp.classes[0].0) << 8 } else { 0 };
        words[d + DESC_INFO as usize] = lp.ref_bits | root_mask;
        words[d + DESC_NODES as usize] = level.len() as u32;
        for (c, &(_, first, count)) in lp.classes.iter().enumerate() {
            let record = d + (DESC_CLASSES + TDAG_CLASS_WORDS * c as u32) as usize;
            words[record] = words.len() as u32 | (lp.ref_bits - 1) << RECORD_START_BITS;
            words[record + 1] = count;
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
    /// Which level.
    l: u32,
    w: u32,
    /// Each class: mask, node count, first word.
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
        let class = code & ((1u32 << TDAG_CLASS_BITS) - 1);
        let local = code >> TDAG_CLASS_BITS;
        let (_, count, _) = *self.classes.get(class as usize)?;
        (local < count).then(|| firsts[class as usize] + local)
    }

    /// The codes of the level's nodes, in ordinal order.
    fn codes(&self) -> impl Iterator<Item = u32> + '_ {
        self.classes
            .iter()
            .enumerate()
            .flat_map(move |(c, &(_, count, _))| (0..count).map(move |i| i << TDAG_CLASS_BITS | c as u32))
    }

    /// The node of code `code`, as the kernel reads it: the bit position of its references, its
    /// mask and the reference width.
    fn node(&self, words: &[u32], code: u32) -> [u32; 3] {
        if self.l == 0 { tdag_root(words) } else { tdag_node(words, self.l, code) }
    }
}

/// The descriptors of a buffer whose directory [`check`] passed.
fn views(words: &[u32], bl: u32) -> Vec<LevelView> {
    (0..bl)
        .map(|l| {
            let d = (TDAG_DIRECTORY_WORDS + TDAG_LEVEL_WORDS * l) as usize;
            let info = words[d];
            let classes = (0..TDAG_CLASSES)
                .map(|c| {
                    let r = d + (DESC_CLASSES + TDAG_CLASS_WORDS * c) as usize;
                    let mask = if l == 0 { (info >> 8) as u8 } else { TDAG_CLASS_MASKS[c as usize] };
                    (mask, words[r + 1], words[r] & ((1 << RECORD_START_BITS) - 1))
                })
                .collect();
            LevelView { l, w: info & 0xff, classes }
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
    // The reference widths the class sizes call for.
    let count_at = |l: u32, c: u32| {
        words[(TDAG_DIRECTORY_WORDS + TDAG_LEVEL_WORDS * l + DESC_CLASSES) as usize
            + (TDAG_CLASS_WORDS * c + 1) as usize]
    };
    let code_widths: Vec<u32> =
        (0..bl).map(|l| code_bits((0..TDAG_CLASSES).map(|c| u64::from(count_at(l, c))))).collect();
    // The descriptors, and the tiling of the buffer they describe.
    for l in 0..bl {
        let d = (TDAG_DIRECTORY_WORDS + TDAG_LEVEL_WORDS * l) as usize;
        let desc = &words[d..d + TDAG_LEVEL_WORDS as usize];
        let info = desc[DESC_INFO as usize];
        let w = info & 0xff;
        if info >> if l == 0 { 16 } else { 8 } != 0 {
            return Err(bad(l, TdagProblem::ReservedBits { info }));
        }
        let needed =
            ref_bits(l as usize, bl as usize, code_widths.get(l as usize + 1).copied().unwrap_or(0), brick_count);
        if w != needed {
            return Err(bad(l, TdagProblem::RefBits { found: w, expected: needed }));
        }
        if code_widths[l as usize] > 32 - TDAG_SYMMETRY_BITS {
            return Err(bad(l, TdagProblem::CodeWidth { bits: code_widths[l as usize] }));
        }
        let nodes = desc[DESC_NODES as usize];
        if l == 0 && nodes != 1 {
            return Err(bad(l, TdagProblem::NodeCount { found: u64::from(nodes), expected: 1 }));
        }
        let mut total = 0u64;
        for c in 0..TDAG_CLASSES {
            let r = (DESC_CLASSES + TDAG_CLASS_WORDS * c) as usize;
            let (record, count) = (desc[r], desc[r + 1]);
            let start = record & ((1 << RECORD_START_BITS) - 1);
            let mask = if l == 0 { (info >> 8) & 0xff } else { u32::from(TDAG_CLASS_MASKS[c as usize]) };
            // The root is class 0 of its level; below it, no node is empty.
            let misfiled = if l == 0 { count != u32::from(c == 0) } else { mask == 0 && count != 0 };
            if record >> RECORD_START_BITS != w - 1 || misfiled {
                return Err(bad(l, TdagProblem::Class { class: c }));
            }
            if u64::from(start) != cursor {
                return Err(bad(l, TdagProblem::Misplaced { what: "class", expected: cursor, found: start }));
            }
            total += u64::from(count);
            cursor += (u64::from(count) * u64::from(mask.count_ones()) * u64::from(w)).div_ceil(32);
            if cursor > len {
                return Err(bad(l, TdagProblem::Truncated { needed: cursor, len }));
            }
        }
        if total != u64::from(nodes) {
            return Err(bad(l, TdagProblem::NodeCount { found: total, expected: u64::from(nodes) }));
        }
    }
    if cursor < len {
        return Err(EncodingError::TrailingWords { extra: (len - cursor) as usize });
    }
    // Every reference.
    let levels = views(words, bl);
    let firsts: Vec<Vec<u32>> = levels.iter().map(LevelView::firsts).collect();
    let mut node_starts: Vec<Vec<u32>> = Vec::with_capacity(bl as usize + 1);
    for l in 0..bl as usize {
        let lv = &levels[l];
        let next = levels.get(l + 1);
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
            let [pos, mask, w] = lv.node(words, code);
            starts.push(pos);
            let refs: Vec<u32> = (0..mask.count_ones()).map(|r| tdag_child(words, w, pos, r)).collect();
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
            let [pos, mask, w] = lv.node(words, code);
            for r in 0..mask.count_ones() {
                let v = tdag_child(words, w, pos, r);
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
        let root_refs =
            (words[(TDAG_DIRECTORY_WORDS + DESC_CLASSES) as usize] & ((1 << RECORD_START_BITS) - 1)) as usize;
        let reserved = 2;
        let edit = |f: &dyn Fn(&mut Vec<u32>)| {
            let mut w = words.clone();
            f(&mut w);
            w
        };
        // The root's first reference names symmetry 63.
        let w = edit(&|w| w[root_refs] |= 63);
        assert!(matches!(problem(depth, &w), TdagProblem::Reference { node: 0, rank: 0, .. }));
        // Another reference width, in the info word or in one class record.
        assert!(matches!(problem(depth, &edit(&|w| w[d1] += 1)), TdagProblem::RefBits { .. }));
        let record_5 = d1 + (DESC_CLASSES + TDAG_CLASS_WORDS * 5) as usize;
        let w = edit(&|w| w[record_5] ^= 1 << RECORD_START_BITS);
        assert!(matches!(problem(depth, &w), TdagProblem::Class { class: 5 }));
        // Another level count, and a directory cut short.
        assert!(matches!(problem(depth, &edit(&|w| w[1] = 7)), TdagProblem::LevelCount { found: 7, expected: 4 }));
        assert!(matches!(problem(depth, &words[..50]), TdagProblem::Directory { .. }));
        // One brick more than there are (the first class is then misplaced); a reserved word set;
        // a word after the last class.
        assert!(matches!(problem(depth, &edit(&|w| w[0] += 1)), TdagProblem::Misplaced { what: "class", .. }));
        assert!(matches!(problem(depth, &edit(&|w| w[reserved] = 1)), TdagProblem::ReservedBits { info: 1 }));
        assert!(matches!(check(&edit(&|w| w.push(0)), depth, true), Err(EncodingError::TrailingWords { extra: 1 })));
        // A reserved descriptor bit (below the root, the root's mask bits too); nodes in the
        // class of the empty mask below the root, or in a class but 0 at the root level.
        assert!(matches!(problem(depth, &edit(&|w| w[d1] |= 1 << 30)), TdagProblem::ReservedBits { .. }));
        assert!(matches!(problem(depth, &edit(&|w| w[d1] |= 1 << 8)), TdagProblem::ReservedBits { .. }));
        let count_0 = d1 + (DESC_CLASSES + 1) as usize;
        assert!(matches!(problem(depth, &edit(&|w| w[count_0] = 1)), TdagProblem::Class { class: 0 }));
        let root_count_3 = (TDAG_DIRECTORY_WORDS + DESC_CLASSES + TDAG_CLASS_WORDS * 3 + 1) as usize;
        assert!(matches!(problem(depth, &edit(&|w| w[root_count_3] = 1)), TdagProblem::Class { class: 3 }));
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
