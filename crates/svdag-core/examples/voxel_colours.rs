//! Voxel colours of a mesh (issue 11): times the coloured voxelization against the plain one and
//! prints what each lossless codec takes. `scripts/bench_colours.sh` runs it.
//!
//! `cargo run --release -p svdag-core --example voxel_colours -- MESH DEPTH [RUNS]`

use std::time::Instant;
use svdag_core::{ColourCodec, Depth, GridFrame, Mesh, NoProgress, encode_colours_with, voxelize, voxelize_coloured};

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    anyhow::ensure!(args.len() >= 3, "usage: voxel_colours MESH DEPTH [RUNS]");
    let mesh = Mesh::load(&args[1])?;
    anyhow::ensure!(mesh.appearance.is_some(), "{} has no colours", args[1]);
    let depth = Depth::new(args[2].parse()?)?;
    let runs: usize = args.get(3).map_or(Ok(3), |r| r.parse())?;
    let frame = GridFrame::enclosing(&mesh.bounds());
    let (mut plain, mut coloured) = (Vec::new(), Vec::new());
    let mut colours = Vec::new();
    for _ in 0..runs {
        let start = Instant::now();
        let voxels = voxelize(&mesh, &frame, depth, &NoProgress)?;
        plain.push(start.elapsed().as_secs_f64());
        let start = Instant::now();
        let (v, c) = voxelize_coloured(&mesh, &frame, depth, &NoProgress)?;
        coloured.push(start.elapsed().as_secs_f64());
        anyhow::ensure!(v == voxels, "the coloured voxelization sets other voxels");
        colours = c;
    }
    let (p, c) = (median(plain), median(coloured));
    println!("{} at {}³: {} voxels", args[1], depth.grid(), colours.len());
    println!("voxelize {p:.3} s, with colours {c:.3} s ({:.2} ×), median of {runs}", c / p);
    let distinct: std::collections::BTreeSet<[u8; 3]> = colours.iter().copied().collect();
    println!("{} distinct colours", distinct.len());
    for codec in [ColourCodec::Rgb8, ColourCodec::Palette, ColourCodec::BlockPalette] {
        let start = Instant::now();
        let e = encode_colours_with(&colours, codec);
        let t = start.elapsed().as_secs_f64();
        anyhow::ensure!(e.decode() == colours, "{codec:?} does not round-trip");
        println!(
            "{:>13}: {:>11} bytes, {:.2} bits/voxel, encoded in {t:.3} s",
            codec.name(),
            e.bytes(),
            e.bits_per_voxel()
        );
    }
    Ok(())
}
