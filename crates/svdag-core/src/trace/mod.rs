//! The CPU reference ray tracer: the WGSL kernel of `shaders/` in Rust, file for file and function
//! by function.
//!
//! | Rust (this folder) | WGSL (`shaders/`) |
//! |---|---|
//! | `attributes.rs` | `attributes.wgsl` |
//! | `encoding.rs` | `encoding.wgsl` |
//! | `params.rs` | `params.wgsl` |
//! | `words.rs` | `words.wgsl` / `words_split.wgsl` |
//! | `symmetry.rs` | `symmetry.wgsl` |
//! | `tdag.rs` | `tdag.wgsl`, `tdag_directory.wgsl` / `tdag_directory_none.wgsl` |
//! | `trace.rs` | `trace.wgsl` |
//! | `shade.rs` | `shade.wgsl` |
//! | `render.rs` | `render.wgsl` (and the CPU driver, [`render`]) |
//!
//! Every kernel function has a twin of the same name that does the same `f32` operations in the
//! same order, on the same words (the brick encoding), so GPU and CPU results can be diffed pixel
//! by pixel. The twins are private to the crate; [`render`] and the types of this module are the
//! public face. Terms:
//! - **grid space**: voxel units, the grid spans `[0, 2^D]³`; cameras given in the unit cube are
//!   scaled by `2^D` ([`Camera`]).
//! - **mirrored space**: the ray's space after flipping every axis along which its direction is
//!   negative (`x → 2^D − x`), so the traversal only ever moves towards +x, +y, +z; `mirror` has
//!   bit `a` set for each flipped axis, and a mirrored child slot `s` is the stored slot `s ^ mirror`.
//! - a **hit** is the first non-empty node at the target level (`D`, or the level-of-detail
//!   limit) that the ray enters, with the entry parameter `t`, the axis of the entered face and
//!   the number of traversal steps.

// The files mirror shaders/ one for one, so `trace/trace.rs` is the twin of `trace.wgsl`.
#![allow(clippy::module_inception)]

mod attributes;
mod encoding;
mod params;
mod render;
mod shade;
mod symmetry;
mod tdag;
mod trace;
mod words;

pub use params::Params;
pub use render::{Frame, ortho_projection, render, render_coloured};

use crate::{Depth, Level, ParseError, morton};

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
    /// Lambert shading under a directional light (of the voxels' smooth normals where the
    /// structure has them, else of the entered faces').
    #[default]
    Shaded = 0,
    /// Normals as colours (the voxels' smooth normals where the structure has them, else the
    /// entered faces').
    Normals = 1,
    /// Distance from the camera, grey.
    Depth = 2,
    /// Traversal steps as a heat map.
    Steps = 3,
    /// Shaded, with a shadow ray to the light from every hit.
    Shadows = 4,
    /// Ambient occlusion from `ao_samples` hemisphere rays.
    Ao = 5,
    /// The surface's colour, unlit (grey without colours).
    Albedo = 6,
}

impl ShadeMode {
    /// Every mode, in order.
    pub const ALL: [ShadeMode; 7] = [
        ShadeMode::Shaded,
        ShadeMode::Normals,
        ShadeMode::Depth,
        ShadeMode::Steps,
        ShadeMode::Shadows,
        ShadeMode::Ao,
        ShadeMode::Albedo,
    ];

    /// The lower-case name used on the command line.
    pub fn name(self) -> &'static str {
        match self {
            ShadeMode::Shaded => "shaded",
            ShadeMode::Normals => "normals",
            ShadeMode::Depth => "depth",
            ShadeMode::Steps => "steps",
            ShadeMode::Shadows => "shadows",
            ShadeMode::Ao => "ao",
            ShadeMode::Albedo => "albedo",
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
    type Err = ParseError;
    fn from_str(s: &str) -> Result<Self, ParseError> {
        ShadeMode::ALL.into_iter().find(|m| m.name() == s).ok_or_else(|| ParseError::UnknownName {
            what: "mode",
            found: s.into(),
            expected: "shaded, normals, depth, steps, shadows, ao or albedo",
        })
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
    type Err = ParseError;
    fn from_str(s: &str) -> Result<Self, ParseError> {
        let bad = || ParseError::UnknownName { what: "axis", found: s.into(), expected: "+x, -x, +y, -y, +z or -z" };
        let (positive, axis) = match s.as_bytes() {
            [b'+', a] => (true, *a),
            [b'-', a] => (false, *a),
            _ => return Err(bad()),
        };
        let axis = match axis {
            b'x' => 0,
            b'y' => 1,
            b'z' => 2,
            _ => return Err(bad()),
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
    pub fn parse_perspective(s: &str) -> Result<Camera, ParseError> {
        let v: Vec<f32> = s
            .split(',')
            .map(|x| x.trim().parse::<f32>().map_err(|_| ParseError::CameraNumber(x.into())))
            .collect::<Result<_, _>>()?;
        if v.len() != 10 {
            return Err(ParseError::CameraArity(v.len()));
        }
        if !(v.iter().all(|x| x.is_finite()) && v[9] > 0.0 && v[9] < 180.0) {
            return Err(ParseError::CameraRange);
        }
        let camera = Camera::Perspective {
            eye: [v[0], v[1], v[2]],
            target: [v[3], v[4], v[5]],
            up: [v[6], v[7], v[8]],
            fov_deg: v[9],
        };
        if camera.is_degenerate() {
            return Err(ParseError::CameraDegenerate);
        }
        Ok(camera)
    }

    /// Whether a perspective camera has no view direction (eye at the target) or an up vector that
    /// is zero or parallel to it: its image would be undefined.
    pub fn is_degenerate(&self) -> bool {
        let Camera::Perspective { eye, target, up, .. } = *self else { return false };
        let f = sub(target, eye);
        let side = cross(f, up);
        let (lf, lu) = (dot(f, f).sqrt(), dot(up, up).sqrt());
        !(lf > 0.0 && lu > 0.0 && dot(side, side).sqrt() > 1e-6 * lf * lu)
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
    /// Deepest level traversed (level of detail), clamped to `1..=D`; `None` = the voxels.
    pub max_level: Option<Level>,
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
    /// Whether hits show their voxels' colours when the structure has them (grey otherwise).
    pub colours: bool,
    /// Whether hits are lit along their voxels' smooth normals when the structure has them (the
    /// entered face's normal otherwise).
    pub normals: bool,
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
            colours: true,
            normals: true,
        }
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

pub(crate) fn sub(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
pub(crate) fn add(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
pub(crate) fn mul(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [a[0] * b[0], a[1] * b[1], a[2] * b[2]]
}
pub(crate) fn scale(a: [f32; 3], s: f32) -> [f32; 3] {
    [a[0] * s, a[1] * s, a[2] * s]
}
pub(crate) fn dot(a: [f32; 3], b: [f32; 3]) -> f32 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
pub(crate) fn cross(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}
pub(crate) fn normalize(a: [f32; 3]) -> [f32; 3] {
    let l = dot(a, a).sqrt();
    if l > 0.0 { scale(a, 1.0 / l) } else { a }
}
pub(crate) fn xyz(v: [f32; 4]) -> [f32; 3] {
    [v[0], v[1], v[2]]
}

/// The kernel twins and constants, for the tests that compare them with the WGSL (not part of the
/// API).
#[doc(hidden)]
pub mod kernel {
    pub use super::attributes::*;
    pub use super::encoding::*;
    pub use super::render::to_rgba8;
    pub use super::shade::*;
    pub use super::symmetry::*;
    pub use super::tdag::*;
    pub use super::trace::*;
    pub use super::{INSIDE, MAX_STEPS, MIN_DIR, MISS, STACK_DEPTH};
}
