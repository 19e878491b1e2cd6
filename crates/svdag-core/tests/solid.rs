//! Solid voxelization (issue 12): a sphere's voxel count within the discretisation bound of its
//! volume, a closed model filled, an open one refused, and the pipeline's rules.

use std::path::Path;
use svdag_core::{
    BuildOptions, ColourMode, Depth, Error, Fill, GridFrame, Mesh, NoProgress, build, build_mesh, fill_solid, voxelize,
};

/// A sphere of radius `r` about `c`: a subdivided octahedron pushed onto the sphere.
fn sphere(c: [f32; 3], r: f32, subdivisions: u32) -> Mesh {
    let mut p: Vec<[f32; 3]> =
        vec![[1., 0., 0.], [-1., 0., 0.], [0., 1., 0.], [0., -1., 0.], [0., 0., 1.], [0., 0., -1.]];
    let mut t: Vec<[u32; 3]> =
        vec![[0, 2, 4], [2, 1, 4], [1, 3, 4], [3, 0, 4], [2, 0, 5], [1, 2, 5], [3, 1, 5], [0, 3, 5]];
    for _ in 0..subdivisions {
        let mut cache = std::collections::HashMap::new();
        let mut mid = |a: u32, b: u32, p: &mut Vec<[f32; 3]>| {
            *cache.entry((a.min(b), a.max(b))).or_insert_with(|| {
                let (x, y) = (p[a as usize], p[b as usize]);
                let m = [0, 1, 2].map(|k| (x[k] + y[k]) / 2.0);
                let l = (m[0] * m[0] + m[1] * m[1] + m[2] * m[2]).sqrt();
                p.push(m.map(|v| v / l));
                p.len() as u32 - 1
            })
        };
        t = t
            .iter()
            .flat_map(|&[a, b, c]| {
                let (ab, bc, ca) = (mid(a, b, &mut p), mid(b, c, &mut p), mid(c, a, &mut p));
                [[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]
            })
            .collect();
    }
    let p = p.into_iter().map(|v| [0, 1, 2].map(|k| c[k] + r * v[k])).collect();
    Mesh::from_parts("sphere", p, t).unwrap()
}

#[test]
fn a_spheres_count_is_within_the_discretisation_bound_of_its_volume() {
    let frame = GridFrame { origin: [0.0; 3], side: 64.0 };
    let depth = Depth::new(6).unwrap();
    for (c, r) in [([32.0, 32.0, 32.0], 20.0f32), ([30.3, 33.1, 31.7], 13.4)] {
        let mesh = sphere(c, r, 5);
        let surface = voxelize(&mesh, &frame, depth, &NoProgress).unwrap();
        let solid = fill_solid("sphere", &mesh, &frame, &surface, &svdag_core::MemoryBudget::UNLIMITED).unwrap();
        assert!(surface.codes().iter().all(|c| solid.codes().binary_search(c).is_ok()), "the surface is kept");
        // The polyhedron lies inside the sphere, its faces within `sag` of it; every voxel whose
        // cell is wholly inside the inner sphere is filled, none outside the outer one.
        let n = solid.len() as f64;
        let sag = f64::from(r) * (1.0 - (std::f64::consts::PI / 64.0).cos());
        let ball = |radius: f64| 4.0 / 3.0 * std::f64::consts::PI * radius.max(0.0).powi(3);
        let (lo, hi) = (ball(f64::from(r) - sag - 3f64.sqrt()), ball(f64::from(r) + 3f64.sqrt()));
        assert!(lo <= n && n <= hi, "r {r}: {n} voxels, volume {:.0}, bounds {lo:.0}–{hi:.0}", ball(f64::from(r)));
        println!("r {r}: {n} voxels against a volume of {:.0}", ball(f64::from(r)));
    }
}

fn fixture(rel: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").join(rel)
}

#[test]
fn the_pipeline_fills_closed_meshes_and_refuses_open_ones() {
    let options = BuildOptions { depth: Some(Depth::new(6).unwrap()), fill: Fill::Solid, ..Default::default() };
    let m = build_mesh("sphere", sphere([0.0; 3], 1.0, 4), &options, &NoProgress).unwrap();
    let surface =
        build_mesh("sphere", sphere([0.0; 3], 1.0, 4), &BuildOptions { fill: Fill::Surface, ..options }, &NoProgress)
            .unwrap();
    assert!(m.stats().voxels > 2 * surface.stats().voxels, "{} vs {}", m.stats().voxels, surface.stats().voxels);
    assert!(m.colours().is_none());
    // The Stanford bunny has holes in its base: no inside to fill.
    let err = build(fixture("tests/fixtures/models/bunny.obj"), &options, &NoProgress).unwrap_err();
    assert!(matches!(err, Error::OpenMesh { .. }), "{err}");
    // Colours asked for, or the streaming path: refused.
    let coloured = BuildOptions { colours: ColourMode::Lossless, ..options };
    assert!(matches!(build_mesh("s", sphere([0.0; 3], 1.0, 2), &coloured, &NoProgress), Err(Error::SolidFill { .. })));
    let streaming = BuildOptions { path: svdag_core::BuildPath::Streaming, ..options };
    assert!(matches!(build_mesh("s", sphere([0.0; 3], 1.0, 2), &streaming, &NoProgress), Err(Error::SolidFill { .. })));
}
