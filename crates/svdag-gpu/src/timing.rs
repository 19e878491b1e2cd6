//! GPU time of kernel dispatches: blocking read-back of a batch ([`Timestamps`]) for benchmarks,
//! and a non-blocking ring ([`GpuTimer`]) for an interactive frame loop.

use crate::context::{Gpu, GpuError};
use crate::readback::{map_read, readback};
use std::sync::atomic::{AtomicU8, Ordering};
use std::sync::{Arc, Mutex};

/// Frame times over repeated dispatches.
#[derive(Clone, Copy, Debug)]
pub struct FrameTiming {
    /// Median milliseconds per frame.
    pub median_ms: f64,
    /// The fastest frame's milliseconds (what a noisy machine's frames approach: noise only adds).
    pub min_ms: f64,
    /// Frames measured.
    pub frames: u32,
    /// Whether GPU timestamps measured them (else wall time around submit + wait).
    pub timestamps: bool,
}

/// Timestamp queries of `frames` dispatches and their read-back.
pub struct Timestamps {
    pub(crate) set: wgpu::QuerySet,
    resolve: wgpu::Buffer,
    read: wgpu::Buffer,
    count: u32,
}

impl Timestamps {
    /// Queries for `frames` begin/end pairs.
    pub fn new(gpu: &Gpu, frames: u32) -> Timestamps {
        let count = 2 * frames;
        let set = gpu.device.create_query_set(&wgpu::QuerySetDescriptor {
            label: Some("svdag timestamps"),
            ty: wgpu::QueryType::Timestamp,
            count,
        });
        let size = u64::from(count) * 8;
        let resolve = gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("svdag timestamps"),
            size,
            usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let read = readback(&gpu.device, size);
        Timestamps { set, resolve, read, count }
    }

    /// The query set, for [`Renderer::encode`](crate::Renderer::encode).
    pub fn query_set(&self) -> &wgpu::QuerySet {
        &self.set
    }

    /// Records the resolve and the copy into the read-back buffer.
    pub fn resolve(&self, encoder: &mut wgpu::CommandEncoder) {
        encoder.resolve_query_set(&self.set, 0..self.count, &self.resolve, 0);
        encoder.copy_buffer_to_buffer(&self.resolve, 0, &self.read, 0, self.resolve.size());
    }

    /// Milliseconds of each begin/end pair (blocks until the GPU is done).
    pub fn read(&self, gpu: &Gpu) -> Result<Vec<f64>, GpuError> {
        let bytes = map_read(gpu, &self.read)?;
        let ticks: Vec<u64> = bytes.chunks_exact(8).map(|b| u64::from_le_bytes(b.try_into().expect("8"))).collect();
        let period = f64::from(gpu.queue.get_timestamp_period());
        Ok(ticks.chunks_exact(2).map(|p| p[1].saturating_sub(p[0]) as f64 * period * 1e-6).collect())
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
/// Record with [`Renderer::encode_timed`](crate::Renderer::encode_timed), then call
/// [`collect`](Self::collect) once a frame.
pub struct GpuTimer {
    pub(crate) set: wgpu::QuerySet,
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
    /// A timer writing into `out`; `None` when the device has no timestamp queries.
    pub fn new(gpu: &Gpu, out: Arc<Mutex<KernelTimes>>) -> Option<GpuTimer> {
        if !gpu.has_timestamps() {
            return None;
        }
        let set = gpu.device.create_query_set(&wgpu::QuerySetDescriptor {
            label: Some("svdag frame timestamps"),
            ty: wgpu::QueryType::Timestamp,
            count: 2,
        });
        let resolve = gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("svdag frame timestamps"),
            size: 16,
            usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let reads = (0..3).map(|_| (readback(&gpu.device, 16), Arc::new(AtomicU8::new(FREE)))).collect();
        Some(GpuTimer { set, resolve, reads, period_ns: f64::from(gpu.queue.get_timestamp_period()), out })
    }

    pub(crate) fn free_slot(&self) -> Option<usize> {
        self.reads.iter().position(|(_, s)| s.load(Ordering::Acquire) == FREE)
    }

    pub(crate) fn record(&self, encoder: &mut wgpu::CommandEncoder, i: usize) {
        encoder.resolve_query_set(&self.set, 0..2, &self.resolve, 0);
        encoder.copy_buffer_to_buffer(&self.resolve, 0, &self.reads[i].0, 0, 16);
        self.reads[i].1.store(RECORDED, Ordering::Release);
    }

    /// Maps what earlier frames recorded (submitted by now) and reads what is mapped.
    pub fn collect(&mut self, gpu: &Gpu) {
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
