//! Streaming DAG construction: voxelize and reduce one Morton-ordered region at a time into
//! global per-level tables, so that memory grows with the DAG plus one region, never with the SVO.
//!
//! - A **region** is an aligned sub-cube of `2^region_bits` voxels a side (a node at level
//!   `S = D − region_bits`). Regions are visited in Morton order; each is rasterised (all cores),
//!   its bricks and nodes up to level `S` are looked up in the global tables, and only its root's
//!   id is kept. The levels above `S` (the **top tree**) are built from the regions' roots last.
//! - Every table assigns ids in the order nodes first occur, and nodes arrive level by level in
//!   the same global Morton order as in [`Svo::reduce`](crate::Svo::reduce) with
//!   [`Reducer::Hash`](crate::Reducer::Hash), so the DAG is identical, word for word, to the
//!   in-memory one whatever the region size.
//! - While one region is reduced, the next one is rasterised on the other cores.

use crate::mesh::Mesh;
use crate::progress::{Progress, Stage};
use crate::tree::{Dag, InteriorLevel, NodeLevels};
use crate::voxelize::{Binned, GridFrame};
use crate::{Brick, ChildMask, Depth, Error, NodeId, Result};
use rustc_hash::FxHashMap;

/// How to stream.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StreamOptions {
    /// Region side as a power of two of voxels (at least 7; clamped to the depth).
    pub region_bits: u32,
    /// Also make each voxel's colour ([`voxelize_coloured`](crate::voxelize_coloured)'s rule).
    pub colours: bool,
    /// Also make each voxel's normal ([`voxelize_normals`](crate::voxelize_normals)'s rule).
    pub normals: bool,
}

impl Default for StreamOptions {
    /// Regions of 2048³ voxels, no attributes.
    fn default() -> Self {
        StreamOptions { region_bits: 11, colours: false, normals: false }
    }
}

/// A streamed build's DAG and what it took.
#[derive(Clone, Debug)]
pub struct StreamedDag {
    /// The minimal DAG.
    pub dag: Dag,
    /// Voxels seen.
    pub voxels: u64,
    /// Non-empty regions processed.
    pub regions: usize,
    /// Voxels of the largest region (what one region held in memory at once).
    pub largest_region_voxels: usize,
    /// Seconds spent reducing (table look-ups), overlapped with the rasterisation of the next
    /// region on the other cores.
    pub reduce_seconds: f64,
    /// Each voxel's colour in voxel order, when asked for: the regions come in Morton order and
    /// each region's voxels in order, so their colours concatenate into the global order, the
    /// same as the in-memory path's.
    pub colours: Option<Vec<[u8; 3]>>,
    /// Each voxel's normal code in voxel order, when asked for.
    pub normals: Option<Vec<u16>>,
}

/// A region's voxels as bricks (`(code >> 6, mask)`, in order, in parts one after the other)
/// and, when asked for, their attributes (colour, normal code) in voxel order.
type RegionVoxels = (Vec<Vec<(u64, u64)>>, Vec<([u8; 3], u16)>);

/// The global per-level tables: each distinct node once, with its id.
///
/// A level's table holds only `(id, hash)` pairs, 8 bytes a node: a candidate is compared with
/// the node stored under the id in the level itself. A table of whole keys (36 bytes of mask
/// and children and the id) was five times the size, most of a large streamed build's memory.
pub(crate) struct Tables {
    depth: Depth,
    brick_ids: FxHashMap<u64, u32>,
    bricks: Vec<Brick>,
    node_ids: Vec<hashbrown::HashTable<(u32, u32)>>,
    levels: Vec<InteriorLevel>,
}

/// The 32-bit hash a node table keeps of a node with `mask` and `children`.
fn node_hash(mask: ChildMask, children: &[u32]) -> u32 {
    use std::hash::Hasher;
    let mut h = rustc_hash::FxHasher::default();
    h.write_u8(mask.0);
    for &c in children {
        h.write_u32(c);
    }
    let h = h.finish();
    (h >> 32) as u32 ^ h as u32
}

/// A kept 32-bit hash spread over the 64 bits the table takes (its low bits pick the bucket, its
/// top seven are the bucket's tag), the same whenever it is recomputed (on growth).
fn spread(h: u32) -> u64 {
    u64::from(h).wrapping_mul(0x9e37_79b9_7f4a_7c15)
}

impl Tables {
    pub(crate) fn new(depth: Depth) -> Tables {
        let bl = depth.brick_level() as usize;
        Tables {
            depth,
            brick_ids: FxHashMap::default(),
            bricks: Vec::new(),
            node_ids: (0..bl).map(|_| hashbrown::HashTable::new()).collect(),
            levels: (0..bl).map(|_| InteriorLevel::new()).collect(),
        }
    }

    pub(crate) fn brick(&mut self, b: Brick) -> u32 {
        let next = self.bricks.len() as u32;
        let id = *self.brick_ids.entry(b.0).or_insert(next);
        if id == next {
            self.bricks.push(b);
        }
        id
    }

    pub(crate) fn node(&mut self, level: usize, mask: ChildMask, children: &[u32]) -> u32 {
        let h = node_hash(mask, children);
        let stored = &self.levels[level];
        let same = |&(id, hash): &(u32, u32)| {
            hash == h
                && stored.mask(NodeId(id)) == mask
                && stored.children(NodeId(id)).iter().map(|c| c.0).eq(children.iter().copied())
        };
        if let Some(&(id, _)) = self.node_ids[level].find(spread(h), same) {
            return id;
        }
        let id = stored.len() as u32;
        self.node_ids[level].insert_unique(spread(h), (id, h), |&(_, hash)| spread(hash));
        let mut kids = [NodeId(0); 8];
        for (k, &c) in kids.iter_mut().zip(children) {
            *k = NodeId(c);
        }
        self.levels[level].push(mask, &kids[..children.len()]);
        id
    }

    /// Groups `(prefix, id)` pairs of one level into their parents at `level`, inserting them.
    pub(crate) fn parents(&mut self, level: usize, below: &[(u64, u32)]) -> Vec<(u64, u32)> {
        let mut out = Vec::with_capacity(below.len() / 4 + 1);
        let mut i = 0;
        let mut kids = [0u32; 8];
        while i < below.len() {
            let parent = below[i].0 >> 3;
            let mut mask = 0u8;
            let mut n = 0;
            while i < below.len() && below[i].0 >> 3 == parent {
                mask |= 1 << (below[i].0 & 7);
                kids[n] = below[i].1;
                n += 1;
                i += 1;
            }
            out.push((parent, self.node(level, ChildMask(mask), &kids[..n])));
        }
        out
    }

    /// Reduces one region's voxels (its bricks in order, `(code >> 6, mask)`) up to
    /// `top_level`; returns its nodes there.
    fn region(&mut self, bricks: &[Vec<(u64, u64)>], top_level: u32) -> Vec<(u64, u32)> {
        let mut cur: Vec<(u64, u32)> =
            bricks.iter().flatten().map(|&(prefix, mask)| (prefix, self.brick(Brick(mask)))).collect();
        for level in (top_level..self.depth.brick_level()).rev() {
            cur = self.parents(level as usize, &cur);
        }
        cur
    }

    /// Builds the levels `0..top` above the nodes `roots` (`(Morton code at level top, id)`,
    /// in order) and hands over the DAG; an empty DAG when there are no roots.
    pub(crate) fn finish(mut self, roots: Vec<(u64, u32)>, top: u32, progress: &dyn Progress) -> Result<Dag> {
        if roots.is_empty() {
            return Ok(crate::Svo::build(&crate::VoxelSet::empty(self.depth)).reduce(crate::Reducer::Hash));
        }
        let mut cur = roots;
        for level in (0..top).rev() {
            if progress.cancelled() {
                return Err(Error::Cancelled);
            }
            cur = self.parents(level as usize, &cur);
        }
        debug_assert_eq!(cur.len(), 1, "one root");
        Ok(Dag::from_levels(NodeLevels::from_parts(self.depth, self.levels, self.bricks)))
    }

    /// The levels `from..` as a DAG of their own, of depth `D − from` (a region's, whose root is
    /// the one node at level `from`; the levels above are empty).
    pub(crate) fn into_subtree(mut self, from: u32) -> Result<Dag> {
        let depth = Depth::new(self.depth.get() - from)?;
        if self.bricks.is_empty() {
            return Ok(crate::Svo::build(&crate::VoxelSet::empty(depth)).reduce(crate::Reducer::Hash));
        }
        let levels = self.levels.split_off(from as usize);
        debug_assert_eq!(levels[0].len(), 1, "one root");
        Ok(Dag::from_levels(NodeLevels::from_parts(depth, levels, self.bricks)))
    }
}

/// The regions' roots: `(Morton code at the regions' level, id)`, in order.
type Roots = Vec<(u64, u32)>;

/// What [`stream_cells`] hands over besides its tables and the regions' roots: the voxels'
/// figures and attributes.
struct Streamed {
    voxels: u64,
    regions: usize,
    largest: usize,
    reduce_seconds: f64,
    colours: Vec<[u8; 3]>,
    normals: Vec<u16>,
}

impl Streamed {
    /// The build's result: `dag`, with `top_seconds` of reduction above the regions.
    fn with_dag(self, dag: Dag, top_seconds: f64, options: &StreamOptions) -> StreamedDag {
        StreamedDag {
            dag,
            voxels: self.voxels,
            regions: self.regions,
            largest_region_voxels: self.largest,
            reduce_seconds: self.reduce_seconds + top_seconds,
            colours: options.colours.then_some(self.colours),
            normals: options.normals.then_some(self.normals),
        }
    }
}

/// Builds the minimal DAG of a mesh region by region; polls `progress` for cancellation per
/// sub-cube and per region.
///
/// ```
/// use svdag_core::{Depth, GridFrame, Mesh, NoProgress, Reducer, StreamOptions, Svo, build_dag_streaming, voxelize};
/// let mesh = Mesh::from_parts("triangle", vec![[0.0, 0.0, 0.0], [1.0, 0.2, 0.0], [0.3, 1.0, 0.7]], vec![[0, 1, 2]])?;
/// let (frame, depth) = (GridFrame::enclosing(&mesh.bounds()), Depth::new(8)?);
/// let streamed = build_dag_streaming(&mesh, &frame, depth, &StreamOptions { region_bits: 7, ..Default::default() }, &NoProgress)?;
/// let in_memory = Svo::build(&voxelize(&mesh, &frame, depth, &NoProgress)?).reduce(Reducer::Hash);
/// assert_eq!(streamed.dag, in_memory);
/// # Ok::<(), svdag_core::Error>(())
/// ```
pub fn build_dag_streaming(
    mesh: &Mesh,
    frame: &GridFrame,
    depth: Depth,
    options: &StreamOptions,
    progress: &dyn Progress,
) -> Result<StreamedDag> {
    let binned = Binned::new(mesh, frame, depth);
    let region_bits = options.region_bits.max(binned.cell_bits()).min(depth.get());
    let (tables, roots, s) =
        stream_cells(mesh, &binned, depth, 0..binned.cell_count(), region_bits, options, progress)?;
    progress.begin(Stage::Reduce, 0);
    let top_start = web_time::Instant::now();
    let dag = tables.finish(roots, depth.get() - region_bits, progress)?;
    progress.finish(Stage::Reduce);
    Ok(s.with_dag(dag, top_start.elapsed().as_secs_f64(), options))
}

/// The minimal DAG of one region's voxels (the region at `level` whose Morton code there is
/// `index`), as a DAG of depth `D − level` of its own, streamed in sub-regions of
/// `options.region_bits` like [`build_dag_streaming`]; its ids are those a build of the
/// region's voxels alone gives (first occurrence in Morton order). `level` leaves the region at
/// least a cell (2^7 voxels) a side (the caller checks).
pub(crate) fn build_region_dag(
    mesh: &Mesh,
    frame: &GridFrame,
    depth: Depth,
    level: u32,
    index: u64,
    options: &StreamOptions,
    progress: &dyn Progress,
) -> Result<StreamedDag> {
    let d = depth.get();
    // Only the region's cells are binned (its corner and side in cells), so every binned cell is
    // one of the region's.
    let cell_bits = crate::voxelize::cell_bits(depth);
    debug_assert!(d - level >= cell_bits);
    let side = 1u32 << (d - level - cell_bits);
    let corner = crate::morton::decode(index).map(|c| c * side);
    let binned = Binned::within(mesh, frame, depth, Some((corner, corner.map(|c| c + side - 1))));
    let region_bits = options.region_bits.max(cell_bits).min(d - level);
    let cells = 0..binned.cell_count();
    let (mut tables, mut cur, s) = stream_cells(mesh, &binned, depth, cells, region_bits, options, progress)?;
    progress.begin(Stage::Reduce, 0);
    let top_start = web_time::Instant::now();
    for l in (level..d - region_bits).rev() {
        if progress.cancelled() {
            return Err(Error::Cancelled);
        }
        cur = tables.parents(l as usize, &cur);
    }
    let dag = tables.into_subtree(level)?;
    progress.finish(Stage::Reduce);
    Ok(s.with_dag(dag, top_start.elapsed().as_secs_f64(), options))
}

/// Voxelizes and reduces the cells `cells` of `binned` in regions of `2^region_bits` voxels a
/// side (runs of cells sharing their code at that level), in Morton order, into new tables; the
/// regions' roots are handed over for the levels above.
fn stream_cells(
    mesh: &Mesh,
    binned: &Binned,
    depth: Depth,
    cells: std::ops::Range<usize>,
    region_bits: u32,
    options: &StreamOptions,
    progress: &dyn Progress,
) -> Result<(Tables, Roots, Streamed)> {
    let top = depth.get() - region_bits;
    // Regions: runs of cells sharing the prefix at level `top`.
    let shift = 3 * (region_bits - binned.cell_bits());
    let mut regions: Vec<std::ops::Range<usize>> = Vec::new();
    let mut start = cells.start;
    for i in cells.start + 1..=cells.end {
        if i == cells.end || binned.cell_code(i) >> shift != binned.cell_code(start) >> shift {
            regions.push(start..i);
            start = i;
        }
    }
    let attributed = options.colours || options.normals;
    // With attributes each cell is two steps: its voxels, then their values.
    progress.begin(Stage::Voxelize, cells.len() as u64 * if attributed { 2 } else { 1 });
    let mut tables = Tables::new(depth);
    let mut roots: Vec<(u64, u32)> = Vec::new();
    let (mut voxels, mut largest) = (0u64, 0usize);
    let mut pending: Option<RegionVoxels> = None;
    let mut reduce_seconds = 0.0;
    let appearance = options.colours.then(|| crate::voxelize::SurfaceColours::new(mesh));
    let smooth = options.normals.then(|| crate::voxelize::SmoothNormals::new(mesh));
    let attribute = |t: usize| crate::voxelize::VoxelAttributes::of(appearance.as_ref(), smooth.as_ref(), t);
    let (mut colours, mut normals) = (Vec::new(), Vec::new());
    for k in 0..=regions.len() {
        if progress.cancelled() {
            return Err(Error::Cancelled);
        }
        let current = pending.take();
        let (next, done) = rayon::join(
            || {
                regions.get(k).map(|r| -> Result<RegionVoxels> {
                    if attributed {
                        binned.rasterize_attributed(r.clone(), progress, attribute)
                    } else {
                        Ok((binned.rasterize_bricks(r.clone(), progress)?, Vec::new()))
                    }
                })
            },
            || {
                current.map(|(bricks, attributes)| {
                    let t = web_time::Instant::now();
                    let roots = tables.region(&bricks, top);
                    let voxels: usize = bricks.iter().flatten().map(|&(_, m)| m.count_ones() as usize).sum();
                    (voxels, roots, attributes, t.elapsed().as_secs_f64())
                })
            },
        );
        if let Some((n, r, attributes, secs)) = done {
            reduce_seconds += secs;
            voxels += n as u64;
            largest = largest.max(n);
            roots.extend(r);
            if options.colours {
                colours.extend(attributes.iter().map(|a| a.0));
            }
            if options.normals {
                normals.extend(attributes.iter().map(|a| a.1));
            }
        }
        pending = next.transpose()?;
    }
    progress.finish(Stage::Voxelize);
    let figures = Streamed { voxels, regions: regions.len(), largest, reduce_seconds, colours, normals };
    Ok((tables, roots, figures))
}
