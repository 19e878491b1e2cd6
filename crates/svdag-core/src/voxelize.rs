//! Conservative surface voxelization: every grid cell that a triangle touches, exactly.
//!
//! - **Grid frame**: the world-space cube that the `2^D` grid spans. [`GridFrame::enclosing`] makes
//!   it the way ooc_svo_builder does — the mesh's bounding box, padded equally on both sides of the
//!   shorter axes to a cube, tight on the longest axis, no margin — so that a mesh voxelized here and
//!   there gives the same voxel set.
//! - **Overlap test**: a cell (a closed unit box in grid units) is filled when the triangle
//!   intersects it: the exact triangle/box test in the form of Schwarz & Seidel (2010), i.e. the
//!   triangle's plane crosses the box and, in each of the three axis-aligned projections, the box's
//!   projection meets the triangle's (the 13 separating axes). The candidate cells of a triangle are
//!   those from `floor(min)` to `floor(max)` of its grid-space bounds, clamped to the grid, as in
//!   ooc_svo_builder (a vertex on the grid's max face lands in the last cell).
//! - **Sub-cubes**: the grid is split into Morton-ordered sub-cubes of at most 128³ cells; each
//!   triangle is binned into the sub-cubes its bounds overlap, each sub-cube is rasterised into a
//!   small bitmap indexed by local Morton code (so it is read out already sorted), on all cores.
//!   Nothing of the size of the whole grid is ever allocated.

use crate::mesh::{Appearance, Bounds, Mesh};
use crate::progress::{Progress, Stage};
use crate::{Depth, Error, Result, VoxelSet, morton};
use rayon::prelude::*;

/// The world-space cube the voxel grid spans: `origin` is the corner of cell `(0, 0, 0)`, `side`
/// the cube's edge length, so cell `c` covers `origin + side * [c, c + 1) / 2^D`.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GridFrame {
    /// World position of the grid's minimum corner.
    pub origin: [f64; 3],
    /// World length of the cube's side.
    pub side: f64,
}

impl GridFrame {
    /// The unit cube `[0, 1]³`, for structures with no world placement (such as `.octree` input).
    pub const UNIT: GridFrame = GridFrame { origin: [0.0; 3], side: 1.0 };

    /// The cube of ooc_svo_builder around `bounds`: tight on the longest axis, the others padded
    /// equally on both sides. Computed in `f32` as the peer does, so the grids line up.
    pub fn enclosing(bounds: &Bounds) -> GridFrame {
        let len = [0, 1, 2].map(|k| bounds.max[k] - bounds.min[k]);
        let longest = len[0].max(len[1]).max(len[2]);
        let mut origin = [0f64; 3];
        for k in 0..3 {
            let min = if len[k] == longest { bounds.min[k] } else { bounds.min[k] - (longest - len[k]) / 2.0 };
            origin[k] = f64::from(min);
        }
        if !(longest.is_finite() && origin.iter().all(|o| o.is_finite())) {
            // Extents past f32's range (finite positions near ±3.4e38): the same frame in f64,
            // which holds them. (Every other mesh keeps the f32 arithmetic its figures were
            // checked with.)
            return Self::enclosing_f64(bounds);
        }
        // A mesh collapsed to a point still gets a grid (every vertex in cell 0).
        let side = if longest > 0.0 { f64::from(longest) } else { 1.0 };
        GridFrame { origin, side }
    }

    fn enclosing_f64(bounds: &Bounds) -> GridFrame {
        let (min, max) = (bounds.min.map(f64::from), bounds.max.map(f64::from));
        let len = [0, 1, 2].map(|k| max[k] - min[k]);
        let longest = len[0].max(len[1]).max(len[2]);
        let origin = [0, 1, 2].map(|k| if len[k] == longest { min[k] } else { min[k] - (longest - len[k]) / 2.0 });
        GridFrame { origin, side: if longest > 0.0 { longest } else { 1.0 } }
    }

    /// The grid around `bounds` whose cells are `voxel_size` wide (issue 12): the origin is the
    /// box's minimum corner snapped down to a multiple of `voxel_size` on each axis, and the depth
    /// the smallest (from [`Depth::MIN`]) whose `voxel_size × 2^D` reaches the box's maximum on
    /// every axis, so that any meshes voxelized with the same voxel size line up voxel for voxel
    /// (their cells lie on one lattice). [`Error::BadGridFrame`] for a size that is not finite and
    /// positive or a box that is not finite; [`Error::DepthOutOfRange`] past [`Depth::MAX`].
    ///
    /// ```
    /// use svdag_core::{Bounds, GridFrame};
    /// let b = Bounds { min: [0.25, -1.0, 0.0], max: [2.0, 0.5, 0.75] };
    /// let (frame, depth) = GridFrame::with_voxel_size(&b, 0.5)?;
    /// // 4 cells along x (the longest reach from the snapped origin): a 2^2 grid.
    /// assert_eq!((frame.origin, frame.side, depth.get()), ([0.0, -1.0, 0.0], 2.0, 2));
    /// # Ok::<(), svdag_core::Error>(())
    /// ```
    pub fn with_voxel_size(bounds: &Bounds, voxel_size: f64) -> Result<(GridFrame, Depth)> {
        if !(voxel_size.is_finite() && voxel_size > 0.0) {
            return Err(Error::BadGridFrame { why: "the voxel size must be a finite positive number" });
        }
        let (min, max) = (bounds.min.map(f64::from), bounds.max.map(f64::from));
        if !min.iter().chain(&max).all(|c| c.is_finite()) || (0..3).any(|k| max[k] < min[k]) {
            return Err(Error::BadGridFrame { why: "the box must be finite, its minimum at or below its maximum" });
        }
        let origin = min.map(|m| (m / voxel_size).floor() * voxel_size);
        let cells = (0..3).map(|k| (max[k] - origin[k]) / voxel_size).fold(1.0f64, f64::max);
        let mut d = Depth::MIN;
        while ((1u64 << d) as f64) < cells {
            d += 1;
            if d > Depth::MAX {
                return Err(Error::DepthOutOfRange { depth: cells.log2().ceil().min(f64::from(u32::MAX)) as u32 });
            }
        }
        let depth = Depth::new(d)?;
        Ok((GridFrame { origin, side: voxel_size * depth.grid() as f64 }, depth))
    }

    /// The world edge length of one cell at `depth`.
    pub fn voxel_size(&self, depth: Depth) -> f64 {
        self.side / depth.grid() as f64
    }

    /// A world position in grid units (cells) at `depth`.
    pub fn to_grid(&self, depth: Depth, p: [f32; 3]) -> [f64; 3] {
        let scale = depth.grid() as f64 / self.side;
        [0, 1, 2].map(|k| (f64::from(p[k]) - self.origin[k]) * scale)
    }

    /// The voxel of the `2^depth` grid that contains world position `p`, or `None` outside the
    /// grid. Cells are half-open, `[c, c + 1)`, except that the grid's maximum faces belong to the
    /// last cell, as in the voxelizer (a vertex there lands in the last cell).
    ///
    /// ```
    /// use svdag_core::{Depth, GridFrame};
    /// let frame = GridFrame { origin: [-1.0, -1.0, -1.0], side: 2.0 };
    /// let depth = Depth::new(3)?; // an 8³ grid of cells 0.25 wide
    /// assert_eq!(frame.voxel_at(depth, [0.0, -1.0, 0.99]), Some([4, 0, 7]));
    /// assert_eq!(frame.voxel_at(depth, [1.0, 1.0, 1.0]), Some([7, 7, 7]));
    /// assert_eq!(frame.voxel_at(depth, [1.01, 0.0, 0.0]), None);
    /// # Ok::<(), svdag_core::Error>(())
    /// ```
    pub fn voxel_at(&self, depth: Depth, p: [f64; 3]) -> Option<[u32; 3]> {
        let grid = depth.grid() as f64;
        let scale = grid / self.side;
        let mut out = [0u32; 3];
        for k in 0..3 {
            let g = (p[k] - self.origin[k]) * scale;
            if !(0.0..=grid).contains(&g) {
                return None;
            }
            out[k] = (g.floor() as u64).min(depth.grid() - 1) as u32;
        }
        Some(out)
    }
}

/// Sub-cube side, as a power of two: 128³ cells, a 256 KiB bitmap.
const SUBCUBE_BITS: u32 = 7;

/// Voxelizes a mesh into the grid `frame` at `depth`. Reports [`Stage::Voxelize`] progress per
/// sub-cube and stops with [`Error::Cancelled`] when `progress` asks.
///
/// ```
/// use svdag_core::{Depth, GridFrame, Mesh, NoProgress, voxelize};
/// // One triangle across the z = 0 face of the unit cube sets the cells it touches there.
/// let mesh = Mesh::from_parts("t", vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], vec![[0, 1, 2]])?;
/// let voxels = voxelize(&mesh, &GridFrame::UNIT, Depth::new(3)?, &NoProgress)?;
/// // Closed cells (i, j, 0) with i + j <= 8: 64 of the 8×8 minus the 21 beyond the diagonal.
/// assert_eq!(voxels.len(), 43);
/// # Ok::<(), svdag_core::Error>(())
/// ```
pub fn voxelize(mesh: &Mesh, frame: &GridFrame, depth: Depth, progress: &dyn Progress) -> Result<VoxelSet> {
    let binned = Binned::new(mesh, frame, depth);
    progress.begin(Stage::Voxelize, binned.cell_count() as u64);
    let codes = binned.rasterize(0..binned.cell_count(), progress)?;
    progress.finish(Stage::Voxelize);
    VoxelSet::from_sorted(depth, codes)
}

/// [`voxelize`] with each voxel's colour (issue 11), in the voxel set's order (ascending Morton
/// code, the order a DAG's voxels are counted in): the 8-bit sRGB colour of the mesh's surface at
/// the point **closest to the voxel's centre** over the triangles that overlap the voxel (ties in
/// distance, rounded to `f32`, go to the lower triangle index), the surface colour being
/// [`Appearance::colour`] there. Every voxel's colour depends only on the mesh, so it is the same
/// for any thread count and on the streaming path.
/// A mesh without an
/// [`Appearance`] gives white voxels.
///
/// ```
/// use svdag_core::{Appearance, Depth, GridFrame, Material, Mesh, NoProgress, voxelize_coloured};
/// let mut mesh = Mesh::from_parts("t", vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], vec![[0, 1, 2]])?;
/// mesh.appearance = Some(Appearance {
///     materials: vec![Material { base: [1.0, 0.0, 0.0, 1.0], texture: None }],
///     triangle_materials: vec![0],
///     ..Default::default()
/// });
/// let (voxels, colours) = voxelize_coloured(&mesh, &GridFrame::UNIT, Depth::new(3)?, &NoProgress)?;
/// assert_eq!((voxels.len(), colours.len()), (43, 43));
/// assert!(colours.iter().all(|&c| c == [255, 0, 0]));
/// # Ok::<(), svdag_core::Error>(())
/// ```
pub fn voxelize_coloured(
    mesh: &Mesh,
    frame: &GridFrame,
    depth: Depth,
    progress: &dyn Progress,
) -> Result<(VoxelSet, Vec<[u8; 3]>)> {
    let appearance = appearance_or_white(mesh);
    voxelize_attributed(mesh, frame, depth, progress, |t, bary| appearance.colour(t, bary))
}

/// [`voxelize_coloured`] with each voxel's normal too: the mesh's smooth normal at the same
/// surface point (the barycentric blend of its triangle's [vertex normals](crate::vertex_normals);
/// the face normal where they cancel), as a 16-bit octahedral code
/// ([`encode_normal`](crate::encode_normal)). One pass: the closest point is found once for both.
pub fn voxelize_with_normals(
    mesh: &Mesh,
    frame: &GridFrame,
    depth: Depth,
    progress: &dyn Progress,
) -> Result<(VoxelSet, Vec<[u8; 3]>, Vec<u16>)> {
    let appearance = appearance_or_white(mesh);
    let smooth = smooth_normals(mesh);
    let (voxels, both) =
        voxelize_attributed(mesh, frame, depth, progress, |t, bary| (appearance.colour(t, bary), smooth(t, bary)))?;
    let (colours, normals) = both.into_iter().unzip();
    Ok((voxels, colours, normals))
}

/// [`voxelize_with_normals`] without the colours: each voxel's smooth normal as a 16-bit
/// octahedral code, in the voxel set's order.
pub fn voxelize_normals(
    mesh: &Mesh,
    frame: &GridFrame,
    depth: Depth,
    progress: &dyn Progress,
) -> Result<(VoxelSet, Vec<u16>)> {
    voxelize_attributed(mesh, frame, depth, progress, smooth_normals(mesh))
}

/// [`voxelize`] with `attribute(triangle, barycentric coordinates)` of each voxel's closest
/// surface point, in the voxel set's order: what the coloured and normal voxelizations share.
fn voxelize_attributed<T: Copy + Send>(
    mesh: &Mesh,
    frame: &GridFrame,
    depth: Depth,
    progress: &dyn Progress,
    attribute: impl Fn(usize, [f64; 3]) -> T + Sync,
) -> Result<(VoxelSet, Vec<T>)> {
    let binned = Binned::new(mesh, frame, depth);
    progress.begin(Stage::Voxelize, binned.cell_count() as u64);
    let (codes, values) = binned.rasterize_attributed(0..binned.cell_count(), progress, attribute)?;
    progress.finish(Stage::Voxelize);
    Ok((VoxelSet::from_sorted(depth, codes)?, values))
}

/// The octahedral code of the mesh's smooth normal at a point of a triangle (its barycentric
/// coordinates): the blend of the triangle's vertex normals, or its face normal where they cancel.
pub(crate) fn smooth_normals(mesh: &Mesh) -> impl Fn(usize, [f64; 3]) -> u16 + Sync + '_ {
    let vertex = crate::normals::vertex_normals(mesh);
    move |t, bary| {
        let tri = mesh.triangles[t];
        let n = [0, 1, 2].map(|k| (0..3).map(|c| bary[c] * vertex[tri[c] as usize][k]).sum::<f64>());
        if n.iter().any(|&x| x != 0.0) {
            return crate::normals::encode_normal(n);
        }
        crate::normals::encode_normal(crate::normals::face_normal(mesh, tri))
    }
}

/// The mesh's appearance, or plain white for a mesh without one.
pub(crate) fn appearance_or_white(mesh: &Mesh) -> std::borrow::Cow<'_, Appearance> {
    match &mesh.appearance {
        Some(a) => std::borrow::Cow::Borrowed(a),
        None => std::borrow::Cow::Owned(Appearance {
            materials: vec![crate::mesh::Material::default()],
            triangle_materials: vec![0; mesh.triangles.len()],
            ..Default::default()
        }),
    }
}

/// The best-triangle key of a voxel met by one triangle so far, its distance not measured (above
/// every measured key, whose high half is a finite `f32`'s bits, below the empty `u64::MAX`).
const UNMEASURED: u64 = 0xffff_fffe << 32;

/// A mesh's triangles in grid units, binned into the Morton-ordered sub-cubes ("cells" of
/// `2^cell_bits` voxels a side) that their candidate cells overlap. Cells can then be rasterised
/// in any contiguous run — all of them, or those of one aligned region for streaming builds.
pub(crate) struct Binned {
    cell_bits: u32,
    grid_max: u32,
    tris: Vec<[[f64; 3]; 3]>,
    /// `(cell code, triangle)`, sorted.
    pairs: Vec<(u64, u32)>,
    /// The runs of `pairs` of each non-empty cell, in Morton order.
    groups: Vec<std::ops::Range<usize>>,
}

impl Binned {
    /// Bins the mesh's triangles at `depth`.
    pub(crate) fn new(mesh: &Mesh, frame: &GridFrame, depth: Depth) -> Binned {
        let s = depth.get().min(SUBCUBE_BITS);
        let grid_max = (depth.grid() - 1) as u32;
        let tris: Vec<[[f64; 3]; 3]> =
            mesh.triangles.par_iter().map(|t| t.map(|i| frame.to_grid(depth, mesh.positions[i as usize]))).collect();
        let mut pairs: Vec<(u64, u32)> = tris
            .par_iter()
            .enumerate()
            .flat_map_iter(|(i, v)| {
                let (lo, hi) = cell_bounds(v, grid_max);
                let (lo, hi) = (lo.map(|c| c >> s), hi.map(|c| c >> s));
                let mut out = Vec::new();
                for z in lo[2]..=hi[2] {
                    for y in lo[1]..=hi[1] {
                        for x in lo[0]..=hi[0] {
                            out.push((morton::encode(x, y, z), i as u32));
                        }
                    }
                }
                out.into_iter()
            })
            .collect();
        pairs.par_sort_unstable();
        let mut groups: Vec<std::ops::Range<usize>> = Vec::new();
        let mut start = 0;
        for i in 1..=pairs.len() {
            if i == pairs.len() || pairs[i].0 != pairs[start].0 {
                groups.push(start..i);
                start = i;
            }
        }
        Binned { cell_bits: s, grid_max, tris, pairs, groups }
    }

    /// Number of non-empty cells.
    pub(crate) fn cell_count(&self) -> usize {
        self.groups.len()
    }

    /// Side of a cell, as a power of two.
    pub(crate) fn cell_bits(&self) -> u32 {
        self.cell_bits
    }

    /// The Morton code (at the cells' level) of non-empty cell `i`.
    pub(crate) fn cell_code(&self, i: usize) -> u64 {
        self.pairs[self.groups[i].start].0
    }

    /// The sorted voxel Morton codes of the cells `cells` (indices into the non-empty cells), on
    /// all cores; one [`Progress::advance`] per cell.
    pub(crate) fn rasterize(&self, cells: std::ops::Range<usize>, progress: &dyn Progress) -> Result<Vec<u64>> {
        let s = self.cell_bits;
        let words = 1usize << (3 * s - 6);
        let local_bits = 3 * s;
        let parts: Vec<Result<Vec<u64>>> = self.groups[cells]
            .par_iter()
            .map_init(
                || vec![0u64; words],
                |bitmap, range| {
                    if progress.cancelled() {
                        return Err(Error::Cancelled);
                    }
                    let (sub, origin, last) = self.subcube(range.start);
                    for &(_, t) in &self.pairs[range.clone()] {
                        rasterize(&self.tris[t as usize], self.grid_max, origin, last, |code, _| {
                            bitmap[(code >> 6) as usize] |= 1 << (code & 63);
                        });
                    }
                    let base = sub << local_bits;
                    let mut out = Vec::new();
                    for (wi, word) in bitmap.iter_mut().enumerate() {
                        let mut m = *word;
                        while m != 0 {
                            out.push(base | (wi as u64) << 6 | u64::from(m.trailing_zeros()));
                            m &= m - 1;
                        }
                        *word = 0;
                    }
                    progress.advance(1);
                    Ok(out)
                },
            )
            .collect();
        let parts = parts.into_iter().map(|p| p.map(|c| (c, Vec::<()>::new()))).collect();
        concat(parts).map(|(codes, _)| codes)
    }

    /// The Morton code, first and last cell of the sub-cube of `pairs[first]`.
    fn subcube(&self, first: usize) -> (u64, [u32; 3], [u32; 3]) {
        let s = self.cell_bits;
        let sub = self.pairs[first].0;
        let [sx, sy, sz] = morton::decode(sub);
        let origin = [sx << s, sy << s, sz << s];
        (sub, origin, origin.map(|o| o + (1 << s) - 1))
    }
}

/// The sub-cubes' codes (and colours) in order, or the first error (a cancellation).
fn concat<T: Copy>(parts: Vec<Result<(Vec<u64>, Vec<T>)>>) -> Result<(Vec<u64>, Vec<T>)> {
    let mut totals = (0, 0);
    for p in &parts {
        let (c, k) = p.as_ref().map_err(|_| Error::Cancelled)?;
        totals = (totals.0 + c.len(), totals.1 + k.len());
    }
    let (mut codes, mut values) = (Vec::with_capacity(totals.0), Vec::with_capacity(totals.1));
    for p in parts {
        let (c, k) = p?;
        codes.extend_from_slice(&c);
        values.extend_from_slice(&k);
    }
    Ok((codes, values))
}

impl Binned {
    /// [`Binned::rasterize`] with an attribute of each voxel: `attribute(triangle, barycentric
    /// coordinates)` of the surface point closest to the voxel's centre (the rule of
    /// [`voxelize_coloured`]), in the codes' order.
    pub(crate) fn rasterize_attributed<T: Copy + Send>(
        &self,
        cells: std::ops::Range<usize>,
        progress: &dyn Progress,
        attribute: impl Fn(usize, [f64; 3]) -> T + Sync,
    ) -> Result<(Vec<u64>, Vec<T>)> {
        let s = self.cell_bits;
        let words = 1usize << (3 * s - 6);
        let local_bits = 3 * s;
        type Part<T> = (Vec<u64>, Vec<T>);
        thread_local! {
            // Per cell of a sub-cube, the best (squared distance as f32 bits, triangle) so far:
            // 16 MiB at 128³, allocated once a thread and left all-ones after each sub-cube.
            static BEST: std::cell::RefCell<Vec<u64>> = const { std::cell::RefCell::new(Vec::new()) };
        }
        let parts: Vec<Result<Part<T>>> = self.groups[cells]
            .par_iter()
            .map_init(
                || vec![0u64; words],
                |bitmap, range| {
                    BEST.with_borrow_mut(|best| {
                        if best.len() != 1usize << local_bits {
                            *best = vec![u64::MAX; 1usize << local_bits];
                        }
                        if progress.cancelled() {
                            return Err(Error::Cancelled);
                        }
                        let (sub, origin, last) = self.subcube(range.start);
                        for &(_, t) in &self.pairs[range.clone()] {
                            let v = &self.tris[t as usize];
                            rasterize(v, self.grid_max, origin, last, |code, c| {
                                bitmap[(code >> 6) as usize] |= 1 << (code & 63);
                                let slot = &mut best[code as usize];
                                // Most voxels meet one triangle: its distance is only measured
                                // once a second one comes (the winner is the same).
                                if *slot == u64::MAX {
                                    *slot = UNMEASURED | u64::from(t);
                                    return;
                                }
                                let centre = c.map(|x| f64::from(x) + 0.5);
                                let key = |tri: u32| {
                                    let (d2, _) = closest_point(&self.tris[tri as usize], centre);
                                    u64::from((d2 as f32).to_bits()) << 32 | u64::from(tri)
                                };
                                let held = if *slot >> 32 == UNMEASURED >> 32 { key(*slot as u32) } else { *slot };
                                *slot = held.min(key(t));
                            });
                        }
                        let base = sub << local_bits;
                        let (mut codes, mut colours) = (Vec::new(), Vec::new());
                        for (wi, word) in bitmap.iter_mut().enumerate() {
                            let mut m = *word;
                            while m != 0 {
                                let local = (wi as u64) << 6 | u64::from(m.trailing_zeros());
                                m &= m - 1;
                                let key = std::mem::replace(&mut best[local as usize], u64::MAX);
                                let t = (key & 0xffff_ffff) as usize;
                                let c = morton::decode(base | local);
                                let (_, bary) = closest_point(&self.tris[t], c.map(|x| f64::from(x) + 0.5));
                                codes.push(base | local);
                                colours.push(attribute(t, bary));
                            }
                            *word = 0;
                        }
                        progress.advance(1);
                        Ok((codes, colours))
                    })
                },
            )
            .collect();
        concat(parts)
    }
}

/// The squared distance from `p` to the triangle `v` and the barycentric coordinates of the
/// triangle's point closest to it (Ericson, *Real-Time Collision Detection*, 5.1.5: the Voronoi
/// region of `p`, then its projection), in `f64`. A degenerate triangle gives one of its points.
fn closest_point(v: &[[f64; 3]; 3], p: [f64; 3]) -> (f64, [f64; 3]) {
    let sub = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let (a, b, c) = (v[0], v[1], v[2]);
    let (ab, ac, ap) = (sub(b, a), sub(c, a), sub(p, a));
    let bary = (|| {
        let (d1, d2) = (dot(ab, ap), dot(ac, ap));
        if d1 <= 0.0 && d2 <= 0.0 {
            return [1.0, 0.0, 0.0];
        }
        let bp = sub(p, b);
        let (d3, d4) = (dot(ab, bp), dot(ac, bp));
        if d3 >= 0.0 && d4 <= d3 {
            return [0.0, 1.0, 0.0];
        }
        let vc = d1 * d4 - d3 * d2;
        if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
            let t = d1 / (d1 - d3);
            return [1.0 - t, t, 0.0];
        }
        let cp = sub(p, c);
        let (d5, d6) = (dot(ab, cp), dot(ac, cp));
        if d6 >= 0.0 && d5 <= d6 {
            return [0.0, 0.0, 1.0];
        }
        let vb = d5 * d2 - d1 * d6;
        if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
            let t = d2 / (d2 - d6);
            return [1.0 - t, 0.0, t];
        }
        let va = d3 * d6 - d5 * d4;
        if va <= 0.0 && d4 - d3 >= 0.0 && d5 - d6 >= 0.0 {
            let t = (d4 - d3) / ((d4 - d3) + (d5 - d6));
            return [0.0, 1.0 - t, t];
        }
        let sum = va + vb + vc;
        if sum == 0.0 || !sum.is_finite() {
            return [1.0, 0.0, 0.0]; // degenerate: collinear corners
        }
        let (w1, w2) = (vb / sum, vc / sum);
        [1.0 - w1 - w2, w1, w2]
    })();
    let q = [0, 1, 2].map(|k| bary[0] * a[k] + bary[1] * b[k] + bary[2] * c[k]);
    let d = sub(p, q);
    (dot(d, d), bary)
}

/// Candidate cells of a triangle: `floor` of its grid bounds, clamped to the grid.
fn cell_bounds(v: &[[f64; 3]; 3], grid_max: u32) -> ([u32; 3], [u32; 3]) {
    let cell = |x: f64| (x.floor().max(0.0) as u64).min(u64::from(grid_max)) as u32;
    let lo = [0, 1, 2].map(|k| cell(v[0][k].min(v[1][k]).min(v[2][k])));
    let hi = [0, 1, 2].map(|k| cell(v[0][k].max(v[1][k]).max(v[2][k])));
    (lo, hi)
}

/// The per-triangle constants of the Schwarz–Seidel overlap test, for unit cells.
struct Overlap {
    n: [f64; 3],
    d1: f64,
    d2: f64,
    /// For each projection, named by the axis `w` it drops (plane `(a, b) = (w + 1, w + 2) mod 3`),
    /// the three edge functions `(n_a, n_b, d)`: the cell's projection meets the triangle's when
    /// `n_a * p_a + n_b * p_b + d >= 0` for all three, `p` being the cell's minimum corner.
    edges: [[[f64; 3]; 3]; 3],
}

impl Overlap {
    fn new(v: &[[f64; 3]; 3]) -> Overlap {
        let sub = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
        let e = [sub(v[1], v[0]), sub(v[2], v[1]), sub(v[0], v[2])];
        let n = [
            e[0][1] * e[1][2] - e[0][2] * e[1][1],
            e[0][2] * e[1][0] - e[0][0] * e[1][2],
            e[0][0] * e[1][1] - e[0][1] * e[1][0],
        ];
        let c = n.map(|x| if x > 0.0 { 1.0 } else { 0.0 });
        let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
        let d1 = dot(n, sub(c, v[0]));
        let d2 = dot(n, sub(c.map(|x| 1.0 - x), v[0]));
        let mut edges = [[[0.0; 3]; 3]; 3];
        for (w, plane) in edges.iter_mut().enumerate() {
            let (a, b) = ((w + 1) % 3, (w + 2) % 3);
            let sign = if n[w] < 0.0 { -1.0 } else { 1.0 };
            for (i, edge) in plane.iter_mut().enumerate() {
                let na = -e[i][b] * sign;
                let nb = e[i][a] * sign;
                let d = -(na * v[i][a] + nb * v[i][b]) + na.max(0.0) + nb.max(0.0);
                *edge = [na, nb, d];
            }
        }
        Overlap { n, d1, d2, edges }
    }

    #[inline]
    fn plane(&self, p: [f64; 3]) -> bool {
        let np = self.n[0] * p[0] + self.n[1] * p[1] + self.n[2] * p[2];
        (np + self.d1) * (np + self.d2) <= 0.0
    }

    #[inline]
    fn projection(&self, w: usize, p: [f64; 3]) -> bool {
        let (a, b) = ((w + 1) % 3, (w + 2) % 3);
        self.edges[w].iter().all(|e| e[0] * p[a] + e[1] * p[b] + e[2] >= 0.0)
    }

    #[inline]
    fn overlaps(&self, p: [f64; 3]) -> bool {
        self.plane(p) && self.projection(0, p) && self.projection(1, p) && self.projection(2, p)
    }
}

/// Calls `on_cell` with the local Morton code and the cell of every cell of the sub-cube
/// `[origin, last]` that the triangle touches.
fn rasterize(
    v: &[[f64; 3]; 3],
    grid_max: u32,
    origin: [u32; 3],
    last: [u32; 3],
    mut on_cell: impl FnMut(u64, [u32; 3]),
) {
    let (mut lo, mut hi) = cell_bounds(v, grid_max);
    for k in 0..3 {
        lo[k] = lo[k].max(origin[k]);
        hi[k] = hi[k].min(last[k]);
        if lo[k] > hi[k] {
            return;
        }
    }
    let t = Overlap::new(v);
    let mut set = |c: [u32; 3]| on_cell(morton::encode(c[0] - origin[0], c[1] - origin[1], c[2] - origin[2]), c);
    // Walk columns along the normal's dominant axis `w`: the projection onto the plane across `w`
    // does not depend on the position along `w`, and the plane test bounds that position to a
    // couple of cells, so few cells are tested that are not set.
    let w = (0..3).max_by(|&i, &j| t.n[i].abs().total_cmp(&t.n[j].abs())).expect("three axes");
    if t.n[w] == 0.0 {
        // Degenerate (zero-area) triangle: test every candidate cell.
        for z in lo[2]..=hi[2] {
            for y in lo[1]..=hi[1] {
                for x in lo[0]..=hi[0] {
                    let p = [f64::from(x), f64::from(y), f64::from(z)];
                    if t.overlaps(p) {
                        set([x, y, z]);
                    }
                }
            }
        }
        return;
    }
    columns(&t, w, lo, hi, &mut set);
}

/// [`rasterize`]'s walk for a triangle whose normal's dominant axis is `w`: rows across `w`,
/// columns along it. Every predicate is monotone along the axis it is walked on (each edge
/// function and `n·p` is a sum of products evaluated in a fixed order, and rounding is monotone),
/// so the cells of a row that pass, and of a column, are one run: its ends are found by exact
/// tests from an estimate, and the cells between them pass without a test.
fn columns(t: &Overlap, w: usize, lo: [u32; 3], hi: [u32; 3], set: &mut impl FnMut([u32; 3])) {
    let (a, b) = ((w + 1) % 3, (w + 2) % 3);
    let (s_lo, s_hi) = (-t.d1.max(t.d2), -t.d1.min(t.d2));
    let mut p = [0.0; 3];
    for ca in lo[a]..=hi[a] {
        p[a] = f64::from(ca);
        // The row's estimate: where each edge function of the projection across `w` crosses 0.
        let (mut row_lo, mut row_hi) = (f64::from(lo[b]), f64::from(hi[b]));
        for e in &t.edges[w] {
            let at = -(e[0] * p[a] + e[2]) / e[1];
            if e[1] > 0.0 {
                row_lo = row_lo.max(at);
            } else if e[1] < 0.0 {
                row_hi = row_hi.min(at);
            }
        }
        let in_row = |cb: u32| {
            let mut q = p;
            q[b] = f64::from(cb);
            t.projection(w, q)
        };
        let Some((b0, b1)) = run_ends(lo[b], hi[b], row_lo, row_hi, in_row) else { continue };
        for cb in b0..=b1 {
            p[b] = f64::from(cb);
            // n·p must lie in [s_lo, s_hi]: the column's estimate. Cells more than one cell
            // outside it fail the plane test (|n_w| is n's largest component, so rounding moves
            // the estimate by far less than a cell).
            let rest = t.n[a] * p[a] + t.n[b] * p[b];
            let (mut w0, mut w1) = ((s_lo - rest) / t.n[w], (s_hi - rest) / t.n[w]);
            if w0 > w1 {
                std::mem::swap(&mut w0, &mut w1);
            }
            let from = (w0.floor() - 1.0).max(f64::from(lo[w]));
            let to = (w1.ceil() + 1.0).min(f64::from(hi[w]));
            if from > to {
                continue;
            }
            let in_column = |cw: u32| {
                let mut q = p;
                q[w] = f64::from(cw);
                t.plane(q) && t.projection(a, q) && t.projection(b, q)
            };
            let Some((w_first, w_last)) = run_ends(from as u32, to as u32, w0, w1, in_column) else { continue };
            let mut c = [0u32; 3];
            c[a] = ca;
            c[b] = cb;
            for cw in w_first..=w_last {
                c[w] = cw;
                set(c);
            }
        }
    }
}

/// The first and last `x` in `lo..=hi` where `inside(x)` holds, for an `inside` that holds on one
/// run of consecutive values (or none), `None` when it holds nowhere. `[estimate_lo,
/// estimate_hi]` is where the run is thought to be (any reals: they only choose where the exact
/// tests start, so a poor estimate costs tests, never the answer).
fn run_ends(lo: u32, hi: u32, estimate_lo: f64, estimate_hi: f64, inside: impl Fn(u32) -> bool) -> Option<(u32, u32)> {
    let clamp = |x: f64| -> u32 {
        // NaN and values below `lo` give `lo`; truncation floors the rest.
        if x.is_nan() || x <= f64::from(lo) {
            lo
        } else if x >= f64::from(hi) {
            hi
        } else {
            x as u32
        }
    };
    let middle = clamp(0.5 * (estimate_lo + estimate_hi) + 0.5);
    let seed = if inside(middle) { middle } else { (lo..=hi).find(|&x| inside(x))? };
    // The run's first value: at or below `seed`, where `inside` is false, then true.
    let guess = clamp(estimate_lo.ceil()).min(seed);
    let first = if guess == seed || inside(guess) {
        if guess == lo || !inside(guess - 1) { guess } else { first_inside(lo, guess - 1, &inside) }
    } else {
        first_inside(guess + 1, seed, &inside)
    };
    // The run's last value: at or above `seed`, where `inside` is true, then false.
    let guess = clamp(estimate_hi).max(seed);
    let last = if guess == seed || inside(guess) {
        if guess == hi || !inside(guess + 1) { guess } else { last_inside(guess + 1, hi, &inside) }
    } else {
        last_inside(seed, guess - 1, &inside)
    };
    Some((first, last))
}

/// The smallest `x` in `lo..=hi` with `inside(x)`, for an `inside` false then true there and true
/// at `hi` (bisection).
fn first_inside(mut lo: u32, mut hi: u32, inside: &impl Fn(u32) -> bool) -> u32 {
    while lo < hi {
        let mid = lo + (hi - lo) / 2;
        if inside(mid) { hi = mid } else { lo = mid + 1 }
    }
    hi
}

/// The largest `x` in `lo..=hi` with `inside(x)`, for an `inside` true then false there and true
/// at `lo` (bisection).
fn last_inside(mut lo: u32, mut hi: u32, inside: &impl Fn(u32) -> bool) -> u32 {
    while lo < hi {
        let mid = lo + (hi - lo).div_ceil(2);
        if inside(mid) { lo = mid } else { hi = mid - 1 }
    }
    lo
}

/// Voxelizes by testing every candidate cell of every triangle (no columns, no sub-cubes):
/// the slow, obviously exhaustive reference the fast path is tested against.
#[doc(hidden)]
pub fn voxelize_reference(mesh: &Mesh, frame: &GridFrame, depth: Depth) -> Result<VoxelSet> {
    let grid_max = (depth.grid() - 1) as u32;
    let mut codes = Vec::new();
    for tri in &mesh.triangles {
        let v = tri.map(|i| frame.to_grid(depth, mesh.positions[i as usize]));
        let (lo, hi) = cell_bounds(&v, grid_max);
        let t = Overlap::new(&v);
        for z in lo[2]..=hi[2] {
            for y in lo[1]..=hi[1] {
                for x in lo[0]..=hi[0] {
                    if t.overlaps([f64::from(x), f64::from(y), f64::from(z)]) {
                        codes.push(morton::encode(x, y, z));
                    }
                }
            }
        }
    }
    VoxelSet::from_unsorted(depth, codes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn run_ends_finds_every_run_whatever_the_estimate() {
        let estimates = [
            (0.0, 0.0),
            (-1e9, 1e9),
            (f64::NAN, f64::NAN),
            (f64::NEG_INFINITY, f64::INFINITY),
            (f64::INFINITY, f64::NEG_INFINITY),
            (30.0, -5.0),
            (3.2, 3.7),
        ];
        let (lo, hi) = (2u32, 19u32);
        for first in lo..=hi + 1 {
            for last in first.saturating_sub(1)..=hi {
                let inside = |x: u32| x >= first && x <= last;
                let want = (first <= last).then_some((first, last));
                for &(e_lo, e_hi) in &estimates {
                    assert_eq!(
                        run_ends(lo, hi, e_lo, e_hi, inside),
                        want,
                        "run {first}..={last}, estimate {e_lo}..{e_hi}"
                    );
                }
                assert_eq!(run_ends(lo, hi, f64::from(first), f64::from(last), inside), want);
            }
        }
    }

    #[test]
    fn slivers_and_steep_triangles_voxelize_as_the_exhaustive_reference() {
        // Triangles with nearly parallel edges (edge functions with tiny coefficients, whose
        // estimates are far off) and every orientation, in a small grid.
        let mut bits = crate::test_support::xorshift(0x9e37_79b9_7f4a_7c15);
        let mut next = move || (bits() >> 11) as f64 / (1u64 << 53) as f64;
        let depth = Depth::new(6).unwrap();
        let mut positions = Vec::new();
        let mut triangles = Vec::new();
        for i in 0..400u32 {
            let a = [next(), next(), next()].map(|x| x as f32);
            let d = [next() - 0.5, next() - 0.5, next() - 0.5];
            let eps = [1e-7, 1e-4, 1e-2, 0.3][i as usize % 4];
            let b = [0, 1, 2].map(|k| (f64::from(a[k]) + d[k]) as f32);
            let c = [0, 1, 2].map(|k| (f64::from(a[k]) + d[k] * (1.0 + eps) + eps * (next() - 0.5)) as f32);
            positions.extend([a, b, c]);
            triangles.push([3 * i, 3 * i + 1, 3 * i + 2]);
        }
        let mesh = Mesh::from_parts("slivers", positions, triangles).unwrap();
        let frame = GridFrame::enclosing(&mesh.bounds());
        let fast = voxelize(&mesh, &frame, depth, &crate::NoProgress).unwrap();
        let slow = voxelize_reference(&mesh, &frame, depth).unwrap();
        assert!(fast.len() > 1000);
        assert_eq!(fast.difference_count(&slow), 0);
    }
}
