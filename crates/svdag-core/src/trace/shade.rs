//! Twin of `shaders/shade.wgsl`: ray generation and the shading modes (secondary rays included).

use super::attributes::surface;
use super::params::Params;
use super::trace::trace;
use super::{Hit, INSIDE, ShadeMode, add, dot, normalize, scale, xyz};

/// A primary ray: origin and (unnormalised) direction in grid space.
#[derive(Clone, Copy, Debug)]
pub struct PrimaryRay {
    /// Origin.
    pub o: [f32; 3],
    /// Direction.
    pub d: [f32; 3],
}

/// The primary ray through the centre of pixel `(x, y)` (row 0 at the top).
pub fn primary_ray(p: &Params, x: u32, y: u32) -> PrimaryRay {
    let fx = x as f32 + 0.5;
    let fy = y as f32 + 0.5;
    if p.ortho == 1 {
        let o = add(add(xyz(p.eye), scale(xyz(p.right), fx)), scale(xyz(p.up), fy));
        return PrimaryRay { o, d: xyz(p.forward) };
    }
    let u = 2.0 * fx / p.size[0] as f32 - 1.0;
    let v = 1.0 - 2.0 * fy / p.size[1] as f32;
    let d = add(add(xyz(p.forward), scale(xyz(p.right), u)), scale(xyz(p.up), v));
    PrimaryRay { o: xyz(p.eye), d }
}

/// The outward normal of the face a ray entered (`axis`), against the ray direction `d`.
pub fn face_normal(axis: u32, d: [f32; 3]) -> [f32; 3] {
    if axis == INSIDE {
        return scale(normalize(d), -1.0);
    }
    let mut n = [0.0; 3];
    n[axis as usize] = if d[axis as usize] > 0.0 { -1.0 } else { 1.0 };
    n
}

/// The PCG hash (O'Neill), for the sample pattern.
pub fn pcg(v: u32) -> u32 {
    let state = v.wrapping_mul(747_796_405).wrapping_add(2_891_336_453);
    let word = ((state >> ((state >> 28) + 4)) ^ state).wrapping_mul(277_803_737);
    (word >> 22) ^ word
}

/// A uniform number in `[0, 1)` from a hash.
pub fn unit_float(h: u32) -> f32 {
    (h >> 8) as f32 * (1.0 / 16_777_216.0)
}

/// Cosine-weighted direction `i` of pixel `(x, y)` in the hemisphere around the axis normal `n`.
pub fn ao_direction(n: [f32; 3], x: u32, y: u32, i: u32, seed: u32) -> [f32; 3] {
    let h1 = pcg(x ^ pcg(y ^ pcg(i ^ pcg(seed))));
    let h2 = pcg(h1);
    let phi = std::f32::consts::TAU * unit_float(h1);
    let r2 = unit_float(h2);
    let sr = r2.sqrt();
    let (lx, ly, lz) = (phi.cos() * sr, phi.sin() * sr, (1.0 - r2).sqrt());
    // An orthonormal frame around an axis-aligned normal.
    let (t, b) = if n[0] != 0.0 {
        ([0.0, 1.0, 0.0], [0.0, 0.0, 1.0])
    } else if n[1] != 0.0 {
        ([0.0, 0.0, 1.0], [1.0, 0.0, 0.0])
    } else {
        ([1.0, 0.0, 0.0], [0.0, 1.0, 0.0])
    };
    add(add(scale(t, lx), scale(b, ly)), scale(n, lz))
}

/// Colour ramp for the step heat map: blue → green → yellow → red.
pub fn heat(x: f32) -> [f32; 3] {
    let t = x.clamp(0.0, 1.0);
    [(1.5 * t - 0.25).clamp(0.0, 1.0), (1.5 - (3.0 * t - 1.5).abs()).clamp(0.0, 1.0), (1.0 - 2.0 * t).clamp(0.0, 1.0)]
}

/// The background colour.
pub const BACKGROUND: [f32; 3] = [0.10, 0.12, 0.16];
/// Grey of voxel surfaces.
pub const ALBEDO: f32 = 0.85;
/// How far secondary rays start off the surface, in voxels.
pub const SURFACE_OFFSET: f32 = 0.05;

/// The colour of pixel `(x, y)` given its primary ray and hit (secondary rays traced here); the
/// shaded modes multiply the light by the hit's albedo and light it along its normal
/// ([`surface`]: the voxel's colour and smooth normal where the attribute buffer has them).
#[allow(clippy::too_many_arguments)] // the WGSL function's parameters and the two buffers
pub fn shade(words: &[u32], attributes: &[u32], p: &Params, x: u32, y: u32, ray: &PrimaryRay, hit: &Hit) -> [f32; 3] {
    let mode = p.mode;
    if !hit.is_hit() {
        if mode == ShadeMode::Steps as u32 {
            return heat(hit.steps as f32 / 128.0);
        }
        return BACKGROUND;
    }
    let n = face_normal(hit.axis, ray.d);
    let light = xyz(p.light);
    let ambient = p.light[3];
    if mode == ShadeMode::Depth as u32 {
        let dist = hit.t * dot(ray.d, ray.d).sqrt() / (1u32 << p.depth) as f32;
        let g = 1.0 - (dist / 2.5).clamp(0.0, 1.0);
        return [g, g, g];
    }
    if mode == ShadeMode::Steps as u32 {
        return heat(hit.steps as f32 / 128.0);
    }
    let look = surface(words, attributes, p, hit, n);
    if mode == ShadeMode::Normals as u32 {
        return add(scale(look.normal, 0.5), [0.5; 3]);
    }
    if mode == ShadeMode::Albedo as u32 {
        return look.albedo;
    }
    // Secondary rays leave from the entered face (the smooth normal may point into the voxel).
    let origin = add(add(ray.o, scale(ray.d, hit.t)), scale(n, SURFACE_OFFSET));
    let mut diffuse = dot(look.normal, light).max(0.0);
    if mode == ShadeMode::Shadows as u32 {
        let s = trace(words, origin, light, f32::MAX, p.depth, p.max_level, p.symmetric);
        if s.is_hit() {
            diffuse = 0.0;
        }
    }
    if mode == ShadeMode::Ao as u32 {
        let mut open = 0u32;
        for i in 0..p.ao_samples {
            let dir = ao_direction(n, x, y, i, p.seed);
            let s = trace(words, origin, dir, p.ao_radius, p.depth, p.max_level, p.symmetric);
            if !s.is_hit() {
                open += 1;
            }
        }
        return scale(look.albedo, open as f32 / p.ao_samples.max(1) as f32);
    }
    scale(look.albedo, ambient + (1.0 - ambient) * diffuse)
}
