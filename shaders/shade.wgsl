// Ray generation and shading, mirrored by svdag_core::trace (primary_ray, face_normal, pcg,
// unit_float, ao_direction, heat, shade).

const MODE_SHADED: u32 = 0u;
const MODE_NORMALS: u32 = 1u;
const MODE_DEPTH: u32 = 2u;
const MODE_STEPS: u32 = 3u;
const MODE_SHADOWS: u32 = 4u;
const MODE_AO: u32 = 5u;
const MODE_ALBEDO: u32 = 6u;
const BACKGROUND: vec3<f32> = vec3<f32>(0.10, 0.12, 0.16);
const ALBEDO: f32 = 0.85;
const SURFACE_OFFSET: f32 = 0.05;
// The largest f32, written exactly (a decimal literal rounds up past it in some WGSL compilers,
// which Tint refuses).
const F32_MAX: f32 = 0x1.fffffep+127f;

// What a hit is shaded with (attributes.wgsl or attributes_none.wgsl): albedo and unit normal.
struct Surface {
    albedo: vec3<f32>,
    normal: vec3<f32>,
}

struct PrimaryRay {
    o: vec3<f32>,
    d: vec3<f32>,
}

fn primary_ray(x: u32, y: u32) -> PrimaryRay {
    let fx = f32(x) + 0.5;
    let fy = f32(y) + 0.5;
    var r: PrimaryRay;
    if (params.ortho == 1u) {
        r.o = params.eye.xyz + params.right.xyz * fx + params.up.xyz * fy;
        r.d = params.forward.xyz;
        return r;
    }
    let u = 2.0 * fx / f32(params.size.x) - 1.0;
    let v = 1.0 - 2.0 * fy / f32(params.size.y);
    r.o = params.eye.xyz;
    r.d = params.forward.xyz + params.right.xyz * u + params.up.xyz * v;
    return r;
}

fn face_normal(axis: u32, d: vec3<f32>) -> vec3<f32> {
    if (axis == INSIDE) { return -normalize(d); }
    var n = vec3<f32>(0.0);
    n[axis] = select(1.0, -1.0, d[axis] > 0.0);
    return n;
}

fn pcg(v: u32) -> u32 {
    let state = v * 747796405u + 2891336453u;
    let word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
    return (word >> 22u) ^ word;
}

fn unit_float(h: u32) -> f32 {
    return f32(h >> 8u) * (1.0 / 16777216.0);
}

fn ao_direction(n: vec3<f32>, x: u32, y: u32, i: u32, seed: u32) -> vec3<f32> {
    let h1 = pcg(x ^ pcg(y ^ pcg(i ^ pcg(seed))));
    let h2 = pcg(h1);
    let phi = 6.2831855 * unit_float(h1);
    let r2 = unit_float(h2);
    let sr = sqrt(r2);
    let lx = cos(phi) * sr;
    let ly = sin(phi) * sr;
    let lz = sqrt(1.0 - r2);
    var t = vec3<f32>(1.0, 0.0, 0.0);
    var b = vec3<f32>(0.0, 1.0, 0.0);
    if (n.x != 0.0) {
        t = vec3<f32>(0.0, 1.0, 0.0);
        b = vec3<f32>(0.0, 0.0, 1.0);
    } else if (n.y != 0.0) {
        t = vec3<f32>(0.0, 0.0, 1.0);
        b = vec3<f32>(1.0, 0.0, 0.0);
    }
    return t * lx + b * ly + n * lz;
}

fn heat(x: f32) -> vec3<f32> {
    let t = clamp(x, 0.0, 1.0);
    return vec3<f32>(clamp(1.5 * t - 0.25, 0.0, 1.0), clamp(1.5 - abs(3.0 * t - 1.5), 0.0, 1.0), clamp(1.0 - 2.0 * t, 0.0, 1.0));
}

fn shade(x: u32, y: u32, ray: PrimaryRay, hit: Hit) -> vec3<f32> {
    let mode = params.mode;
    if (hit.level == MISS) {
        if (mode == MODE_STEPS) { return heat(f32(hit.steps) / 128.0); }
        return BACKGROUND;
    }
    let n = face_normal(hit.axis, ray.d);
    let light = params.light.xyz;
    let ambient = params.light.w;
    if (mode == MODE_DEPTH) {
        let dist = hit.t * sqrt(dot(ray.d, ray.d)) / f32(1u << params.depth);
        let g = 1.0 - clamp(dist / 2.5, 0.0, 1.0);
        return vec3<f32>(g);
    }
    if (mode == MODE_STEPS) { return heat(f32(hit.steps) / 128.0); }
    let look = surface(hit, n);
    if (mode == MODE_NORMALS) { return look.normal * 0.5 + vec3<f32>(0.5); }
    if (mode == MODE_ALBEDO) { return look.albedo; }
    // Secondary rays leave from the entered face (the smooth normal may point into the voxel).
    let origin = ray.o + ray.d * hit.t + n * SURFACE_OFFSET;
    var diffuse = max(dot(look.normal, light), 0.0);
    if (mode == MODE_SHADOWS) {
        let s = trace(origin, light, F32_MAX, params.depth, params.max_level, SYMMETRIC);
        if (s.level != MISS) { diffuse = 0.0; }
    }
    if (mode == MODE_AO) {
        var open = 0u;
        for (var i = 0u; i < params.ao_samples; i = i + 1u) {
            let dir = ao_direction(n, x, y, i, params.seed);
            let s = trace(origin, dir, params.ao_radius, params.depth, params.max_level, SYMMETRIC);
            if (s.level == MISS) { open = open + 1u; }
        }
        return look.albedo * (f32(open) / f32(max(params.ao_samples, 1u)));
    }
    return look.albedo * (ambient + (1.0 - ambient) * diffuse);
}
