//! Lists the adapters wgpu finds and the limits that matter to svdag.
//!
//! `cargo run -p svdag-gpu --example adapters`

fn main() {
    let desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
    let backends = desc.backends;
    let instance = wgpu::Instance::new(desc);
    for a in pollster::block_on(instance.enumerate_adapters(backends)) {
        let info = a.get_info();
        let l = a.limits();
        println!("{} ({:?}, {:?})", info.name, info.backend, info.device_type);
        println!("  max_buffer_size {}", l.max_buffer_size);
        println!("  max_storage_buffer_binding_size {}", l.max_storage_buffer_binding_size);
        println!("  max_storage_buffers_per_shader_stage {}", l.max_storage_buffers_per_shader_stage);
        println!("  timestamps {}", a.features().contains(wgpu::Features::TIMESTAMP_QUERY));
    }
}
