//! Twin of `shaders/render.wgsl` (one pixel: primary ray, trace, shade) and the CPU driver that
//! runs it for every pixel on all cores.

use super::params::Params;
use super::shade::{primary_ray, shade};
use super::trace::trace;
use super::{AxisDir, Hit, ShadeMode, View};
use crate::{AttributeBuffer, Depth, StructureKind, VoxelSet, WordBuffer, morton};
use rayon::prelude::*;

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

    /// Writes the hits file (see `docs/formats.md`) atomically.
    pub fn save_hits(&self, path: impl AsRef<std::path::Path>, depth: Depth) -> crate::Result<()> {
        let bytes = self.hits_file_bytes(depth);
        crate::fsutil::write_atomically(path, |w| w.write_all(&bytes))
    }

    /// Rays traced for this frame in `mode` (primary plus secondary).
    pub fn ray_count(&self, mode: ShadeMode, ao_samples: u32) -> u64 {
        let hits = self.hits.iter().filter(|h| h.is_hit()).count() as u64;
        self.hits.len() as u64 + hits * u64::from(mode.rays_per_hit(ao_samples) - 1)
    }
}

/// What an orthographic render along `dir` at one pixel per voxel column must hit: per pixel, the
/// Morton code of the first voxel along the ray, or `u64::MAX` (the hits file of a `2^D` square
/// image with [`Camera::Ortho`](super::Camera::Ortho)).
pub fn ortho_projection(voxels: &VoxelSet, dir: AxisDir) -> Vec<u64> {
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

/// The kernel's entry point for one pixel: its primary ray, the hit, and the colour as the
/// `rgba8unorm` store writes it (`attributes` is the attribute buffer's words, read only when
/// `params.attributes` is set).
pub fn render_pixel(words: &[u32], attributes: &[u32], params: &Params, x: u32, y: u32) -> (Hit, [u8; 4]) {
    let ray = primary_ray(params, x, y);
    let hit = trace(words, ray.o, ray.d, f32::MAX, params.depth, params.max_level, params.symmetric);
    (hit, to_rgba8(shade(words, attributes, params, x, y, &ray, &hit)))
}

/// Renders a frame of the word buffer on the CPU (all cores), exactly as the kernel does.
///
/// ```
/// use svdag_core::{AxisDir, Camera, Depth, Reducer, ShadeMode, Svo, View, VoxelSet, WordBuffer, render};
/// let voxels = VoxelSet::from_unsorted(Depth::new(3)?, vec![0, 100, 511])?;
/// let dag = WordBuffer::from_dag(&Svo::build(&voxels).reduce(Reducer::Hash))?;
/// let axis = AxisDir { axis: 2, positive: true };
/// let frame = render(&dag, &View::new(Camera::Ortho(axis), 8, 8, ShadeMode::Shaded));
/// assert_eq!(frame.hits.iter().filter(|h| h.is_hit()).count(), 3);
/// # Ok::<(), svdag_core::Error>(())
/// ```
pub fn render(buffer: &WordBuffer, view: &View) -> Frame {
    render_pixels(buffer, &[], 0, view)
}

/// [`render`] with the structure's voxel attributes: the shaded, shadow, ambient-occlusion and
/// albedo modes show each hit voxel's colour when `view.colours` is set (grey otherwise, and
/// without colours), and the shaded modes light its smooth normal when `view.normals` is set and
/// the buffer has normals. [`Error::AttributeBufferMismatch`](crate::Error::AttributeBufferMismatch) when
/// `attributes` was made for another structure.
pub fn render_coloured(buffer: &WordBuffer, attributes: Option<&AttributeBuffer>, view: &View) -> crate::Result<Frame> {
    match attributes {
        Some(c) if !c.is_for(buffer) => Err(crate::Error::AttributeBufferMismatch { structure: buffer.kind() }),
        Some(c) => Ok(render_pixels(buffer, c.words(), c.flags(view.colours, view.normals), view)),
        None => Ok(render(buffer, view)),
    }
}

fn render_pixels(buffer: &WordBuffer, attributes: &[u32], flags: u32, view: &View) -> Frame {
    let words = buffer.words();
    let mut params = view.params(buffer.depth());
    params.symmetric = u32::from(buffer.kind() == StructureKind::Tdag);
    params.attributes = flags;
    let pixels: Vec<(Hit, [u8; 4])> = (0..view.width * view.height)
        .into_par_iter()
        .map(|i| render_pixel(words, attributes, &params, i % view.width, i / view.width))
        .collect();
    Frame {
        width: view.width,
        height: view.height,
        rgba: pixels.iter().flat_map(|p| p.1).collect(),
        hits: pixels.into_iter().map(|p| p.0).collect(),
    }
}
