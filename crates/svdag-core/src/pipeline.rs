//! The whole pipeline behind one call: any supported input in, its SVO and minimal DAG out.
//!
//! Inputs are recognised by extension: a mesh (`.obj`, `.gltf`, `.glb`, `.ply`, `.stl`, `.off`, voxelized at a depth the
//! caller gives), an ooc_svo_builder triple (`.octree`) or an `.svdag` file. Each step is timed and
//! reported to a [`Progress`].

use crate::budget::{self, MemoryBudget};
use crate::error::BudgetedWork;
use crate::file::SvdagFile;
use crate::mesh::{LoadedMesh, Mesh, extension};
use crate::progress::{BackgroundStage, Progress, Stage};
use crate::stats::{Stats, Timings};
use crate::voxelize::GridFrame;
use crate::{
    AttributeBuffer, Dag, Depth, EncodedColours, EncodedNormals, Error, Reducer, Result, StructureKind, Svo, Tdag,
    VoxelSet, WordBuffer, ooc,
};
use std::borrow::Cow;
use std::path::Path;
use web_time::Instant;

/// The kind of an input file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InputKind {
    /// A triangle mesh: `.obj`, `.gltf`, `.glb`, `.ply`, `.stl`, `.off`.
    Mesh,
    /// An ooc_svo_builder triple: `.octree` (or `.octreenodes` / `.octreedata`).
    Octree,
    /// An `.svdag` file.
    Svdag,
}

impl InputKind {
    /// The kind of `path`, by extension.
    pub fn of(path: &Path) -> Result<InputKind> {
        match extension(path).as_deref() {
            Some("obj" | "gltf" | "glb" | "ply" | "stl" | "off") => Ok(InputKind::Mesh),
            Some("octree" | "octreenodes" | "octreedata") => Ok(InputKind::Octree),
            Some("svdag") => Ok(InputKind::Svdag),
            _ => Err(Error::UnsupportedFormat { path: path.to_owned() }),
        }
    }
}

/// Which construction a mesh takes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum BuildPath {
    /// Streaming when the depth (≥ [`STREAMING_DEPTH`](crate::STREAMING_DEPTH)) or the memory
    /// estimate calls for it.
    #[default]
    Auto,
    /// Voxel set, SVO, then DAG, all in memory.
    InMemory,
    /// Region by region ([`build_dag_streaming`](crate::build_dag_streaming)); no voxel set or SVO
    /// is kept.
    Streaming,
}

/// Whether a mesh build makes voxel colours (issue 11).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ColourMode {
    /// Lossless colours when the mesh has any; a mesh whose material libraries or textures cannot
    /// be loaded gets none, with a note ([`Model::colour_note`]).
    #[default]
    Auto,
    /// No colours: material libraries and textures are not read.
    None,
    /// Lossless colours, required: a colour file that cannot be loaded is an error.
    Lossless,
    /// Lossy colours, required like [`ColourMode::Lossless`]: every voxel's colour moves by at
    /// most `max_error` a channel ([`quantize_colours`](crate::quantize_colours)), then the
    /// lossless codecs.
    Lossy {
        /// The largest change of a channel of a voxel's colour (the quality knob).
        max_error: u8,
    },
}

impl ColourMode {
    /// The default `max_error` of [`ColourMode::Lossy`].
    pub const DEFAULT_MAX_ERROR: u8 = 4;

    /// Whether colours are required (an error where they cannot be made).
    pub fn required(self) -> bool {
        matches!(self, ColourMode::Lossless | ColourMode::Lossy { .. })
    }
}

impl std::str::FromStr for ColourMode {
    type Err = crate::ParseError;
    fn from_str(s: &str) -> std::result::Result<Self, Self::Err> {
        match s {
            "auto" => Ok(ColourMode::Auto),
            "none" => Ok(ColourMode::None),
            "lossless" => Ok(ColourMode::Lossless),
            "lossy" => Ok(ColourMode::Lossy { max_error: ColourMode::DEFAULT_MAX_ERROR }),
            _ => Err(crate::ParseError::UnknownName {
                what: "colour mode",
                found: s.to_owned(),
                expected: "auto, none, lossless, lossy",
            }),
        }
    }
}

/// How to build.
#[derive(Clone, Copy, Debug, Default)]
pub struct BuildOptions {
    /// Voxelization depth for meshes; for other inputs, when given, it must match the file.
    pub depth: Option<Depth>,
    /// The reduction algorithm (the streaming path always hashes; the result is the same).
    pub reducer: Reducer,
    /// In memory, streaming, or whichever fits.
    pub path: BuildPath,
    /// Build even when the memory estimate exceeds the budget.
    pub force: bool,
    /// The memory budget builds are planned against.
    pub budget: MemoryBudget,
    /// Whether mesh builds make voxel colours.
    pub colours: ColourMode,
    /// Whether mesh builds make voxel normals (the mesh's smooth normals, 16 bits a voxel), which
    /// the tracer lights instead of the voxels' faces.
    pub normals: NormalMode,
    /// Where a mesh's grid lies: around the mesh's own box by default.
    pub frame: FrameOptions,
    /// The surface voxels only, or the inside of a closed mesh too.
    pub fill: Fill,
}

/// What of a mesh is voxelized (issue 12).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Fill {
    /// The voxels the surface touches (conservative).
    #[default]
    Surface,
    /// The surface voxels and every voxel whose centre is inside the closed mesh
    /// ([`fill_solid`](crate::fill_solid)); in-memory builds only, without colours or normals
    /// (inside voxels have no surface to take them from).
    Solid,
}

/// Where a mesh's voxel grid lies (issue 12), so that several meshes can share one.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FrameOptions {
    /// A world box to place the grid around instead of the mesh's bounds: the same cube rule
    /// ([`GridFrame::enclosing`]); meshes given the same box get the same grid, and triangles
    /// outside it set no voxels.
    pub bbox: Option<crate::Bounds>,
    /// The voxel edge in world units, instead of a depth ([`GridFrame::with_voxel_size`], around
    /// `bbox` or the mesh's bounds): meshes given the same size lie on one lattice.
    pub voxel_size: Option<f64>,
}

impl FrameOptions {
    /// The grid and depth for a mesh of `bounds` asked for at `depth`.
    pub fn resolve(&self, bounds: &crate::Bounds, depth: Option<Depth>) -> Result<(GridFrame, Option<Depth>)> {
        if let Some(b) = &self.bbox {
            let finite = b.min.iter().chain(&b.max).all(|c| c.is_finite());
            if !finite || (0..3).any(|k| b.max[k] < b.min[k]) {
                return Err(Error::BadGridFrame { why: "the box must be finite, its minimum at or below its maximum" });
            }
        }
        let bounds = self.bbox.as_ref().unwrap_or(bounds);
        match (self.voxel_size, depth) {
            (Some(_), Some(_)) => Err(Error::BadGridFrame { why: "give a depth or a voxel size, not both" }),
            (Some(size), None) => GridFrame::with_voxel_size(bounds, size).map(|(f, d)| (f, Some(d))),
            (None, depth) => Ok((GridFrame::enclosing(bounds), depth)),
        }
    }
}

/// Whether a mesh build makes voxel normals (issue 11), in memory or streaming. Files keep the
/// normals they store (an `.svdag` normal section, an `.octree` payload's non-zero
/// normals) whatever the mode; [`NormalMode::Required`] makes their absence an error.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum NormalMode {
    /// No normals made from meshes.
    #[default]
    None,
    /// Normals for meshes; files keep theirs.
    Auto,
    /// Normals, required: an input file without them is an error ([`Error::NoAttributes`]).
    Required,
}

/// An input built into its minimal DAG, with what the build kept on the way.
///
/// The DAG is held once, as its word buffer (the GPU layout and the `.svdag` body); the
/// statistics were taken from it when it was built.
#[derive(Clone, Debug)]
pub struct Model {
    kind: InputKind,
    frame: GridFrame,
    voxels: Option<VoxelSet>,
    svo: Option<Svo>,
    dag: WordBuffer,
    /// The statistics without the TDAG's figures.
    stats: Stats,
    /// The TDAG and the statistics with its figures, made from the DAG the first time either is
    /// asked for: a build that writes a DAG never pays for it (a seventh of a bunny 2048³ run, a
    /// fifth of the dragon's at 64K³ and most of its peak memory).
    tdag: std::sync::OnceLock<TdagPart>,
    /// The voxel colours, in voxel order, losslessly encoded.
    colours: Option<EncodedColours>,
    /// The voxel normals, in voxel order.
    normals: Option<EncodedNormals>,
    /// Why a mesh with colours was built without them ([`ColourMode::Auto`]).
    colour_note: Option<String>,
}

impl Model {
    pub(crate) fn new(
        name: String,
        kind: InputKind,
        frame: GridFrame,
        (voxels, svo): (Option<VoxelSet>, Option<Svo>),
        dag: Dag,
        mut timings: Timings,
        (budget, progress): (&MemoryBudget, &dyn Progress),
    ) -> Result<Model> {
        let buffer = encode_dag(&dag, &mut timings, progress)?;
        Model::with_buffer(name, kind, frame, (voxels, svo), (dag, buffer), timings, budget)
    }

    /// [`Model::new`] with the DAG's words already encoded ([`encode_dag`]).
    fn with_buffer(
        name: String,
        kind: InputKind,
        frame: GridFrame,
        (voxels, svo): (Option<VoxelSet>, Option<Svo>),
        (dag, buffer): (Dag, WordBuffer),
        timings: Timings,
        budget: &MemoryBudget,
    ) -> Result<Model> {
        let stats = Model::dag_stats(name, &frame, &dag, timings, budget)?;
        Ok(Model::with_stats(kind, frame, (voxels, svo), buffer, stats))
    }

    /// The statistics of a model of `dag` in `frame` (without the TDAG's figures), once its TDAG
    /// is known to fit `budget`.
    fn dag_stats(name: String, frame: &GridFrame, dag: &Dag, timings: Timings, budget: &MemoryBudget) -> Result<Stats> {
        // The TDAG is made later, when asked for, but whether it fits is known now: a DAG read
        // from a file may be far larger than what made it.
        let dag_nodes = dag.levels().interior_levels().iter().map(|l| l.len() as u64).sum::<u64>()
            + dag.levels().bricks().len() as u64;
        budget.check(BudgetedWork::Tdag, &name, budget::tdag_bytes(dag_nodes))?;
        let mut stats = Stats::without_tdag(name, dag, timings);
        stats.frame = crate::stats::FrameStats::of(frame, dag.depth());
        Ok(stats)
    }

    /// The model of the DAG words `buffer`, whose statistics ([`Model::dag_stats`]) are `stats`.
    fn with_stats(
        kind: InputKind,
        frame: GridFrame,
        (voxels, svo): (Option<VoxelSet>, Option<Svo>),
        buffer: WordBuffer,
        stats: Stats,
    ) -> Model {
        Model {
            kind,
            frame,
            voxels,
            svo,
            dag: buffer,
            stats,
            tdag: std::sync::OnceLock::new(),
            colours: None,
            normals: None,
            colour_note: None,
        }
    }

    /// The input's name, as given (the path, or the name a mesh was built under).
    pub fn name(&self) -> &str {
        &self.stats.input
    }

    /// What kind of input it was.
    pub fn kind(&self) -> InputKind {
        self.kind
    }

    /// Where the grid sits in world space.
    pub fn frame(&self) -> GridFrame {
        self.frame
    }

    /// The depth.
    pub fn depth(&self) -> Depth {
        self.dag.depth()
    }

    /// Per-level statistics and the build's timings. The first call (or the first
    /// [`Model::tdag_buffer`]) makes the TDAG, whose figures they hold, from the DAG: its time is
    /// the `tdag` timing.
    pub fn stats(&self) -> &Stats {
        &self.tdag_part().stats
    }

    /// The voxels (the statistics' `voxels`, without making the TDAG).
    pub fn voxel_count(&self) -> u64 {
        self.stats.voxels
    }

    /// The nodes of the structure `kind` (with the SVO's voxels and the DAG's one leaf, as the
    /// statistics count them); for the TDAG this makes it, as [`Model::stats`] does.
    pub fn structure_nodes(&self, kind: StructureKind) -> u64 {
        match kind {
            StructureKind::Dag => self.stats.dag.nodes,
            StructureKind::Svo => self.stats.svo.nodes,
            StructureKind::Tdag => self.stats().tdag.nodes,
        }
    }

    /// The TDAG and the statistics with its figures, made the first time they are asked for.
    fn tdag_part(&self) -> &TdagPart {
        self.tdag.get_or_init(|| TdagPart::new(&self.dag, &self.stats))
    }

    /// Changes the statistics, both with and without the TDAG's figures.
    fn update_stats(&mut self, change: impl Fn(&mut Stats)) {
        change(&mut self.stats);
        if let Some(part) = self.tdag.get_mut() {
            change(&mut part.stats);
        }
    }

    /// Records the time spent loading the mesh given to [`build_mesh`] (which cannot know it), in
    /// milliseconds, as the statistics' `load` timing.
    pub fn set_load_time(&mut self, ms: f64) {
        self.update_stats(|s| s.timings_ms.load = ms);
    }

    /// The voxel colours in voxel order (ascending Morton code: the order in which the DAG's
    /// voxels are counted), losslessly encoded; `None` for a build without colours.
    pub fn colours(&self) -> Option<&EncodedColours> {
        self.colours.as_ref()
    }

    /// The voxel normals in voxel order; `None` for a build without them.
    pub fn normals(&self) -> Option<&EncodedNormals> {
        self.normals.as_ref()
    }

    /// The attribute buffer that lets the tracer colour and light `structure`'s hits (one of this
    /// model's structures: its DAG, SVO or TDAG buffer); `None` for a build with neither colours
    /// nor normals.
    pub fn attribute_buffer(&self, structure: &WordBuffer) -> Result<Option<AttributeBuffer>> {
        AttributeBuffer::new_if_any(structure, self.colours.as_ref(), self.normals.as_ref())
    }

    /// Why the input's colours were left out under [`ColourMode::Auto`] (a colour file that
    /// cannot be loaded), for the user to read.
    pub fn colour_note(&self) -> Option<&str> {
        self.colour_note.as_deref()
    }

    /// The minimal DAG's word buffer.
    pub fn dag(&self) -> &WordBuffer {
        &self.dag
    }

    /// The minimal DAG's word buffer, by value.
    pub fn into_dag(self) -> WordBuffer {
        self.dag
    }

    /// The voxel set, when the build kept it (solid fills; other builds keep their SVO and DAG, and
    /// [`Model::voxel_set`] expands the DAG).
    pub fn kept_voxels(&self) -> Option<&VoxelSet> {
        self.voxels.as_ref()
    }

    /// Whether the build kept the SVO.
    pub fn has_svo(&self) -> bool {
        self.svo.is_some()
    }

    /// The voxel set: kept, or expanded from the DAG when that fits `budget`.
    pub fn voxel_set(&self, budget: &MemoryBudget) -> Result<Cow<'_, VoxelSet>> {
        match &self.voxels {
            Some(v) => Ok(Cow::Borrowed(v)),
            None => {
                let needed = budget::expansion_bytes(self.stats.voxels);
                budget.check(BudgetedWork::Expansion, self.name(), needed)?;
                Ok(Cow::Owned(self.dag.expand()))
            }
        }
    }

    /// The SVO: kept, or rebuilt from the DAG's voxels when that fits `budget`.
    pub fn svo(&self, budget: &MemoryBudget) -> Result<Cow<'_, Svo>> {
        match &self.svo {
            Some(s) => Ok(Cow::Borrowed(s)),
            None => {
                budget.check(BudgetedWork::SvoRebuild, self.name(), budget::svo_rebuild_bytes(&self.stats))?;
                Ok(Cow::Owned(Svo::build(&*self.voxel_set(&MemoryBudget::UNLIMITED)?)))
            }
        }
    }

    /// The transform-aware DAG's word buffer ([`Error::TooLargeForTdag`] when it would exceed its
    /// layout's limits: 2^27 words, 2^21 nodes in one class of a level).
    pub fn tdag_buffer(&self) -> Result<&WordBuffer> {
        self.tdag_part().buffer.as_ref().map_err(|&words| Error::TooLargeForTdag { words })
    }

    /// The SVO's word buffer (see [`Model::svo`]).
    pub fn svo_buffer(&self, budget: &MemoryBudget) -> Result<WordBuffer> {
        WordBuffer::from_svo(&*self.svo(budget)?)
    }

    /// Writes the voxel set as an ooc_svo_builder triple `BASE.octree`, `.octreenodes`,
    /// `.octreedata` (see [`export_octree`](crate::export_octree)), within `budget`.
    pub fn export_octree(&self, base: impl AsRef<Path>, budget: &MemoryBudget) -> Result<ooc::OctreeHeader> {
        budget.check(BudgetedWork::OctreeExport, self.name(), budget::octree_export_bytes(self.stats.voxels))?;
        let voxels = self.voxel_set(&MemoryBudget::UNLIMITED)?;
        if self.colours.is_none() && self.normals.is_none() {
            return ooc::export(&voxels, base);
        }
        // A payload file: each voxel's colour (white without colours) and normal (zero without).
        let payload: Vec<ooc::VoxelPayload> = (0..voxels.len() as u64)
            .map(|i| ooc::VoxelPayload {
                colour: self
                    .colours
                    .as_ref()
                    .and_then(|c| c.get(i))
                    .map_or([1.0; 3], |c| c.map(|x| f32::from(x) / 255.0)),
                normal: self.normals.as_ref().and_then(|n| n.get(i)).map_or([0.0; 3], crate::decode_normal),
            })
            .collect();
        ooc::export_with_payload(&voxels, &payload, base)
    }

    /// Writes the voxels as a NumPy `.npy` file: `(N, 3)` `uint32` coordinates, or with `dense` a
    /// boolean grid ([`export_npy`](crate::export_npy)), within `budget`.
    pub fn export_npy(&self, path: impl AsRef<Path>, dense: bool, budget: &MemoryBudget) -> Result<()> {
        crate::export_npy(&*self.voxel_set(budget)?, path, dense)
    }

    /// Writes the voxels as `.binvox` ([`export_binvox`](crate::export_binvox)) in the model's frame.
    pub fn export_binvox(&self, path: impl AsRef<Path>, budget: &MemoryBudget) -> Result<()> {
        crate::export_binvox(&*self.voxel_set(budget)?, &self.frame, path)
    }

    /// Writes the voxels, and their colours when the model has them, as a MagicaVoxel `.vox`
    /// ([`export_vox`](crate::export_vox)).
    pub fn export_vox(&self, path: impl AsRef<Path>, budget: &MemoryBudget) -> Result<()> {
        crate::export_vox(&*self.voxel_set(budget)?, self.colours.as_ref(), path)
    }

    /// The words of the structure `kind`: the DAG's, the SVO's ([`Model::svo_buffer`], within
    /// `budget`) or the TDAG's ([`Model::tdag_buffer`]).
    pub fn structure_buffer(&self, kind: StructureKind, budget: &MemoryBudget) -> Result<WordBuffer> {
        match kind {
            StructureKind::Dag => Ok(self.dag.clone()),
            StructureKind::Svo => self.svo_buffer(budget),
            StructureKind::Tdag => self.tdag_buffer().cloned(),
        }
    }

    /// The structure of `kind` as an `.svdag` file in the model's frame (a copy of the model's
    /// words and attributes: [`Model::into_file`] moves them).
    pub fn to_file(&self, kind: StructureKind, budget: &MemoryBudget) -> Result<SvdagFile> {
        SvdagFile::counted(self.frame, self.structure_buffer(kind, budget)?, self.stats.voxels)
            .with_attributes(self.colours.clone(), self.normals.clone())
    }

    /// [`Model::to_file`] by value: the DAG's or the TDAG's words and the attributes move into
    /// the file rather than being copied, so that writing a large model does not hold them twice.
    pub fn into_file(self, kind: StructureKind, budget: &MemoryBudget) -> Result<SvdagFile> {
        let buffer = match kind {
            StructureKind::Dag => self.dag,
            StructureKind::Svo => self.svo_buffer(budget)?,
            StructureKind::Tdag => {
                self.tdag_buffer()?;
                let part = self.tdag.into_inner().expect("made by tdag_buffer");
                part.buffer.expect("checked by tdag_buffer")
            }
        };
        SvdagFile::counted(self.frame, buffer, self.stats.voxels).with_attributes(self.colours, self.normals)
    }

    /// Gives the model its normals and their figures.
    pub(crate) fn set_normals(&mut self, normals: Option<EncodedNormals>) {
        let figures = normals.as_ref().map(crate::stats::NormalStats::of);
        self.update_stats(|s| s.normals = figures.clone());
        self.normals = normals;
    }

    /// Gives the model its colours and their figures (`psnr_db`: of lossy colours just made).
    pub(crate) fn set_colours(&mut self, colours: Option<EncodedColours>, psnr_db: Option<f64>) {
        let count_words = colours.as_ref().and_then(|_| crate::attribute_buffer::count_words_of(&self.dag));
        self.set_counted_colours(colours, psnr_db, count_words);
    }

    /// [`Model::set_colours`] with the words of the DAG's voxel counts already known
    /// ([`count_words_of`] of the model's DAG).
    ///
    /// [`count_words_of`]: crate::attribute_buffer::count_words_of
    fn set_counted_colours(&mut self, colours: Option<EncodedColours>, psnr_db: Option<f64>, count_words: Option<u64>) {
        let figures = colours
            .as_ref()
            .map(|c| crate::stats::ColourStats { psnr_db, ..crate::stats::ColourStats::counted(c, count_words) });
        self.update_stats(|s| s.colours = figures.clone());
        self.colours = colours;
    }
}

/// A model's TDAG ([`Model::tdag_buffer`]) and the statistics with its figures.
#[derive(Clone, Debug)]
struct TdagPart {
    /// The TDAG's words; the words it would need when they exceed its layout's limits (2^27
    /// words, 2^21 nodes in one class of a level).
    buffer: std::result::Result<WordBuffer, u64>,
    stats: Stats,
}

impl TdagPart {
    /// The TDAG of the DAG `dag` (decoded from its words: the model keeps no other copy) and
    /// `stats` with its figures; the `tdag` timing is this step's, encoding included.
    fn new(dag: &WordBuffer, stats: &Stats) -> TdagPart {
        let start = Instant::now();
        // The model's own words, encoded by `WordBuffer::encode`: they decode.
        let dag = dag.decode_dag().expect("a model's DAG words decode");
        let tdag = Tdag::from_dag(&dag);
        let buffer = match WordBuffer::from_tdag(&tdag) {
            Ok(words) => Ok(words),
            Err(Error::TooLargeForTdag { words }) => Err(words),
            Err(e) => unreachable!("the TDAG layout fails only for its size: {e}"),
        };
        let mut stats = stats.clone();
        stats.timings_ms.tdag = start.elapsed().as_secs_f64() * 1e3;
        stats.add_tdag(&tdag, buffer.as_ref().map_or_else(|&words| 4 * words, WordBuffer::bytes));
        TdagPart { buffer, stats }
    }
}

/// Encodes voxel colours as `mode` asks (lossy: quantised first) as the [`Stage::Attributes`]
/// stage, timing it into `t.colours`; the PSNR of lossy colours against the exact ones (`None`
/// when lossless or unchanged).
pub(crate) fn encode_attribute_colours(
    colours: Option<Vec<[u8; 3]>>,
    mode: ColourMode,
    t: &mut Timings,
    progress: &dyn Progress,
) -> (Option<EncodedColours>, Option<f64>) {
    let Some(c) = colours else { return (None, None) };
    progress.begin(Stage::Attributes, 0);
    let start = Instant::now();
    let (encoded, psnr) = match mode {
        ColourMode::Lossy { max_error } => {
            let q = crate::quantize_colours(&c, max_error);
            let psnr = Some(crate::colour_psnr(&c, &q)).filter(|p| p.is_finite());
            (crate::encode_colours(&q), psnr)
        }
        _ => (crate::encode_colours(&c), None),
    };
    t.colours = start.elapsed().as_secs_f64() * 1e3;
    progress.finish(Stage::Attributes);
    (Some(encoded), psnr)
}

/// The words of `dag`, timed as the [`Stage::Encode`] stage.
fn encode_dag(dag: &Dag, t: &mut Timings, progress: &dyn Progress) -> Result<WordBuffer> {
    timed(progress, Stage::Encode, &mut t.encode, || WordBuffer::encode(dag.levels(), StructureKind::Dag, progress))
}

/// [`Error::NoAttributes`] when `options` require colours or normals that the input (a file
/// that stores them, or not) does not have.
/// [`Error::DepthRequired`] for a mesh when `options` give neither a depth nor a voxel size,
/// before the mesh is read.
fn require_depth(path: &Path, options: &BuildOptions) -> Result<()> {
    if options.depth.is_none() && options.frame.voxel_size.is_none() {
        return Err(Error::DepthRequired { path: path.to_owned() });
    }
    Ok(())
}

/// [`Error::DepthMismatch`] when `options` ask for a depth other than the file's `found`.
fn check_depth(path: &Path, options: &BuildOptions, found: Depth) -> Result<()> {
    match options.depth {
        Some(d) if d != found => {
            Err(Error::DepthMismatch { path: path.to_owned(), requested: d.get(), found: found.get() })
        }
        _ => Ok(()),
    }
}

pub(crate) fn require_attributes(path: &Path, options: &BuildOptions, colours: bool, normals: bool) -> Result<()> {
    let missing = match (options.colours.required() && !colours, options.normals == NormalMode::Required && !normals) {
        (true, true) => "colours or normals",
        (true, false) => "colours",
        (false, true) => "normals",
        (false, false) => return Ok(()),
    };
    Err(Error::NoAttributes { path: path.to_owned(), missing })
}

fn timed<T>(progress: &dyn Progress, stage: Stage, slot: &mut f64, f: impl FnOnce() -> Result<T>) -> Result<T> {
    if progress.cancelled() {
        return Err(Error::Cancelled);
    }
    let t = Instant::now();
    // Voxelization announces itself, with its number of sub-cubes; other steps have no count.
    if stage != Stage::Voxelize {
        progress.begin(stage, 0);
    }
    let out = f()?;
    if stage != Stage::Voxelize {
        progress.finish(stage);
    }
    *slot = t.elapsed().as_secs_f64() * 1e3;
    Ok(out)
}

/// Loads `path` and builds its minimal DAG (and, on the way, its voxel set and SVO when the input
/// and the path taken give them). Polls `progress` for cancellation in every stage.
///
/// ```
/// use svdag_core::{BuildOptions, Depth, NoProgress, build};
/// let bunny = concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/fixtures/models/bunny.obj");
/// let options = BuildOptions { depth: Some(Depth::new(7)?), ..Default::default() };
/// let model = build(bunny, &options, &NoProgress)?;
/// assert!(model.stats().dag.bytes < model.stats().svo.bytes);
/// assert_eq!(model.dag().voxel_count(), model.stats().voxels);
/// # Ok::<(), svdag_core::Error>(())
/// ```
pub fn build(path: impl AsRef<Path>, options: &BuildOptions, progress: &dyn Progress) -> Result<Model> {
    let path = path.as_ref();
    let kind = InputKind::of(path)?;
    let name = path.display().to_string();
    let mut t = Timings::default();
    match kind {
        InputKind::Mesh => {
            let (mesh, note) = load_mesh(path, options, progress, &mut t.load)?;
            let mut model = build_loaded_mesh(name, mesh, options, progress)?;
            model.set_load_time(t.load);
            model.colour_note = model.colour_note.take().or(note);
            Ok(model)
        }
        InputKind::Octree => {
            // The import's bricks, not its voxel set (8 bytes a voxel): the SVO is built from them.
            let import =
                timed(progress, Stage::Load, &mut t.load, || ooc::import_bricks_within(path, &options.budget))?;
            check_depth(path, options, import.depth)?;
            let (depth, bricks) = (import.depth, import.bricks);
            // A payload file's colours and normals, as the options ask for them.
            let payload = import.payload.unwrap_or_default();
            let colours = (!payload.is_empty() && options.colours != ColourMode::None)
                .then(|| payload.iter().map(|p| p.colour.map(|c| (c.clamp(0.0, 1.0) * 255.0).round() as u8)).collect());
            let has_normals = payload.iter().any(|p| p.normal != [0.0; 3]);
            let normals: Option<Vec<u16>> =
                has_normals.then(|| payload.iter().map(|p| crate::encode_normal(p.normal.map(f64::from))).collect());
            drop(payload);
            require_attributes(path, options, colours.is_some(), normals.is_some())?;
            let svo =
                timed(progress, Stage::BuildSvo, &mut t.build_svo, || Svo::from_brick_parts(depth, &bricks, progress))?;
            drop(bricks);
            let dag =
                timed(progress, Stage::Reduce, &mut t.reduce, || svo.reduce_cancellable(options.reducer, progress))?;
            let (colours, psnr) = encode_attribute_colours(colours, options.colours, &mut t, progress);
            let mut model =
                Model::new(name, kind, GridFrame::UNIT, (None, Some(svo)), dag, t, (&options.budget, progress))?;
            model.set_colours(colours, psnr);
            model.set_normals(normals.map(|n| EncodedNormals::new(&n)));
            Ok(model)
        }
        InputKind::Svdag => {
            let file = timed(progress, Stage::Load, &mut t.load, || SvdagFile::load_within(path, &options.budget))?;
            from_svdag_file(name, file, options, t, progress)
        }
    }
}

/// A mesh file, with its colours as `options.colours` asks (`Auto`: without them, and a note
/// saying why, when they cannot be read), its textures left to decode; its load time into
/// `load_ms`.
pub(crate) fn load_mesh(
    path: &Path,
    options: &BuildOptions,
    progress: &dyn Progress,
    load_ms: &mut f64,
) -> Result<(LoadedMesh, Option<String>)> {
    require_depth(path, options)?;
    let mut note = None;
    let mesh = timed(progress, Stage::Load, load_ms, || {
        load_as_asked(
            options.colours,
            &mut note,
            || Mesh::load_pending_within(path, &options.budget),
            || Mesh::load_geometry_within(path, &options.budget).map(LoadedMesh::complete),
        )
    })?;
    Ok((mesh, note))
}

/// A mesh loaded by `coloured` (with its colours, its textures left to decode), or by `geometry`
/// (without them) where `mode` is `None`, or where it is `Auto` and the colours cannot be read (a
/// note saying why into `note`).
fn load_as_asked(
    mode: ColourMode,
    note: &mut Option<String>,
    coloured: impl FnOnce() -> Result<LoadedMesh>,
    geometry: impl FnOnce() -> Result<LoadedMesh>,
) -> Result<LoadedMesh> {
    match mode {
        ColourMode::None => geometry(),
        ColourMode::Lossless | ColourMode::Lossy { .. } => coloured(),
        ColourMode::Auto => match coloured() {
            Err(e) if e.is_colour_problem() => {
                *note = Some(format!("colours left out: {e}"));
                geometry()
            }
            other => other,
        },
    }
}

/// Builds OBJ text `obj` whose material libraries and textures come from `files`, by their paths
/// relative to the OBJ as written ([`Mesh::load_obj_with`]: a mesh embedded in a program, such as
/// the viewer's bundled model), `name` labelling it: what [`build`] does with an OBJ file, colours
/// as `options.colours` asks (`Auto`: without them, and a note saying why, when they cannot be
/// read), the textures decoded beside the first pass.
///
/// ```
/// use svdag_core::{BuildOptions, Depth, NoProgress, build_obj_with};
/// let obj = b"mtllib m.mtl\nusemtl red\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
/// let files = |name: &str| (name == "m.mtl").then(|| b"newmtl red\nKd 1 0 0\n".to_vec());
/// let options = BuildOptions { depth: Some(Depth::new(5)?), ..Default::default() };
/// let model = build_obj_with("m.obj", obj, &files, &options, &NoProgress)?;
/// assert!(model.colours().is_some());
/// # Ok::<(), svdag_core::Error>(())
/// ```
#[cfg(feature = "obj")]
pub fn build_obj_with(
    name: &str,
    obj: &[u8],
    files: &dyn Fn(&str) -> Option<Vec<u8>>,
    options: &BuildOptions,
    progress: &dyn Progress,
) -> Result<Model> {
    let path = Path::new(name);
    let (mut load_ms, mut note) = (0.0, None);
    let mesh = timed(progress, Stage::Load, &mut load_ms, || {
        load_as_asked(
            options.colours,
            &mut note,
            || Mesh::load_obj_pending_with(path, &mut &obj[..], files, &options.budget),
            || Mesh::load_obj_from(path, &mut &obj[..]).map(LoadedMesh::complete),
        )
    })?;
    let mut model = build_loaded_mesh(name.to_owned(), mesh, options, progress)?;
    model.set_load_time(load_ms);
    model.colour_note = model.colour_note.take().or(note);
    Ok(model)
}

/// [`budget::estimate`] of a mesh as loaded: the textures it waits for counted as decoded (their
/// texels from their headers).
fn estimate_loaded(loaded: &LoadedMesh, frame: &GridFrame, depth: Depth, region_bits: u32) -> budget::Estimate {
    let mut estimate = budget::estimate(&loaded.mesh, frame, depth, region_bits);
    estimate.texture_texels += loaded.pending_texels();
    estimate
}

/// [`load_mesh`], its textures decoded at once (for a build that has nothing to do meanwhile).
pub(crate) fn load_complete_mesh(
    path: &Path,
    options: &BuildOptions,
    progress: &dyn Progress,
    load_ms: &mut f64,
) -> Result<(Mesh, Option<String>)> {
    let (mut mesh, mut note) = load_mesh(path, options, progress, load_ms)?;
    let decoded = mesh.decode_textures(&options.budget);
    complete_appearance(&mut mesh, decoded, options.colours, &mut note)?;
    Ok((mesh.mesh, note))
}

/// `mesh`'s textures decoded and its appearance completed (`decoded`, from
/// [`LoadedMesh::decode_textures`]), as `mode` asks: under `Auto` a texture that will not decode
/// leaves the colours out (`false`), with a note saying why in `note`; otherwise it is the error.
/// `true` where the mesh keeps its colours.
fn complete_appearance(
    mesh: &mut LoadedMesh,
    decoded: Result<Vec<crate::Texture>>,
    mode: ColourMode,
    note: &mut Option<String>,
) -> Result<bool> {
    match decoded.and_then(|textures| mesh.install_textures(textures)) {
        Ok(()) => Ok(true),
        Err(e) if mode == ColourMode::Auto && e.is_colour_problem() => {
            let left_out = format!("colours left out: {e}");
            *note = Some(note.take().map_or(left_out.clone(), |n| format!("{n}; {left_out}")));
            mesh.drop_appearance();
            Ok(false)
        }
        Err(e) => Err(e),
    }
}

/// The model of an `.svdag` file already read (`t` holds its load time).
fn from_svdag_file(
    name: String,
    mut file: SvdagFile,
    options: &BuildOptions,
    mut t: Timings,
    progress: &dyn Progress,
) -> Result<Model> {
    let path = Path::new(&name).to_owned();
    let kind = InputKind::Svdag;
    check_depth(&path, options, file.buffer().depth())?;
    let frame = file.frame();
    let colours = file.take_colours().filter(|_| options.colours != ColourMode::None);
    let normals = file.take_normals();
    require_attributes(&path, options, colours.is_some(), normals.is_some())?;
    let mut model = match file.buffer().kind() {
        StructureKind::Dag => {
            let dag = timed(progress, Stage::BuildSvo, &mut t.build_svo, || Ok(file.buffer().decode_dag()?))?;
            drop(file);
            Model::new(name, kind, frame, (None, None), dag, t, (&options.budget, progress))?
        }
        StructureKind::Svo => {
            let svo = timed(progress, Stage::BuildSvo, &mut t.build_svo, || Ok(file.buffer().decode_svo()?))?;
            drop(file);
            let dag =
                timed(progress, Stage::Reduce, &mut t.reduce, || svo.reduce_cancellable(options.reducer, progress))?;
            Model::new(name, kind, frame, (None, Some(svo)), dag, t, (&options.budget, progress))?
        }
        StructureKind::Tdag => {
            // Back to the minimal DAG through the voxels (a TDAG stores fewer, symmetric nodes).
            let voxels = file.voxels();
            options.budget.check(BudgetedWork::Expansion, &name, budget::expansion_bytes(voxels))?;
            // Expansion and SVO in one timed step (two would leave only the second's time).
            let (voxels, svo) = timed(progress, Stage::BuildSvo, &mut t.build_svo, || {
                let voxels = file.buffer().expand();
                let svo = Svo::build_cancellable(&voxels, progress)?;
                Ok((voxels, svo))
            })?;
            drop(file);
            let dag =
                timed(progress, Stage::Reduce, &mut t.reduce, || svo.reduce_cancellable(options.reducer, progress))?;
            Model::new(name, kind, frame, (Some(voxels), Some(svo)), dag, t, (&options.budget, progress))?
        }
    };
    model.set_colours(colours, None);
    model.set_normals(normals);
    Ok(model)
}

/// Builds a file given as bytes, its format told by `name`'s extension (what a browser's file
/// picker hands over): meshes (`.obj` without its material library, `.ply`, `.stl`, `.off`,
/// self-contained `.glb` or `.gltf` with embedded buffers) at `options.depth`, and `.svdag`
/// files. An `.octree` needs its companion files: [`Error::UnsupportedFormat`].
///
/// ```
/// use svdag_core::{BuildOptions, Depth, NoProgress, build_bytes};
/// let off = b"OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 1 2\n3 0 1 3\n3 0 2 3\n3 1 2 3\n";
/// let options = BuildOptions { depth: Some(Depth::new(5)?), ..Default::default() };
/// let model = build_bytes("tetrahedron.off", off, &options, &NoProgress)?;
/// assert!(model.dag().contains([0, 0, 0]));
/// # Ok::<(), svdag_core::Error>(())
/// ```
pub fn build_bytes(name: &str, bytes: &[u8], options: &BuildOptions, progress: &dyn Progress) -> Result<Model> {
    let path = Path::new(name);
    let mut t = Timings::default();
    let budget = &options.budget;
    if InputKind::of(path)? == InputKind::Svdag {
        let file = timed(progress, Stage::Load, &mut t.load, || SvdagFile::from_bytes(path, bytes, budget))?;
        return from_svdag_file(name.to_owned(), file, options, t, progress);
    }
    require_depth(path, options)?;
    let mesh = timed(progress, Stage::Load, &mut t.load, || Mesh::load_bytes_within(path, bytes, budget))?;
    let mut model = build_mesh(name, mesh, options, progress)?;
    model.set_load_time(t.load);
    Ok(model)
}

/// Builds a mesh already in memory (`name` labels it) at `options.depth`, choosing the path with
/// [`plan_build`](crate::plan_build): the memory estimate is checked first, and a build that would
/// not fit stops at once with [`Error::OverBudget`] unless `options.force`.
///
/// ```
/// use svdag_core::{BuildOptions, Depth, Mesh, NoProgress, build_mesh};
/// let mesh = Mesh::from_parts("tri", vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 1.0]], vec![[0, 1, 2]])?;
/// let model = build_mesh("tri", mesh, &BuildOptions { depth: Some(Depth::new(6)?), ..Default::default() }, &NoProgress)?;
/// assert!(model.dag().contains([0, 0, 0]));
/// # Ok::<(), svdag_core::Error>(())
/// ```
pub fn build_mesh(
    name: impl Into<String>,
    mesh: Mesh,
    options: &BuildOptions,
    progress: &dyn Progress,
) -> Result<Model> {
    build_loaded_mesh(name.into(), LoadedMesh::complete(mesh), options, progress)
}

/// [`build_mesh`] of a mesh as loaded: textures that wait are decoded beside the first pass
/// (which needs the geometry alone), where the build keeps the colours.
fn build_loaded_mesh(
    name: String,
    mut loaded: LoadedMesh,
    options: &BuildOptions,
    progress: &dyn Progress,
) -> Result<Model> {
    let mesh = &loaded.mesh;
    let (frame, depth) = options.frame.resolve(&mesh.bounds(), options.depth)?;
    let depth = depth.ok_or_else(|| Error::DepthRequired { path: name.clone().into() })?;
    let mut t = Timings::default();
    let solid = options.fill == Fill::Solid;
    if solid && (options.colours.required() || options.normals == NormalMode::Required) {
        return Err(Error::SolidFill { path: name.into(), why: "a solid fill has no colours or normals" });
    }
    let mut coloured = mesh.appearance.is_some() && options.colours != ColourMode::None && !solid;
    let mut normals = options.normals != NormalMode::None && !solid;
    let region_bits = crate::stream::StreamOptions::default().region_bits;
    let geometry = estimate_loaded(&loaded, &frame, depth, region_bits);
    let plan = |c, n| {
        budget::plan_build(&name, geometry.with_attributes(c, n), depth, options.path, &options.budget, options.force)
    };
    let mut note = (solid
        && (mesh.appearance.is_some() && options.colours != ColourMode::None || options.normals != NormalMode::None))
        .then(|| {
            "colours and normals left out: a solid fill's inside voxels have no surface to take them from".to_owned()
        });
    let plan = match plan(coloured, normals) {
        // Attributes asked for by `Auto` are left out, with a note, when only they do not fit.
        Err(e @ Error::OverBudget { .. }) => {
            let keep_colours = coloured && options.colours.required();
            let keep_normals = normals && options.normals == NormalMode::Required;
            let dropped = (coloured && !keep_colours, normals && !keep_normals);
            match plan(keep_colours, keep_normals) {
                Ok(p) if dropped.0 || dropped.1 => {
                    let what = match dropped {
                        (true, true) => "colours and normals",
                        (true, false) => "colours",
                        _ => "normals",
                    };
                    note = Some(format!("{what} left out: the build fits the memory budget only without them ({e})"));
                    (coloured, normals) = (keep_colours, keep_normals);
                    p
                }
                _ => return Err(e),
            }
        }
        other => other?,
    };
    if plan.streaming && solid {
        return Err(Error::SolidFill { path: name.into(), why: "solid fills are built in memory only (--in-memory)" });
    }
    if !coloured {
        // Nothing reads it (its textures are not even decoded).
        loaded.drop_appearance();
    }
    if plan.streaming {
        // The textures decoded first (the streamed build's first pass is region by region),
        // counted in `voxelize`.
        let decode_start = Instant::now();
        if coloured {
            let decoded = loaded.decode_textures(&options.budget);
            coloured = complete_appearance(&mut loaded, decoded, options.colours, &mut note)?;
        }
        let decode_ms = decode_start.elapsed().as_secs_f64() * 1e3;
        let stream_options = crate::stream::StreamOptions { region_bits, colours: coloured, normals };
        let s = timed(progress, Stage::Voxelize, &mut t.voxelize, || {
            crate::stream::build_dag_streaming(&loaded.mesh, &frame, depth, &stream_options, progress)
        })?;
        t.voxelize += decode_ms;
        drop(loaded);
        t.reduce = s.reduce_seconds * 1e3;
        let (colours, psnr) = encode_attribute_colours(s.colours, options.colours, &mut t, progress);
        let mut model = Model::new(name, InputKind::Mesh, frame, (None, None), s.dag, t, (&options.budget, progress))?;
        model.set_colours(colours, psnr);
        model.set_normals(s.normals.map(|n| EncodedNormals::new(&n)));
        model.colour_note = note;
        return Ok(model);
    }
    // Geometry alone hands over its bricks, which the SVO is built from; with colours or normals
    // the bricks' triangles too, from which the voxels' attributes are computed while the SVO is
    // built and reduced (each side is parallel, and each fills the other's serial stretches).
    // The textures are decoded meanwhile (on one core, the other taking the pass's first cells;
    // Spot's took 7–8 ms before the pass, on one core of two).
    let (decoded, surface) = rayon::join(
        || coloured.then(|| loaded.decode_textures(&options.budget)),
        || {
            timed(progress, Stage::Voxelize, &mut t.voxelize, || {
                crate::voxelize::RasterizedSurface::new(&loaded.mesh, &frame, depth, (coloured, normals), progress)
            })
        },
    );
    let mut surface = surface?;
    if let Some(decoded) = decoded
        && !complete_appearance(&mut loaded, decoded, options.colours, &mut note)?
    {
        coloured = false;
        surface.leave_out_colours();
    }
    let mesh = &loaded.mesh;
    // The voxel set (8 bytes a voxel) is made for a solid fill only; the SVO is built from the
    // bricks, and a later export expands the DAG.
    let voxels = if solid {
        let t0 = Instant::now();
        let filled = crate::fill_solid(&name, mesh, &frame, &surface.voxel_set(), &options.budget)?;
        t.voxelize += t0.elapsed().as_secs_f64() * 1e3;
        Some(filled)
    } else {
        None
    };
    // The attributes' stage is shown (one stage at a time) once the structures are done, if it
    // is not. On one thread (in the browser) the join runs the attributes first, to their end, and
    // then the structures: it is shown from the start.
    let background = BackgroundStage::new(progress, Stage::Attributes, surface.attribute_steps());
    if rayon::current_num_threads() == 1 {
        background.show();
    }
    let (attributes, structures) = rayon::join(
        || -> Result<_> {
            let start = Instant::now();
            let values = surface.attributes(mesh, &background);
            // The colours' timing holds the values' computation and the encoding (which
            // `encode_attribute_colours` times alone; its stage is the background's, whose own
            // begin and finish are not passed on).
            let encoded = values.map(|(colours, normals)| {
                let mode = options.colours;
                let (colours, psnr) = encode_attribute_colours(colours, mode, &mut Timings::default(), &background);
                (colours, psnr, normals.map(|n| EncodedNormals::new(&n)), start.elapsed().as_secs_f64() * 1e3)
            });
            background.done();
            encoded
        },
        || -> Result<_> {
            // A solid fill's SVO is of the filled set; a surface's, of its bricks.
            let svo = timed(progress, Stage::BuildSvo, &mut t.build_svo, || match &voxels {
                Some(filled) => Svo::build_cancellable(filled, progress),
                None => Svo::from_brick_parts(depth, &surface.bricks, progress),
            })?;
            let dag =
                timed(progress, Stage::Reduce, &mut t.reduce, || svo.reduce_cancellable(options.reducer, progress))?;
            // The words, what the colours' counts will take of them and the statistics, while
            // the colours are still being computed (the timings are filled in after).
            let buffer = encode_dag(&dag, &mut t, progress)?;
            let count_words = coloured.then(|| crate::attribute_buffer::count_words_of(&buffer)).flatten();
            let stats = Model::dag_stats(name.clone(), &frame, &dag, Timings::default(), &options.budget)?;
            background.show();
            Ok((svo, buffer, stats, count_words))
        },
    );
    drop(surface);
    drop(loaded);
    let (colours, psnr, normals, colours_ms) = attributes?;
    let (svo, buffer, mut stats, count_words) = structures?;
    t.colours = colours_ms;
    stats.timings_ms = t;
    let mut model = Model::with_stats(InputKind::Mesh, frame, (voxels, Some(svo)), buffer, stats);
    model.set_counted_colours(colours, psnr, count_words);
    model.set_normals(normals);
    model.colour_note = note;
    Ok(model)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Mesh, NoProgress};

    /// A mesh whose textures wait is estimated as the mesh loaded whole.
    #[test]
    fn the_estimate_counts_the_textures_still_to_decode() {
        let spot = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/models/spot.obj");
        let budget = MemoryBudget::UNLIMITED;
        let loaded = Mesh::load_pending_within(&spot, &budget).unwrap();
        assert!(loaded.mesh.appearance.as_ref().is_some_and(|a| a.textures.is_empty()));
        let whole = Mesh::load_within(&spot, &budget).unwrap();
        let (frame, depth) = (GridFrame::enclosing(&whole.bounds()), Depth::new(9).unwrap());
        let estimate = estimate_loaded(&loaded, &frame, depth, 7);
        assert_eq!(estimate.texture_texels, 1024 * 1024);
        assert_eq!(estimate, budget::estimate(&whole, &frame, depth, 7));
        assert_eq!(loaded.finish(&budget).unwrap(), whole);
    }

    fn tetrahedron() -> Model {
        let mesh = Mesh::from_parts(
            "tetrahedron",
            vec![[0.0, 0.0, 0.0], [1.0, 0.1, 0.0], [0.2, 1.0, 0.1], [0.3, 0.2, 1.0]],
            vec![[0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]],
        )
        .unwrap();
        let options = BuildOptions { depth: Some(Depth::new(6).unwrap()), ..Default::default() };
        build_mesh("tetrahedron", mesh, &options, &NoProgress).unwrap()
    }

    /// A build makes no TDAG until its statistics or its words are asked for; then both agree with
    /// a TDAG made directly from the DAG.
    #[test]
    fn the_tdag_is_made_when_asked_for() {
        let mut model = tetrahedron();
        assert!(model.tdag.get().is_none(), "the build made the TDAG");
        let file = model.to_file(StructureKind::Dag, &MemoryBudget::UNLIMITED).unwrap();
        assert_eq!(model.structure_nodes(StructureKind::Dag), model.stats.dag.nodes);
        assert!(model.tdag.get().is_none(), "writing the DAG made the TDAG");
        let direct = Stats::of_dag("tetrahedron", &file.buffer().decode_dag().unwrap(), Timings::default());
        let stats = model.stats().clone();
        assert_eq!((stats.tdag, stats.levels.clone()), (direct.tdag, direct.levels));
        assert_eq!(model.tdag_buffer().unwrap().bytes(), stats.tdag.bytes);
        assert!(stats.timings_ms.tdag > 0.0);
        // Changes after the TDAG was made reach both sets of figures.
        model.set_load_time(12.5);
        assert_eq!(model.stats().timings_ms.load, 12.5);
        assert_eq!(model.stats.timings_ms.load, 12.5);
    }
}
