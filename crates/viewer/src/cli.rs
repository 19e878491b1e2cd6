//! The command line: `build`, `stats`, `verify` and `export`.
//!
//! INPUT is a mesh (`.obj`, `.gltf`, `.glb`, voxelized at `--depth`), an ooc_svo_builder
//! `.octree` file or an `.svdag` file; left out, it is the bundled default model. Errors end the
//! process with a one-line message and a non-zero status, and no output file is left behind:
//! every file is written to a temporary name and renamed into place only when complete.

use crate::default_model;
use crate::progress::Bars;
use anyhow::{Context, Result, bail, ensure};
use clap::{Parser, Subcommand, ValueEnum};
use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use svdag_core::pipeline::{self, BuildOptions, BuildPath, InputKind, Model};
use svdag_core::trace::{AxisDir, Camera, ShadeMode, View};
use svdag_core::{Depth, Progress as _, Reducer, Stats, StructureKind, WordBuffer, fsutil, ooc};

/// The depth meshes are voxelized at unless `--depth` says otherwise (a 1024³ grid).
pub const DEFAULT_MESH_DEPTH: u32 = 10;

/// Sparse voxel octrees and DAGs: build, inspect, verify, export.
#[derive(Parser, Debug)]
#[command(name = "svdag", version, about, long_about = None)]
pub struct Cli {
    /// The command; without one, the viewer opens the bundled default model.
    #[command(subcommand)]
    pub command: Option<Command>,
    /// No progress bars.
    #[arg(long, short, global = true)]
    pub quiet: bool,
    /// Viewer: save a screenshot of the window here after --frames frames, then exit.
    #[arg(long, global = true, value_name = "PATH")]
    pub screenshot: Option<PathBuf>,
    /// Viewer: frames to render before the --screenshot.
    #[arg(long, global = true, default_value_t = 30)]
    pub frames: u32,
}

/// Arguments naming an input.
#[derive(clap::Args, Debug, Clone)]
pub struct InputArgs {
    /// A mesh (.obj, .gltf, .glb), an ooc .octree file or an .svdag file; the bundled default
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
    /// Build even when the memory estimate says it will not fit.
    #[arg(long)]
    pub force: bool,
}

impl InputArgs {
    fn options(&self) -> BuildOptions {
        let path = if self.streaming {
            BuildPath::Streaming
        } else if self.in_memory {
            BuildPath::InMemory
        } else {
            BuildPath::Auto
        };
        BuildOptions { depth: self.depth, reducer: self.reducer, path, force: self.force }
    }
}

/// Fails when `bytes` more would not fit in the available memory (a structure too large to
/// expand), naming both sizes.
fn ensure_fits(what: &str, bytes: u64) -> Result<()> {
    if let Some(available) = svdag_core::stream::available_memory() {
        ensure!(
            bytes <= available / 10 * 9,
            "{what} needs {} MB, but only {} MB are available",
            bytes >> 20,
            available >> 20
        );
    }
    Ok(())
}

/// A structure to write.
#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum StructureArg {
    /// The minimal DAG.
    Dag,
    /// The full SVO.
    Svo,
}

/// An export format.
#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum ExportFormat {
    /// ooc_svo_builder's `.octree` + `.octreenodes` + `.octreedata`.
    Octree,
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
    },
    /// Build the SVO and minimal DAG of INPUT and save one as an .svdag file.
    Build {
        /// The input.
        #[command(flatten)]
        input: InputArgs,
        /// The .svdag file to write.
        #[arg(long, short)]
        output: PathBuf,
        /// Which structure to save.
        #[arg(long, value_enum, default_value = "dag")]
        structure: StructureArg,
    },
    /// Print per-level SVO and DAG statistics.
    Stats {
        /// The input.
        #[command(flatten)]
        input: InputArgs,
        /// Print only the JSON object on stdout.
        #[arg(long)]
        json: bool,
        /// Also write the sorted voxel Morton codes to FILE (little-endian u64).
        #[arg(long, value_name = "FILE")]
        voxels: Option<PathBuf>,
    },
    /// Check that the structures are valid and lossless: validate both encodings, expand them and
    /// compare with the voxel set, compare both reducers.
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
        /// Base name: writes BASE.octree, BASE.octreenodes, BASE.octreedata.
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
    #[arg(long, value_parser = Camera::parse_perspective, conflicts_with = "ortho_axis", allow_hyphen_values = true)]
    pub camera: Option<Camera>,
    /// Orthographic camera along an axis (±x, ±y, ±z); with --size 2^D one pixel per voxel column.
    #[arg(long, allow_hyphen_values = true)]
    pub ortho_axis: Option<AxisDir>,
    /// What the pixels show.
    #[arg(long, default_value = "shaded")]
    pub mode: ShadeMode,
    /// Deepest level traversed (level of detail), 1..=D.
    #[arg(long)]
    pub max_level: Option<u32>,
    /// Ambient-occlusion rays per pixel (mode ao).
    #[arg(long, default_value_t = 8)]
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
    /// Frames timed with --timings.
    #[arg(long, default_value_t = 10)]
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

fn parse_depth(s: &str) -> Result<Depth, String> {
    let d: u32 = s.parse().map_err(|_| format!("{s:?} is not a whole number"))?;
    Depth::new(d).map_err(|e| e.to_string())
}

fn parse_reducer(s: &str) -> Result<Reducer, String> {
    s.parse()
}

/// Runs the command line given as `args` (program name first).
pub fn run(args: impl IntoIterator<Item = impl Into<OsString> + Clone>) -> Result<ExitCode> {
    let cli = match Cli::try_parse_from(args) {
        Ok(c) => c,
        Err(e) => {
            // Help and version go to stdout with status 0; usage errors to stderr with 2.
            let code = if e.use_stderr() { 2 } else { 0 };
            e.print().ok();
            return Ok(ExitCode::from(code));
        }
    };
    let bars = Bars::new(cli.quiet);
    let view = |path, depth| {
        crate::viewer::run(crate::viewer::ViewerOptions {
            path,
            depth,
            screenshot: cli.screenshot.clone(),
            frames: cli.frames,
            hide_timings: false,
        })
    };
    let Some(command) = cli.command else {
        view(None, None)?;
        return Ok(ExitCode::SUCCESS);
    };
    match command {
        Command::View { path, depth } => view(path, depth),
        Command::Build { input, output, structure } => build(&input, &output, structure, &bars),
        Command::Stats { input, json, voxels } => stats(&input, json, voxels.as_deref(), &bars),
        Command::Verify { input } => verify(&input, &bars),
        Command::Render(args) => render(&args, &bars),
        Command::Export { input, format: ExportFormat::Octree, output } => export(&input, &output, &bars),
    }?;
    Ok(ExitCode::SUCCESS)
}

fn load(input: &InputArgs, bars: &Bars) -> Result<Model> {
    let mut options = input.options();
    match &input.input {
        Some(path) if options.depth.is_none() && InputKind::of(path)? == InputKind::Mesh => {
            options.depth = Some(Depth::new(DEFAULT_MESH_DEPTH)?);
            pipeline::build(path, &options, bars).map_err(Into::into)
        }
        Some(path) => pipeline::build(path, &options, bars).map_err(Into::into),
        None => {
            let depth = match input.depth {
                Some(d) => d,
                None => Depth::new(default_model::DEPTH)?,
            };
            let t = std::time::Instant::now();
            let mesh = default_model::mesh()?;
            let timings = svdag_core::Timings { load: t.elapsed().as_secs_f64() * 1e3, ..Default::default() };
            Ok(pipeline::build_mesh_with(default_model::NAME, mesh, depth, &options, bars, timings)?)
        }
    }
}

fn input_name(input: &InputArgs) -> String {
    input.input.as_ref().map(|p| p.display().to_string()).unwrap_or_else(|| default_model::NAME.to_owned())
}

fn build(input: &InputArgs, output: &Path, structure: StructureArg, bars: &Bars) -> Result<()> {
    let model = load(input, bars)?;
    let kind = match structure {
        StructureArg::Dag => StructureKind::Dag,
        StructureArg::Svo => StructureKind::Svo,
    };
    let s = model.stats();
    let buffer = match kind {
        StructureKind::Dag => model.dag_buffer,
        StructureKind::Svo => {
            if model.svo.is_none() {
                ensure_fits("the SVO", s.svo.bytes * 3)?;
            }
            WordBuffer::from_svo(&model.svo())?
        }
    };
    let file = svdag_core::SvdagFile { frame: model.frame, voxels: s.voxels, buffer };
    file.save(output)?;
    eprintln!(
        "{}: {} voxels at {}³ → {} {} ({} nodes, {} bytes) written to {}",
        input_name(input),
        s.voxels,
        s.grid,
        kind.to_string().to_uppercase(),
        if kind == StructureKind::Dag { "(minimal)" } else { "" },
        if kind == StructureKind::Dag { s.dag.nodes } else { s.svo.nodes },
        file.buffer.bytes(),
        output.display()
    );
    Ok(())
}

fn stats(input: &InputArgs, json: bool, voxels_out: Option<&Path>, bars: &Bars) -> Result<()> {
    let model = load(input, bars)?;
    let mut s = model.stats();
    s.input = input_name(input);
    if let Some(path) = voxels_out {
        ensure_fits("the voxel list", s.voxels * 8)?;
        let voxels = model.voxel_set();
        fsutil::write_atomically(path, |w| {
            for chunk in voxels.codes().chunks(1 << 16) {
                let bytes: Vec<u8> = chunk.iter().flat_map(|c| c.to_le_bytes()).collect();
                w.write_all(&bytes)?;
            }
            Ok(())
        })?;
    }
    if json {
        println!("{}", s.to_json());
    } else {
        print_table(&s);
    }
    Ok(())
}

fn print_table(s: &Stats) {
    println!("{}: {} voxels in a {}³ grid (depth {})", s.input, s.voxels, s.grid, s.depth);
    println!("{:>6} {:>14} {:>14} {:>9}", "level", "SVO nodes", "DAG nodes", "SVO/DAG");
    for l in &s.levels {
        let ratio = if l.dag_nodes > 0 { l.svo_nodes as f64 / l.dag_nodes as f64 } else { 0.0 };
        println!("{:>6} {:>14} {:>14} {:>9.2}", l.level, l.svo_nodes, l.dag_nodes, ratio);
    }
    println!(
        "{:>6} {:>14} {:>14} {:>9.2}",
        "all",
        s.svo.nodes,
        s.dag.nodes,
        s.svo.nodes as f64 / s.dag.nodes.max(1) as f64
    );
    println!(
        "bytes: SVO {} ({:.2} bit/voxel), DAG {} ({:.2} bit/voxel), DAG/SVO {:.3}",
        s.svo.bytes,
        8.0 * s.svo.bytes as f64 / s.voxels.max(1) as f64,
        s.dag.bytes,
        s.dag_bits_per_voxel,
        s.dag_to_svo_bytes
    );
    let t = &s.timings_ms;
    println!(
        "time (ms): load {:.1}, voxelize {:.1}, build_svo {:.1}, reduce {:.1}, encode {:.1}",
        t.load, t.voxelize, t.build_svo, t.reduce, t.encode
    );
}

fn verify(input: &InputArgs, bars: &Bars) -> Result<()> {
    let model = load(input, bars)?;
    let name = input_name(input);
    let stats = model.stats();
    ensure_fits("verifying (voxel list, SVO and DAG)", stats.voxels * 24 + stats.svo.bytes * 2)?;
    let voxels = model.voxel_set();
    let check = |what: &str| eprintln!("  ok  {what}");
    eprintln!("verifying {name}: {} voxels at {}³", voxels.len(), model.depth().grid());
    let svo = model.svo();
    let svo_buf = WordBuffer::from_svo(&svo)?;
    svo_buf.validate().context("the SVO encoding is invalid")?;
    check(&format!("SVO encoding valid ({} words, every node one parent)", svo_buf.words().len()));
    model.dag_buffer.validate().context("the DAG encoding is invalid")?;
    check(&format!(
        "DAG encoding valid ({} words, no two equal nodes in a level: minimal)",
        model.dag_buffer.words().len()
    ));
    ensure!(svo_buf.expand() == *voxels, "expand(SVO) differs from the voxel set");
    check("expand(SVO) == voxel set");
    ensure!(model.dag_buffer.expand() == *voxels, "expand(DAG) differs from the voxel set");
    check("expand(DAG) == voxel set");
    let other = match input.reducer {
        Reducer::Hash => Reducer::Sort,
        Reducer::Sort => Reducer::Hash,
    };
    let other_buf = WordBuffer::from_dag(&svo.reduce(other))?;
    ensure!(other_buf == model.dag_buffer, "the {other:?} reducer gives a different DAG than {:?}", input.reducer);
    check("sort reducer == hash reducer, word for word");
    let decoded = WordBuffer::from_dag(&model.dag_buffer.decode_dag()?)?;
    ensure!(decoded == model.dag_buffer, "decode + encode of the DAG changes it");
    check("decode(DAG) re-encodes to the same words");
    if model.kind == InputKind::Svdag {
        let path = input.input.as_ref().expect("an .svdag input has a path");
        let file = svdag_core::SvdagFile::load(path)?;
        ensure!(
            file.voxels == voxels.len() as u64,
            "the header says {} voxels, the body holds {}",
            file.voxels,
            voxels.len()
        );
        let canonical = match file.buffer.kind() {
            StructureKind::Dag => model.dag_buffer.clone(),
            StructureKind::Svo => svo_buf.clone(),
        };
        if file.buffer != canonical {
            bail!("the file's {} is valid but not in canonical form", file.buffer.kind());
        }
        check("file header and body are canonical (checksum, voxel count, layout)");
    }
    println!(
        "{name}: verified ({} voxels, SVO {} B, DAG {} B)",
        voxels.len(),
        svo_buf.bytes(),
        model.dag_buffer.bytes()
    );
    Ok(())
}

fn export(input: &InputArgs, output: &Path, bars: &Bars) -> Result<()> {
    let model = load(input, bars)?;
    ensure_fits("the export (voxel list and levels)", model.stats().voxels * 40)?;
    let voxels = model.voxel_set();
    bars.begin(svdag_core::Stage::Write, 0);
    let header = ooc::export(&voxels, output)?;
    bars.finish(svdag_core::Stage::Write);
    let paths = ooc::OctreePaths::new(output);
    eprintln!(
        "{}: wrote {} ({} nodes, {} voxels, gridlength {})",
        input_name(input),
        paths.header.display(),
        header.n_nodes,
        voxels.len(),
        header.gridlength
    );
    Ok(())
}

fn render(args: &RenderArgs, bars: &Bars) -> Result<()> {
    let model = load(&args.input, bars)?;
    let depth = model.depth();
    if let Some(l) = args.max_level {
        ensure!((1..=depth.get()).contains(&l), "--max-level {l} is outside 1..={}", depth.get());
    }
    let buffer = match args.structure {
        StructureArg::Dag => model.dag_buffer.clone(),
        StructureArg::Svo => {
            if model.svo.is_none() {
                ensure_fits("the SVO", model.stats().svo.bytes * 3)?;
            }
            WordBuffer::from_svo(&model.svo())?
        }
    };
    let camera = match (args.camera, args.ortho_axis) {
        (Some(c), _) => c,
        (None, Some(axis)) => Camera::Ortho(axis),
        (None, None) => Camera::DEFAULT,
    };
    let mut view = View::new(camera, args.size.0, args.size.1, args.mode);
    view.max_level = args.max_level;
    view.ao_samples = args.ao_samples;
    let (frame, device, ms_per_frame, timing_kind) = if args.cpu {
        let start = std::time::Instant::now();
        let frame = svdag_core::trace::render(&buffer, &view);
        let ms = start.elapsed().as_secs_f64() * 1e3;
        let ms = if args.timings && args.frames > 1 {
            let mut times = vec![ms];
            for _ in 1..args.frames {
                let t = std::time::Instant::now();
                svdag_core::trace::render(&buffer, &view);
                times.push(t.elapsed().as_secs_f64() * 1e3);
            }
            times.sort_by(f64::total_cmp);
            times[times.len() / 2]
        } else {
            ms
        };
        (frame, format!("CPU reference tracer ({} threads)", rayon_threads()), ms, "wall time")
    } else {
        let gpu = svdag_gpu::Gpu::new().context("no GPU for rendering (try --cpu)")?;
        let words = svdag_gpu::GpuWords::upload(&gpu, &buffer)?;
        let renderer = svdag_gpu::Renderer::new(&gpu)?;
        let frame = renderer.render(&gpu, &words, &view)?.frame;
        let (ms, kind) = if args.timings {
            let t = renderer.time_frames(&gpu, &words, &view, args.frames)?;
            (t.median_ms, if t.timestamps { "GPU timestamps" } else { "wall time" })
        } else {
            (0.0, "")
        };
        (frame, gpu.adapter_name(), ms, kind)
    };
    svdag_gpu::save_png(&frame, &args.output)?;
    if let Some(path) = &args.hits {
        let bytes = frame.hits_file_bytes(depth);
        fsutil::write_atomically(path, |w| w.write_all(&bytes))?;
    }
    let hits = frame.hits.iter().filter(|h| h.is_hit()).count();
    eprintln!(
        "{}: {} {}×{} {} at {}³ on {device}: {hits} of {} pixels hit; wrote {}",
        input_name(&args.input),
        buffer.kind().to_string().to_uppercase(),
        view.width,
        view.height,
        args.mode.name(),
        depth.grid(),
        frame.hits.len(),
        args.output.display()
    );
    if args.timings {
        let rays = frame.ray_count(args.mode, view.ao_samples);
        println!(
            "{} {} {}x{} {}: {:.3} ms/frame ({timing_kind}, median of {}), {} rays/frame, {:.2} MRays/s, {} bytes on {}",
            buffer.kind(),
            args.mode.name(),
            view.width,
            view.height,
            device,
            ms_per_frame,
            args.frames,
            rays,
            rays as f64 / (ms_per_frame * 1e3),
            buffer.bytes(),
            if args.cpu { "the heap" } else { "the GPU" }
        );
    }
    Ok(())
}

fn rayon_threads() -> usize {
    std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1)
}
