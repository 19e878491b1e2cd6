//! Traversal benchmark: SVO vs DAG vs TDAG frame time for the same view, primary, shadow and AO
//! rays.
//!
//! All structures are resident; rounds alternate them so that drift (thermal, other
//! load) hits both alike; the figure is the median over all rounds. Models: the bundled bunny,
//! and the dragon from `../shared/models` when present (else it says it skipped it).
//!
//! `cargo bench -p svdag-gpu --bench traversal` — env: `SVDAG_BENCH_DEPTH` (11), `SVDAG_BENCH_ROUNDS`
//! (7), `SVDAG_BENCH_SIZE` (512), `SVDAG_BENCH_QUICK` (set: the bunny alone, DAG against TDAG, the
//! median and quartiles of the per-round TDAG/DAG ratios instead of the table — each round's pair
//! shares the machine's state, so the ratios spread less than the times; for comparing kernel
//! variants).
#![allow(missing_docs)]

mod common;

use std::path::PathBuf;
use svdag_core::{Camera, ShadeMode, View};
use svdag_core::{Depth, GridFrame, Mesh, NoProgress, Reducer, Svo, WordBuffer, voxelize};
use svdag_gpu::{Gpu, GpuWords, Renderer};

fn env(name: &str, default: u32) -> u32 {
    std::env::var(name).ok().and_then(|v| v.parse().ok()).unwrap_or(default)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let depth = Depth::new(env("SVDAG_BENCH_DEPTH", 11)).expect("depth");
    let rounds = env("SVDAG_BENCH_ROUNDS", 7);
    let size = env("SVDAG_BENCH_SIZE", 512);
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let mut models = vec![root.join("tests/fixtures/models/bunny.obj")];
    let dragon = root.join("../shared/models/dragon.obj");
    let quick = std::env::var_os("SVDAG_BENCH_QUICK").is_some();
    if quick {
        println!("(quick: the bunny alone, DAG against TDAG)");
    } else if dragon.exists() {
        models.push(dragon);
    } else {
        println!("(dragon skipped: {} is absent)", dragon.display());
    }
    let gpu = Gpu::new().expect("a GPU adapter");
    let renderer = Renderer::new(&gpu).expect("the kernel compiles");
    common::announce_adapter(&gpu);
    println!(
        "depth {depth} ({}³), {size}×{size}, default camera, {rounds} alternating rounds of 3 frames",
        depth.grid()
    );
    println!();
    if !quick {
        println!(
            "| model | rays | SVO ms/frame | DAG ms/frame | TDAG ms/frame | DAG/SVO | TDAG/DAG | DAG MRays/s | TDAG MRays/s | SVO MB | DAG MB | TDAG MB |"
        );
        println!("|---|---|---|---|---|---|---|---|---|---|---|---|");
    }
    for path in models {
        let mesh = Mesh::load(&path).expect("mesh");
        let voxels = voxelize(&mesh, &GridFrame::enclosing(&mesh.bounds()), depth, &NoProgress).expect("voxelize");
        let svo = Svo::build(&voxels);
        let dag = svo.reduce(Reducer::Hash);
        let bufs = [
            WordBuffer::from_svo(&svo).unwrap(),
            WordBuffer::from_dag(&dag).unwrap(),
            WordBuffer::from_tdag(&svdag_core::Tdag::from_dag(&dag)).unwrap(),
        ];
        let gpu_bufs: Vec<GpuWords> = bufs.iter().map(|b| GpuWords::upload(&gpu, b).expect("upload")).collect();
        for mode in [ShadeMode::Shaded, ShadeMode::Shadows, ShadeMode::Ao] {
            let view = View::new(Camera::DEFAULT, size, size, mode);
            let frame = renderer.render(&gpu, &gpu_bufs[1], &view).expect("render").frame;
            let rays = frame.ray_count(mode, view.ao_samples) as f64;
            let mut times = [Vec::new(), Vec::new(), Vec::new()];
            for _ in 0..rounds {
                for (k, words) in gpu_bufs.iter().enumerate().skip(usize::from(quick)) {
                    times[k].push(renderer.time_frames(&gpu, words, &view, 3).expect("time").median_ms);
                }
            }
            if quick {
                let mut ratios: Vec<f64> = times[1].iter().zip(&times[2]).map(|(d, t)| t / d).collect();
                ratios.sort_by(f64::total_cmp);
                let n = ratios.len();
                println!(
                    "{mode:?}: TDAG/DAG {:.3} (quartiles {:.3}–{:.3}), DAG {:.2} ms, TDAG {:.2} ms",
                    ratios[n / 2],
                    ratios[n / 4],
                    ratios[3 * n / 4],
                    median(times[1].clone()),
                    median(times[2].clone())
                );
                continue;
            }
            let [svo_ms, dag_ms, tdag_ms] = times.map(median);
            let label = match mode {
                ShadeMode::Shaded => "primary".to_string(),
                ShadeMode::Shadows => "primary + shadow".to_string(),
                _ => format!("primary + AO ({} rays)", view.ao_samples),
            };
            println!(
                "| {} | {label} | {svo_ms:.2} | {dag_ms:.2} | {tdag_ms:.2} | {:.3} | {:.3} | {:.2} | {:.2} | {:.1} | {:.1} | {:.1} |",
                path.file_name().unwrap().to_string_lossy(),
                dag_ms / svo_ms,
                tdag_ms / dag_ms,
                rays / (dag_ms * 1e3),
                rays / (tdag_ms * 1e3),
                bufs[0].bytes() as f64 / 1e6,
                bufs[1].bytes() as f64 / 1e6,
                bufs[2].bytes() as f64 / 1e6,
            );
        }
    }
}
