//! The side panels: the controls on the left, the counters on the right.

use super::DEPTH_RANGE;
use super::ViewerApp;
use super::build::Source;
use super::camera::OrbitCamera;
use svdag_core::{ShadeMode, StructureKind};

/// The formats the file picker offers.
const PICKER_FORMATS: [&str; 8] = ["obj", "gltf", "glb", "ply", "stl", "off", "octree", "svdag"];

impl ViewerApp {
    /// The file picker: the desktop's dialog, which answers at once.
    #[cfg(not(target_arch = "wasm32"))]
    fn open_file(&mut self, ctx: &egui::Context) {
        if let Some(p) = rfd::FileDialog::new().add_filter("models", &PICKER_FORMATS).pick_file() {
            self.start_build(ctx, Source::Path(p));
        }
    }

    /// The file picker: the browser's, which answers later with the file's bytes (built when
    /// [`ViewerApp::show`] finds them).
    #[cfg(target_arch = "wasm32")]
    fn open_file(&mut self, ctx: &egui::Context) {
        let slot = std::sync::Arc::clone(&self.picked);
        let ctx = ctx.clone();
        wasm_bindgen_futures::spawn_local(async move {
            let formats: Vec<&str> = PICKER_FORMATS.into_iter().filter(|f| *f != "octree").collect();
            if let Some(file) = rfd::AsyncFileDialog::new().add_filter("models", &formats).pick_file().await {
                let bytes = file.read().await;
                *slot.lock().expect("picked lock") =
                    Some(Source::Bytes { name: file.file_name(), bytes: bytes.into() });
                ctx.request_repaint();
            }
        });
    }

    pub(super) fn controls(&mut self, ui: &mut egui::Ui) {
        let ctx = ui.ctx().clone();
        ui.heading("svdag");
        ui.label(format!("Model: {}", self.source.name()));
        ui.horizontal(|ui| {
            if ui.button("Open…").clicked() {
                self.open_file(&ctx);
            }
            if ui.button("Default model").clicked() {
                self.start_build(&ctx, Source::Default);
            }
        });
        ui.label("…or drop a file on the window.");
        ui.separator();
        ui.add_enabled_ui(self.source.has_free_depth(), |ui| {
            let r = ui.add(egui::Slider::new(&mut self.depth, DEPTH_RANGE).text("depth"));
            if r.drag_stopped() || (r.changed() && !r.dragged()) {
                self.start_build(&ctx, self.source.clone());
            }
        });
        if let Some(job) = &self.job {
            let (stage, fraction) = job.progress();
            let bar = egui::ProgressBar::new(fraction.unwrap_or(0.0))
                .text(if self.options.hide_timings {
                    stage.to_owned()
                } else {
                    format!("{stage} {:.1} s", job.started.elapsed().as_secs_f32())
                })
                .animate(fraction.is_none());
            ui.add(bar);
            if ui.button("Cancel").clicked() {
                job.cancel();
            }
        }
        if let Some(e) = &self.error {
            ui.colored_label(egui::Color32::from_rgb(230, 90, 80), format!("Error: {e}"));
        }
        ui.separator();
        ui.label("Structure (Tab)");
        let svo = self.resident.as_ref().map(|r| r.svo.as_ref().map(|_| ()).map_err(Clone::clone));
        let tdag = self.resident.as_ref().map(|r| r.tdag.as_ref().map(|_| ()).map_err(Clone::clone));
        ui.horizontal(|ui| {
            let svo_ok = matches!(svo, Some(Ok(())));
            let r =
                ui.add_enabled(svo_ok, egui::Button::selectable(self.settings.structure == StructureKind::Svo, "SVO"));
            let r = match &svo {
                Some(Err(why)) => r.on_disabled_hover_text(why),
                _ => r,
            };
            if r.clicked() {
                self.settings.structure = StructureKind::Svo;
            }
            if ui.add(egui::Button::selectable(self.settings.structure == StructureKind::Dag, "DAG")).clicked() {
                self.settings.structure = StructureKind::Dag;
            }
            let tdag_ok = matches!(tdag, Some(Ok(())));
            let r = ui
                .add_enabled(tdag_ok, egui::Button::selectable(self.settings.structure == StructureKind::Tdag, "TDAG"));
            let r = match &tdag {
                Some(Err(why)) => r.on_disabled_hover_text(why),
                _ => r,
            };
            if r.clicked() {
                self.settings.structure = StructureKind::Tdag;
            }
        });
        for why in [&svo, &tdag].into_iter().flatten().filter_map(|r| r.as_ref().err()) {
            ui.small(why.clone());
        }
        ui.separator();
        let has_colours = self.has_colours();
        ui.horizontal(|ui| {
            ui.add_enabled(has_colours, egui::Checkbox::new(&mut self.settings.colours, "Colours (C)"))
                .on_disabled_hover_text("this model has no colours");
            let has_normals = self.has_normals();
            ui.add_enabled(has_normals, egui::Checkbox::new(&mut self.settings.normals, "Smooth normals (N)"))
                .on_disabled_hover_text("this model has no normals (meshes built in memory have)");
        });
        if let Some(r) = &self.resident {
            for note in &r.colour_notes {
                ui.small(note.clone());
            }
        }
        egui::ComboBox::from_label("mode (1–7)").selected_text(self.settings.mode.name()).show_ui(ui, |ui| {
            for m in ShadeMode::ALL {
                ui.selectable_value(&mut self.settings.mode, m, m.name());
            }
        });
        let max = self.resident.as_ref().map(|r| r.stats.depth).unwrap_or(self.depth);
        ui.add(egui::Slider::new(&mut self.settings.lod, 0..=max).text("max level (0 = all)"));
        ui.add(egui::Slider::new(&mut self.settings.light_azimuth, -180.0..=180.0).text("light azimuth"));
        ui.add(egui::Slider::new(&mut self.settings.light_elevation, -90.0..=90.0).text("light elevation"));
        if self.settings.mode == ShadeMode::Ao {
            ui.add(egui::Slider::new(&mut self.settings.ao_samples, 1..=32).text("AO rays"));
        }
        ui.add(egui::Slider::new(&mut self.settings.camera.fov_deg, 10.0..=110.0).text("field of view"));
        ui.horizontal(|ui| {
            if ui.button("Reset camera (R)").clicked() {
                self.settings.camera = OrbitCamera::default();
            }
            // (The browser has no folder to save into: its page can be screenshotted instead.)
            #[cfg(not(target_arch = "wasm32"))]
            if ui.button("Screenshot").clicked() {
                let picked = rfd::FileDialog::new().set_file_name("svdag.png").add_filter("PNG", &["png"]).save_file();
                if let Some(p) = picked {
                    self.shots.manual = Some(p);
                    self.request_screenshot(&ctx);
                }
            }
        });
        ui.separator();
        ui.small("Mouse: left drag orbits, right/middle drag pans, wheel zooms.\nKeys: WASD fly, Q/E down/up, Tab or Space switch DAG/SVO/TDAG, 1–7 modes, C colours, N normals, R reset.");
    }

    pub(super) fn counters(&mut self, ui: &mut egui::Ui) {
        let Some(r) = &self.resident else {
            ui.label("Building…");
            return;
        };
        let s = &r.stats;
        ui.heading("Counters");
        ui.label(format!("Voxels: {}", s.voxels));
        ui.label(format!("Grid: {}³ (depth {})", s.grid, s.depth));
        ui.label(format!("SVO nodes: {}", s.svo.nodes));
        ui.label(format!("SVO bytes: {}", s.svo.bytes));
        ui.label(format!("DAG nodes: {}", s.dag.nodes));
        ui.label(format!("DAG bytes: {}", s.dag.bytes));
        ui.label(format!("DAG/SVO bytes: {:.3}", s.dag_to_svo_bytes));
        ui.label(format!("TDAG nodes: {}", s.tdag.nodes));
        ui.label(format!("TDAG bytes: {}", s.tdag.bytes));
        ui.label(format!("TDAG/DAG bytes: {:.3}", s.tdag.bytes as f64 / s.dag.bytes.max(1) as f64));
        let bpv = |bytes: u64| 8.0 * bytes as f64 / s.voxels.max(1) as f64;
        ui.label(format!(
            "Bits per voxel: SVO {:.2}, DAG {:.2}, TDAG {:.2}",
            bpv(s.svo.bytes),
            bpv(s.dag.bytes),
            bpv(s.tdag.bytes)
        ));
        match &s.colours {
            Some(c) => ui.label(format!(
                "Colours: {} bytes ({}, {:.2} bits/voxel{}), apart from the geometry",
                c.bytes,
                c.codec,
                c.bits_per_voxel,
                c.psnr_db.map_or_else(String::new, |p| format!(", PSNR {p:.1} dB"))
            )),
            None => ui.label("Colours: none"),
        };
        if let Some(n) = &s.normals {
            ui.label(format!("Normals: {} bytes ({}, {:.2} bits/voxel)", n.bytes, n.codec, n.bits_per_voxel));
        }
        ui.separator();
        egui::Grid::new("levels").striped(true).num_columns(5).show(ui, |ui| {
            ui.strong("level");
            ui.strong("SVO nodes");
            ui.strong("DAG nodes");
            ui.strong("ratio");
            ui.strong("TDAG nodes");
            ui.end_row();
            for l in &s.levels {
                ui.label(l.level.to_string());
                ui.label(l.svo_nodes.to_string());
                ui.label(l.dag_nodes.to_string());
                ui.label(format!("{:.2}", l.svo_nodes as f64 / l.dag_nodes.max(1) as f64));
                ui.label(l.tdag_nodes.to_string());
                ui.end_row();
            }
        });
        let log = |n: u64| if n > 0 { (n as f64).log10() } else { 0.0 };
        let svo_bars: Vec<egui_plot::Bar> = s
            .levels
            .iter()
            .map(|l| egui_plot::Bar::new(f64::from(l.level) - 0.27, log(l.svo_nodes)).width(0.27))
            .collect();
        let dag_bars: Vec<egui_plot::Bar> =
            s.levels.iter().map(|l| egui_plot::Bar::new(f64::from(l.level), log(l.dag_nodes)).width(0.27)).collect();
        let tdag_bars: Vec<egui_plot::Bar> = s
            .levels
            .iter()
            .map(|l| egui_plot::Bar::new(f64::from(l.level) + 0.27, log(l.tdag_nodes)).width(0.27))
            .collect();
        egui_plot::Plot::new("per-level")
            .height(150.0)
            .legend(egui_plot::Legend::default().position(egui_plot::Corner::LeftTop))
            .allow_drag(false)
            .allow_zoom(false)
            .allow_scroll(false)
            .y_axis_label("log10 nodes")
            .x_axis_label("level")
            .include_x(-0.6)
            .include_x(f64::from(s.depth) + 0.6)
            .include_y(0.0)
            .show(ui, |plot| {
                plot.bar_chart(egui_plot::BarChart::new("SVO", svo_bars).color(egui::Color32::from_rgb(90, 150, 230)));
                plot.bar_chart(egui_plot::BarChart::new("DAG", dag_bars).color(egui::Color32::from_rgb(240, 160, 60)));
                plot.bar_chart(
                    egui_plot::BarChart::new("TDAG", tdag_bars).color(egui::Color32::from_rgb(120, 200, 120)),
                );
            });
        ui.separator();
        let t = &s.timings_ms;
        let hide = self.options.hide_timings;
        let ms = |v: f64| if hide { "—".to_owned() } else { format!("{v:.0}") };
        ui.label(format!(
            "Build (ms): load {}, voxelize {}, SVO {}, reduce {}, encode {}, TDAG {}",
            ms(t.load),
            ms(t.voxelize),
            ms(t.build_svo),
            ms(t.reduce),
            ms(t.encode),
            ms(t.tdag)
        ));
        ui.label(format!("Adapter: {}", self.adapter));
        let gpu_ms = if hide { None } else { self.gpu_ms.lock().expect("timing lock").median() };
        let pixels = f64::from(self.last_size.0) * f64::from(self.last_size.1);
        match gpu_ms {
            Some(ms) => ui.label(format!(
                "GPU frame (kernel): {ms:.2} ms, {:.1} MRays/s (primary, {}×{})",
                pixels / (ms * 1e3),
                self.last_size.0,
                self.last_size.1
            )),
            None if hide => ui.label("GPU frame: —"),
            None => ui.label("GPU frame: (no timestamps on this adapter, or none read yet)"),
        };
        let svo_bytes = r.svo.as_ref().map(|w| w.bytes()).unwrap_or(0);
        let tdag_bytes = r.tdag.as_ref().map(|w| w.bytes()).unwrap_or(0);
        let attribute_bytes = [Ok(&r.dag), r.svo.as_ref(), r.tdag.as_ref()]
            .into_iter()
            .flatten()
            .map(|w| w.attribute_bytes())
            .sum::<u64>();
        let target = pixels as u64 * (4 + 32);
        ui.label(format!(
            "GPU memory: {} (geometry: DAG {} + SVO {} + TDAG {}; colours, normals and voxel counts {}; images {})",
            human_bytes(r.dag.bytes() + svo_bytes + tdag_bytes + attribute_bytes + target),
            human_bytes(r.dag.bytes()),
            human_bytes(svo_bytes),
            human_bytes(tdag_bytes),
            human_bytes(attribute_bytes),
            human_bytes(target)
        ));
        ui.label(format!("Showing: {}", self.settings.structure.to_string().to_uppercase()));
    }
}

/// Bytes in B, KB, MB or GB (powers of 1000), three significant digits.
fn human_bytes(b: u64) -> String {
    let units = ["B", "KB", "MB", "GB", "TB"];
    let mut v = b as f64;
    let mut u = 0;
    while v >= 1000.0 && u < units.len() - 1 {
        v /= 1000.0;
        u += 1;
    }
    if u == 0 { format!("{b} B") } else { format!("{v:.3} {}", units[u]).replace(".000 ", " ") }
}
