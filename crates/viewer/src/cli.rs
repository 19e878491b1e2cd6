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
use svdag_core::pipeline::{self, BuildOptions, InputKind, Model};
use svdag_core::{Depth, Progress as _, Reducer, Stats, StructureKind, Svo, VoxelSet, WordBuffer, fsutil, ooc};

/// The depth meshes are voxelized at unless `--depth` says otherwise (a 1024³ grid).
pub const DEFAULT_MESH_DEPTH: u32 = 10;

/// Sparse voxel octrees and DAGs: build, inspect, verify, export.
#[derive(Parser, Debug)]
#[command(name = "svdag", version, about, long_about = None)]
pub struct Cli {
    /// The command.
    #[command(subcommand)]
    pub command: Command,
    /// No progress bars.
    #[arg(long, short, global = true)]
    pub quiet: bool,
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
    match cli.command {
        Command::Build { input, output, structure } => build(&input, &output, structure, &bars),
        Command::Stats { input, json, voxels } => stats(&input, json, voxels.as_deref(), &bars),
        Command::Verify { input } => verify(&input, &bars),
        Command::Export { input, format: ExportFormat::Octree, output } => export(&input, &output, &bars),
    }?;
    Ok(ExitCode::SUCCESS)
}

fn load(input: &InputArgs, bars: &Bars) -> Result<Model> {
    let mut options = BuildOptions { depth: input.depth, reducer: input.reducer };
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
            Ok(pipeline::build_mesh(default_model::NAME, mesh, depth, input.reducer, bars, timings)?)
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
    let file = model.to_file(kind)?;
    file.save(output)?;
    let s = model.stats();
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
    let voxels: VoxelSet = model.voxel_set();
    let check = |what: &str| eprintln!("  ok  {what}");
    eprintln!("verifying {name}: {} voxels at {}³", voxels.len(), model.depth().grid());
    let svo = match &model.svo {
        Some(s) => s.clone(),
        None => Svo::build(&voxels),
    };
    let svo_buf = WordBuffer::from_svo(&svo)?;
    svo_buf.validate().context("the SVO encoding is invalid")?;
    check(&format!("SVO encoding valid ({} words, every node one parent)", svo_buf.words().len()));
    model.dag_buffer.validate().context("the DAG encoding is invalid")?;
    check(&format!(
        "DAG encoding valid ({} words, no two equal nodes in a level: minimal)",
        model.dag_buffer.words().len()
    ));
    ensure!(svo_buf.expand() == voxels, "expand(SVO) differs from the voxel set");
    check("expand(SVO) == voxel set");
    ensure!(model.dag_buffer.expand() == voxels, "expand(DAG) differs from the voxel set");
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
