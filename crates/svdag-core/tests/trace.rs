//! The CPU reference tracer against the voxel set itself: orthographic renders are exact.

use svdag_core::{AxisDir, Camera, ShadeMode, View, ortho_projection as projection, render};
use svdag_core::{Depth, GridFrame, Mesh, NoProgress, Reducer, Svo, VoxelSet, WordBuffer, voxelize};

fn check_exact(voxels: &VoxelSet, label: &str) {
    let g = voxels.depth().grid() as u32;
    let svo = Svo::build(voxels);
    let dag = svo.reduce(Reducer::Hash);
    for (kind, buffer) in [
        ("svo", WordBuffer::from_svo(&svo).unwrap()),
        ("dag", WordBuffer::from_dag(&dag).unwrap()),
        ("tdag", WordBuffer::from_tdag(&svdag_core::Tdag::from_dag(&dag)).unwrap()),
    ] {
        for axis in ["+z", "-z", "+x", "-x", "+y", "-y"] {
            let dir: AxisDir = axis.parse().unwrap();
            let view = View::new(Camera::Ortho(dir), g, g, ShadeMode::Shaded);
            let frame = render(&buffer, &view);
            let got: Vec<u64> = frame.hits.iter().map(|h| h.morton(voxels.depth())).collect();
            let want = projection(voxels, dir);
            let bad = got.iter().zip(&want).filter(|(a, b)| a != b).count();
            assert_eq!(bad, 0, "{label} {kind} {axis}: {bad} of {} pixels differ from the projection", want.len());
        }
    }
}

#[test]
fn ortho_hits_equal_the_projection_of_the_voxels() {
    let mesh = Mesh::load(concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/fixtures/models/bunny.obj")).unwrap();
    for d in [2, 3, 6, 7] {
        let depth = Depth::new(d).unwrap();
        let voxels = voxelize(&mesh, &GridFrame::enclosing(&mesh.bounds()), depth, &NoProgress).unwrap();
        check_exact(&voxels, &format!("bunny {}³", depth.grid()));
    }
    // Sparse random voxels: long empty runs between hits.
    let depth = Depth::new(6).unwrap();
    let codes = (0..300u64).map(|i| (i * 2_654_435_761) % depth.cell_count()).collect();
    check_exact(&VoxelSet::from_unsorted(depth, codes).unwrap(), "random");
}

#[test]
fn level_of_detail_hits_the_ancestor() {
    let mesh = Mesh::load(concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/fixtures/models/bunny.obj")).unwrap();
    let depth = Depth::new(7).unwrap();
    let voxels = voxelize(&mesh, &GridFrame::enclosing(&mesh.bounds()), depth, &NoProgress).unwrap();
    let buffer = WordBuffer::from_dag(&Svo::build(&voxels).reduce(Reducer::Hash)).unwrap();
    // At level 5 the grid is 32³: the projection of the voxel set coarsened by 4.
    let coarse =
        VoxelSet::from_unsorted(Depth::new(5).unwrap(), voxels.codes().iter().map(|c| c >> 6).collect()).unwrap();
    let mut view = View::new(Camera::Ortho("+z".parse().unwrap()), 32, 32, ShadeMode::Shaded);
    view.max_level = Some(depth.level(5).unwrap());
    let frame = render(&buffer, &view);
    let got: Vec<u64> = frame.hits.iter().map(|h| h.morton(depth)).collect();
    assert_eq!(got, projection(&coarse, "+z".parse().unwrap()));
}

#[test]
fn tdag_images_equal_dag_images_in_every_mode() {
    let mesh = Mesh::load(concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/fixtures/models/bunny.obj")).unwrap();
    let depth = Depth::new(7).unwrap();
    let voxels = voxelize(&mesh, &GridFrame::enclosing(&mesh.bounds()), depth, &NoProgress).unwrap();
    let dag = Svo::build(&voxels).reduce(Reducer::Hash);
    let dag_words = WordBuffer::from_dag(&dag).unwrap();
    let tdag_words = WordBuffer::from_tdag(&svdag_core::Tdag::from_dag(&dag)).unwrap();
    assert!(tdag_words.bytes() < dag_words.bytes());
    for mode in ShadeMode::ALL {
        for max_level in [None, Some(depth.level(5).unwrap())] {
            let mut view = View::new(Camera::DEFAULT, 96, 80, mode);
            view.max_level = max_level;
            let a = render(&dag_words, &view);
            let b = render(&tdag_words, &view);
            assert_eq!(a.rgba, b.rgba, "{} (max level {max_level:?}): DAG and TDAG images differ", mode.name());
            assert_eq!(
                a.hits.iter().map(|h| h.morton(depth)).collect::<Vec<_>>(),
                b.hits.iter().map(|h| h.morton(depth)).collect::<Vec<_>>()
            );
        }
    }
}

/// Colours and normals on the CPU tracer against the voxels themselves: in the albedo mode every
/// pixel that hits a voxel shows exactly that voxel's colour (its index among the sorted voxels,
/// read from the lossless colours), in the normals mode its normal, for every structure and from
/// every side; with colours and normals off the image is the grey, face-lit one.
#[test]
fn albedo_pixels_are_the_hit_voxels_colours() {
    let mesh = Mesh::load(concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/models/spot.obj")).unwrap();
    let depth = Depth::new(6).unwrap();
    let (voxels, colours, normals) =
        svdag_core::voxelize_with_normals(&mesh, &GridFrame::enclosing(&mesh.bounds()), depth, &NoProgress).unwrap();
    let encoded = svdag_core::encode_colours(&colours);
    let encoded_normals = svdag_core::EncodedNormals::new(&normals);
    let svo = Svo::build(&voxels);
    let dag = svo.reduce(Reducer::Hash);
    let g = depth.grid() as u32;
    for buffer in [
        WordBuffer::from_svo(&svo).unwrap(),
        WordBuffer::from_dag(&dag).unwrap(),
        WordBuffer::from_tdag(&svdag_core::Tdag::from_dag(&dag)).unwrap(),
    ] {
        let attribute_buffer =
            svdag_core::AttributeBuffer::new(&buffer, Some(&encoded), Some(&encoded_normals)).unwrap();
        for axis in ["+z", "-z", "+x", "-x", "+y", "-y"] {
            let view = View::new(Camera::Ortho(axis.parse().unwrap()), g, g, ShadeMode::Albedo);
            let frame = svdag_core::render_coloured(&buffer, Some(&attribute_buffer), &view).unwrap();
            let mut hits = 0;
            for (i, h) in frame.hits.iter().enumerate() {
                if !h.is_hit() {
                    continue;
                }
                hits += 1;
                let rank = voxels.codes().binary_search(&h.morton(depth)).expect("a voxel");
                let [r, gr, b] = colours[rank];
                assert_eq!(&frame.rgba[4 * i..4 * i + 4], &[r, gr, b, 255], "{} {axis} pixel {i}", buffer.kind());
            }
            assert!(hits > 100, "the model is in view");
            let view = View::new(Camera::Ortho(axis.parse().unwrap()), g, g, ShadeMode::Normals);
            let frame = svdag_core::render_coloured(&buffer, Some(&attribute_buffer), &view).unwrap();
            for (i, h) in frame.hits.iter().enumerate().filter(|(_, h)| h.is_hit()) {
                let rank = voxels.codes().binary_search(&h.morton(depth)).expect("a voxel");
                let n = svdag_core::decode_normal(normals[rank]);
                let want = svdag_core::kernel::to_rgba8(n.map(|x| x * 0.5 + 0.5));
                assert_eq!(&frame.rgba[4 * i..4 * i + 4], &want, "{} {axis} pixel {i}", buffer.kind());
            }
        }
        let mut view = View::new(Camera::DEFAULT, 64, 48, ShadeMode::Shaded);
        view.colours = false;
        view.normals = false;
        assert_eq!(
            svdag_core::render_coloured(&buffer, Some(&attribute_buffer), &view).unwrap(),
            render(&buffer, &view)
        );
        // Another structure's colour buffer is refused.
        let other = WordBuffer::from_svo(&Svo::build(&voxels)).unwrap();
        if buffer.kind() != other.kind() {
            assert!(svdag_core::render_coloured(&other, Some(&attribute_buffer), &view).is_err());
        }
    }
}
