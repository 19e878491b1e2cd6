// The entry point: one invocation per pixel; writes the colour to a storage texture and the hit
// (8 words: cell.xyz, level, t bits, axis, steps, 0) to the hits buffer.

@group(0) @binding(13) var<storage, read_write> hits: array<u32>;
@group(0) @binding(14) var out_image: texture_storage_2d<rgba8unorm, write>;

@compute @workgroup_size(8, 8, 1)
fn render(@builtin(global_invocation_id) id: vec3<u32>) {
    if (id.x >= params.size.x || id.y >= params.size.y) { return; }
    let ray = primary_ray(id.x, id.y);
    let hit = trace(ray.o, ray.d, F32_MAX, params.depth, params.max_level, SYMMETRIC);
    let colour = shade(id.x, id.y, ray, hit);
    let base = (id.y * params.size.x + id.x) * 8u;
    hits[base] = hit.cell.x;
    hits[base + 1u] = hit.cell.y;
    hits[base + 2u] = hit.cell.z;
    hits[base + 3u] = hit.level;
    hits[base + 4u] = bitcast<u32>(hit.t);
    hits[base + 5u] = hit.axis;
    hits[base + 6u] = hit.steps;
    hits[base + 7u] = 0u;
    textureStore(out_image, vec2<i32>(i32(id.x), i32(id.y)), vec4<f32>(colour, 1.0));
}
