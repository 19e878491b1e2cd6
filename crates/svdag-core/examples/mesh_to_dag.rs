//! Mesh → minimal DAG → queries → verification → `.svdag` file, through the public API alone.
//!
//! `cargo run --release -p svdag-core --example mesh_to_dag -- MESH [DEPTH] [OUT.svdag]`

use svdag_core::{BuildOptions, Depth, MemoryBudget, NoProgress, SvdagFile, build, morton_decode, verify};

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let mesh_path =
        args.next().unwrap_or_else(|| concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/models/spot.obj").into());
    let depth = Depth::new(args.next().map(|d| d.parse()).transpose()?.unwrap_or(9))?;
    let out = args.next().unwrap_or_else(|| "model.svdag".into());

    let model = build(&mesh_path, &BuildOptions { depth: Some(depth), ..Default::default() }, &NoProgress)?;
    let stats = model.stats();
    println!("{}: {} voxels at {}³", model.name(), stats.voxels, stats.grid);
    for l in &stats.levels {
        println!("level {:>2}: SVO {:>10}  DAG {:>10}", l.level, l.svo_nodes, l.dag_nodes);
    }
    println!(
        "SVO {} bytes, DAG {} bytes ({:.2} bit/voxel)",
        stats.svo.bytes, stats.dag.bytes, stats.dag_bits_per_voxel
    );

    // Point queries and iteration, without expanding the voxels into a list.
    let dag = model.dag();
    let first = dag.voxels().next().map(morton_decode).expect("the mesh sets voxels");
    assert!(dag.contains(first));
    println!("first voxel in Morton order: {first:?}");

    let report = verify(&model, None, &MemoryBudget::from_environment())?;
    for c in &report.checks {
        println!("  {}  {}", if c.passed { "ok  " } else { "FAIL" }, c.kind.describe());
    }
    anyhow::ensure!(report.passed(), "verification failed");

    let file = SvdagFile::new(model.frame(), dag.clone());
    file.save(&out)?;
    assert_eq!(SvdagFile::load(&out)?, file);
    println!("saved {out}");
    Ok(())
}
