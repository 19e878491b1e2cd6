//! # svdag-core
//!
//! Sparse voxel octrees (SVO) and their lossless compression into minimal sparse voxel DAGs, the
//! structure of Kämpe, Sintorn and Assarsson, *High Resolution Sparse Voxel DAGs* (SIGGRAPH 2013),
//! in which identical subtrees are stored once.
//!
//! Data flows one way:
//! [`Mesh`] → [`voxelize()`] → [`VoxelSet`] (sorted Morton codes) → [`Svo`] → [`Dag`] →
//! [`WordBuffer`] (the GPU layout and the `.svdag` body) → [`SvdagFile`].
//! [`build`] runs all of it for any input file (and [`build_bytes`] for a file's bytes, as a browser
//! hands them over; `build_obj_with` for an OBJ and its files embedded in a program) and returns
//! a [`Model`]; [`verify`] checks one;
//! [`MemoryBudget`] decides what fits; [`render`] is the CPU twin of the GPU kernel.
//! ooc_svo_builder's `.octree` files come in and go out through [`import_octree`] and
//! [`export_octree`]; [`Stats`] gives the per-level figures.
//!
//! The re-exports below are the whole API. Conventions (`docs/conventions.md` in the repository):
//! root = level 0, depth `D` means a `2^D` grid with voxels at level `D`; child slot
//! `k = x | y << 1 | z << 2`; bricks are the 4³ nodes at level `D − 2`, stored as 64-bit masks.
//!
//! ```
//! use svdag_core::{BuildOptions, Depth, MemoryBudget, Mesh, NoProgress, SvdagFile, build_mesh, verify};
//!
//! // A tetrahedron, voxelized at 64³ into its minimal DAG.
//! let positions = vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
//! let mesh = Mesh::from_parts("tetrahedron", positions, vec![[0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]])?;
//! let options = BuildOptions { depth: Some(Depth::new(6)?), ..Default::default() };
//! let model = build_mesh("tetrahedron", mesh, &options, &NoProgress)?;
//! assert!(model.stats().dag.nodes < model.stats().svo.nodes);
//!
//! // Query it, walk its voxels, check it.
//! let dag = model.dag();
//! assert!(dag.contains([0, 0, 0]) && !dag.contains([40, 40, 40]));
//! assert_eq!(dag.voxels().count() as u64, model.stats().voxels);
//! assert!(verify(&model, None, &MemoryBudget::UNLIMITED)?.passed());
//!
//! // Save and load.
//! let path = std::env::temp_dir().join(format!("svdag-doc-{}.svdag", std::process::id()));
//! SvdagFile::new(model.frame(), dag.clone()).save(&path)?;
//! assert_eq!(SvdagFile::load(&path)?.buffer(), dag);
//! # std::fs::remove_file(&path).ok();
//! # Ok::<(), svdag_core::Error>(())
//! ```
//!
//! ## Cargo features
//!
//! - `obj` (default): Wavefront OBJ loading (positions and faces; a parser of its own).
//! - `gltf` (default): glTF 2.0 loading (through `gltf`, without its image decoders).
//!
//! Without either, [`Mesh::load`] reports [`MeshProblem::FormatDisabled`] for that format;
//! meshes can still be made with [`Mesh::from_parts`].
#![deny(missing_docs)]
#![deny(unsafe_code)] // One use, with its reason: `budget::advise_huge_pages`.

mod attribute_buffer;
mod binvox;
mod budget;
mod colours;
mod encode;
mod error;
mod file;
mod fsutil;
mod mesh;
mod morton;
mod normals;
mod npy;
mod ooc;
mod pipeline;
mod progress;
mod rank;
mod region;
mod solid;
mod stats;
mod stream;
mod symmetry;
mod tdag;
mod tdag_layout;
mod trace;
mod tree;
mod types;
mod verify;
mod vox;
mod voxelize;
mod voxels;
pub use attribute_buffer::{
    ATTRIBUTE_BUFFER_MAX_WORDS, ATTRIBUTE_DIRECTORY_WORDS, ATTRIBUTE_HEADER_WORDS, AttributeBuffer,
    RANK_TABLE_MAX_LEVEL, RANK_TABLE_VOXELS_PER_CELL, rank_table_level,
};
pub use binvox::{BINVOX_MAX_DEPTH, export_binvox};
pub use budget::{
    BUDGET_ENV, BuildPlan, Estimate, HEADROOM, Limit, MemoryBudget, STREAMING_DEPTH, estimate, plan_build,
};
pub use colours::{
    BLOCK_VOXELS, ColourCodec, EncodedColours, colour_psnr, encode_colours, encode_colours_with, quantize_colours,
};
pub use encode::{HEADER_MASK_BITS, Layout, Voxels, WordBuffer};
pub use error::{
    BudgetedWork, EncodingError, Error, GltfBufferProblem, GltfPrimitiveProblem, MeshProblem, OctreeHeaderProblem,
    OctreeProblem, ParseError, ResourceProblem, Result, SvdagFileProblem, TdagProblem, VoxelProblem,
};
pub use file::SvdagFile;
pub use fsutil::{remove_pending_outputs, write_atomically};
pub use mesh::{Appearance, Bounds, Material, Mesh, Texture, Wrap, decode_srgb, encode_srgb};
pub use morton::{decode as morton_decode, encode as morton_encode};
pub use normals::{EncodedNormals, NORMALS_RAW16, decode_normal, encode_normal, vertex_normals};
pub use npy::{NPY_DENSE_MAX_DEPTH, export_npy};
pub use ooc::{
    DATA_RECORD_BYTES, NODE_RECORD_BYTES, OctreeHeader, OctreeImport, OctreePaths, VoxelPayload,
    export as export_octree, export_with_payload as export_octree_with_payload, import as import_octree,
    import_within as import_octree_within, read_header as read_octree_header,
};
#[cfg(feature = "obj")]
pub use pipeline::build_obj_with;
pub use pipeline::{
    BuildOptions, BuildPath, ColourMode, Fill, FrameOptions, InputKind, Model, NormalMode, build, build_bytes,
    build_mesh,
};
pub use progress::{NoProgress, Progress, Stage};
pub use region::{
    MIN_REGION_BITS, MergedParts, Part, Region, build_region, build_region_mesh, merge_part_files, merge_parts,
};
pub use solid::fill_solid;
pub use stats::{ColourStats, FrameStats, LevelStats, NormalStats, Stats, StructureStats, Timings};
pub use stream::{StreamOptions, StreamedDag, build_dag_streaming};
pub use tdag::Tdag;
pub use tdag_layout::{
    TDAG_CLASS_BITS, TDAG_CLASS_MASKS, TDAG_CLASS_WORDS, TDAG_CLASSES, TDAG_DIRECTORY_WORDS, TDAG_LEVEL_WORDS,
    TDAG_MAX_CLASS_NODES, TDAG_MAX_WORDS, TDAG_SYMMETRY_BITS,
};
pub use trace::{AxisDir, Camera, Frame, Hit, Params, ShadeMode, View, ortho_projection, render, render_coloured};
pub use tree::{Dag, InteriorLevel, NodeLevels, Reducer, Svo};
pub use types::{Brick, ChildMask, Depth, Level, NodeId, Octant, StructureKind};
pub use verify::{Check, CheckKind, VerifyReport, verify};
pub use vox::{VOX_MAX_DEPTH, export_vox};
pub use voxelize::{GridFrame, voxelize, voxelize_coloured, voxelize_normals, voxelize_with_normals};
pub use voxels::VoxelSet;

/// The kernel twins and constants of the CPU tracer, for tests that diff them with the WGSL.
#[doc(hidden)]
pub use trace::kernel;
/// The exhaustive voxelizer the fast one is tested against.
#[doc(hidden)]
pub use voxelize::voxelize_reference;

/// What the unit tests share.
#[cfg(test)]
mod test_support {
    /// A small deterministic generator of `u64`s (xorshift64; `seed` not zero), for samples.
    pub(crate) fn xorshift(seed: u64) -> impl FnMut() -> u64 {
        let mut state = seed;
        move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        }
    }
}
