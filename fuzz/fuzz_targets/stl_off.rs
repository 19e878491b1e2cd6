//! STL (binary or ASCII) and OFF bytes — the first byte picks the format (even: STL, odd: OFF) —
//! then the voxelizer on whatever they yield.
#![no_main]

mod common;

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Some((&pick, bytes)) = data.split_first() else { return };
    let format = if pick % 2 == 0 { "stl" } else { "off" };
    if let Ok(mesh) = svdag_core::Mesh::load_simple_from(format, "fuzz", bytes, &common::budget()) {
        if mesh.triangles.len() > 10_000 {
            return;
        }
        let frame = svdag_core::GridFrame::enclosing(&mesh.bounds());
        let depth = svdag_core::Depth::new(4).expect("depth");
        let voxels = svdag_core::voxelize(&mesh, &frame, depth, &svdag_core::NoProgress).expect("voxelizes");
        assert!(!voxels.is_empty(), "every triangle sets a voxel");
    }
});
