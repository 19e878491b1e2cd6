//! What each subcommand does, on top of svdag-core and svdag-gpu.

use super::args::{Cli, Command, ExportFormat, InputArgs, RenderArgs, ScriptArgs, StructureArg, colour_mode};
use crate::default_model;
use crate::progress::Bars;
use anyhow::{Context, Result, bail, ensure};
use std::path::{Path, PathBuf};
use svdag_core::{
    AttributeBuffer, Camera, Depth, InputKind, Limit, MemoryBudget, Model, OctreePaths, Progress as _, Stage, Stats,
    StructureKind, View,
};

/// Prints a line on stdout, returning the error (a closed pipe, say) instead of panicking.
macro_rules! out {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        writeln!(std::io::stdout().lock(), $($arg)*)
    }};
}

/// Runs a parsed command line.
pub(super) fn run(cli: Cli) -> Result<()> {
    let bars = Bars::new(cli.quiet);
    let view = |path: Option<PathBuf>, depth, script: ScriptArgs| {
        crate::viewer::run(crate::viewer::ViewerOptions {
            path,
            depth,
            screenshot: script.screenshot,
            frames: script.frames,
            hide_timings: false,
            trace_every_frame: false,
        })
    };
    let Some(command) = cli.command else {
        return view(None, None, cli.script);
    };
    match command {
        Command::View { path, depth, script } => view(path, depth, script),
        Command::Build { input, output, region: Some(region), .. } => build_part(&input, region, &output, &bars),
        Command::Build { input, more, output, structure, json, region: None } => {
            batch(&input, &more, |i, path| build(i, path, &output, structure, json, more.is_empty(), &bars))
        }
        Command::Merge { parts, output, structure, colours, colour_error, json } => {
            merge(&parts, &output, structure, colours, colour_error, json, &bars)
        }
        Command::Stats { input, more, json, voxels } => {
            if !more.is_empty() && voxels.is_some() {
                bail!("--voxels writes one file: give one input");
            }
            batch(&input, &more, |i, path| stats(i, path, json, more.is_empty(), voxels.as_deref(), &bars))
        }
        Command::Verify { input } => verify(&input, &bars),
        Command::Render(args) => render(&args, &bars),
        Command::Export { input, format: ExportFormat::Octree, output } => export(&input, &output, &bars),
        Command::Export { input, format, output } => {
            let (ext, what) = match format {
                ExportFormat::Npy | ExportFormat::NpyDense => ("npy", "NumPy arrays"),
                ExportFormat::Binvox => ("binvox", "binvox grids"),
                _ => ("vox", "MagicaVoxel models"),
            };
            ensure_extension(&output, ext, what)?;
            let model = load(&input, &bars)?;
            let budget = MemoryBudget::from_environment();
            bars.begin(Stage::Write, 0);
            match format {
                ExportFormat::Binvox => model.export_binvox(&output, &budget)?,
                ExportFormat::Vox => model.export_vox(&output, &budget)?,
                _ => model.export_npy(&output, format == ExportFormat::NpyDense, &budget)?,
            }
            bars.finish(Stage::Write);
            eprintln!("{}: wrote {} ({} voxels)", model.name(), output.display(), model.voxel_count());
            Ok(())
        }
    }
}

/// Fails unless `path` ends in `.ext` (any case): a file is never written under the extension of
/// another format.
fn ensure_extension(path: &Path, ext: &str, what: &str) -> Result<()> {
    let found = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    match found.as_deref() {
        Some(e) if e == ext => Ok(()),
        _ => bail!("{}: {what} are written as .{ext} files; name the output NAME.{ext}", path.display()),
    }
}

fn load(input: &InputArgs, bars: &Bars) -> Result<Model> {
    load_path(input, input.input.as_deref(), bars)
}

/// [`load`] of `path` (the bundled model for `None`) with the options of `input`.
fn load_path(input: &InputArgs, path: Option<&Path>, bars: &Bars) -> Result<Model> {
    let mut options = input.options().map_err(anyhow::Error::msg)?;
    default_depth(&mut options, path)?;
    match path {
        Some(path) => {
            let model = svdag_core::build(path, &options, bars)?;
            if let Some(note) = model.colour_note() {
                eprintln!("svdag: {}: {note}", model.name());
            }
            Ok(model)
        }
        None => Ok(default_model::build(&options, bars)?),
    }
}

/// Gives `options` the depth a mesh is built at when neither `--depth` nor `--voxel-size` is
/// given: [`super::DEFAULT_MESH_DEPTH`] for a mesh file, the bundled model's for `None`.
fn default_depth(options: &mut svdag_core::BuildOptions, path: Option<&Path>) -> Result<()> {
    if options.depth.is_some() || options.frame.voxel_size.is_some() {
        return Ok(());
    }
    match path {
        Some(path) if InputKind::of(path)? == InputKind::Mesh => {
            options.depth = Some(Depth::new(super::DEFAULT_MESH_DEPTH)?);
        }
        Some(_) => {}
        None => options.depth = Some(Depth::new(default_model::DEPTH)?),
    }
    Ok(())
}

/// Runs `one` on the input of `input` and on each of `more` (issue 12's batches): one failure
/// does not stop the others (each prints its error), and the run fails if any did.
fn batch(input: &InputArgs, more: &[PathBuf], one: impl Fn(&InputArgs, Option<&Path>) -> Result<()>) -> Result<()> {
    if more.is_empty() {
        return one(input, input.input.as_deref());
    }
    let paths: Vec<&Path> = input.input.iter().map(PathBuf::as_path).chain(more.iter().map(PathBuf::as_path)).collect();
    let failed = paths
        .iter()
        .filter(|p| match one(input, Some(p)) {
            Ok(()) => false,
            Err(e) => {
                eprintln!("svdag: error: {e:#}");
                true
            }
        })
        .count();
    if failed > 0 {
        bail!("{failed} of {} inputs failed", paths.len());
    }
    Ok(())
}

/// Where `build` writes `path`'s structure: `output` itself, or inside it when it is a folder
/// (it exists as one, or ends in `/`) as `STEM.svdag`; several inputs need a folder.
fn build_output(output: &Path, path: Option<&Path>, single: bool) -> Result<PathBuf> {
    let is_dir = output.is_dir() || output.as_os_str().to_string_lossy().ends_with('/');
    if !is_dir {
        ensure!(single, "{}: several inputs are built into a folder: give -o DIR/", output.display());
        return Ok(output.to_owned());
    }
    ensure!(output.is_dir(), "{}: the output folder does not exist", output.display());
    let stem = path.and_then(Path::file_stem).map_or_else(|| "spot".into(), |s| s.to_string_lossy().into_owned());
    Ok(output.join(format!("{stem}.svdag")))
}

fn build(
    input: &InputArgs,
    path: Option<&Path>,
    output: &Path,
    structure: StructureArg,
    json: bool,
    single: bool,
    bars: &Bars,
) -> Result<()> {
    let output = &build_output(output, path, single)?;
    ensure_extension(output, "svdag", "structures")?;
    let model = load_path(input, path, bars)?;
    let budget = MemoryBudget::from_environment();
    let kind = structure.kind();
    let summary = format!(
        "{}: {} voxels at {}³ → {}{} ({} nodes",
        model.name(),
        model.voxel_count(),
        model.depth().grid(),
        kind.to_string().to_uppercase(),
        if kind == StructureKind::Dag { " (minimal)" } else { "" },
        model.structure_nodes(kind),
    );
    // The statistics (and the TDAG they hold) only where they are printed; taken before the
    // model's words move into the file.
    let stats = json.then(|| model.stats().clone());
    let file = model.into_file(kind, &budget)?;
    bars.begin(Stage::Write, 0);
    file.save(output)?;
    bars.finish(Stage::Write);
    if let Some(stats) = stats {
        print_json(&stats, single)?;
    }
    eprintln!("{summary}, {} bytes) written to {}", file.buffer().bytes(), output.display());
    Ok(())
}

/// `build --region`: one region's part file.
fn build_part(input: &InputArgs, region: svdag_core::Region, output: &Path, bars: &Bars) -> Result<()> {
    ensure_extension(output, "svdag", "parts")?;
    if input.colour_error.is_some() {
        bail!(
            "--colour-error applies to the merge (`svdag merge --colours lossy --colour-error E`): parts keep lossless colours"
        );
    }
    let mut options = input.options().map_err(anyhow::Error::msg)?;
    if let svdag_core::ColourMode::Lossy { .. } = options.colours {
        options.colours = svdag_core::ColourMode::Lossless;
    }
    default_depth(&mut options, input.input.as_deref())?;
    let part = match input.input.as_deref() {
        Some(path) => svdag_core::build_region(path, &options, region, bars)?,
        None => svdag_core::build_region_mesh(default_model::NAME, &default_model::mesh()?, &options, region, bars)?,
    };
    bars.begin(Stage::Write, 0);
    part.save(output)?;
    bars.finish(Stage::Write);
    let levels = part.dag().levels();
    let nodes: usize = levels.interior_levels().iter().map(|l| l.len()).sum::<usize>() + levels.bricks().len();
    eprintln!(
        "{}: region {region} ({} voxels, {nodes} unique nodes at levels {}..{}) written to {}",
        input.input.as_deref().map_or(default_model::NAME.to_owned(), |p| p.display().to_string()),
        part.voxels(),
        region.level(),
        part.depth().get(),
        output.display()
    );
    Ok(())
}

/// `merge`: the parts of a region build into the whole model's file.
fn merge(
    parts: &[PathBuf],
    output: &Path,
    structure: StructureArg,
    colours: svdag_core::ColourMode,
    colour_error: Option<u8>,
    json: bool,
    bars: &Bars,
) -> Result<()> {
    ensure_extension(output, "svdag", "structures")?;
    let colours = colour_mode(colours, colour_error).map_err(anyhow::Error::msg)?;
    let options = svdag_core::BuildOptions { colours, ..Default::default() };
    let merged = svdag_core::merge_part_files(parts, &options, bars)?;
    let kind = structure.kind();
    // Statistics (and so the TDAG) only when asked for.
    let file = if json {
        let model = merged.into_model(bars)?;
        print_json(model.stats(), true)?;
        model.into_file(kind, &options.budget)?
    } else {
        merged.into_file(kind, &options.budget, bars)?
    };
    bars.begin(Stage::Write, 0);
    file.save(output)?;
    bars.finish(Stage::Write);
    eprintln!(
        "merged {} parts: {} voxels at {}³ → {} ({} bytes) written to {}",
        parts.len(),
        file.voxels(),
        file.buffer().depth().grid(),
        kind.to_string().to_uppercase(),
        file.buffer().bytes(),
        output.display()
    );
    Ok(())
}

/// The statistics as JSON: one object (`single`), or one object a line (a batch's JSON lines).
fn print_json(s: &Stats, single: bool) -> std::io::Result<()> {
    if single { out!("{}", s.to_json()) } else { out!("{}", serde_json::to_string(s).expect("stats serialise")) }
}

fn stats(
    input: &InputArgs,
    path: Option<&Path>,
    json: bool,
    single: bool,
    voxels_out: Option<&Path>,
    bars: &Bars,
) -> Result<()> {
    let model = load_path(input, path, bars)?;
    let s = model.stats();
    if let Some(path) = voxels_out {
        model.voxel_set(&MemoryBudget::from_environment())?.save_codes(path)?;
    }
    if json {
        print_json(s, single)?;
    } else {
        print_table(s)?;
    }
    Ok(())
}

fn print_table(s: &Stats) -> std::io::Result<()> {
    out!("{}: {} voxels in a {}³ grid (depth {})", s.input, s.voxels, s.grid, s.depth)?;
    out!("{:>6} {:>14} {:>14} {:>9} {:>14}", "level", "SVO nodes", "DAG nodes", "SVO/DAG", "TDAG nodes")?;
    for l in &s.levels {
        let ratio = if l.dag_nodes > 0 { l.svo_nodes as f64 / l.dag_nodes as f64 } else { 0.0 };
        out!("{:>6} {:>14} {:>14} {:>9.2} {:>14}", l.level, l.svo_nodes, l.dag_nodes, ratio, l.tdag_nodes)?;
    }
    out!(
        "{:>6} {:>14} {:>14} {:>9.2} {:>14}",
        "all",
        s.svo.nodes,
        s.dag.nodes,
        s.svo.nodes as f64 / s.dag.nodes.max(1) as f64,
        s.tdag.nodes
    )?;
    out!(
        "bytes: SVO {} ({:.2} bit/voxel), DAG {} ({:.2} bit/voxel), DAG/SVO {:.3}",
        s.svo.bytes,
        8.0 * s.svo.bytes as f64 / s.voxels.max(1) as f64,
        s.dag.bytes,
        s.dag_bits_per_voxel,
        s.dag_to_svo_bytes
    )?;
    out!(
        "TDAG {} bytes ({:.2} bit/voxel), TDAG/DAG {:.3}",
        s.tdag.bytes,
        8.0 * s.tdag.bytes as f64 / s.voxels.max(1) as f64,
        s.tdag.bytes as f64 / s.dag.bytes.max(1) as f64
    )?;
    if let Some(c) = &s.colours {
        let quality = c.psnr_db.map_or_else(|| "lossless".to_string(), |p| format!("lossy, PSNR {p:.1} dB"));
        let counts = c.dag_count_bytes.map_or_else(
            || "too many for the tracer".to_string(),
            |b| format!("+ {b} bytes of DAG voxel counts for the tracer"),
        );
        out!("colours: {} {} bytes ({:.2} bit/voxel, {quality}) {counts}", c.codec, c.bytes, c.bits_per_voxel)?;
    }
    let f = &s.frame;
    out!("grid frame: origin {:?}, side {}, voxel size {}", f.origin, f.side, f.voxel_size)?;
    if let Some(n) = &s.normals {
        out!("normals: 16-bit octahedral codes, {} {} bytes ({:.2} bit/voxel)", n.codec, n.bytes, n.bits_per_voxel)?;
    }
    let t = &s.timings_ms;
    out!(
        "time (ms): load {:.1}, voxelize {:.1}, build_svo {:.1}, reduce {:.1}, encode {:.1}{}",
        t.load,
        t.voxelize,
        t.build_svo,
        t.reduce,
        t.encode,
        if s.colours.is_some() { format!(", colours {:.1}", t.colours) } else { String::new() }
    )
}

fn verify(input: &InputArgs, bars: &Bars) -> Result<()> {
    let model = load(input, bars)?;
    let file = match (model.kind(), &input.input) {
        (InputKind::Svdag, Some(path)) => Some(svdag_core::SvdagFile::load(path)?),
        _ => None,
    };
    eprintln!("verifying {}: {} voxels at {}³", model.name(), model.voxel_count(), model.depth().grid());
    let report = svdag_core::verify(&model, file.as_ref(), &MemoryBudget::from_environment())?;
    for c in &report.checks {
        let detail = if c.detail.is_empty() { String::new() } else { format!(" ({})", c.detail) };
        eprintln!("  {}  {}{detail}", if c.passed { "ok  " } else { "FAIL" }, c.kind.describe());
    }
    if let Some(c) = report.checks.iter().find(|c| !c.passed) {
        bail!("{}: verification failed: {} ({})", model.name(), c.kind.describe(), c.detail);
    }
    out!(
        "{}: verified ({} voxels, SVO {} B, DAG {} B, TDAG {} B)",
        model.name(),
        report.voxels,
        4 * report.svo_words,
        4 * report.dag_words,
        model.stats().tdag.bytes
    )?;
    Ok(())
}

fn export(input: &InputArgs, output: &Path, bars: &Bars) -> Result<()> {
    if output.extension().is_some() {
        ensure_extension(output, "octree", "octree triples")?;
    }
    let model = load(input, bars)?;
    bars.begin(Stage::Write, 0);
    let header = model.export_octree(output, &MemoryBudget::from_environment())?;
    bars.finish(Stage::Write);
    let payload = match (model.colours().is_some(), model.normals().is_some()) {
        (false, false) => "",
        (true, false) => ", with a colour payload",
        (false, true) => ", with a normal payload",
        (true, true) => ", with a colour and normal payload",
    };
    eprintln!(
        "{}: wrote {} ({} nodes, {} voxels, gridlength {}{payload})",
        model.name(),
        OctreePaths::new(output).header.display(),
        header.n_nodes,
        model.voxel_count(),
        header.gridlength
    );
    Ok(())
}

fn render(args: &RenderArgs, bars: &Bars) -> Result<()> {
    ensure_extension(&args.output, "png", "images")?;
    let model = load(&args.input, bars)?;
    let depth = model.depth();
    let max_level = args
        .max_level
        .map(|l| {
            ensure!((1..=depth.get()).contains(&l), "--max-level {l} is outside 1..={}", depth.get());
            Ok(depth.level(l)?)
        })
        .transpose()?;
    let buffer = model.structure_buffer(args.structure.kind(), &MemoryBudget::from_environment())?;
    let camera = match (args.camera, args.ortho_axis) {
        (Some(c), _) => c,
        (None, Some(axis)) => Camera::Ortho(axis),
        (None, None) => Camera::DEFAULT,
    };
    let colours = model.attribute_buffer(&buffer)?;
    let budget = MemoryBudget::from_environment();
    Limit::ImagePixels.check(u64::from(args.size.0) * u64::from(args.size.1), &budget)?;
    let mut view = View::new(camera, args.size.0, args.size.1, args.mode);
    view.max_level = max_level;
    view.ao_samples = args.ao_samples;
    let (frame, device, ms_per_frame, timing_kind) = if args.cpu {
        let mut times = Vec::new();
        let mut frame = None;
        for _ in 0..if args.timings { args.frames.max(1) } else { 1 } {
            let t = std::time::Instant::now();
            frame = Some(svdag_core::render_coloured(&buffer, colours.as_ref(), &view)?);
            times.push(t.elapsed().as_secs_f64() * 1e3);
        }
        times.sort_by(f64::total_cmp);
        let frame = frame.expect("at least one frame");
        (frame, format!("CPU reference tracer ({} threads)", rayon_threads()), times[times.len() / 2], "wall time")
    } else {
        let gpu = svdag_gpu::Gpu::new()?;
        let mut words = svdag_gpu::GpuWords::upload(&gpu, &buffer)?;
        if let Some(c) = &colours {
            words.attach_attributes(&gpu, c)?;
        }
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
    crate::png::save_png(&frame, &args.output)?;
    if let Some(path) = &args.hits {
        frame.save_hits(path, depth).context("writing the hits file")?;
    }
    let hits = frame.hits.iter().filter(|h| h.is_hit()).count();
    let coloured = match &colours {
        Some(c) => format!(
            " {} ({} bytes of attributes and voxel counts)",
            match (c.has_colours(), c.has_normals()) {
                (true, true) => "in colour, with smooth normals",
                (true, false) => "in colour",
                _ => "with smooth normals",
            },
            c.bytes()
        ),
        None => String::new(),
    };
    eprintln!(
        "{}: {} {}×{} {}{coloured} at {}³ on {device}: {hits} of {} pixels hit; wrote {}",
        model.name(),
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
        out!(
            "{}{} {} {}x{} {}: {:.3} ms/frame ({timing_kind}, median of {}), {} rays/frame, {:.2} MRays/s, {} bytes on {}",
            buffer.kind(),
            if colours.is_some() { " coloured" } else { "" },
            args.mode.name(),
            view.width,
            view.height,
            device,
            ms_per_frame,
            args.frames,
            rays,
            rays as f64 / (ms_per_frame * 1e3),
            buffer.bytes() + colours.as_ref().map_or(0, AttributeBuffer::bytes),
            if args.cpu { "the heap" } else { "the GPU" }
        )?;
    }
    Ok(())
}

fn rayon_threads() -> usize {
    std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1)
}
