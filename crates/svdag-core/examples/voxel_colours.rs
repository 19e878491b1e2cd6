//! Voxel colours of a mesh (issue 11): times the coloured voxelization against the plain one and
//! prints what each lossless codec takes. `scripts/bench_colours.sh` runs it.
//!
//! `cargo run --release -p svdag-core --example voxel_colours -- MESH DEPTH [RUNS]`

use std::time::Instant;
use svdag_core::{
    BLOCK_VOXELS, ColourCodec, Depth, GridFrame, Mesh, NoProgress, colour_psnr, encode_colours, encode_colours_with,
    quantize_colours, voxelize, voxelize_coloured,
};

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
        let Some(e) = encode_colours_with(&colours, codec) else {
            println!("{:>13}: cannot hold {} voxels", codec.name(), colours.len());
            continue;
        };
        let t = start.elapsed().as_secs_f64();
        anyhow::ensure!(e.decode() == colours, "{codec:?} does not round-trip");
        println!(
            "{:>13}: {:>11} bytes, {:.2} bits/voxel, encoded in {t:.3} s",
            codec.name(),
            e.bytes(),
            e.bits_per_voxel()
        );
    }
    // Lossy: each block's colours merged within E a channel; where the error goes.
    let mut busy: Vec<(usize, usize)> = colours
        .chunks(BLOCK_VOXELS)
        .enumerate()
        .map(|(b, blk)| (blk.iter().collect::<std::collections::BTreeSet<_>>().len(), b))
        .collect();
    busy.sort_unstable_by(|a, b| b.cmp(a));
    let busiest: std::collections::BTreeSet<usize> = busy[..busy.len().div_ceil(10)].iter().map(|&(_, b)| b).collect();
    for e in [1u8, 2, 4, 8, 16] {
        let start = Instant::now();
        let q = quantize_colours(&colours, e);
        let enc = encode_colours(&q);
        let t = start.elapsed().as_secs_f64();
        let err = |a: &[u8; 3], b: &[u8; 3]| (0..3).map(|k| u64::from(a[k].abs_diff(b[k])).pow(2)).sum::<u64>();
        let total: u64 = colours.iter().zip(&q).map(|(a, b)| err(a, b)).sum();
        let in_busiest: u64 = colours
            .chunks(BLOCK_VOXELS)
            .zip(q.chunks(BLOCK_VOXELS))
            .enumerate()
            .filter(|(b, _)| busiest.contains(b))
            .map(|(_, (x, y))| x.iter().zip(y).map(|(a, b)| err(a, b)).sum::<u64>())
            .sum();
        let changed = colours.iter().zip(&q).filter(|(a, b)| a != b).count();
        println!(
            "lossy E={e:>2}: {:>9} bytes, {:.2} bits/voxel, PSNR {:.1} dB, {:.1} % of voxels changed, {:.0} % of the squared error in the 10 % of blocks with the most colours ({t:.3} s)",
            enc.bytes(),
            enc.bits_per_voxel(),
            colour_psnr(&colours, &q),
            100.0 * changed as f64 / colours.len() as f64,
            100.0 * in_busiest as f64 / total.max(1) as f64,
        );
    }
    Ok(())
}
