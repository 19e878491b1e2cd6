//! Colour sources (issue 11): OBJ materials and PNG and JPEG textures, the sRGB conversions,
//! texture sampling and its wrap modes, and the colour at a point of a triangle.

use std::path::Path;
use svdag_core::{Appearance, Material, MemoryBudget, Mesh, Texture, Wrap, decode_srgb, encode_srgb};

fn spot() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/models/spot.obj")
}

/// A PNG of `w × h` RGB texels.
fn png(w: u32, h: u32, texels: &[[u8; 3]]) -> Vec<u8> {
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, w, h);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut writer = enc.write_header().unwrap();
        writer.write_image_data(&texels.concat()).unwrap();
    }
    out
}

/// Every PNG colour type decodes to the texels it holds: grey spread to RGB, a missing alpha
/// opaque, 16-bit samples by their high byte, a palette expanded.
#[test]
fn every_png_colour_type_decodes_to_its_texels() {
    use png::{BitDepth, ColorType};
    let encode = |colour: ColorType, depth: BitDepth, data: &[u8], palette: Option<&[u8]>| {
        let mut out = Vec::new();
        {
            let mut enc = png::Encoder::new(&mut out, 2, 1);
            enc.set_color(colour);
            enc.set_depth(depth);
            if let Some(p) = palette {
                enc.set_palette(p.to_vec());
            }
            let mut writer = enc.write_header().unwrap();
            writer.write_image_data(data).unwrap();
        }
        out
    };
    // (colour type, bit depth, the two pixels' samples, the palette, the texels wanted)
    type Case<'a> = (ColorType, BitDepth, &'a [u8], Option<&'a [u8]>, [[u8; 4]; 2]);
    let cases: [Case<'_>; 6] = [
        (ColorType::Grayscale, BitDepth::Eight, &[7, 200], None, [[7, 7, 7, 255], [200, 200, 200, 255]]),
        (ColorType::GrayscaleAlpha, BitDepth::Eight, &[7, 1, 200, 2], None, [[7, 7, 7, 1], [200, 200, 200, 2]]),
        (ColorType::Rgb, BitDepth::Eight, &[1, 2, 3, 4, 5, 6], None, [[1, 2, 3, 255], [4, 5, 6, 255]]),
        (ColorType::Rgba, BitDepth::Eight, &[1, 2, 3, 9, 4, 5, 6, 8], None, [[1, 2, 3, 9], [4, 5, 6, 8]]),
        (
            ColorType::Rgb,
            BitDepth::Sixteen,
            &[1, 0, 2, 0, 3, 0, 4, 0, 5, 0, 6, 0],
            None,
            [[1, 2, 3, 255], [4, 5, 6, 255]],
        ),
        (
            ColorType::Indexed,
            BitDepth::Eight,
            &[1, 0],
            Some(&[10, 20, 30, 40, 50, 60]),
            [[40, 50, 60, 255], [10, 20, 30, 255]],
        ),
    ];
    for (colour, depth, data, palette, want) in cases {
        let bytes = encode(colour, depth, data, palette);
        let t = Texture::from_png(Path::new("t"), "t.png", &bytes, &MemoryBudget::UNLIMITED).unwrap();
        assert_eq!(t.texels, want, "{colour:?} {depth:?}");
    }
}

fn textures() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/fixtures/textures")
}

/// `name` of `tests/fixtures/textures` decoded by the loaders' own entry (by its bytes).
fn fixture_texture(name: &str) -> Texture {
    let bytes = std::fs::read(textures().join(name)).unwrap();
    Texture::decode(Path::new("m.obj"), name, &bytes, &MemoryBudget::UNLIMITED).unwrap()
}

/// JPEG textures decode as an independent decoder does: each fixture against libjpeg's decode of
/// it (Pillow's, saved as the PNG beside it) — baseline 4:4:4, progressive, grey (spread to
/// RGB), CMYK (Adobe's, converted to RGB) and Spot's texture at 256² with 4:2:0 chroma (whose
/// upsampling decoders may do a little differently) — and the 4:4:4 blocks within a few levels
/// of the colours they were made from.
#[test]
fn jpeg_textures_decode_as_libjpeg_does() {
    // Measured: the same texels for the first four, Spot's at most 4 levels apart (0.07 on
    // average); the bounds leave a level for another IDCT's rounding.
    for (name, max_diff, max_mean) in [
        ("blocks.jpg", 1, 0.05),
        ("blocks-progressive.jpg", 1, 0.05),
        ("grey.jpg", 1, 0.05),
        ("cmyk.jpg", 1, 0.05),
        ("spot_texture_256.jpg", 8, 0.2),
    ] {
        let t = fixture_texture(name);
        let oracle = fixture_texture(&name.replace(".jpg", ".libjpeg.png"));
        assert_eq!((t.width, t.height), (oracle.width, oracle.height), "{name}");
        let diffs: Vec<u32> = t
            .texels
            .iter()
            .zip(&oracle.texels)
            .flat_map(|(a, b)| (0..4).map(move |k| u32::from(a[k].abs_diff(b[k]))))
            .collect();
        let max = diffs.iter().copied().max().unwrap();
        let mean = f64::from(diffs.iter().sum::<u32>()) / diffs.len() as f64;
        assert!(max <= max_diff && mean <= max_mean, "{name}: largest difference {max}, mean {mean}");
    }
    // The blocks: eight 8×8 squares of one colour each, quality 100, no chroma subsampling.
    let colours =
        [[255, 0, 0], [0, 255, 0], [0, 0, 255], [255, 255, 0], [0, 255, 255], [255, 0, 255], [255; 3], [40, 80, 120]];
    let t = fixture_texture("blocks.jpg");
    for (i, texel) in t.texels.iter().enumerate() {
        let (x, y) = (i % 32, i / 32);
        let want: [u8; 3] = colours[x / 8 + 4 * (y / 8)];
        assert!((0..3).all(|k| texel[k].abs_diff(want[k]) <= 3) && texel[3] == 255, "({x}, {y}): {texel:?}");
    }
    assert_eq!(fixture_texture("blocks-progressive.jpg").texels, t.texels);
}

/// A texture's format is told by its bytes: a PNG named `.jpg` decodes as a PNG, anything else
/// is refused by name.
#[test]
fn textures_are_told_by_their_bytes() {
    let budget = MemoryBudget::UNLIMITED;
    let bytes = png(2, 1, &[[1, 2, 3], [4, 5, 6]]);
    let t = Texture::decode(Path::new("m.obj"), "really-a-png.jpg", &bytes, &budget).unwrap();
    assert_eq!(t.texels, vec![[1, 2, 3, 255], [4, 5, 6, 255]]);
    for bytes in [&b"GIF89a"[..], b"", b"\xff\xd8"] {
        let err = Texture::decode(Path::new("m.obj"), "t.gif", bytes, &budget).unwrap_err().to_string();
        assert!(err.contains("t.gif") && err.contains("only PNG and JPEG textures are read"), "{err}");
    }
    // A JPEG over the texel limit is refused from its header, before it is decoded.
    let jpeg = std::fs::read(textures().join("blocks.jpg")).unwrap();
    let small = MemoryBudget::bytes(4 * 32 * 16 - 4);
    let err = Texture::decode(Path::new("m.obj"), "blocks.jpg", &jpeg, &small).unwrap_err();
    assert!(matches!(err, svdag_core::Error::LimitExceeded { value: 512, .. }), "{err:?}");
}

/// An OBJ with a JPEG texture colours its voxels from the JPEG's texels: the same colours,
/// voxel for voxel, as the same texels given as a PNG.
#[test]
fn an_obj_with_a_jpeg_texture_is_coloured_by_its_texels() {
    use svdag_core::{BuildOptions, Depth, NoProgress, build};
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy(spot(), dir.path().join("spot.obj")).unwrap();
    let jpeg = textures().join("spot_texture_256.jpg");
    std::fs::copy(&jpeg, dir.path().join("spot_texture.jpg")).unwrap();
    let t = fixture_texture("spot_texture_256.jpg");
    let rgb: Vec<[u8; 3]> = t.texels.iter().map(|c| [c[0], c[1], c[2]]).collect();
    std::fs::write(dir.path().join("spot_texture.png"), png(t.width, t.height, &rgb)).unwrap();
    let options = BuildOptions { depth: Some(Depth::new(7).unwrap()), ..Default::default() };
    let mut colours = Vec::new();
    for texture in ["spot_texture.jpg", "spot_texture.png"] {
        std::fs::write(dir.path().join("spot.mtl"), format!("newmtl spot\nmap_Kd {texture}\n")).unwrap();
        let model = build(dir.path().join("spot.obj"), &options, &NoProgress).unwrap();
        colours.push(model.colours().expect("coloured from the texture").decode());
    }
    assert_eq!(colours[0], colours[1]);
    // Not one colour: the texture's patches show.
    assert!(colours[0].iter().any(|c| *c != colours[0][0]));
}

#[test]
fn srgb_round_trips_every_byte() {
    for v in 0..=255u8 {
        assert_eq!(encode_srgb(decode_srgb(v)), v, "{v}");
    }
    assert_eq!((encode_srgb(-1.0), encode_srgb(2.0), encode_srgb(f32::NAN)), (0, 255, 0));
}

/// The encoder equals its definition (the count of the sRGB midpoints' linear values at or below
/// the input) on dense sweeps of `[0, 1]` (by value and by bit pattern) and at every threshold and
/// its neighbours.
#[test]
fn srgb_encoding_equals_its_definition() {
    let thresholds: Vec<f32> = (0..255)
        .map(|k| {
            let v = (k as f64 + 0.5) / 255.0;
            (if v <= 0.04045 { v / 12.92 } else { ((v + 0.055) / 1.055).powf(2.4) }) as f32
        })
        .collect();
    let reference = |c: f32| thresholds.partition_point(|&x| x <= c) as u8;
    let mut inputs: Vec<f32> = (0..=1_000_000).map(|i| i as f32 / 1_000_000.0).collect();
    for &t in &thresholds {
        inputs.extend([f32::from_bits(t.to_bits() - 1), t, f32::from_bits(t.to_bits() + 1)]);
    }
    inputs.extend((0..=4096).map(|b| b as f32 / 4096.0));
    // Every 1024th `f32` from 2^-14 to 1, and the bit patterns either side of each step (the
    // encoder's buckets start at such patterns).
    let (low, one) = (2f32.powi(-14).to_bits(), 1f32.to_bits());
    for b in (low..=one).step_by(1024) {
        inputs.extend([b - 1, b, b + 1].map(f32::from_bits));
    }
    for c in inputs {
        assert_eq!(encode_srgb(c), reference(c), "{c:e}");
    }
}

#[test]
fn sampling_hits_texel_centres_and_wraps() {
    let texels = [[255, 0, 0], [0, 255, 0], [0, 0, 255], [255, 255, 255]];
    let bytes = png(2, 2, &texels);
    let mut t = Texture::from_png(Path::new("t"), "t.png", &bytes, &MemoryBudget::UNLIMITED).unwrap();
    assert_eq!((t.width, t.height), (2, 2));
    let rgb = |c: [f32; 4]| [encode_srgb(c[0]), encode_srgb(c[1]), encode_srgb(c[2])];
    // Texel centres, v down the image.
    for (i, uv) in [[0.25, 0.25], [0.75, 0.25], [0.25, 0.75], [0.75, 0.75]].into_iter().enumerate() {
        assert_eq!(rgb(t.sample(uv)), texels[i], "texel {i}");
        // One period away under repeat.
        assert_eq!(rgb(t.sample([uv[0] + 3.0, uv[1] - 2.0])), texels[i], "texel {i} repeated");
    }
    // Halfway between red and green: the average in linear light, not in sRGB bytes.
    let mid = t.sample([0.5, 0.25]);
    assert!((mid[0] - 0.5).abs() < 1e-6 && (mid[1] - 0.5).abs() < 1e-6 && mid[2] == 0.0, "{mid:?}");
    // Past the right edge: clamp keeps the edge texel, mirror reflects, repeat wraps to column 0.
    t.wrap = [Wrap::ClampToEdge; 2];
    assert_eq!(rgb(t.sample([1.75, 0.25])), texels[1]);
    t.wrap = [Wrap::MirroredRepeat; 2];
    assert_eq!(rgb(t.sample([1.25, 0.25])), texels[1]);
    assert_eq!(rgb(t.sample([1.75, 0.25])), texels[0]);
    t.wrap = [Wrap::Repeat; 2];
    assert_eq!(rgb(t.sample([1.25, 0.25])), texels[0]);
    // Far-off and non-finite coordinates give some colour in range, never a panic or a NaN (a
    // fuzzing finding).
    assert!(t.sample([1e30, f64::NAN]).iter().all(|c| (0.0..=1.0).contains(c)));
}

#[test]
fn an_obj_material_colours_its_faces_with_vt_pointing_up() {
    let dir = tempfile::tempdir().unwrap();
    let texels = [[255, 0, 0], [0, 255, 0], [0, 0, 255], [255, 255, 255]];
    std::fs::write(dir.path().join("t.png"), png(2, 2, &texels)).unwrap();
    std::fs::create_dir(dir.path().join("lib")).unwrap();
    // The texture is found relative to the library, the library relative to the OBJ.
    std::fs::write(
        dir.path().join("lib/m.mtl"),
        "newmtl tex\nKd 1 1 1\nmap_Kd ../t.png\nnewmtl half\nKd 0.5 0.5 0.5\n",
    )
    .unwrap();
    // OBJ's vt has v pointing up: (0.25, 0.75) is the top-left texel.
    let obj = "mtllib lib/m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0.25 0.75\nvt 0.75 0.25\nusemtl tex\nf 1/1 2/1 3/1\nf 1/2 2/2 3/2\nusemtl half\nf 1 2 3\n";
    std::fs::write(dir.path().join("m.obj"), obj).unwrap();
    let mesh = Mesh::load(dir.path().join("m.obj"));
    // `../t.png` from `lib/` is inside the OBJ's folder only by resolving `..`, which is refused.
    assert!(
        matches!(mesh, Err(svdag_core::Error::Mesh { problem: svdag_core::MeshProblem::Resource { .. }, .. })),
        "{mesh:?}"
    );
    std::fs::write(dir.path().join("lib/m.mtl"), "newmtl tex\nKd 1 1 1\nmap_Kd t.png\nnewmtl half\nKd 0.5 0.5 0.5\n")
        .unwrap();
    std::fs::rename(dir.path().join("t.png"), dir.path().join("lib/t.png")).unwrap();
    let mesh = Mesh::load(dir.path().join("m.obj")).unwrap();
    let a = mesh.appearance.as_ref().expect("coloured");
    let third = [1.0 / 3.0; 3];
    assert_eq!(a.colour(0, third), texels[0]);
    assert_eq!(a.colour(1, third), texels[3]);
    assert_eq!(a.colour(2, third), [encode_srgb(0.5); 3]);
    // Without colours, the same file loads its geometry alone.
    let plain = Mesh::load_geometry(dir.path().join("m.obj")).unwrap();
    assert_eq!((plain.triangles, plain.appearance), (mesh.triangles.clone(), None));
}

#[test]
fn spot_loads_with_its_texture_and_the_bunny_without_colours() {
    let mesh = Mesh::load(spot()).unwrap();
    let a = mesh.appearance.as_ref().expect("Spot is textured");
    assert_eq!((a.textures.len(), a.textures[0].width, a.textures[0].height), (1, 1024, 1024));
    assert_eq!((a.corner_uvs.len(), a.triangle_materials.len()), (3 * mesh.triangles.len(), mesh.triangles.len()));
    // Its colours are the texture's: at a corner whose vt is a texel centre, that texel.
    let t = &a.textures[0];
    for tri in [0usize, 1000, 5000] {
        let uv = a.corner_uvs[3 * tri];
        let (x, y) = ((f64::from(uv[0]) * 1024.0).floor() as usize, (f64::from(uv[1]) * 1024.0).floor() as usize);
        let centre = [(x as f64 + 0.5) / 1024.0, (y as f64 + 0.5) / 1024.0];
        let texel = t.texels[y.min(1023) * 1024 + x.min(1023)];
        let s = t.sample(centre);
        assert_eq!([encode_srgb(s[0]), encode_srgb(s[1]), encode_srgb(s[2])], [texel[0], texel[1], texel[2]]);
        let c = a.colour(tri, [1.0, 0.0, 0.0]);
        let s = t.sample([f64::from(uv[0]), f64::from(uv[1])]);
        assert_eq!(c, [encode_srgb(s[0]), encode_srgb(s[1]), encode_srgb(s[2])]);
    }
    let bunny = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/fixtures/models/bunny.obj");
    assert!(Mesh::load(bunny).unwrap().appearance.is_none());
}

/// A voxel's colour is the texture sampled at its point, encoded: on Spot (a white material, whose
/// texels the colour takes unfiltered where the four around a point are equal) at many points of
/// every triangle, against [`Texture::sample`] and [`encode_srgb`]; and the same with a grey base
/// (the general path), against the product.
#[test]
fn surface_colours_are_the_encoded_texture_samples() {
    let mesh = Mesh::load(spot()).unwrap();
    let mut a = mesh.appearance.clone().unwrap();
    let encode = |c: [f32; 4]| [encode_srgb(c[0]), encode_srgb(c[1]), encode_srgb(c[2])];
    let mut x = 5u64;
    let mut unit = || {
        x = x.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
        (x >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut points = Vec::new();
    for tri in 0..mesh.triangles.len() {
        for _ in 0..20 {
            let (u, v) = (unit(), unit());
            let (u, v) = if u + v > 1.0 { (1.0 - u, 1.0 - v) } else { (u, v) };
            points.push((tri, [1.0 - u - v, u, v]));
        }
    }
    let uv_of = |a: &Appearance, tri: usize, b: [f64; 3]| {
        let k = &a.corner_uvs[3 * tri..3 * tri + 3];
        [0, 1].map(|c| b[0] * f64::from(k[0][c]) + b[1] * f64::from(k[1][c]) + b[2] * f64::from(k[2][c]))
    };
    let t = a.textures[0].clone();
    for &(tri, b) in &points {
        assert_eq!(a.colour(tri, b), encode(t.sample(uv_of(&a, tri, b))), "triangle {tri} at {b:?}");
    }
    a.materials[0].base = [0.5, 0.5, 0.5, 1.0];
    for &(tri, b) in &points {
        let s = t.sample(uv_of(&a, tri, b));
        assert_eq!(a.colour(tri, b), encode([0.5 * s[0], 0.5 * s[1], 0.5 * s[2], 1.0]), "grey {tri} at {b:?}");
    }
}

#[test]
fn base_and_vertex_colours_multiply_in_linear_light() {
    let mut mesh = Mesh::from_parts("t", vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], vec![[0, 1, 2]]).unwrap();
    mesh.appearance = Some(Appearance {
        materials: vec![Material { base: [0.2, 0.4, 0.6, 1.0], texture: None }],
        triangle_materials: vec![0],
        corner_colours: vec![[1.0, 0.5, 0.0, 1.0]; 3],
        ..Default::default()
    });
    let a = mesh.appearance.as_ref().unwrap();
    assert_eq!(a.colour(0, [0.2, 0.3, 0.5]), [encode_srgb(0.2), encode_srgb(0.2), encode_srgb(0.0)]);
    assert!(a.is_coloured());
    assert!(
        !Appearance { materials: vec![Material::default()], triangle_materials: vec![0], ..Default::default() }
            .is_coloured()
    );
}

mod voxel_colours {
    use super::*;
    use svdag_core::{Depth, GridFrame, NoProgress, voxelize, voxelize_coloured};

    fn spot_mesh() -> Mesh {
        Mesh::load(spot()).unwrap()
    }

    #[test]
    fn same_voxels_as_geometry_and_same_colours_on_any_thread_count() {
        let mesh = spot_mesh();
        let frame = GridFrame::enclosing(&mesh.bounds());
        let depth = Depth::new(8).unwrap();
        let plain = voxelize(&mesh, &frame, depth, &NoProgress).unwrap();
        let run = |threads| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| voxelize_coloured(&mesh, &frame, depth, &NoProgress).unwrap())
        };
        let (voxels, colours) = run(1);
        assert_eq!(voxels, plain);
        assert_eq!(colours.len(), voxels.len());
        assert_eq!(run(3).1, colours, "three threads give the same colours as one");
        // Spot is not one colour.
        let distinct: std::collections::BTreeSet<[u8; 3]> = colours.iter().copied().collect();
        assert!(distinct.len() > 100, "{} distinct colours", distinct.len());
    }

    #[test]
    fn each_voxel_takes_the_nearest_overlapping_triangle() {
        // The slow rule: voxelize each triangle alone, and for every voxel keep the triangle
        // whose surface comes nearest its centre (ties to the lower index).
        let mesh = spot_mesh();
        let frame = GridFrame::enclosing(&mesh.bounds());
        let depth = Depth::new(5).unwrap();
        let (voxels, colours) = voxelize_coloured(&mesh, &frame, depth, &NoProgress).unwrap();
        let a = mesh.appearance.clone().unwrap();
        let mut best: std::collections::BTreeMap<u64, (f32, usize, [f64; 3])> = Default::default();
        let grid = |p: [f32; 3]| frame.to_grid(depth, p);
        for (t, tri) in mesh.triangles.iter().enumerate() {
            let one = Mesh::from_parts("t", tri.iter().map(|&i| mesh.positions[i as usize]).collect(), vec![[0, 1, 2]])
                .unwrap();
            let v = tri.map(|i| grid(mesh.positions[i as usize]));
            for &code in voxelize(&one, &frame, depth, &NoProgress).unwrap().codes() {
                let c = svdag_core::morton_decode(code).map(|x| f64::from(x) + 0.5);
                // Nearest point by brute force over a fine barycentric grid, refined.
                let (d2, bary) = nearest_by_search(&v, c);
                let e = best.entry(code).or_insert((f32::INFINITY, usize::MAX, [0.0; 3]));
                if (d2 as f32, t) < (e.0, e.1) {
                    *e = (d2 as f32, t, bary);
                }
            }
        }
        assert_eq!(best.len(), voxels.len());
        let mut mismatched = 0;
        for ((_, &(_, t, bary)), &got) in best.iter().zip(&colours) {
            let want = a.colour(t, bary);
            // The search's nearest point is within a hair of the exact one: allow one step of
            // the 8-bit value where the texture changes there.
            if want.iter().zip(got).any(|(&w, g)| w.abs_diff(g) > 1) {
                mismatched += 1;
            }
        }
        assert!(mismatched * 200 < colours.len(), "{mismatched} of {} voxels differ", colours.len());
    }

    /// The nearest point of triangle `v` to `p`, by a barycentric grid search refined around its
    /// best cell (independent of the closed-form solution the voxelizer uses).
    fn nearest_by_search(v: &[[f64; 3]; 3], p: [f64; 3]) -> (f64, [f64; 3]) {
        let at = |b: [f64; 3]| {
            let q = [0, 1, 2].map(|k| b[0] * v[0][k] + b[1] * v[1][k] + b[2] * v[2][k]);
            (0..3).map(|k| (q[k] - p[k]).powi(2)).sum::<f64>()
        };
        let (mut centre, mut step) = ([1.0 / 3.0, 1.0 / 3.0], 0.5f64);
        let mut best = (f64::INFINITY, [1.0, 0.0, 0.0]);
        for _ in 0..40 {
            for i in -4..=4 {
                for j in -4..=4 {
                    let (b1, b2) = (centre[0] + f64::from(i) * step / 4.0, centre[1] + f64::from(j) * step / 4.0);
                    let (b1, b2) = (b1.clamp(0.0, 1.0), b2.clamp(0.0, 1.0));
                    let (b1, b2) = if b1 + b2 > 1.0 { (b1 / (b1 + b2), b2 / (b1 + b2)) } else { (b1, b2) };
                    let b = [1.0 - b1 - b2, b1, b2];
                    let d = at(b);
                    if d < best.0 {
                        best = (d, b);
                    }
                }
            }
            centre = [best.1[1], best.1[2]];
            step *= 0.5;
        }
        best
    }
}

#[test]
fn gltf_base_colour_texture_sampler_and_vertex_colours() {
    use base64::Engine;
    let b64 = |b: &[u8]| base64::engine::general_purpose::STANDARD.encode(b);
    // One triangle: positions (f32 vec3), TEXCOORD_1 (f32 vec2), COLOR_0 (normalized u8 vec4).
    let mut buf = Vec::new();
    for p in [[0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]] {
        p.iter().for_each(|c| buf.extend_from_slice(&c.to_le_bytes()));
    }
    // Every corner samples u = 1.25, past the right edge (clamped by the sampler), v = 0.25.
    for _ in 0..3 {
        [1.25f32, 0.25].iter().for_each(|c| buf.extend_from_slice(&c.to_le_bytes()));
    }
    buf.extend_from_slice(&[255, 128, 0, 255, 255, 128, 0, 255, 255, 128, 0, 255]);
    let texels = [[255, 0, 0], [0, 255, 0], [0, 0, 255], [255, 255, 255]];
    let gltf = serde_json::json!({
        "asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}, {"attributes": {"POSITION": 0, "TEXCOORD_1": 1, "COLOR_0": 2}, "material": 0}]}],
        "materials": [{"pbrMetallicRoughness": {"baseColorFactor": [0.5, 1.0, 1.0, 1.0], "baseColorTexture": {"index": 0, "texCoord": 1}}}],
        "textures": [{"source": 0, "sampler": 0}],
        "samplers": [{"wrapS": 33071, "wrapT": 10497}],
        "images": [{"uri": format!("data:image/png;base64,{}", b64(&png(2, 2, &texels)))}],
        "buffers": [{"byteLength": buf.len(), "uri": format!("data:application/octet-stream;base64,{}", b64(&buf))}],
        "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 36}, {"buffer": 0, "byteOffset": 36, "byteLength": 24}, {"buffer": 0, "byteOffset": 60, "byteLength": 12}],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]},
            {"bufferView": 1, "componentType": 5126, "count": 3, "type": "VEC2"},
            {"bufferView": 2, "componentType": 5121, "normalized": true, "count": 3, "type": "VEC4"}
        ]
    });
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("t.gltf");
    std::fs::write(&path, gltf.to_string()).unwrap();
    let mesh = Mesh::load(&path).unwrap();
    let a = mesh.appearance.as_ref().expect("coloured");
    assert_eq!((a.textures.len(), a.textures[0].wrap), (1, [Wrap::ClampToEdge, Wrap::Repeat]));
    // Clamped to the right column, top row: green; × base (0.5, 1, 1) × vertex (1, 128/255, 0).
    let want = [encode_srgb(0.0), encode_srgb(128.0 / 255.0), encode_srgb(0.0)];
    assert_eq!(a.colour(1, [1.0 / 3.0; 3]), want);
    // The first primitive has no material, coordinates or colours: white, its corners filled in.
    assert_eq!((a.corner_uvs.len(), a.corner_colours.len(), a.colour(0, [1.0 / 3.0; 3])), (6, 6, [255; 3]));
    // The same file without colours.
    assert!(Mesh::load_geometry(&path).unwrap().appearance.is_none());
    // The textured triangle alone (the white one, in the same place, is every voxel's nearest),
    // built from its file, whose texture the build decodes beside its first pass: the colours of
    // the mesh loaded whole, its sampler's clamp kept (repeated, u = 1.25 is the left column's
    // red, not green).
    let mut textured = gltf.clone();
    textured["meshes"][0]["primitives"] = serde_json::json!([gltf["meshes"][0]["primitives"][1]]);
    let textured_path = dir.path().join("textured.gltf");
    std::fs::write(&textured_path, textured.to_string()).unwrap();
    let o = svdag_core::BuildOptions { depth: Some(svdag_core::Depth::new(4).unwrap()), ..Default::default() };
    let from_file = svdag_core::build(&textured_path, &o, &svdag_core::NoProgress).unwrap();
    let whole = Mesh::load(&textured_path).unwrap();
    let built = svdag_core::build_mesh("t", whole.clone(), &o, &svdag_core::NoProgress).unwrap();
    assert!(from_file.colours().is_some() && from_file.colours() == built.colours());
    let mut repeated = whole;
    repeated.appearance.as_mut().unwrap().textures[0].wrap = [Wrap::Repeat; 2];
    let repeated = svdag_core::build_mesh("t", repeated, &o, &svdag_core::NoProgress).unwrap();
    assert_ne!(repeated.colours(), from_file.colours());
    // A JPEG image (glTF's other core format) loads; one that is not really a JPEG is refused
    // with its name; a GIF is not read; the geometry loads whatever the image.
    let mut jpeg = gltf.clone();
    let blocks = std::fs::read(textures().join("blocks.jpg")).unwrap();
    jpeg["images"][0]["uri"] = format!("data:image/jpeg;base64,{}", b64(&blocks)).into();
    std::fs::write(&path, jpeg.to_string()).unwrap();
    let a = Mesh::load(&path).unwrap().appearance.expect("coloured");
    assert_eq!((a.textures[0].width, a.textures[0].height), (32, 16));
    for (bytes, problem) in [(&b"\xff\xd8\xff\xe0 not really"[..], "Decode"), (b"GIF89a", "only PNG and JPEG textures")]
    {
        jpeg["images"][0]["uri"] = format!("data:image/jpeg;base64,{}", b64(bytes)).into();
        std::fs::write(&path, jpeg.to_string()).unwrap();
        let err = format!("{:?}", Mesh::load(&path).unwrap_err());
        assert!(err.contains(problem) && err.contains("data URI"), "{err}");
        assert!(Mesh::load_geometry(&path).is_ok());
    }
}

mod pipeline {
    use super::*;
    use svdag_core::{BuildOptions, BuildPath, ColourMode, Depth, Error, NoProgress, build, voxelize_coloured};

    fn options(colours: ColourMode, path: BuildPath) -> BuildOptions {
        BuildOptions { depth: Some(Depth::new(7).unwrap()), colours, path, ..Default::default() }
    }

    #[test]
    fn builds_carry_colours_when_asked_and_cost_nothing_otherwise() {
        let model = build(spot(), &options(ColourMode::Auto, BuildPath::Auto), &NoProgress).unwrap();
        let colours = model.colours().expect("Spot is coloured by default");
        assert_eq!(colours.voxels, model.stats().voxels);
        // The colours are the voxelizer's, in voxel order.
        let mesh = Mesh::load(spot()).unwrap();
        let frame = model.frame();
        let (voxels, expected) = voxelize_coloured(&mesh, &frame, model.depth(), &NoProgress).unwrap();
        assert_eq!(voxels.codes().len() as u64, colours.voxels);
        assert_eq!(colours.decode(), expected);
        let stats = model.stats().colours.as_ref().expect("colour figures");
        assert_eq!((stats.bytes, stats.psnr_db), (colours.bytes(), None));
        let json: serde_json::Value = serde_json::from_str(&model.stats().to_json()).unwrap();
        assert_eq!(json["colours"]["codec"], colours.codec.name());
        // None: no colours, the same geometry.
        let plain = build(spot(), &options(ColourMode::None, BuildPath::Auto), &NoProgress).unwrap();
        assert!(plain.colours().is_none() && plain.stats().colours.is_none());
        assert_eq!(plain.dag().words(), model.dag().words());
        // A colourless mesh: nothing, whatever the mode; JSON null.
        let bunny = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/fixtures/models/bunny.obj");
        let b = build(&bunny, &options(ColourMode::Lossless, BuildPath::Auto), &NoProgress).unwrap();
        assert!(b.colours().is_none() && b.colour_note().is_none());
        let json: serde_json::Value = serde_json::from_str(&b.stats().to_json()).unwrap();
        assert!(json["colours"].is_null());
    }

    #[test]
    fn stats_read_back_from_their_json() {
        let spot_model = build(
            spot(),
            &BuildOptions {
                normals: svdag_core::NormalMode::Auto,
                ..options(ColourMode::Lossy { max_error: 8 }, BuildPath::Auto)
            },
            &NoProgress,
        )
        .unwrap();
        let bunny = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/fixtures/models/bunny.obj");
        let bunny_model = build(&bunny, &options(ColourMode::Auto, BuildPath::Auto), &NoProgress).unwrap();
        for stats in [spot_model.stats(), bunny_model.stats()] {
            assert_eq!(&svdag_core::Stats::from_json(&stats.to_json()).unwrap(), stats);
        }
        assert!(spot_model.stats().colours.is_some() && spot_model.stats().normals.is_some());
        // Anything else is a typed error, an unknown codec name included.
        let renamed = spot_model.stats().to_json().replacen("block_palette", "jpeg", 1);
        for bad in ["", "{}", "[1, 2]", renamed.as_str()] {
            assert!(matches!(svdag_core::Stats::from_json(bad), Err(Error::BadStatsJson(_))), "{bad:.40}");
        }
    }

    #[test]
    fn lossy_colours_stay_within_their_error_and_report_psnr() {
        let lossless = build(spot(), &options(ColourMode::Lossless, BuildPath::Auto), &NoProgress).unwrap();
        let exact = lossless.colours().unwrap().decode();
        assert!(lossless.stats().colours.as_ref().unwrap().psnr_db.is_none());
        let lossy = build(spot(), &options(ColourMode::Lossy { max_error: 8 }, BuildPath::Auto), &NoProgress).unwrap();
        let approx = lossy.colours().unwrap().decode();
        assert!(exact.iter().zip(&approx).all(|(a, b)| (0..3).all(|k| a[k].abs_diff(b[k]) <= 8)));
        let stats = lossy.stats().colours.as_ref().unwrap();
        assert!(stats.bytes < lossless.stats().colours.as_ref().unwrap().bytes);
        let psnr = stats.psnr_db.expect("lossy colours have a PSNR");
        assert!(
            (psnr - svdag_core::colour_psnr(&exact, &approx)).abs() < 1e-9 && psnr >= 20.0 * (255.0f64 / 8.0).log10()
        );
        assert_eq!(lossy.dag().words(), lossless.dag().words(), "colours never change the geometry");
    }

    /// The streaming path makes the same colours and normals as the in-memory one, voxel for
    /// voxel, whatever the region size (regions come in Morton order, their voxels in order).
    #[test]
    fn streaming_colours_and_normals_equal_the_in_memory_ones() {
        let mesh = svdag_core::Mesh::load(spot()).unwrap();
        let frame = svdag_core::GridFrame::enclosing(&mesh.bounds());
        let depth = svdag_core::Depth::new(9).unwrap();
        let (voxels, colours, normals) = svdag_core::voxelize_with_normals(&mesh, &frame, depth, &NoProgress).unwrap();
        for region_bits in [7, 8, 9] {
            let o = svdag_core::StreamOptions { region_bits, colours: true, normals: true };
            let s = svdag_core::build_dag_streaming(&mesh, &frame, depth, &o, &NoProgress).unwrap();
            assert!(region_bits == 9 || s.regions > 1, "several regions");
            assert_eq!(s.voxels, voxels.len() as u64);
            assert_eq!(s.colours.as_deref(), Some(&colours[..]), "colours, regions of 2^{region_bits}");
            assert_eq!(s.normals.as_deref(), Some(&normals[..]), "normals, regions of 2^{region_bits}");
        }
        let o = svdag_core::StreamOptions { region_bits: 7, colours: false, normals: false };
        let s = svdag_core::build_dag_streaming(&mesh, &frame, depth, &o, &NoProgress).unwrap();
        assert!(s.colours.is_none() && s.normals.is_none());
        // Through the pipeline: the same model either way.
        let streamed = build(spot(), &options(ColourMode::Auto, BuildPath::Streaming), &NoProgress).unwrap();
        let in_memory = build(spot(), &options(ColourMode::Auto, BuildPath::InMemory), &NoProgress).unwrap();
        assert_eq!(streamed.colours(), in_memory.colours());
        assert!(streamed.colours().is_some() && streamed.colour_note().is_none());
        assert_eq!(streamed.dag().words(), in_memory.dag().words());
    }

    /// A build that fits the budget only without its colours leaves out the ones `Auto` asked
    /// for, with a note; required ones stop it.
    #[test]
    fn attributes_that_do_not_fit_are_left_out_under_auto() {
        let mesh = svdag_core::Mesh::load(spot()).unwrap();
        let frame = svdag_core::GridFrame::enclosing(&mesh.bounds());
        let depth = Depth::new(9).unwrap();
        let geometry = svdag_core::estimate(&mesh, &frame, depth, 11);
        let with = geometry.with_attributes(true, true);
        assert!(with.in_memory_bytes > geometry.in_memory_bytes);
        // Room for the geometry, not for the attributes (the budget keeps a headroom share).
        let budget = svdag_core::MemoryBudget::bytes((geometry.in_memory_bytes + with.in_memory_bytes) / 2 * 100 / 90);
        let o = BuildOptions {
            depth: Some(depth),
            path: BuildPath::InMemory,
            budget,
            normals: svdag_core::NormalMode::Auto,
            ..Default::default()
        };
        let model = build_mesh_from(&o);
        match model {
            Ok(m) => {
                assert!(m.colours().is_none() && m.normals().is_none());
                assert!(
                    m.colour_note().is_some_and(|n| n.contains("colours and normals left out")),
                    "{:?}",
                    m.colour_note()
                );
            }
            Err(e) => panic!("the geometry fits: {e}"),
        }
        // Colours required: they stay, the normals go (the two did not fit, the colours do).
        let required = BuildOptions { colours: ColourMode::Lossless, ..o };
        let m = build_mesh_from(&required).unwrap();
        assert!(m.colours().is_some() && m.normals().is_none());
        assert!(m.colour_note().is_some_and(|n| n.starts_with("normals left out")), "{:?}", m.colour_note());
        // Both required: the build stops.
        let both = BuildOptions { normals: svdag_core::NormalMode::Required, ..required };
        assert!(matches!(build_mesh_from(&both), Err(Error::OverBudget { .. })));
        // From the file, whose texture is decoded in the build, its texels counted the same
        // (from its header) in the estimate: the same choices.
        let m = build(spot(), &required, &NoProgress).unwrap();
        assert!(m.colours().is_some() && m.normals().is_none());
        assert!(m.colour_note().is_some_and(|n| n.starts_with("normals left out")), "{:?}", m.colour_note());
        assert!(matches!(build(spot(), &both, &NoProgress), Err(Error::OverBudget { .. })));
    }

    fn build_mesh_from(o: &BuildOptions) -> svdag_core::Result<svdag_core::Model> {
        svdag_core::build_mesh("spot", svdag_core::Mesh::load(spot()).unwrap(), o, &NoProgress)
    }

    /// An OBJ embedded in a program, its files given by a closure: the model of the same files
    /// built from the folder; a texture that is not there leaves the colours out under `Auto`
    /// (with a note) and stops a build that requires them.
    #[test]
    fn an_embedded_obj_builds_as_its_file_does() {
        let folder = spot().parent().unwrap().to_owned();
        let obj = std::fs::read(spot()).unwrap();
        let files = |name: &str| std::fs::read(folder.join(name)).ok();
        let o = options(ColourMode::Auto, BuildPath::InMemory);
        let embedded = svdag_core::build_obj_with("spot.obj", &obj, &files, &o, &NoProgress).unwrap();
        let from_file = build(spot(), &o, &NoProgress).unwrap();
        assert!(embedded.colours().is_some() && embedded.colour_note().is_none());
        assert_eq!(embedded.colours(), from_file.colours());
        assert_eq!(embedded.dag().words(), from_file.dag().words());
        let no_texture = |name: &str| (name == "spot.mtl").then(|| std::fs::read(folder.join(name)).unwrap());
        let auto = svdag_core::build_obj_with("spot.obj", &obj, &no_texture, &o, &NoProgress).unwrap();
        assert!(auto.colours().is_none() && auto.colour_note().is_some_and(|n| n.contains("spot_texture.png")));
        assert_eq!(auto.dag().words(), from_file.dag().words());
        let lossless = options(ColourMode::Lossless, BuildPath::InMemory);
        let required = svdag_core::build_obj_with("spot.obj", &obj, &no_texture, &lossless, &NoProgress);
        assert!(required.as_ref().is_err_and(Error::is_colour_problem), "{required:?}");
        let none = options(ColourMode::None, BuildPath::InMemory);
        let plain = svdag_core::build_obj_with("spot.obj", &obj, &no_texture, &none, &NoProgress).unwrap();
        assert!(plain.colours().is_none() && plain.colour_note().is_none());
    }

    /// Textures that will not load: one refused from its first bytes, when the mesh is loaded;
    /// truncated ones (PNG, JPEG), whose headers read and whose data does not, when the build
    /// decodes them (beside its first pass in memory, before it when streamed). Either way a
    /// note under `Auto`, with the geometry built; an error when colours are required.
    #[test]
    fn unloadable_colours_are_notes_under_auto_and_errors_when_required() {
        let hostile = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/fixtures/hostile");
        for (file, why) in [
            ("obj-texture-not-png.obj", "only PNG and JPEG textures are read"),
            ("obj-texture-truncated.obj", "png-truncated-data.png"),
            ("obj-texture-jpeg-truncated.obj", "jpeg-truncated-data.jpg"),
        ] {
            let geometry =
                build(hostile.join(file), &options(ColourMode::None, BuildPath::InMemory), &NoProgress).unwrap();
            for path in [BuildPath::InMemory, BuildPath::Streaming] {
                let auto = build(hostile.join(file), &options(ColourMode::Auto, path), &NoProgress).unwrap();
                assert!(auto.colours().is_none(), "{file} {path:?}");
                assert!(
                    auto.colour_note().is_some_and(|n| n.contains(why)),
                    "{file} {path:?}: {:?}",
                    auto.colour_note()
                );
                assert_eq!(auto.dag().words(), geometry.dag().words(), "{file} {path:?}");
                let lossless = build(hostile.join(file), &options(ColourMode::Lossless, path), &NoProgress);
                assert!(lossless.as_ref().is_err_and(Error::is_colour_problem), "{file} {path:?}: {lossless:?}");
            }
        }
    }
}

#[test]
fn faces_before_any_material_or_texture_coordinate_are_white() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("m.mtl"), "newmtl red\nKd 1 0 0\n").unwrap();
    let obj =
        "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0.5 0.5\nf 1 2 3\nf 1 2 3\nusemtl red\nf 1/1 2/1 3/1\nf 1 2 3 1\n";
    std::fs::write(dir.path().join("m.obj"), obj).unwrap();
    let mesh = Mesh::load(dir.path().join("m.obj")).unwrap();
    let a = mesh.appearance.as_ref().expect("coloured");
    assert_eq!(mesh.triangles.len(), 5);
    assert_eq!((a.triangle_materials.len(), a.corner_uvs.len()), (5, 15));
    let third = [1.0 / 3.0; 3];
    let colours: Vec<[u8; 3]> = (0..5).map(|t| a.colour(t, third)).collect();
    assert_eq!(colours, [[255, 255, 255], [255, 255, 255], [255, 0, 0], [255, 0, 0], [255, 0, 0]]);
    assert_eq!(a.corner_uvs[6], [0.5, 0.5]);
    assert_eq!(a.corner_uvs[0], [0.0, 0.0]);
}

mod files {
    use super::*;
    use svdag_core::{
        BuildOptions, ColourMode, Depth, Error, NoProgress, StructureKind, SvdagFile, SvdagFileProblem, build,
    };

    /// Saves the model's every structure as `path` and loads it back: the same file, attribute
    /// sections included (the last one saved, the TDAG, stays there); the file the model becomes
    /// by value is the one it copies out.
    fn round_trip_every_structure(model: &svdag_core::Model, path: &Path) {
        for kind in [StructureKind::Dag, StructureKind::Svo, StructureKind::Tdag] {
            let file = model.to_file(kind, &MemoryBudget::UNLIMITED).unwrap();
            file.save(path).unwrap();
            assert_eq!(SvdagFile::load(path).unwrap(), file, "{kind:?}");
            assert_eq!(model.clone().into_file(kind, &MemoryBudget::UNLIMITED).unwrap(), file, "{kind:?} by value");
        }
    }

    fn problem(r: svdag_core::Result<SvdagFile>) -> SvdagFileProblem {
        match r {
            Err(Error::SvdagFile { problem, .. }) => problem,
            other => panic!("expected a file problem, got {other:?}"),
        }
    }

    #[test]
    fn svdag_files_carry_colours_and_refuse_broken_sections() {
        let options = BuildOptions { depth: Some(Depth::new(6).unwrap()), ..Default::default() };
        let model = build(spot(), &options, &NoProgress).unwrap();
        let colours = model.colours().unwrap().clone();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("spot.svdag");
        round_trip_every_structure(&model, &path);
        assert_eq!(SvdagFile::load(&path).unwrap().colours(), Some(&colours));
        // Built again from the file, the model keeps them (unless colours are off).
        let again = build(&path, &BuildOptions::default(), &NoProgress).unwrap();
        assert_eq!(again.colours(), Some(&colours));
        assert_eq!(again.stats().colours, model.stats().colours);
        let off = build(&path, &BuildOptions { colours: ColourMode::None, ..Default::default() }, &NoProgress).unwrap();
        assert!(off.colours().is_none());
        // A file without colours is byte for byte what it was.
        let plain = build(spot(), &BuildOptions { colours: ColourMode::None, ..options }, &NoProgress).unwrap();
        plain.to_file(StructureKind::Dag, &MemoryBudget::UNLIMITED).unwrap().save(&path).unwrap();
        let plain_bytes = std::fs::read(&path).unwrap();
        assert_eq!(&plain_bytes[20..24], &[0; 4], "no flags without colours");
        model.to_file(StructureKind::Dag, &MemoryBudget::UNLIMITED).unwrap().save(&path).unwrap();
        let good = std::fs::read(&path).unwrap();
        assert_eq!(&good[..20], &plain_bytes[..20]);
        assert_eq!(good.len(), plain_bytes.len() + 4 * (6 + colours.words.len() + 1));
        // Broken sections: each gives its typed problem.
        let edit = |f: &dyn Fn(&mut Vec<u8>)| {
            let mut b = good.clone();
            f(&mut b);
            std::fs::write(&path, &b).unwrap();
            problem(SvdagFile::load(&path))
        };
        let section = plain_bytes.len();
        assert_eq!(
            edit(&|b| b[section] = b'X'),
            SvdagFileProblem::BadColours("the colour section does not start with COLR")
        );
        assert_eq!(edit(&|b| b[section + 4] = 9), SvdagFileProblem::BadColours("an unknown colour codec"));
        assert_eq!(
            edit(&|b| b[section + 8] ^= 1),
            SvdagFileProblem::BadColours("the colour section's voxel count is not the header's")
        );
        assert_eq!(
            edit(&|b| {
                b.pop();
            }),
            SvdagFileProblem::BadColours("the colour section's length is not the one it announces")
        );
        let last_word = good.len() - 8;
        assert_eq!(
            edit(&|b| b[last_word] ^= 0x10),
            SvdagFileProblem::BadColours("the colour section's checksum does not match")
        );
        assert_eq!(
            edit(&|b| b.truncate(section + 10)),
            SvdagFileProblem::BadColours("the colour section is cut short")
        );
        assert_eq!(edit(&|b| b[20] = 4), SvdagFileProblem::ReservedNotZero);
        // The flags are under the header's checksum: announcing normals breaks it.
        assert!(matches!(edit(&|b| b[20] = 3), SvdagFileProblem::ChecksumMismatch { .. }));
        // No flag but a section: the size says so.
        assert!(matches!(edit(&|b| b[20] = 0), SvdagFileProblem::SizeMismatch { .. }));
    }

    #[test]
    fn svdag_files_carry_normals_after_the_colours_and_refuse_broken_ones() {
        let options = BuildOptions {
            depth: Some(Depth::new(6).unwrap()),
            normals: svdag_core::NormalMode::Required,
            ..Default::default()
        };
        let model = build(spot(), &options, &NoProgress).unwrap();
        let normals = model.normals().expect("normals asked for").clone();
        assert_eq!(model.stats().normals.as_ref().unwrap().bytes, normals.bytes());
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("spot.svdag");
        round_trip_every_structure(&model, &path);
        assert_eq!(SvdagFile::load(&path).unwrap().normals(), Some(&normals));
        let again = build(&path, &BuildOptions::default(), &NoProgress).unwrap();
        assert_eq!(again.normals(), Some(&normals));
        // Normals alone.
        let plain = build(spot(), &BuildOptions { colours: ColourMode::None, ..options }, &NoProgress).unwrap();
        assert!(plain.colours().is_none() && plain.normals() == Some(&normals));
        plain.to_file(StructureKind::Dag, &MemoryBudget::UNLIMITED).unwrap().save(&path).unwrap();
        assert_eq!(SvdagFile::load(&path).unwrap().normals(), Some(&normals));
        let good = std::fs::read(&path).unwrap();
        assert_eq!(&good[20..24], &[2, 0, 0, 0], "the normals' flag alone");
        let section = good.len() - 4 * (6 + normals.words().len() + 1);
        let edit = |f: &dyn Fn(&mut Vec<u8>)| {
            let mut b = good.clone();
            f(&mut b);
            std::fs::write(&path, &b).unwrap();
            problem(SvdagFile::load(&path))
        };
        assert_eq!(
            edit(&|b| b[section] = b'X'),
            SvdagFileProblem::BadNormals("the normal section does not start with NRML")
        );
        assert_eq!(edit(&|b| b[section + 4] = 7), SvdagFileProblem::BadNormals("an unknown normal codec"));
        assert_eq!(
            edit(&|b| b.extend_from_slice(&[0; 4])),
            SvdagFileProblem::BadNormals("the normal section's length is not the one it announces")
        );
        let last_word = good.len() - 8;
        assert_eq!(
            edit(&|b| b[last_word] ^= 0x10),
            SvdagFileProblem::BadNormals("the normal section's checksum does not match")
        );
        // The streaming path makes the same normals.
        let streaming = BuildOptions { path: svdag_core::BuildPath::Streaming, ..options };
        assert_eq!(build(spot(), &streaming, &NoProgress).unwrap().normals(), Some(&normals));
    }
}

/// ooc_svo_builder payloads: colours and normals come in from a payload file and go out with
/// `export`, and come back.
mod octree_payloads {
    use super::*;
    use svdag_core::{BuildOptions, ColourMode, Depth, Error, NoProgress, NormalMode, build, import_octree};

    fn fixtures() -> std::path::PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/fixtures/octree")
    }

    #[test]
    fn a_payload_file_gives_its_colours_and_normals() {
        let path = fixtures().join("payload/bunny64_1.octree");
        let import = import_octree(&path).unwrap();
        let payload = import.payload.expect("a payload file");
        let options = BuildOptions { normals: NormalMode::Auto, ..Default::default() };
        let model = build(&path, &options, &NoProgress).unwrap();
        let colours = model.colours().expect("the payload's colours");
        let normals = model.normals().expect("the payload's normals");
        assert_eq!(colours.voxels, import.voxels.len() as u64);
        for (i, p) in payload.iter().enumerate() {
            let want = p.colour.map(|c| (c.clamp(0.0, 1.0) * 255.0).round() as u8);
            assert_eq!(colours.get(i as u64), Some(want), "voxel {i}");
            let n = svdag_core::decode_normal(normals.get(i as u64).unwrap());
            let len = p.normal.iter().map(|x| x * x).sum::<f32>().sqrt();
            let cos = (0..3).map(|k| n[k] * p.normal[k] / len).sum::<f32>();
            assert!(cos > 0.9997, "voxel {i}: normal {n:?} vs {:?}", p.normal);
        }
        // Without asking: the same (a file keeps what it stores); --colours none: no colours.
        let plain = build(&path, &BuildOptions::default(), &NoProgress).unwrap();
        assert!(plain.colours().is_some() && plain.normals() == Some(normals));
        let none =
            build(&path, &BuildOptions { colours: ColourMode::None, ..Default::default() }, &NoProgress).unwrap();
        assert!(none.colours().is_none() && none.stats().colours.is_none());
        assert_eq!(none.stats().dag, plain.stats().dag, "the geometry is the same");
        // Required of a geometry-only file: a typed error.
        let geometry = fixtures().join("bunny64_1.octree");
        let required = BuildOptions { colours: ColourMode::Lossless, ..Default::default() };
        let err = build(&geometry, &required, &NoProgress).unwrap_err();
        assert!(matches!(err, Error::NoAttributes { missing: "colours", .. }), "{err}");
        let err = build(&geometry, &BuildOptions { normals: NormalMode::Required, ..Default::default() }, &NoProgress)
            .unwrap_err();
        assert!(matches!(err, Error::NoAttributes { missing: "normals", .. }), "{err}");
    }

    #[test]
    fn export_writes_a_payload_that_comes_back() {
        let options =
            BuildOptions { depth: Some(Depth::new(6).unwrap()), normals: NormalMode::Required, ..Default::default() };
        let model = build(spot(), &options, &NoProgress).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let base = dir.path().join("spot");
        let header = model.export_octree(&base, &MemoryBudget::UNLIMITED).unwrap();
        assert_eq!(header.n_data, model.stats().voxels + 1, "one record a voxel");
        let back = build(
            base.with_extension("octree"),
            &BuildOptions { normals: NormalMode::Auto, ..Default::default() },
            &NoProgress,
        )
        .unwrap();
        assert_eq!(back.stats().dag, model.stats().dag);
        assert_eq!(back.colours().unwrap().decode(), model.colours().unwrap().decode(), "colours exactly");
        let (a, b) = (model.normals().unwrap(), back.normals().unwrap());
        for i in 0..a.voxels() {
            let (x, y) = (svdag_core::decode_normal(a.get(i).unwrap()), svdag_core::decode_normal(b.get(i).unwrap()));
            let cos: f32 = (0..3).map(|k| x[k] * y[k]).sum();
            assert!(cos > 0.9997, "voxel {i}");
        }
        // A geometry-only model writes a geometry-only triple, as before.
        let geometry = BuildOptions { colours: ColourMode::None, normals: NormalMode::None, ..options };
        let plain = build(spot(), &geometry, &NoProgress).unwrap();
        assert_eq!(plain.export_octree(&base, &MemoryBudget::UNLIMITED).unwrap().n_data, 2);
    }
}
