//! Reading buffers back from the GPU.

use crate::context::{Gpu, GpuError};

pub(crate) fn readback(device: &wgpu::Device, size: u64) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("svdag readback"),
        size,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}

pub(crate) fn wait(gpu: &Gpu) -> Result<(), GpuError> {
    gpu.device.poll(wgpu::PollType::wait_indefinitely()).map_err(|e| GpuError::Wgpu(e.to_string()))?;
    Ok(())
}

pub(crate) fn map_read(gpu: &Gpu, buffer: &wgpu::Buffer) -> Result<Vec<u8>, GpuError> {
    let (tx, rx) = std::sync::mpsc::channel();
    buffer.map_async(wgpu::MapMode::Read, .., move |r| {
        let _ = tx.send(r);
    });
    wait(gpu)?;
    rx.recv()
        .map_err(|e| GpuError::Wgpu(e.to_string()))?
        .map_err(|e| GpuError::Wgpu(format!("mapping a read-back buffer failed: {e}")))?;
    let data = buffer.get_mapped_range(..).map_err(|e| GpuError::Wgpu(e.to_string()))?.to_vec();
    buffer.unmap();
    Ok(data)
}
