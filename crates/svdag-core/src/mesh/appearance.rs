//! A mesh's surface colour (issue 11): materials, textures, per-corner texture coordinates and
//! vertex colours, and the colour at a point of a triangle.
//!
//! Terms and conventions:
//! - **Linear** colours are what materials and vertex colours hold (glTF's `baseColorFactor` and
//!   `COLOR_0` are linear by definition; an OBJ's `Kd` is taken as linear too, as most renderers
//!   do); texels are **sRGB**-encoded 8-bit values, decoded to linear before they are filtered.
//! - The colour at a point is `base × texture(uv) × vertex colour`, all linear, then encoded as
//!   8-bit sRGB: what a voxel stores. Alpha is read and ignored (voxels are opaque).
//! - **Texture coordinates** are kept with `v` pointing down the image (glTF's convention): an
//!   OBJ's `vt` is flipped (`v → 1 − v`) when read. A texture is sampled bilinearly at texel
//!   centres, each axis wrapped by its [`Wrap`] mode.
//! - Every step is a plain function of its inputs in `f32`/`f64`, so a colour is the same whatever
//!   the thread count or the order the triangles are visited in.

use crate::budget::{Limit, MemoryBudget};
use crate::error::{MeshProblem, ResourceProblem};
use crate::{Error, Result};
use std::path::Path;

/// How a texture coordinate outside `0..1` is brought inside (glTF's sampler modes).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Wrap {
    /// The fractional part (glTF's default, an OBJ's only mode).
    #[default]
    Repeat,
    /// Clamped to the edge texels.
    ClampToEdge,
    /// Repeated, every other copy mirrored.
    MirroredRepeat,
}

/// A decoded texture: sRGB-encoded RGBA texels, rows from the top.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Texture {
    /// Width in texels (at least 1).
    pub width: u32,
    /// Height in texels (at least 1).
    pub height: u32,
    /// `width × height` texels, row by row from the top.
    pub texels: Vec<[u8; 4]>,
    /// Wrap modes along `u` and `v`.
    pub wrap: [Wrap; 2],
}

/// A surface material: a linear base colour and an optional texture.
#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    /// Linear RGBA base colour (glTF `baseColorFactor`, OBJ `Kd` with alpha 1).
    pub base: [f32; 4],
    /// Index into [`Appearance::textures`] of the base-colour texture.
    pub texture: Option<usize>,
}

impl Default for Material {
    fn default() -> Self {
        Material { base: [1.0; 4], texture: None }
    }
}

/// Everything that colours a mesh's surface, triangle by triangle.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Appearance {
    /// The materials.
    pub materials: Vec<Material>,
    /// The textures materials name.
    pub textures: Vec<Texture>,
    /// Each triangle's index into `materials`.
    pub triangle_materials: Vec<u32>,
    /// Texture coordinates of each triangle's corners (`v` down the image), three a triangle; empty
    /// when the mesh has none (a texture is then sampled at `(0, 0)`).
    pub corner_uvs: Vec<[f32; 2]>,
    /// Linear RGBA vertex colours of each triangle's corners, three a triangle; empty when none.
    pub corner_colours: Vec<[f32; 4]>,
}

impl Appearance {
    /// Checks the indices against `triangles` triangles: every material and texture index in range,
    /// the corner arrays empty or three a triangle, every coordinate finite.
    pub(crate) fn check(&self, triangles: usize, path: &Path) -> Result<()> {
        let bad = |what: &'static str| Error::Mesh { path: path.to_owned(), problem: MeshProblem::Appearance(what) };
        if self.triangle_materials.len() != triangles {
            return Err(bad("a material index for every triangle"));
        }
        if self.triangle_materials.iter().any(|&m| m as usize >= self.materials.len()) {
            return Err(bad("material indices within the materials"));
        }
        if self.materials.iter().any(|m| m.texture.is_some_and(|t| t >= self.textures.len())) {
            return Err(bad("texture indices within the textures"));
        }
        if self
            .textures
            .iter()
            .any(|t| t.width == 0 || t.height == 0 || t.texels.len() as u64 != u64::from(t.width) * u64::from(t.height))
        {
            return Err(bad("textures of width × height texels"));
        }
        for (len, what) in [
            (self.corner_uvs.len(), "three texture coordinates a triangle"),
            (self.corner_colours.len(), "three vertex colours a triangle"),
        ] {
            if len != 0 && len != 3 * triangles {
                return Err(bad(what));
            }
        }
        let finite = self
            .corner_uvs
            .iter()
            .flatten()
            .chain(self.corner_colours.iter().flatten())
            .chain(self.materials.iter().flat_map(|m| m.base.iter()));
        if !finite.into_iter().all(|c| c.is_finite()) {
            return Err(bad("finite texture coordinates and colours"));
        }
        Ok(())
    }

    /// Whether any triangle can have another colour than white: the bundled bunny and other
    /// meshes without materials have no appearance at all.
    pub fn is_coloured(&self) -> bool {
        !self.corner_colours.is_empty() || self.materials.iter().any(|m| m.texture.is_some() || m.base[..3] != [1.0; 3])
    }

    /// The 8-bit sRGB colour of triangle `tri` at barycentric coordinates `bary` (weights of its
    /// three corners, summing to 1).
    pub fn colour(&self, tri: usize, bary: [f64; 3]) -> [u8; 3] {
        self.triangle(tri).colour(bary)
    }

    /// What [`Appearance::colour`] reads of triangle `tri`, gathered once for the many points a
    /// voxelization takes on it.
    pub(crate) fn triangle(&self, tri: usize) -> TriangleColour<'_> {
        self.triangle_with_runs(tri, &[])
    }

    /// [`Appearance::triangle`] with the [runs](Texture::runs) of its textures (`runs[t]` of
    /// texture `t`), which [`TriangleColour::constant_over`] needs to tell a texture's uniform
    /// stretches; without them (an empty slice) it tells only untextured triangles.
    pub(crate) fn triangle_with_runs<'a>(&'a self, tri: usize, runs: &'a [Vec<u16>]) -> TriangleColour<'a> {
        let material = &self.materials[self.triangle_materials[tri] as usize];
        let corners = |k: &[[f32; 2]]| [0, 1, 2].map(|c| k[c].map(f64::from));
        TriangleColour {
            plain: material.base[..3] == [1.0; 3] && self.corner_colours.is_empty(),
            base: material.base,
            texture: material.texture.map(|t| {
                let uvs = if self.corner_uvs.is_empty() { [[0.0; 2]; 3] } else { corners(&self.corner_uvs[3 * tri..]) };
                (&self.textures[t], uvs)
            }),
            runs: material.texture.and_then(|t| runs.get(t)).map_or(&[], Vec::as_slice),
            corner_colours: (!self.corner_colours.is_empty())
                .then(|| [0, 1, 2].map(|c| self.corner_colours[3 * tri + c].map(f64::from))),
        }
    }
}

/// One triangle's colour ([`Appearance::triangle`]): its material's base colour, its texture with
/// its corners' texture coordinates, its corners' vertex colours.
#[derive(Clone, Copy)]
pub(crate) struct TriangleColour<'a> {
    /// A white base and no vertex colours: the texture's colour is the surface's.
    plain: bool,
    base: [f32; 4],
    texture: Option<(&'a Texture, [[f64; 2]; 3])>,
    /// The texture's [runs](Texture::runs), or empty.
    runs: &'a [u16],
    corner_colours: Option<[[f64; 4]; 3]>,
}

impl TriangleColour<'_> {
    /// The 8-bit sRGB colour at barycentric coordinates `bary`. Always inlined into the voxelizer's
    /// loop, which calls it once a voxel (as a call it took its coordinates through the stack).
    #[inline(always)]
    pub(crate) fn colour(&self, bary: [f64; 3]) -> [u8; 3] {
        let blend = |k: [f64; 3]| bary[0] * k[0] + bary[1] * k[1] + bary[2] * k[2];
        let mut c = self.base;
        if let Some((texture, uvs)) = &self.texture {
            let uv = [0, 1].map(|a| blend([uvs[0][a], uvs[1][a], uvs[2][a]]));
            let (corners, weights) = texture.footprint(uv);
            let [a, b, c2, d] = corners.map(|i| texture.texels[i]);
            // Four equal texels blend to their own linear value exactly, which a white base and no
            // vertex colours leave as it is and which encodes back to the texel (`encode_srgb` of
            // `decode_srgb(v)` is `v` for every byte): the texel is the colour. Nine samples in ten
            // of the bundled Spot's texture are such.
            if self.plain && a == b && a == c2 && a == d {
                return [a[0], a[1], a[2]];
            }
            let texel = bilinear_rgb([a, b, c2, d], weights);
            c = [c[0] * texel[0], c[1] * texel[1], c[2] * texel[2], c[3]];
        }
        if let Some(k) = &self.corner_colours {
            for (a, ca) in c.iter_mut().enumerate().take(3) {
                *ca *= blend([k[0][a], k[1][a], k[2][a]]) as f32;
            }
        }
        encode_rgb([c[0], c[1], c[2]])
    }

    /// The colour [`TriangleColour::colour`] gives at every barycentric point `[1 − v − w, v, w]`
    /// of the triangle with `v` in `v_range` and `w` in `w_range`, when that is one colour and
    /// can be told cheaply; `None` otherwise (the caller then asks point by point).
    ///
    /// It is one colour, exactly, when the triangle has no vertex colours and either no texture
    /// (the base colour) or a texture whose texels are all of one RGB over every bilinear
    /// footprint those points can reach: the blend of four equal values is that value (`a + (a −
    /// a)·f = a` in floating point), so the colour is the texel's whatever the weights. The
    /// footprints are bounded by interval arithmetic on the texture coordinates with a margin of
    /// [`FOOTPRINT_MARGIN`] texels for the rounding of the point-by-point path, and must lie inside
    /// the texture (no wrap); the texels are checked a row at a time with the
    /// [runs](Texture::runs).
    pub(crate) fn constant_over(&self, v_range: [f64; 2], w_range: [f64; 2]) -> Option<[u8; 3]> {
        if self.corner_colours.is_some() {
            return None;
        }
        let Some((texture, uvs)) = &self.texture else {
            let c = self.base;
            return Some(encode_rgb([c[0], c[1], c[2]]));
        };
        if self.runs.is_empty() {
            return None;
        }
        // Each texture coordinate as `k0 + (k1 − k0)·v + (k2 − k0)·w` over the ranges, within the
        // corners' hull (the points are convex combinations of the corners).
        let span = |a: usize, size: u32| -> Option<[i64; 2]> {
            let k = [uvs[0][a], uvs[1][a], uvs[2][a]];
            let term = |d: f64, r: [f64; 2]| {
                let (x, y) = (d * r[0], d * r[1]);
                (x.min(y), x.max(y))
            };
            let (tv, tw) = (term(k[1] - k[0], v_range), term(k[2] - k[0], w_range));
            let lo = (k[0] + tv.0 + tw.0).max(k[0].min(k[1]).min(k[2]));
            let hi = (k[0] + tv.1 + tw.1).min(k[0].max(k[1]).max(k[2]));
            let n = f64::from(size);
            let (x_lo, x_hi) = (lo * n - 0.5 - FOOTPRINT_MARGIN, hi * n - 0.5 + FOOTPRINT_MARGIN);
            // The footprints' left (or top) texels from `floor(x_lo)` to `floor(x_hi)`, and their
            // right neighbours: all inside the texture, a few texels wide at most (and a range
            // that rounding turned over tells nothing).
            if !(x_lo >= 0.0 && x_lo <= x_hi && x_hi + 1.0 < n && x_hi - x_lo < MAX_FOOTPRINT_TEXELS) {
                return None;
            }
            Some([x_lo as i64, x_hi as i64 + 1])
        };
        let (x, y) = (span(0, texture.width)?, span(1, texture.height)?);
        let texel = texture.uniform_rgb(self.runs, x, y)?;
        // What `colour` computes from four equal texels.
        if self.plain {
            return Some([texel[0], texel[1], texel[2]]);
        }
        let t = bilinear_rgb([texel; 4], [0.0; 2]);
        let c = self.base;
        Some(encode_rgb([c[0] * t[0], c[1] * t[1], c[2] * t[2]]))
    }
}

/// How far, in texels, [`TriangleColour::constant_over`] widens the footprints it bounds: far more
/// than the rounding of the texture coordinates point by point (a few units in the last place of
/// coordinates below 2^16 in a texture below 2^16 texels a side).
const FOOTPRINT_MARGIN: f64 = 1.0 / 256.0;

/// The widest stretch of texels, along either axis, that [`TriangleColour::constant_over`] checks
/// (beyond it the colour most likely varies, and the check would cost more than it saves).
const MAX_FOOTPRINT_TEXELS: f64 = 32.0;

/// The error of texture `name` of mesh `mesh`.
fn texture_error(mesh: &Path, name: &str, reason: ResourceProblem) -> Error {
    Error::Mesh {
        path: mesh.to_owned(),
        problem: MeshProblem::Resource { kind: "texture", uri: name.to_owned(), reason },
    }
}

/// The first bytes of every PNG file.
const PNG_SIGNATURE: &[u8] = b"\x89PNG\r\n\x1a\n";
/// The first bytes of every JPEG file: a start-of-image marker, then another marker.
const JPEG_SIGNATURE: &[u8] = b"\xff\xd8\xff";

/// A texture file read, its format and size checked from its header (the size against the texel
/// limit), its texels not yet decoded: what a mesh's loader leaves for [`PendingTexture::decode`],
/// so that a build decodes its textures beside its first pass, which needs the geometry alone
/// (Spot's 1024² PNG took 7–8 ms, on one core, before the pass began).
#[derive(Clone, Debug)]
pub(crate) struct PendingTexture {
    /// The texture's name in errors.
    name: String,
    bytes: Vec<u8>,
    /// Its texels, from its header.
    texels: u64,
    /// Its wrap modes (a glTF sampler's), given to the decoded texture.
    pub(crate) wrap: [Wrap; 2],
}

impl PendingTexture {
    /// Texture file `bytes` of mesh `mesh` (both named in errors), its header read: an error
    /// where [`Texture::decode`] would give one from the header alone (a format other than PNG
    /// or JPEG, a broken header, a size past `budget`'s texel limit).
    pub(crate) fn read(mesh: &Path, name: &str, bytes: Vec<u8>, budget: &MemoryBudget) -> Result<PendingTexture> {
        let (width, height) = Texture::size_from_header(mesh, name, &bytes, budget)?;
        let texels = u64::from(width) * u64::from(height);
        Ok(PendingTexture { name: name.to_owned(), bytes, texels, wrap: [Wrap::Repeat; 2] })
    }

    /// Its texels, as its header gives them.
    pub(crate) fn texels(&self) -> u64 {
        self.texels
    }

    /// The texture decoded ([`Texture::decode`]), with its wrap modes.
    pub(crate) fn decode(&self, mesh: &Path, budget: &MemoryBudget) -> Result<Texture> {
        let mut texture = Texture::decode(mesh, &self.name, &self.bytes, budget)?;
        texture.wrap = self.wrap;
        Ok(texture)
    }
}

/// The decoder [`Texture::from_jpeg`] reads JPEG `bytes` with: strict, to its format's own bound
/// (16-bit sizes, so that the decoder's check never refuses what the texel limit would allow),
/// into RGB.
fn jpeg_decoder(bytes: &[u8]) -> zune_jpeg::JpegDecoder<zune_jpeg::zune_core::bytestream::ZCursor<&[u8]>> {
    use zune_jpeg::zune_core::{bytestream::ZCursor, colorspace::ColorSpace, options::DecoderOptions};
    let options = DecoderOptions::default()
        .set_strict_mode(true)
        .set_max_width(usize::from(u16::MAX))
        .set_max_height(usize::from(u16::MAX))
        .jpeg_set_out_colorspace(ColorSpace::RGB);
    zune_jpeg::JpegDecoder::new_with_options(ZCursor::new(bytes), options)
}

/// The decoder [`Texture::from_png`] reads PNG `bytes` with: its memory bounded by `budget`'s
/// texel limit.
fn png_decoder<'b>(bytes: &'b [u8], budget: &MemoryBudget) -> png::Decoder<std::io::Cursor<&'b [u8]>> {
    let max_texels = Limit::TextureTexels.max(budget);
    png::Decoder::new_with_limits(
        std::io::Cursor::new(bytes),
        png::Limits { bytes: usize::try_from(max_texels.saturating_mul(8)).unwrap_or(usize::MAX) },
    )
}

/// A texture's size as its header gives it, before anything is decoded: within `budget`'s
/// texel limit, and not empty (a JPEG's height of 0, which a later DNL marker would give, is not
/// read: the decoder then sizes its buffer for its largest height, which fuzzing found asking
/// for 12.9 GB).
fn check_size(mesh: &Path, name: &str, (width, height): (u32, u32), budget: &MemoryBudget) -> Result<()> {
    if width == 0 || height == 0 {
        return Err(texture_error(mesh, name, ResourceProblem::Decode("the header gives a size of no texels".into())));
    }
    Limit::TextureTexels.check(u64::from(width) * u64::from(height), budget)
}

/// A JPEG's size from its frame header, which `decoder` reads (and keeps, for the decode).
fn jpeg_dimensions<R: zune_jpeg::zune_core::bytestream::ZByteReaderTrait>(
    decoder: &mut zune_jpeg::JpegDecoder<R>,
) -> std::result::Result<(u32, u32), String> {
    decoder.decode_headers().map_err(|e| e.to_string())?;
    let (width, height) = decoder.dimensions().ok_or_else(|| "no frame header".to_owned())?;
    Ok((width as u32, height as u32))
}

/// The formats textures are read in, told by a file's first bytes (its name can lie).
enum TextureFormat {
    Png,
    Jpeg,
}

impl TextureFormat {
    /// The format of texture file `bytes`; any other is [`ResourceProblem::Unsupported`] (errors
    /// name the mesh and the texture).
    fn of(mesh: &Path, name: &str, bytes: &[u8]) -> Result<TextureFormat> {
        if bytes.starts_with(PNG_SIGNATURE) {
            Ok(TextureFormat::Png)
        } else if bytes.starts_with(JPEG_SIGNATURE) {
            Ok(TextureFormat::Jpeg)
        } else {
            Err(texture_error(mesh, name, ResourceProblem::Unsupported("only PNG and JPEG textures are read")))
        }
    }
}

impl Texture {
    /// The size (width, height) a texture file's header gives, checked against `budget`'s texel
    /// limit: what [`Texture::decode`] checks before it decodes, and an error where it would give
    /// one from the header alone. (What a loader reads of a texture, leaving the decoding to the
    /// build; for fuzzing.)
    #[doc(hidden)]
    pub fn size_from_header(mesh: &Path, name: &str, bytes: &[u8], budget: &MemoryBudget) -> Result<(u32, u32)> {
        let fail = |reason| texture_error(mesh, name, reason);
        let (width, height) = match TextureFormat::of(mesh, name, bytes)? {
            TextureFormat::Png => {
                let reader =
                    png_decoder(bytes, budget).read_info().map_err(|e| fail(ResourceProblem::Decode(e.to_string())))?;
                (reader.info().width, reader.info().height)
            }
            TextureFormat::Jpeg => {
                jpeg_dimensions(&mut jpeg_decoder(bytes)).map_err(|e| fail(ResourceProblem::Decode(e)))?
            }
        };
        check_size(mesh, name, (width, height), budget)?;
        Ok((width, height))
    }

    /// Decodes a texture file's `bytes` by its format, PNG ([`Texture::from_png`]) or JPEG
    /// ([`Texture::from_jpeg`]), told by its first bytes (a file's name can lie); any other
    /// format is [`ResourceProblem::Unsupported`]. Errors name the mesh (`mesh`) and the texture
    /// (`name`).
    pub fn decode(mesh: &Path, name: &str, bytes: &[u8], budget: &MemoryBudget) -> Result<Texture> {
        match TextureFormat::of(mesh, name, bytes)? {
            TextureFormat::Png => Texture::from_png(mesh, name, bytes, budget),
            TextureFormat::Jpeg => Texture::from_jpeg(mesh, name, bytes, budget),
        }
    }

    /// Decodes JPEG `bytes` (baseline or progressive, Huffman-coded; grey, YCbCr, RGB, CMYK or
    /// YCCK, chroma subsampled or not) into RGB texels, within `budget`'s texel limit, which the
    /// frame header's size is checked against before anything is decoded. Strict: data that ends
    /// early or breaks the format is an error, not an image patched with grey. Colour profiles
    /// and EXIF orientation are not applied (glTF asks for them to be ignored).
    pub fn from_jpeg(mesh: &Path, name: &str, bytes: &[u8], budget: &MemoryBudget) -> Result<Texture> {
        let fail = |reason| texture_error(mesh, name, reason);
        let decode = |e: zune_jpeg::errors::DecodeErrors| fail(ResourceProblem::Decode(e.to_string()));
        let mut decoder = jpeg_decoder(bytes);
        let (width, height) = jpeg_dimensions(&mut decoder).map_err(|e| fail(ResourceProblem::Decode(e)))?;
        check_size(mesh, name, (width, height), budget)?;
        let samples = decoder.decode().map_err(decode)?;
        let texels: Vec<[u8; 4]> = samples.chunks_exact(3).map(|p| [p[0], p[1], p[2], 255]).collect();
        if texels.len() as u64 != u64::from(width) * u64::from(height) {
            return Err(fail(ResourceProblem::Decode("fewer texels than the header announces".into())));
        }
        Ok(Texture { width, height, texels, wrap: [Wrap::Repeat; 2] })
    }

    /// Decodes PNG `bytes` (any bit depth and colour type; 16-bit samples keep their high byte)
    /// within `budget`'s texel limit; errors name the mesh (`mesh`) and the texture (`name`).
    pub fn from_png(mesh: &Path, name: &str, bytes: &[u8], budget: &MemoryBudget) -> Result<Texture> {
        let fail = |reason| texture_error(mesh, name, reason);
        let decode = |e: png::DecodingError| fail(ResourceProblem::Decode(e.to_string()));
        let mut decoder = png_decoder(bytes, budget);
        decoder.set_transformations(png::Transformations::EXPAND | png::Transformations::STRIP_16);
        let mut reader = decoder.read_info().map_err(decode)?;
        let (width, height) = (reader.info().width, reader.info().height);
        check_size(mesh, name, (width, height), budget)?;
        let size =
            reader.output_buffer_size().ok_or_else(|| fail(ResourceProblem::Decode("image too large".into())))?;
        let mut buf = vec![0u8; size];
        let frame = reader.next_frame(&mut buf).map_err(decode)?;
        let samples = &buf[..frame.buffer_size()];
        // One loop a colour type: with the match inside one loop, Spot's 1024² texture took
        // 8.7–9.7 ms to decode, 5.8–7.0 ms so (BENCHMARKS.md, issue 11).
        let texels: Vec<[u8; 4]> = match frame.color_type.samples() {
            1 => samples.iter().map(|&l| [l, l, l, 255]).collect(),
            2 => samples.chunks_exact(2).map(|p| [p[0], p[0], p[0], p[1]]).collect(),
            3 => samples.chunks_exact(3).map(|p| [p[0], p[1], p[2], 255]).collect(),
            _ => samples.chunks_exact(4).map(|p| [p[0], p[1], p[2], p[3]]).collect(),
        };
        if texels.len() as u64 != u64::from(width) * u64::from(height) {
            return Err(fail(ResourceProblem::Decode("fewer texels than the header announces".into())));
        }
        Ok(Texture { width, height, texels, wrap: [Wrap::Repeat; 2] })
    }

    /// For each texel, how many texels from it rightwards along its row (itself included, at most
    /// `u16::MAX`) have its RGB: what tells a rectangle of texels of one colour a row at a time.
    /// (The build's memory estimate counts `TEXEL_RUN_BYTES` a texel for it.)
    /// Rows on all cores.
    pub(crate) fn runs(&self) -> Vec<u16> {
        use rayon::prelude::*;
        const _: () = assert!(std::mem::size_of::<u16>() as u64 == crate::budget::TEXEL_RUN_BYTES);
        let mut runs = vec![1u16; self.texels.len()];
        let rgb = |t: [u8; 4]| [t[0], t[1], t[2]];
        let width = (self.width as usize).max(1);
        runs.par_chunks_exact_mut(width).zip(self.texels.par_chunks_exact(width)).for_each(|(row, texels)| {
            for x in (0..texels.len().saturating_sub(1)).rev() {
                if rgb(texels[x]) == rgb(texels[x + 1]) {
                    row[x] = row[x + 1].saturating_add(1);
                }
            }
        });
        runs
    }

    /// The texel of the rectangle of columns `x[0]..=x[1]` and rows `y[0]..=y[1]` (inside the
    /// texture) when all its texels have its RGB, from the texture's [runs](Texture::runs).
    fn uniform_rgb(&self, runs: &[u16], x: [i64; 2], y: [i64; 2]) -> Option<[u8; 4]> {
        let w = self.width as usize;
        let (x0, columns) = (x[0] as usize, (x[1] - x[0] + 1) as usize);
        let first = self.texels[y[0] as usize * w + x0];
        (y[0] as usize..=y[1] as usize)
            .all(|row| {
                let i = row * w + x0;
                usize::from(runs[i]) >= columns && self.texels[i][..3] == first[..3]
            })
            .then_some(first)
    }

    /// The linear RGBA colour at `uv` (`v` down the image), bilinear between texel centres; a
    /// coordinate that is not finite counts as 0.
    pub fn sample(&self, uv: [f64; 2]) -> [f32; 4] {
        let (corners, [fx, fy]) = self.footprint(uv);
        let texels = corners.map(|i| self.texels[i]);
        let [r, g, b] = bilinear_rgb(texels, [fx, fy]);
        let [a00, a10, a01, a11] = texels.map(|t| f32::from(t[3]) / 255.0);
        let top = a00 + (a10 - a00) * fx;
        let bottom = a01 + (a11 - a01) * fx;
        [r, g, b, top + (bottom - top) * fy]
    }

    /// The indices of the four texels around `uv` (top left, top right, bottom left, bottom
    /// right) and the bilinear weights between them. Always inlined (as a call it measured
    /// slower in the voxelizer's loop).
    #[inline(always)]
    fn footprint(&self, uv: [f64; 2]) -> ([usize; 4], [f32; 2]) {
        let finite = |c: f64| if c.is_finite() { c } else { 0.0 };
        let (w, h) = (i64::from(self.width), i64::from(self.height));
        let x = finite(uv[0]) * w as f64 - 0.5;
        let y = finite(uv[1]) * h as f64 - 0.5;
        // The texel left of and above the point, and the weights: `floor` by a truncation and a
        // correction below 2^52 (every sample of a texture with coordinates near 0..1), by the
        // library beyond.
        let (x0, y0, weights) = if x.abs() < 4_503_599_627_370_496.0 && y.abs() < 4_503_599_627_370_496.0 {
            let (tx, ty) = (x as i64, y as i64);
            let (x0, y0) = (tx - i64::from((tx as f64) > x), ty - i64::from((ty as f64) > y));
            (x0, y0, [(x - x0 as f64) as f32, (y - y0 as f64) as f32])
        } else {
            let (x0, y0) = (x.floor(), y.floor());
            (clamp_i64(x0), clamp_i64(y0), [(x - x0) as f32, (y - y0) as f32])
        };
        // Inside the texture (almost every sample) no wrap is needed.
        if x0 >= 0 && y0 >= 0 && x0 + 1 < w && y0 + 1 < h {
            let i = (y0 * w + x0) as usize;
            let w = w as usize;
            return ([i, i + 1, i + w, i + w + 1], weights);
        }
        let at = |xi: i64, yi: i64| (wrapped(self.wrap[1], yi, h) * w + wrapped(self.wrap[0], xi, w)) as usize;
        ([at(x0, y0), at(x0 + 1, y0), at(x0, y0 + 1), at(x0 + 1, y0 + 1)], weights)
    }
}

/// The bilinear blend of four texels' linear RGB (top left, top right, bottom left, bottom right)
/// by `[fx, fy]`: [`Texture::sample`]'s arithmetic without the alpha.
#[inline]
fn bilinear_rgb(texels: [[u8; 4]; 4], [fx, fy]: [f32; 2]) -> [f32; 3] {
    let l = srgb_table();
    let [a, b, c, d] = texels;
    let mut out = [0f32; 3];
    for k in 0..3 {
        let (a, b, c, d) = (l[usize::from(a[k])], l[usize::from(b[k])], l[usize::from(c[k])], l[usize::from(d[k])]);
        let top = a + (b - a) * fx;
        let bottom = c + (d - c) * fx;
        out[k] = top + (bottom - top) * fy;
    }
    out
}

/// A texel coordinate far outside any texture kept finite (the wrap modes are periodic).
fn clamp_i64(v: f64) -> i64 {
    if v.is_finite() { v.clamp(-1e15, 1e15) as i64 } else { 0 }
}

/// Texel index `i` brought into `0..n` by `mode`.
fn wrapped(mode: Wrap, i: i64, n: i64) -> i64 {
    if (0..n).contains(&i) {
        return i; // inside: every mode leaves it (and no division is needed)
    }
    match mode {
        Wrap::Repeat => i.rem_euclid(n),
        Wrap::ClampToEdge => i.clamp(0, n - 1),
        Wrap::MirroredRepeat => {
            let k = i.rem_euclid(2 * n);
            if k < n { k } else { 2 * n - 1 - k }
        }
    }
}

/// Linear RGB as 8-bit sRGB, channel by channel ([`encode_srgb`]).
#[inline(always)]
fn encode_rgb(c: [f32; 3]) -> [u8; 3] {
    c.map(encode_srgb)
}

/// An 8-bit sRGB value as linear light (the sRGB transfer function; a table of the 256 values).
pub fn decode_srgb(v: u8) -> f32 {
    srgb_table()[usize::from(v)]
}

/// The linear light of every 8-bit sRGB value, made once.
fn srgb_table() -> &'static [f32; 256] {
    static TABLE: std::sync::OnceLock<[f32; 256]> = std::sync::OnceLock::new();
    TABLE.get_or_init(|| {
        std::array::from_fn(|i| {
            let c = i as f32 / 255.0;
            if c <= 0.04045 { c / 12.92 } else { ((c + 0.055) / 1.055).powf(2.4) }
        })
    })
}

/// Linear light (clamped to `0..=1`; NaN as 0) as the nearest 8-bit sRGB value: the count of the
/// 255 thresholds, the linear values of the sRGB midpoints `(k + ½) / 255`, at or below it. The
/// count is found from a table indexed by the value's exponent and top 8 mantissa bits (the
/// count at the bucket's lowest value), then the thresholds inside the bucket (at most one: a
/// bucket spans under 0.4 % of its value, the thresholds lie 0.89 % or more apart): two reads, no
/// search (the binary search this replaced was a third of a coloured voxelization).
pub fn encode_srgb(c: f32) -> u8 {
    let table = srgb_encode_table();
    // NaN and everything below the first threshold (negative values, zero) encode as 0.
    if c.is_nan() || c < table.thresholds[0] {
        return 0;
    }
    if c >= table.thresholds[254] {
        return 255;
    }
    let k = usize::from(table.bucket_counts[((c.to_bits() - SRGB_BUCKET_BASE) >> SRGB_BUCKET_SHIFT) as usize]);
    // At most one threshold in a bucket (checked when the table is made), and the last is below 1.
    (k + usize::from(table.thresholds[k.min(254)] <= c)) as u8
}

/// Bits of an `f32` below a bucket of [`encode_srgb`]'s table: each bucket is one exponent and the
/// top 8 bits of the mantissa.
const SRGB_BUCKET_SHIFT: u32 = 15;
/// The bits of 2^-13, the lowest bucket's start (below the first threshold, ≈ 1.5 × 10^-4).
const SRGB_BUCKET_BASE: u32 = (127 - 13) << 23;

/// The thresholds of [`encode_srgb`] and the count at each bucket's start.
struct SrgbEncodeTable {
    thresholds: [f32; 255],
    bucket_counts: Vec<u8>,
}

fn srgb_encode_table() -> &'static SrgbEncodeTable {
    static TABLE: std::sync::OnceLock<SrgbEncodeTable> = std::sync::OnceLock::new();
    TABLE.get_or_init(|| {
        let thresholds: [f32; 255] = std::array::from_fn(|k| {
            let v = (k as f64 + 0.5) / 255.0;
            (if v <= 0.04045 { v / 12.92 } else { ((v + 0.055) / 1.055).powf(2.4) }) as f32
        });
        let buckets = ((1.0f32.to_bits() - SRGB_BUCKET_BASE) >> SRGB_BUCKET_SHIFT) as usize;
        let bucket_counts = (0..buckets)
            .map(|b| {
                let lowest = f32::from_bits(SRGB_BUCKET_BASE + ((b as u32) << SRGB_BUCKET_SHIFT));
                thresholds.partition_point(|&x| x <= lowest) as u8
            })
            .collect::<Vec<u8>>();
        // What `encode_srgb`'s single comparison relies on: the next bucket's count is at most one
        // more (a bucket holds at most one threshold).
        let ends = bucket_counts.iter().skip(1).copied().chain([255]);
        assert!(bucket_counts.iter().zip(ends).all(|(&a, b)| b - a <= 1), "one threshold a bucket at most");
        SrgbEncodeTable { thresholds, bucket_counts }
    })
}
