//! ooc_svo_builder triples. The input is `u16 header length | u32 nodes length | header | nodes |
//! data` (little-endian), written as the three files of a triple and imported.
#![no_main]

mod common;

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if data.len() < 6 {
        return;
    }
    let h = usize::from(u16::from_le_bytes([data[0], data[1]]));
    let n = u32::from_le_bytes([data[2], data[3], data[4], data[5]]) as usize;
    let rest = &data[6..];
    let h = h.min(rest.len());
    let n = n.min(rest.len() - h);
    let base = common::scratch().join("in");
    std::fs::write(base.with_extension("octree"), &rest[..h]).expect("scratch write");
    std::fs::write(base.with_extension("octreenodes"), &rest[h..h + n]).expect("scratch write");
    std::fs::write(base.with_extension("octreedata"), &rest[h + n..]).expect("scratch write");
    if let Ok(import) = svdag_core::import_octree_within(base.with_extension("octree"), &common::budget()) {
        let svo = svdag_core::Svo::build(&import.voxels);
        let dag = svdag_core::WordBuffer::from_dag(&svo.reduce(svdag_core::Reducer::Hash)).expect("encodes");
        assert_eq!(dag.voxel_count(), import.voxels.len() as u64);
        // A payload file through the pipeline: its colours and normals, one a voxel.
        if import.payload.is_some() && import.voxels.len() <= 100_000 {
            let options = svdag_core::BuildOptions { budget: common::budget(), ..Default::default() };
            let model = svdag_core::build(base.with_extension("octree"), &options, &svdag_core::NoProgress)
                .expect("an imported triple builds");
            if let Some(c) = model.colours() {
                assert_eq!(c.voxels, import.voxels.len() as u64);
            }
            let _ = model.attribute_buffer(model.dag()).expect("its attributes fit the tracer");
        }
    }
});
