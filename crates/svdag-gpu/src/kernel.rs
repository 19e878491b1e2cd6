//! The traversal kernel's pipelines, render targets, dispatch and read-back.

use crate::context::{Gpu, GpuError, scoped};
use crate::readback::{map_read, readback, wait};
use crate::timing::{FrameTiming, GpuTimer, Timestamps};
use crate::words::{GpuWords, MAX_WORD_BINDINGS, STORAGE_BUFFERS_NEEDED, STORAGE_BUFFERS_NEEDED_UNSPLIT};
use std::time::Instant;
use svdag_core::{Depth, Frame, Hit, StructureKind, View};
use wgpu::util::DeviceExt;

/// Binding of the hits buffer (after the word bindings).
const HITS_BINDING: u32 = MAX_WORD_BINDINGS as u32 + 1;
/// Binding of the output image.
const IMAGE_BINDING: u32 = MAX_WORD_BINDINGS as u32 + 2;
/// Binding of the attribute buffer (the attributed variants).
const ATTRIBUTES_BINDING: u32 = MAX_WORD_BINDINGS as u32 + 3;
/// Binding of a TDAG's uniform directory (the symmetric variants).
const DIRECTORY_BINDING: u32 = MAX_WORD_BINDINGS as u32 + 4;
/// Binding of the attribute buffer's uniform directory (the attributed variants).
const ATTRIBUTE_DIRECTORY_BINDING: u32 = MAX_WORD_BINDINGS as u32 + 5;

/// The compute pipelines of the traversal kernel: one binding or split, plain (SVO, DAG) or
/// symmetric (TDAG), without attributes or with colours, normals or both; the plain
/// single-binding one compiled at once, the others the first time a structure needs them.
pub struct Renderer {
    kernels: [std::sync::OnceLock<Kernel>; 16],
}

/// Which kernel a word buffer needs: bound `split` over several ranges, `symmetric` (a TDAG),
/// with an attribute buffer holding `attribute_kinds` (bit 0 colours, bit 1 normals; 0 = none).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Variant {
    split: bool,
    symmetric: bool,
    attribute_kinds: u32,
}

impl Variant {
    fn of(words: &GpuWords) -> Variant {
        Variant {
            split: words.ranges.len() > 1,
            symmetric: words.kind == StructureKind::Tdag,
            attribute_kinds: words.attribute_kinds,
        }
    }

    fn index(self) -> usize {
        usize::from(self.split) * 8 + usize::from(self.symmetric) * 4 + self.attribute_kinds as usize
    }
}

/// One variant of the kernel and the number of word bindings it reads.
struct Kernel {
    pipeline: wgpu::ComputePipeline,
    layout: wgpu::BindGroupLayout,
    word_bindings: u32,
}

/// A rendered frame read back from the GPU.
#[derive(Clone, Debug)]
pub struct GpuFrame {
    /// The image and hits.
    pub frame: Frame,
    /// GPU time of the dispatch in milliseconds, when timestamps are available.
    pub gpu_ms: Option<f64>,
}

const WORKGROUP: u32 = 8;

/// What one structure renders into at one size: the image texture, the hits buffer, the
/// parameters and the bind group that ties them to the word buffer. Reused from frame to frame;
/// only the parameters change ([`Renderer::update`]).
pub struct RenderTarget {
    variant: Variant,
    bind_group: wgpu::BindGroup,
    texture: wgpu::Texture,
    texture_view: wgpu::TextureView,
    hits: wgpu::Buffer,
    uniform: wgpu::Buffer,
    chunk_shift: u32,
    depth: Depth,
    width: u32,
    height: u32,
}

impl RenderTarget {
    /// The image, `rgba8unorm`, usable as a sampled texture.
    pub fn texture_view(&self) -> &wgpu::TextureView {
        &self.texture_view
    }

    /// Width and height in pixels.
    pub fn size(&self) -> (u32, u32) {
        (self.width, self.height)
    }

    /// Bytes of GPU memory the target holds (image, hits, parameters).
    pub fn bytes(&self) -> u64 {
        u64::from(self.width) * u64::from(self.height) * 4 + self.hits.size() + self.uniform.size()
    }
}

impl Renderer {
    /// Compiles the kernel for `gpu`; fails on adapters with fewer than
    /// [`STORAGE_BUFFERS_NEEDED_UNSPLIT`](crate::STORAGE_BUFFERS_NEEDED_UNSPLIT) storage buffers
    /// per shader stage. (Word buffers larger than one binding need
    /// [`STORAGE_BUFFERS_NEEDED`](crate::STORAGE_BUFFERS_NEEDED); rendering one on an adapter
    /// with fewer fails then, naming both limits.)
    pub fn new(gpu: &Gpu) -> Result<Renderer, GpuError> {
        let have = gpu.device.limits().max_storage_buffers_per_shader_stage;
        if have < STORAGE_BUFFERS_NEEDED_UNSPLIT {
            return Err(GpuError::Unsupported {
                adapter: gpu.adapter_name(),
                why: format!(
                    "the kernel needs {STORAGE_BUFFERS_NEEDED_UNSPLIT} storage buffers per shader stage, the adapter has {have}"
                ),
            });
        }
        let grey = Variant { split: false, symmetric: false, attribute_kinds: 0 };
        let plain = scoped(gpu, || Kernel::new(&gpu.device, grey))?;
        let kernels: [std::sync::OnceLock<Kernel>; 16] = Default::default();
        let _ = kernels[grey.index()].set(plain);
        Ok(Renderer { kernels })
    }

    fn kernel(&self, gpu: &Gpu, words: &GpuWords) -> Result<&Kernel, GpuError> {
        let variant = Variant::of(words);
        let have = gpu.device.limits().max_storage_buffers_per_shader_stage;
        if variant.split && have < STORAGE_BUFFERS_NEEDED {
            return Err(GpuError::Unsupported {
                adapter: gpu.adapter_name(),
                why: format!(
                    "this structure ({} bytes) is larger than one storage binding ({} bytes), and reading it \
                     through {MAX_WORD_BINDINGS} bindings needs {STORAGE_BUFFERS_NEEDED} storage buffers per \
                     shader stage; the adapter has {have}",
                    words.bytes(),
                    gpu.device.limits().max_storage_buffer_binding_size
                ),
            });
        }
        let slot = &self.kernels[variant.index()];
        if let Some(k) = slot.get() {
            return Ok(k);
        }
        let k = scoped(gpu, || Kernel::new(&gpu.device, variant))?;
        Ok(slot.get_or_init(|| k))
    }

    /// A target for `words` at the view's size, its parameters set from `view`. Validation and
    /// out-of-memory errors of wgpu come back as [`GpuError`]s.
    pub fn create_target(&self, gpu: &Gpu, words: &GpuWords, view: &View) -> Result<RenderTarget, GpuError> {
        let kernel = self.kernel(gpu, words)?;
        scoped(gpu, || self.create_target_unscoped(gpu, kernel, words, view))?
    }

    fn create_target_unscoped(
        &self,
        gpu: &Gpu,
        kernel: &Kernel,
        words: &GpuWords,
        view: &View,
    ) -> Result<RenderTarget, GpuError> {
        let device = &gpu.device;
        let limits = device.limits();
        let too_large = |why: String| GpuError::ImageTooLarge {
            adapter: gpu.adapter_name(),
            width: view.width,
            height: view.height,
            why,
        };
        if view.width == 0 || view.height == 0 {
            return Err(too_large("an image needs at least one pixel".into()));
        }
        let dim = limits.max_texture_dimension_2d;
        if view.width > dim || view.height > dim {
            return Err(too_large(format!("textures are limited to {dim} pixels a side")));
        }
        let hits_bytes = u64::from(view.width) * u64::from(view.height) * 32;
        if hits_bytes > limits.max_storage_buffer_binding_size {
            return Err(too_large(format!(
                "its hits buffer ({hits_bytes} bytes) exceeds the storage binding limit ({})",
                limits.max_storage_buffer_binding_size
            )));
        }
        let variant = Variant::of(words);
        let params = variant.params(view, words.depth, words.chunk_shift);
        let uniform = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("svdag params"),
            contents: &params.to_bytes(),
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        });
        let hits = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("svdag hits"),
            size: hits_bytes,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("svdag image"),
            size: wgpu::Extent3d { width: view.width, height: view.height, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: wgpu::TextureFormat::Rgba8Unorm,
            usage: wgpu::TextureUsages::STORAGE_BINDING
                | wgpu::TextureUsages::COPY_SRC
                | wgpu::TextureUsages::TEXTURE_BINDING,
            view_formats: &[],
        });
        let texture_view = texture.create_view(&Default::default());
        // Bindings past the last range repeat the first (all of them must be bound).
        let range = |k: usize| {
            let (offset, size) = words.ranges.get(k).copied().unwrap_or(words.ranges[0]);
            wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                buffer: &words.buffer,
                offset,
                size: wgpu::BufferSize::new(size),
            })
        };
        let mut entries = vec![wgpu::BindGroupEntry { binding: 0, resource: uniform.as_entire_binding() }];
        entries.extend(
            (0..kernel.word_bindings as usize)
                .map(|k| wgpu::BindGroupEntry { binding: k as u32 + 1, resource: range(k) }),
        );
        entries.push(wgpu::BindGroupEntry { binding: HITS_BINDING, resource: hits.as_entire_binding() });
        entries.push(wgpu::BindGroupEntry {
            binding: IMAGE_BINDING,
            resource: wgpu::BindingResource::TextureView(&texture_view),
        });
        if let Some(directory) = &words.directory {
            entries.push(wgpu::BindGroupEntry { binding: DIRECTORY_BINDING, resource: directory.as_entire_binding() });
        }
        if let (Some(colours), Some(directory)) = (&words.attributes, &words.attribute_directory) {
            entries.push(wgpu::BindGroupEntry { binding: ATTRIBUTES_BINDING, resource: colours.as_entire_binding() });
            entries.push(wgpu::BindGroupEntry {
                binding: ATTRIBUTE_DIRECTORY_BINDING,
                resource: directory.as_entire_binding(),
            });
        }
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("svdag traversal"),
            layout: &kernel.layout,
            entries: &entries,
        });
        Ok(RenderTarget {
            variant,
            bind_group,
            texture,
            texture_view,
            hits,
            uniform,
            chunk_shift: words.chunk_shift,
            depth: words.depth,
            width: view.width,
            height: view.height,
        })
    }

    /// Sets the target's parameters from `view` (which must have the target's size).
    pub fn update(&self, gpu: &Gpu, target: &RenderTarget, view: &View) {
        debug_assert_eq!((view.width, view.height), target.size());
        let params = target.variant.params(view, target.depth, target.chunk_shift);
        gpu.queue.write_buffer(&target.uniform, 0, &params.to_bytes());
    }

    /// Records the kernel's dispatch for `target` into `encoder`, with a begin/end timestamp
    /// pair at `timestamps.1` when given.
    pub fn encode(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        target: &RenderTarget,
        timestamps: Option<(&wgpu::QuerySet, u32)>,
    ) {
        self.dispatch(encoder, target, timestamps);
    }

    /// Records the dispatch for `target`, timed by `timer` when it has a free slot.
    pub fn encode_timed(&self, encoder: &mut wgpu::CommandEncoder, target: &RenderTarget, timer: &mut GpuTimer) {
        match timer.free_slot() {
            Some(i) => {
                self.dispatch(encoder, target, Some((&timer.set, 0)));
                timer.record(encoder, i);
            }
            None => self.dispatch(encoder, target, None),
        }
    }

    fn dispatch(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        targets: &RenderTarget,
        timestamps: Option<(&wgpu::QuerySet, u32)>,
    ) {
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("svdag traversal"),
            timestamp_writes: timestamps.map(|(set, i)| wgpu::ComputePassTimestampWrites {
                query_set: set,
                beginning_of_pass_write_index: Some(i),
                end_of_pass_write_index: Some(i + 1),
            }),
        });
        let kernel = self.kernels[targets.variant.index()].get().expect("compiled with its target");
        pass.set_pipeline(&kernel.pipeline);
        pass.set_bind_group(0, &targets.bind_group, &[]);
        pass.dispatch_workgroups(targets.width.div_ceil(WORKGROUP), targets.height.div_ceil(WORKGROUP), 1);
    }

    /// Renders one frame and reads back the image and the hits.
    pub fn render(&self, gpu: &Gpu, words: &GpuWords, view: &View) -> Result<GpuFrame, GpuError> {
        let device = &gpu.device;
        let targets = self.create_target(gpu, words, view)?;
        let queries = gpu.has_timestamps().then(|| Timestamps::new(gpu, 1));
        let mut encoder = device.create_command_encoder(&Default::default());
        self.dispatch(&mut encoder, &targets, queries.as_ref().map(|q| (&q.set, 0)));
        if let Some(q) = &queries {
            q.resolve(&mut encoder);
        }
        let row = (view.width * 4).div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let image_read = readback(device, u64::from(row) * u64::from(view.height));
        encoder.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture: &targets.texture,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &image_read,
                layout: wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(row), rows_per_image: None },
            },
            wgpu::Extent3d { width: view.width, height: view.height, depth_or_array_layers: 1 },
        );
        let hits_read = readback(device, targets.hits.size());
        encoder.copy_buffer_to_buffer(&targets.hits, 0, &hits_read, 0, targets.hits.size());
        gpu.queue.submit([encoder.finish()]);
        let image = map_read(gpu, &image_read)?;
        let hit_bytes = map_read(gpu, &hits_read)?;
        let mut rgba = Vec::with_capacity((view.width * view.height * 4) as usize);
        for y in 0..view.height as usize {
            rgba.extend_from_slice(&image[y * row as usize..y * row as usize + view.width as usize * 4]);
        }
        let words32: Vec<u32> =
            hit_bytes.chunks_exact(4).map(|b| u32::from_le_bytes(b.try_into().expect("4"))).collect();
        let hits = words32.chunks_exact(8).map(Hit::from_words).collect();
        let gpu_ms = match &queries {
            Some(q) => Some(q.read(gpu)?[0]),
            None => None,
        };
        Ok(GpuFrame { frame: Frame { width: view.width, height: view.height, rgba, hits }, gpu_ms })
    }

    /// Times `frames` dispatches of the same view (after one warm-up): GPU timestamps where the
    /// adapter has them, else wall time around each submit-and-wait.
    pub fn time_frames(&self, gpu: &Gpu, words: &GpuWords, view: &View, frames: u32) -> Result<FrameTiming, GpuError> {
        let device = &gpu.device;
        let targets = self.create_target(gpu, words, view)?;
        let frames = frames.max(1);
        let mut warm = device.create_command_encoder(&Default::default());
        self.dispatch(&mut warm, &targets, None);
        gpu.queue.submit([warm.finish()]);
        wait(gpu)?;
        let mut times: Vec<f64> = if gpu.has_timestamps() {
            let q = Timestamps::new(gpu, frames);
            let mut encoder = device.create_command_encoder(&Default::default());
            for f in 0..frames {
                self.dispatch(&mut encoder, &targets, Some((&q.set, 2 * f)));
            }
            q.resolve(&mut encoder);
            gpu.queue.submit([encoder.finish()]);
            q.read(gpu)?
        } else {
            let mut t = Vec::new();
            for _ in 0..frames {
                let start = Instant::now();
                let mut encoder = device.create_command_encoder(&Default::default());
                self.dispatch(&mut encoder, &targets, None);
                gpu.queue.submit([encoder.finish()]);
                wait(gpu)?;
                t.push(start.elapsed().as_secs_f64() * 1e3);
            }
            t
        };
        times.sort_by(f64::total_cmp);
        Ok(FrameTiming {
            median_ms: times[times.len() / 2],
            min_ms: times[0],
            frames,
            timestamps: gpu.has_timestamps(),
        })
    }
}

impl Variant {
    /// The kernel parameters of `view` for this variant's buffer.
    fn params(self, view: &View, depth: Depth, chunk_shift: u32) -> svdag_core::Params {
        let mut params = view.params(depth);
        params.chunk_shift = chunk_shift;
        params.symmetric = u32::from(self.symmetric);
        params.attributes = self.attribute_kinds & (u32::from(view.colours) | u32::from(view.normals) << 1);
        params
    }
}

/// The kernel's shader module, compiled without the loop bounds that wgpu would add to it: a
/// counter and a test in every iteration of every loop (so that a driver cannot take an endless
/// loop for unreachable code), which on lavapipe cost 5–9 % of every frame, grey or coloured
/// (BENCHMARKS.md, issue 11). Every other check stays, the buffers' bounds checks among them.
fn kernel_module(device: &wgpu::Device, source: String) -> wgpu::ShaderModule {
    let desc = wgpu::ShaderModuleDescriptor {
        label: Some("svdag traversal"),
        source: wgpu::ShaderSource::Wgsl(source.into()),
    };
    let checks = wgpu::ShaderRuntimeChecks { force_loop_bounding: false, ..wgpu::ShaderRuntimeChecks::checked() };
    // SAFETY: `create_shader_module_trusted` asks, of a shader compiled without loop bounding,
    // that none of its loops be endless (with the other checks on, that is all it asks). The
    // kernel's loops, which the test `the_kernels_loops_are_the_bounded_ones` (tests/wgsl.rs)
    // counts, function by function, so that a new one fails it until its bound is named here:
    // - `trace`'s walk: `steps` grows by one an iteration, and the test at its top, which every
    //   iteration passes through (`continue` included), leaves it once `steps > MAX_STEPS`;
    // - `trace`'s climb (the advance to the next child): an iteration that does not leave goes
    //   one level up, and it leaves at level 0;
    // - the `for` loops of `rank_table_cell`, `voxel_rank` (attributes.wgsl) and `shade`'s
    //   ambient occlusion: a `u32` counter that grows by one an iteration, and nothing else,
    //   against a bound fixed before the loop (at most 2^32 iterations).
    #[allow(unsafe_code)]
    unsafe {
        device.create_shader_module_trusted(desc, checks)
    }
}

impl Kernel {
    fn new(device: &wgpu::Device, variant: Variant) -> Kernel {
        let Variant { split, symmetric, attribute_kinds } = variant;
        let word_bindings = if split { MAX_WORD_BINDINGS as u32 } else { 1 };
        let module = kernel_module(device, crate::kernel_wgsl(split, symmetric, attribute_kinds));
        let storage = |binding, read_only| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Storage { read_only },
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        };
        let mut entries = vec![wgpu::BindGroupLayoutEntry {
            binding: 0,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Uniform,
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        }];
        entries.extend((1..=word_bindings).map(|b| storage(b, true)));
        entries.push(storage(HITS_BINDING, false));
        entries.push(wgpu::BindGroupLayoutEntry {
            binding: IMAGE_BINDING,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty: wgpu::BindingType::StorageTexture {
                access: wgpu::StorageTextureAccess::WriteOnly,
                format: wgpu::TextureFormat::Rgba8Unorm,
                view_dimension: wgpu::TextureViewDimension::D2,
            },
            count: None,
        });
        // The directories: one word a 16-byte element.
        let directory = |binding, words: u32| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Uniform,
                has_dynamic_offset: false,
                min_binding_size: wgpu::BufferSize::new(u64::from(words) * 16),
            },
            count: None,
        };
        if symmetric {
            entries.push(directory(DIRECTORY_BINDING, crate::TDAG_DIRECTORY_CAPACITY));
        }
        if attribute_kinds != 0 {
            entries.push(storage(ATTRIBUTES_BINDING, true));
            entries.push(directory(ATTRIBUTE_DIRECTORY_BINDING, svdag_core::ATTRIBUTE_DIRECTORY_WORDS));
        }
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("svdag traversal"),
            entries: &entries,
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("svdag traversal"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("svdag traversal"),
            layout: Some(&pipeline_layout),
            module: &module,
            entry_point: Some(crate::ENTRY_POINT),
            compilation_options: Default::default(),
            cache: None,
        });
        Kernel { pipeline, layout, word_bindings }
    }
}
