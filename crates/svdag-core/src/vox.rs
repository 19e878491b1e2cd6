//! MagicaVoxel `.vox` export (issue 12). A `.vox` file is `VOX ` and version 150, then one `MAIN`
//! chunk whose children are, per model, a `SIZE` chunk (its extent, at most 256 a side) and an
//! `XYZI` chunk (its voxels as `x, y, z, colour index` bytes), then the scene graph that places
//! the models (`nTRN` transforms with a `_t` translation, one `nGRP` group, an `nSHP` shape per
//! model), then the 256-entry `RGBA` palette (entry `i` is colour index `i + 1`). Every chunk is
//! its 4-byte id, its content's and its children's byte counts (`u32`, little-endian), the content
//! and the children.
//!
//! Grids up to 256³ are one model; deeper ones, up to [`VOX_MAX_DEPTH`], are cut into 256³
//! models placed side by side (empty ones left out). MagicaVoxel's `z` is up, ours `y`: voxel
//! `(x, y, z)` is written at `(x, 2^D − 1 − z, y)`, a rotation (not a mirror) of the grid.
//! Colours, when the model has them, become the palette: exact when there are at most 255
//! distinct colours, else the 255 colours of a median cut (each voxel the mean of its box);
//! without colours every voxel is index 1, a light grey.

use crate::{Depth, EncodedColours, Error, Result, VoxelSet, morton};
use rustc_hash::FxHashMap;
use std::path::Path;

/// The deepest grid a `.vox` export writes: 8³ models of 256³, a 2048³ scene (MagicaVoxel's
/// world extent).
pub const VOX_MAX_DEPTH: u32 = 11;

/// A model's extent a side (MagicaVoxel's limit).
const MODEL_SIDE: u32 = 256;

/// The grey of a colourless export.
const GREY: [u8; 3] = [200, 200, 200];

/// The palette (at most 255 colours) and each distinct colour's index into it.
struct Palette {
    colours: Vec<[u8; 3]>,
    index: FxHashMap<[u8; 3], u8>,
}

impl Palette {
    /// The palette of `voxel_colours` (see the module's rule).
    fn of(voxel_colours: &[[u8; 3]]) -> Palette {
        let mut counts: FxHashMap<[u8; 3], u64> = FxHashMap::default();
        for &c in voxel_colours {
            *counts.entry(c).or_default() += 1;
        }
        let mut distinct: Vec<([u8; 3], u64)> = counts.into_iter().collect();
        distinct.sort_unstable();
        let boxes = median_cut(distinct, 255);
        let mut colours = Vec::with_capacity(boxes.len());
        let mut index = FxHashMap::default();
        for (i, b) in boxes.iter().enumerate() {
            let weight: u64 = b.iter().map(|&(_, n)| n).sum();
            let mean = [0, 1, 2].map(|k| {
                let sum: u64 = b.iter().map(|&(c, n)| u64::from(c[k]) * n).sum();
                ((sum + weight / 2) / weight) as u8
            });
            colours.push(mean);
            for &(c, _) in b {
                index.insert(c, i as u8);
            }
        }
        Palette { colours, index }
    }

    /// The colour index (1-based, as in the file) of `c`.
    fn index_of(&self, c: [u8; 3]) -> u8 {
        self.index[&c] + 1
    }
}

/// Splits weighted colours into at most `max` boxes: while there are fewer than `max`, the box
/// with the widest channel range (the first such) is split at the weighted median of that
/// channel. Boxes of one colour are never split, so `max` distinct colours or fewer come out
/// exact.
fn median_cut(colours: Vec<([u8; 3], u64)>, max: usize) -> Vec<Vec<([u8; 3], u64)>> {
    // A box's widest channel and its range (the first channel among equals), kept beside it.
    let widest = |b: &[([u8; 3], u64)]| {
        let range = |k: usize| {
            let (lo, hi) = b.iter().fold((255u8, 0u8), |(lo, hi), (c, _)| (lo.min(c[k]), hi.max(c[k])));
            hi.saturating_sub(lo)
        };
        (0..3).map(|k| (range(k), k)).max_by_key(|&(r, k)| (r, 3 - k)).expect("three channels")
    };
    if colours.is_empty() {
        return Vec::new();
    }
    let mut boxes = vec![(widest(&colours), colours)];
    while boxes.len() < max {
        let Some(i) = (0..boxes.len()).filter(|&i| boxes[i].0.0 > 0).max_by_key(|&i| (boxes[i].0.0, usize::MAX - i))
        else {
            break;
        };
        let ((_, k), mut b) = boxes.remove(i);
        b.sort_unstable_by_key(|&(c, _)| (c[k], c));
        let total: u64 = b.iter().map(|&(_, n)| n).sum();
        // The first colour past half the weight starts the upper box; both halves stay non-empty.
        let cut = b
            .iter()
            .scan(0, |seen, &(_, n)| {
                *seen += n;
                Some(*seen)
            })
            .position(|seen| 2 * seen >= total)
            .map_or(b.len() - 1, |j| j + 1)
            .clamp(1, b.len() - 1);
        let upper = b.split_off(cut);
        boxes.insert(i, (widest(&upper), upper));
        boxes.insert(i, (widest(&b), b));
    }
    boxes.into_iter().map(|(_, b)| b).collect()
}

/// Appends a chunk: its id, content and children sizes, content, children.
fn chunk(out: &mut Vec<u8>, id: &[u8; 4], content: &[u8], children: &[u8]) {
    out.extend(id);
    out.extend((content.len() as u32).to_le_bytes());
    out.extend((children.len() as u32).to_le_bytes());
    out.extend(content);
    out.extend(children);
}

/// A `.vox` dictionary: a count, then key and value strings (each a `u32` length and bytes).
fn dict(pairs: &[(&str, &str)]) -> Vec<u8> {
    let mut out = (pairs.len() as u32).to_le_bytes().to_vec();
    for s in pairs.iter().flat_map(|(k, v)| [k, v]) {
        out.extend((s.len() as u32).to_le_bytes());
        out.extend(s.as_bytes());
    }
    out
}

/// Appends the `i32`s of `values`.
fn ints(out: &mut Vec<u8>, values: &[i32]) {
    for v in values {
        out.extend(v.to_le_bytes());
    }
}

/// Writes `voxels` (with `colours`, in voxel order, when given) to `path` as a MagicaVoxel `.vox`
/// (atomically). Refused past [`VOX_MAX_DEPTH`] with [`Error::TooLargeForExport`];
/// [`Error::ColourCount`] when `colours` does not have one colour a voxel.
pub fn export_vox(voxels: &VoxelSet, colours: Option<&EncodedColours>, path: impl AsRef<Path>) -> Result<()> {
    let depth: Depth = voxels.depth();
    if depth.get() > VOX_MAX_DEPTH {
        return Err(Error::TooLargeForExport {
            format: "a MagicaVoxel .vox",
            depth: depth.get(),
            max_depth: VOX_MAX_DEPTH,
        });
    }
    let voxel_colours = match colours {
        Some(c) if c.voxels != voxels.len() as u64 => {
            return Err(Error::ColourCount { colours: c.voxels, voxels: voxels.len() as u64 });
        }
        Some(c) => c.decode(),
        None => Vec::new(),
    };
    let palette = Palette::of(&voxel_colours);
    let g = depth.grid() as u32;
    let side = g.min(MODEL_SIDE);
    let tiles = g / side; // models a side
    // Each model's voxels, models in (x, y, z) order of MagicaVoxel's axes.
    let mut models: Vec<Vec<[u8; 4]>> = vec![Vec::new(); (tiles * tiles * tiles) as usize];
    for (i, &code) in voxels.codes().iter().enumerate() {
        let [x, y, z] = morton::decode(code);
        let p = [x, g - 1 - z, y];
        let t = p.map(|c| c / side);
        let index = voxel_colours.get(i).map_or(1, |&c| palette.index_of(c));
        models[((t[2] * tiles + t[1]) * tiles + t[0]) as usize].push([
            (p[0] % side) as u8,
            (p[1] % side) as u8,
            (p[2] % side) as u8,
            index,
        ]);
    }
    let mut placed: Vec<([u32; 3], Vec<[u8; 4]>)> = models
        .into_iter()
        .enumerate()
        .filter(|(_, m)| !m.is_empty())
        .map(|(i, m)| {
            let i = i as u32;
            ([i % tiles, i / tiles % tiles, i / (tiles * tiles)], m)
        })
        .collect();
    if placed.is_empty() {
        // An empty grid is one empty model (a file without models is not a scene).
        placed.push(([0; 3], Vec::new()));
    }

    let mut children = Vec::new();
    for (_, m) in &placed {
        let mut size = Vec::new();
        ints(&mut size, &[side as i32; 3]);
        chunk(&mut children, b"SIZE", &size, &[]);
        let mut xyzi = (m.len() as u32).to_le_bytes().to_vec();
        xyzi.extend(m.iter().flatten());
        chunk(&mut children, b"XYZI", &xyzi, &[]);
    }
    // The scene: root transform 0 → group 1 → per model a transform 2 + 2i → shape 3 + 2i.
    let mut node = Vec::new();
    ints(&mut node, &[0]);
    node.extend(dict(&[]));
    ints(&mut node, &[1, -1, -1, 1]);
    node.extend(dict(&[]));
    chunk(&mut children, b"nTRN", &node, &[]);
    let mut group = Vec::new();
    ints(&mut group, &[1]);
    group.extend(dict(&[]));
    ints(&mut group, &[placed.len() as i32]);
    ints(&mut group, &(0..placed.len() as i32).map(|i| 2 + 2 * i).collect::<Vec<_>>());
    chunk(&mut children, b"nGRP", &group, &[]);
    let half = (g / 2) as i64;
    for (i, (t, _)) in placed.iter().enumerate() {
        let i = i as i32;
        // `_t` places a model's centre; the whole scene is centred on the origin.
        let centre = t.map(|c| i64::from(c * side + side / 2) - half);
        let translation = format!("{} {} {}", centre[0], centre[1], centre[2]);
        let mut node = Vec::new();
        ints(&mut node, &[2 + 2 * i]);
        node.extend(dict(&[]));
        ints(&mut node, &[3 + 2 * i, -1, 0, 1]);
        node.extend(dict(&[("_t", &translation)]));
        chunk(&mut children, b"nTRN", &node, &[]);
        let mut shape = Vec::new();
        ints(&mut shape, &[3 + 2 * i]);
        shape.extend(dict(&[]));
        ints(&mut shape, &[1, i]);
        shape.extend(dict(&[]));
        chunk(&mut children, b"nSHP", &shape, &[]);
    }
    let mut rgba = Vec::with_capacity(1024);
    for i in 0..256 {
        let c = if palette.colours.is_empty() { GREY } else { palette.colours.get(i).copied().unwrap_or([0; 3]) };
        rgba.extend([c[0], c[1], c[2], 255]);
    }
    chunk(&mut children, b"RGBA", &rgba, &[]);

    let mut file = b"VOX ".to_vec();
    file.extend(150u32.to_le_bytes());
    chunk(&mut file, b"MAIN", &[], &children);
    crate::fsutil::write_atomically(path, |w| w.write_all(&file))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::encode_colours;

    /// A model as read: its translation, size and voxels.
    type ReadModel = ([i64; 3], [u32; 3], Vec<[u8; 4]>);

    /// What a reader sees in a `.vox` file: its models and the palette.
    struct Read {
        models: Vec<ReadModel>,
        palette: Vec<[u8; 4]>,
    }

    fn u32_at(b: &[u8], at: usize) -> u32 {
        u32::from_le_bytes(b[at..at + 4].try_into().unwrap())
    }

    /// An independent reader: walks the chunks, follows each shape's transform.
    fn read(path: &Path) -> Read {
        let b = std::fs::read(path).unwrap();
        assert_eq!(&b[..4], b"VOX ");
        assert_eq!(u32_at(&b, 4), 150);
        assert_eq!(&b[8..12], b"MAIN");
        assert_eq!(u32_at(&b, 16) as usize, b.len() - 20, "MAIN's children fill the file");
        let (mut sizes, mut xyzis, mut palette) = (Vec::new(), Vec::new(), Vec::new());
        let mut transforms: FxHashMap<i32, (i32, [i64; 3])> = FxHashMap::default();
        let mut shapes: FxHashMap<i32, i32> = FxHashMap::default();
        let mut at = 20;
        while at < b.len() {
            let id = &b[at..at + 4];
            let n = u32_at(&b, at + 4) as usize;
            let c = &b[at + 12..at + 12 + n];
            let string = |at: &mut usize| {
                let len = u32_at(c, *at) as usize;
                *at += 4 + len;
                String::from_utf8(c[*at - len..*at].to_vec()).unwrap()
            };
            let dict = |at: &mut usize| {
                let count = u32_at(c, *at);
                *at += 4;
                (0..count).map(|_| (string(at), string(at))).collect::<Vec<_>>()
            };
            match id {
                b"SIZE" => sizes.push([0, 4, 8].map(|k| u32_at(c, k))),
                b"XYZI" => {
                    let count = u32_at(c, 0) as usize;
                    assert_eq!(c.len(), 4 + 4 * count);
                    xyzis.push(c[4..].chunks_exact(4).map(|v| [v[0], v[1], v[2], v[3]]).collect::<Vec<_>>());
                }
                b"nTRN" => {
                    let node = u32_at(c, 0) as i32;
                    let mut p = 4;
                    dict(&mut p);
                    let child = u32_at(c, p) as i32;
                    let frames = u32_at(c, p + 12);
                    assert_eq!(frames, 1);
                    p += 16;
                    let t = dict(&mut p).into_iter().find(|(k, _)| k == "_t").map_or([0; 3], |(_, v)| {
                        let v: Vec<i64> = v.split(' ').map(|s| s.parse().unwrap()).collect();
                        [v[0], v[1], v[2]]
                    });
                    transforms.insert(child, (node, t));
                }
                b"nSHP" => {
                    let node = u32_at(c, 0) as i32;
                    let mut p = 4;
                    dict(&mut p);
                    assert_eq!(u32_at(c, p), 1);
                    shapes.insert(u32_at(c, p + 4) as i32, node);
                }
                b"RGBA" => palette = c.chunks_exact(4).map(|v| [v[0], v[1], v[2], v[3]]).collect(),
                b"nGRP" => {}
                other => panic!("unexpected chunk {other:?}"),
            }
            at += 12 + n + u32_at(&b, at + 8) as usize;
        }
        assert_eq!(sizes.len(), xyzis.len());
        let models = sizes
            .into_iter()
            .zip(xyzis)
            .enumerate()
            .map(|(i, (size, v))| (transforms[&shapes[&(i as i32)]].1, size, v))
            .collect();
        Read { models, palette }
    }

    /// The voxels of a read file back in our grid coordinates (undoing the scene's centring and
    /// the z-up rotation), with each voxel's palette colour.
    fn voxels_of(r: &Read, g: u32) -> Vec<([u32; 3], [u8; 3])> {
        let mut out = Vec::new();
        for (t, size, vs) in &r.models {
            for v in vs {
                let p = [0, 1, 2].map(|k| (t[k] - i64::from(size[k] / 2) + i64::from(v[k]) + i64::from(g / 2)) as u32);
                let c = r.palette[usize::from(v[3]) - 1];
                out.push(([p[0], p[2], g - 1 - p[1]], [c[0], c[1], c[2]]));
            }
        }
        out.sort_unstable();
        out
    }

    fn set(depth: u32, points: &[[u32; 3]]) -> VoxelSet {
        VoxelSet::from_unsorted(
            Depth::new(depth).unwrap(),
            points.iter().map(|&[x, y, z]| morton::encode(x, y, z)).collect(),
        )
        .unwrap()
    }

    #[test]
    fn one_model_keeps_voxels_and_exact_colours() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("v.vox");
        let points = [[0, 0, 0], [1, 2, 3], [7, 7, 7], [0, 7, 0], [5, 0, 2]];
        let voxels = set(3, &points);
        let colours: Vec<[u8; 3]> = (0..5).map(|i| [i * 40, 255 - i * 3, 7]).collect();
        export_vox(&voxels, Some(&encode_colours(&colours)), &path).unwrap();
        let r = read(&path);
        assert_eq!(r.models.len(), 1);
        assert_eq!(r.models[0].1, [8, 8, 8]);
        let mut want: Vec<([u32; 3], [u8; 3])> =
            voxels.codes().iter().map(|&c| morton::decode(c)).zip(colours.iter().copied()).collect();
        want.sort_unstable();
        assert_eq!(voxels_of(&r, 8), want);
        // Colourless: every voxel the grey.
        export_vox(&voxels, None, &path).unwrap();
        assert!(voxels_of(&read(&path), 8).iter().all(|(_, c)| *c == GREY));
    }

    #[test]
    fn deep_grids_split_into_placed_models() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("v.vox");
        let g = 1024;
        let points = [[0, 0, 0], [255, 255, 255], [256, 0, 0], [1023, 1023, 1023], [300, 700, 900], [0, 1023, 5]];
        let voxels = set(10, &points);
        export_vox(&voxels, None, &path).unwrap();
        let r = read(&path);
        assert!(r.models.iter().all(|(_, size, v)| *size == [256; 3] && !v.is_empty()));
        assert_eq!(r.models.len(), 5, "(0,0,0) and (255,255,255) share a model");
        let got: Vec<[u32; 3]> = voxels_of(&r, g).into_iter().map(|(p, _)| p).collect();
        let mut want = points.to_vec();
        want.sort_unstable();
        assert_eq!(got, want);
        let deep = set(12, &[[0, 0, 0]]);
        assert!(matches!(export_vox(&deep, None, &path), Err(Error::TooLargeForExport { .. })));
        let wrong = encode_colours(&[[1, 2, 3]]);
        assert!(matches!(export_vox(&voxels, Some(&wrong), &path), Err(Error::ColourCount { .. })));
        export_vox(&set(3, &[]), None, &path).unwrap();
        assert_eq!(read(&path).models.len(), 1, "an empty grid is one empty model");
    }

    #[test]
    fn many_colours_get_a_median_cut_palette() {
        let colours: Vec<[u8; 3]> =
            (0..4096u32).map(|i| [(i % 16 * 16) as u8, (i / 16 % 16 * 16) as u8, (i / 256 * 16) as u8]).collect();
        let p = Palette::of(&colours);
        assert_eq!(p.colours.len(), 255);
        // Each colour maps to a palette entry close to it (16 levels a channel cut into ~6).
        for &c in &colours {
            let q = p.colours[usize::from(p.index_of(c) - 1)];
            assert!((0..3).all(|k| c[k].abs_diff(q[k]) <= 40), "{c:?} → {q:?}");
        }
        let few = Palette::of(&[[1, 1, 1], [9, 9, 9], [1, 1, 1]]);
        assert_eq!(few.colours, vec![[1, 1, 1], [9, 9, 9]]);
    }
}
