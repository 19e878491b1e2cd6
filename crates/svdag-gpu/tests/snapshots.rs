//! Snapshot tests: small reference PNGs of fixed scenes in every mode.
//!
//! Tolerance: a pixel differs when any channel differs by more than 2/255; a snapshot passes when
//! at most 0.1 % of its pixels differ (lavapipe reproduces them exactly; the margin is for other
//! drivers' rounding). On failure `NAME-actual.png` and `NAME-diff.png` are written beside the
//! reference (differing pixels red over a dimmed reference) and kept. `SVDAG_UPDATE_SNAPSHOTS=1`
//! rewrites the references.

mod common;

use common::*;
use std::path::{Path, PathBuf};
use svdag_core::{Camera, Frame, ShadeMode, View};
use svdag_gpu::{GpuWords, Renderer};

const CHANNEL_TOLERANCE: u8 = 2;
const PIXEL_SHARE: f64 = 0.001;

fn dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/snapshots")
}

fn compare(name: &str, frame: &Frame) -> Result<(), String> {
    let reference = dir().join(format!("{name}.png"));
    if std::env::var_os("SVDAG_UPDATE_SNAPSHOTS").is_some_and(|v| v == "1") {
        save_png(frame, &reference).map_err(|e| e.to_string())?;
        println!("updated {}", reference.display());
        return Ok(());
    }
    let want = image::open(&reference)
        .map_err(|e| format!("{}: {e} (run with SVDAG_UPDATE_SNAPSHOTS=1 to create it)", reference.display()))?
        .to_rgba8();
    let actual = dir().join(format!("{name}-actual.png"));
    let diff_path = dir().join(format!("{name}-diff.png"));
    if want.dimensions() != (frame.width, frame.height) {
        save_png(frame, &actual).map_err(|e| e.to_string())?;
        return Err(format!("{name}: size {:?} vs {}×{}", want.dimensions(), frame.width, frame.height));
    }
    let mut diff = Frame { rgba: vec![0; frame.rgba.len()], hits: Vec::new(), ..frame.clone() };
    let mut bad = 0usize;
    for (i, (a, b)) in frame.rgba.chunks_exact(4).zip(want.as_raw().chunks_exact(4)).enumerate() {
        let off = a.iter().zip(b).any(|(x, y)| x.abs_diff(*y) > CHANNEL_TOLERANCE);
        bad += usize::from(off);
        let px = if off { [255, 0, 0, 255] } else { [b[0] / 3, b[1] / 3, b[2] / 3, 255] };
        diff.rgba[4 * i..4 * i + 4].copy_from_slice(&px);
    }
    let share = bad as f64 / (frame.width * frame.height) as f64;
    if share > PIXEL_SHARE {
        save_png(frame, &actual).map_err(|e| e.to_string())?;
        save_png(&diff, &diff_path).map_err(|e| e.to_string())?;
        return Err(format!(
            "{name}: {bad} pixels ({:.3} %) differ by more than {CHANNEL_TOLERANCE}/255; see {} and {}",
            100.0 * share,
            actual.display(),
            diff_path.display()
        ));
    }
    println!("{name}: {bad} pixels differ (tolerance {:.1} %)", 100.0 * PIXEL_SHARE);
    Ok(())
}

#[test]
fn snapshots_of_every_mode() {
    let Some(gpu) = gpu("snapshots_of_every_mode") else { return };
    let renderer = Renderer::new(&gpu).unwrap();
    let (_, dag) = buffers(&bunny(7));
    let words = GpuWords::upload(&gpu, &dag).unwrap();
    let mut failures = Vec::new();
    for mode in ShadeMode::ALL {
        let view = View::new(Camera::DEFAULT, 128, 96, mode);
        let frame = renderer.render(&gpu, &words, &view).unwrap().frame;
        if let Err(e) = compare(&format!("bunny128-{}", mode.name()), &frame) {
            failures.push(e);
        }
    }
    // Level of detail and an orthographic view.
    let mut view = View::new(Camera::DEFAULT, 128, 96, ShadeMode::Normals);
    view.max_level = Some(svdag_core::Level::new(4).unwrap());
    let frame = renderer.render(&gpu, &words, &view).unwrap().frame;
    failures.extend(compare("bunny128-normals-level4", &frame).err());
    let view = View::new(Camera::Ortho("-z".parse().unwrap()), 128, 128, ShadeMode::Shaded);
    let frame = renderer.render(&gpu, &words, &view).unwrap().frame;
    failures.extend(compare("bunny128-ortho-minus-z", &frame).err());
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// The textured Spot in colour: albedo, shaded, shadows and AO lit along the faces, shaded and
/// the normals mode along the smooth normals, and a level of detail (nodes show their first
/// voxel's colour), from the DAG.
#[test]
fn coloured_snapshots() {
    let Some(gpu) = gpu("coloured_snapshots") else { return };
    let renderer = Renderer::new(&gpu).unwrap();
    let structures = coloured_spot(7);
    let (_, dag, colours) = &structures[1];
    let mut words = GpuWords::upload(&gpu, dag).unwrap();
    words.attach_attributes(&gpu, colours).unwrap();
    let mut failures = Vec::new();
    for mode in [ShadeMode::Albedo, ShadeMode::Shaded, ShadeMode::Shadows, ShadeMode::Ao] {
        let mut view = View::new(Camera::DEFAULT, 128, 96, mode);
        view.normals = false; // lit along the faces
        let frame = renderer.render(&gpu, &words, &view).unwrap().frame;
        failures.extend(compare(&format!("spot128-colour-{}", mode.name()), &frame).err());
    }
    // Lit along the smooth normals, and the normals themselves.
    for mode in [ShadeMode::Shaded, ShadeMode::Normals] {
        let view = View::new(Camera::DEFAULT, 128, 96, mode);
        let frame = renderer.render(&gpu, &words, &view).unwrap().frame;
        failures.extend(compare(&format!("spot128-smooth-{}", mode.name()), &frame).err());
    }
    let mut view = View::new(Camera::DEFAULT, 128, 96, ShadeMode::Albedo);
    view.max_level = Some(svdag_core::Level::new(5).unwrap());
    let frame = renderer.render(&gpu, &words, &view).unwrap().frame;
    failures.extend(compare("spot128-colour-albedo-level5", &frame).err());
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn references_are_small() {
    for entry in std::fs::read_dir(dir()).expect("snapshot folder") {
        let e = entry.unwrap();
        let name = e.file_name().to_string_lossy().into_owned();
        if name.ends_with(".png") && !name.contains("-actual") && !name.contains("-diff") {
            let size = e.metadata().unwrap().len();
            assert!(size <= 16 * 1024, "{name} is {size} bytes (references stay ≤ 16 KiB)");
        }
    }
}
