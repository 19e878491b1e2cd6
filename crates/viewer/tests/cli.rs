//! The real `svdag` binary, end to end: every subcommand on good input, and bad input of each
//! kind ending in a one-line error, a non-zero status and no output file.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn svdag(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_svdag")).args(args).output().expect("run svdag")
}

fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/fixtures")
}

fn fixture(rel: &str) -> String {
    fixtures().join(rel).display().to_string()
}

fn ok(out: &Output) -> String {
    assert!(out.status.success(), "failed: {}\n{}", out.status, String::from_utf8_lossy(&out.stderr));
    String::from_utf8(out.stdout.clone()).expect("utf-8 stdout")
}

/// Fails with a single-line message, a non-zero status, and the directory unchanged.
fn fails(out: &Output, dir: &Path, needle: &str) {
    assert!(!out.status.success(), "unexpected success: {}", String::from_utf8_lossy(&out.stdout));
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.trim_end().lines().count(), 1, "one-line error expected, got:\n{err}");
    assert!(err.contains(needle), "error {err:?} should mention {needle:?}");
    let left: Vec<_> = std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert!(left.iter().all(|n| !n.to_string_lossy().starts_with("out")), "output left behind: {left:?}");
    assert!(left.iter().all(|n| !n.to_string_lossy().ends_with(".tmp")), "temporary left behind: {left:?}");
}

fn json(out: &Output) -> serde_json::Value {
    serde_json::from_str(&ok(out)).expect("--json prints one JSON object and nothing else")
}

#[test]
fn default_model_stats() {
    // The core's figures for the bundled model at 128³, and the table's rows must show them.
    let mesh = svdag_viewer::default_model::mesh().unwrap();
    let options = svdag_core::BuildOptions { depth: Some(svdag_core::Depth::new(7).unwrap()), ..Default::default() };
    let model = svdag_core::build_mesh("spot", mesh, &options, &svdag_core::NoProgress).unwrap();
    let s = model.stats();
    let out = ok(&svdag(&["stats", "--depth", "7"]));
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines[0], format!("spot.obj (bundled): {} voxels in a 128³ grid (depth 7)", s.voxels));
    for (l, line) in s.levels.iter().zip(&lines[2..]) {
        let cols: Vec<&str> = line.split_whitespace().collect();
        assert_eq!(cols[..3], [l.level.to_string(), l.svo_nodes.to_string(), l.dag_nodes.to_string()], "{line}");
    }
    let total: Vec<&str> = lines[2 + s.levels.len()].split_whitespace().collect();
    assert_eq!(total[..3], ["all".to_string(), s.svo.nodes.to_string(), s.dag.nodes.to_string()]);
    let bytes = lines[3 + s.levels.len()];
    assert!(bytes.starts_with(&format!("bytes: SVO {} (", s.svo.bytes)), "{bytes}");
    assert!(bytes.contains(&format!("DAG {} (", s.dag.bytes)), "{bytes}");
    // And the JSON object carries the same numbers.
    let v = json(&svdag(&["stats", "--depth", "7", "--json"]));
    assert_eq!(v["voxels"], s.voxels);
    assert_eq!(v["dag"]["bytes"], s.dag.bytes);
    assert_eq!(v["svo"]["nodes"], s.svo.nodes);
}

#[test]
fn each_command_takes_only_its_own_flags() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out.png").display().to_string();
    // Viewer flags are not accepted by the headless commands (a usage error, status 2).
    for args in [
        vec!["stats", "--screenshot", "x.png"],
        vec!["build", "-o", "x.svdag", "--frames", "3"],
        vec!["verify", "--screenshot", "x.png"],
        vec!["export", "-o", "x", "--frames", "2"],
    ] {
        let o = svdag(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?} must be refused");
    }
    let help = ok(&svdag(&["stats", "--help"]));
    assert!(!help.contains("--screenshot") && !help.contains("--frames"), "{help}");
    let help = ok(&svdag(&["view", "--help"]));
    assert!(help.contains("--screenshot") && help.contains("--frames"), "{help}");
    // Writing under another format's extension is an error, and writes nothing.
    let bunny = fixture("models/bunny.obj");
    fails(
        &svdag(&["build", &bunny, "-d", "5", "-o", &dir.path().join("out.vox").display().to_string()]),
        dir.path(),
        ".svdag",
    );
    fails(
        &svdag(&["export", &bunny, "-d", "5", "-o", &dir.path().join("out.svdag").display().to_string()]),
        dir.path(),
        ".octree",
    );
    fails(&svdag(&["render", &bunny, "-d", "5", "--cpu", "-o", &out.replace(".png", ".jpg")]), dir.path(), ".png");
}

#[test]
fn build_prints_json_when_asked() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("b.svdag").display().to_string();
    let bunny = fixture("models/bunny.obj");
    let built = json(&svdag(&["build", &bunny, "-d", "6", "-o", &file, "--json"]));
    let stats = json(&svdag(&["stats", &bunny, "-d", "6", "--json"]));
    for k in ["voxels", "levels", "svo", "dag", "depth", "grid"] {
        assert_eq!(built[k], stats[k], "{k}");
    }
    assert!(std::path::Path::new(&file).exists());
}

#[test]
fn stats_json_matches_expected_figures() {
    let v = json(&svdag(&["stats", &fixture("octree/bunny128_1.octree"), "--json"]));
    let expected: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(fixtures().join("octree/expected.json")).unwrap()).unwrap();
    let e = &expected["bunny128_1.octree"];
    assert_eq!(v["depth"], 7);
    assert_eq!(v["grid"], 128);
    assert_eq!(v["voxels"], e["leaves_voxels"]);
    let svo: Vec<_> = v["levels"].as_array().unwrap().iter().map(|l| l["svo_nodes"].clone()).collect();
    let dag: Vec<_> = v["levels"].as_array().unwrap().iter().map(|l| l["dag_nodes"].clone()).collect();
    assert_eq!(&svo, e["svo_nodes_per_level"].as_array().unwrap());
    assert_eq!(&dag, e["dag_nodes_per_level"].as_array().unwrap());
    assert_eq!(v["svo"]["nodes"], e["svo_nodes_total_incl_leaves"]);
    assert_eq!(v["dag"]["nodes"], e["dag_nodes_total_incl_leaf"]);
    assert_eq!(v["svo"]["bytes"], e["brick_encoding_bytes"]["svo"]);
    assert_eq!(v["dag"]["bytes"], e["brick_encoding_bytes"]["dag"]);
    for k in ["load", "voxelize", "build_svo", "reduce", "encode"] {
        assert!(v["timings_ms"][k].is_number(), "timings_ms.{k}");
    }
}

#[test]
fn build_verify_stats_export_round_trip() {
    let dir = tempfile::tempdir().unwrap();
    let d = |n: &str| dir.path().join(n).display().to_string();
    let bunny = fixture("models/bunny.obj");
    let mesh_stats = json(&svdag(&["stats", &bunny, "-d", "7", "--json", "--voxels", &d("v.bin")]));
    let voxels = std::fs::read(d("v.bin")).unwrap();
    assert_eq!(voxels.len() as u64, 8 * mesh_stats["voxels"].as_u64().unwrap());
    let codes: Vec<u64> = voxels.chunks_exact(8).map(|c| u64::from_le_bytes(c.try_into().unwrap())).collect();
    assert!(codes.windows(2).all(|w| w[0] < w[1]), "voxels file is sorted");
    for structure in ["dag", "svo", "tdag"] {
        let file = d(&format!("b-{structure}.svdag"));
        ok(&svdag(&["build", &bunny, "-d", "7", "-o", &file, "--structure", structure]));
        let out = ok(&svdag(&["verify", &file]));
        assert!(out.contains("verified"), "{out}");
        let s = json(&svdag(&["stats", &file, "--json"]));
        assert_eq!(s["levels"], mesh_stats["levels"], "{structure} file keeps every figure");
        assert_eq!(s["dag"], mesh_stats["dag"]);
        assert_eq!(s["svo"], mesh_stats["svo"]);
        assert_eq!(s["tdag"], mesh_stats["tdag"]);
    }
    ok(&svdag(&["verify", &bunny, "-d", "7", "--reducer", "sort"]));
    ok(&svdag(&["export", &bunny, "-d", "7", "--format", "octree", "-o", &d("exp")]));
    let back = json(&svdag(&["stats", &d("exp.octree"), "--json"]));
    assert_eq!(back["levels"], mesh_stats["levels"], "export → import is lossless");
    ok(&svdag(&["verify", &d("exp.octree")]));
    // An export of an .svdag gives the same octree as an export of the mesh.
    ok(&svdag(&["export", &d("b-dag.svdag"), "-o", &d("exp2")]));
    assert_eq!(std::fs::read(d("exp.octreenodes")).unwrap(), std::fs::read(d("exp2.octreenodes")).unwrap());
    // The DAG file is deterministic: the same bytes every run.
    ok(&svdag(&["build", &bunny, "-d", "7", "-o", &d("again.svdag"), "--reducer", "sort"]));
    assert_eq!(std::fs::read(d("again.svdag")).unwrap(), std::fs::read(d("b-dag.svdag")).unwrap());
}

#[test]
fn bad_inputs_fail_cleanly() {
    let dir = tempfile::tempdir().unwrap();
    let p = |n: &str| dir.path().join(n);
    let s = |n: &str| p(n).display().to_string();
    let out = s("out.svdag");
    // Truncated octree nodes.
    for ext in ["octree", "octreedata"] {
        std::fs::copy(fixtures().join(format!("octree/bunny64_1.{ext}")), p(&format!("trunc.{ext}"))).unwrap();
    }
    let nodes = std::fs::read(fixtures().join("octree/bunny64_1.octreenodes")).unwrap();
    std::fs::write(p("trunc.octreenodes"), &nodes[..nodes.len() / 2]).unwrap();
    fails(&svdag(&["build", &s("trunc.octree"), "-o", &out]), dir.path(), "truncated");
    fails(&svdag(&["export", &s("trunc.octree"), "-o", &s("out")]), dir.path(), "truncated");
    // A corrupt .svdag.
    ok(&svdag(&["build", &fixture("octree/bunny64_1.octree"), "-o", &s("good.svdag")]));
    let mut bytes = std::fs::read(p("good.svdag")).unwrap();
    let n = bytes.len();
    bytes[n - 3] ^= 1;
    std::fs::write(p("bad.svdag"), &bytes).unwrap();
    fails(&svdag(&["verify", &s("bad.svdag")]), dir.path(), "checksum");
    fails(&svdag(&["build", &s("bad.svdag"), "-o", &out]), dir.path(), "checksum");
    std::fs::write(p("text.svdag"), "hello").unwrap();
    fails(&svdag(&["stats", &s("text.svdag")]), dir.path(), "magic");
    // Meshes: NaN, empty, missing glTF buffer, unknown format, missing file.
    std::fs::write(p("nan.obj"), "v 0 0 0\nv 1 0 0\nv nan 1 0\nf 1 2 3\n").unwrap();
    fails(&svdag(&["build", &s("nan.obj"), "-o", &out]), dir.path(), "non-finite");
    std::fs::write(p("empty.obj"), "v 0 0 0\n").unwrap();
    fails(&svdag(&["build", &s("empty.obj"), "-o", &out]), dir.path(), "no triangles");
    std::fs::write(p("lost.gltf"), r#"{"asset":{"version":"2.0"},"buffers":[{"byteLength":8,"uri":"gone.bin"}]}"#)
        .unwrap();
    fails(&svdag(&["build", &s("lost.gltf"), "-o", &out]), dir.path(), "gone.bin");
    fails(&svdag(&["stats", &s("model.xyz")]), dir.path(), "unsupported");
    fails(&svdag(&["stats", &s("absent.obj")]), dir.path(), "absent.obj");
    // Depth out of range, and a depth that contradicts the file.
    let o = svdag(&["build", &fixture("models/bunny.obj"), "--depth", "30", "-o", &out]);
    assert_eq!(o.status.code(), Some(2), "usage error");
    assert!(String::from_utf8_lossy(&o.stderr).contains("outside the supported range"));
    fails(&svdag(&["stats", &fixture("octree/bunny64_1.octree"), "--depth", "7"]), dir.path(), "depth 7");
    // An output folder that does not exist: an I/O error, nothing written.
    fails(
        &svdag(&["build", &fixture("octree/bunny64_1.octree"), "-o", &s("missing/out.svdag")]),
        dir.path(),
        "missing",
    );
}

/// GPU runs of the binary: skipped only with SVDAG_SKIP_GPU=1, and then said so.
fn gpu_allowed(test: &str) -> bool {
    if std::env::var_os("SVDAG_SKIP_GPU").is_some_and(|v| v == "1") {
        println!("SKIPPED {test} (SVDAG_SKIP_GPU=1)");
        return false;
    }
    true
}

#[test]
fn render_hits_file_is_the_projection_of_the_voxels() {
    let dir = tempfile::tempdir().unwrap();
    let d = |n: &str| dir.path().join(n).display().to_string();
    let bunny = fixture("models/bunny.obj");
    ok(&svdag(&["stats", &bunny, "-d", "7", "--voxels", &d("v.bin"), "--json"]));
    let codes: Vec<u64> =
        std::fs::read(d("v.bin")).unwrap().chunks_exact(8).map(|c| u64::from_le_bytes(c.try_into().unwrap())).collect();
    let voxels = svdag_core::VoxelSet::from_sorted(svdag_core::Depth::new(7).unwrap(), codes).unwrap();
    let want: Vec<u8> =
        svdag_core::ortho_projection(&voxels, "+z".parse().unwrap()).iter().flat_map(|c| c.to_le_bytes()).collect();
    let mut runs = vec![("cpu", vec!["--cpu"])];
    if gpu_allowed("render_hits_file_is_the_projection_of_the_voxels (GPU part)") {
        runs.push(("gpu", vec![]));
    }
    for (device, extra) in runs {
        for structure in ["svo", "dag", "tdag"] {
            let png = d(&format!("{device}-{structure}.png"));
            let hits = d(&format!("{device}-{structure}.hits"));
            let mut args = vec!["render", &bunny, "-d", "7", "--structure", structure, "--ortho-axis", "+z"];
            args.extend(["--size", "128", "-o", &png, "--hits", &hits]);
            args.extend(extra.iter().copied());
            ok(&svdag(&args));
            assert_eq!(std::fs::read(&hits).unwrap(), want, "{device} {structure}: hits file equals the projection");
            let img = std::fs::read(&png).unwrap();
            assert_eq!(&img[1..4], b"PNG");
        }
        assert_eq!(
            std::fs::read(d(&format!("{device}-svo.png"))).unwrap(),
            std::fs::read(d(&format!("{device}-dag.png"))).unwrap(),
            "{device}: SVO and DAG images are identical"
        );
    }
}

#[test]
fn render_rejects_bad_arguments() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out.png").display().to_string();
    let oct = fixture("octree/bunny64_1.octree");
    fails(&svdag(&["render", &oct, "--max-level", "9", "-o", &out, "--cpu"]), dir.path(), "max-level");
    let o = svdag(&["render", &oct, "--size", "0x5", "-o", &out]);
    assert_eq!(o.status.code(), Some(2));
    let o = svdag(&["render", &oct, "--camera", "1,2,3", "-o", &out]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("10 numbers"));
    let o = svdag(&["render", &oct, "--mode", "wireframe", "-o", &out]);
    assert_eq!(o.status.code(), Some(2));
    assert!(!dir.path().join("out.png").exists());
}

#[test]
fn streaming_and_in_memory_give_the_same_figures() {
    let bunny = fixture("models/bunny.obj");
    let a = json(&svdag(&["stats", &bunny, "-d", "8", "--json", "--streaming"]));
    let b = json(&svdag(&["stats", &bunny, "-d", "8", "--json", "--in-memory"]));
    assert_eq!(a["levels"], b["levels"]);
    assert_eq!(a["dag"], b["dag"]);
    assert_eq!(a["svo"], b["svo"]);
    assert_eq!(a["voxels"], b["voxels"]);
    let dir = tempfile::tempdir().unwrap();
    let s = |n: &str| dir.path().join(n).display().to_string();
    ok(&svdag(&["build", &bunny, "-d", "8", "--streaming", "-o", &s("a.svdag")]));
    ok(&svdag(&["build", &bunny, "-d", "8", "--in-memory", "-o", &s("b.svdag")]));
    assert_eq!(std::fs::read(s("a.svdag")).unwrap(), std::fs::read(s("b.svdag")).unwrap(), "byte-identical files");
}

#[test]
fn a_build_that_cannot_fit_stops_at_once() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out.svdag").display().to_string();
    let start = std::time::Instant::now();
    let o = svdag(&["build", &fixture("models/bunny.obj"), "-d", "21", "--in-memory", "-o", &out]);
    fails(&o, dir.path(), "estimated to need");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("--streaming") && err.contains("--force"), "the binary adds its advice: {err}");
    assert!(start.elapsed() < std::time::Duration::from_secs(20), "the estimate comes before any work");
}

#[test]
fn the_viewer_without_a_display_points_at_render() {
    let o =
        Command::new(env!("CARGO_BIN_EXE_svdag")).env_remove("DISPLAY").env_remove("WAYLAND_DISPLAY").output().unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(err.contains("svdag render"), "{err}");
}

/// `render` of the bundled textured Spot: in colour by default (the GPU and the CPU tracer alike,
/// every structure the same image), grey with `--colours none`, and the colours survive an
/// `.svdag` round trip.
#[test]
fn render_shows_colours_by_default_and_not_with_colours_none() {
    let dir = tempfile::tempdir().unwrap();
    let d = |n: &str| dir.path().join(n).display().to_string();
    let pixels = |path: &str| image::open(path).unwrap().to_rgba8().into_raw();
    // Pixels whose channels differ (grey shading has r = g = b).
    let tinted = |rgba: &[u8]| rgba.chunks(4).filter(|p| p[0] != p[1] || p[1] != p[2]).count();
    let background = [26u8, 31, 41]; // BACKGROUND, 0.10 0.12 0.16, as rgba8
    let mut devices = vec![vec!["--cpu"]];
    if gpu_allowed("render_shows_colours_by_default (GPU part)") {
        devices.push(vec![]);
    }
    for extra in &devices {
        let mut images = Vec::new();
        for structure in ["dag", "svo", "tdag"] {
            let png = d(&format!("colour-{structure}-{}.png", extra.len()));
            let mut args = vec!["render", "-d", "7", "--size", "96", "--structure", structure, "-o", &png];
            args.extend(extra.iter().copied());
            let err = String::from_utf8_lossy(&svdag(&args).stderr).into_owned();
            assert!(err.contains("in colour"), "{err}");
            images.push(pixels(&png));
        }
        let tinted_pixels = tinted(&images[0]);
        assert!(tinted_pixels > 500, "{extra:?}: {tinted_pixels} coloured pixels");
        assert!(images.iter().all(|i| *i == images[0]), "{extra:?}: every structure gives the same colours");
        let grey = d("grey.png");
        let mut args = vec!["render", "-d", "7", "--size", "96", "--colours", "none", "-o", &grey];
        args.extend(extra.iter().copied());
        ok(&svdag(&args));
        let grey = pixels(&grey);
        let off_background = grey.chunks(4).filter(|p| p[..3] != background).filter(|p| p[0] != p[1] || p[1] != p[2]);
        assert_eq!(off_background.count(), 0, "{extra:?}: --colours none is grey");
    }
    // Smooth normals, asked for: in the JSON, in the image (lit differently), through a file.
    let stats = json(&svdag(&["stats", "-d", "7", "--normals", "--json"]));
    assert!(stats["normals"]["bytes"].as_u64().unwrap() > 0, "{stats}");
    assert!(json(&svdag(&["stats", "-d", "7", "--json"]))["normals"].is_null());
    let smooth = d("smooth.png");
    let err = String::from_utf8_lossy(
        &svdag(&["render", "-d", "7", "--size", "96", "--cpu", "--normals", "-o", &smooth]).stderr,
    )
    .into_owned();
    assert!(err.contains("with smooth normals"), "{err}");
    let faces = d("faces.png");
    ok(&svdag(&["render", "-d", "7", "--size", "96", "--cpu", "-o", &faces]));
    assert_ne!(pixels(&smooth), pixels(&faces), "smooth normals change the shading");
    let file = d("smooth.svdag");
    ok(&svdag(&["build", "-d", "7", "--normals", "-o", &file]));
    let from_file = d("smooth-from-file.png");
    ok(&svdag(&["render", &file, "--size", "96", "--cpu", "-o", &from_file]));
    assert_eq!(pixels(&from_file), pixels(&smooth), "an .svdag file keeps its normals");
    // Through an .svdag file: the colours come back.
    let file = d("spot.svdag");
    ok(&svdag(&["build", "-d", "7", "-o", &file]));
    let (a, b) = (d("from-file.png"), d("from-mesh.png"));
    ok(&svdag(&["render", &file, "--size", "96", "--cpu", "-o", &a]));
    ok(&svdag(&["render", "-d", "7", "--size", "96", "--cpu", "-o", &b]));
    assert_eq!(pixels(&a), pixels(&b), "an .svdag file renders in its colours");
}

/// A PLY file is a mesh input like the others (issue 12).
#[test]
fn stats_reads_a_ply_mesh() {
    let dir = tempfile::tempdir().unwrap();
    let ply = dir.path().join("tetra.PLY");
    std::fs::write(
        &ply,
        "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n\
         element face 4\nproperty list uchar int vertex_indices\nend_header\n\
         0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 1 2\n3 0 1 3\n3 0 2 3\n3 1 2 3\n",
    )
    .unwrap();
    let obj = dir.path().join("tetra.obj");
    std::fs::write(&obj, "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 2 4\nf 1 3 4\nf 2 3 4\n").unwrap();
    let from_ply = json(&svdag(&["stats", ply.to_str().unwrap(), "-d", "6", "--json"]));
    let from_obj = json(&svdag(&["stats", obj.to_str().unwrap(), "-d", "6", "--json"]));
    assert_eq!(from_ply["levels"], from_obj["levels"], "the same voxels from either format");
    std::fs::write(&ply, "ply\nformat ascii 1.0\nelement vertex 99\nend_header\n").unwrap();
    fails(&svdag(&["stats", ply.to_str().unwrap(), "-d", "6"]), dir.path(), "PLY");
}

/// `--bbox` and `--voxel-size` place the grid (issue 12); `stats` shows it.
#[test]
fn the_grid_frame_can_be_given() {
    let bunny = fixture("models/bunny.obj");
    let s = json(&svdag(&["stats", &bunny, "--voxel-size", "0.004", "--json"]));
    assert_eq!(s["frame"]["voxel_size"].as_f64(), Some(0.004));
    assert_eq!(s["depth"].as_u64(), Some(6));
    let b = json(&svdag(&["stats", &bunny, "-d", "5", "--bbox", "-1,-1,-1,1,1,1", "--json"]));
    assert_eq!(b["frame"]["origin"], serde_json::json!([-1.0, -1.0, -1.0]));
    assert_eq!(b["frame"]["side"].as_f64(), Some(2.0));
    let dir = tempfile::tempdir().unwrap();
    let both = svdag(&["stats", &bunny, "-d", "5", "--voxel-size", "0.01"]);
    assert!(!both.status.success() && String::from_utf8_lossy(&both.stderr).contains("cannot be used with"));
    let inverted = svdag(&["stats", &bunny, "--bbox", "1,1,1,0,0,0", "-d", "5"]);
    assert!(!inverted.status.success() && String::from_utf8_lossy(&inverted.stderr).contains("minimum at or below"));
    fails(&svdag(&["stats", &bunny, "--voxel-size", "0"]), dir.path(), "finite positive");
    let text = ok(&svdag(&["stats", &bunny, "-d", "5"]));
    assert!(text.contains("grid frame: origin"), "{text}");
}

/// Several inputs in one run (issue 12): JSON lines, a folder of outputs, one failure not
/// stopping the others and the exit status saying so.
#[test]
fn batches_of_inputs() {
    let dir = tempfile::tempdir().unwrap();
    let bunny = fixture("models/bunny.obj");
    let spot = fixture("../../assets/models/spot.obj");
    let out = svdag(&["stats", &bunny, &spot, "-d", "5", "--json"]);
    let text = ok(&out);
    let lines: Vec<serde_json::Value> = text.lines().map(|l| serde_json::from_str(l).expect("a JSON line")).collect();
    assert_eq!(lines.len(), 2);
    assert!(
        lines[0]["input"].as_str().unwrap().ends_with("bunny.obj")
            && lines[1]["input"].as_str().unwrap().ends_with("spot.obj")
    );
    // One missing input: the others still print, the run fails and says how many.
    let missing = dir.path().join("absent.obj").display().to_string();
    let out = svdag(&["stats", &bunny, &missing, &spot, "-d", "5", "--json"]);
    assert!(!out.status.success());
    assert_eq!(String::from_utf8_lossy(&out.stdout).lines().count(), 2, "the two good inputs print");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("absent.obj") && err.contains("1 of 3 inputs failed"), "{err}");
    // build into a folder: one file a good input.
    let folder = format!("{}/", dir.path().join("parts").display());
    std::fs::create_dir(dir.path().join("parts")).unwrap();
    let out = svdag(&["build", &bunny, &missing, &spot, "-d", "5", "-o", &folder]);
    assert!(!out.status.success());
    let mut made: Vec<String> = std::fs::read_dir(dir.path().join("parts"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    made.sort();
    assert_eq!(made, ["bunny.svdag", "spot.svdag"]);
    // Several inputs need a folder.
    let file = dir.path().join("one.svdag").display().to_string();
    let out = svdag(&["build", &bunny, &spot, "-d", "5", "-o", &file]);
    assert!(!out.status.success() && String::from_utf8_lossy(&out.stderr).contains("-o DIR/"));
}

/// `export --format npy|npy-dense` (issue 12): the preamble and the data's size and contents (the
/// header's dict is checked by svdag-core's unit test; NumPy itself is not installed here).
#[test]
fn export_writes_numpy_arrays() {
    let dir = tempfile::tempdir().unwrap();
    let bunny = fixture("models/bunny.obj");
    let p = dir.path().join("v.npy").display().to_string();
    ok(&svdag(&["export", &bunny, "-d", "5", "--format", "npy", "-o", &p]));
    let b = std::fs::read(&p).unwrap();
    assert!(b.starts_with(b"\x93NUMPY\x01\x00"));
    let voxels = json(&svdag(&["stats", &bunny, "-d", "5", "--json"]))["voxels"].as_u64().unwrap();
    let header = 10 + u16::from_le_bytes([b[8], b[9]]) as usize;
    assert_eq!((b.len() - header) as u64, 12 * voxels, "three u32 a voxel");
    ok(&svdag(&["export", &bunny, "-d", "5", "--format", "npy-dense", "-o", &p]));
    let b = std::fs::read(&p).unwrap();
    let header = 10 + u16::from_le_bytes([b[8], b[9]]) as usize;
    assert_eq!(b.len() - header, 32 * 32 * 32);
    assert_eq!(b[header..].iter().filter(|&&x| x == 1).count() as u64, voxels);
    fails(&svdag(&["export", &bunny, "-d", "11", "--format", "npy-dense", "-o", &p]), dir.path(), "depth 10");
    fails(&svdag(&["export", &bunny, "-d", "5", "--format", "npy", "-o", &format!("{p}.bin")]), dir.path(), ".npy");
}

/// `export --format binvox|vox` (issue 12): the files hold the voxels `stats` counts (the
/// formats' readers are svdag-core's unit tests and the Python tests' trimesh).
#[test]
fn export_writes_binvox_and_vox() {
    let dir = tempfile::tempdir().unwrap();
    let spot = dir.path().join("v.binvox").display().to_string();
    ok(&svdag(&["export", "-d", "6", "--format", "binvox", "-o", &spot]));
    let b = std::fs::read(&spot).unwrap();
    assert!(b.starts_with(b"#binvox 1\ndim 64 64 64\ntranslate "));
    let data = b.windows(5).position(|w| w == b"data\n").unwrap() + 5;
    let (mut cells, mut full) = (0u64, 0u64);
    for pair in b[data..].chunks_exact(2) {
        cells += u64::from(pair[1]);
        full += u64::from(pair[0]) * u64::from(pair[1]);
    }
    let voxels = json(&svdag(&["stats", "-d", "6", "--json"]))["voxels"].as_u64().unwrap();
    assert_eq!((cells, full), (64 * 64 * 64, voxels));
    fails(&svdag(&["export", "-d", "11", "--format", "binvox", "-o", &spot]), dir.path(), "depth 10");

    let vox = dir.path().join("v.vox").display().to_string();
    ok(&svdag(&["export", "-d", "6", "--format", "vox", "-o", &vox]));
    let b = std::fs::read(&vox).unwrap();
    assert!(b.starts_with(b"VOX \x96\0\0\0MAIN"));
    let xyzi = b.windows(4).position(|w| w == b"XYZI").unwrap();
    let count = u32::from_le_bytes(b[xyzi + 12..xyzi + 16].try_into().unwrap());
    assert_eq!(u64::from(count), voxels, "one model of 64³");
    fails(&svdag(&["export", "-d", "6", "--format", "vox", "-o", &spot]), dir.path(), ".vox");
}

/// `--fill solid` (issue 12): the bundled Spot is closed and fills; the bunny has holes and is
/// refused with the column that shows it.
#[test]
fn solid_fill() {
    let solid = json(&svdag(&["stats", "-d", "6", "--fill", "solid", "--json"]));
    let surface = json(&svdag(&["stats", "-d", "6", "--json"]));
    assert!(
        solid["voxels"].as_u64() > surface["voxels"].as_u64().map(|v| 3 * v),
        "{} vs {}",
        solid["voxels"],
        surface["voxels"]
    );
    assert!(solid["colours"].is_null());
    let dir = tempfile::tempdir().unwrap();
    fails(&svdag(&["stats", &fixture("models/bunny.obj"), "-d", "6", "--fill", "solid"]), dir.path(), "not closed");
}

/// `build --region i/N` writes part files (the bundled model and a mesh file); `merge` combines
/// them, in any order, into the single build's file byte for byte (DAG, SVO and TDAG, with
/// colours); an incomplete set, a part used as a model and bad regions fail with one line,
/// non-zero, and no output.
#[test]
fn region_builds_merge_into_the_single_build() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let path = |name: &str| d.join(name).display().to_string();
    for (input, depth) in [(None, "8"), (Some(fixture("models/bunny.obj")), "9")] {
        let mut parts = Vec::new();
        for i in (0..8).rev() {
            let part = path(&format!("part_{i}.svdag"));
            let region = format!("{i}/8");
            let mut args = vec!["build", "-q", "-d", depth, "--region", &region, "-o", &part];
            args.extend(input.as_deref());
            ok(&svdag(&args));
            parts.push(part);
        }
        for structure in ["dag", "svo", "tdag"] {
            let (merged, single) = (path(&format!("merged-{structure}.svdag")), path("single.svdag"));
            let mut args = vec!["merge", "-q", "--structure", structure, "-o", &merged];
            args.extend(parts.iter().map(String::as_str));
            ok(&svdag(&args));
            let mut args = vec!["build", "-q", "-d", depth, "--structure", structure, "-o", &single];
            args.extend(input.as_deref());
            ok(&svdag(&args));
            assert_eq!(std::fs::read(&merged).unwrap(), std::fs::read(&single).unwrap(), "{input:?} {structure}");
        }
        // With --json the merge makes the model's statistics, the single build's.
        let merged = path("merged-json.svdag");
        let mut args = vec!["merge", "-q", "--json", "-o", &merged];
        args.extend(parts.iter().map(String::as_str));
        let stats = json(&svdag(&args));
        let mut args = vec!["stats", "-q", "--json", "-d", depth];
        args.extend(input.as_deref());
        let single = json(&svdag(&args));
        for key in ["voxels", "dag", "tdag", "levels"] {
            assert_eq!(stats[key], single[key], "{input:?}: {key}");
        }
        let out = path("out.svdag");
        fails(&svdag(&["merge", "-q", "-o", &out, &parts[0], &parts[1]]), d, "6 of the 8 parts are missing");
        fails(&svdag(&["stats", "-q", &parts[0]]), d, "merge the parts with `svdag merge`");
    }
    let out = path("out.svdag");
    let o = svdag(&["build", "-q", "-d", "9", "--region", "3/10", "-o", &out]);
    assert_eq!(o.status.code(), Some(2), "a usage error");
    assert!(String::from_utf8_lossy(&o.stderr).contains("power of 8"));
    fails(&svdag(&["build", "-q", "-d", "9", "--region", "0/512", "-o", &out]), d, "at least 128 voxels a side");
}
