//! Voxel normals (issue 11), the second attribute beside the colours: one unit vector a voxel,
//! in voxel order, quantised to 16 bits by the **octahedral** map (Meyer et al. 2010; Cigolle et
//! al., *A Survey of Efficient Representations for Independent Unit Vectors*, JCGT 2014): the
//! unit sphere projected onto the octahedron `|x| + |y| + |z| = 1`, its lower half folded over
//! the upper, the square flattened to `[−1, 1]²` and each coordinate stored in 8 bits. The largest
//! angle between a unit vector and its decoded code is below 1.2° (tested), fine enough that
//! shading with them shows no steps. The codes are then stored by the lossless colour codecs
//! ([`EncodedNormals`]).
//!
//! A voxel's normal follows the colour rule: the mesh's **smooth normal** at the surface point
//! closest to the voxel's centre ([`voxelize_with_normals`](crate::voxelize_with_normals)), the
//! smooth normal being the barycentric blend of the triangle's vertex normals, each the
//! area-weighted sum of the face normals around its vertex ([`vertex_normals`]).

use crate::{ColourCodec, EncodedColours, Mesh};

/// The 16-bit octahedral code of the direction `n` (any length; the zero vector gives +z).
pub fn encode_normal(n: [f64; 3]) -> u16 {
    let l1 = n[0].abs() + n[1].abs() + n[2].abs();
    if !(l1 > 0.0 && l1.is_finite()) {
        return encode_normal([0.0, 0.0, 1.0]);
    }
    let (mut u, mut v) = (n[0] / l1, n[1] / l1);
    if n[2] < 0.0 {
        let (pu, pv) = (u, v);
        u = (1.0 - pv.abs()) * sign(pu);
        v = (1.0 - pu.abs()) * sign(pv);
    }
    let q = |x: f64| ((x.clamp(-1.0, 1.0) * 0.5 + 0.5) * 255.0).round() as u16;
    q(u) | q(v) << 8
}

fn sign(x: f64) -> f64 {
    if x >= 0.0 { 1.0 } else { -1.0 }
}

/// The unit vector of an octahedral code, as the kernel decodes it (`f32`).
pub fn decode_normal(code: u16) -> [f32; 3] {
    crate::trace::kernel::decode_octahedral(u32::from(code))
}

/// Each vertex's normal: the sum of the face normals (cross products, so weighted by twice the
/// area) of the triangles that use it, not normalised; zero for an unused vertex.
pub fn vertex_normals(mesh: &Mesh) -> Vec<[f64; 3]> {
    let mut normals = vec![[0.0f64; 3]; mesh.positions.len()];
    for t in &mesh.triangles {
        let n = face_normal(mesh, *t);
        for &i in t {
            let v = &mut normals[i as usize];
            for k in 0..3 {
                v[k] += n[k];
            }
        }
    }
    normals
}

/// The face normal of triangle `t` of `mesh`: the cross product of its edges (twice its area
/// long, zero for a degenerate triangle).
pub(crate) fn face_normal(mesh: &Mesh, t: [u32; 3]) -> [f64; 3] {
    let p = t.map(|i| mesh.positions[i as usize].map(f64::from));
    let (a, b) = ([0, 1, 2].map(|k| p[1][k] - p[0][k]), [0, 1, 2].map(|k| p[2][k] - p[0][k]));
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

/// The codec id of 16-bit normal codes stored as they are ([`EncodedNormals`]); the lossless
/// colour codecs keep theirs (0–2).
pub const NORMALS_RAW16: u32 = 3;

/// Voxel normals, one 16-bit octahedral code a voxel in voxel order, stored by whichever takes
/// fewer words: the codes as they are, 16 bits each ([`NORMALS_RAW16`]), or a lossless colour
/// codec ([`encode_colours`](crate::encode_colours)) over the 24-bit values `code` (green the
/// high byte, blue the low one). Neighbours in Morton order often share a code, so at high
/// resolution the block palette takes about half the 16 bits (7.1 bits a voxel for Spot at
/// 2048³); the kernel reads either with the colours' decoder.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct EncodedNormals(Stored);

/// Raw 16-bit codes, two a word, the even rank low.
fn raw16_words(codes: &[u16]) -> Vec<u32> {
    codes.chunks(2).map(|c| u32::from(c[0]) | c.get(1).map_or(0, |&h| u32::from(h) << 16)).collect()
}

#[derive(Clone, Debug, PartialEq, Eq)]
enum Stored {
    /// Two codes a word, the even rank low.
    Raw16 { voxels: u64, words: Vec<u32> },
    /// By a colour codec.
    Coded(EncodedColours),
}

impl EncodedNormals {
    /// Encodes one code a voxel, in voxel order, by the smallest lossless codec.
    pub fn new(codes: &[u16]) -> EncodedNormals {
        let values: Vec<[u8; 3]> = codes.iter().map(|&c| [0, (c >> 8) as u8, c as u8]).collect();
        let coded = crate::encode_colours(&values);
        if coded.words.len() < codes.len().div_ceil(2) {
            return EncodedNormals(Stored::Coded(coded));
        }
        EncodedNormals::from_raw(codes)
    }

    /// Normals of `voxels` voxels as codec `codec` ([`NORMALS_RAW16`] or a colour codec's id)
    /// stored them in `words` (an `.svdag` file's normal section), checked: raw codes fill their
    /// words exactly with zero padding; coded ones pass the codec's checks
    /// ([`EncodedColours::from_words`]) and every value is a 16-bit code.
    pub fn from_words(codec: u32, voxels: u64, words: Vec<u32>) -> Result<EncodedNormals, &'static str> {
        if codec == NORMALS_RAW16 {
            if words.len() as u64 != voxels.div_ceil(2) {
                return Err("the normals are not 16 bits a voxel");
            }
            if voxels % 2 == 1 && words.last().is_some_and(|w| w >> 16 != 0) {
                return Err("padding bits are set");
            }
            return Ok(EncodedNormals(Stored::Raw16 { voxels, words }));
        }
        let codec = ColourCodec::from_id(codec).ok_or("an unknown normal codec")?;
        let inner = EncodedColours::from_words(codec, voxels, words)?;
        let wide = match codec {
            ColourCodec::Rgb8 => (0..voxels).any(|i| inner.get(i).is_some_and(|c| c[0] != 0)),
            // Palette codecs: every value is a palette entry.
            _ => inner.words[1..1 + inner.words[0] as usize].iter().any(|&v| v >> 16 != 0),
        };
        if wide {
            return Err("a normal code wider than 16 bits");
        }
        Ok(EncodedNormals(Stored::Coded(inner)))
    }

    /// Whether `codec` is a normal codec's id.
    pub fn is_codec(codec: u32) -> bool {
        codec == NORMALS_RAW16 || ColourCodec::from_id(codec).is_some()
    }

    /// The colour codec's values, where a colour codec stores them (`None` for raw codes).
    pub(crate) fn coded(&self) -> Option<&EncodedColours> {
        match &self.0 {
            Stored::Raw16 { .. } => None,
            Stored::Coded(c) => Some(c),
        }
    }

    /// Normals stored by a colour codec (each value a 16-bit code, as [`coded`](Self::coded)
    /// gives them).
    pub(crate) fn from_coded(values: EncodedColours) -> EncodedNormals {
        EncodedNormals(Stored::Coded(values))
    }

    /// Normals stored as raw codes, two a word.
    pub(crate) fn from_raw(codes: &[u16]) -> EncodedNormals {
        EncodedNormals(Stored::Raw16 { voxels: codes.len() as u64, words: raw16_words(codes) })
    }

    /// Voxels.
    pub fn voxels(&self) -> u64 {
        match &self.0 {
            Stored::Raw16 { voxels, .. } => *voxels,
            Stored::Coded(c) => c.voxels,
        }
    }

    /// The codec's id: [`NORMALS_RAW16`], or the colour codec's.
    pub fn codec_id(&self) -> u32 {
        match &self.0 {
            Stored::Raw16 { .. } => NORMALS_RAW16,
            Stored::Coded(c) => c.codec.id(),
        }
    }

    /// The codec's name: `raw16`, or the colour codec's.
    pub fn codec_name(&self) -> &'static str {
        match &self.0 {
            Stored::Raw16 { .. } => "raw16",
            Stored::Coded(c) => c.codec.name(),
        }
    }

    /// The words.
    pub fn words(&self) -> &[u32] {
        match &self.0 {
            Stored::Raw16 { words, .. } => words,
            Stored::Coded(c) => &c.words,
        }
    }

    /// Where the codec's regions start in the tracer's words, as the kernel finds them (zero for
    /// raw codes).
    pub(crate) fn region_starts(&self) -> [usize; 3] {
        match &self.0 {
            Stored::Raw16 { .. } => [0; 3],
            Stored::Coded(c) => c.region_starts(),
        }
    }

    /// The words as the tracer reads them ([`EncodedColours::tracer_words`]).
    pub(crate) fn tracer_words(&self) -> std::borrow::Cow<'_, [u32]> {
        match &self.0 {
            Stored::Raw16 { words, .. } => std::borrow::Cow::Borrowed(words),
            Stored::Coded(c) => c.tracer_words(),
        }
    }

    /// Words of [`tracer_words`](Self::tracer_words), without making them.
    pub(crate) fn tracer_len(&self) -> u64 {
        match &self.0 {
            Stored::Raw16 { words, .. } => words.len() as u64,
            Stored::Coded(c) => c.tracer_len(),
        }
    }

    /// The code of voxel `i` (its rank in voxel order), `None` past the last voxel.
    pub fn get(&self, i: u64) -> Option<u16> {
        match &self.0 {
            Stored::Raw16 { voxels, words } => {
                (i < *voxels).then(|| (words[(i / 2) as usize] >> (16 * (i % 2))) as u16)
            }
            Stored::Coded(c) => c.get(i).map(|c| u16::from(c[1]) << 8 | u16::from(c[2])),
        }
    }

    /// Bytes of the words.
    pub fn bytes(&self) -> u64 {
        4 * self.words().len() as u64
    }

    /// Bits a voxel (0 for no voxels).
    pub fn bits_per_voxel(&self) -> f64 {
        if self.voxels() == 0 { 0.0 } else { 8.0 * self.bytes() as f64 / self.voxels() as f64 }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn angle_deg(a: [f64; 3], b: [f32; 3]) -> f64 {
        let la = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
        let b = b.map(f64::from);
        let lb = (b[0] * b[0] + b[1] * b[1] + b[2] * b[2]).sqrt();
        let c = (a[0] * b[0] + a[1] * b[1] + a[2] * b[2]) / (la * lb);
        c.clamp(-1.0, 1.0).acos().to_degrees()
    }

    #[test]
    fn octahedral_codes_are_within_a_degree_and_a_bit_everywhere() {
        // A spiral of points over the whole sphere, the axes and the octahedron's edges.
        let mut dirs: Vec<[f64; 3]> = (0..20_000)
            .map(|i| {
                let z = 1.0 - 2.0 * (i as f64 + 0.5) / 20_000.0;
                let r = (1.0 - z * z).sqrt();
                let phi = i as f64 * 2.399_963_229_728_653;
                [r * phi.cos(), r * phi.sin(), z]
            })
            .collect();
        for a in 0..3 {
            for s in [-1.0, 1.0] {
                let mut d = [0.0; 3];
                d[a] = s;
                dirs.push(d);
                let mut e = [0.3 * s; 3];
                e[a] = 0.0;
                dirs.push(e);
            }
        }
        let worst = dirs.iter().map(|&d| angle_deg(d, decode_normal(encode_normal(d)))).fold(0.0, f64::max);
        assert!(worst < 1.2, "worst angle {worst:.3}°");
        for d in &dirs {
            let n = decode_normal(encode_normal(*d));
            let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
            assert!((len - 1.0).abs() < 1e-5, "decoded normals are unit vectors");
        }
        assert_eq!(decode_normal(encode_normal([0.0, 0.0, 0.0])), decode_normal(encode_normal([0.0, 0.0, 1.0])));
    }

    /// Decoding then encoding gives almost every code back (so normals survive an `.octree`
    /// payload, which stores the decoded vectors); the few that change lie on the fold of the
    /// lower half, where neighbouring codes decode to nearly the same direction, and stay within
    /// the code's precision.
    #[test]
    fn codes_survive_a_decode_and_an_encode() {
        let mut changed = 0;
        for code in 0..=u16::MAX {
            let again = encode_normal(decode_normal(code).map(f64::from));
            if again != code {
                changed += 1;
                let a = angle_deg(decode_normal(code).map(f64::from), decode_normal(again));
                assert!(a < 1.2, "code {code:#06x} → {again:#06x}: {a:.3}°");
            }
        }
        assert!(changed <= 1024, "{changed} of 65 536 codes change");
        println!("{changed} of 65 536 codes change");
    }

    #[test]
    fn codes_round_trip_through_every_codec_and_are_checked() {
        // Runs of a code (a palette pays) and all-distinct codes (raw codes do).
        let runs: Vec<u16> = (0..300).map(|i| ((i / 7) * 977 % 65_536) as u16).collect();
        let distinct: Vec<u16> = (0..301).map(|i| (i * 211) as u16).collect();
        assert_ne!(EncodedNormals::new(&runs).codec_name(), "raw16");
        assert_eq!(EncodedNormals::new(&distinct).codec_name(), "raw16");
        for codes in [&runs, &distinct] {
            let n = codes.len() as u64;
            let e = EncodedNormals::new(codes);
            assert!((0..n).all(|i| e.get(i) == Some(codes[i as usize])));
            assert_eq!(e.get(n), None);
            assert!(e.bits_per_voxel() <= 16.0 + 32.0 / n as f64);
            assert_eq!(EncodedNormals::from_words(e.codec_id(), n, e.words().to_vec()).unwrap(), e);
            let values: Vec<[u8; 3]> = codes.iter().map(|&c| [0, (c >> 8) as u8, c as u8]).collect();
            for codec in [ColourCodec::Rgb8, ColourCodec::Palette, ColourCodec::BlockPalette] {
                let words = crate::encode_colours_with(&values, codec).unwrap().words;
                let back = EncodedNormals::from_words(codec.id(), n, words).unwrap();
                assert!((0..n).all(|i| back.get(i) == Some(codes[i as usize])), "{codec:?}");
                // A 24-bit value is no normal.
                let mut wide = values.clone();
                wide[5][0] = 1;
                let words = crate::encode_colours_with(&wide, codec).unwrap().words;
                assert!(EncodedNormals::from_words(codec.id(), n, words).is_err(), "{codec:?}");
            }
        }
        let raw = EncodedNormals::new(&distinct);
        assert!(EncodedNormals::from_words(NORMALS_RAW16, 303, raw.words().to_vec()).is_err(), "length");
        let mut padded = raw.words().to_vec();
        *padded.last_mut().unwrap() |= 1 << 20;
        assert!(EncodedNormals::from_words(NORMALS_RAW16, 301, padded).is_err(), "padding");
        assert!(EncodedNormals::from_words(9, 301, raw.words().to_vec()).is_err(), "codec");
    }

    #[test]
    fn a_cubes_vertex_normals_point_out_along_the_diagonals() {
        let p: Vec<[f32; 3]> = (0..8).map(|i| [(i & 1) as f32, (i >> 1 & 1) as f32, (i >> 2 & 1) as f32]).collect();
        // Outward-wound faces of the unit cube.
        let quads = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]];
        let tris = quads.iter().flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]]).collect();
        let mesh = Mesh::from_parts("cube", p, tris).unwrap();
        for (i, n) in vertex_normals(&mesh).iter().enumerate() {
            // Each corner sums its three faces' normals, weighted by the triangles it is in.
            for (a, &c) in n.iter().enumerate() {
                let outward = if i >> a & 1 == 1 { 1.0 } else { -1.0 };
                assert!(c * outward > 0.0, "vertex {i}: {n:?}");
            }
        }
    }
}
