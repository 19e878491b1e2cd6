//! The regression corpus (`tests/fixtures/hostile/`, every input that ever crashed, hung or blew
//! up a loader, each with the error it must give now) and a seeded mutation test: a few thousand
//! mutants of a valid file of every format, each of which must load or fail with a typed error —
//! never panic — and all of them within a minute.

mod common;

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};
use svdag_core::{
    BuildOptions, Camera, ColourCodec, Depth, GridFrame, MemoryBudget, Mesh, NoProgress, Reducer, SvdagFile, Svo,
    VoxelSet, WordBuffer, build, encode_colours_with, export_octree, import_octree_within,
};

fn hostile() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/fixtures/hostile")
}

fn budget() -> MemoryBudget {
    MemoryBudget::bytes(1 << 30)
}

/// Loads `path` with the loader of its extension, as the tools do; the error's Debug text.
fn load(path: &Path) -> Result<(), String> {
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("");
    let budget = budget();
    let r: svdag_core::Result<()> = match ext {
        "obj" | "gltf" | "glb" | "ply" | "stl" | "off" => Mesh::load_within(path, &budget).map(drop),
        "octree" => import_octree_within(path, &budget).map(drop),
        "svdag" if path.to_string_lossy().ends_with(".part.svdag") => {
            svdag_core::Part::load_within(path, &budget).map(drop)
        }
        "svdag" => build(path, &BuildOptions { budget, ..Default::default() }, &NoProgress)
            .and_then(|model| model.voxel_set(&budget).map(drop)),
        "camera" => Camera::parse_perspective(&std::fs::read_to_string(path).unwrap()).map(drop).map_err(Into::into),
        "bbox" => std::fs::read_to_string(path).unwrap().parse::<svdag_core::Bounds>().map(drop).map_err(Into::into),
        "region" => std::fs::read_to_string(path).unwrap().trim().parse::<svdag_core::Region>().map(drop),
        "json" => svdag_core::Stats::from_json(&std::fs::read_to_string(path).unwrap()).map(drop),
        other => panic!("{}: no loader for .{other}", path.display()),
    };
    r.map_err(|e| format!("{e:?}"))
}

#[test]
fn every_recorded_input_gives_its_error() {
    let list = std::fs::read_to_string(hostile().join("expected.txt")).unwrap();
    let mut seen = 0;
    for line in list.lines().filter(|l| !l.starts_with('#') && !l.trim().is_empty()) {
        let (file, want) = line.split_once('\t').unwrap_or_else(|| panic!("bad line {line:?}"));
        let start = Instant::now();
        match load(&hostile().join(file)) {
            Ok(()) => panic!("{file}: loaded, but must fail with {want}"),
            Err(e) => assert!(e.contains(want), "{file}: got {e}, expected it to contain {want}"),
        }
        assert!(start.elapsed() < Duration::from_secs(20), "{file} took {:?}", start.elapsed());
        seen += 1;
    }
    // Every file of the folder is listed (an octree triple counts once, by its header; an OBJ's
    // material libraries and textures count with it).
    let files = std::fs::read_dir(hostile())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| {
            n != "expected.txt"
                && ![".octreenodes", ".octreedata", ".mtl", ".png", ".jpg"].iter().any(|x| n.ends_with(x))
        })
        .count();
    assert_eq!(seen, files, "every file in tests/fixtures/hostile is in expected.txt");
}

/// A small deterministic generator (no dependency).
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
        self.0 >> 17
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

/// One mutant of `bytes`: flipped bytes, inserted or deleted runs, a truncation, interesting values.
fn mutate(bytes: &[u8], rng: &mut Lcg) -> Vec<u8> {
    let mut b = bytes.to_vec();
    for _ in 0..1 + rng.below(4) {
        let at = rng.below(b.len() + 1);
        match rng.below(7) {
            0 if at < b.len() => b[at] ^= 1 << rng.below(8),
            1 if at < b.len() => b[at] = rng.next() as u8,
            2 => b.splice(at..at, (0..1 + rng.below(8)).map(|_| rng.next() as u8)).for_each(drop),
            3 => {
                let end = (at + 1 + rng.below(16)).min(b.len());
                b.drain(at.min(end)..end);
            }
            4 => b.truncate(at),
            5 if at + 4 <= b.len() => {
                let v = [0u32, 1, 0x7fff_ffff, 0xffff_ffff, 0x8000_0000, 255][rng.below(6)];
                b[at..at + 4].copy_from_slice(&v.to_le_bytes());
            }
            _ if at < b.len() => {
                let digit = [b'0', b'9', b'-', b'/', b' ', b'\n', b'e', b'.'][rng.below(8)];
                b[at] = digit;
            }
            _ => {}
        }
    }
    b
}

/// The checksums of an `.svdag` file recomputed (the header's over header and body, the colour
/// section's over the section), so that mutants reach the checks behind them.
fn fix_checksum(b: &mut [u8]) {
    if b.len() >= 80 {
        let words = u64::from_le_bytes(b[64..72].try_into().unwrap());
        let end = usize::try_from(words)
            .ok()
            .and_then(|w| w.checked_mul(4))
            .and_then(|n| n.checked_add(80))
            .map_or(b.len(), |e| e.min(b.len()));
        let mut h = crc32fast::Hasher::new();
        h.update(&b[..72]);
        h.update(&b[80..end]);
        b[72..76].copy_from_slice(&h.finalize().to_le_bytes());
        if b.len() >= end + 8 {
            let last = b.len() - 4;
            let crc = crc32fast::hash(&b[end..last]);
            b[last..].copy_from_slice(&crc.to_le_bytes());
        }
    }
}

#[test]
fn thousands_of_mutants_never_panic() {
    let start = Instant::now();
    let dir = common::tempdir();
    let d = dir.path();
    let mut rng = Lcg(0x5eed);
    let per_format = 2500;
    // Seeds: one valid file of every format.
    let tetra = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 2 4\nf -4 -2 -1\nf 2/1/1 3//1 4/2\n".to_vec();
    let gltf_dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/fixtures/gltf");
    let gltf = std::fs::read(gltf_dir.join("tetra.gltf")).unwrap();
    let glb = std::fs::read(gltf_dir.join("tetra.glb")).unwrap();
    let voxels =
        VoxelSet::from_unsorted(Depth::new(5).unwrap(), (0..400u64).map(|i| i * 77 % 32768).collect()).unwrap();
    let svo = Svo::build(&voxels);
    let mut svdag_seeds = Vec::new();
    let dag = svo.reduce(Reducer::Hash);
    for buffer in [
        WordBuffer::from_dag(&dag).unwrap(),
        WordBuffer::from_svo(&svo).unwrap(),
        WordBuffer::from_tdag(&svdag_core::Tdag::from_dag(&dag)).unwrap(),
    ] {
        let p = d.join("seed.svdag");
        SvdagFile::new(GridFrame::UNIT, buffer).save(&p).unwrap();
        svdag_seeds.push(std::fs::read(&p).unwrap());
    }
    // And a DAG with a colour section of every codec (voxel colours in runs).
    let colours: Vec<[u8; 3]> = (0..voxels.len()).map(|i| [(i / 20) as u8, (i / 7 % 3) as u8, 9]).collect();
    for codec in [ColourCodec::BlockPalette, ColourCodec::Palette, ColourCodec::Rgb8] {
        let p = d.join("seed.svdag");
        let file = SvdagFile::new(GridFrame::UNIT, WordBuffer::from_dag(&dag).unwrap());
        file.with_colours(encode_colours_with(&colours, codec).unwrap()).unwrap().save(&p).unwrap();
        svdag_seeds.push(std::fs::read(&p).unwrap());
    }
    // And part files of a region build (a region of the tetrahedron, and the whole of it).
    let mesh = Mesh::from_parts(
        "tetra",
        vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        vec![[0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]],
    )
    .unwrap();
    let part_options = BuildOptions { depth: Some(Depth::new(8).unwrap()), ..Default::default() };
    let mut part_seeds = Vec::new();
    for (i, n) in [(0, 8), (0, 1)] {
        let region = svdag_core::Region::new(i, n).unwrap();
        let p = d.join("seed.part.svdag");
        svdag_core::build_region_mesh("tetra", &mesh, &part_options, region, &NoProgress).unwrap().save(&p).unwrap();
        part_seeds.push(std::fs::read(&p).unwrap());
    }
    export_octree(&voxels, d.join("seed")).unwrap();
    let octree: Vec<Vec<u8>> = ["octree", "octreenodes", "octreedata"]
        .iter()
        .map(|e| std::fs::read(d.join(format!("seed.{e}"))).unwrap())
        .collect();
    let budget = MemoryBudget::bytes(256 << 20);
    let mut outcomes = [0usize; 2];
    let mut run = |what: &str, i: usize, f: &mut dyn FnMut() -> bool| {
        let ok = std::panic::catch_unwind(std::panic::AssertUnwindSafe(&mut *f))
            .unwrap_or_else(|_| panic!("{what} mutant {i} panicked (seed 0x5eed)"));
        outcomes[usize::from(ok)] += 1;
    };
    for i in 0..per_format {
        let text = mutate(&tetra, &mut rng);
        run("OBJ", i, &mut || Mesh::load_obj_from("m.obj", &mut &text[..]).is_ok());
        let seed = if i % 2 == 0 { &gltf } else { &glb };
        let bytes = mutate(seed, &mut rng);
        run("glTF", i, &mut || Mesh::load_gltf_from(Path::new("m.gltf"), &bytes, d, &budget).is_ok());
        let mut bytes = mutate(&svdag_seeds[i % svdag_seeds.len()], &mut rng);
        if i % 3 != 0 {
            fix_checksum(&mut bytes);
        }
        let p = d.join("m.svdag");
        std::fs::write(&p, &bytes).unwrap();
        run(".svdag", i, &mut || match SvdagFile::load_within(&p, &budget) {
            Ok(f) => {
                let n = f.buffer().voxel_count();
                if let Some(c) = f.colours() {
                    assert_eq!(c.decode().len() as u64, n, "a loaded file has a colour a voxel");
                }
                f.buffer().voxels().take(1000).count() as u64 <= n
            }
            Err(_) => false,
        });
        let mut bytes = mutate(&part_seeds[i % part_seeds.len()], &mut rng);
        if i % 3 != 0 {
            fix_checksum(&mut bytes);
        }
        std::fs::write(&p, &bytes).unwrap();
        run("part", i, &mut || match svdag_core::Part::load_within(&p, &budget) {
            Ok(part) => part.dag().levels().bricks().len() as u64 <= part.voxels(),
            Err(_) => false,
        });
        let which = rng.below(3);
        for (k, ext) in ["octree", "octreenodes", "octreedata"].iter().enumerate() {
            let content = if k == which { mutate(&octree[k], &mut rng) } else { octree[k].clone() };
            std::fs::write(d.join(format!("m.{ext}")), content).unwrap();
        }
        run(".octree", i, &mut || import_octree_within(d.join("m.octree"), &budget).is_ok());
    }
    println!(
        "{} mutants: {} loaded, {} refused with a typed error, in {:.1} s",
        5 * per_format,
        outcomes[1],
        outcomes[0],
        start.elapsed().as_secs_f64()
    );
    assert!(outcomes[0] > per_format && outcomes[1] > 0, "the mutants reach both outcomes");
    assert!(start.elapsed() < Duration::from_secs(60), "took {:?}", start.elapsed());
}
