//! Streaming construction gives the in-memory DAG (and so TDAG), word for word, at every region size.

use svdag_core::{Depth, GridFrame, Mesh, NoProgress, Reducer, Svo, WordBuffer, voxelize};
use svdag_core::{StreamOptions, build_dag_streaming};

fn check(mesh: &Mesh, name: &str, depth: u32, region_bits: &[u32]) {
    let depth = Depth::new(depth).unwrap();
    let frame = GridFrame::enclosing(&mesh.bounds());
    let voxels = voxelize(mesh, &frame, depth, &NoProgress).unwrap();
    let in_memory = WordBuffer::from_dag(&Svo::build(&voxels).reduce(Reducer::Hash)).unwrap();
    for &bits in region_bits {
        let s = build_dag_streaming(
            mesh,
            &frame,
            depth,
            &StreamOptions { region_bits: bits, ..Default::default() },
            &NoProgress,
        )
        .unwrap();
        assert_eq!(s.voxels, voxels.len() as u64, "{name} {}³ regions 2^{bits}: voxel count", depth.grid());
        let streamed = WordBuffer::from_dag(&s.dag).unwrap();
        assert!(streamed == in_memory, "{name} {}³ regions 2^{bits}: streamed DAG differs", depth.grid());
        let tdag_of = |dag| WordBuffer::from_tdag(&svdag_core::Tdag::from_dag(dag)).unwrap();
        assert!(
            tdag_of(&s.dag) == tdag_of(&in_memory.decode_dag().unwrap()),
            "{name} {}³ regions 2^{bits}: streamed TDAG differs",
            depth.grid()
        );
        println!(
            "{name} {}³, regions {}³: {} regions, largest {} voxels — identical ({} words)",
            depth.grid(),
            1u64 << bits.min(depth.get()),
            s.regions,
            s.largest_region_voxels,
            streamed.words().len()
        );
    }
}

#[test]
fn streamed_dag_equals_in_memory_dag() {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");
    let bunny = Mesh::load(format!("{root}/tests/fixtures/models/bunny.obj")).unwrap();
    let spot = Mesh::load(format!("{root}/assets/models/spot.obj")).unwrap();
    check(&bunny, "bunny", 6, &[7]);
    check(&bunny, "bunny", 9, &[7, 8, 9, 11]);
    check(&bunny, "bunny", 10, &[7, 9]);
    check(&spot, "spot", 9, &[7, 8]);
}

#[test]
fn estimate_is_close_above_the_voxel_count() {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");
    for file in ["tests/fixtures/models/bunny.obj", "assets/models/spot.obj"] {
        let mesh = Mesh::load(format!("{root}/{file}")).unwrap();
        let frame = GridFrame::enclosing(&mesh.bounds());
        for d in [8, 9, 10] {
            let depth = Depth::new(d).unwrap();
            let e = svdag_core::estimate(&mesh, &frame, depth, 11);
            let real = voxelize(&mesh, &frame, depth, &NoProgress).unwrap().len() as f64;
            let ratio = e.voxels as f64 / real;
            println!("{file} {}³: estimate {} voxels, real {real}, ratio {ratio:.2}", depth.grid(), e.voxels);
            assert!((0.9..=2.0).contains(&ratio), "{file} at depth {d}: estimate off by {ratio:.2}");
        }
    }
}
