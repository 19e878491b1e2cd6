//! Twin of `shaders/params.wgsl`: the kernel's uniform parameters, and how a [`View`] sets them.

use super::{AxisDir, Camera, View, cross, normalize, scale, sub};
use crate::{Depth, Level};

impl View {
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
            max_level: self.max_level.map_or(depth.get(), Level::get).clamp(1, depth.get()),
            mode: self.mode as u32,
            ortho,
            chunk_shift: 31,
            ao_samples: self.ao_samples,
            ao_radius: self.ao_radius * grid,
            seed: self.seed,
            symmetric: 0,
            attributes: 0,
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
    /// [`ShadeMode`](super::ShadeMode) as a number.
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
    /// 1 when the word buffer is a TDAG (its compact layout, references carrying symmetries; set by
    /// the caller that knows the buffer, as [`render`](crate::render) and the GPU uploader do).
    pub symmetric: u32,
    /// What hits are shaded with from the attribute buffer: bit 0 their voxels' colours, bit 1
    /// their smooth normals (where the buffer has them and the view asks for them: set by the
    /// caller that knows the buffer, as [`render_coloured`](crate::render_coloured) and the GPU
    /// renderer do, through [`AttributeBuffer::flags`](crate::AttributeBuffer::flags)).
    pub attributes: u32,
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
        b.extend_from_slice(&self.symmetric.to_le_bytes());
        b.extend_from_slice(&self.attributes.to_le_bytes());
        b
    }
}
