//! Frame time with colours (and smooth normals) against without (issue 11): the textured Spot,
//! the same view, each structure uploaded three times (grey; with its colours; with colours and
//! normals), alternating round by round; the figures are the medians of the per-round ratios to
//! grey (and their quartiles), which share the machine's state, and the ratios of the fastest
//! frames (on a noisy machine the steadier figure: noise only adds). Also the bytes: structure,
//! colours and normals (as stored in an `.svdag` file, and as laid out for the tracer in the
//! attribute buffer: a block palette's layouts differ, and a TDAG's buffer holds them in its own
//! order), voxel counts; and the time each attribute buffer takes to make.
//!
//! `cargo bench -p svdag-gpu --bench colours` — env: `SVDAG_BENCH_DEPTH` (11), `SVDAG_BENCH_ROUNDS`
//! (9), `SVDAG_BENCH_SIZE` (512), `SVDAG_BENCH_QUICK` (set: primary rays alone, for comparing
//! kernel variants), `SVDAG_BENCH_STRUCTURES` (`DAG,TDAG`: which structures).
#![allow(missing_docs)]

mod common;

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
    common::announce_adapter(&gpu);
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
        "| structure | rays | grey ms/frame | coloured ms/frame | coloured/grey (quartiles) | fastest coloured/grey | + normals ms/frame | + normals/grey (quartiles) | fastest + normals/grey | structure MB | colours MB stored / in the buffer | normals MB stored / in the buffer | voxel counts MB |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    let quick = std::env::var_os("SVDAG_BENCH_QUICK").is_some();
    let wanted = std::env::var("SVDAG_BENCH_STRUCTURES").unwrap_or_else(|_| "DAG,TDAG".into());
    let mut made = Vec::new();
    for (name, words) in structures.iter().filter(|(name, _)| wanted.split(',').any(|w| w == *name)) {
        let start = std::time::Instant::now();
        let buffer = AttributeBuffer::new(words, Some(&colours), None).expect("attribute buffer");
        let colours_ms = start.elapsed().as_secs_f64() * 1e3;
        let start = std::time::Instant::now();
        let both = AttributeBuffer::new(words, Some(&colours), Some(&normals)).expect("attribute buffer");
        made.push((name, colours_ms, start.elapsed().as_secs_f64() * 1e3));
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
            let mut fastest = [f64::INFINITY; 3];
            for _ in 0..rounds {
                let a = renderer.time_frames(&gpu, &grey, &view, 3).expect("time");
                let b = renderer.time_frames(&gpu, &coloured, &view, 3).expect("time");
                let n = renderer.time_frames(&gpu, &smooth, &view, 3).expect("time");
                fastest = [fastest[0].min(a.min_ms), fastest[1].min(b.min_ms), fastest[2].min(n.min_ms)];
                let (a, b, n) = (a.median_ms, b.median_ms, n.median_ms);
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
                "| {name} | {label} | {:.2} | {:.2} | {:.3} ({:.3}–{:.3}) | {:.3} | {:.2} | {:.3} ({:.3}–{:.3}) | {:.3} | {:.2} | {:.2} / {:.2} | {:.2} / {:.2} | {:.2} |",
                g[n / 2],
                c[n / 2],
                ratios[n / 2],
                ratios[n / 4],
                ratios[3 * n / 4],
                fastest[1] / fastest[0],
                s[n / 2],
                s_ratios[n / 2],
                s_ratios[n / 4],
                s_ratios[3 * n / 4],
                fastest[2] / fastest[0],
                words.bytes() as f64 / 1e6,
                colours.bytes() as f64 / 1e6,
                // The buffer's words beside its counts and rank table (and a 14-word header).
                (buffer.bytes() - buffer.count_bytes()) as f64 / 1e6,
                normals.bytes() as f64 / 1e6,
                (both.bytes() - buffer.bytes()) as f64 / 1e6,
                buffer.count_bytes() as f64 / 1e6,
            );
        }
    }
    println!();
    for (name, colours_ms, both_ms) in made {
        println!(
            "{name}: attribute buffer made in {colours_ms:.0} ms (colours), {both_ms:.0} ms (colours and normals)"
        );
    }
}
