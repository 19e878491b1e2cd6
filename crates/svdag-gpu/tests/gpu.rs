//! The kernel on a real device (lavapipe in CI): exact orthographic hits, parity with the CPU
//! reference tracer, SVO == DAG in every mode, and split bindings == one binding.

mod common;

use common::*;
use svdag_core::{AxisDir, Camera, Hit, ShadeMode, View, kernel, ortho_projection};
use svdag_core::{Depth, VoxelSet, morton_encode};
use svdag_gpu::{GpuWords, Renderer};

fn mortons(hits: &[Hit], depth: Depth) -> Vec<u64> {
    hits.iter().map(|h| h.morton(depth)).collect()
}

#[test]
fn ortho_hits_equal_the_projection() {
    let Some(gpu) = gpu("ortho_hits_equal_the_projection") else { return };
    let renderer = Renderer::new(&gpu).unwrap();
    let sets: Vec<(&str, VoxelSet)> = vec![
        ("bunny.obj 64³", bunny(6)),
        ("bunny.obj 128³", bunny(7)),
        ("spot.obj 128³", spot(7)),
        ("bunny64_1.octree", octree("bunny64_1.octree")),
        ("bunny128_1.octree", octree("bunny128_1.octree")),
    ];
    for (name, voxels) in &sets {
        let depth = voxels.depth();
        let g = depth.grid() as u32;
        let (svo, dag) = buffers(voxels);
        let tdag = tdag_of(&dag);
        for (kind, buf) in [("svo", &svo), ("dag", &dag), ("tdag", &tdag)] {
            let words = GpuWords::upload(&gpu, buf).unwrap();
            for axis in ["+z", "-x", "+y"] {
                let dir: AxisDir = axis.parse().unwrap();
                let view = View::new(Camera::Ortho(dir), g, g, ShadeMode::Shaded);
                let frame = renderer.render(&gpu, &words, &view).unwrap().frame;
                let got = mortons(&frame.hits, depth);
                let want = ortho_projection(voxels, dir);
                let bad = got.iter().zip(&want).filter(|(a, b)| a != b).count();
                assert_eq!(bad, 0, "{name} {kind} {axis}: {bad} pixels differ from the voxels' projection");
            }
        }
        println!("{name}: SVO, DAG and TDAG ortho hits exact");
    }
}

/// A deterministic pseudo-random camera around the model.
fn seeded_camera(seed: u32) -> Camera {
    let r = |k: u32| kernel::unit_float(kernel::pcg(seed * 7919 + k));
    let theta = std::f32::consts::TAU * r(1);
    let z = 2.0 * r(2) - 1.0;
    let dist = 1.2 + 1.5 * r(3);
    let s = (1.0 - z * z).sqrt();
    let eye = [0.5 + dist * s * theta.cos(), 0.5 + dist * z, 0.5 + dist * s * theta.sin()];
    let target = [0.3 + 0.4 * r(4), 0.3 + 0.4 * r(5), 0.3 + 0.4 * r(6)];
    Camera::Perspective { eye, target, up: [0.0, 1.0, 0.0], fov_deg: 30.0 + 40.0 * r(7) }
}

#[test]
fn gpu_hits_match_the_cpu_tracer() {
    let Some(gpu) = gpu("gpu_hits_match_the_cpu_tracer") else { return };
    let renderer = Renderer::new(&gpu).unwrap();
    let (mut total, mut differ) = (0usize, 0usize);
    for (name, voxels) in [("bunny 256³", bunny(8)), ("spot 128³", spot(7))] {
        let depth = voxels.depth();
        let (svo, dag) = buffers(&voxels);
        let tdag = tdag_of(&dag);
        let svo_gpu = GpuWords::upload(&gpu, &svo).unwrap();
        let dag_gpu = GpuWords::upload(&gpu, &dag).unwrap();
        let tdag_gpu = GpuWords::upload(&gpu, &tdag).unwrap();
        for seed in 0..6 {
            let view = View::new(seeded_camera(seed), 160, 120, ShadeMode::Shaded);
            let g_dag = renderer.render(&gpu, &dag_gpu, &view).unwrap().frame;
            let g_svo = renderer.render(&gpu, &svo_gpu, &view).unwrap().frame;
            let g_tdag = renderer.render(&gpu, &tdag_gpu, &view).unwrap().frame;
            assert_eq!(g_svo.hits, g_dag.hits, "{name} seed {seed}: SVO and DAG hits differ on one device");
            assert_eq!(g_tdag.hits, g_dag.hits, "{name} seed {seed}: TDAG and DAG hits differ on one device");
            assert_eq!(
                svdag_core::render(&tdag, &view).hits,
                svdag_core::render(&dag, &view).hits,
                "{name} seed {seed}: on the CPU"
            );
            let cpu = svdag_core::render(&dag, &view);
            for (g, c) in g_dag.hits.iter().zip(&cpu.hits) {
                total += 1;
                if g.morton(depth) != c.morton(depth) {
                    differ += 1;
                    assert!(g.is_hit() && c.is_hit(), "{name} seed {seed}: GPU {g:?} vs CPU {c:?}: one missed");
                    let near = (0..3).all(|a| g.cell[a].abs_diff(c.cell[a]) <= 1);
                    assert!(
                        near,
                        "{name} seed {seed}: GPU voxel {:?} is not adjacent to CPU voxel {:?}",
                        g.cell, c.cell
                    );
                }
            }
        }
    }
    let share = 1.0 - differ as f64 / total as f64;
    println!(
        "GPU vs CPU: {differ} of {total} pixels hit a different (adjacent) voxel; {:.4} % identical",
        100.0 * share
    );
    assert!(share >= 0.9999, "only {:.4} % of pixels agree", 100.0 * share);
}

#[test]
fn svo_and_dag_images_are_identical_in_every_mode() {
    let Some(gpu) = gpu("svo_and_dag_images_are_identical_in_every_mode") else { return };
    let renderer = Renderer::new(&gpu).unwrap();
    let voxels = bunny(7);
    let (svo, dag) = buffers(&voxels);
    let svo_gpu = GpuWords::upload(&gpu, &svo).unwrap();
    let dag_gpu = GpuWords::upload(&gpu, &dag).unwrap();
    let tdag_gpu = GpuWords::upload(&gpu, &tdag_of(&dag)).unwrap();
    for mode in ShadeMode::ALL {
        for max_level in [None, Some(5)] {
            let mut view = View::new(Camera::DEFAULT, 96, 80, mode);
            view.max_level = max_level.map(|l| voxels.depth().level(l).unwrap());
            let a = renderer.render(&gpu, &svo_gpu, &view).unwrap().frame;
            let b = renderer.render(&gpu, &dag_gpu, &view).unwrap().frame;
            let c = renderer.render(&gpu, &tdag_gpu, &view).unwrap().frame;
            assert_eq!(a.rgba, b.rgba, "{} (max level {max_level:?}): SVO and DAG images differ", mode.name());
            assert_eq!(a.hits, b.hits);
            assert_eq!(b.rgba, c.rgba, "{} (max level {max_level:?}): DAG and TDAG images differ", mode.name());
            assert_eq!(b.hits, c.hits);
            assert!(a.hits.iter().any(|h| h.is_hit()), "the model is in view");
        }
    }
}

#[test]
fn split_bindings_render_the_same_image() {
    let Some(gpu) = gpu("split_bindings_render_the_same_image") else { return };
    let renderer = Renderer::new(&gpu).unwrap();
    let (svo, _) = buffers(&bunny(7));
    let whole = GpuWords::upload(&gpu, &svo).unwrap();
    assert_eq!(whole.binding_count(), 1);
    // A binding limit a third of the buffer: three or four ranges.
    let limit = (svo.bytes() / 3).next_power_of_two();
    let split = GpuWords::upload_with_binding_limit(&gpu, &svo, limit).unwrap();
    assert!(split.binding_count() >= 2, "{} ranges", split.binding_count());
    // Shaded and AO images of one binding and of the ranges are the same.
    let same_images = |whole: &GpuWords, split: &GpuWords, what: &str| {
        for mode in [ShadeMode::Shaded, ShadeMode::Ao] {
            let view = View::new(Camera::DEFAULT, 96, 80, mode);
            let a = renderer.render(&gpu, whole, &view).unwrap().frame;
            let b = renderer.render(&gpu, split, &view).unwrap().frame;
            assert_eq!(a, b, "{what} {}: split bindings change the image", mode.name());
        }
    };
    same_images(&whole, &split, "SVO");
    // Past all the ranges the kernel binds: a clear error naming both sizes.
    let err = GpuWords::upload_with_binding_limit(&gpu, &svo, 1024).err().expect("too large");
    let msg = err.to_string();
    let limit = (svdag_gpu::MAX_WORD_BINDINGS * 1024).to_string();
    assert!(msg.contains(&svo.bytes().to_string()) && msg.contains(&limit), "{msg}");
    // The most ranges there are: a limit that needs all of them.
    let many = (svo.bytes() / svdag_gpu::MAX_WORD_BINDINGS).next_power_of_two();
    let split = GpuWords::upload_with_binding_limit(&gpu, &svo, many).unwrap();
    assert!(split.binding_count() as u64 > svdag_gpu::MAX_WORD_BINDINGS / 2, "{} ranges", split.binding_count());
    let view = View::new(Camera::DEFAULT, 96, 80, ShadeMode::Shaded);
    let a = renderer.render(&gpu, &whole, &view).unwrap().frame;
    let b = renderer.render(&gpu, &split, &view).unwrap().frame;
    assert_eq!(a, b, "{} ranges change the image", split.binding_count());
    // The TDAG's variant: its bit-packed references straddle range boundaries too.
    let tdag = tdag_of(&buffers(&bunny(7)).1);
    let whole = GpuWords::upload(&gpu, &tdag).unwrap();
    let split = GpuWords::upload_with_binding_limit(&gpu, &tdag, (tdag.bytes() / 5).next_power_of_two()).unwrap();
    assert!(split.binding_count() >= 3, "{} ranges", split.binding_count());
    same_images(&whole, &split, "TDAG");
}

#[test]
fn a_single_voxel_is_found_from_every_side() {
    let Some(gpu) = gpu("a_single_voxel_is_found_from_every_side") else { return };
    let renderer = Renderer::new(&gpu).unwrap();
    let depth = Depth::new(5).unwrap();
    let voxels = VoxelSet::from_sorted(depth, vec![morton_encode(17, 3, 29)]).unwrap();
    let (_, dag) = buffers(&voxels);
    let words = GpuWords::upload(&gpu, &dag).unwrap();
    for axis in ["+x", "-x", "+y", "-y", "+z", "-z"] {
        let dir: AxisDir = axis.parse().unwrap();
        let view = View::new(Camera::Ortho(dir), 32, 32, ShadeMode::Normals);
        let frame = renderer.render(&gpu, &words, &view).unwrap().frame;
        let hits: Vec<&Hit> = frame.hits.iter().filter(|h| h.is_hit()).collect();
        assert_eq!(hits.len(), 1, "{axis}");
        assert_eq!(hits[0].cell, [17, 3, 29], "{axis}");
        assert_eq!(hits[0].axis, u32::from(dir.axis), "{axis}: entered through the face across the view axis");
    }
}

/// Coloured frames (colours and smooth normals): the same on the GPU as on the CPU twin wherever
/// a pixel hits the same voxel, for the DAG and the TDAG; the same for SVO, DAG and TDAG (the
/// TDAG's colours are kept in its own voxel order, its walk's), but for a level of detail, whose
/// node shows its first voxel in the buffer's order (the TDAG's first is another voxel of the
/// node); grey and face-lit again when the view turns both off.
#[test]
fn coloured_frames_match_the_cpu_tracer_in_every_structure() {
    let Some(gpu) = gpu("coloured_frames_match_the_cpu_tracer_in_every_structure") else { return };
    let renderer = Renderer::new(&gpu).unwrap();
    let structures = coloured_spot(7);
    let uploads: Vec<GpuWords> = structures
        .iter()
        .map(|(_, words, colours)| {
            let mut g = GpuWords::upload(&gpu, words).unwrap();
            g.attach_attributes(&gpu, colours).unwrap();
            assert!(g.attribute_bytes() >= colours.bytes());
            g
        })
        .collect();
    let (mut compared, mut off_by_one) = (0usize, 0usize);
    for mode in [ShadeMode::Albedo, ShadeMode::Shaded, ShadeMode::Shadows, ShadeMode::Ao, ShadeMode::Normals] {
        for (seed, max_level) in [(0, None), (1, None), (2, Some(5))] {
            let mut view = View::new(seeded_camera(seed), 120, 90, mode);
            view.normals = seed != 1; // smooth normals, and the faces for one view
            view.max_level = max_level.map(|l| structures[0].1.depth().level(l).unwrap());
            let frames: Vec<_> = uploads.iter().map(|g| renderer.render(&gpu, g, &view).unwrap().frame).collect();
            for (k, f) in frames.iter().enumerate().skip(1) {
                let name = structures[k].0;
                if name == "tdag" && max_level.is_some() {
                    assert_eq!(f.hits, frames[0].hits, "{} seed {seed}: {name} and SVO hits differ", mode.name());
                    continue;
                }
                assert_eq!(f.rgba, frames[0].rgba, "{} seed {seed}: {name} and SVO colours differ", mode.name());
            }
            for k in [1, 2] {
                let (name, words, attributes) = &structures[k];
                let cpu = svdag_core::render_coloured(words, Some(attributes), &view).unwrap();
                for (i, (g, c)) in frames[k].hits.iter().zip(&cpu.hits).enumerate() {
                    if g != c {
                        continue; // an adjacent voxel, as the grey parity test allows
                    }
                    compared += 1;
                    let (a, b) = (&frames[k].rgba[4 * i..4 * i + 4], &cpu.rgba[4 * i..4 * i + 4]);
                    let worst = a.iter().zip(b).map(|(x, y)| x.abs_diff(*y)).max().unwrap();
                    assert!(worst <= 1, "{} seed {seed} {name} pixel {i}: GPU {a:?} vs CPU {b:?}", mode.name());
                    off_by_one += usize::from(worst == 1);
                }
                if mode == ShadeMode::Albedo {
                    let distinct: std::collections::HashSet<&[u8]> = cpu.rgba.chunks(4).collect();
                    assert!(distinct.len() > 20, "seed {seed} {name}: the texture shows ({} colours)", distinct.len());
                }
            }
        }
    }
    println!("coloured GPU vs CPU: {compared} pixels compared, {off_by_one} off by one step");
    // Colours off: the grey image of the same structure without colours, on the coloured kernel.
    let grey = GpuWords::upload(&gpu, &structures[1].1).unwrap();
    let mut view = View::new(Camera::DEFAULT, 96, 80, ShadeMode::Shaded);
    view.colours = false;
    view.normals = false;
    let a = renderer.render(&gpu, &uploads[1], &view).unwrap().frame;
    let b = renderer.render(&gpu, &grey, &view).unwrap().frame;
    assert_eq!(a, b, "colours off is the grey image");
    // The colours-only and normals-only variants draw what the full one draws with the other off.
    let (_, dag, _) = &structures[1];
    let full = &uploads[1];
    let empty = svdag_core::AttributeBuffer::new(dag, None, None).unwrap();
    assert!(!empty.has_colours() && !empty.has_normals());
    let spot = svdag_core::Mesh::load(fixtures().join("../../assets/models/spot.obj")).unwrap();
    let (_, c, n) = svdag_core::voxelize_with_normals(
        &spot,
        &svdag_core::GridFrame::enclosing(&spot.bounds()),
        dag.depth(),
        &svdag_core::NoProgress,
    )
    .unwrap();
    let (c, n) = (svdag_core::encode_colours(&c), svdag_core::EncodedNormals::new(&n));
    for (colours, normals) in [(true, false), (false, true)] {
        let buffer = svdag_core::AttributeBuffer::new(dag, colours.then_some(&c), normals.then_some(&n)).unwrap();
        let mut one = GpuWords::upload(&gpu, dag).unwrap();
        one.attach_attributes(&gpu, &buffer).unwrap();
        let mut view = View::new(Camera::DEFAULT, 96, 80, ShadeMode::Shaded);
        (view.colours, view.normals) = (colours, normals);
        let a = renderer.render(&gpu, &one, &view).unwrap().frame;
        let b = renderer.render(&gpu, full, &view).unwrap().frame;
        assert_eq!(a, b, "colours {colours}, normals {normals}: the single-attribute variant differs");
    }
    // A colour buffer made for another structure is refused.
    let mut svo = GpuWords::upload(&gpu, &structures[0].1).unwrap();
    let err = svo.attach_attributes(&gpu, &structures[1].2).expect_err("another structure's colours");
    assert!(err.to_string().contains("another structure"), "{err}");
}
