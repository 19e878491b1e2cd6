//! Criterion benches of each pipeline step on the Stanford bunny, one `BenchmarkId` per depth.
//!
//! `cargo bench -p svdag-core` (set `SVDAG_BENCH_DEPTHS=8,9,10,11` to choose depths).

#![allow(missing_docs)] // criterion_group! generates an undocumented function

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use svdag_core::{Depth, GridFrame, Mesh, NoProgress, Reducer, Svo, WordBuffer, voxelize};

fn depths() -> Vec<u32> {
    std::env::var("SVDAG_BENCH_DEPTHS")
        .ok()
        .map(|s| s.split(',').filter_map(|d| d.trim().parse().ok()).collect())
        .unwrap_or_else(|| vec![8, 9, 10])
}

fn pipeline(c: &mut Criterion) {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/fixtures/models/bunny.obj");
    let mesh = Mesh::load(path).expect("bunny fixture");
    let frame = GridFrame::enclosing(&mesh.bounds());
    for d in depths() {
        let depth = Depth::new(d).expect("depth");
        let voxels = voxelize(&mesh, &frame, depth, &NoProgress).expect("voxelize");
        let svo = Svo::build(&voxels);
        let dag = svo.reduce(Reducer::Hash);
        let svo_nodes = svdag_core::Stats::of_dag("", &dag, Default::default()).svo.nodes;

        let mut g = c.benchmark_group("voxelize");
        g.sample_size(10).throughput(Throughput::Elements(mesh.triangles.len() as u64));
        g.bench_with_input(BenchmarkId::from_parameter(d), &depth, |b, &depth| {
            b.iter(|| voxelize(&mesh, &frame, depth, &NoProgress).expect("voxelize"))
        });
        g.finish();

        let mut g = c.benchmark_group("build_svo");
        g.sample_size(10).throughput(Throughput::Elements(voxels.len() as u64));
        g.bench_with_input(BenchmarkId::from_parameter(d), &voxels, |b, v| b.iter(|| Svo::build(v)));
        g.finish();

        for (name, reducer) in [("reduce_sort", Reducer::Sort), ("reduce_hash", Reducer::Hash)] {
            let mut g = c.benchmark_group(name);
            // Throughput in SVO nodes (voxel level included), the unit of Kämpe et al.'s rates.
            g.sample_size(10).throughput(Throughput::Elements(svo_nodes));
            g.bench_with_input(BenchmarkId::from_parameter(d), &svo, |b, s| b.iter(|| s.reduce(reducer)));
            g.finish();
        }

        let mut g = c.benchmark_group("encode_dag");
        g.sample_size(10);
        g.bench_with_input(BenchmarkId::from_parameter(d), &dag, |b, dag| {
            b.iter(|| WordBuffer::from_dag(dag).expect("encode"))
        });
        g.finish();

        let mut g = c.benchmark_group("encode_svo");
        g.sample_size(10);
        g.bench_with_input(BenchmarkId::from_parameter(d), &svo, |b, svo| {
            b.iter(|| WordBuffer::from_svo(svo).expect("encode"))
        });
        g.finish();
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().warm_up_time(std::time::Duration::from_millis(500)).measurement_time(std::time::Duration::from_secs(2));
    targets = pipeline
}
criterion_main!(benches);
