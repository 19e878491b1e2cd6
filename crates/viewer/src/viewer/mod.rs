//! The egui viewer: a model ray-traced from its voxels, SVO and DAG both resident and switched
//! with one key, and counters that show what the DAG saves, level by level.
//!
//! [`ViewerApp::show`] is the whole window given an `egui::Ui` and the wgpu render state, so the
//! same code runs in eframe ([`run`]) and in headless UI tests.

pub mod build;
pub mod camera;
pub mod paint;

use build::{BuildJob, Built, Source};
use camera::OrbitCamera;
use eframe::egui_wgpu;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use svdag_core::trace::{Frame, ShadeMode, View};
use svdag_core::{Depth, Stats, StructureKind};
use svdag_gpu::GpuWords;

/// Depths offered by the depth control. From 12 on builds stream; a depth whose memory estimate
/// exceeds what the machine has is refused with a message in the window.
pub const DEPTH_RANGE: std::ops::RangeInclusive<u32> = 6..=16;

/// Options of a viewer session.
#[derive(Clone, Debug, Default)]
pub struct ViewerOptions {
    /// What to open; `None` = the bundled default model.
    pub path: Option<PathBuf>,
    /// Depth for meshes.
    pub depth: Option<Depth>,
    /// Save a screenshot here after `frames` frames with the model shown, then close.
    pub screenshot: Option<PathBuf>,
    /// Frames before the scripted screenshot.
    pub frames: u32,
    /// Show timings as "—" (for snapshot tests, whose pixels must not depend on the clock).
    pub hide_timings: bool,
}

/// Where a scripted run leaves its outcome: the screenshot's path, or the error.
pub type ExitSlot = Arc<Mutex<Option<Result<PathBuf, String>>>>;

/// The structures of the current model on the GPU.
struct Resident {
    stats: Stats,
    dag: Arc<GpuWords>,
    /// The SVO, or why it is not resident.
    svo: Result<Arc<GpuWords>, String>,
    generation: u64,
}

/// The viewer's state.
pub struct ViewerApp {
    options: ViewerOptions,
    source: Source,
    depth: u32,
    job: Option<BuildJob>,
    resident: Option<Resident>,
    gpu: Option<svdag_gpu::Gpu>,
    adapter: String,
    generation: u64,
    /// The structure shown.
    pub structure: StructureKind,
    mode: ShadeMode,
    lod: u32,
    light_azimuth: f32,
    light_elevation: f32,
    ao_samples: u32,
    camera: OrbitCamera,
    error: Option<String>,
    gpu_ms: Arc<Mutex<paint::KernelTimes>>,
    frames_shown: u32,
    screenshot_requested: bool,
    manual_screenshot: Option<PathBuf>,
    screenshot_inbox: Arc<Mutex<Option<Arc<egui::ColorImage>>>>,
    /// When each frame of a scripted run was drawn (for its frame-time report).
    frame_times: Vec<std::time::Instant>,
    /// Set when a scripted screenshot is done (Ok) or failed (Err): the window closes.
    pub exit: ExitSlot,
    last_size: (u32, u32),
}

/// The device descriptor the viewer asks for: the adapter's own limits (egui-wgpu's GL defaults
/// disable storage buffers) and timestamps where available.
pub fn device_descriptor(adapter: &eframe::wgpu::Adapter) -> eframe::wgpu::DeviceDescriptor<'static> {
    eframe::wgpu::DeviceDescriptor {
        label: Some("svdag viewer"),
        required_features: adapter.features() & eframe::wgpu::Features::TIMESTAMP_QUERY,
        required_limits: adapter.limits(),
        ..Default::default()
    }
}

impl ViewerApp {
    /// A viewer that starts building what `options` names; `render_state` is eframe's (or a
    /// test harness's) wgpu state.
    pub fn new(ctx: &egui::Context, render_state: Option<&egui_wgpu::RenderState>, options: ViewerOptions) -> Self {
        let source = match &options.path {
            Some(p) => Source::Path(p.clone()),
            None => Source::Default,
        };
        let depth = options.depth.map(|d| d.get()).unwrap_or(crate::default_model::DEPTH - 1);
        let gpu_ms = Arc::new(Mutex::new(paint::KernelTimes::default()));
        let mut error = None;
        let (gpu, adapter) = match render_state.map(|rs| (rs, paint::install(rs, Arc::clone(&gpu_ms)))) {
            Some((_, Ok(gpu))) => {
                let name = gpu.adapter_name();
                (Some(gpu), name)
            }
            Some((rs, Err(e))) => {
                error = Some(e);
                (None, rs.adapter.get_info().name)
            }
            None => (None, "no wgpu render state".to_owned()),
        };
        let mut app = ViewerApp {
            options,
            source: source.clone(),
            depth,
            job: None,
            resident: None,
            gpu,
            adapter,
            generation: 0,
            structure: StructureKind::Dag,
            mode: ShadeMode::Shaded,
            lod: 0,
            light_azimuth: 40.0,
            light_elevation: 55.0,
            ao_samples: 8,
            camera: OrbitCamera::default(),
            error,
            gpu_ms,
            frames_shown: 0,
            screenshot_requested: false,
            manual_screenshot: None,
            screenshot_inbox: Arc::new(Mutex::new(None)),
            frame_times: Vec::new(),
            exit: Arc::new(Mutex::new(None)),
            last_size: (0, 0),
        };
        if app.error.is_none() {
            app.start_build(ctx, source);
        }
        app
    }

    fn start_build(&mut self, ctx: &egui::Context, source: Source) {
        if let Some(job) = self.job.take() {
            job.cancel();
        }
        let depth = Depth::new(self.depth).unwrap_or_else(|_| Depth::new(10).expect("10 is a depth"));
        self.source = source.clone();
        self.error = None;
        self.job = Some(BuildJob::start(source, depth, ctx));
    }

    /// Whether a build is running.
    pub fn is_building(&self) -> bool {
        self.job.is_some()
    }

    /// The statistics of the model shown.
    pub fn stats(&self) -> Option<&Stats> {
        self.resident.as_ref().map(|r| &r.stats)
    }

    /// The error shown in the window, if any.
    pub fn error(&self) -> Option<&str> {
        self.error.as_deref()
    }

    fn finish_build(&mut self, built: Built) {
        let Some(gpu) = &self.gpu else {
            self.error = Some("no GPU: the viewer needs a wgpu device".into());
            return;
        };
        let dag = match GpuWords::upload(gpu, &built.dag) {
            Ok(w) => Arc::new(w),
            Err(e) => {
                self.error = Some(format!("{e:#}"));
                return;
            }
        };
        let svo = match &built.svo {
            Ok(words) => GpuWords::upload(gpu, words).map(Arc::new).map_err(|e| format!("SVO not resident: {e}")),
            Err(why) => Err(format!("SVO not resident: {why}")),
        };
        if svo.is_err() {
            self.structure = StructureKind::Dag;
        }
        self.generation += 1;
        let max = built.stats.depth;
        if self.lod > max {
            self.lod = 0;
        }
        self.depth = built.stats.depth;
        self.resident = Some(Resident { stats: built.stats, dag, svo, generation: self.generation });
    }

    /// Switches SVO ↔ DAG (no rebuild: both are resident); stays on the DAG when the SVO is not.
    pub fn toggle_structure(&mut self) {
        let svo_ok = self.resident.as_ref().is_some_and(|r| r.svo.is_ok());
        self.structure = match self.structure {
            StructureKind::Dag if svo_ok => StructureKind::Svo,
            _ => StructureKind::Dag,
        };
    }

    fn light(&self) -> [f32; 3] {
        let (a, e) = (self.light_azimuth.to_radians(), self.light_elevation.to_radians());
        [e.cos() * a.sin(), e.sin(), e.cos() * a.cos()]
    }

    /// Draws the whole window.
    pub fn show(&mut self, ui: &mut egui::Ui) {
        let ctx = ui.ctx().clone();
        if let Some(result) = self.job.as_ref().and_then(|j| j.poll()) {
            self.job = None;
            match result {
                Ok(built) => self.finish_build(built),
                Err(e) => self.error = Some(if e.contains("cancelled") { "build cancelled".into() } else { e }),
            }
        }
        self.handle_input(&ctx);
        self.handle_screenshot(&ctx);
        egui::Panel::left("controls").resizable(false).default_size(250.0).show(ui, |ui| self.controls(ui));
        egui::Panel::right("counters")
            .resizable(true)
            .default_size(330.0)
            .show(ui, |ui| egui::ScrollArea::vertical().show(ui, |ui| self.counters(ui)));
        egui::CentralPanel::default().show(ui, |ui| self.viewport(ui));
        if self.job.is_some() || self.options.screenshot.is_some() || self.manual_screenshot.is_some() {
            ctx.request_repaint();
        }
    }

    fn handle_input(&mut self, ctx: &egui::Context) {
        let dropped: Vec<PathBuf> = ctx.input(|i| {
            i.raw.dropped_files.iter().map(|f| f.path().to_path_buf()).filter(|p| !p.as_os_str().is_empty()).collect()
        });
        if let Some(p) = dropped.into_iter().next() {
            self.start_build(ctx, Source::Path(p));
        }
        if ctx.egui_wants_keyboard_input() {
            return;
        }
        let (dt, keys) = ctx.input(|i| {
            let k = |key| i.key_down(key);
            (
                i.stable_dt.min(0.1),
                [k(egui::Key::W), k(egui::Key::S), k(egui::Key::D), k(egui::Key::A), k(egui::Key::E), k(egui::Key::Q)],
            )
        });
        let axis = |pos: bool, neg: bool| f32::from(u8::from(pos)) - f32::from(u8::from(neg));
        let (f, r, u) = (axis(keys[0], keys[1]), axis(keys[2], keys[3]), axis(keys[4], keys[5]));
        if f != 0.0 || r != 0.0 || u != 0.0 {
            let speed = 0.5 * self.camera.distance * dt;
            self.camera.fly(f * speed, r * speed, u * speed);
            ctx.request_repaint();
        }
        ctx.input_mut(|i| {
            if i.consume_key(egui::Modifiers::NONE, egui::Key::Tab)
                || i.consume_key(egui::Modifiers::NONE, egui::Key::Space)
            {
                self.toggle_structure();
            }
            if i.consume_key(egui::Modifiers::NONE, egui::Key::R) {
                self.camera = OrbitCamera::default();
            }
            let digits =
                [egui::Key::Num1, egui::Key::Num2, egui::Key::Num3, egui::Key::Num4, egui::Key::Num5, egui::Key::Num6];
            for (key, mode) in digits.into_iter().zip(ShadeMode::ALL) {
                if i.consume_key(egui::Modifiers::NONE, key) {
                    self.mode = mode;
                }
            }
        });
    }

    /// Prints the median frame interval of a scripted run, the viewport size and the kernel time.
    fn report_frame_times(&self) {
        let mut d: Vec<f64> = self.frame_times.windows(2).map(|w| (w[1] - w[0]).as_secs_f64() * 1e3).collect();
        if d.is_empty() {
            return;
        }
        d.sort_by(f64::total_cmp);
        let kernel =
            self.gpu_ms.lock().expect("timing lock").median().map(|ms| format!("{ms:.2} ms")).unwrap_or("n/a".into());
        eprintln!(
            "svdag viewer: {} frames, median {:.2} ms/frame (whole frame), viewport {}×{}, {} kernel {kernel}, {}",
            d.len(),
            d[d.len() / 2],
            self.last_size.0,
            self.last_size.1,
            self.structure.to_string().to_uppercase(),
            self.adapter
        );
    }

    /// Asks eframe for a screenshot of the window; it arrives in `screenshot_inbox`.
    fn request_screenshot(&self, ctx: &egui::Context) {
        let inbox = Arc::clone(&self.screenshot_inbox);
        let repaint = ctx.clone();
        let callback = egui::ScreenshotCallback::new(move |image| {
            *inbox.lock().expect("screenshot lock") = Some(image);
            repaint.request_repaint();
        });
        ctx.send_viewport_cmd(egui::ViewportCommand::Screenshot(callback));
    }

    fn handle_screenshot(&mut self, ctx: &egui::Context) {
        let image = self.screenshot_inbox.lock().expect("screenshot lock").take();
        if let Some(image) = image {
            let path = self.manual_screenshot.take().or_else(|| self.options.screenshot.clone());
            if let Some(path) = path {
                let [w, h] = image.size;
                let frame = Frame {
                    width: w as u32,
                    height: h as u32,
                    rgba: image.pixels.iter().flat_map(|c| c.to_array()).collect(),
                    hits: Vec::new(),
                };
                let saved = svdag_gpu::save_png(&frame, &path).map(|_| path.clone()).map_err(|e| e.to_string());
                if let Err(e) = &saved {
                    self.error = Some(e.clone());
                }
                if self.options.screenshot.as_ref() == Some(&path) {
                    self.report_frame_times();
                    *self.exit.lock().expect("exit lock") = Some(saved);
                    ctx.send_viewport_cmd(egui::ViewportCommand::Close);
                }
            }
            self.screenshot_requested = false;
        }
        // A scripted screenshot: after `frames` frames with the model on screen (or at once on error).
        if self.options.screenshot.is_some() && !self.screenshot_requested {
            if let Some(e) = &self.error {
                *self.exit.lock().expect("exit lock") = Some(Err(e.clone()));
                ctx.send_viewport_cmd(egui::ViewportCommand::Close);
            } else if self.resident.is_some() && self.job.is_none() {
                self.frames_shown += 1;
                self.frame_times.push(std::time::Instant::now());
                if self.frames_shown >= self.options.frames.max(1) {
                    self.screenshot_requested = true;
                    self.request_screenshot(ctx);
                }
            }
        }
    }

    fn controls(&mut self, ui: &mut egui::Ui) {
        let ctx = ui.ctx().clone();
        ui.heading("svdag");
        ui.label(format!("Model: {}", self.source.name()));
        ui.horizontal(|ui| {
            if ui.button("Open…").clicked() {
                let picked =
                    rfd::FileDialog::new().add_filter("models", &["obj", "gltf", "glb", "octree", "svdag"]).pick_file();
                if let Some(p) = picked {
                    self.start_build(&ctx, Source::Path(p));
                }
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
        ui.horizontal(|ui| {
            let svo_ok = matches!(svo, Some(Ok(())));
            let r = ui.add_enabled(svo_ok, egui::Button::selectable(self.structure == StructureKind::Svo, "SVO"));
            let r = match &svo {
                Some(Err(why)) => r.on_disabled_hover_text(why),
                _ => r,
            };
            if r.clicked() {
                self.structure = StructureKind::Svo;
            }
            if ui.add(egui::Button::selectable(self.structure == StructureKind::Dag, "DAG")).clicked() {
                self.structure = StructureKind::Dag;
            }
        });
        if let Some(Err(why)) = &svo {
            ui.small(why.clone());
        }
        ui.separator();
        egui::ComboBox::from_label("mode (1–6)").selected_text(self.mode.name()).show_ui(ui, |ui| {
            for m in ShadeMode::ALL {
                ui.selectable_value(&mut self.mode, m, m.name());
            }
        });
        let max = self.resident.as_ref().map(|r| r.stats.depth).unwrap_or(self.depth);
        ui.add(egui::Slider::new(&mut self.lod, 0..=max).text("max level (0 = all)"));
        ui.add(egui::Slider::new(&mut self.light_azimuth, -180.0..=180.0).text("light azimuth"));
        ui.add(egui::Slider::new(&mut self.light_elevation, -90.0..=90.0).text("light elevation"));
        if self.mode == ShadeMode::Ao {
            ui.add(egui::Slider::new(&mut self.ao_samples, 1..=32).text("AO rays"));
        }
        ui.add(egui::Slider::new(&mut self.camera.fov_deg, 10.0..=110.0).text("field of view"));
        ui.horizontal(|ui| {
            if ui.button("Reset camera (R)").clicked() {
                self.camera = OrbitCamera::default();
            }
            if ui.button("Screenshot").clicked() {
                let picked = rfd::FileDialog::new().set_file_name("svdag.png").add_filter("PNG", &["png"]).save_file();
                if let Some(p) = picked {
                    self.manual_screenshot = Some(p);
                    self.request_screenshot(&ctx);
                }
            }
        });
        ui.separator();
        ui.small("Mouse: left drag orbits, right/middle drag pans, wheel zooms.\nKeys: WASD fly, Q/E down/up, Tab or Space switch SVO/DAG, 1–6 modes, R reset.");
    }

    fn counters(&mut self, ui: &mut egui::Ui) {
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
        let bpv = |bytes: u64| 8.0 * bytes as f64 / s.voxels.max(1) as f64;
        ui.label(format!("Bits per voxel: SVO {:.2}, DAG {:.2}", bpv(s.svo.bytes), bpv(s.dag.bytes)));
        ui.separator();
        egui::Grid::new("levels").striped(true).num_columns(4).show(ui, |ui| {
            ui.strong("level");
            ui.strong("SVO nodes");
            ui.strong("DAG nodes");
            ui.strong("ratio");
            ui.end_row();
            for l in &s.levels {
                ui.label(l.level.to_string());
                ui.label(l.svo_nodes.to_string());
                ui.label(l.dag_nodes.to_string());
                ui.label(format!("{:.2}", l.svo_nodes as f64 / l.dag_nodes.max(1) as f64));
                ui.end_row();
            }
        });
        let log = |n: u64| if n > 0 { (n as f64).log10() } else { 0.0 };
        let svo_bars: Vec<egui_plot::Bar> = s
            .levels
            .iter()
            .map(|l| egui_plot::Bar::new(f64::from(l.level) - 0.2, log(l.svo_nodes)).width(0.4))
            .collect();
        let dag_bars: Vec<egui_plot::Bar> = s
            .levels
            .iter()
            .map(|l| egui_plot::Bar::new(f64::from(l.level) + 0.2, log(l.dag_nodes)).width(0.4))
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
            });
        ui.separator();
        let t = &s.timings_ms;
        let hide = self.options.hide_timings;
        let ms = |v: f64| if hide { "—".to_owned() } else { format!("{v:.0}") };
        ui.label(format!(
            "Build (ms): load {}, voxelize {}, SVO {}, reduce {}, encode {}",
            ms(t.load),
            ms(t.voxelize),
            ms(t.build_svo),
            ms(t.reduce),
            ms(t.encode)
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
        let target = pixels as u64 * (4 + 32);
        ui.label(format!(
            "GPU memory: {} (DAG {} + SVO {} + images {})",
            human_bytes(r.dag.bytes() + svo_bytes + target),
            human_bytes(r.dag.bytes()),
            human_bytes(svo_bytes),
            human_bytes(target)
        ));
        ui.label(format!("Showing: {}", self.structure.to_string().to_uppercase()));
    }

    fn viewport(&mut self, ui: &mut egui::Ui) {
        let rect = ui.available_rect_before_wrap();
        let response = ui.allocate_rect(rect, egui::Sense::click_and_drag());
        if response.dragged_by(egui::PointerButton::Primary) {
            let d = response.drag_delta();
            self.camera.orbit(d.x, d.y);
        }
        if response.dragged_by(egui::PointerButton::Secondary) || response.dragged_by(egui::PointerButton::Middle) {
            let d = response.drag_delta();
            self.camera.pan(d.x, d.y);
        }
        if response.hovered() {
            let scroll = ui.input(|i| i.smooth_scroll_delta.y);
            if scroll != 0.0 {
                self.camera.zoom((-scroll * 0.002).exp());
            }
        }
        let Some(r) = &self.resident else {
            ui.painter().rect_filled(rect, 0.0, egui::Color32::from_rgb(26, 31, 41));
            return;
        };
        let ppp = ui.ctx().pixels_per_point();
        let (w, h) = ((rect.width() * ppp).round().max(1.0) as u32, (rect.height() * ppp).round().max(1.0) as u32);
        self.last_size = (w, h);
        let words = match (&self.structure, &r.svo) {
            (StructureKind::Svo, Ok(svo)) => Arc::clone(svo),
            _ => Arc::clone(&r.dag),
        };
        let mut view = View::new(self.camera.camera(), w, h, self.mode);
        view.max_level = (self.lod > 0).then_some(self.lod);
        view.light = self.light();
        view.ao_samples = self.ao_samples;
        let words_key = r.generation * 2 + u64::from(self.structure == StructureKind::Svo);
        ui.painter()
            .add(egui_wgpu::Callback::new_paint_callback(rect, paint::ViewportCallback { words, view, words_key }));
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

impl eframe::App for ViewerApp {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        self.show(ui);
    }
}

/// Opens the viewer window; returns when it closes. Without a display it fails at once with a
/// message pointing at `svdag render`.
pub fn run(options: ViewerOptions) -> anyhow::Result<()> {
    #[cfg(target_os = "linux")]
    if std::env::var_os("DISPLAY").is_none() && std::env::var_os("WAYLAND_DISPLAY").is_none() {
        anyhow::bail!(
            "no display (DISPLAY is not set): the viewer needs a window; use `svdag render` for headless images"
        );
    }
    let mut native = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_title("svdag")
            .with_inner_size([1280.0, 800.0])
            .with_drag_and_drop(true),
        renderer: eframe::Renderer::Wgpu,
        ..Default::default()
    };
    if let egui_wgpu::WgpuSetup::CreateNew(setup) = &mut native.wgpu_options.wgpu_setup {
        setup.device_descriptor = Arc::new(device_descriptor);
    }
    // The app's exit slot, handed out of the creator so it can be read after the window closes.
    let slot: Arc<Mutex<Option<ExitSlot>>> = Arc::new(Mutex::new(None));
    let slot_in = Arc::clone(&slot);
    let scripted = options.screenshot.is_some();
    eframe::run_native(
        "svdag",
        native,
        Box::new(move |cc| {
            let app = ViewerApp::new(&cc.egui_ctx, cc.wgpu_render_state.as_ref(), options);
            *slot_in.lock().expect("exit lock") = Some(Arc::clone(&app.exit));
            Ok(Box::new(app))
        }),
    )
    .map_err(|e| anyhow::anyhow!("cannot open the viewer window: {e}; use `svdag render` for headless images"))?;
    let exit = slot.lock().expect("exit lock").take();
    if scripted {
        match exit.and_then(|e| e.lock().expect("exit lock").take()) {
            Some(Ok(path)) => eprintln!("svdag: screenshot saved to {}", path.display()),
            Some(Err(e)) => anyhow::bail!("{e}"),
            None => anyhow::bail!("the window closed before the screenshot was taken"),
        }
    }
    Ok(())
}
