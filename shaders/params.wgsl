// The kernel's parameters, one uniform. Mirrored by svdag_core::trace::Params (a test compares
// the layouts). Grid space: voxel units, the grid spans [0, 2^D]^3.
struct Params {
    // Perspective: the eye; orthographic: the image's top-left corner.
    eye: vec4<f32>,
    // Perspective: the view direction; orthographic: the ray direction.
    forward: vec4<f32>,
    // Perspective: half the image plane's width at distance 1; orthographic: one pixel step right.
    right: vec4<f32>,
    // Perspective: half the image plane's height at distance 1; orthographic: one pixel step down.
    up: vec4<f32>,
    // xyz: direction towards the light (normalised); w: ambient share.
    light: vec4<f32>,
    size: vec2<u32>,
    depth: u32,
    max_level: u32,
    mode: u32,
    ortho: u32,
    // Each word binding holds 2^chunk_shift words of the buffer.
    chunk_shift: u32,
    ao_samples: u32,
    ao_radius: f32,
    seed: u32,
    // 1 when the word buffer is a TDAG (the CPU twin reads it; the kernel has its variant's
    // constant SYMMETRIC instead).
    symmetric: u32,
    // What hits are shaded with from the attribute buffer (the coloured variant's): bit 0 their
    // voxels' colours, bit 1 their smooth normals.
    attributes: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
