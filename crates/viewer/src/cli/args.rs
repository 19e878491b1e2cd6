//! The argument types of the command line: each subcommand names only the flags it uses.

use clap::{Parser, Subcommand, ValueEnum};
use std::path::PathBuf;
use svdag_core::{
    AxisDir, BuildOptions, BuildPath, Camera, ColourMode, Depth, Reducer, Region, ShadeMode, StructureKind,
};

/// The depth meshes are voxelized at unless `--depth` says otherwise (a 1024³ grid).
pub const DEFAULT_MESH_DEPTH: u32 = 10;

/// Sparse voxel octrees and DAGs: build, inspect, verify, export, render, view.
#[derive(Parser, Debug)]
#[command(name = "svdag", version, about, long_about = None)]
pub struct Cli {
    /// The command; without one, the viewer opens the bundled default model.
    #[command(subcommand)]
    pub command: Option<Command>,
    /// No progress bars.
    #[arg(long, short, global = true)]
    pub quiet: bool,
    /// The viewer's scripted run (without a command).
    #[command(flatten)]
    pub script: ScriptArgs,
}

/// A scripted viewer run: a screenshot after some frames, then exit.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct ScriptArgs {
    /// Save a screenshot of the window here after --frames frames, then exit.
    #[arg(long, value_name = "PATH")]
    pub screenshot: Option<PathBuf>,
    /// Frames to render before the --screenshot (1..=10000).
    #[arg(long, default_value_t = 30, value_parser = clap::value_parser!(u32).range(1..=10_000))]
    pub frames: u32,
}

/// Arguments naming an input and how to build it.
#[derive(clap::Args, Debug, Clone)]
pub struct InputArgs {
    /// A mesh (.obj, .gltf, .glb, .ply, .stl, .off), an ooc .octree file or an .svdag file; the bundled default
    /// model when left out.
    pub input: Option<PathBuf>,
    /// Depth D of the voxel grid (2^D a side) for meshes [default: 10]; for other inputs, when
    /// given, it must match the file.
    #[arg(long, short, value_parser = parse_depth)]
    pub depth: Option<Depth>,
    /// DAG reduction algorithm.
    #[arg(long, default_value = "hash", value_parser = parse_reducer)]
    pub reducer: Reducer,
    /// Build meshes region by region (taken by itself from depth 12 on, or when the in-memory
    /// build would not fit).
    #[arg(long, conflicts_with = "in_memory")]
    pub streaming: bool,
    /// Build meshes in memory (voxel set and SVO), whatever the depth.
    #[arg(long)]
    pub in_memory: bool,
    /// Build even when the memory estimate exceeds the budget (SVDAG_MEMORY_BUDGET_MB, else 90 %
    /// of the available memory).
    #[arg(long)]
    pub force: bool,
    /// Voxel colours from the mesh's materials and textures: auto (lossless when the mesh has
    /// any and the build is in memory, else none, with a note), none, lossless (required), or
    /// lossy (required; see --colour-error).
    #[arg(long, default_value = "auto", value_parser = parse_colours)]
    pub colours: ColourMode,
    /// With --colours lossy: the largest change of a colour channel of any voxel (0–64) [default: 4].
    #[arg(long, value_name = "E", value_parser = clap::value_parser!(u8).range(0..=64))]
    pub colour_error: Option<u8>,
    /// Place a mesh's grid around this world box instead of the mesh's own
    /// (minx,miny,minz,maxx,maxy,maxz; the same cube rule), so that meshes given the same box
    /// share one grid.
    #[arg(long, value_name = "BOX", value_parser = parse_bbox, allow_hyphen_values = true)]
    pub bbox: Option<svdag_core::Bounds>,
    /// The voxel edge in world units, instead of --depth: the grid's origin snapped to a multiple
    /// of it, its depth the smallest that covers the box, so meshes given the same size line up.
    #[arg(long, value_name = "S", conflicts_with = "depth")]
    pub voxel_size: Option<f64>,
    /// surface: the voxels the surface touches; solid: those and every voxel whose centre is
    /// inside the closed mesh (parity along grid columns; an open mesh is an error; in memory,
    /// without colours or normals).
    #[arg(long, value_enum, default_value = "surface")]
    pub fill: FillArg,
    /// Voxel normals too (the mesh's smooth normals, 16 bits a voxel), which `render` lights
    /// instead of the voxels' faces.
    #[arg(long)]
    pub normals: bool,
}

impl InputArgs {
    /// The build options these arguments ask for (the budget from the environment); refused where
    /// `--colour-error` comes without `--colours lossy` ([`colour_mode`]).
    pub fn options(&self) -> Result<BuildOptions, &'static str> {
        let path = if self.streaming {
            BuildPath::Streaming
        } else if self.in_memory {
            BuildPath::InMemory
        } else {
            BuildPath::Auto
        };
        Ok(BuildOptions {
            depth: self.depth,
            reducer: self.reducer,
            path,
            force: self.force,
            colours: colour_mode(self.colours, self.colour_error)?,
            normals: if self.normals { svdag_core::NormalMode::Required } else { svdag_core::NormalMode::None },
            frame: svdag_core::FrameOptions { bbox: self.bbox, voxel_size: self.voxel_size },
            fill: match self.fill {
                FillArg::Surface => svdag_core::Fill::Surface,
                FillArg::Solid => svdag_core::Fill::Solid,
            },
            ..Default::default()
        })
    }
}

/// What of a mesh is voxelized.
#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum FillArg {
    /// The surface.
    Surface,
    /// The surface and the inside.
    Solid,
}

/// A structure to write.
#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum StructureArg {
    /// The minimal DAG.
    Dag,
    /// The full SVO.
    Svo,
    /// The transform-aware DAG (merged under the 48 symmetries of the cube).
    Tdag,
}

impl StructureArg {
    /// The structure kind.
    pub fn kind(self) -> StructureKind {
        match self {
            StructureArg::Dag => StructureKind::Dag,
            StructureArg::Svo => StructureKind::Svo,
            StructureArg::Tdag => StructureKind::Tdag,
        }
    }
}

/// An export format.
#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum ExportFormat {
    /// ooc_svo_builder's `.octree` + `.octreenodes` + `.octreedata`.
    Octree,
    /// NumPy `.npy`: an (N, 3) uint32 array of voxel coordinates.
    Npy,
    /// NumPy `.npy`: a dense (2^D, 2^D, 2^D) boolean grid indexed [x, y, z] (depth ≤ 10).
    NpyDense,
    /// binvox `.binvox` (run-length encoded; viewvox, trimesh, binvox-rw-py; depth ≤ 10).
    Binvox,
    /// MagicaVoxel `.vox`, with the colours as its palette (256³ models; depth ≤ 11).
    Vox,
}

/// The subcommands.
#[derive(Subcommand, Debug)]
pub enum Command {
    /// Open the viewer on a mesh, an .octree or an .svdag file (default: the bundled model).
    View {
        /// The file to open.
        path: Option<PathBuf>,
        /// Depth for meshes [default: 9].
        #[arg(long, short, value_parser = parse_depth)]
        depth: Option<Depth>,
        /// A scripted run.
        #[command(flatten)]
        script: ScriptArgs,
    },
    /// Build the SVO and minimal DAG of INPUT and save one as an .svdag file.
    Build {
        /// The input.
        #[command(flatten)]
        input: InputArgs,
        /// More inputs, built one after the other into the folder `-o DIR/` (one failure does
        /// not stop the others; the exit status says whether any failed).
        #[arg(value_name = "MORE")]
        more: Vec<PathBuf>,
        /// The .svdag file to write.
        #[arg(long, short)]
        output: PathBuf,
        /// Which structure to save.
        #[arg(long, value_enum, default_value = "dag")]
        structure: StructureArg,
        /// Print the statistics as one JSON object on stdout (as `stats --json`).
        #[arg(long)]
        json: bool,
        /// Build only region i of N (N a power of 8: the Morton-ordered sub-cubes of a level) and
        /// write it as a part file, which `svdag merge` combines with the other N - 1 (meshes).
        #[arg(long, value_name = "i/N", value_parser = parse_region, conflicts_with_all = ["more", "json", "structure"])]
        region: Option<Region>,
    },
    /// Merge the N part files of a region build (`build --region i/N`) into the whole model's
    /// .svdag file: the same file as the single build's, word for word.
    Merge {
        /// The part files, all N of them, in any order.
        #[arg(required = true, value_name = "PARTS")]
        parts: Vec<PathBuf>,
        /// The .svdag file to write.
        #[arg(long, short)]
        output: PathBuf,
        /// Which structure to save.
        #[arg(long, value_enum, default_value = "dag")]
        structure: StructureArg,
        /// The parts' colours (when they have them): auto or lossless (lossless), none, or lossy
        /// (see --colour-error), over all voxels at once as the single build does.
        #[arg(long, default_value = "auto", value_parser = parse_colours)]
        colours: ColourMode,
        /// With --colours lossy: the largest change of a colour channel of any voxel (0–64) [default: 4].
        #[arg(long, value_name = "E", value_parser = clap::value_parser!(u8).range(0..=64))]
        colour_error: Option<u8>,
        /// Print the statistics as one JSON object on stdout (as `stats --json`).
        #[arg(long)]
        json: bool,
    },
    /// Print per-level SVO and DAG statistics.
    Stats {
        /// The input.
        #[command(flatten)]
        input: InputArgs,
        /// More inputs, one after the other (with --json, one JSON object a line); one failure
        /// does not stop the others, the exit status says whether any failed.
        #[arg(value_name = "MORE")]
        more: Vec<PathBuf>,
        /// Print only the JSON object on stdout.
        #[arg(long)]
        json: bool,
        /// Also write the sorted voxel Morton codes to FILE (little-endian u64).
        #[arg(long, value_name = "FILE")]
        voxels: Option<PathBuf>,
    },
    /// Check that the structures are valid, lossless, minimal and canonical (svdag_core::verify).
    Verify {
        /// The input.
        #[command(flatten)]
        input: InputArgs,
    },
    /// Ray-trace the SVO or the DAG into a PNG (GPU, or the CPU reference tracer with --cpu).
    Render(Box<RenderArgs>),
    /// Export the voxel set for other tools.
    Export {
        /// The input.
        #[command(flatten)]
        input: InputArgs,
        /// Output format.
        #[arg(long, value_enum, default_value = "octree")]
        format: ExportFormat,
        /// octree: the base name (writes BASE.octree, BASE.octreenodes, BASE.octreedata); the
        /// others: the file (NAME.npy, NAME.binvox, NAME.vox).
        #[arg(long, short)]
        output: PathBuf,
    },
}

/// Arguments of `render`.
#[derive(clap::Args, Debug)]
pub struct RenderArgs {
    /// The input.
    #[command(flatten)]
    pub input: InputArgs,
    /// Which structure to trace (the image is the same; memory and speed differ).
    #[arg(long, value_enum, default_value = "dag")]
    pub structure: StructureArg,
    /// Image size, WxH or N for a square.
    #[arg(long, default_value = "512x512", value_parser = parse_size)]
    pub size: (u32, u32),
    /// Perspective camera in the unit cube: eye_x,eye_y,eye_z,target_x,target_y,target_z,up_x,up_y,up_z,fov_deg.
    #[arg(long, value_parser = parse_camera, conflicts_with = "ortho_axis", allow_hyphen_values = true)]
    pub camera: Option<Camera>,
    /// Orthographic camera along an axis (±x, ±y, ±z); with --size 2^D one pixel per voxel column.
    #[arg(long, allow_hyphen_values = true, value_parser = parse_axis)]
    pub ortho_axis: Option<AxisDir>,
    /// What the pixels show: shaded, normals, depth, steps, shadows, ao or albedo (shaded, shadows,
    /// ao and albedo show the voxels' colours when the build has them).
    #[arg(long, default_value = "shaded", value_parser = parse_mode)]
    pub mode: ShadeMode,
    /// Deepest level traversed (level of detail), 1..=D.
    #[arg(long)]
    pub max_level: Option<u32>,
    /// Ambient-occlusion rays per pixel (mode ao), 1..=256.
    #[arg(long, default_value_t = 8, value_parser = clap::value_parser!(u32).range(1..=256))]
    pub ao_samples: u32,
    /// The PNG to write.
    #[arg(long, short)]
    pub output: PathBuf,
    /// Also write the hits file: one little-endian u64 Morton code per pixel, u64::MAX for none.
    #[arg(long, value_name = "FILE")]
    pub hits: Option<PathBuf>,
    /// Render with the CPU reference tracer instead of the GPU.
    #[arg(long)]
    pub cpu: bool,
    /// Print the frame time (GPU timestamps where available, else wall time over repeated frames) and MRays/s.
    #[arg(long)]
    pub timings: bool,
    /// Frames timed with --timings, 1..=1000.
    #[arg(long, default_value_t = 10, value_parser = clap::value_parser!(u32).range(1..=1000))]
    pub frames: u32,
}

fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let parse = |x: &str| x.parse::<u32>().ok().filter(|&v| (1..=16384).contains(&v));
    let size = match s.split_once(['x', 'X']) {
        Some((w, h)) => parse(w).zip(parse(h)),
        None => parse(s).map(|n| (n, n)),
    };
    size.ok_or_else(|| format!("{s:?}: expected WxH or N, each 1..=16384"))
}

/// `--colours` with `--colour-error` applied; an error when `--colour-error` comes without lossy.
pub fn colour_mode(colours: ColourMode, colour_error: Option<u8>) -> Result<ColourMode, &'static str> {
    match (colours, colour_error) {
        (ColourMode::Lossy { .. }, Some(max_error)) => Ok(ColourMode::Lossy { max_error }),
        (_, Some(_)) => Err("--colour-error needs --colours lossy"),
        (mode, None) => Ok(mode),
    }
}

fn parse_region(s: &str) -> Result<Region, String> {
    s.parse().map_err(|e: svdag_core::Error| e.to_string())
}

fn parse_depth(s: &str) -> Result<Depth, String> {
    let d: u32 = s.parse().map_err(|_| format!("{s:?} is not a whole number"))?;
    Depth::new(d).map_err(|e| e.to_string())
}

fn parse_bbox(s: &str) -> Result<svdag_core::Bounds, String> {
    s.parse().map_err(|e: svdag_core::ParseError| e.to_string())
}

fn parse_colours(s: &str) -> Result<ColourMode, String> {
    s.parse().map_err(|e: svdag_core::ParseError| e.to_string())
}

fn parse_reducer(s: &str) -> Result<Reducer, String> {
    s.parse().map_err(|e: svdag_core::ParseError| e.to_string())
}

fn parse_mode(s: &str) -> Result<ShadeMode, String> {
    s.parse().map_err(|e: svdag_core::ParseError| e.to_string())
}

fn parse_axis(s: &str) -> Result<AxisDir, String> {
    s.parse().map_err(|e: svdag_core::ParseError| e.to_string())
}

fn parse_camera(s: &str) -> Result<Camera, String> {
    Camera::parse_perspective(s).map_err(|e| e.to_string())
}
