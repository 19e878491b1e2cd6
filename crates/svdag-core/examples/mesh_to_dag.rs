//! Mesh → minimal DAG → statistics → `.svdag` file, through the library.
//!
//! `cargo run --release -p svdag-core --example mesh_to_dag -- MESH [DEPTH] [OUT.svdag]`

use svdag_core::{Depth, GridFrame, Mesh, NoProgress, Reducer, Stats, SvdagFile, Svo, Timings, WordBuffer, voxelize};

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let mesh_path =
        args.next().unwrap_or_else(|| concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/models/spot.obj").into());
    let depth = Depth::new(args.next().map(|d| d.parse()).transpose()?.unwrap_or(9))?;
    let out = args.next().unwrap_or_else(|| "model.svdag".into());

    let mesh = Mesh::load(&mesh_path)?;
    let frame = GridFrame::enclosing(&mesh.bounds());
    let voxels = voxelize(&mesh, &frame, depth, &NoProgress)?;
    let svo = Svo::build(&voxels);
    let dag = svo.reduce(Reducer::Hash);
    let stats = Stats::of_dag(&mesh_path, &dag, Timings::default());
    println!("{} triangles → {} voxels at {}³", mesh.triangles.len(), stats.voxels, stats.grid);
    for l in &stats.levels {
        println!("level {:>2}: SVO {:>10}  DAG {:>10}", l.level, l.svo_nodes, l.dag_nodes);
    }
    println!(
        "SVO {} bytes, DAG {} bytes ({:.2} bit/voxel)",
        stats.svo.bytes, stats.dag.bytes, stats.dag_bits_per_voxel
    );

    let buffer = WordBuffer::from_dag(&dag)?;
    assert_eq!(buffer.expand(), voxels, "the DAG is lossless");
    SvdagFile { frame, voxels: stats.voxels, buffer }.save(&out)?;
    println!("saved {out}");
    Ok(())
}
