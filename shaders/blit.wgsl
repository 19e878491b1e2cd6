// Composites a rendered image into a render pass (the viewer's paint callback): one triangle
// covering the viewport, sampling the image at the pixel's position.

@group(0) @binding(0) var blit_image: texture_2d<f32>;
@group(0) @binding(1) var blit_sampler: sampler;

struct BlitOut {
    @builtin(position) position: vec4<f32>,
    @location(0) uv: vec2<f32>,
}

@vertex
fn blit_vertex(@builtin(vertex_index) i: u32) -> BlitOut {
    // (0,0), (2,0), (0,2) in uv: a triangle that covers the unit square.
    let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    var out: BlitOut;
    out.position = vec4<f32>(uv.x * 2.0 - 1.0, 1.0 - uv.y * 2.0, 0.0, 1.0);
    out.uv = uv;
    return out;
}

@fragment
fn blit_fragment(in: BlitOut) -> @location(0) vec4<f32> {
    return textureSample(blit_image, blit_sampler, in.uv);
}
