//! Frame time with colours (and smooth normals) against without (issue 11): the textured Spot,
//! the same view, each structure uploaded three times (grey; with its colours; with colours and
//! normals), alternating round by round; the figures are the medians of the per-round ratios to
//! grey (and their quartiles), which share the machine's state. Also the bytes: structure,
//! colours, normals, voxel counts.
//!
//! `cargo bench -p svdag-gpu --bench colours` — env: `SVDAG_BENCH_DEPTH` (11), `SVDAG_BENCH_ROUNDS`
//! (9), `SVDAG_BENCH_SIZE` (512), `SVDAG_BENCH_QUICK` (set: the DAG's primary rays alone, for
//! comparing kernel variants).
#![allow(missing_docs)]

use std::path::PathBuf;
use svdag_core::{AttributeBuffer, Camera, ShadeMode, View};
use svdag_core::{EncodedNormals, GridFrame, Mesh, NoProgress, Reducer, Svo, WordBuffer, encode_colours};
use svdag_gpu::{Gpu, GpuWords, Renderer};

fn env(name: &str, default: u32) -> u32 {
    std::env::var(name).ok().and_then(|v| v.parse().ok()).unwrap_or(default)
}

fn main() {
    let depth = svdag_core::Depth::new(env("SVDAG_BENCH_DEPTH", 11)).expect("depth");
    let rounds = env("SVDAG_BENCH_ROUNDS", 9);
    let size = env("SVDAG_BENCH_SIZE", 512);
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let mesh = Mesh::load(root.join("assets/models/spot.obj")).expect("spot");
    let (voxels, colours, normals) =
        svdag_core::voxelize_with_normals(&mesh, &GridFrame::enclosing(&mesh.bounds()), depth, &NoProgress)
            .expect("voxelize");
    let colours = encode_colours(&colours);
    let normals = EncodedNormals::new(&normals);
    let svo = Svo::build(&voxels);
    let dag = svo.reduce(Reducer::Hash);
    let structures = [
        ("DAG", WordBuffer::from_dag(&dag).unwrap()),
        ("TDAG", WordBuffer::from_tdag(&svdag_core::Tdag::from_dag(&dag)).unwrap()),
    ];
    let gpu = Gpu::new().expect("a GPU adapter");
    let renderer = Renderer::new(&gpu).expect("the kernel compiles");
    println!("adapter: {}; timestamps: {}", gpu.adapter_name(), gpu.has_timestamps());
    println!(
        "spot.obj at {}³ ({} voxels, {} colours {} bytes, {} normals {} bytes), {size}×{size}, default camera, {rounds} alternating rounds of 3 frames",
        depth.grid(),
        voxels.len(),
        colours.codec.name(),
        colours.bytes(),
        normals.codec_name(),
        normals.bytes()
    );
    println!();
    println!(
        "| structure | rays | grey ms/frame | coloured ms/frame | coloured/grey (quartiles) | + normals ms/frame | + normals/grey (quartiles) | structure MB | colours MB | normals MB | voxel counts MB |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|");
    let quick = std::env::var_os("SVDAG_BENCH_QUICK").is_some();
    for (name, words) in structures.iter().take(if quick { 1 } else { 2 }) {
        let buffer = AttributeBuffer::new(words, Some(&colours), None).expect("attribute buffer");
        let both = AttributeBuffer::new(words, Some(&colours), Some(&normals)).expect("attribute buffer");
        let grey = GpuWords::upload(&gpu, words).expect("upload");
        let mut coloured = GpuWords::upload(&gpu, words).expect("upload");
        coloured.attach_attributes(&gpu, &buffer).expect("colours");
        let mut smooth = GpuWords::upload(&gpu, words).expect("upload");
        smooth.attach_attributes(&gpu, &both).expect("colours and normals");
        let modes =
            if quick { &[ShadeMode::Shaded][..] } else { &[ShadeMode::Shaded, ShadeMode::Shadows, ShadeMode::Ao] };
        for &mode in modes {
            let view = View::new(Camera::DEFAULT, size, size, mode);
            let (mut g, mut c, mut ratios, mut s, mut s_ratios) =
                (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
            for _ in 0..rounds {
                let a = renderer.time_frames(&gpu, &grey, &view, 3).expect("time").median_ms;
                let b = renderer.time_frames(&gpu, &coloured, &view, 3).expect("time").median_ms;
                let n = renderer.time_frames(&gpu, &smooth, &view, 3).expect("time").median_ms;
                g.push(a);
                c.push(b);
                ratios.push(b / a);
                s.push(n);
                s_ratios.push(n / a);
            }
            for v in [&mut g, &mut c, &mut ratios, &mut s, &mut s_ratios] {
                v.sort_by(f64::total_cmp);
            }
            let n = ratios.len();
            let label = match mode {
                ShadeMode::Shaded => "primary".to_string(),
                ShadeMode::Shadows => "primary + shadow".to_string(),
                _ => format!("primary + AO ({} rays)", view.ao_samples),
            };
            println!(
                "| {name} | {label} | {:.2} | {:.2} | {:.3} ({:.3}–{:.3}) | {:.2} | {:.3} ({:.3}–{:.3}) | {:.2} | {:.2} | {:.2} | {:.2} |",
                g[n / 2],
                c[n / 2],
                ratios[n / 2],
                ratios[n / 4],
                ratios[3 * n / 4],
                s[n / 2],
                s_ratios[n / 2],
                s_ratios[n / 4],
                s_ratios[3 * n / 4],
                words.bytes() as f64 / 1e6,
                colours.bytes() as f64 / 1e6,
                normals.bytes() as f64 / 1e6,
                buffer.count_bytes() as f64 / 1e6,
            );
        }
    }
}
