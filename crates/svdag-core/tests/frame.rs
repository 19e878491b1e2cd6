//! Grid frames chosen by the user (issue 12): `bbox` gives meshes one grid, `voxel_size` one
//! lattice, so that meshes voxelized apart line up voxel for voxel.

mod common;

use common::bunny_mesh as bunny;
use std::collections::HashSet;
use svdag_core::{BuildOptions, Depth, Error, FrameOptions, Mesh, NoProgress, build_mesh, morton_decode};

/// The bunny cut in two meshes by triangle index.
fn halves(m: &Mesh) -> [Mesh; 2] {
    let n = m.triangles.len() / 2;
    [&m.triangles[..n], &m.triangles[n..]].map(|t| Mesh::from_parts("half", m.positions.clone(), t.to_vec()).unwrap())
}

/// Each voxel of a build as its cell on the world lattice of voxel size `s` (the frame's origin
/// in cells plus the voxel).
fn lattice(model: &svdag_core::Model, s: f64) -> HashSet<[i64; 3]> {
    let f = model.frame();
    let base = f.origin.map(|o| (o / s).round() as i64);
    let voxels = model.voxel_set(&svdag_core::MemoryBudget::UNLIMITED).unwrap();
    voxels
        .codes()
        .iter()
        .map(|&c| {
            let v = morton_decode(c);
            [0, 1, 2].map(|k| base[k] + i64::from(v[k]))
        })
        .collect()
}

#[test]
fn meshes_in_one_box_share_one_grid() {
    let whole = bunny();
    let bbox = whole.bounds();
    let options = BuildOptions {
        depth: Some(Depth::new(7).unwrap()),
        frame: FrameOptions { bbox: Some(bbox), voxel_size: None },
        ..Default::default()
    };
    let full = build_mesh("whole", whole.clone(), &options, &NoProgress).unwrap();
    let parts = halves(&whole).map(|h| build_mesh("half", h, &options, &NoProgress).unwrap());
    assert!(parts.iter().all(|p| p.frame() == full.frame()), "one grid");
    let codes = |m: &svdag_core::Model| -> HashSet<u64> {
        m.voxel_set(&svdag_core::MemoryBudget::UNLIMITED).unwrap().codes().iter().copied().collect()
    };
    let union: HashSet<u64> = codes(&parts[0]).union(&codes(&parts[1])).copied().collect();
    assert_eq!(union, codes(&full), "the halves' voxels are the whole's");
    // Without the box each half has its own, smaller grid.
    let own = BuildOptions { frame: FrameOptions::default(), ..options };
    assert_ne!(build_mesh("half", halves(&whole)[0].clone(), &own, &NoProgress).unwrap().frame(), full.frame());
    // Triangles outside the box set no voxels; the box is in the statistics.
    let small = svdag_core::Bounds { min: bbox.min, max: [bbox.max[0], bbox.min[1] + 0.01, bbox.max[2]] };
    let cut = BuildOptions { frame: FrameOptions { bbox: Some(small), voxel_size: None }, ..options };
    let m = build_mesh("cut", whole, &cut, &NoProgress).unwrap();
    assert!(m.stats().voxels < full.stats().voxels);
    assert_eq!(m.stats().frame.origin, m.frame().origin);
}

#[test]
fn meshes_with_one_voxel_size_lie_on_one_lattice() {
    let whole = bunny();
    let s = 0.002;
    let options = BuildOptions { frame: FrameOptions { bbox: None, voxel_size: Some(s) }, ..Default::default() };
    let full = build_mesh("whole", whole.clone(), &options, &NoProgress).unwrap();
    assert_eq!(full.stats().frame.voxel_size, s);
    assert!(full.frame().origin.iter().all(|o| ((o / s).round() * s - o).abs() < 1e-12), "origin on the lattice");
    let parts = halves(&whole).map(|h| build_mesh("half", h, &options, &NoProgress).unwrap());
    let union: HashSet<[i64; 3]> = lattice(&parts[0], s).union(&lattice(&parts[1], s)).copied().collect();
    assert_eq!(union, lattice(&full, s), "the halves' cells are the whole's, on one lattice");
    // The depth is the smallest that covers the mesh.
    let b = whole.bounds();
    let extent = (0..3).map(|k| f64::from(b.max[k]) - full.frame().origin[k]).fold(0.0, f64::max);
    let d = full.depth().get();
    assert!(s * ((1u64 << d) as f64) >= extent && s * ((1u64 << (d - 1)) as f64) < extent, "depth {d}");
}

#[test]
fn bad_frames_are_typed_errors() {
    let m = bunny();
    let b = m.bounds();
    let build = |frame: FrameOptions, depth: Option<u32>| {
        let o = BuildOptions { depth: depth.map(|d| Depth::new(d).unwrap()), frame, ..Default::default() };
        build_mesh("bunny", m.clone(), &o, &NoProgress)
    };
    for size in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(matches!(
            build(FrameOptions { bbox: None, voxel_size: Some(size) }, None),
            Err(Error::BadGridFrame { .. })
        ));
    }
    assert!(matches!(
        build(FrameOptions { bbox: None, voxel_size: Some(0.01) }, Some(7)),
        Err(Error::BadGridFrame { .. })
    ));
    let inverted = svdag_core::Bounds { min: b.max, max: b.min };
    assert!(matches!(
        build(FrameOptions { bbox: Some(inverted), voxel_size: None }, Some(7)),
        Err(Error::BadGridFrame { .. })
    ));
    // A voxel size so small that the depth passes the deepest grid.
    assert!(matches!(
        build(FrameOptions { bbox: None, voxel_size: Some(1e-12) }, None),
        Err(Error::DepthOutOfRange { .. })
    ));
    assert!(matches!(build(FrameOptions::default(), None), Err(Error::DepthRequired { .. })));
}
