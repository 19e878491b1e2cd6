//! Screenshots: the Screenshot button's, and the scripted run's (`--screenshot PATH --frames N`:
//! after N frames with the model shown, save the window, report the frame times, close).

use super::ViewerApp;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use svdag_core::Frame;

/// Screenshot state.
#[derive(Default)]
pub(super) struct Screenshots {
    frames_shown: u32,
    requested: bool,
    /// Where the Screenshot button's picture goes, once it arrives.
    pub(super) manual: Option<PathBuf>,
    inbox: Arc<Mutex<Option<Arc<egui::ColorImage>>>>,
    /// When each frame of a scripted run was drawn (for its frame-time report).
    frame_times: Vec<web_time::Instant>,
}

impl ViewerApp {
    /// Prints the median frame interval of a scripted run, the viewport size and the kernel time.
    fn report_frame_times(&self) {
        let mut d: Vec<f64> = self.shots.frame_times.windows(2).map(|w| (w[1] - w[0]).as_secs_f64() * 1e3).collect();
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
            self.settings.structure.to_string().to_uppercase(),
            self.adapter
        );
    }

    /// Asks eframe for a screenshot of the window; it arrives in the inbox.
    pub(super) fn request_screenshot(&self, ctx: &egui::Context) {
        let inbox = Arc::clone(&self.shots.inbox);
        let repaint = ctx.clone();
        let callback = egui::ScreenshotCallback::new(move |image| {
            *inbox.lock().expect("screenshot lock") = Some(image);
            repaint.request_repaint();
        });
        ctx.send_viewport_cmd(egui::ViewportCommand::Screenshot(callback));
    }

    pub(super) fn handle_screenshot(&mut self, ctx: &egui::Context) {
        let image = self.shots.inbox.lock().expect("screenshot lock").take();
        if let Some(image) = image {
            let path = self.shots.manual.take().or_else(|| self.options.screenshot.clone());
            if let Some(path) = path {
                let [w, h] = image.size;
                let frame = Frame {
                    width: w as u32,
                    height: h as u32,
                    rgba: image.pixels.iter().flat_map(|c| c.to_array()).collect(),
                    hits: Vec::new(),
                };
                #[cfg(not(target_arch = "wasm32"))]
                let saved = crate::png::save_png(&frame, &path).map(|_| path.clone()).map_err(|e| format!("{e:#}"));
                #[cfg(target_arch = "wasm32")]
                let saved: Result<std::path::PathBuf, String> = {
                    let _ = frame;
                    Err("the browser has no folder to save a screenshot into".to_owned())
                };
                if let Err(e) = &saved {
                    self.error = Some(e.clone());
                }
                if self.options.screenshot.as_ref() == Some(&path) {
                    self.report_frame_times();
                    *self.exit.lock().expect("exit lock") = Some(saved);
                    ctx.send_viewport_cmd(egui::ViewportCommand::Close);
                }
            }
            self.shots.requested = false;
        }
        // A scripted screenshot: after `frames` frames with the model on screen (or at once on error).
        if self.options.screenshot.is_some() && !self.shots.requested {
            if let Some(e) = &self.error {
                *self.exit.lock().expect("exit lock") = Some(Err(e.clone()));
                ctx.send_viewport_cmd(egui::ViewportCommand::Close);
            } else if self.resident.is_some() && self.job.is_none() {
                self.shots.frames_shown += 1;
                self.shots.frame_times.push(web_time::Instant::now());
                if self.shots.frames_shown >= self.options.frames.max(1) {
                    self.shots.requested = true;
                    self.request_screenshot(ctx);
                }
            }
        }
    }
}
