//! The viewer in a browser (issue 13): the same [`ViewerApp`] run by eframe's web runner on the
//! page's canvas, on WebGPU (the traversal is a compute kernel: WebGL2 has none, so without
//! WebGPU the page says so instead of starting).
//!
//! The page (`web/index.html`, written to `target/web/` by `scripts/web.sh build`) gives a canvas
//! with id `svdag-canvas` and an element with id `svdag-status` for messages. For tests the app
//! keeps two signals up to date after every frame that shows a model: `document.title` begins
//! with `svdag ready` and names the structure shown (`svdag ready: dag`), and the element with id
//! `svdag-stats` holds the model's statistics in the `svdag stats --json` schema. While a model
//! builds (in the build worker, [`crate::web_worker`]), the element with id `svdag-progress` holds
//! what the progress bar shows, as JSON (`stage`, `fraction`: null when not known), from the
//! worker's result until the model is shown `{"stage": "receive", "fraction": null}` (the page
//! checks the result and uploads it), and is empty otherwise; the element with id `svdag-progress-log` keeps every such text shown since the page
//! opened, a line each. With `#bench` in the address, the page then traces [`BENCH_FRAMES`] frames back to
//! back and writes their median interval, as JSON (`median_ms`, `frames`, `width`, `height`),
//! into an element with id `svdag-frame-ms`. `?depth=N` in the address opens the model at depth
//! `N` (one of the depth control's) instead of 8.

use crate::viewer::{ViewerApp, ViewerOptions, device_descriptor};
use eframe::egui_wgpu;
use std::sync::Arc;
use wasm_bindgen::JsCast;

/// Frames timed by the `#bench` mode (the first few, which compile kernels, are left out).
pub const BENCH_FRAMES: usize = 60;

/// Starts the viewer on the page's canvas; errors go to the page's status line.
pub fn start() {
    wasm_bindgen_futures::spawn_local(async {
        let Some(document) = web_sys::window().and_then(|w| w.document()) else { return };
        let status = |text: &str| {
            if let Some(el) = document.get_element_by_id("svdag-status") {
                el.set_text_content(Some(text));
            }
        };
        let Some(canvas) =
            document.get_element_by_id("svdag-canvas").and_then(|c| c.dyn_into::<web_sys::HtmlCanvasElement>().ok())
        else {
            status("svdag: the page has no canvas with id svdag-canvas");
            return;
        };
        let mut options = eframe::WebOptions::default();
        if let egui_wgpu::WgpuSetup::CreateNew(setup) = &mut options.wgpu_options.wgpu_setup {
            // WebGPU only: the kernel needs compute shaders.
            setup.instance_descriptor.backends = eframe::wgpu::Backends::BROWSER_WEBGPU;
            setup.device_descriptor = Arc::new(device_descriptor);
        }
        let started =
            eframe::WebRunner::new().start(canvas, options, Box::new(|cc| Ok(Box::new(WebApp::new(cc))))).await;
        match started {
            Ok(()) => status(""),
            Err(e) => status(&format!(
                "This viewer needs WebGPU, which this browser does not offer here (WebGL2 has no compute \
                 shaders, which the ray traversal is): {}",
                e.as_string().unwrap_or_else(|| format!("{e:?}"))
            )),
        }
    });
}

/// The viewer and the page's signals.
struct WebApp {
    viewer: ViewerApp,
    /// The model generation and structure the signals were last set for.
    signalled: Option<(u64, svdag_core::StructureKind)>,
    /// Frames drawn since the current model became resident (the signal waits for one).
    frames_shown: u32,
    /// The `#bench` mode's frame times so far (`None`: not asked for, or done).
    bench: Option<Vec<web_time::Instant>>,
    /// The progress text last written to `#svdag-progress`.
    progress_shown: String,
    /// Every progress text shown so far, a line each (`#svdag-progress-log`).
    progress_log: String,
}

impl WebApp {
    fn new(cc: &eframe::CreationContext<'_>) -> WebApp {
        // The desktop viewer's look, whatever the browser prefers.
        cc.egui_ctx.set_theme(egui::Theme::Dark);
        let location = web_sys::window().map(|w| w.location());
        let query = location.as_ref().and_then(|l| l.search().ok()).unwrap_or_default();
        let hash = location.as_ref().and_then(|l| l.hash().ok()).unwrap_or_default();
        let options = ViewerOptions {
            depth: depth_asked(&query),
            trace_every_frame: hash == "#bench",
            ..ViewerOptions::default()
        };
        let viewer = ViewerApp::new(&cc.egui_ctx, cc.wgpu_render_state.as_ref(), options);
        WebApp {
            viewer,
            signalled: None,
            frames_shown: 0,
            bench: (hash == "#bench").then(Vec::new),
            progress_shown: String::new(),
            progress_log: String::new(),
        }
    }

    /// The `#bench` mode: once the model is shown, one frame after another, timed.
    fn bench(&mut self, ctx: &egui::Context) {
        let Some(times) = &mut self.bench else { return };
        if self.signalled.is_none() {
            return;
        }
        times.push(web_time::Instant::now());
        if times.len() < BENCH_FRAMES + 5 {
            ctx.request_repaint();
            return;
        }
        let mut intervals: Vec<f64> = times[5..].windows(2).map(|w| (w[1] - w[0]).as_secs_f64() * 1e3).collect();
        intervals.sort_by(f64::total_cmp);
        let (width, height) = self.viewer.viewport_size();
        let report = format!(
            "{{\"median_ms\": {:.3}, \"frames\": {}, \"width\": {width}, \"height\": {height}}}",
            intervals[intervals.len() / 2],
            intervals.len()
        );
        set_signal("svdag-frame-ms", &report);
        self.bench = None;
    }

    /// Keeps `#svdag-progress` equal to what the progress bar shows.
    fn signal_progress(&mut self) {
        let text = match self.viewer.build_progress() {
            Some((stage, fraction)) => {
                let fraction = fraction.map_or("null".to_owned(), |f| format!("{f:.4}"));
                format!("{{\"stage\": \"{stage}\", \"fraction\": {fraction}}}")
            }
            None => String::new(),
        };
        if text != self.progress_shown {
            set_signal("svdag-progress", &text);
            if !text.is_empty() {
                self.progress_log.push_str(&text);
                self.progress_log.push('\n');
                set_signal("svdag-progress-log", &self.progress_log);
            }
            self.progress_shown = text;
        }
    }

    /// Sets the title and the stats element once a frame with the model has been drawn.
    fn signal(&mut self) {
        let Some(stats) = self.viewer.stats() else {
            self.frames_shown = 0;
            return;
        };
        let now = (self.viewer.generation(), self.viewer.structure());
        if self.signalled.is_some_and(|s| s.0 != now.0) {
            self.frames_shown = 0;
            self.signalled = None;
        }
        self.frames_shown += 1;
        // This update runs before its own frame is painted: the frame with the model is the one
        // before, so the signals go up from the second update on.
        if self.frames_shown < 2 || self.signalled == Some(now) {
            return;
        }
        set_signal("svdag-stats", &stats.to_json());
        if let Some(document) = web_sys::window().and_then(|w| w.document()) {
            document.set_title(&format!("svdag ready: {}", now.1));
        }
        self.signalled = Some(now);
    }
}

impl eframe::App for WebApp {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        self.viewer.show(ui);
        self.signal();
        self.signal_progress();
        self.bench(ui.ctx());
        if self.signalled.is_none() {
            ui.ctx().request_repaint();
        }
    }
}

/// The depth a page address asks for (`?depth=10`), when it is one the viewer offers.
fn depth_asked(query: &str) -> Option<svdag_core::Depth> {
    let value = query.trim_start_matches('?').split('&').find_map(|kv| kv.strip_prefix("depth="))?;
    let depth = value.parse::<u32>().ok().filter(|d| crate::viewer::DEPTH_RANGE.contains(d))?;
    svdag_core::Depth::new(depth).ok()
}

/// Sets the text of the page's element with id `id`, made (hidden) when the page has none.
pub(crate) fn set_signal(id: &str, text: &str) {
    let Some(document) = web_sys::window().and_then(|w| w.document()) else { return };
    let el = document.get_element_by_id(id).or_else(|| {
        let el = document.create_element("pre").ok()?;
        el.set_id(id);
        el.set_attribute("hidden", "").ok()?;
        document.body()?.append_child(&el).ok()?;
        Some(el)
    });
    if let Some(el) = el {
        el.set_text_content(Some(text));
    }
}
