//! The CPU reference ray tracer: the WGSL kernel of `shaders/` in Rust, function by function.
//!
//! Every function here has a twin of the same name in `shaders/*.wgsl` that does the same `f32`
//! operations in the same order, on the same words (the [brick encoding](crate::encode)), so GPU
//! and CPU results can be diffed pixel by pixel. Terms:
//! - **grid space**: voxel units, the grid spans `[0, 2^D]³`; cameras given in the unit cube are
//!   scaled by `2^D` ([`Camera`]).
//! - **mirrored space**: the ray's space after flipping every axis along which its direction is
//!   negative (`x → 2^D − x`), so the traversal only ever moves towards +x, +y, +z; `mirror` has
//!   bit `a` set for each flipped axis, and a mirrored child slot `s` is the stored slot `s ^ mirror`.
//! - a **hit** is the first non-empty node at the target level (`D`, or the level-of-detail
//!   limit) that the ray enters, with the entry parameter `t`, the axis of the entered face and
//!   the number of traversal steps.

use crate::{Depth, morton};
use rayon::prelude::*;

/// `Hit::level` of a ray that hits nothing.
pub const MISS: u32 = 0xffff_ffff;
/// `Hit::axis` when the ray starts inside the hit node.
pub const INSIDE: u32 = 3;
/// Traversal iterations after which a ray gives up (a safety net; never reached in practice).
pub const MAX_STEPS: u32 = 65_536;
/// Direction components are clamped to at least this magnitude, so `1/d` stays finite.
pub const MIN_DIR: f32 = 1e-20;
/// Deepest level the fixed-size traversal stack holds.
pub const STACK_DEPTH: usize = 22;

/// What a pixel shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum ShadeMode {
    /// Lambert shading of the face normals under a directional light.
    #[default]
    Shaded = 0,
    /// Face normals as colours.
    Normals = 1,
    /// Distance from the camera, grey.
    Depth = 2,
    /// Traversal steps as a heat map.
    Steps = 3,
    /// Shaded, with a shadow ray to the light from every hit.
    Shadows = 4,
    /// Ambient occlusion from `ao_samples` hemisphere rays.
    Ao = 5,
}

impl ShadeMode {
    /// Every mode, in order.
    pub const ALL: [ShadeMode; 6] =
        [ShadeMode::Shaded, ShadeMode::Normals, ShadeMode::Depth, ShadeMode::Steps, ShadeMode::Shadows, ShadeMode::Ao];

    /// The lower-case name used on the command line.
    pub fn name(self) -> &'static str {
        match self {
            ShadeMode::Shaded => "shaded",
            ShadeMode::Normals => "normals",
            ShadeMode::Depth => "depth",
            ShadeMode::Steps => "steps",
            ShadeMode::Shadows => "shadows",
            ShadeMode::Ao => "ao",
        }
    }

    /// Rays traced per pixel that hits something (1 primary + secondary rays: a shadow ray from
    /// every hit, lit or not, so the count is exact).
    pub fn rays_per_hit(self, ao_samples: u32) -> u32 {
        match self {
            ShadeMode::Shadows => 2,
            ShadeMode::Ao => 1 + ao_samples,
            _ => 1,
        }
    }
}

impl std::str::FromStr for ShadeMode {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        ShadeMode::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| format!("unknown mode {s:?} (expected shaded, normals, depth, steps, shadows or ao)"))
    }
}

/// A coordinate axis with a direction, for orthographic views.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct AxisDir {
    /// 0 = x, 1 = y, 2 = z.
    pub axis: u8,
    /// Whether rays travel towards +axis.
    pub positive: bool,
}

impl std::str::FromStr for AxisDir {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let (sign, axis) = s.split_at(s.len().min(1));
        let positive = match sign {
            "+" => true,
            "-" => false,
            _ => return Err(format!("{s:?}: expected ±x, ±y or ±z")),
        };
        let axis = match axis {
            "x" => 0,
            "y" => 1,
            "z" => 2,
            _ => return Err(format!("{s:?}: expected ±x, ±y or ±z")),
        };
        Ok(AxisDir { axis, positive })
    }
}

/// A camera. Perspective cameras are given in the unit cube (the grid spans `[0, 1]³` whatever
/// the model's units); orthographic ones look along an axis with one pixel per voxel column when
/// the image is `2^D` square.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Camera {
    /// A pinhole camera.
    Perspective {
        /// Eye position, unit cube.
        eye: [f32; 3],
        /// Point looked at, unit cube.
        target: [f32; 3],
        /// Up direction.
        up: [f32; 3],
        /// Vertical field of view in degrees.
        fov_deg: f32,
    },
    /// An axis-aligned orthographic camera covering the grid. For `±z` image column `c` is x and
    /// row `r` is y from the top (`y = 2^D − 1 − r` at one pixel per voxel); for `±x` columns are
    /// z and rows y; for `±y` columns are x and rows z. Rays start one voxel outside the grid.
    Ortho(AxisDir),
}

impl Camera {
    /// The default view of the design brief: `1.8,1.4,2.0` looking at the centre, 45°.
    pub const DEFAULT: Camera =
        Camera::Perspective { eye: [1.8, 1.4, 2.0], target: [0.5, 0.5, 0.5], up: [0.0, 1.0, 0.0], fov_deg: 45.0 };

    /// Parses `eye_x,eye_y,eye_z,target_x,target_y,target_z,up_x,up_y,up_z,fov_deg`.
    pub fn parse_perspective(s: &str) -> Result<Camera, String> {
        let v: Vec<f32> = s
            .split(',')
            .map(|x| x.trim().parse::<f32>().map_err(|_| format!("{x:?} is not a number")))
            .collect::<Result<_, _>>()?;
        if v.len() != 10 {
            return Err(format!("a camera is 10 numbers (eye, target, up, fov), got {}", v.len()));
        }
        if !(v.iter().all(|x| x.is_finite()) && v[9] > 0.0 && v[9] < 180.0) {
            return Err("camera numbers must be finite and the field of view in (0, 180)".into());
        }
        Ok(Camera::Perspective {
            eye: [v[0], v[1], v[2]],
            target: [v[3], v[4], v[5]],
            up: [v[6], v[7], v[8]],
            fov_deg: v[9],
        })
    }
}

/// Everything that fixes an image apart from the structure.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct View {
    /// The camera.
    pub camera: Camera,
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// What the pixels show.
    pub mode: ShadeMode,
    /// Deepest level traversed (level of detail); `None` = the voxels.
    pub max_level: Option<u32>,
    /// Direction towards the light (grid space; normalised when used).
    pub light: [f32; 3],
    /// Ambient light share in the shaded modes.
    pub ambient: f32,
    /// Hemisphere rays per pixel for ambient occlusion.
    pub ao_samples: u32,
    /// Length of ambient-occlusion rays as a fraction of the grid side.
    pub ao_radius: f32,
    /// Seed of the ambient-occlusion sample pattern.
    pub seed: u32,
}

impl View {
    /// A view with default light, shading and sampling.
    pub fn new(camera: Camera, width: u32, height: u32, mode: ShadeMode) -> View {
        View {
            camera,
            width,
            height,
            mode,
            max_level: None,
            light: [0.45, 0.8, 0.4],
            ambient: 0.25,
            ao_samples: 8,
            ao_radius: 0.04,
            seed: 1,
        }
    }

    /// The kernel parameters for a structure of `depth`.
    pub fn params(&self, depth: Depth) -> Params {
        let grid = depth.grid() as f32;
        let (w, h) = (self.width as f32, self.height as f32);
        let (eye, forward, right, up, ortho) = match self.camera {
            Camera::Perspective { eye, target, up, fov_deg } => {
                let eye = scale(eye, grid);
                let f = normalize(sub(scale(target, grid), eye));
                let r = normalize(cross(f, up));
                let u = cross(r, f);
                let half = (fov_deg.to_radians() * 0.5).tan();
                (eye, f, scale(r, half * w / h), scale(u, half), 0)
            }
            Camera::Ortho(AxisDir { axis, positive }) => {
                // Image axes (u to the right, v downwards) and the ray direction.
                let (ua, va) = match axis {
                    0 => (2, 1),
                    1 => (0, 2),
                    _ => (0, 1),
                };
                let mut eye = [0f32; 3];
                let mut right = [0f32; 3];
                let mut down = [0f32; 3];
                let mut dir = [0f32; 3];
                eye[axis as usize] = if positive { -1.0 } else { grid + 1.0 };
                eye[va] = grid;
                right[ua] = grid / w;
                down[va] = -grid / h;
                dir[axis as usize] = if positive { 1.0 } else { -1.0 };
                (eye, dir, right, down, 1)
            }
        };
        let light = normalize(self.light);
        Params {
            eye: [eye[0], eye[1], eye[2], 0.0],
            forward: [forward[0], forward[1], forward[2], 0.0],
            right: [right[0], right[1], right[2], 0.0],
            up: [up[0], up[1], up[2], 0.0],
            light: [light[0], light[1], light[2], self.ambient],
            size: [self.width, self.height],
            depth: depth.get(),
            max_level: self.max_level.unwrap_or(depth.get()).clamp(1, depth.get()),
            mode: self.mode as u32,
            ortho,
            chunk_shift: 31,
            ao_samples: self.ao_samples,
            ao_radius: self.ao_radius * grid,
            seed: self.seed,
            pad: [0; 2],
        }
    }
}

/// The kernel's parameters. Mirrors the WGSL struct `Params` (`shaders/params.wgsl`) field for
/// field; a test compares sizes and offsets with naga's layout.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Params {
    /// Perspective: the eye; orthographic: the image's top-left corner (grid space).
    pub eye: [f32; 4],
    /// Perspective: the view direction; orthographic: the ray direction.
    pub forward: [f32; 4],
    /// Perspective: half the image plane's width at distance 1; orthographic: one pixel step right.
    pub right: [f32; 4],
    /// Perspective: half the image plane's height at distance 1; orthographic: one pixel step down.
    pub up: [f32; 4],
    /// Direction towards the light (xyz, normalised) and the ambient share (w).
    pub light: [f32; 4],
    /// Image width and height.
    pub size: [u32; 2],
    /// Depth `D`.
    pub depth: u32,
    /// Deepest level traversed, `1..=D`.
    pub max_level: u32,
    /// [`ShadeMode`] as a number.
    pub mode: u32,
    /// 1 for an orthographic camera.
    pub ortho: u32,
    /// Each storage binding holds `2^chunk_shift` words of the buffer (set by the uploader).
    pub chunk_shift: u32,
    /// Ambient-occlusion rays per pixel.
    pub ao_samples: u32,
    /// Ambient-occlusion ray length, grid space.
    pub ao_radius: f32,
    /// Sample-pattern seed.
    pub seed: u32,
    /// Padding to a 16-byte multiple.
    pub pad: [u32; 2],
}

impl Params {
    /// The bytes of the uniform buffer (little-endian, the WGSL layout).
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut b = Vec::with_capacity(128);
        for v in [self.eye, self.forward, self.right, self.up, self.light] {
            v.iter().for_each(|x| b.extend_from_slice(&x.to_le_bytes()));
        }
        for x in [self.size[0], self.size[1], self.depth, self.max_level, self.mode, self.ortho, self.chunk_shift] {
            b.extend_from_slice(&x.to_le_bytes());
        }
        b.extend_from_slice(&self.ao_samples.to_le_bytes());
        b.extend_from_slice(&self.ao_radius.to_le_bytes());
        b.extend_from_slice(&self.seed.to_le_bytes());
        b.extend_from_slice(&[0u8; 8]);
        b
    }
}

/// What a ray found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// Corner of the hit node in voxels (unmirrored).
    pub cell: [u32; 3],
    /// Its level, or [`MISS`].
    pub level: u32,
    /// Ray parameter at which the ray enters it.
    pub t: f32,
    /// Axis of the entered face, or [`INSIDE`].
    pub axis: u32,
    /// Traversal iterations.
    pub steps: u32,
}

impl Hit {
    /// Whether the ray hit anything.
    pub fn is_hit(&self) -> bool {
        self.level != MISS
    }

    /// The Morton code of the hit node at its level (the voxel's code at level `D`), or
    /// `u64::MAX` for a miss — the value of the hits file.
    pub fn morton(&self, depth: Depth) -> u64 {
        if !self.is_hit() {
            return u64::MAX;
        }
        let shift = depth.get() - self.level;
        morton::encode(self.cell[0] >> shift, self.cell[1] >> shift, self.cell[2] >> shift)
    }

    /// The 8 words a pixel's hit occupies in the GPU's hits buffer.
    pub fn to_words(&self) -> [u32; 8] {
        [self.cell[0], self.cell[1], self.cell[2], self.level, self.t.to_bits(), self.axis, self.steps, 0]
    }

    /// The hit from its 8 words.
    pub fn from_words(w: &[u32]) -> Hit {
        Hit { cell: [w[0], w[1], w[2]], level: w[3], t: f32::from_bits(w[4]), axis: w[5], steps: w[6] }
    }
}

// ---- vector helpers (plain f32 arithmetic, as WGSL's vec3<f32>) ----

fn sub(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn add(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
fn mul(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [a[0] * b[0], a[1] * b[1], a[2] * b[2]]
}
fn scale(a: [f32; 3], s: f32) -> [f32; 3] {
    [a[0] * s, a[1] * s, a[2] * s]
}
fn dot(a: [f32; 3], b: [f32; 3]) -> f32 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn cross(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}
fn normalize(a: [f32; 3]) -> [f32; 3] {
    let l = dot(a, a).sqrt();
    if l > 0.0 { scale(a, 1.0 / l) } else { a }
}
fn xyz(v: [f32; 4]) -> [f32; 3] {
    [v[0], v[1], v[2]]
}

// ---- encoding.wgsl ----

/// The child mask held in a header word.
pub fn child_mask(header: u32) -> u32 {
    header & crate::encode::HEADER_MASK_BITS
}

/// Whether slot `slot` is present in `mask`.
pub fn has_child(mask: u32, slot: u32) -> bool {
    (mask >> slot) & 1 == 1
}

/// The rank of `slot` among the present children.
pub fn child_rank(mask: u32, slot: u32) -> u32 {
    (mask & ((1 << slot) - 1)).count_ones()
}

/// The 8-bit mask of the level `D − 1` node in slot `upper` of a brick.
pub fn brick_octant_mask(lo: u32, hi: u32, upper: u32) -> u32 {
    let w = if upper >= 4 { hi } else { lo };
    (w >> ((upper & 3) * 8)) & 0xff
}

// ---- trace.wgsl ----

/// A ray in mirrored space.
#[derive(Clone, Copy, Debug)]
pub struct Ray {
    /// Origin, mirrored.
    pub o: [f32; 3],
    /// `1 / max(|d|, MIN_DIR)` per axis.
    pub inv_d: [f32; 3],
    /// Bit `a` set when axis `a` is mirrored.
    pub mirror: u32,
}

/// Mirrors a grid-space ray so that it travels towards +x, +y, +z.
pub fn make_ray(o: [f32; 3], d: [f32; 3], grid: f32) -> Ray {
    let mut oo = o;
    let mut m = 0;
    for a in 0..3 {
        if d[a] < 0.0 {
            oo[a] = grid - o[a];
            m |= 1 << a;
        }
    }
    let inv_d = [0, 1, 2].map(|a| 1.0 / d[a].abs().max(MIN_DIR));
    Ray { o: oo, inv_d, mirror: m }
}

/// Ray parameters at the planes `x = c.x`, `y = c.y`, `z = c.z` (mirrored space).
pub fn plane_t(r: &Ray, c: [u32; 3]) -> [f32; 3] {
    mul(sub(c.map(|x| x as f32), r.o), r.inv_d)
}

/// The offset of mirrored child slot `slot` in units of the child size.
pub fn slot_offset(slot: u32) -> [u32; 3] {
    [slot & 1, (slot >> 1) & 1, (slot >> 2) & 1]
}

/// The mirrored slot of the child of the node at corner `p` (children of size `half`) that the
/// ray is in at parameter `t_in`: above the mid-plane of each axis it has crossed.
pub fn first_child(r: &Ray, p: [u32; 3], half: u32, t_in: f32) -> u32 {
    let tm = plane_t(r, p.map(|x| x + half));
    u32::from(tm[0] <= t_in) | u32::from(tm[1] <= t_in) << 1 | u32::from(tm[2] <= t_in) << 2
}

/// The lowest axis whose bit is set in `step` (a non-empty 3-bit set).
pub fn first_axis(step: u32) -> u32 {
    if step & 1 != 0 {
        0
    } else if step & 2 != 0 {
        1
    } else {
        2
    }
}

/// Whether stored slot `slot` of the node `node` at `level` is present, and the child's value: the
/// child's word index above the bricks, the child's 8-bit voxel mask inside a brick.
pub fn child_of(words: &[u32], level: u32, node: u32, slot: u32, brick_level: u32) -> (bool, u32) {
    if level < brick_level {
        let mask = child_mask(words[node as usize]);
        if !has_child(mask, slot) {
            return (false, 0);
        }
        return (true, words[(node + 1 + child_rank(mask, slot)) as usize]);
    }
    if level == brick_level {
        let m = brick_octant_mask(words[node as usize], words[node as usize + 1], slot);
        return (m != 0, m);
    }
    (has_child(node, slot), 0)
}

/// The first node at level `max_level` (clamped to `1..=depth`) that the ray `o + t d`,
/// `0 <= t <= t_max`, enters: a stack walk over the word buffer, front to back.
pub fn trace(words: &[u32], o: [f32; 3], d: [f32; 3], t_max: f32, depth: u32, max_level: u32) -> Hit {
    let grid_u = 1u32 << depth;
    let grid = grid_u as f32;
    let r = make_ray(o, d, grid);
    let mut hit = Hit { cell: [0; 3], level: MISS, t: 0.0, axis: INSIDE, steps: 0 };
    let t0 = plane_t(&r, [0; 3]);
    let t1 = plane_t(&r, [grid_u; 3]);
    let mut t_in = t0[0].max(t0[1]).max(t0[2]);
    let t_out = t1[0].min(t1[1]).min(t1[2]);
    let mut axis = first_axis(u32::from(t0[0] == t_in) | u32::from(t0[1] == t_in) << 1 | u32::from(t0[2] == t_in) << 2);
    if t_in < 0.0 {
        t_in = 0.0;
        axis = INSIDE;
    }
    if t_in > t_out || t_in > t_max {
        return hit;
    }
    let target = max_level.clamp(1, depth);
    let brick_level = depth - 2;
    let mut stack_node = [0u32; STACK_DEPTH];
    let mut stack_slot = [0u32; STACK_DEPTH];
    let mut level = 0u32;
    let mut node = 0u32;
    let mut p = [0u32; 3];
    let mut size = grid_u;
    let mut slot = first_child(&r, p, size >> 1, t_in);
    let mut steps = 0u32;
    'walk: loop {
        steps += 1;
        if steps > MAX_STEPS || t_in > t_max {
            break;
        }
        let half = size >> 1;
        let c = add_u(p, scale_u(slot_offset(slot), half));
        let (present, child) = child_of(words, level, node, slot ^ r.mirror, brick_level);
        if present {
            if level + 1 == target {
                hit.level = target;
                hit.t = t_in;
                hit.axis = axis;
                hit.cell = [0, 1, 2].map(|a| if r.mirror >> a & 1 == 1 { grid_u - c[a] - half } else { c[a] });
                break;
            }
            stack_node[level as usize] = node;
            stack_slot[level as usize] = slot;
            node = child;
            p = c;
            size = half;
            level += 1;
            slot = first_child(&r, p, size >> 1, t_in);
            continue;
        }
        // Advance to the next child along the ray, leaving finished nodes.
        loop {
            let h = size >> 1;
            let cc = add_u(p, scale_u(slot_offset(slot), h));
            let t1c = plane_t(&r, cc.map(|x| x + h));
            let t_exit = t1c[0].min(t1c[1]).min(t1c[2]);
            let step =
                u32::from(t1c[0] == t_exit) | u32::from(t1c[1] == t_exit) << 1 | u32::from(t1c[2] == t_exit) << 2;
            if slot & step == 0 {
                slot |= step;
                t_in = t_exit;
                axis = first_axis(step);
                break;
            }
            if level == 0 {
                break 'walk;
            }
            level -= 1;
            size <<= 1;
            p = p.map(|x| x & !(size - 1));
            node = stack_node[level as usize];
            slot = stack_slot[level as usize];
        }
    }
    hit.steps = steps;
    hit
}

fn add_u(a: [u32; 3], b: [u32; 3]) -> [u32; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
fn scale_u(a: [u32; 3], s: u32) -> [u32; 3] {
    [a[0] * s, a[1] * s, a[2] * s]
}

// ---- shade.wgsl ----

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

/// The colour of pixel `(x, y)` given its primary ray and hit (secondary rays traced here).
pub fn shade(words: &[u32], p: &Params, x: u32, y: u32, ray: &PrimaryRay, hit: &Hit) -> [f32; 3] {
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
    if mode == ShadeMode::Normals as u32 {
        return add(scale(n, 0.5), [0.5; 3]);
    }
    if mode == ShadeMode::Depth as u32 {
        let dist = hit.t * dot(ray.d, ray.d).sqrt() / (1u32 << p.depth) as f32;
        let g = 1.0 - (dist / 2.5).clamp(0.0, 1.0);
        return [g, g, g];
    }
    if mode == ShadeMode::Steps as u32 {
        return heat(hit.steps as f32 / 128.0);
    }
    let surface = add(add(ray.o, scale(ray.d, hit.t)), scale(n, SURFACE_OFFSET));
    let mut diffuse = dot(n, light).max(0.0);
    if mode == ShadeMode::Shadows as u32 {
        let s = trace(words, surface, light, f32::MAX, p.depth, p.max_level);
        if s.is_hit() {
            diffuse = 0.0;
        }
    }
    if mode == ShadeMode::Ao as u32 {
        let mut open = 0u32;
        for i in 0..p.ao_samples {
            let dir = ao_direction(n, x, y, i, p.seed);
            let s = trace(words, surface, dir, p.ao_radius, p.depth, p.max_level);
            if !s.is_hit() {
                open += 1;
            }
        }
        let g = ALBEDO * (open as f32 / p.ao_samples.max(1) as f32);
        return [g, g, g];
    }
    let g = ALBEDO * (ambient + (1.0 - ambient) * diffuse);
    [g, g, g]
}

/// An image and the hit of every pixel.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    /// Width.
    pub width: u32,
    /// Height.
    pub height: u32,
    /// RGBA8, row-major from the top-left.
    pub rgba: Vec<u8>,
    /// Per pixel, row-major from the top-left.
    pub hits: Vec<Hit>,
}

impl Frame {
    /// The hits file: one little-endian `u64` Morton code per pixel, `u64::MAX` for a miss.
    pub fn hits_file_bytes(&self, depth: Depth) -> Vec<u8> {
        self.hits.iter().flat_map(|h| h.morton(depth).to_le_bytes()).collect()
    }

    /// Rays traced for this frame in `mode` (primary plus secondary).
    pub fn ray_count(&self, mode: ShadeMode, ao_samples: u32) -> u64 {
        let hits = self.hits.iter().filter(|h| h.is_hit()).count() as u64;
        self.hits.len() as u64 + hits * u64::from(mode.rays_per_hit(ao_samples) - 1)
    }
}

/// What an orthographic render along `dir` at one pixel per voxel column must hit: per pixel, the
/// Morton code of the first voxel along the ray, or `u64::MAX` (the hits file of a `2^D` square
/// image with [`Camera::Ortho`]).
pub fn ortho_projection(voxels: &crate::VoxelSet, dir: AxisDir) -> Vec<u64> {
    let g = voxels.depth().grid() as u32;
    let mut best = vec![(u32::MAX, u64::MAX); (g as usize) * (g as usize)];
    for &code in voxels.codes() {
        let c = morton::decode(code);
        let (col, row, along) = match dir.axis {
            0 => (c[2], g - 1 - c[1], c[0]),
            1 => (c[0], g - 1 - c[2], c[1]),
            _ => (c[0], g - 1 - c[1], c[2]),
        };
        let key = if dir.positive { along } else { g - 1 - along };
        let slot = &mut best[(row * g + col) as usize];
        if key < slot.0 {
            *slot = (key, code);
        }
    }
    best.into_iter().map(|b| b.1).collect()
}

/// Quantises a colour as the GPU's `rgba8unorm` store does (round to nearest).
pub fn to_rgba8(c: [f32; 3]) -> [u8; 4] {
    let q = |x: f32| (x.clamp(0.0, 1.0) * 255.0 + 0.5) as u8;
    [q(c[0]), q(c[1]), q(c[2]), 255]
}

/// Renders a frame of the word buffer on the CPU (all cores), exactly as the kernel does.
pub fn render(buffer: &crate::WordBuffer, view: &View) -> Frame {
    let words = buffer.words();
    let params = view.params(buffer.depth());
    let pixels: Vec<(Hit, [u8; 4])> = (0..view.width * view.height)
        .into_par_iter()
        .map(|i| {
            let (x, y) = (i % view.width, i / view.width);
            let ray = primary_ray(&params, x, y);
            let hit = trace(words, ray.o, ray.d, f32::MAX, params.depth, params.max_level);
            (hit, to_rgba8(shade(words, &params, x, y, &ray, &hit)))
        })
        .collect();
    Frame {
        width: view.width,
        height: view.height,
        rgba: pixels.iter().flat_map(|p| p.1).collect(),
        hits: pixels.into_iter().map(|p| p.0).collect(),
    }
}
