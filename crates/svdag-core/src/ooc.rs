//! Interop with ooc_svo_builder: reading and writing its `.octree` file triples.
//!
//! A triple is `NAME.octree` (a text header: `#octreeheader 1`, then `gridlength`, `n_nodes`,
//! `n_data` and `END`), `NAME.octreenodes` (`n_nodes` records of 24 bytes: `u64` data index,
//! `u64` children base, 8 × `i8` child offsets, −1 = no child) and `NAME.octreedata` (`n_data`
//! records of 32 bytes: `u64` Morton code, 3 × `f32` colour, 3 × `f32` normal; record 0 is zero).
//! Nodes are written children before parents, so the root is the last record; leaves (all offsets
//! −1) are the voxels. In geometry-only files every leaf points at data record 1; payload files
//! hold one record per voxel whose Morton code is the leaf's path.
//!
//! The importer trusts none of this: every child must lie inside the file and before its parent
//! (no forward or cyclic reference), every node must have one parent and be reachable from the
//! root, leaves must sit at the voxel level and interior nodes above it.

use crate::budget::MemoryBudget;
use crate::error::{OctreeHeaderProblem as H, OctreeProblem};
use crate::fsutil::AtomicFiles;
use crate::tree::group_parents;
use crate::{Depth, Error, Result, VoxelSet};
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU8, Ordering};

/// Bytes of one `.octreenodes` record.
pub const NODE_RECORD_BYTES: u64 = 24;
/// Bytes of one `.octreedata` record.
pub const DATA_RECORD_BYTES: u64 = 32;

/// The three paths of a triple, from the path of any of them or of the base name.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct OctreePaths {
    /// `NAME.octree`.
    pub header: PathBuf,
    /// `NAME.octreenodes`.
    pub nodes: PathBuf,
    /// `NAME.octreedata`.
    pub data: PathBuf,
}

impl OctreePaths {
    /// The triple named by `path`: `NAME`, `NAME.octree`, `NAME.octreenodes` or `NAME.octreedata`.
    pub fn new(path: impl AsRef<Path>) -> Self {
        let path = path.as_ref();
        let base = match crate::mesh::extension(path).as_deref() {
            Some("octree" | "octreenodes" | "octreedata") => path.with_extension(""),
            _ => path.to_owned(),
        };
        let with = |ext: &str| {
            let mut s = base.clone().into_os_string();
            s.push(ext);
            PathBuf::from(s)
        };
        OctreePaths { header: with(".octree"), nodes: with(".octreenodes"), data: with(".octreedata") }
    }
}

/// The header of a triple.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct OctreeHeader {
    /// Grid side.
    pub gridlength: u64,
    /// Node records.
    pub n_nodes: u64,
    /// Data records.
    pub n_data: u64,
}

/// Per-voxel payload of a payload file.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VoxelPayload {
    /// Colour, each channel in `[0, 1]` (svdag reads and writes the 8-bit sRGB values over 255).
    pub colour: [f32; 3],
    /// Normal (the zero vector where the writer had none).
    pub normal: [f32; 3],
}

/// What an import yields.
#[derive(Clone, Debug)]
pub struct OctreeImport {
    /// The header.
    pub header: OctreeHeader,
    /// The voxels (the leaves' paths).
    pub voxels: VoxelSet,
    /// For payload files, each voxel's record, in the order of `voxels`.
    pub payload: Option<Vec<VoxelPayload>>,
}

/// Parses the text header.
pub fn read_header(path: &Path) -> Result<OctreeHeader> {
    read_header_within(path, &MemoryBudget::from_environment())
}

fn read_header_within(path: &Path, budget: &MemoryBudget) -> Result<OctreeHeader> {
    let text = crate::fsutil::read_input(path, budget)?;
    let bad = |m: H| Error::Octree { path: path.to_owned(), problem: OctreeProblem::BadHeader(m) };
    let text = String::from_utf8_lossy(&text);
    let mut tokens = text.split_ascii_whitespace();
    if tokens.next() != Some("#octreeheader") {
        return Err(bad(H::NoMagic));
    }
    match tokens.next() {
        Some("1") => {}
        Some(v) => {
            return Err(Error::Octree { path: path.to_owned(), problem: OctreeProblem::UnsupportedVersion(v.into()) });
        }
        None => return Err(bad(H::NoVersion)),
    }
    let (mut grid, mut nodes, mut data) = (None, None, None);
    let mut ended = false;
    while let Some(key) = tokens.next() {
        if key.eq_ignore_ascii_case("end") {
            ended = true;
            break;
        }
        let value = tokens.next().ok_or_else(|| bad(H::NoValue(key.into())))?;
        let number = || value.parse::<u64>().map_err(|_| bad(H::NotANumber { key: key.into(), value: value.into() }));
        match key {
            "gridlength" => grid = Some(number()?),
            "n_nodes" => nodes = Some(number()?),
            "n_data" => data = Some(number()?),
            _ => {} // unknown keys are skipped, with their value
        }
    }
    if !ended {
        return Err(bad(H::NoEnd));
    }
    let gridlength = grid.ok_or_else(|| bad(H::MissingKey("gridlength")))?;
    let n_nodes = nodes.ok_or_else(|| bad(H::MissingKey("n_nodes")))?;
    let n_data = data.ok_or_else(|| bad(H::MissingKey("n_data")))?;
    if !gridlength.is_power_of_two() || Depth::new(gridlength.trailing_zeros()).is_err() {
        return Err(Error::Octree { path: path.to_owned(), problem: OctreeProblem::BadGridLength(gridlength) });
    }
    if n_nodes == 0 || n_nodes > u64::from(u32::MAX) {
        return Err(bad(H::NodeCount(n_nodes)));
    }
    Ok(OctreeHeader { gridlength, n_nodes, n_data })
}

fn check_size(path: &Path, records: u64, record_bytes: u64, budget: &MemoryBudget) -> Result<()> {
    let (_, actual) = crate::fsutil::open_input(path, budget)?;
    check_len(path, actual, records, record_bytes)
}

/// A file of `actual` bytes must hold exactly `records` records of `record_bytes` (a count so large
/// that the product overflows is a truncated file, not a wrapped size).
fn check_len(path: &Path, actual: u64, records: u64, record_bytes: u64) -> Result<()> {
    let expected = records.saturating_mul(record_bytes);
    let problem = match actual.cmp(&expected) {
        std::cmp::Ordering::Equal => return Ok(()),
        std::cmp::Ordering::Less => OctreeProblem::Truncated { expected, records, actual },
        std::cmp::Ordering::Greater => OctreeProblem::SizeMismatch { expected, records, actual },
    };
    Err(Error::Octree { path: path.to_owned(), problem })
}

/// One node record, read in place.
#[derive(Clone, Copy)]
struct Record<'a>(&'a [u8]);

impl Record<'_> {
    fn data(self) -> u64 {
        u64::from_le_bytes(self.0[0..8].try_into().expect("8 bytes"))
    }
    fn base(self) -> u64 {
        u64::from_le_bytes(self.0[8..16].try_into().expect("8 bytes"))
    }
    fn offset(self, slot: usize) -> i8 {
        self.0[16 + slot] as i8
    }
    fn is_leaf(self) -> bool {
        self.0[16..24].iter().all(|&b| b == 0xff)
    }
}

/// The walk over a node array: checks every rule of the format on the way.
struct Walk<'a> {
    nodes: &'a [u8],
    n_nodes: u64,
    n_data: u64,
    depth: u32,
    /// Whether the leaves' data indices are gathered (only a payload needs them).
    keep_data: bool,
    /// One byte a node, set when the walk reaches it: a plain load and store (no atomic
    /// read-modify-write, which cost a sixth of the import), so two threads reaching one node at
    /// the same time can both miss the other's mark; [`import_within`] then counts visits
    /// against marks and finds the node again in order.
    visited: Vec<AtomicU8>,
}

impl Walk<'_> {
    fn record(&self, i: u64) -> Record<'_> {
        let s = (i * NODE_RECORD_BYTES) as usize;
        Record(&self.nodes[s..s + NODE_RECORD_BYTES as usize])
    }

    fn visit(&self, i: u64) -> Result<(), OctreeProblem> {
        let mark = &self.visited[i as usize];
        if mark.load(Ordering::Relaxed) != 0 {
            return Err(OctreeProblem::SharedNode { node: i });
        }
        mark.store(1, Ordering::Relaxed);
        Ok(())
    }

    /// The subtrees at `starts` walked on all cores, after the nodes `top` above them, with the
    /// number of nodes reached; a node reached twice is [`OctreeProblem::SharedNode`] even when
    /// two threads reached it at once (visits then outnumber marks: walked again in order, the
    /// second visit finds the first's mark).
    fn below(&self, top: &[u64], starts: &[(u64, u32, u64)]) -> Result<(Vec<WalkedSubtree>, u64), OctreeProblem> {
        let (parts, visits) = self.walk_all(starts, true)?;
        self.confirm(top, starts, parts, visits)
    }

    /// [`Walk::below`]'s check of a walk that made `visits` visits below `top`.
    fn confirm(
        &self,
        top: &[u64],
        starts: &[(u64, u32, u64)],
        parts: Vec<WalkedSubtree>,
        visits: u64,
    ) -> Result<(Vec<WalkedSubtree>, u64), OctreeProblem> {
        let marked = || self.visited.par_iter().filter(|m| m.load(Ordering::Relaxed) != 0).count() as u64;
        let reached = marked();
        if top.len() as u64 + visits == reached {
            return Ok((parts, reached));
        }
        self.visited.par_iter().for_each(|m| m.store(0, Ordering::Relaxed));
        for &node in top {
            self.visit(node)?;
        }
        let parts = self.walk_all(starts, false)?.0;
        Ok((parts, marked()))
    }

    /// The subtrees at `starts` walked in order (on all cores when `parallel`), with the number
    /// of nodes visited.
    fn walk_all(&self, starts: &[(u64, u32, u64)], parallel: bool) -> Result<(Vec<WalkedSubtree>, u64), OctreeProblem> {
        let one = |&start: &(u64, u32, u64)| -> Result<(WalkedSubtree, u64), OctreeProblem> {
            let (mut c, mut d) = (Vec::new(), Vec::new());
            let visits = self.walk(start, &mut c, &mut d)?;
            Ok(((c, d), visits))
        };
        let parts: Vec<Result<(WalkedSubtree, u64), OctreeProblem>> =
            if parallel { starts.par_iter().map(one).collect() } else { starts.iter().map(one).collect() };
        let mut out = Vec::with_capacity(parts.len());
        let mut visits = 0;
        for p in parts {
            let (subtree, n) = p?;
            out.push(subtree);
            visits += n;
        }
        Ok((out, visits))
    }

    /// The children `(index, slot)` of an interior node, checked.
    fn children(&self, node: u64, level: u32, out: &mut Vec<(u64, u8)>) -> Result<(), OctreeProblem> {
        out.clear();
        let r = self.record(node);
        if r.is_leaf() {
            if level != self.depth {
                return Err(OctreeProblem::WrongLevel {
                    node,
                    level,
                    depth: self.depth,
                    what: "a leaf above the voxel level",
                });
            }
            return Ok(());
        }
        if level == self.depth {
            return Err(self.children_at_voxel_level(node));
        }
        let base = r.base();
        for slot in 0..8u8 {
            let off = r.offset(slot as usize);
            if off == -1 {
                continue;
            }
            let child = i128::from(base) + i128::from(off);
            if child < 0 || child >= i128::from(self.n_nodes) {
                return Err(OctreeProblem::ChildOutOfRange { node, slot, child, nodes: self.n_nodes });
            }
            let child = child as u64;
            if child >= node {
                return Err(OctreeProblem::ChildNotBeforeParent { node, slot, child });
            }
            out.push((child, slot));
        }
        Ok(())
    }

    /// Depth-first walk of the subtree at `start`, appending its voxels (and data indices) in
    /// Morton order.
    fn walk(
        &self,
        start: (u64, u32, u64),
        bricks: &mut Vec<(u64, u64)>,
        data: &mut Vec<u64>,
    ) -> Result<u64, OctreeProblem> {
        let mut stack = vec![start];
        let mut kids = Vec::with_capacity(8);
        let mut visits = 0;
        while let Some((node, level, prefix)) = stack.pop() {
            self.visit(node)?;
            visits += 1;
            self.children(node, level, &mut kids)?;
            if kids.is_empty() {
                self.voxel(node, prefix, bricks, data)?;
            } else if level + 1 == self.depth {
                // Children at the voxel level: taken here, in the order the stack would give
                // them (ascending slots), with the same checks.
                for &(child, slot) in &kids {
                    self.visit(child)?;
                    visits += 1;
                    if !self.record(child).is_leaf() {
                        return Err(self.children_at_voxel_level(child));
                    }
                    self.voxel(child, prefix << 3 | u64::from(slot), bricks, data)?;
                }
            } else {
                for &(child, slot) in kids.iter().rev() {
                    stack.push((child, level + 1, prefix << 3 | u64::from(slot)));
                }
            }
        }
        Ok(visits)
    }

    /// A leaf at the voxel level: its bit in its 4³ brick (the walk's codes ascend, so a brick's
    /// voxels come one after the other), and its data index when a payload will be read.
    fn voxel(
        &self,
        node: u64,
        code: u64,
        bricks: &mut Vec<(u64, u64)>,
        data: &mut Vec<u64>,
    ) -> Result<(), OctreeProblem> {
        let d = self.record(node).data();
        if d >= self.n_data {
            return Err(OctreeProblem::DataOutOfRange { node, data: d, n_data: self.n_data });
        }
        let (prefix, bit) = (code >> 6, 1u64 << (code & 63));
        match bricks.last_mut() {
            Some((p, mask)) if *p == prefix => *mask |= bit,
            _ => bricks.push((prefix, bit)),
        }
        if self.keep_data {
            data.push(d);
        }
        Ok(())
    }

    fn children_at_voxel_level(&self, node: u64) -> OctreeProblem {
        OctreeProblem::WrongLevel {
            node,
            level: self.depth,
            depth: self.depth,
            what: "a node with children at the voxel level",
        }
    }
}

/// The voxels of one subtree as 4³ bricks `(code >> 6, mask)` and their data indices, in Morton
/// order.
type WalkedSubtree = (Vec<(u64, u64)>, Vec<u64>);

/// Imports a triple (name any of its files or its base name).
///
/// ```
/// let bunny = concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/fixtures/octree/bunny64_1.octree");
/// let import = svdag_core::import_octree(bunny)?;
/// assert_eq!(import.header.gridlength, 64);
/// assert_eq!(import.voxels.depth().get(), 6);
/// # Ok::<(), svdag_core::Error>(())
/// ```
pub fn import(path: impl AsRef<Path>) -> Result<OctreeImport> {
    import_within(path, &MemoryBudget::from_environment())
}

/// [`import`] within `budget`: each file must be a regular file within the input limit.
pub fn import_within(path: impl AsRef<Path>, budget: &MemoryBudget) -> Result<OctreeImport> {
    let ImportedBricks { header, depth, bricks, payload } = import_bricks_within(path, budget)?;
    // Strictly increasing by construction: leaves at the voxel level only, each reached once,
    // subtrees and slots in ascending order.
    let voxels = VoxelSet::from_sorted_trusted(depth, crate::voxelize::expand_bricks(&bricks));
    Ok(OctreeImport { header, voxels, payload })
}

/// An import as its voxels' 4³ bricks, what an SVO is built from without the voxel set.
pub(crate) struct ImportedBricks {
    pub(crate) header: OctreeHeader,
    pub(crate) depth: Depth,
    /// `(code >> 6, mask)` in Morton order, in parts (a brick in one part only).
    pub(crate) bricks: crate::voxelize::BrickParts,
    pub(crate) payload: Option<Vec<VoxelPayload>>,
}

/// [`import_within`] without the voxel set (8 bytes a voxel): the bricks.
pub(crate) fn import_bricks_within(path: impl AsRef<Path>, budget: &MemoryBudget) -> Result<ImportedBricks> {
    let paths = OctreePaths::new(path);
    let header = read_header_within(&paths.header, budget)?;
    let depth = Depth::new(header.gridlength.trailing_zeros())?;
    check_size(&paths.nodes, header.n_nodes, NODE_RECORD_BYTES, budget)?;
    check_size(&paths.data, header.n_data, DATA_RECORD_BYTES, budget)?;
    // More than two data records make a payload file (docs/formats.md); fewer, geometry only.
    let has_payload = header.n_data > 2;
    let nodes = crate::fsutil::read_input(&paths.nodes, budget)?;
    // The file may have changed between the size check and the read.
    check_len(&paths.nodes, nodes.len() as u64, header.n_nodes, NODE_RECORD_BYTES)?;
    let walk = Walk {
        nodes: &nodes,
        n_nodes: header.n_nodes,
        n_data: header.n_data,
        depth: depth.get(),
        keep_data: has_payload,
        visited: (0..header.n_nodes).map(|_| AtomicU8::new(0)).collect(),
    };
    let octree_err = |problem| Error::Octree { path: paths.nodes.clone(), problem };
    // Expand the top levels in order, then walk the subtrees below on all cores.
    let mut frontier = vec![(header.n_nodes - 1, 0u32, 0u64)];
    let mut kids = Vec::with_capacity(8);
    let mut top = Vec::new();
    for _ in 0..3 {
        let mut next = Vec::new();
        for &(node, level, prefix) in &frontier {
            walk.children(node, level, &mut kids).map_err(octree_err)?;
            if kids.is_empty() {
                // A leaf this high is only right in a tiny grid; let the walk check it.
                next.push((node, level, prefix));
                continue;
            }
            walk.visit(node).map_err(octree_err)?;
            top.push(node);
            next.extend(kids.iter().map(|&(c, s)| (c, level + 1, prefix << 3 | u64::from(s))));
        }
        frontier = next;
        if frontier.iter().all(|&(n, _, _)| walk.record(n).is_leaf()) {
            break;
        }
    }
    let (parts, reached) = walk.below(&top, &frontier).map_err(octree_err)?;
    if reached != header.n_nodes {
        return Err(octree_err(OctreeProblem::Unreachable {
            unreachable: header.n_nodes - reached,
            nodes: header.n_nodes,
        }));
    }
    drop(walk);
    drop(nodes);
    let (mut brick_parts, data_parts): (crate::voxelize::BrickParts, Vec<Vec<u64>>) = parts.into_iter().unzip();
    // In a grid of under 32³ a subtree may be smaller than a brick: a brick split between two
    // parts is joined into the first.
    for k in 1..brick_parts.len() {
        let (before, after) = brick_parts.split_at_mut(k);
        if let (Some(last), Some(&first)) = (before.iter_mut().rev().find_map(|p| p.last_mut()), after[0].first())
            && last.0 == first.0
        {
            last.1 |= first.1;
            after[0].remove(0);
        }
    }
    let data_ix = crate::voxelize::par_concat(&data_parts, 0);
    drop(data_parts);
    let payload = if has_payload { Some(read_payload(&paths, &header, &brick_parts, &data_ix, budget)?) } else { None };
    Ok(ImportedBricks { header, depth, bricks: brick_parts, payload })
}

fn read_payload(
    paths: &OctreePaths,
    header: &OctreeHeader,
    bricks: &[Vec<(u64, u64)>],
    data_ix: &[u64],
    budget: &MemoryBudget,
) -> Result<Vec<VoxelPayload>> {
    let bytes = crate::fsutil::read_input(&paths.data, budget)?;
    check_len(&paths.data, bytes.len() as u64, header.n_data, DATA_RECORD_BYTES)?;
    let f = |b: &[u8], i: usize| f32::from_le_bytes(b[i..i + 4].try_into().expect("4 bytes"));
    let mut out = Vec::with_capacity(data_ix.len());
    let codes = bricks
        .iter()
        .flatten()
        .flat_map(|&(prefix, mask)| crate::Brick(mask).voxel_bits().map(move |bit| prefix << 6 | u64::from(bit)));
    for (code, &d) in codes.zip(data_ix) {
        let r = &bytes[(d * DATA_RECORD_BYTES) as usize..((d + 1) * DATA_RECORD_BYTES) as usize];
        let found = u64::from_le_bytes(r[0..8].try_into().expect("8 bytes"));
        if found != code {
            return Err(Error::Octree {
                path: paths.data.clone(),
                problem: OctreeProblem::MortonMismatch { data: d, found, expected: code },
            });
        }
        out.push(VoxelPayload { colour: [f(r, 8), f(r, 12), f(r, 16)], normal: [f(r, 20), f(r, 24), f(r, 28)] });
    }
    Ok(out)
}

/// Writes a geometry-only triple of the voxel set: leaves first, then each level up, the root last;
/// every node's children consecutive in slot order. Each file is written atomically, and all three
/// appear together or not at all. Returns the header written. [`export_with_payload`] writes a
/// payload file.
///
/// ```
/// use svdag_core::{Depth, VoxelSet, export_octree, import_octree};
/// let voxels = VoxelSet::from_unsorted(Depth::new(4)?, vec![3, 99, 4000])?;
/// let base = std::env::temp_dir().join(format!("svdag-ooc-doc-{}", std::process::id()));
/// let header = export_octree(&voxels, &base)?;
/// assert_eq!(import_octree(&base)?.voxels, voxels);
/// # for ext in ["octree", "octreenodes", "octreedata"] { std::fs::remove_file(base.with_extension(ext)).ok(); }
/// # Ok::<(), svdag_core::Error>(())
/// ```
pub fn export(voxels: &VoxelSet, base: impl AsRef<Path>) -> Result<OctreeHeader> {
    write_triple(voxels, None, base.as_ref())
}

/// [`export`] with a payload: one data record a voxel (its Morton code, colour and normal, in the
/// order of `voxels`), as ooc_svo_builder writes with a colour mode. `payload` must hold one
/// record a voxel ([`Error::ColourCount`] otherwise).
pub fn export_with_payload(
    voxels: &VoxelSet,
    payload: &[VoxelPayload],
    base: impl AsRef<Path>,
) -> Result<OctreeHeader> {
    if payload.len() != voxels.len() {
        return Err(Error::ColourCount { colours: payload.len() as u64, voxels: voxels.len() as u64 });
    }
    write_triple(voxels, Some(payload), base.as_ref())
}

fn write_triple(voxels: &VoxelSet, payload: Option<&[VoxelPayload]>, base: &Path) -> Result<OctreeHeader> {
    let paths = OctreePaths::new(base);
    let depth = voxels.depth();
    if voxels.is_empty() {
        return Err(Error::EmptyVoxelSet { format: "an .octree triple" });
    }
    // `levels[i]` holds the prefixes of level D − i and the masks and first children of their
    // parents at level D − i − 1.
    let mut levels: Vec<(Vec<u64>, Vec<crate::ChildMask>, Vec<u32>)> = Vec::new();
    let mut below: Vec<u64> = voxels.codes().to_vec();
    let leaves = below.len() as u64;
    for _ in 0..depth.get() {
        let (parents, masks, first) = group_parents(&below);
        levels.push((std::mem::take(&mut below), masks, first));
        below = parents;
    }
    let n_nodes = leaves + levels.iter().map(|l| l.1.len() as u64).sum::<u64>();
    let n_data = payload.map_or(2, |p| p.len() as u64 + 1);
    let header = OctreeHeader { gridlength: depth.grid(), n_nodes, n_data };
    let mut files = AtomicFiles::new();
    files.write(&paths.nodes, |w| {
        // Leaves: data record 1 (geometry only) or their own record, no children.
        let mut leaf = [0u8; 24];
        leaf[0] = 1;
        leaf[16..24].fill(0xff);
        for i in 0..leaves {
            if payload.is_some() {
                leaf[0..8].copy_from_slice(&(i + 1).to_le_bytes());
            }
            w.write_all(&leaf)?;
        }
        // Each level's children are the records of the level written just before it.
        let mut children_start = 0u64;
        let mut start = leaves;
        for (_, masks, first) in &levels {
            let mut rec = [0u8; 24];
            for (m, &f) in masks.iter().zip(first) {
                rec[8..16].copy_from_slice(&(children_start + u64::from(f)).to_le_bytes());
                let mut rank = 0u8;
                for k in 0..8 {
                    rec[16 + k] = if m.0 >> k & 1 == 1 {
                        rank += 1;
                        rank - 1
                    } else {
                        0xff
                    };
                }
                w.write_all(&rec)?;
            }
            children_start = start;
            start += masks.len() as u64;
        }
        Ok(())
    })?;
    files.write(&paths.data, |w| {
        w.write_all(&[0u8; 32])?;
        let record = |code: u64, p: &VoxelPayload| {
            let mut r = [0u8; 32];
            r[0..8].copy_from_slice(&code.to_le_bytes());
            for k in 0..3 {
                r[8 + 4 * k..12 + 4 * k].copy_from_slice(&p.colour[k].to_le_bytes());
                r[20 + 4 * k..24 + 4 * k].copy_from_slice(&p.normal[k].to_le_bytes());
            }
            r
        };
        match payload {
            None => w.write_all(&record(0, &VoxelPayload { colour: [1.0; 3], normal: [0.0; 3] })),
            Some(p) => voxels.codes().iter().zip(p).try_for_each(|(&code, v)| w.write_all(&record(code, v))),
        }
    })?;
    files.write(&paths.header, |w| {
        write!(
            w,
            "#octreeheader 1\ngridlength {}\nn_nodes {}\nn_data {}\nEND\n",
            header.gridlength, header.n_nodes, header.n_data
        )
    })?;
    files.commit()?;
    Ok(header)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Small grids, whose walked subtrees can be smaller than a 4³ brick (a brick then spans
    /// several of them): the bricks are each in one part, and the voxels come back as exported.
    #[test]
    fn small_grids_import_as_exported_with_each_brick_once() {
        let dir = std::env::temp_dir().join(format!("svdag-ooc-small-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut x = 9u64;
        for d in 2..=6u32 {
            let depth = Depth::new(d).unwrap();
            for n in [1usize, 3, 40, 500] {
                let codes: Vec<u64> = (0..n)
                    .map(|_| {
                        x = x.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
                        (x >> 20) % depth.cell_count()
                    })
                    .collect();
                let voxels = VoxelSet::from_unsorted(depth, codes).unwrap();
                let base = dir.join(format!("d{d}n{n}"));
                export(&voxels, &base).unwrap();
                assert_eq!(import(&base).unwrap().voxels, voxels, "depth {d}, {n} voxels");
                let bricks = import_bricks_within(&base, &MemoryBudget::UNLIMITED).unwrap().bricks;
                let all: Vec<u64> = bricks.iter().flatten().map(|b| b.0).collect();
                assert!(all.windows(2).all(|w| w[0] < w[1]), "each brick once, ascending (depth {d})");
            }
        }
        std::fs::remove_dir_all(&dir).ok();
    }

    /// A node record: a leaf with `data`, or children at `base + offset` for the slots given.
    fn record(data: u64, base: u64, children: &[(usize, i8)]) -> Vec<u8> {
        let mut r = Vec::with_capacity(NODE_RECORD_BYTES as usize);
        r.extend_from_slice(&data.to_le_bytes());
        r.extend_from_slice(&base.to_le_bytes());
        let mut offsets = [-1i8; 8];
        for &(slot, off) in children {
            offsets[slot] = off;
        }
        r.extend(offsets.map(|o| o as u8));
        r
    }

    #[test]
    fn a_node_reached_by_two_threads_at_once_is_still_a_shared_node() {
        // Depth 2: a leaf (0), one level-1 node over it (1), the root (2) with node 1 in two
        // slots, walked as two subtrees below the root.
        let nodes = [record(0, 0, &[]), record(0, 0, &[(0, 0)]), record(0, 1, &[(0, 0), (1, 0)])].concat();
        let walk = Walk {
            nodes: &nodes,
            n_nodes: 3,
            n_data: 1,
            depth: 2,
            keep_data: false,
            visited: (0..3).map(|_| AtomicU8::new(0)).collect(),
        };
        let starts = [(1, 1, 0), (1, 1, 1)];
        walk.visit(2).unwrap();
        assert!(matches!(walk.below(&[2], &starts), Err(OctreeProblem::SharedNode { node: 0 | 1 })));
        // Two threads at once: each walk misses the other's marks (as if they were cleared).
        for m in &walk.visited {
            m.store(0, Ordering::Relaxed);
        }
        walk.visit(2).unwrap();
        let (first, n) = walk.walk_all(&starts[..1], false).unwrap();
        walk.visited[0].store(0, Ordering::Relaxed);
        walk.visited[1].store(0, Ordering::Relaxed);
        let (second, m) = walk.walk_all(&starts[1..], false).unwrap();
        let got = walk.confirm(&[2], &starts, [first, second].concat(), n + m).map(|(_, reached)| reached);
        assert!(matches!(got, Err(OctreeProblem::SharedNode { node: 1 })), "{got:?}");
    }
}
