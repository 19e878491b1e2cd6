//! Wavefront OBJ text, then the voxelizer on whatever it yields.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let mut reader = std::io::Cursor::new(data);
    if let Ok(mesh) = svdag_core::Mesh::load_obj_from("fuzz.obj", &mut reader) {
        voxelize(&mesh);
    }
});

fn voxelize(mesh: &svdag_core::Mesh) {
    if mesh.triangles.len() > 10_000 {
        return;
    }
    let frame = svdag_core::GridFrame::enclosing(&mesh.bounds());
    let depth = svdag_core::Depth::new(4).expect("depth");
    let voxels = svdag_core::voxelize(mesh, &frame, depth, &svdag_core::NoProgress).expect("voxelizes");
    assert!(!voxels.is_empty(), "every triangle sets a voxel");
}
