//! The egui viewer: a model ray-traced from its voxels, SVO and DAG both resident and switched
//! with one key, and counters that show what the DAG saves, level by level.
//!
//! [`ViewerApp::show`] is the whole window given an `egui::Ui` and the wgpu render state, so the
//! same code runs in eframe ([`run`]) and in headless UI tests.

pub mod build;
pub mod camera;
pub mod paint;
mod panels;
mod screenshot;
mod settings;

use build::{BuildJob, Built, Source};
use camera::OrbitCamera;
use eframe::egui_wgpu;
pub use settings::RenderSettings;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use svdag_core::{Depth, ShadeMode, Stats, StructureKind};
/// The device descriptor the viewer asks eframe for (the one of every svdag device).
pub use svdag_gpu::device_descriptor;
use svdag_gpu::{GpuWords, KernelTimes};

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
    /// Trace the viewport at every frame, even when its view has not changed (frame-time
    /// measurements); otherwise a still view is traced once and composited again.
    pub trace_every_frame: bool,
}

/// Where a scripted run leaves its outcome: the screenshot's path, or the error.
pub type ExitSlot = Arc<Mutex<Option<Result<PathBuf, String>>>>;

/// The structures of the current model on the GPU.
struct Resident {
    stats: Stats,
    dag: Arc<GpuWords>,
    /// The SVO, or why it is not resident.
    svo: Result<Arc<GpuWords>, String>,
    /// The TDAG, or why it is not resident.
    tdag: Result<Arc<GpuWords>, String>,
    generation: u64,
    /// Why colours are missing or not shown, when they are.
    colour_notes: Vec<String>,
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
    settings: RenderSettings,
    error: Option<String>,
    gpu_ms: Arc<Mutex<KernelTimes>>,
    shots: screenshot::Screenshots,
    /// Set when a scripted screenshot is done (Ok) or failed (Err): the window closes.
    pub exit: ExitSlot,
    last_size: (u32, u32),
    /// A file the browser's picker read, waiting to be built (the picker answers later).
    picked: Arc<Mutex<Option<Source>>>,
}

impl ViewerApp {
    /// A viewer that starts building what `options` names; `render_state` is eframe's (or a
    /// test harness's) wgpu state.
    pub fn new(ctx: &egui::Context, render_state: Option<&egui_wgpu::RenderState>, options: ViewerOptions) -> Self {
        let source = match &options.path {
            Some(p) => Source::Path(p.clone()),
            None => Source::Default,
        };
        let depth = options.depth.map(|d| d.get()).unwrap_or(crate::default_model::VIEWER_DEPTH);
        let gpu_ms = Arc::new(Mutex::new(KernelTimes::default()));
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
            settings: RenderSettings::default(),
            error,
            gpu_ms,
            shots: screenshot::Screenshots::default(),
            exit: Arc::new(Mutex::new(None)),
            last_size: (0, 0),
            picked: Arc::new(Mutex::new(None)),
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

    /// The structure shown.
    pub fn structure(&self) -> StructureKind {
        self.settings.structure
    }

    /// Cancels the running build, as the Cancel button does.
    pub fn cancel_build(&self) {
        if let Some(job) = &self.job {
            job.cancel();
        }
    }

    /// The running build's stage and completed fraction (`None` for a fraction not known), or
    /// `None` when no build runs: what the progress bar shows.
    pub fn build_progress(&self) -> Option<(&'static str, Option<f32>)> {
        self.job.as_ref().map(BuildJob::progress)
    }

    /// Whether a build is running.
    pub fn is_building(&self) -> bool {
        self.job.is_some()
    }

    /// The statistics of the model shown.
    pub fn stats(&self) -> Option<&Stats> {
        self.resident.as_ref().map(|r| &r.stats)
    }

    /// Whether the model shown has colours on the GPU (for the structure shown).
    pub fn has_colours(&self) -> bool {
        self.shown_words().is_some_and(|w| w.has_colours())
    }

    /// Whether the model shown has smooth normals on the GPU (for the structure shown).
    pub fn has_normals(&self) -> bool {
        self.shown_words().is_some_and(|w| w.has_normals())
    }

    /// Whether hits are lit along their smooth normals (the toggle, key N).
    pub fn normals_on(&self) -> bool {
        self.settings.normals
    }

    /// Whether hits show their colours (the colour/grey toggle, key C).
    pub fn colours_on(&self) -> bool {
        self.settings.colours
    }

    /// Turns colours on or off, as the toggle does.
    pub fn set_colours(&mut self, on: bool) {
        self.settings.colours = on;
    }

    /// The resident words of the structure shown (the DAG when the one chosen is not resident).
    fn shown_words(&self) -> Option<&Arc<GpuWords>> {
        let r = self.resident.as_ref()?;
        Some(match (&self.settings.structure, &r.svo, &r.tdag) {
            (StructureKind::Svo, Ok(svo), _) => svo,
            (StructureKind::Tdag, _, Ok(tdag)) => tdag,
            _ => &r.dag,
        })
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
        let mut colour_notes: Vec<String> = built.colour_note.iter().cloned().collect();
        // A structure goes up with its colours; colours that do not fit leave it grey, with a note.
        let mut upload = |c: &build::Coloured, name: &str| -> Result<Arc<GpuWords>, svdag_gpu::GpuError> {
            let mut words = GpuWords::upload(gpu, &c.words)?;
            if let Some(colours) = &c.colours
                && let Err(e) = words.attach_attributes(gpu, colours)
            {
                colour_notes.push(format!("{name} shown grey: {e}"));
            }
            Ok(Arc::new(words))
        };
        let dag = match upload(&built.dag, "DAG") {
            Ok(w) => w,
            Err(e) => {
                self.error = Some(format!("{e:#}"));
                return;
            }
        };
        let svo = match &built.svo {
            Ok(c) => upload(c, "SVO").map_err(|e| format!("SVO not resident: {e}")),
            Err(why) => Err(format!("SVO not resident: {why}")),
        };
        let tdag = match &built.tdag {
            Ok(c) => upload(c, "TDAG").map_err(|e| format!("TDAG not resident: {e}")),
            Err(why) => Err(format!("TDAG not resident: {why}")),
        };
        if (self.settings.structure == StructureKind::Svo && svo.is_err())
            || (self.settings.structure == StructureKind::Tdag && tdag.is_err())
        {
            self.settings.structure = StructureKind::Dag;
        }
        self.generation += 1;
        let max = built.stats.depth;
        if self.settings.lod > max {
            self.settings.lod = 0;
        }
        self.depth = built.stats.depth;
        self.resident =
            Some(Resident { stats: built.stats, dag, svo, tdag, generation: self.generation, colour_notes });
    }

    /// Switches DAG → SVO → TDAG → DAG (no rebuild: all are resident), skipping a structure that
    /// is not.
    pub fn toggle_structure(&mut self) {
        let svo_ok = self.resident.as_ref().is_some_and(|r| r.svo.is_ok());
        let tdag_ok = self.resident.as_ref().is_some_and(|r| r.tdag.is_ok());
        self.settings.structure = match self.settings.structure {
            StructureKind::Dag if svo_ok => StructureKind::Svo,
            StructureKind::Dag | StructureKind::Svo if tdag_ok => StructureKind::Tdag,
            _ => StructureKind::Dag,
        };
    }

    /// Draws the whole window.
    pub fn show(&mut self, ui: &mut egui::Ui) {
        let ctx = ui.ctx().clone();
        if let Some(result) = self.job.as_ref().and_then(|j| j.poll()) {
            self.job = None;
            match result {
                Ok(built) => self.finish_build(built),
                Err(e) if e.is_cancelled() => self.error = Some("build cancelled".into()),
                Err(e) => self.error = Some(format!("{e:#}")),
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
        if self.job.is_some() || self.options.screenshot.is_some() || self.shots.manual.is_some() {
            ctx.request_repaint();
        }
    }

    /// The viewport's size in pixels at the last frame.
    pub fn viewport_size(&self) -> (u32, u32) {
        self.last_size
    }

    /// The generation of the model shown: it changes with every finished build.
    pub fn generation(&self) -> u64 {
        self.resident.as_ref().map_or(0, |r| r.generation)
    }

    fn handle_input(&mut self, ctx: &egui::Context) {
        // A dropped file: a path on the desktop; in the browser its bytes, read as the picker's
        // are (later, into the same slot).
        let dropped = ctx.input(|i| i.raw.dropped_files.first().cloned());
        if let Some(file) = dropped {
            #[cfg(not(target_arch = "wasm32"))]
            if !file.path().as_os_str().is_empty() {
                self.start_build(ctx, Source::Path(file.path().to_path_buf()));
            }
            #[cfg(target_arch = "wasm32")]
            {
                let (slot, ctx) = (Arc::clone(&self.picked), ctx.clone());
                wasm_bindgen_futures::spawn_local(async move {
                    let name = file.path().display().to_string();
                    let source = match file.bytes_async().await {
                        Ok(bytes) => Source::Bytes { name, bytes: bytes.into() },
                        Err(e) => Source::Unreadable { name, why: e },
                    };
                    *slot.lock().expect("picked lock") = Some(source);
                    ctx.request_repaint();
                });
            }
        }
        let picked = self.picked.lock().expect("picked lock").take();
        if let Some(source) = picked {
            self.start_build(ctx, source);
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
            let speed = 0.5 * self.settings.camera.distance * dt;
            self.settings.camera.fly(f * speed, r * speed, u * speed);
            ctx.request_repaint();
        }
        ctx.input_mut(|i| {
            if i.consume_key(egui::Modifiers::NONE, egui::Key::Tab)
                || i.consume_key(egui::Modifiers::NONE, egui::Key::Space)
            {
                self.toggle_structure();
            }
            if i.consume_key(egui::Modifiers::NONE, egui::Key::R) {
                self.settings.camera = OrbitCamera::default();
            }
            if i.consume_key(egui::Modifiers::NONE, egui::Key::Escape)
                && let Some(job) = &self.job
            {
                job.cancel();
            }
            if i.consume_key(egui::Modifiers::NONE, egui::Key::C) {
                self.settings.colours = !self.settings.colours;
            }
            if i.consume_key(egui::Modifiers::NONE, egui::Key::N) {
                self.settings.normals = !self.settings.normals;
            }
            let digits = [
                egui::Key::Num1,
                egui::Key::Num2,
                egui::Key::Num3,
                egui::Key::Num4,
                egui::Key::Num5,
                egui::Key::Num6,
                egui::Key::Num7,
            ];
            for (key, mode) in digits.into_iter().zip(ShadeMode::ALL) {
                if i.consume_key(egui::Modifiers::NONE, key) {
                    self.settings.mode = mode;
                }
            }
        });
    }

    fn viewport(&mut self, ui: &mut egui::Ui) {
        let rect = ui.available_rect_before_wrap();
        let response = ui.allocate_rect(rect, egui::Sense::click_and_drag());
        if response.dragged_by(egui::PointerButton::Primary) {
            let d = response.drag_delta();
            self.settings.camera.orbit(d.x, d.y);
        }
        if response.dragged_by(egui::PointerButton::Secondary) || response.dragged_by(egui::PointerButton::Middle) {
            let d = response.drag_delta();
            self.settings.camera.pan(d.x, d.y);
        }
        if response.hovered() {
            let scroll = ui.input(|i| i.smooth_scroll_delta.y);
            if scroll != 0.0 {
                self.settings.camera.zoom((-scroll * 0.002).exp());
            }
        }
        let Some(r) = &self.resident else {
            ui.painter().rect_filled(rect, 0.0, egui::Color32::from_rgb(26, 31, 41));
            return;
        };
        let ppp = ui.ctx().pixels_per_point();
        let (w, h) = ((rect.width() * ppp).round().max(1.0) as u32, (rect.height() * ppp).round().max(1.0) as u32);
        if self.last_size != (w, h) {
            // The counters, drawn before the viewport, show the size of the frame before: one more
            // frame brings them up to date (else they could stay a resize behind).
            ui.ctx().request_repaint();
        }
        self.last_size = (w, h);
        let (words, which) = match (&self.settings.structure, &r.svo, &r.tdag) {
            (StructureKind::Svo, Ok(svo), _) => (Arc::clone(svo), 1),
            (StructureKind::Tdag, _, Ok(tdag)) => (Arc::clone(tdag), 2),
            _ => (Arc::clone(&r.dag), 0),
        };
        let view = self.settings.view(w, h, r.stats.depth);
        let words_key = r.generation * 3 + which;
        ui.painter().add(egui_wgpu::Callback::new_paint_callback(
            rect,
            paint::ViewportCallback { words, view, words_key, every_frame: self.options.trace_every_frame },
        ));
    }
}

impl eframe::App for ViewerApp {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        self.show(ui);
    }
}

/// Opens the viewer window; returns when it closes. Without a display it fails at once with a
/// message pointing at `svdag render`.
#[cfg(not(target_arch = "wasm32"))]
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
