//! glTF JSON and GLB containers (external buffers resolve in an empty scratch folder), then the
//! voxelizer on whatever they yield.
#![no_main]

mod common;

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let dir = common::scratch();
    let name = std::path::Path::new("fuzz.gltf");
    if let Ok(mesh) = svdag_core::Mesh::load_gltf_from(name, data, &dir, &common::budget()) {
        if mesh.triangles.len() <= 10_000 {
            let frame = svdag_core::GridFrame::enclosing(&mesh.bounds());
            let depth = svdag_core::Depth::new(4).expect("depth");
            svdag_core::voxelize(&mesh, &frame, depth, &svdag_core::NoProgress).expect("voxelizes");
        }
    }
});
