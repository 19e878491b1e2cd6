//! The voxelizer against ooc_svo_builder: on the bunny, the voxel sets agree to ≥ 99.99 %.
//!
//! The peer's `.octree` files were written from `bunny.obj` by ooc_svo_builder 1.6.4 (see
//! `../shared/octree/README.md`); both voxelize conservatively in the same cubic bounding box, so
//! only float32 boundary cases may differ. The count of differing voxels is printed.

use std::path::Path;
use svdag_core::{Depth, GridFrame, Mesh, NoProgress, import_octree, voxelize};
use svdag_tests::{fixtures, shared_or_skip};

fn compare(mesh: &Mesh, octree: &Path, label: &str) {
    let peer = import_octree(octree).expect("import peer octree");
    let depth = peer.voxels.depth();
    let frame = GridFrame::enclosing(&mesh.bounds());
    let ours = voxelize(mesh, &frame, depth, &NoProgress).expect("voxelize");
    let diff = ours.difference_count(&peer.voxels);
    let agreement = 1.0 - diff as f64 / peer.voxels.len() as f64;
    println!(
        "{label} at {}³: ours {} voxels, peer {}, {diff} differ ({:.5} % agreement)",
        depth.grid(),
        ours.len(),
        peer.voxels.len(),
        100.0 * agreement
    );
    assert!(agreement >= 0.9999, "{label}: only {:.5} % of voxels agree", 100.0 * agreement);
}

#[test]
fn bunny_matches_peer_on_bundled_octrees() {
    let mesh = Mesh::load(fixtures().join("models/bunny.obj")).expect("bunny loads");
    for name in ["octree/payload/bunny64_1.octree", "octree/bunny128_1.octree"] {
        compare(&mesh, &fixtures().join(name), name);
    }
}

#[test]
fn bunny_matches_peer_on_shared_octrees() {
    let Some(shared) = shared_or_skip("bunny_matches_peer_on_shared_octrees") else { return };
    let mesh = Mesh::load(shared.join("models/bunny.obj")).expect("bunny loads");
    for name in ["octree/payload/bunny128_1.octree", "octree/bunny256_1.octree", "octree/bunny512_1.octree"] {
        compare(&mesh, &shared.join(name), name);
    }
}

#[test]
fn fast_voxelizer_equals_exhaustive_reference() {
    let mesh = Mesh::load(fixtures().join("models/bunny.obj")).expect("bunny loads");
    let frame = GridFrame::enclosing(&mesh.bounds());
    for d in [2, 5, 8] {
        let depth = Depth::new(d).expect("depth");
        let fast = voxelize(&mesh, &frame, depth, &NoProgress).expect("voxelize");
        let slow = svdag_core::voxelize_reference(&mesh, &frame, depth).expect("reference");
        assert_eq!(fast.difference_count(&slow), 0, "depth {d}: fast and exhaustive voxelizers differ");
    }
}

#[test]
fn shared_meshes_load_with_expected_counts() {
    let Some(shared) = shared_or_skip("shared_meshes_load_with_expected_counts") else { return };
    let m = shared.join("models");
    // Triangle counts from ../shared/models/README.md (glTF: instanced through the node tree).
    for (file, triangles) in [
        ("bunny.obj", 69_451),
        ("armadillo.obj", 52_000),
        ("lucy.obj", 15_000),
        ("horse.obj", 96_966),
        ("spot.obj", 5_856),
        ("2cylinderengine/2cylinderengine.glb", 121_496),
        ("2cylinderengine/2cylinderengine.gltf", 121_496),
    ] {
        let mesh = Mesh::load(m.join(file)).unwrap_or_else(|e| panic!("{file}: {e}"));
        assert_eq!(mesh.triangles.len(), triangles, "{file}");
        if file.contains("2cylinder") {
            let b = mesh.bounds();
            let want_min = [-371.692, -180.972, -140.0];
            let want_max = [371.692, 92.0416, 128.0];
            for k in 0..3 {
                assert!(
                    (b.min[k] - want_min[k]).abs() < 1e-2 && (b.max[k] - want_max[k]).abs() < 1e-2,
                    "{file} bounds {b:?}"
                );
            }
        }
        // Every model voxelizes to a lossless DAG.
        let depth = Depth::new(7).unwrap();
        let voxels = voxelize(&mesh, &GridFrame::enclosing(&mesh.bounds()), depth, &NoProgress).expect("voxelize");
        let buf = svdag_core::WordBuffer::from_dag(&svdag_core::Svo::build(&voxels).reduce(svdag_core::Reducer::Hash))
            .unwrap();
        assert_eq!(buf.expand(), voxels, "{file}");
        println!("{file}: {} triangles, {} voxels at 128³", triangles, voxels.len());
    }
}
