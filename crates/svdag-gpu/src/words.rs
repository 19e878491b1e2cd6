//! Upload of word buffers: one storage buffer, bound as one range or, when it exceeds the
//! adapter's binding size, as up to [`MAX_WORD_BINDINGS`] ranges of `2^chunk_shift` words; and of
//! the colour buffer that goes with a structure that has colours, one binding.

use crate::context::{Gpu, GpuError, scoped};
use svdag_core::{AttributeBuffer, Depth, StructureKind, WordBuffer};
use wgpu::util::DeviceExt;

/// Storage bindings the kernel reads the word buffer through (`words0..words11`).
pub const MAX_WORD_BINDINGS: u64 = 12;

/// Storage buffers per shader stage the kernel needs for a word buffer split over
/// [`MAX_WORD_BINDINGS`] bindings (one larger than the adapter's binding size): the word
/// bindings, the hits buffer and the colour buffer.
pub const STORAGE_BUFFERS_NEEDED: u32 = MAX_WORD_BINDINGS as u32 + 2;

/// Words of a TDAG's directory (its level descriptors, `tdag_level(B)` words for `B` interior
/// levels) that the kernel's uniform copy holds: the directory of the deepest grid,
/// [`Depth::MAX`]; 16 bytes a word on the GPU (14 KiB, within WebGPU's 64 KiB uniform binding).
pub const TDAG_DIRECTORY_CAPACITY: u32 =
    svdag_core::TDAG_DIRECTORY_WORDS + svdag_core::TDAG_LEVEL_WORDS * (Depth::MAX - 2);

/// Storage buffers per shader stage the kernel needs for a word buffer in one binding: the
/// words, the hits buffer and the colour buffer (WebGPU guarantees 8).
pub const STORAGE_BUFFERS_NEEDED_UNSPLIT: u32 = 3;

/// A word buffer on the GPU, bound as up to [`MAX_WORD_BINDINGS`] ranges of `2^chunk_shift`
/// words each, and the colour buffer of its voxels when it has one ([`GpuWords::attach_attributes`]).
pub struct GpuWords {
    pub(crate) buffer: wgpu::Buffer,
    /// A TDAG's directory as a uniform buffer (`shaders/tdag_directory.wgsl`); `None` for the
    /// SVO and the DAG.
    pub(crate) directory: Option<wgpu::Buffer>,
    pub(crate) attributes: Option<wgpu::Buffer>,
    /// The attached attribute buffer's directory as a uniform buffer
    /// ([`AttributeBuffer::directory`]); present with `attributes`.
    pub(crate) attribute_directory: Option<wgpu::Buffer>,
    /// What the attached buffer holds: colours (bit 0), normals (bit 1), as `Params::attributes`.
    pub(crate) attribute_kinds: u32,
    pub(crate) ranges: Vec<(u64, u64)>,
    pub(crate) chunk_shift: u32,
    pub(crate) depth: Depth,
    pub(crate) kind: StructureKind,
    words: u64,
}

impl GpuWords {
    /// Uploads `words`, splitting it into ranges of at most the device's storage-binding size.
    pub fn upload(gpu: &Gpu, words: &WordBuffer) -> Result<GpuWords, GpuError> {
        Self::upload_with_binding_limit(gpu, words, gpu.device.limits().max_storage_buffer_binding_size)
    }

    /// Uploads with a binding-size limit of `binding_limit` bytes (at most the device's): tests
    /// use a tiny one to exercise the split.
    pub fn upload_with_binding_limit(gpu: &Gpu, words: &WordBuffer, binding_limit: u64) -> Result<GpuWords, GpuError> {
        let limits = gpu.device.limits();
        let adapter = gpu.adapter_name();
        let bytes = words.bytes().max(8);
        if bytes > limits.max_buffer_size {
            return Err(GpuError::TooLarge {
                adapter,
                needed: bytes,
                limit: limits.max_buffer_size,
                why: "maximum buffer size".into(),
            });
        }
        // Ranges are a power of two of words, aligned for binding offsets.
        let limit = binding_limit.min(limits.max_storage_buffer_binding_size);
        let align = u64::from(limits.min_storage_buffer_offset_alignment).max(4);
        let mut chunk_words: u64 = 1 << 31;
        while chunk_words * 4 > limit && chunk_words * 4 > align {
            chunk_words >>= 1;
        }
        let total_words = bytes / 4;
        let count = total_words.div_ceil(chunk_words);
        if count > MAX_WORD_BINDINGS || chunk_words * 4 > limit {
            return Err(GpuError::TooLarge {
                adapter,
                needed: bytes,
                limit: MAX_WORD_BINDINGS * (chunk_words * 4).min(limit),
                why: format!("{MAX_WORD_BINDINGS} storage bindings of at most {limit} bytes each"),
            });
        }
        // The words go up as they are (no byte copy of a buffer that may be GBs) on little-endian
        // hosts; a buffer of fewer than two words is padded to the 8 bytes a binding needs.
        let padded: Vec<u8>;
        let contents: &[u8] = if cfg!(target_endian = "little") && words.bytes() == bytes {
            bytemuck::cast_slice(words.words())
        } else {
            let mut c: Vec<u8> = words.words().iter().flat_map(|w| w.to_le_bytes()).collect();
            c.resize(bytes as usize, 0);
            padded = c;
            &padded
        };
        let buffer = scoped(gpu, || {
            gpu.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("svdag words"),
                contents,
                usage: wgpu::BufferUsages::STORAGE,
            })
        })?;
        let directory = match words.kind() {
            StructureKind::Tdag => Some(upload_uniform(gpu, "svdag TDAG directory", &directory_bytes(words))?),
            _ => None,
        };
        let ranges = (0..count)
            .map(|k| {
                let offset = k * chunk_words * 4;
                (offset, (chunk_words * 4).min(bytes - offset))
            })
            .collect();
        Ok(GpuWords {
            buffer,
            directory,
            attributes: None,
            attribute_directory: None,
            attribute_kinds: 0,
            ranges,
            chunk_shift: chunk_words.trailing_zeros(),
            depth: words.depth(),
            kind: words.kind(),
            words: total_words,
        })
    }

    /// Uploads `colours`, the colour buffer of this structure's voxels, so that frames show them
    /// (where the view asks for colours). [`GpuError::ColoursNotForStructure`] when it was made
    /// for another structure; [`GpuError::TooLarge`] past one storage binding.
    pub fn attach_attributes(&mut self, gpu: &Gpu, colours: &AttributeBuffer) -> Result<(), GpuError> {
        if colours.kind() != self.kind || !colours.is_for_words(self.depth, self.words) {
            return Err(GpuError::ColoursNotForStructure { kind: self.kind });
        }
        let limits = gpu.device.limits();
        let bytes = colours.bytes().max(8);
        let limit = limits.max_storage_buffer_binding_size.min(limits.max_buffer_size);
        if bytes > limit {
            return Err(GpuError::TooLarge {
                adapter: gpu.adapter_name(),
                needed: bytes,
                limit,
                why: "one storage binding for the colours".into(),
            });
        }
        let mut contents: Vec<u8> = bytemuck::cast_slice(colours.words()).to_vec();
        if cfg!(target_endian = "big") {
            contents = colours.words().iter().flat_map(|w| w.to_le_bytes()).collect();
        }
        contents.resize(bytes as usize, 0);
        let buffer = scoped(gpu, || {
            gpu.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("svdag colours"),
                contents: &contents,
                usage: wgpu::BufferUsages::STORAGE,
            })
        })?;
        let directory = uniform_elements(&colours.directory(), svdag_core::ATTRIBUTE_DIRECTORY_WORDS);
        let directory = upload_uniform(gpu, "svdag attribute directory", &directory)?;
        self.attributes = Some(buffer);
        self.attribute_directory = Some(directory);
        self.attribute_kinds = colours.flags(true, true);
        Ok(())
    }

    /// Drops the colour buffer: frames are grey again and the memory is freed.
    pub fn detach_attributes(&mut self) {
        self.attributes = None;
        self.attribute_directory = None;
        self.attribute_kinds = 0;
    }

    /// Whether a colour buffer is attached.
    pub fn has_attributes(&self) -> bool {
        self.attributes.is_some()
    }

    /// Whether the attached buffer holds colours.
    pub fn has_colours(&self) -> bool {
        self.attribute_kinds & 1 != 0
    }

    /// Whether the attached buffer holds normals.
    pub fn has_normals(&self) -> bool {
        self.attribute_kinds & 2 != 0
    }

    /// Bytes of the attached colour buffer on the GPU (0 without one).
    pub fn attribute_bytes(&self) -> u64 {
        self.attributes.as_ref().map_or(0, wgpu::Buffer::size)
    }

    /// The number of storage ranges used.
    pub fn binding_count(&self) -> usize {
        self.ranges.len()
    }

    /// Bytes of the structure on the GPU (the colours apart: [`GpuWords::attribute_bytes`]; a
    /// TDAG's uniform copy of its directory, 16 × [`TDAG_DIRECTORY_CAPACITY`] bytes, apart too).
    pub fn bytes(&self) -> u64 {
        self.words * 4
    }

    /// SVO or DAG.
    pub fn kind(&self) -> StructureKind {
        self.kind
    }

    /// The depth.
    pub fn depth(&self) -> Depth {
        self.depth
    }
}

/// A uniform buffer holding `bytes`.
fn upload_uniform(gpu: &Gpu, label: &str, bytes: &[u8]) -> Result<wgpu::Buffer, GpuError> {
    scoped(gpu, || {
        gpu.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some(label),
            contents: bytes,
            usage: wgpu::BufferUsages::UNIFORM,
        })
    })
}

/// `words` as a WGSL `array<vec4<u32>, capacity>` that holds one word in each element's x (a
/// uniform array's stride is 16 bytes), little-endian, zero past them.
fn uniform_elements(words: &[u32], capacity: u32) -> Vec<u8> {
    debug_assert!(words.len() <= capacity as usize, "within the declared array");
    let mut bytes = vec![0u8; capacity as usize * 16];
    for (i, w) in words.iter().take(capacity as usize).enumerate() {
        bytes[16 * i..16 * i + 4].copy_from_slice(&w.to_le_bytes());
    }
    bytes
}

/// The uniform copy of a TDAG's directory (`shaders/tdag_directory.wgsl`): its first
/// `tdag_level(B)` words (the brick count, the interior levels, the level descriptors),
/// [`TDAG_DIRECTORY_CAPACITY`] elements.
fn directory_bytes(words: &WordBuffer) -> Vec<u8> {
    let len = svdag_core::kernel::tdag_level(words.depth().get().saturating_sub(2)) as usize;
    let len = len.min(words.words().len());
    uniform_elements(&words.words()[..len], TDAG_DIRECTORY_CAPACITY)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn directory_copies_the_descriptors_word_for_word() {
        let mesh =
            svdag_core::Mesh::load(concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/fixtures/models/bunny.obj"))
                .expect("bunny");
        let depth = Depth::new(7).expect("depth");
        let frame = svdag_core::GridFrame::enclosing(&mesh.bounds());
        let voxels = svdag_core::voxelize(&mesh, &frame, depth, &svdag_core::NoProgress).expect("voxelize");
        let dag = svdag_core::Svo::build(&voxels).reduce(svdag_core::Reducer::Hash);
        let words = WordBuffer::from_tdag(&svdag_core::Tdag::from_dag(&dag)).expect("tdag");
        let bytes = directory_bytes(&words);
        assert_eq!(bytes.len(), TDAG_DIRECTORY_CAPACITY as usize * 16);
        let len = svdag_core::kernel::tdag_level(5) as usize;
        for i in 0..TDAG_DIRECTORY_CAPACITY as usize {
            let x = u32::from_le_bytes(bytes[16 * i..16 * i + 4].try_into().expect("four bytes"));
            assert_eq!(x, if i < len { words.words()[i] } else { 0 }, "word {i}");
            assert!(bytes[16 * i + 4..16 * i + 16].iter().all(|&b| b == 0));
        }
    }
}
