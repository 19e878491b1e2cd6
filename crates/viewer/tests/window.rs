//! The real `svdag` binary in a real window under Xvfb: `--screenshot` saves an image of the
//! window's size whose viewport shows the model. Without xvfb-run the test fails, unless
//! SVDAG_SKIP_WINDOW=1 says to skip (and it prints that it skipped).

use std::path::Path;
use std::process::Command;

fn run_viewer(args: &[&str], out: &Path) {
    let status = Command::new("xvfb-run")
        .args(["-a", "-s", "-screen 0 1280x800x24"])
        .arg(env!("CARGO_BIN_EXE_svdag"))
        .args(args)
        .args(["--screenshot", out.to_str().unwrap(), "--frames", "10"])
        .env("XDG_RUNTIME_DIR", std::env::temp_dir())
        .status()
        .expect("xvfb-run starts");
    assert!(status.success(), "svdag {args:?} under Xvfb: {status}");
}

fn check_screenshot(path: &Path) {
    let img = image::open(path).expect("a PNG").to_rgba8();
    assert_eq!(img.dimensions(), (1280, 800), "the screenshot is the window");
    // The viewport is the middle of the window: besides the background it must show the model,
    // whose axis-aligned faces take at least two grey levels in the shaded mode.
    let (mut colours, mut bright) = (std::collections::HashSet::new(), 0usize);
    for y in 200..600 {
        for x in 400..880 {
            let p = img.get_pixel(x, y).0;
            colours.insert(p);
            if p[0] > 90 && p[1] > 90 && p[2] > 90 {
                bright += 1;
            }
        }
    }
    assert!(colours.len() >= 3, "the viewport is uniform ({} colours)", colours.len());
    assert!(bright > 5_000, "only {bright} model-grey pixels in the viewport");
}

#[test]
fn default_model_and_an_octree_in_a_real_window() {
    if std::env::var_os("SVDAG_SKIP_WINDOW").is_some_and(|v| v == "1") {
        println!("SKIPPED window test (SVDAG_SKIP_WINDOW=1)");
        return;
    }
    assert!(
        Command::new("xvfb-run").arg("--help").output().is_ok(),
        "xvfb-run is missing: apt-get install xvfb xauth (or set SVDAG_SKIP_WINDOW=1 to skip)"
    );
    let dir = tempfile::tempdir().unwrap();
    let a = dir.path().join("default.png");
    run_viewer(&[], &a);
    check_screenshot(&a);
    let b = dir.path().join("octree.png");
    let octree = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/fixtures/octree/bunny128_1.octree");
    run_viewer(&["view", octree.to_str().unwrap()], &b);
    check_screenshot(&b);
}
