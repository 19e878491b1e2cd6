//! # svdag-gpu
//!
//! The GPU side of svdag, on wgpu: device set-up ([`Gpu`]), upload of a word buffer bound as one
//! or several storage ranges ([`GpuWords`]), and the traversal kernel that ray-casts an SVO or a
//! DAG — the same kernel for both, since they share the brick encoding — into an image and a
//! per-pixel hit buffer ([`Renderer`]). No window or UI code lives here.
//!
//! All WGSL lives in the workspace's `shaders/` folder: [`kernel_wgsl`] is their concatenation in
//! dependency order. The CPU reference tracer, [`svdag_core::render`], mirrors it file for file and
//! function by function, so GPU and CPU results can be compared pixel for pixel. wgpu's
//! validation and out-of-memory errors come back as [`GpuError`]s, not panics.
#![deny(missing_docs)]
#![deny(unsafe_code)] // One use, with its reason: `kernel::kernel_module`.

mod compositor;
mod context;
mod kernel;
mod readback;
mod timing;
mod words;

pub use compositor::Compositor;
pub use context::{AdapterPreference, Gpu, GpuError, device_descriptor};
pub use kernel::{GpuFrame, RenderTarget, Renderer};
pub use timing::{FrameTiming, GpuTimer, KernelTimes, Timestamps};
/// The wgpu this crate is built on, so that users name the same types.
pub use wgpu;
pub use words::{
    GpuWords, MAX_WORD_BINDINGS, STORAGE_BUFFERS_NEEDED, STORAGE_BUFFERS_NEEDED_UNSPLIT, TDAG_DIRECTORY_CAPACITY,
};

/// `shaders/encoding.wgsl`: decoding of header words, child ranks and bricks.
pub const ENCODING_WGSL: &str = include_str!("../../../shaders/encoding.wgsl");
/// `shaders/params.wgsl`: the uniform parameters.
pub const PARAMS_WGSL: &str = include_str!("../../../shaders/params.wgsl");
/// `shaders/words.wgsl`: the word buffer in one storage binding.
pub const WORDS_WGSL: &str = include_str!("../../../shaders/words.wgsl");
/// `shaders/words_split.wgsl`: the word buffer as up to twelve storage ranges.
pub const WORDS_SPLIT_WGSL: &str = include_str!("../../../shaders/words_split.wgsl");
/// `shaders/symmetry.wgsl`: the 48 symmetries of the cube (TDAG child references).
pub const SYMMETRY_WGSL: &str = include_str!("../../../shaders/symmetry.wgsl");
/// `shaders/tdag.wgsl`: reading the TDAG's compact layout.
pub const TDAG_WGSL: &str = include_str!("../../../shaders/tdag.wgsl");
/// `shaders/tdag_directory.wgsl`: the TDAG variant's uniform copy of the word buffer's
/// directory, read at every descent.
pub const TDAG_DIRECTORY_WGSL: &str = include_str!("../../../shaders/tdag_directory.wgsl");
/// `shaders/tdag_directory_none.wgsl`: the other variants' stand-in (no binding).
pub const TDAG_DIRECTORY_NONE_WGSL: &str = include_str!("../../../shaders/tdag_directory_none.wgsl");
/// `shaders/trace.wgsl`: the traversal.
pub const TRACE_WGSL: &str = include_str!("../../../shaders/trace.wgsl");
/// `shaders/attributes.wgsl`: a hit's colour and normal from the attribute buffer (the attributed variant).
pub const ATTRIBUTES_WGSL: &str = include_str!("../../../shaders/attributes.wgsl");
/// `shaders/attributes_none.wgsl`: grey, face-lit hits (the variant without an attribute buffer).
pub const ATTRIBUTES_NONE_WGSL: &str = include_str!("../../../shaders/attributes_none.wgsl");
/// `shaders/shade.wgsl`: ray generation and shading modes.
pub const SHADE_WGSL: &str = include_str!("../../../shaders/shade.wgsl");
/// `shaders/render.wgsl`: the compute entry point.
pub const RENDER_WGSL: &str = include_str!("../../../shaders/render.wgsl");

/// `shaders/blit.wgsl`: composites an image into a render pass (its own module).
pub const BLIT_WGSL: &str = include_str!("../../../shaders/blit.wgsl");

/// Every WGSL file of the traversal kernel, by name, in the order it concatenates them; `words`
/// stands for `words.wgsl` or `words_split.wgsl`, `attributes` for `attributes.wgsl` or
/// `attributes_none.wgsl`, `tdag_directory` for `tdag_directory.wgsl` (TDAGs) or
/// `tdag_directory_none.wgsl`, whichever variant is built.
pub const SHADERS: &[(&str, &str)] = &[
    ("encoding.wgsl", ENCODING_WGSL),
    ("params.wgsl", PARAMS_WGSL),
    ("words.wgsl", WORDS_WGSL),
    ("symmetry.wgsl", SYMMETRY_WGSL),
    ("tdag.wgsl", TDAG_WGSL),
    ("tdag_directory.wgsl", TDAG_DIRECTORY_WGSL),
    ("trace.wgsl", TRACE_WGSL),
    ("attributes.wgsl", ATTRIBUTES_WGSL),
    ("shade.wgsl", SHADE_WGSL),
    ("render.wgsl", RENDER_WGSL),
];

/// The traversal kernel: every WGSL module concatenated (WGSL has no imports), reading the word
/// buffer through one binding, or through up to [`MAX_WORD_BINDINGS`] when `split`; `symmetric`
/// builds the variant for TDAGs (their compact layout, references carrying symmetries);
/// `attributes` (bit 0 colours, bit 1 normals; 0 for none) the one that binds an attribute buffer
/// holding those and shades hits with them. The variant is the constants `SYMMETRIC` and
/// `ATTRIBUTE_KINDS`, so that each variant carries only the code it runs: on lavapipe the
/// symmetry code made every frame 70 % slower when it was only a uniform, and the normals' code,
/// compiled but not taken, made coloured frames 7 % slower. A structure without attributes runs a
/// kernel without the attribute code or binding.
pub fn kernel_wgsl(split: bool, symmetric: bool, attributes: u32) -> String {
    let variant = format!(
        "// ---- variant ----\nconst SYMMETRIC: u32 = {}u;\nconst ATTRIBUTE_KINDS: u32 = {}u;\nconst TDAG_DIRECTORY_CAPACITY: u32 = {}u;\nconst ATTRIBUTE_DIRECTORY_WORDS: u32 = {}u;\n\n",
        u32::from(symmetric),
        attributes & 3,
        TDAG_DIRECTORY_CAPACITY,
        svdag_core::ATTRIBUTE_DIRECTORY_WORDS
    );
    let modules: String = SHADERS
        .iter()
        .map(|&(name, src)| match (name, split, attributes != 0, symmetric) {
            ("words.wgsl", true, _, _) => ("words_split.wgsl", WORDS_SPLIT_WGSL),
            ("attributes.wgsl", _, false, _) => ("attributes_none.wgsl", ATTRIBUTES_NONE_WGSL),
            ("tdag_directory.wgsl", _, _, false) => ("tdag_directory_none.wgsl", TDAG_DIRECTORY_NONE_WGSL),
            _ => (name, src),
        })
        .map(|(name, src)| format!("// ---- {name} ----\n{src}\n"))
        .collect();
    variant + &modules
}

/// Name of the kernel's entry point.
pub const ENTRY_POINT: &str = "render";

/// The mask of header bits the WGSL reads, which must equal the Rust encoder's.
pub const HEADER_MASK_BITS: u32 = svdag_core::HEADER_MASK_BITS;
