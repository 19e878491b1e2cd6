//! What the GPU benches share: the line that names the adapter their figures come from.

use svdag_gpu::Gpu;

/// Prints the adapter and whether it has timestamps, and warns when it is llvmpipe through
/// OpenGL: wgpu takes that road, silently, on a machine without Mesa's Vulkan driver, and its
/// figures are not lavapipe's, which BENCHMARKS.md compares with (`scripts/common.sh` installs
/// `mesa-vulkan-drivers` before the bench scripts run).
pub fn announce_adapter(gpu: &Gpu) {
    let name = gpu.adapter_name();
    println!("adapter: {name}; timestamps: {}", gpu.has_timestamps());
    if name.contains("llvmpipe") && name.ends_with("(Gl)") {
        eprintln!(
            "warning: llvmpipe through OpenGL, not lavapipe (Vulkan): install mesa-vulkan-drivers to measure what BENCHMARKS.md compares with"
        );
    }
}
