//! The egui side of rendering, and all of it: one paint callback. `prepare` runs svdag-gpu's
//! traversal kernel into an offscreen target the size of the viewport; `paint` only composites
//! that image into egui's render pass. The renderer itself knows nothing of egui.
//!
//! A still view is traced once: frames drawn for other reasons (a progress bar, a counter) only
//! composite the image again, unless the callback asks for a trace at every frame (frame-time
//! measurements). In the browser on a software WebGPU a trace takes most of a second, which would
//! otherwise be spent again at every frame of a build's progress bar.

use eframe::egui_wgpu::{self, CallbackResources, CallbackTrait, ScreenDescriptor};
use eframe::wgpu;
use std::sync::{Arc, Mutex};
use svdag_core::View;
use svdag_gpu::{Compositor, Gpu, GpuTimer, GpuWords, KernelTimes, RenderTarget, Renderer};

/// GPU-side state kept in egui-wgpu's callback resources.
pub struct Resources {
    gpu: Gpu,
    renderer: Renderer,
    compositor: Compositor,
    target: Option<Target>,
    timer: Option<GpuTimer>,
}

struct Target {
    key: u64,
    render: RenderTarget,
    blit: wgpu::BindGroup,
    /// The view the image holds (`None`: not traced yet).
    traced: Option<View>,
}

/// Installs the renderer into the render state (once, at start-up).
pub fn install(render_state: &egui_wgpu::RenderState, timings: Arc<Mutex<KernelTimes>>) -> Result<Gpu, String> {
    let gpu = Gpu::from_parts(render_state.adapter.clone(), render_state.device.clone(), render_state.queue.clone());
    let resources = Resources {
        gpu: gpu.clone(),
        renderer: Renderer::new(&gpu).map_err(|e| e.to_string())?,
        compositor: Compositor::new(&gpu.device, render_state.target_format),
        target: None,
        timer: GpuTimer::new(&gpu, timings),
    };
    render_state.renderer.write().callback_resources.insert(resources);
    Ok(gpu)
}

/// One frame of the viewport: which words, which view, and a key that changes whenever the
/// structure or the image size does (so the target is rebuilt only then).
pub struct ViewportCallback {
    /// The structure shown.
    pub words: Arc<GpuWords>,
    /// Camera, size and mode.
    pub view: View,
    /// Identifies `words` (build generation and structure).
    pub words_key: u64,
    /// Trace even when the image already shows this view.
    pub every_frame: bool,
}

impl ViewportCallback {
    fn key(&self) -> u64 {
        self.words_key ^ (u64::from(self.view.width) << 40) ^ (u64::from(self.view.height) << 20)
    }
}

impl CallbackTrait for ViewportCallback {
    fn prepare(
        &self,
        _device: &wgpu::Device,
        _queue: &wgpu::Queue,
        _screen: &ScreenDescriptor,
        encoder: &mut wgpu::CommandEncoder,
        resources: &mut CallbackResources,
    ) -> Vec<wgpu::CommandBuffer> {
        let Some(res) = resources.get_mut::<Resources>() else { return Vec::new() };
        let key = self.key();
        if res.target.as_ref().is_none_or(|t| t.key != key) {
            match res.renderer.create_target(&res.gpu, &self.words, &self.view) {
                Ok(render) => {
                    let blit = res.compositor.bind(&res.gpu.device, &render);
                    res.target = Some(Target { key, render, blit, traced: None });
                }
                Err(e) => {
                    eprintln!("svdag viewer: {e}");
                    res.target = None;
                    return Vec::new();
                }
            }
        }
        let Some(target) = res.target.as_mut() else { return Vec::new() };
        if !self.every_frame && target.traced == Some(self.view) {
            return Vec::new();
        }
        target.traced = Some(self.view);
        res.renderer.update(&res.gpu, &target.render, &self.view);
        match res.timer.as_mut() {
            Some(timer) => {
                timer.collect(&res.gpu);
                res.renderer.encode_timed(encoder, &target.render, timer);
            }
            None => res.renderer.encode(encoder, &target.render, None),
        }
        Vec::new()
    }

    fn paint(
        &self,
        _info: egui::PaintCallbackInfo,
        pass: &mut wgpu::RenderPass<'static>,
        resources: &CallbackResources,
    ) {
        let Some(res) = resources.get::<Resources>() else { return };
        if let Some(target) = &res.target {
            res.compositor.draw(pass, &target.blit);
        }
    }
}
