//! # svdag-core
//!
//! Sparse voxel octrees (SVO) and their lossless compression into minimal sparse voxel DAGs, the
//! structure of Kämpe, Sintorn and Assarsson, *High Resolution Sparse Voxel DAGs* (SIGGRAPH 2013),
//! in which identical subtrees are stored once.
//!
//! Data flows one way:
//! [`Mesh`] → [`voxelize()`] → [`VoxelSet`] (sorted Morton codes) → [`Svo`] → [`Dag`] →
//! [`WordBuffer`] (the GPU layout and the `.svdag` body) → [`SvdagFile`].
//! ooc_svo_builder's `.octree` files come in and go out through [`ooc`]; [`Stats`] gives the
//! per-level figures; [`pipeline::build`] runs everything for any input file.
//!
//! Conventions, defined once in [`types`]: root = level 0, depth `D` means a `2^D` grid and
//! voxels at level `D`; child slot `k = x | y << 1 | z << 2`; bricks are the 4³ nodes at level
//! `D − 2`, stored as 64-bit masks.
//!
//! ```
//! use svdag_core::{Depth, GridFrame, Mesh, NoProgress, Reducer, Stats, SvdagFile, Svo, Timings, WordBuffer, voxelize};
//!
//! // A tetrahedron, voxelized at 64³.
//! let positions = vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
//! let mesh = Mesh::from_parts("tetrahedron", positions, vec![[0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]])?;
//! let depth = Depth::new(6)?;
//! let frame = GridFrame::enclosing(&mesh.bounds());
//! let voxels = voxelize(&mesh, &frame, depth, &NoProgress)?;
//!
//! // SVO, then the minimal DAG.
//! let svo = Svo::build(&voxels);
//! let dag = svo.reduce(Reducer::Hash);
//! let stats = Stats::of_dag("tetrahedron", &dag, Timings::default());
//! assert_eq!(stats.voxels, voxels.len() as u64);
//! assert!(stats.dag.nodes < stats.svo.nodes);
//!
//! // Encode, check it is lossless, save.
//! let buffer = WordBuffer::from_dag(&dag)?;
//! assert_eq!(buffer.expand(), voxels);
//! let path = std::env::temp_dir().join(format!("svdag-doc-{}.svdag", std::process::id()));
//! SvdagFile { frame, voxels: stats.voxels, buffer }.save(&path)?;
//! assert_eq!(SvdagFile::load(&path)?.buffer, WordBuffer::from_dag(&dag)?);
//! # std::fs::remove_file(&path).ok();
//! # Ok::<(), svdag_core::Error>(())
//! ```
#![deny(missing_docs)]
#![forbid(unsafe_code)]

pub mod encode;
pub mod error;
pub mod file;
pub mod fsutil;
pub mod mesh;
pub mod morton;
pub mod ooc;
pub mod pipeline;
pub mod progress;
pub mod stats;
pub mod stream;
pub mod trace;
pub mod tree;
pub mod types;
pub mod voxelize;
pub mod voxels;

pub use encode::WordBuffer;
pub use error::{EncodingError, Error, OctreeProblem, Result, SvdagFileProblem};
pub use file::SvdagFile;
pub use mesh::Mesh;
pub use progress::{NoProgress, Progress, Stage};
pub use stats::{Stats, Timings};
pub use tree::{Dag, NodeLevels, Reducer, Svo};
pub use types::{Brick, ChildMask, Depth, NodeId, Octant, StructureKind};
pub use voxelize::{GridFrame, voxelize};
pub use voxels::VoxelSet;
