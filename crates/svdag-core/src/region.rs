//! Region builds and their merge: a build split into the sub-DAGs of disjoint regions (the map),
//! merged into the global minimal DAG (the reduce), after Kämpe et al. §4.
//!
//! - A **region** `i/N` ([`Region`], `N = 8^k`) is the `i`-th of the `N` aligned sub-cubes of the
//!   grid at level `k`, in Morton order: the node at level `k` whose Morton code there is `i`.
//!   Regions are at least 2^7 voxels a side (the voxelizer's cell), so `N ≤ 8^(D−7)`.
//! - A **part** ([`Part`], written by [`build_region`]) is the minimal DAG of one region's voxels
//!   as a DAG of depth `D − k` of its own, node ids in order of first occurrence in Morton order
//!   (what a build of the region's voxels alone gives), with the voxels' colours and normals in
//!   voxel order, the build's depth and grid frame, and a fingerprint of the input. Parts are
//!   deterministic: any machine with the input builds the same bytes.
//! - The **merge** ([`merge_parts`]) takes the parts in region order and looks up their bricks and
//!   nodes level by level in global tables that assign ids in order of first occurrence, as the
//!   single build does; nodes of a level arrive in the global Morton order (regions in order, each
//!   region's nodes in its own order), so the ids, and the DAG, are the single build's word for
//!   word. The levels above `k` are built from the regions' roots last. One part is held at a
//!   time: memory is the result plus one part.

use crate::budget::MemoryBudget;
use crate::file::{PART_WORDS, SvdagFile};
use crate::mesh::Mesh;
use crate::pipeline::{BuildOptions, ColourMode, InputKind, Model, NormalMode};
use crate::progress::{Progress, Stage};
use crate::stats::Timings;
use crate::stream::{StreamOptions, Tables};
use crate::voxelize::GridFrame;
use crate::{Dag, Depth, EncodedColours, EncodedNormals, Error, NodeId, Result, StructureKind, WordBuffer};
use std::path::{Path, PathBuf};

/// The smallest region side, as a power of two of voxels (the voxelizer's cell).
pub const MIN_REGION_BITS: u32 = 7;

/// One of the `8^k` aligned sub-cubes of the grid at level `k`, in Morton order (written `i/N`).
///
/// ```
/// use svdag_core::Region;
/// let r: Region = "5/64".parse()?;
/// assert_eq!((r.index(), r.count(), r.level()), (5, 64, 2));
/// assert!("3/10".parse::<Region>().is_err()); // 10 is not a power of 8
/// # Ok::<(), svdag_core::Error>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Region {
    level: u32,
    index: u64,
}

impl Region {
    /// The whole grid as one region (`0/1`).
    pub const WHOLE: Region = Region { level: 0, index: 0 };

    /// Region `index` of `count`; [`Error::BadRegion`] unless `count` is a power of 8 (up to
    /// `8^21`) and `index < count`.
    pub fn new(index: u64, count: u64) -> Result<Region> {
        let bad = |why| Error::BadRegion { region: format!("{index}/{count}"), why };
        if count == 0 || !count.is_power_of_two() || !count.trailing_zeros().is_multiple_of(3) {
            return Err(bad("the region count must be a power of 8 (1, 8, 64, 512, …)"));
        }
        if index >= count {
            return Err(bad("the region index must be below the count"));
        }
        Ok(Region { level: count.trailing_zeros() / 3, index })
    }

    /// Every region of `count`, in order.
    pub fn all(count: u64) -> Result<impl Iterator<Item = Region>> {
        let level = Region::new(0, count)?.level;
        Ok((0..count).map(move |index| Region { level, index }))
    }

    /// Its index `i`, its Morton code at its level.
    pub fn index(self) -> u64 {
        self.index
    }

    /// The number of regions `N` it is one of.
    pub fn count(self) -> u64 {
        1 << (3 * self.level)
    }

    /// Its level `k` (`N = 8^k`).
    pub fn level(self) -> u32 {
        self.level
    }

    /// [`Error::BadRegion`] when the region is smaller than [`MIN_REGION_BITS`] at `depth`.
    pub fn check_depth(self, depth: Depth) -> Result<()> {
        if depth.get() < self.level + MIN_REGION_BITS {
            return Err(Error::BadRegion {
                region: self.to_string(),
                why: "regions must be at least 128 voxels a side: at depth D use at most 8^(D-7) regions",
            });
        }
        Ok(())
    }
}

impl std::fmt::Display for Region {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count())
    }
}

impl std::str::FromStr for Region {
    type Err = Error;
    fn from_str(s: &str) -> Result<Region> {
        let bad = || Error::BadRegion { region: s.to_owned(), why: "write a region as i/N, e.g. 3/64" };
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        Region::new(i.trim().parse().map_err(|_| bad())?, n.trim().parse().map_err(|_| bad())?)
    }
}

/// The minimal DAG of one region of a build, with what the merge needs to place it.
#[derive(Clone, Debug, PartialEq)]
pub struct Part {
    region: Region,
    depth: Depth,
    frame: GridFrame,
    fingerprint: u64,
    dag: Dag,
    voxels: u64,
    colours: Option<EncodedColours>,
    normals: Option<EncodedNormals>,
}

impl Part {
    /// Which region it is.
    pub fn region(&self) -> Region {
        self.region
    }

    /// The whole build's depth `D`.
    pub fn depth(&self) -> Depth {
        self.depth
    }

    /// The whole build's grid frame.
    pub fn frame(&self) -> GridFrame {
        self.frame
    }

    /// A fingerprint of the input (its positions and triangles) and of whether colours and
    /// normals were made: parts of different inputs are refused by the merge.
    pub fn fingerprint(&self) -> u64 {
        self.fingerprint
    }

    /// The region's minimal DAG, of depth `D − k` (empty for an empty region).
    pub fn dag(&self) -> &Dag {
        &self.dag
    }

    /// Voxels in the region.
    pub fn voxels(&self) -> u64 {
        self.voxels
    }

    /// The region's voxel colours in voxel order, losslessly encoded, when the build made them.
    pub fn colours(&self) -> Option<&EncodedColours> {
        self.colours.as_ref()
    }

    /// The region's voxel normals in voxel order, when the build made them.
    pub fn normals(&self) -> Option<&EncodedNormals> {
        self.normals.as_ref()
    }

    /// Writes the part file (an `.svdag` file of kind 3, `docs/formats.md`) atomically.
    pub fn save(&self, path: impl AsRef<Path>) -> Result<()> {
        let mut file = SvdagFile::new(self.frame, WordBuffer::from_dag(&self.dag)?)
            .with_attributes(self.colours.clone(), self.normals.clone())?;
        file.part = Some(self.part_words().to_vec());
        file.save(path)
    }

    /// Reads a part file within the budget of the environment ([`Part::load_within`]).
    pub fn load(path: impl AsRef<Path>) -> Result<Part> {
        Part::load_within(path, &MemoryBudget::from_environment())
    }

    /// Reads and checks a part file: everything an `.svdag` file is checked for, and that its
    /// part section names a region of its depth.
    pub fn load_within(path: impl AsRef<Path>, budget: &MemoryBudget) -> Result<Part> {
        let path = path.as_ref();
        let mut file = SvdagFile::load_part_within(path, budget)?;
        let words = file.part.take().expect("a part file has a part section");
        let (region, depth, fingerprint) = parse_part_section(path, file.buffer().depth(), &words)?;
        let (colours, normals) = (file.take_colours(), file.take_normals());
        let voxels = file.voxels();
        let frame = file.frame();
        let dag = file.into_buffer().decode_dag().map_err(Error::Encoding)?;
        Ok(Part { region, depth, frame, fingerprint, dag, voxels, colours, normals })
    }

    fn part_words(&self) -> [u32; PART_WORDS] {
        let (i, f) = (self.region.index, self.fingerprint);
        [self.depth.get(), self.region.level, i as u32, (i >> 32) as u32, f as u32, (f >> 32) as u32]
    }
}

/// A part's header, read without its body: what the merge checks a set of parts for.
#[derive(Clone, Debug, PartialEq)]
struct PartInfo {
    region: Region,
    depth: Depth,
    frame: GridFrame,
    fingerprint: u64,
    colours: bool,
    normals: bool,
}

/// The region, the build's depth and the fingerprint in the part section's words `w` of a part
/// whose body has depth `body_depth`.
fn parse_part_section(path: &Path, body_depth: Depth, w: &[u32]) -> Result<(Region, Depth, u64)> {
    let bad = |what| Error::SvdagFile { path: path.to_owned(), problem: crate::SvdagFileProblem::BadPart(what) };
    let depth = Depth::new(w[0]).map_err(|_| bad("the build's depth is out of range"))?;
    let index = u64::from(w[2]) | u64::from(w[3]) << 32;
    let level = w[1];
    if level > 21 || index >> (3 * level) != 0 {
        return Err(bad("the region index is not below 8^level"));
    }
    if level + body_depth.get() != depth.get() || body_depth.get() < MIN_REGION_BITS {
        return Err(bad("the body's depth is not the build's less the region's level"));
    }
    Ok((Region { level, index }, depth, u64::from(w[4]) | u64::from(w[5]) << 32))
}

impl PartInfo {
    fn read(path: &Path, budget: &MemoryBudget) -> Result<PartInfo> {
        let header = SvdagFile::read_part_header(path, budget)?;
        let (region, depth, fingerprint) = parse_part_section(path, header.depth, &header.words)?;
        Ok(PartInfo {
            region,
            depth,
            frame: header.frame,
            fingerprint,
            colours: header.colours,
            normals: header.normals,
        })
    }

    fn of(part: &Part) -> PartInfo {
        PartInfo {
            region: part.region,
            depth: part.depth,
            frame: part.frame,
            fingerprint: part.fingerprint,
            colours: part.colours.is_some(),
            normals: part.normals.is_some(),
        }
    }
}

/// The fingerprint of a build's input: CRC-32s of its positions and of its triangles, with
/// whether colours and normals are made in the top bits of the second.
fn fingerprint(mesh: &Mesh, colours: bool, normals: bool) -> u64 {
    let mut p = crc32fast::Hasher::new();
    for v in &mesh.positions {
        for c in v {
            p.update(&c.to_le_bytes());
        }
    }
    let mut t = crc32fast::Hasher::new();
    for tri in &mesh.triangles {
        for i in tri {
            t.update(&i.to_le_bytes());
        }
    }
    let flags = u64::from(colours) | u64::from(normals) << 1;
    u64::from(p.finalize()) | (u64::from(t.finalize() >> 2) | flags << 30) << 32
}

/// Builds the part of `region` of a mesh already in memory (`name` labels it): the frame as
/// `options.frame` resolves it around the whole mesh, the depth `options.depth`, colours and
/// normals as `options` ask (colours lossless in the part; a lossy codec is applied by the
/// merge, over all voxels at once).
pub fn build_region_mesh(
    name: &str,
    mesh: &Mesh,
    options: &BuildOptions,
    region: Region,
    progress: &dyn Progress,
) -> Result<Part> {
    let (frame, depth) = options.frame.resolve(&mesh.bounds(), options.depth)?;
    let depth = depth.ok_or_else(|| Error::DepthRequired { path: name.into() })?;
    region.check_depth(depth)?;
    if options.fill == crate::Fill::Solid {
        return Err(Error::SolidFill { path: name.into(), why: "solid fills are built in memory only, not by region" });
    }
    let colours = mesh.appearance.is_some() && options.colours != ColourMode::None;
    let normals = options.normals != NormalMode::None;
    let stream = StreamOptions { colours, normals, ..StreamOptions::default() };
    let streamed = crate::stream::build_region_dag(mesh, &frame, depth, region.level, region.index, &stream, progress)?;
    Ok(Part {
        region,
        depth,
        frame,
        fingerprint: fingerprint(mesh, colours, normals),
        voxels: streamed.voxels,
        dag: streamed.dag,
        colours: streamed.colours.map(|c| crate::encode_colours(&c)),
        normals: streamed.normals.map(|n| EncodedNormals::new(&n)),
    })
}

/// Builds the part of `region` of the mesh file `path` ([`build_region_mesh`]; meshes only).
///
/// ```
/// use svdag_core::{BuildOptions, Depth, NoProgress, Region, build_region, merge_parts};
/// let bunny = concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/fixtures/models/bunny.obj");
/// let options = BuildOptions { depth: Some(Depth::new(8)?), ..Default::default() };
/// let dir = std::env::temp_dir().join(format!("svdag-region-doc-{}", std::process::id()));
/// std::fs::create_dir_all(&dir).expect("a scratch folder");
/// let mut paths = Vec::new();
/// for region in Region::all(8)? {
///     let path = dir.join(format!("part_{}.svdag", region.index()));
///     build_region(bunny, &options, region, &NoProgress)?.save(&path)?;
///     paths.push(path);
/// }
/// let merged = merge_parts(&paths, &options, &NoProgress)?;
/// let single = svdag_core::build(bunny, &options, &NoProgress)?;
/// assert_eq!(merged.dag(), single.dag());
/// # std::fs::remove_dir_all(&dir).ok();
/// # Ok::<(), svdag_core::Error>(())
/// ```
pub fn build_region(
    path: impl AsRef<Path>,
    options: &BuildOptions,
    region: Region,
    progress: &dyn Progress,
) -> Result<Part> {
    let path = path.as_ref();
    if InputKind::of(path)? != InputKind::Mesh {
        return Err(Error::BadRegion { region: region.to_string(), why: "region builds take a mesh input" });
    }
    let mesh = crate::pipeline::load_complete_mesh(path, options, progress, &mut 0.0)?;
    build_region_mesh(&path.display().to_string(), &mesh.0, options, region, progress)
}

/// Merges the part files `paths` (in any order) into the model of the whole build: the minimal
/// DAG equal word for word to the single build's, with its statistics (the TDAG's included),
/// colours (encoded as `options.colours` asks: lossless, or lossy over all voxels) and normals.
/// [`merge_part_files`] and [`MergedParts::into_model`]; see there for the checks.
pub fn merge_parts(paths: &[impl AsRef<Path>], options: &BuildOptions, progress: &dyn Progress) -> Result<Model> {
    merge_part_files(paths, options, progress)?.into_model(progress)
}

/// The whole build's minimal DAG and voxel attributes, merged from its parts, before any
/// statistics: what a file is written from without building the TDAG ([`MergedParts::into_file`])
/// or a [`Model`] is made of ([`MergedParts::into_model`]).
#[derive(Clone, Debug)]
pub struct MergedParts {
    name: String,
    frame: GridFrame,
    dag: Dag,
    colours: Option<Vec<[u8; 3]>>,
    normals: Option<Vec<u16>>,
    colour_mode: ColourMode,
    merge_ms: f64,
    /// The merge's budget, which the model's TDAG is made within.
    budget: MemoryBudget,
}

impl MergedParts {
    /// The merged minimal DAG.
    pub fn dag(&self) -> &Dag {
        &self.dag
    }

    /// The build's grid frame.
    pub fn frame(&self) -> GridFrame {
        self.frame
    }

    /// The model, with its statistics (which build the TDAG) and its colours encoded.
    pub fn into_model(self, progress: &dyn Progress) -> Result<Model> {
        let mut t = Timings { reduce: self.merge_ms, ..Timings::default() };
        let (colours, psnr) =
            crate::pipeline::encode_attribute_colours(self.colours, self.colour_mode, &mut t, progress);
        let mut model =
            Model::new(self.name, InputKind::Svdag, self.frame, (None, None), self.dag, t, (&self.budget, progress))?;
        model.set_colours(colours, psnr);
        model.set_normals(self.normals.map(|n| EncodedNormals::new(&n)));
        Ok(model)
    }

    /// The `.svdag` file of `kind` with the colours and normals. A DAG's or a TDAG's is made
    /// without the statistics (so a DAG's costs no TDAG); an SVO's goes through the model
    /// ([`MergedParts::into_model`], [`Model::into_file`] within `budget`), which rebuilds it.
    pub fn into_file(self, kind: StructureKind, budget: &MemoryBudget, progress: &dyn Progress) -> Result<SvdagFile> {
        let buffer = match kind {
            StructureKind::Dag => WordBuffer::from_dag(&self.dag)?,
            StructureKind::Tdag => WordBuffer::from_tdag(&crate::Tdag::from_dag(&self.dag))?,
            StructureKind::Svo => return self.into_model(progress)?.into_file(kind, budget),
        };
        drop(self.dag);
        let (colours, _) = crate::pipeline::encode_attribute_colours(
            self.colours,
            self.colour_mode,
            &mut Timings::default(),
            progress,
        );
        SvdagFile::new(self.frame, buffer).with_attributes(colours, self.normals.map(|n| EncodedNormals::new(&n)))
    }
}

/// Merges the part files `paths` (in any order) into the whole build's DAG and attributes.
/// Every part's header is checked first: [`Error::MissingParts`], [`Error::DuplicatePart`] and
/// [`Error::PartMismatch`] name the parts; then they are loaded one at a time, in region order,
/// so that memory is the result plus one part.
pub fn merge_part_files(
    paths: &[impl AsRef<Path>],
    options: &BuildOptions,
    progress: &dyn Progress,
) -> Result<MergedParts> {
    let start = web_time::Instant::now();
    let mut infos: Vec<(PartInfo, PathBuf)> = Vec::with_capacity(paths.len());
    for p in paths {
        let p = p.as_ref();
        infos.push((PartInfo::read(p, &options.budget)?, p.to_owned()));
    }
    let Some((first, first_path)) = infos.first().cloned() else {
        return Err(Error::MissingParts { count: 0, missing: Vec::new(), more: 0 });
    };
    for (info, path) in &infos {
        let what = if info.region.level != first.region.level {
            Some("the region count")
        } else if info.depth != first.depth {
            Some("the depth")
        } else if info.frame != first.frame {
            Some("the grid frame")
        } else if info.fingerprint != first.fingerprint
            || (info.colours, info.normals) != (first.colours, first.normals)
        {
            Some("the input (or whether colours and normals were made)")
        } else {
            None
        };
        if let Some(what) = what {
            return Err(Error::PartMismatch { path: path.clone(), other: first_path.clone(), what });
        }
        if let Some(d) = options.depth.filter(|&d| d != info.depth) {
            return Err(Error::DepthMismatch { path: path.clone(), requested: d.get(), found: info.depth.get() });
        }
    }
    infos.sort_by_key(|(info, _)| info.region.index);
    for pair in infos.windows(2) {
        if pair[0].0.region == pair[1].0.region {
            return Err(Error::DuplicatePart {
                region: pair[0].0.region.to_string(),
                first: pair[0].1.clone(),
                second: pair[1].1.clone(),
            });
        }
    }
    let count = first.region.count();
    if infos.len() as u64 != count {
        // The first missing indices from the gaps between the parts given (never a walk over all
        // `count`, which may be 8^14).
        let mut missing = Vec::new();
        let mut next = 0u64;
        for index in infos.iter().map(|(i, _)| i.region.index).chain([count]) {
            missing.extend((next..index).take(MISSING_LISTED - missing.len()));
            next = index + 1;
            if missing.len() == MISSING_LISTED {
                break;
            }
        }
        let more = usize::try_from(count - infos.len() as u64 - missing.len() as u64).unwrap_or(usize::MAX);
        return Err(Error::MissingParts { count, missing, more });
    }
    crate::pipeline::require_attributes(&first_path, options, first.colours, first.normals)?;
    let mut merger = Merger::new(first.depth, first.region.level);
    let keep_colours = first.colours && options.colours != ColourMode::None;
    let (mut colours, mut normals) = (keep_colours.then(Vec::new), first.normals.then(Vec::new));
    progress.begin(Stage::Reduce, infos.len() as u64);
    for (info, path) in &infos {
        if progress.cancelled() {
            return Err(Error::Cancelled);
        }
        let part = Part::load_within(path, &options.budget)?;
        if PartInfo::of(&part) != *info {
            let what = "its contents (the file changed while the parts were merged)";
            return Err(Error::PartMismatch { path: path.clone(), other: path.clone(), what });
        }
        merger.add(&part);
        if let (Some(all), Some(c)) = (colours.as_mut(), part.colours()) {
            all.extend(c.decode());
        }
        if let (Some(all), Some(n)) = (normals.as_mut(), part.normals()) {
            all.extend((0..n.voxels()).map(|i| n.get(i).expect("in range")));
        }
        progress.advance(1);
    }
    let dag = merger.finish(progress)?;
    progress.finish(Stage::Reduce);
    Ok(MergedParts {
        name: format!("{} parts of {}", count, first_path.display()),
        frame: first.frame,
        dag,
        colours,
        normals,
        colour_mode: options.colours,
        merge_ms: start.elapsed().as_secs_f64() * 1e3,
        budget: options.budget,
    })
}

/// How many missing parts [`Error::MissingParts`] lists.
const MISSING_LISTED: usize = 16;

/// The global tables of a merge and the regions' roots so far.
struct Merger {
    tables: Tables,
    level: u32,
    roots: Vec<(u64, u32)>,
}

impl Merger {
    fn new(depth: Depth, level: u32) -> Merger {
        Merger { tables: Tables::new(depth), level, roots: Vec::new() }
    }

    /// Adds the next part (parts come in region order): its bricks, then its levels bottom up,
    /// each node's children translated to global ids through the level below's translation.
    fn add(&mut self, part: &Part) {
        let levels = part.dag.levels();
        if levels.bricks().is_empty() {
            return;
        }
        let mut below: Vec<u32> = levels.bricks().iter().map(|&b| self.tables.brick(b)).collect();
        let mut kids = [0u32; 8];
        for (local, level) in levels.interior_levels().iter().enumerate().rev() {
            let global = self.level as usize + local;
            below = (0..level.len() as u32)
                .map(|id| {
                    let children = level.children(NodeId(id));
                    for (k, c) in kids.iter_mut().zip(children) {
                        *k = below[c.0 as usize];
                    }
                    self.tables.node(global, level.mask(NodeId(id)), &kids[..children.len()])
                })
                .collect();
        }
        debug_assert_eq!(below.len(), 1, "a region has one root");
        self.roots.push((part.region.index, below[0]));
    }

    fn finish(self, progress: &dyn Progress) -> Result<Dag> {
        self.tables.finish(self.roots, self.level, progress)
    }
}
