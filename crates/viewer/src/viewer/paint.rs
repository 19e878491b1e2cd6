//! The egui side of rendering, and all of it: one paint callback. `prepare` runs svdag-gpu's
//! traversal kernel into an offscreen target the size of the viewport; `paint` only composites
//! that image into egui's render pass. The renderer itself knows nothing of egui.

use eframe::egui_wgpu::{self, CallbackResources, CallbackTrait, ScreenDescriptor};
use eframe::wgpu;
use std::sync::atomic::{AtomicU8, Ordering};
use std::sync::{Arc, Mutex};
use svdag_core::trace::View;
use svdag_gpu::{Compositor, Gpu, GpuWords, RenderTarget, Renderer};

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
}

/// Installs the renderer into the render state (once, at start-up).
pub fn install(render_state: &egui_wgpu::RenderState, timings: Arc<Mutex<KernelTimes>>) -> Result<Gpu, String> {
    let gpu = Gpu {
        adapter: render_state.adapter.clone(),
        device: render_state.device.clone(),
        queue: render_state.queue.clone(),
    };
    let resources = Resources {
        gpu: gpu.clone(),
        renderer: Renderer::new(&gpu).map_err(|e| e.to_string())?,
        compositor: Compositor::new(&gpu.device, render_state.target_format),
        target: None,
        timer: gpu.has_timestamps().then(|| GpuTimer::new(&gpu, timings)),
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
                    res.target = Some(Target { key, render, blit });
                }
                Err(e) => {
                    eprintln!("svdag viewer: {e}");
                    res.target = None;
                    return Vec::new();
                }
            }
        }
        let Some(target) = res.target.as_ref() else { return Vec::new() };
        res.renderer.update(&res.gpu, &target.render, &self.view);
        match res.timer.as_mut() {
            Some(timer) => {
                timer.collect(&res.gpu);
                let slot = timer.free_slot();
                res.renderer.encode(encoder, &target.render, slot.map(|_| (&timer.set, 0)));
                if let Some(i) = slot {
                    timer.record(encoder, i);
                }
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

/// The latest kernel times, in milliseconds.
#[derive(Clone, Debug, Default)]
pub struct KernelTimes {
    recent: std::collections::VecDeque<f64>,
}

impl KernelTimes {
    const KEEP: usize = 31;

    fn push(&mut self, ms: f64) {
        if self.recent.len() == Self::KEEP {
            self.recent.pop_front();
        }
        self.recent.push_back(ms);
    }

    /// The median of the last few frames, once any was read.
    pub fn median(&self) -> Option<f64> {
        let mut v: Vec<f64> = self.recent.iter().copied().collect();
        v.sort_by(f64::total_cmp);
        v.get(v.len() / 2).copied()
    }
}

/// Kernel time per frame from timestamp queries, read back a frame or two later without
/// waiting: a ring of read-back buffers, each free → recorded → mapping → mapped → free.
struct GpuTimer {
    set: wgpu::QuerySet,
    resolve: wgpu::Buffer,
    reads: Vec<(wgpu::Buffer, Arc<AtomicU8>)>,
    period_ns: f64,
    out: Arc<Mutex<KernelTimes>>,
}

const FREE: u8 = 0;
const RECORDED: u8 = 1;
const MAPPING: u8 = 2;
const MAPPED: u8 = 3;

impl GpuTimer {
    fn new(gpu: &Gpu, out: Arc<Mutex<KernelTimes>>) -> GpuTimer {
        let set = gpu.device.create_query_set(&wgpu::QuerySetDescriptor {
            label: Some("viewer timestamps"),
            ty: wgpu::QueryType::Timestamp,
            count: 2,
        });
        let resolve = gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("viewer timestamps"),
            size: 16,
            usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let reads = (0..3)
            .map(|_| {
                let b = gpu.device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("viewer timestamps read"),
                    size: 16,
                    usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                    mapped_at_creation: false,
                });
                (b, Arc::new(AtomicU8::new(FREE)))
            })
            .collect();
        GpuTimer { set, resolve, reads, period_ns: f64::from(gpu.queue.get_timestamp_period()), out }
    }

    fn free_slot(&self) -> Option<usize> {
        self.reads.iter().position(|(_, s)| s.load(Ordering::Acquire) == FREE)
    }

    fn record(&self, encoder: &mut wgpu::CommandEncoder, i: usize) {
        encoder.resolve_query_set(&self.set, 0..2, &self.resolve, 0);
        encoder.copy_buffer_to_buffer(&self.resolve, 0, &self.reads[i].0, 0, 16);
        self.reads[i].1.store(RECORDED, Ordering::Release);
    }

    /// Maps what earlier frames recorded (submitted by now) and reads what is mapped.
    fn collect(&mut self, gpu: &Gpu) {
        for (buffer, state) in &self.reads {
            if state.load(Ordering::Acquire) == RECORDED {
                state.store(MAPPING, Ordering::Release);
                let s = Arc::clone(state);
                buffer.map_async(wgpu::MapMode::Read, .., move |r| {
                    s.store(if r.is_ok() { MAPPED } else { FREE }, Ordering::Release);
                });
            }
        }
        let _ = gpu.device.poll(wgpu::PollType::Poll);
        for (buffer, state) in &self.reads {
            if state.load(Ordering::Acquire) == MAPPED {
                if let Ok(view) = buffer.get_mapped_range(..) {
                    let t0 = u64::from_le_bytes(view[0..8].try_into().expect("8 bytes"));
                    let t1 = u64::from_le_bytes(view[8..16].try_into().expect("8 bytes"));
                    drop(view);
                    if t1 > t0 {
                        self.out.lock().expect("timing lock").push((t1 - t0) as f64 * self.period_ns * 1e-6);
                    }
                }
                buffer.unmap();
                state.store(FREE, Ordering::Release);
            }
        }
    }
}
