//! The whole pipeline behind one call: any supported input in, its SVO and minimal DAG out.
//!
//! Inputs are recognised by extension: a mesh (`.obj`, `.gltf`, `.glb`, voxelized at a depth the
//! caller gives), an ooc_svo_builder triple (`.octree`) or an `.svdag` file. Each step is timed and
//! reported to a [`Progress`].

use crate::file::SvdagFile;
use crate::mesh::{Mesh, extension};
use crate::progress::{Progress, Stage};
use crate::stats::{Stats, Timings};
use crate::voxelize::{GridFrame, voxelize};
use crate::{Dag, Depth, Error, Reducer, Result, StructureKind, Svo, VoxelSet, WordBuffer, ooc};
use std::borrow::Cow;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The kind of an input file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InputKind {
    /// A triangle mesh: `.obj`, `.gltf`, `.glb`.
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
            Some("obj" | "gltf" | "glb") => Ok(InputKind::Mesh),
            Some("octree" | "octreenodes" | "octreedata") => Ok(InputKind::Octree),
            Some("svdag") => Ok(InputKind::Svdag),
            _ => Err(Error::UnsupportedFormat { path: path.to_owned() }),
        }
    }
}

/// Which construction a mesh takes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum BuildPath {
    /// Streaming when the depth (≥ [`STREAMING_DEPTH`]) or the memory estimate calls for it.
    #[default]
    Auto,
    /// Voxel set, SVO, then DAG, all in memory.
    InMemory,
    /// Region by region ([`crate::stream`]); no voxel set or SVO is kept.
    Streaming,
}

/// From this depth on, [`BuildPath::Auto`] streams.
pub const STREAMING_DEPTH: u32 = 12;

/// How to build.
#[derive(Clone, Copy, Debug, Default)]
pub struct BuildOptions {
    /// Voxelization depth for meshes; for other inputs, when given, it must match the file.
    pub depth: Option<Depth>,
    /// The reduction algorithm (the streaming path always hashes; the result is the same).
    pub reducer: Reducer,
    /// In memory, streaming, or whichever fits.
    pub path: BuildPath,
    /// Build even when the memory estimate exceeds the available memory.
    pub force: bool,
}

/// An input built into its structures.
#[derive(Clone, Debug)]
pub struct Model {
    /// The input path.
    pub input: PathBuf,
    /// What kind of file it was.
    pub kind: InputKind,
    /// Where the grid sits in world space.
    pub frame: GridFrame,
    /// The voxels, when the input gave them directly (meshes, octrees, SVO files).
    pub voxels: Option<VoxelSet>,
    /// The SVO, when it was built or loaded.
    pub svo: Option<Svo>,
    /// The minimal DAG.
    pub dag: Dag,
    /// The DAG's word buffer.
    pub dag_buffer: WordBuffer,
    /// Step timings.
    pub timings: Timings,
}

impl Model {
    /// The depth.
    pub fn depth(&self) -> Depth {
        self.dag.depth()
    }

    /// Per-level statistics.
    pub fn stats(&self) -> Stats {
        Stats::of_dag(self.input.display().to_string(), &self.dag, self.timings)
    }

    /// The voxel set: given, or expanded from the DAG.
    pub fn voxel_set(&self) -> Cow<'_, VoxelSet> {
        match &self.voxels {
            Some(v) => Cow::Borrowed(v),
            None => Cow::Owned(self.dag_buffer.expand()),
        }
    }

    /// The SVO: built or loaded, or rebuilt from the expanded DAG.
    pub fn svo(&self) -> Cow<'_, Svo> {
        match &self.svo {
            Some(s) => Cow::Borrowed(s),
            None => Cow::Owned(Svo::build(&self.voxel_set())),
        }
    }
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

/// Loads `path` and builds its SVO and minimal DAG.
pub fn build(path: impl AsRef<Path>, options: &BuildOptions, progress: &dyn Progress) -> Result<Model> {
    let path = path.as_ref();
    let kind = InputKind::of(path)?;
    let mut t = Timings::default();
    let check_depth = |found: Depth| match options.depth {
        Some(d) if d != found => {
            Err(Error::DepthMismatch { path: path.to_owned(), requested: d.get(), found: found.get() })
        }
        _ => Ok(()),
    };
    let (frame, voxels, svo, dag) = match kind {
        InputKind::Mesh => {
            let depth = options.depth.ok_or_else(|| Error::DepthRequired { path: path.to_owned() })?;
            let mesh = timed(progress, Stage::Load, &mut t.load, || Mesh::load(path))?;
            return build_mesh_with(path, mesh, depth, options, progress, t);
        }
        InputKind::Octree => {
            let import = timed(progress, Stage::Load, &mut t.load, || ooc::import(path))?;
            check_depth(import.voxels.depth())?;
            let voxels = import.voxels;
            let svo = timed(progress, Stage::BuildSvo, &mut t.build_svo, || Ok(Svo::build(&voxels)))?;
            let dag = timed(progress, Stage::Reduce, &mut t.reduce, || Ok(svo.reduce(options.reducer)))?;
            (GridFrame::UNIT, Some(voxels), Some(svo), dag)
        }
        InputKind::Svdag => {
            let file = timed(progress, Stage::Load, &mut t.load, || SvdagFile::load(path))?;
            check_depth(file.buffer.depth())?;
            match file.buffer.kind() {
                StructureKind::Dag => {
                    let dag = timed(progress, Stage::BuildSvo, &mut t.build_svo, || Ok(file.buffer.decode_dag()?))?;
                    (file.frame, None, None, dag)
                }
                StructureKind::Svo => {
                    let svo = timed(progress, Stage::BuildSvo, &mut t.build_svo, || Ok(file.buffer.decode_svo()?))?;
                    let dag = timed(progress, Stage::Reduce, &mut t.reduce, || Ok(svo.reduce(options.reducer)))?;
                    (file.frame, None, Some(svo), dag)
                }
            }
        }
    };
    let dag_buffer = timed(progress, Stage::Encode, &mut t.encode, || WordBuffer::from_dag(&dag))?;
    Ok(Model { input: path.to_owned(), kind, frame, voxels, svo, dag, dag_buffer, timings: t })
}

/// Builds a mesh already in memory in memory (its load time, if any, in `timings`); `name`
/// labels it.
pub fn build_mesh(
    name: impl AsRef<Path>,
    mesh: Mesh,
    depth: Depth,
    reducer: Reducer,
    progress: &dyn Progress,
    timings: Timings,
) -> Result<Model> {
    let options = BuildOptions { depth: Some(depth), reducer, path: BuildPath::InMemory, force: true };
    build_mesh_with(name, mesh, depth, &options, progress, timings)
}

/// Builds a mesh already in memory, choosing the path as `options` say: the memory estimate is
/// checked first, and a build that would not fit stops at once with [`Error::MemoryEstimate`]
/// unless `options.force`.
pub fn build_mesh_with(
    name: impl AsRef<Path>,
    mesh: Mesh,
    depth: Depth,
    options: &BuildOptions,
    progress: &dyn Progress,
    timings: Timings,
) -> Result<Model> {
    let mut t = timings;
    let frame = GridFrame::enclosing(&mesh.bounds());
    let stream_options = crate::stream::StreamOptions::default();
    let est = crate::stream::estimate(&mesh, &frame, depth, stream_options.region_bits);
    let available = crate::stream::available_memory();
    let fits = |bytes: u64| available.is_none_or(|a| bytes <= a / 10 * 9);
    let streaming = match options.path {
        BuildPath::InMemory => false,
        BuildPath::Streaming => true,
        BuildPath::Auto => depth.get() >= STREAMING_DEPTH || available.is_some_and(|a| est.in_memory_bytes > a / 5 * 2),
    };
    let needed = if streaming { est.streaming_bytes } else { est.in_memory_bytes };
    if !options.force && !fits(needed) {
        return Err(Error::MemoryEstimate {
            path: if streaming { "streaming" } else { "in-memory" },
            what: format!("{} at {}³", name.as_ref().display(), depth.grid()),
            needed_mb: needed >> 20,
            available_mb: available.unwrap_or(0) >> 20,
        });
    }
    if streaming {
        let s = timed(progress, Stage::Voxelize, &mut t.voxelize, || {
            crate::stream::build_dag_streaming(&mesh, &frame, depth, &stream_options, progress)
        })?;
        drop(mesh);
        t.reduce = s.reduce_seconds * 1e3;
        let dag = s.dag;
        let dag_buffer = timed(progress, Stage::Encode, &mut t.encode, || WordBuffer::from_dag(&dag))?;
        return Ok(Model {
            input: name.as_ref().to_owned(),
            kind: InputKind::Mesh,
            frame,
            voxels: None,
            svo: None,
            dag,
            dag_buffer,
            timings: t,
        });
    }
    let reducer = options.reducer;
    let voxels = timed(progress, Stage::Voxelize, &mut t.voxelize, || voxelize(&mesh, &frame, depth, progress))?;
    drop(mesh);
    let svo = timed(progress, Stage::BuildSvo, &mut t.build_svo, || Ok(Svo::build(&voxels)))?;
    let dag = timed(progress, Stage::Reduce, &mut t.reduce, || Ok(svo.reduce(reducer)))?;
    let dag_buffer = timed(progress, Stage::Encode, &mut t.encode, || WordBuffer::from_dag(&dag))?;
    Ok(Model {
        input: name.as_ref().to_owned(),
        kind: InputKind::Mesh,
        frame,
        voxels: Some(voxels),
        svo: Some(svo),
        dag,
        dag_buffer,
        timings: t,
    })
}
