//! Stanford PLY bytes (ASCII and both binary encodings), then the voxelizer (with the vertex
//! colours, when there are any) on whatever they yield.
#![no_main]

mod common;

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(mesh) = svdag_core::Mesh::load_ply_from("fuzz.ply", data, &common::budget()) {
        if mesh.triangles.len() > 10_000 {
            return;
        }
        let frame = svdag_core::GridFrame::enclosing(&mesh.bounds());
        let depth = svdag_core::Depth::new(4).expect("depth");
        let (voxels, colours) =
            svdag_core::voxelize_coloured(&mesh, &frame, depth, &svdag_core::NoProgress).expect("voxelizes");
        assert!(!voxels.is_empty(), "every triangle sets a voxel");
        assert_eq!(colours.len(), voxels.len(), "a colour a voxel");
    }
});
