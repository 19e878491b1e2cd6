//! The whole viewer in egui_kittest, rendered with wgpu (lavapipe): the counters it shows equal
//! the core's statistics for the default model, in the DAG and the SVO state, and snapshots of
//! both states. GPU-less machines fail here unless SVDAG_SKIP_GPU=1 says to skip (and it says so).

use egui_kittest::Harness;
use egui_kittest::kittest::{NodeT, Queryable};
use std::time::{Duration, Instant};
use svdag_core::{BuildOptions, Depth, NoProgress, Stats, StructureKind, build_mesh};
use svdag_viewer::viewer::{ViewerApp, ViewerOptions, device_descriptor};

/// Every label of the window, in tree order.
fn labels(harness: &Harness<'_, ViewerApp>) -> Vec<String> {
    harness
        .query_all_by_role(egui::accesskit::Role::Label)
        .map(|n| n.accesskit_node().value().or_else(|| n.accesskit_node().label()).unwrap_or_default())
        .collect()
}

/// The per-level table, row by row: the four cells after the "level / SVO nodes / DAG nodes /
/// ratio" header, one row a level, must be exactly the core's figures.
fn assert_level_rows(harness: &Harness<'_, ViewerApp>, s: &Stats) {
    let all = labels(harness);
    let header = ["level", "SVO nodes", "DAG nodes", "ratio", "TDAG nodes"];
    let start = all
        .windows(5)
        .position(|w| w.iter().zip(header).all(|(a, b)| a == b))
        .unwrap_or_else(|| panic!("no level table header among {all:?}"));
    let cells = &all[start + 5..];
    for (row, l) in s.levels.iter().enumerate() {
        let got = &cells[5 * row..5 * row + 5];
        let ratio = format!("{:.2}", l.svo_nodes as f64 / l.dag_nodes.max(1) as f64);
        let want =
            [l.level.to_string(), l.svo_nodes.to_string(), l.dag_nodes.to_string(), ratio, l.tdag_nodes.to_string()];
        assert_eq!(got, want, "row {row} of the level table");
    }
}

fn render_state() -> Option<eframe::egui_wgpu::RenderState> {
    if std::env::var_os("SVDAG_SKIP_GPU").is_some_and(|v| v == "1") {
        println!("SKIPPED viewer UI test (SVDAG_SKIP_GPU=1)");
        return None;
    }
    let mut setup = egui_kittest::wgpu::default_wgpu_setup();
    if let eframe::egui_wgpu::WgpuSetup::CreateNew(s) = &mut setup {
        s.device_descriptor = std::sync::Arc::new(device_descriptor);
    }
    Some(egui_kittest::wgpu::create_render_state(setup, eframe::egui_wgpu::RendererOptions::PREDICTABLE))
}

/// The whole viewer in a 1200×760 harness, building the default model at `depth`.
fn viewer(rs: eframe::egui_wgpu::RenderState, depth: u32) -> Harness<'static, ViewerApp> {
    let options = ViewerOptions { depth: Some(Depth::new(depth).unwrap()), hide_timings: true, ..Default::default() };
    let ctx = egui::Context::default();
    let app = ViewerApp::new(&ctx, Some(&rs), options);
    Harness::builder()
        .with_size(egui::vec2(1200.0, 760.0))
        .renderer(egui_kittest::wgpu::WgpuTestRenderer::from_render_state(rs))
        .build_ui_state(|ui, app: &mut ViewerApp| app.show(ui), app)
}

#[test]
fn counters_equal_core_statistics_in_both_states() {
    let Some(rs) = render_state() else { return };
    println!("adapter: {}", rs.adapter.get_info().name);
    let depth = 6;
    let mut harness = viewer(rs, depth);
    let start = Instant::now();
    while harness.state().is_building() || harness.state().stats().is_none() {
        assert!(start.elapsed() < Duration::from_secs(60), "the build did not finish");
        assert!(harness.state().error().is_none(), "{:?}", harness.state().error());
        std::thread::sleep(Duration::from_millis(20));
        harness.step();
    }
    harness.run();
    // What the core says about the same model at the same depth.
    let mesh = svdag_viewer::default_model::mesh().unwrap();
    let options = BuildOptions {
        depth: Some(Depth::new(depth).unwrap()),
        normals: svdag_core::NormalMode::Auto,
        ..Default::default()
    };
    let model = build_mesh("spot", mesh, &options, &NoProgress).unwrap();
    let s = model.stats().clone();
    for label in [
        format!("Voxels: {}", s.voxels),
        format!("SVO nodes: {}", s.svo.nodes),
        format!("SVO bytes: {}", s.svo.bytes),
        format!("DAG nodes: {}", s.dag.nodes),
        format!("DAG bytes: {}", s.dag.bytes),
        format!("DAG/SVO bytes: {:.3}", s.dag_to_svo_bytes),
        format!("TDAG nodes: {}", s.tdag.nodes),
        format!("TDAG bytes: {}", s.tdag.bytes),
    ] {
        harness.get_by_label(&label);
    }
    assert_level_rows(&harness, &s);
    harness.get_by_label("Showing: DAG");
    // The textured Spot opens in colour; its colours are counted apart from the geometry.
    let c = s.colours.as_ref().expect("the default model has colours");
    harness.get_by_label(&format!(
        "Colours: {} bytes ({}, {:.2} bits/voxel), apart from the geometry",
        c.bytes, c.codec, c.bits_per_voxel
    ));
    assert!(harness.state().has_colours() && harness.state().colours_on());
    // And its smooth normals, lit by default.
    let n = s.normals.as_ref().expect("the viewer builds normals");
    harness.get_by_label(&format!("Normals: {} bytes ({}, {:.2} bits/voxel)", n.bytes, n.codec, n.bits_per_voxel));
    assert!(harness.state().has_normals() && harness.state().normals_on());
    harness.snapshot("viewer-dag");
    // The normal toggle (key N): lit along the faces, and back.
    harness.key_press(egui::Key::N);
    harness.run();
    assert!(!harness.state().normals_on());
    harness.snapshot("viewer-dag-faces");
    harness.key_press(egui::Key::N);
    harness.run();
    assert!(harness.state().normals_on());
    // The colour/grey toggle (key C): the same model, grey, and back.
    harness.key_press(egui::Key::C);
    harness.run();
    assert!(!harness.state().colours_on());
    harness.snapshot("viewer-dag-grey");
    harness.key_press(egui::Key::C);
    harness.run();
    assert!(harness.state().colours_on());
    // Switch with the key: no rebuild, the counters stay, the label follows.
    harness.key_press(egui::Key::Tab);
    harness.run();
    assert_eq!(harness.state().structure(), StructureKind::Svo);
    assert!(!harness.state().is_building(), "switching does not rebuild");
    harness.get_by_label("Showing: SVO");
    harness.get_by_label(&format!("Voxels: {}", s.voxels));
    assert_level_rows(&harness, &s);
    harness.snapshot("viewer-svo");
    // The TDAG button: the same counters.
    harness.get_by_role_and_label(egui::accesskit::Role::Button, "TDAG").click();
    harness.run();
    assert_eq!(harness.state().structure(), StructureKind::Tdag);
    harness.get_by_label("Showing: TDAG");
    assert_level_rows(&harness, &s);
    harness.snapshot("viewer-tdag");
    // And back with the button.
    harness.get_by_role_and_label(egui::accesskit::Role::Button, "DAG").click();
    harness.run();
    assert_eq!(harness.state().structure(), StructureKind::Dag);
}

/// Starts Spot at 2048³ (seconds here: long enough to cancel in the middle), cancels it with
/// `cancel` and checks that the build stops and says so; how long it took to stop.
fn cancelled_build(
    rs: eframe::egui_wgpu::RenderState,
    cancel: impl FnOnce(&mut Harness<'static, ViewerApp>),
) -> Duration {
    let mut harness = viewer(rs, 11);
    harness.step();
    assert!(harness.state().is_building());
    cancel(&mut harness);
    let cancelled = Instant::now();
    while harness.state().is_building() {
        assert!(cancelled.elapsed() < Duration::from_secs(10), "the build did not stop");
        std::thread::sleep(Duration::from_millis(5));
        harness.step();
    }
    let stopped = cancelled.elapsed();
    harness.run();
    assert_eq!(harness.state().error(), Some("build cancelled"));
    assert!(harness.state().stats().is_none(), "nothing was shown");
    harness.get_by_label("Error: build cancelled");
    stopped
}

#[test]
fn cancel_stops_a_build_and_says_so() {
    let Some(rs) = render_state() else { return };
    let stopped = cancelled_build(rs, |harness| {
        std::thread::sleep(Duration::from_millis(200));
        harness.get_by_role_and_label(egui::accesskit::Role::Button, "Cancel").click();
    });
    println!("build stopped {:.0} ms after Cancel (window frames included)", stopped.as_secs_f64() * 1e3);
}

#[test]
fn escape_cancels_a_build() {
    let Some(rs) = render_state() else { return };
    cancelled_build(rs, |harness| harness.key_press(egui::Key::Escape));
}
