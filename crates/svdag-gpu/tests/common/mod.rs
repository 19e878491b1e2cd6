//! Shared by the GPU tests: the test device (never skipped silently) and the fixtures.
#![allow(dead_code)]

use std::path::PathBuf;
use svdag_core::{Depth, GridFrame, Mesh, NoProgress, Reducer, Svo, VoxelSet, WordBuffer, import_octree, voxelize};
use svdag_gpu::Gpu;

/// The CPU adapter (lavapipe) when there is one. With no adapter the test fails, unless
/// `SVDAG_SKIP_GPU=1` is set, in which case it prints that it skipped.
pub fn gpu(test: &str) -> Option<Gpu> {
    match Gpu::for_tests() {
        Ok(g) => {
            println!("{test}: adapter {}", g.adapter_name());
            Some(g)
        }
        Err(e) if std::env::var_os("SVDAG_SKIP_GPU").is_some_and(|v| v == "1") => {
            println!("SKIPPED {test} (SVDAG_SKIP_GPU=1): {e}");
            None
        }
        Err(e) => panic!("{test}: {e} (set SVDAG_SKIP_GPU=1 to skip GPU tests explicitly)"),
    }
}

pub fn fixtures() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/fixtures")
}

pub fn bunny(depth: u32) -> VoxelSet {
    let mesh = Mesh::load(fixtures().join("models/bunny.obj")).expect("bunny");
    voxelize(&mesh, &GridFrame::enclosing(&mesh.bounds()), Depth::new(depth).unwrap(), &NoProgress).expect("voxelize")
}

pub fn spot(depth: u32) -> VoxelSet {
    let mesh = Mesh::load(fixtures().join("../../assets/models/spot.obj")).expect("spot");
    voxelize(&mesh, &GridFrame::enclosing(&mesh.bounds()), Depth::new(depth).unwrap(), &NoProgress).expect("voxelize")
}

pub fn octree(name: &str) -> VoxelSet {
    import_octree(fixtures().join("octree").join(name)).expect("octree").voxels
}

/// The SVO and DAG word buffers of a voxel set.
pub fn buffers(voxels: &VoxelSet) -> (WordBuffer, WordBuffer) {
    let svo = Svo::build(voxels);
    (WordBuffer::from_svo(&svo).unwrap(), WordBuffer::from_dag(&svo.reduce(Reducer::Hash)).unwrap())
}

/// Writes an RGBA8 frame as a PNG (snapshot references and failure images).
pub fn save_png(frame: &svdag_core::Frame, path: &std::path::Path) -> Result<(), image::ImageError> {
    image::save_buffer(path, &frame.rgba, frame.width, frame.height, image::ExtendedColorType::Rgba8)
}

/// The TDAG word buffer of a DAG word buffer.
pub fn tdag_of(dag: &WordBuffer) -> WordBuffer {
    WordBuffer::from_tdag(&svdag_core::Tdag::from_dag(&dag.decode_dag().unwrap())).unwrap()
}

/// The bundled Spot at `depth` with its texture's colours and its smooth normals: its SVO, DAG and
/// TDAG word buffers and the attribute buffer of each (lossless colours).
pub fn coloured_spot(depth: u32) -> Vec<(&'static str, WordBuffer, svdag_core::AttributeBuffer)> {
    let mesh = Mesh::load(fixtures().join("../../assets/models/spot.obj")).expect("spot");
    assert!(mesh.appearance.is_some(), "the bundled Spot has its texture");
    let frame = GridFrame::enclosing(&mesh.bounds());
    let (voxels, colours, normals) =
        svdag_core::voxelize_with_normals(&mesh, &frame, Depth::new(depth).unwrap(), &NoProgress).expect("voxelize");
    let colours = svdag_core::encode_colours(&colours);
    let normals = svdag_core::EncodedNormals::new(&normals);
    let (svo, dag) = buffers(&voxels);
    let tdag = tdag_of(&dag);
    [("svo", svo), ("dag", dag), ("tdag", tdag)]
        .into_iter()
        .map(|(name, words)| {
            let c = svdag_core::AttributeBuffer::new(&words, Some(&colours), Some(&normals)).expect("attribute buffer");
            (name, words, c)
        })
        .collect()
}
