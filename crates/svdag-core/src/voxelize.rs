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
//!   Nothing of the size of the whole grid is ever allocated. Each 64-bit word of the bitmap is a
//!   4³ brick, which the streaming build consumes as is.
//! - **Walk**: a triangle's cells are visited as rows across its normal's dominant axis and
//!   columns along it; each predicate of the test is linear along a walk, so each row and column
//!   is one run between the predicates' crossings, trusted where rounding provably cannot move a
//!   cell across one (`Crossing`) and found by the exact tests otherwise: the voxel set is the
//!   f64 test's, cell for cell.

use crate::mesh::{Appearance, Bounds, Mesh, Texture, TriangleColour};
use crate::progress::{Progress, Stage};
use crate::{Brick, Depth, Error, Result, VoxelSet, morton};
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

/// The side of the voxelizer's cells at `depth`, as a power of two of voxels.
pub(crate) fn cell_bits(depth: Depth) -> u32 {
    depth.get().min(SUBCUBE_BITS)
}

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
    voxelize_surface(mesh, frame, depth, (false, false), progress).map(|(voxels, _)| voxels)
}

/// Voxels as their filled 4³ bricks in Morton order, `(code >> 6, mask)` with bit `code & 63` set
/// for each voxel, in parts (one a sub-cube) that follow each other.
pub(crate) type BrickParts = Vec<CellBricks>;

/// One sub-cube's part of [`BrickParts`].
pub(crate) type CellBricks = Vec<(u64, u64)>;

/// The attributes of a voxelization's voxels that were asked for, in voxel order: each voxel's
/// colour, each voxel's normal (a 16-bit octahedral code).
pub(crate) type VoxelAttributeValues = (Option<Vec<[u8; 3]>>, Option<Vec<u16>>);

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
    let (voxels, (colours, _)) = voxelize_surface(mesh, frame, depth, (true, false), progress)?;
    Ok((voxels, colours.expect("asked for")))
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
    let (voxels, (colours, normals)) = voxelize_surface(mesh, frame, depth, (true, true), progress)?;
    Ok((voxels, colours.expect("asked for"), normals.expect("asked for")))
}

/// [`voxelize_with_normals`] without the colours: each voxel's smooth normal as a 16-bit
/// octahedral code, in the voxel set's order.
pub fn voxelize_normals(
    mesh: &Mesh,
    frame: &GridFrame,
    depth: Depth,
    progress: &dyn Progress,
) -> Result<(VoxelSet, Vec<u16>)> {
    let (voxels, (_, normals)) = voxelize_surface(mesh, frame, depth, (false, true), progress)?;
    Ok((voxels, normals.expect("asked for")))
}

/// The voxels of `mesh` with, as `(colours, normals)` asks, each voxel's colour
/// ([`voxelize_coloured`]'s rule) and smooth normal ([`voxelize_with_normals`]'), in voxel order.
fn voxelize_surface(
    mesh: &Mesh,
    frame: &GridFrame,
    depth: Depth,
    attributes: (bool, bool),
    progress: &dyn Progress,
) -> Result<(VoxelSet, VoxelAttributeValues)> {
    let surface = RasterizedSurface::new(mesh, frame, depth, attributes, progress)?;
    if !(attributes.0 || attributes.1) {
        return Ok((surface.voxel_set(), (None, None)));
    }
    progress.begin(Stage::Attributes, surface.attribute_steps());
    let values = surface.attributes(mesh, progress)?;
    progress.finish(Stage::Attributes);
    Ok((surface.voxel_set(), values))
}

/// A mesh's surface rasterised: its voxels as [bricks](BrickParts) and, where attributes are
/// asked for, which of its triangles touch each brick (the first pass of
/// [`Binned::rasterize_attributed`]), from which [`RasterizedSurface::attributes`] gives the
/// voxels' attributes (the second). The passes are apart so that a build can compute the
/// attributes while it builds the SVO from the bricks (each fills the other's serial stretches).
/// It holds no reference to the mesh, whose appearance a build may complete in between (its
/// textures, decoded beside the first pass).
pub(crate) struct RasterizedSurface {
    depth: Depth,
    binned: Binned,
    pub(crate) bricks: BrickParts,
    /// Each sub-cube's bricks' triangles; empty without attributes.
    touched: Vec<BrickTriangles>,
    /// Which attributes were asked for: `(colours, normals)`.
    asked: (bool, bool),
}

impl RasterizedSurface {
    /// Rasterises `mesh` (the [`Stage::Voxelize`] stage), keeping each brick's triangles where
    /// `(colours, normals)` asks for either.
    pub(crate) fn new(
        mesh: &Mesh,
        frame: &GridFrame,
        depth: Depth,
        asked: (bool, bool),
        progress: &dyn Progress,
    ) -> Result<RasterizedSurface> {
        let binned = Binned::new(mesh, frame, depth);
        progress.begin(Stage::Voxelize, binned.cell_count() as u64);
        let cells = 0..binned.cell_count();
        let (bricks, touched) = if asked.0 || asked.1 {
            binned.touch_bricks(cells, progress)?
        } else {
            (binned.rasterize_bricks(cells, progress)?, Vec::new())
        };
        progress.finish(Stage::Voxelize);
        Ok(RasterizedSurface { depth, binned, bricks, touched, asked })
    }

    /// The colours no longer asked for (a texture that would not decode, under
    /// `--colours auto`): the bricks' triangles are kept only where normals are.
    pub(crate) fn leave_out_colours(&mut self) {
        self.asked.0 = false;
        if !self.asked.1 {
            self.touched = Vec::new();
        }
    }

    /// The voxels as a set of codes (8 bytes a voxel: made only where asked for).
    pub(crate) fn voxel_set(&self) -> VoxelSet {
        VoxelSet::from_sorted_trusted(self.depth, expand_bricks(&self.bricks))
    }

    /// The [`Progress::advance`] steps of [`RasterizedSurface::attributes`]: one a sub-cube
    /// where attributes are asked for.
    pub(crate) fn attribute_steps(&self) -> u64 {
        if self.asked.0 || self.asked.1 { self.binned.cell_count() as u64 } else { 0 }
    }

    /// The voxels' attributes asked for, `(colours, normals)`, in voxel order (the second pass
    /// of [`Binned::rasterize_attributed`]), one [`Progress::advance`] a sub-cube; `mesh` is
    /// the one rasterised, its appearance complete.
    pub(crate) fn attributes(&self, mesh: &Mesh, progress: &dyn Progress) -> Result<VoxelAttributeValues> {
        // Made only where asked for: the normals of every vertex, a white material for a plain mesh.
        let appearance = self.asked.0.then(|| SurfaceColours::new(mesh));
        let smooth = self.asked.1.then(|| SmoothNormals::new(mesh));
        let (appearance, smooth) = (appearance.as_ref(), smooth.as_ref());
        let (b, cells) = (&self.binned, 0..self.binned.cell_count());
        let touched = (&self.bricks[..], &self.touched[..]);
        Ok(match self.asked {
            (false, false) => (None, None),
            (true, false) => {
                let colour = |t| appearance.expect("made for colours").triangle(t);
                (Some(b.attribute_values(cells, touched, progress, colour)?), None)
            }
            (false, true) => {
                let normal = |t| smooth.expect("made for normals").triangle(t);
                (None, Some(b.attribute_values(cells, touched, progress, normal)?))
            }
            (true, true) => {
                let both = |t| VoxelAttributes::of(appearance, smooth, t);
                let (c, n) = b.attribute_values(cells, touched, progress, both)?.into_iter().unzip();
                (Some(c), Some(n))
            }
        })
    }
}

/// What an attributed voxelization computes of a voxel from the point of its triangle nearest to
/// the voxel's centre ([`Binned::rasterize_attributed`]), for one triangle.
pub(crate) trait PointAttribute {
    /// The attribute.
    type Value: Copy + Default + PartialEq + Send + Sync;
    /// The attribute at barycentric coordinates `bary`.
    fn at(&self, bary: [f64; 3]) -> Self::Value;
    /// What [`PointAttribute::at`] gives at every point `[1 − v − w, v, w]` with `v` in `v_range`
    /// and `w` in `w_range`, when that is one value, exactly, and can be told cheaply; `None`
    /// otherwise.
    fn constant_over(&self, v_range: [f64; 2], w_range: [f64; 2]) -> Option<Self::Value>;
}

impl PointAttribute for TriangleColour<'_> {
    type Value = [u8; 3];
    #[inline(always)]
    fn at(&self, bary: [f64; 3]) -> [u8; 3] {
        self.colour(bary)
    }
    fn constant_over(&self, v_range: [f64; 2], w_range: [f64; 2]) -> Option<[u8; 3]> {
        TriangleColour::constant_over(self, v_range, w_range)
    }
}

impl PointAttribute for TriangleNormals<'_> {
    type Value = u16;
    #[inline(always)]
    fn at(&self, bary: [f64; 3]) -> u16 {
        self.code(bary)
    }
    /// Smooth normals vary over the triangle.
    fn constant_over(&self, _: [f64; 2], _: [f64; 2]) -> Option<u16> {
        None
    }
}

/// A triangle's colour and normal, either left out (then `[0; 3]` and `0`): the streaming build's
/// attribute, and the in-memory build's when it makes both.
#[derive(Clone, Copy)]
pub(crate) struct VoxelAttributes<'a> {
    colour: Option<TriangleColour<'a>>,
    normal: Option<TriangleNormals<'a>>,
}

impl<'a> VoxelAttributes<'a> {
    /// Triangle `t`'s, of those of `colours` and `normals` that are given.
    pub(crate) fn of(
        colours: Option<&'a SurfaceColours<'_>>,
        normals: Option<&'a SmoothNormals<'_>>,
        t: usize,
    ) -> VoxelAttributes<'a> {
        VoxelAttributes { colour: colours.map(|c| c.triangle(t)), normal: normals.map(|n| n.triangle(t)) }
    }
}

impl PointAttribute for VoxelAttributes<'_> {
    type Value = ([u8; 3], u16);
    #[inline(always)]
    fn at(&self, bary: [f64; 3]) -> ([u8; 3], u16) {
        (self.colour.map_or([0; 3], |c| c.colour(bary)), self.normal.map_or(0, |n| n.code(bary)))
    }
    fn constant_over(&self, v_range: [f64; 2], w_range: [f64; 2]) -> Option<([u8; 3], u16)> {
        if self.normal.is_some() {
            return None;
        }
        Some((self.colour.map_or(Some([0; 3]), |c| c.constant_over(v_range, w_range))?, 0))
    }
}

/// The mesh's appearance (plain white for a mesh without one) with the [runs](Texture::runs) of
/// its textures, which tell where a triangle's colour is one texel's
/// ([`TriangleColour::constant_over`]).
pub(crate) struct SurfaceColours<'a> {
    appearance: std::borrow::Cow<'a, Appearance>,
    runs: Vec<Vec<u16>>,
}

impl<'a> SurfaceColours<'a> {
    pub(crate) fn new(mesh: &'a Mesh) -> SurfaceColours<'a> {
        let appearance = appearance_or_white(mesh);
        let runs = appearance.textures.par_iter().map(Texture::runs).collect();
        SurfaceColours { appearance, runs }
    }

    /// Triangle `t`'s colour inputs.
    pub(crate) fn triangle(&self, t: usize) -> TriangleColour<'_> {
        self.appearance.triangle_with_runs(t, &self.runs)
    }
}

/// The mesh's smooth normals: each vertex's ([`vertex_normals`](crate::vertex_normals)), blended
/// across a triangle by barycentric coordinates and encoded as a 16-bit octahedral code; the face
/// normal where the blend cancels.
pub(crate) struct SmoothNormals<'a> {
    mesh: &'a Mesh,
    vertex: Vec<[f64; 3]>,
}

impl<'a> SmoothNormals<'a> {
    pub(crate) fn new(mesh: &'a Mesh) -> SmoothNormals<'a> {
        SmoothNormals { mesh, vertex: crate::normals::vertex_normals(mesh) }
    }

    /// Triangle `t`'s corners' normals, for [`TriangleNormals::code`].
    pub(crate) fn triangle(&self, t: usize) -> TriangleNormals<'a> {
        let tri = self.mesh.triangles[t];
        TriangleNormals { mesh: self.mesh, tri, corners: tri.map(|i| self.vertex[i as usize]) }
    }
}

/// One triangle's vertex normals ([`SmoothNormals::triangle`]).
#[derive(Clone, Copy)]
pub(crate) struct TriangleNormals<'a> {
    mesh: &'a Mesh,
    tri: [u32; 3],
    corners: [[f64; 3]; 3],
}

impl TriangleNormals<'_> {
    /// The octahedral code of the smooth normal at barycentric coordinates `bary`.
    #[inline]
    pub(crate) fn code(&self, bary: [f64; 3]) -> u16 {
        let n = [0, 1, 2].map(|k| (0..3).map(|c| bary[c] * self.corners[c][k]).sum::<f64>());
        if n.iter().any(|&x| x != 0.0) {
            return crate::normals::encode_normal(n);
        }
        crate::normals::encode_normal(crate::normals::face_normal(self.mesh, self.tri))
    }
}

/// The mesh's appearance, or plain white for a mesh without one.
fn appearance_or_white(mesh: &Mesh) -> std::borrow::Cow<'_, Appearance> {
    match &mesh.appearance {
        Some(a) => std::borrow::Cow::Borrowed(a),
        None => std::borrow::Cow::Owned(Appearance {
            materials: vec![crate::mesh::Material::default()],
            triangle_materials: vec![0; mesh.triangles.len()],
            ..Default::default()
        }),
    }
}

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
    /// [`Binned::touch_bricks`] finds the bricks of the triangles [`is_large`] by this area at
    /// the bricks' scale ([`LARGE_TRIANGLE_AREA`]; the tests ask for every triangle or none).
    large_triangle_area: f64,
}

impl Binned {
    /// Bins the mesh's triangles at `depth`.
    pub(crate) fn new(mesh: &Mesh, frame: &GridFrame, depth: Depth) -> Binned {
        Binned::within(mesh, frame, depth, None)
    }

    /// [`Binned::new`] for the cells inside one aligned box only, `(lo, hi)` inclusive in cells
    /// (a region build's: the other cells are never rasterised, so their pairs are not made).
    pub(crate) fn within(mesh: &Mesh, frame: &GridFrame, depth: Depth, cells: Option<([u32; 3], [u32; 3])>) -> Binned {
        let s = cell_bits(depth);
        let grid_max = (depth.grid() - 1) as u32;
        let tris: Vec<[[f64; 3]; 3]> =
            mesh.triangles.par_iter().map(|t| t.map(|i| frame.to_grid(depth, mesh.positions[i as usize]))).collect();
        let mut pairs: Vec<(u64, u32)> = tris
            .par_iter()
            .enumerate()
            .flat_map_iter(|(i, v)| {
                let (lo, hi) = cell_bounds(v, grid_max);
                let (mut lo, mut hi) = (lo.map(|c| c >> s), hi.map(|c| c >> s));
                if let Some((box_lo, box_hi)) = cells {
                    for k in 0..3 {
                        lo[k] = lo[k].max(box_lo[k]);
                        hi[k] = hi[k].min(box_hi[k]);
                    }
                }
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
        Binned { cell_bits: s, grid_max, tris, pairs, groups, large_triangle_area: LARGE_TRIANGLE_AREA }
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

    /// The voxels of the cells `cells` (indices into the non-empty cells) as their filled 4³
    /// bricks, in order: `(code >> 6, mask)` for the 64 codes sharing that prefix, bit `code & 63`
    /// set for each voxel; one part a cell. On all cores; one [`Progress::advance`] per cell.
    pub(crate) fn rasterize_bricks(
        &self,
        cells: std::ops::Range<usize>,
        progress: &dyn Progress,
    ) -> Result<BrickParts> {
        let local_bits = 3 * self.cell_bits;
        let parts: Vec<Result<Vec<(u64, u64)>>> = self.groups[cells]
            .par_iter()
            .map_init(
                || CellBitmap::new(self.cell_bits),
                |bitmap, range| {
                    if progress.cancelled() {
                        return Err(Error::Cancelled);
                    }
                    let (sub, origin, last) = self.subcube(range.start);
                    for &(_, t) in &self.pairs[range.clone()] {
                        rasterize(&self.tris[t as usize], self.grid_max, origin, last, |code, _| {
                            bitmap.set(code);
                        });
                    }
                    let first = sub << (local_bits - 6);
                    let mut filled = Vec::new();
                    bitmap.drain(|wi, word| filled.push((first | wi as u64, word)));
                    progress.advance(1);
                    Ok(filled)
                },
            )
            .collect();
        parts.into_iter().collect()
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

/// The voxels set in one sub-cube so far, as a bitmap of its local Morton codes: bit `code & 63`
/// of word `code >> 6`, so that a word is a 4³ brick. (Keeping which words are not zero, to skip
/// the zero ones when reading the bricks out, cost more at each voxel than it saved.)
struct CellBitmap {
    words: Vec<u64>,
}

impl CellBitmap {
    fn new(cell_bits: u32) -> CellBitmap {
        CellBitmap { words: vec![0; 1usize << (3 * cell_bits - 6)] }
    }

    /// Sets voxel `code`.
    #[inline]
    fn set(&mut self, code: u64) {
        self.words[(code >> 6) as usize] |= 1u64 << (code & 63);
    }

    /// [`CellBitmap::drain`] of the words whose bits are set in `which` (a bit a word), which
    /// must be every word that is not zero; clears `which` too.
    #[inline]
    fn drain_words(&mut self, which: &mut [u64], mut f: impl FnMut(usize, u64)) {
        for (i, bits) in which.iter_mut().enumerate() {
            let mut m = std::mem::take(bits);
            while m != 0 {
                let w = 64 * i + m.trailing_zeros() as usize;
                m &= m - 1;
                f(w, std::mem::take(&mut self.words[w]));
            }
        }
        debug_assert!(self.words.iter().all(|&w| w == 0), "every word that is not zero was named");
    }

    /// Calls `f(index, word)` for every word that is not zero, in order, and clears the bitmap.
    #[inline]
    fn drain(&mut self, mut f: impl FnMut(usize, u64)) {
        for (w, word) in self.words.iter_mut().enumerate() {
            if *word != 0 {
                f(w, std::mem::take(word));
            }
        }
    }
}

/// The parts one after the other, copied on all cores (a single-threaded copy of a 2048³ build's
/// codes, with the page faults of the new vector, took as long as a tenth of its rasterization).
/// `zero` fills the vector first: for a zero integer that is a zeroed allocation, whose pages are
/// only touched, in parallel, by the copy.
pub(crate) fn par_concat<T: Copy + Send + Sync>(parts: &[Vec<T>], zero: T) -> Vec<T> {
    let mut out = vec![zero; parts.iter().map(Vec::len).sum()];
    let slices = split_by_lengths(&mut out, parts.iter().map(Vec::len));
    slices.into_par_iter().zip(parts).for_each(|(dst, src)| dst.copy_from_slice(src));
    out
}

/// `out` cut into consecutive slices of the given lengths (which must sum to at most its length),
/// for parts to be written on all cores.
fn split_by_lengths<T>(out: &mut [T], lengths: impl Iterator<Item = usize>) -> Vec<&mut [T]> {
    let mut slices = Vec::new();
    let mut rest = out;
    for n in lengths {
        let (head, tail) = rest.split_at_mut(n);
        slices.push(head);
        rest = tail;
    }
    slices
}

/// The codes of the bricks of [`Binned::rasterize_bricks`], in order, written on all cores
/// straight into the result (a zeroed allocation: its pages are first touched there).
pub(crate) fn expand_bricks(parts: &[Vec<(u64, u64)>]) -> Vec<u64> {
    let counts: Vec<usize> = parts.par_iter().map(|p| p.iter().map(|&(_, m)| m.count_ones() as usize).sum()).collect();
    let mut out = vec![0u64; counts.iter().sum()];
    let slices = split_by_lengths(&mut out, counts.iter().copied());
    slices.into_par_iter().zip(parts).for_each(|(dst, bricks)| {
        let mut i = 0;
        for &(prefix, mut m) in bricks {
            while m != 0 {
                dst[i] = prefix << 6 | u64::from(m.trailing_zeros());
                i += 1;
                m &= m - 1;
            }
        }
    });
    out
}

impl Binned {
    /// [`Binned::rasterize_bricks`] with an attribute of each voxel, in voxel order:
    /// `prepare(triangle)` gives the triangle's [`PointAttribute`], whose value at the surface
    /// point closest to the voxel's centre the voxel takes (the rule of [`voxelize_coloured`]),
    /// told once for a block of voxels where it is one value over them; it is called once a
    /// triangle and cell.
    ///
    /// Two passes. The first ([`Binned::touch_bricks`]) rasterises each cell as
    /// [`Binned::rasterize_bricks`] does and lists,
    /// for each of its bricks, the cell's triangles that touch it ([`BrickTriangles`]: a table of
    /// the sub-cube's bricks, where a table of its voxels' triangles missed the caches). The
    /// second ([`Binned::attribute_values`]) writes each cell's values straight into their place in the result (no parts to
    /// concatenate): a block of bricks (up to 8³ of them, [`CellValues::block_values`]) over
    /// which every one of its triangles is one and the same value takes it without asking which
    /// triangle each voxel is nearest to (nine voxels in ten of the bundled Spot at 2048³); a
    /// brick of one triangle asks it voxel by voxel; only in the others is each voxel tested
    /// against the brick's triangles, by the voxelization's own test, to find its nearest.
    pub(crate) fn rasterize_attributed<A: PointAttribute>(
        &self,
        cells: std::ops::Range<usize>,
        progress: &dyn Progress,
        prepare: impl Fn(usize) -> A + Sync,
    ) -> Result<(BrickParts, Vec<A::Value>)> {
        let (bricks, touched) = self.touch_bricks(cells.clone(), progress)?;
        let values = self.attribute_values(cells, (&bricks, &touched), progress, prepare)?;
        Ok((bricks, values))
    }

    /// The first pass of [`Binned::rasterize_attributed`]: the cells' bricks, and for each cell
    /// which of its triangles touch each of its bricks — those that set one of its cells, and
    /// perhaps (for a large triangle, [`touch_large`]) one that passes within a hair of it, which
    /// the second pass's tests leave alone. A small triangle's bricks are told as its cells are
    /// set; a large one's by a rasterisation at the bricks' scale (told cell by cell, Spot's at
    /// 2048³ added a fifth to the first pass).
    pub(crate) fn touch_bricks(
        &self,
        cells: std::ops::Range<usize>,
        progress: &dyn Progress,
    ) -> Result<(BrickParts, Vec<BrickTriangles>)> {
        let touched: Vec<Result<(CellBricks, BrickTriangles)>> = self.groups[cells]
            .par_iter()
            .map_init(
                || (CellBitmap::new(self.cell_bits), BrickTouches::new(self.cell_bits)),
                |(bitmap, touches), range| {
                    if progress.cancelled() {
                        return Err(Error::Cancelled);
                    }
                    let (sub, origin, last) = self.subcube(range.start);
                    for (i, &(_, t)) in self.pairs[range.clone()].iter().enumerate() {
                        let mark = i as u32 + 1;
                        let v = &self.tris[t as usize];
                        if self.cell_bits >= 2 && is_large(v, self.cell_bits, self.large_triangle_area) {
                            touch_large(v, self.grid_max, origin, last, bitmap, touches, mark);
                            continue;
                        }
                        // A column's cells are mostly in one brick: the table is read where the
                        // brick changes.
                        let mut brick = usize::MAX;
                        rasterize(v, self.grid_max, origin, last, |code, _| {
                            bitmap.set(code);
                            if (code >> 6) as usize != brick {
                                brick = (code >> 6) as usize;
                                touches.touch(brick, mark);
                            }
                        });
                    }
                    let cell = touches.drain(bitmap, sub << (3 * self.cell_bits - 6));
                    progress.advance(1);
                    Ok(cell)
                },
            )
            .collect();
        touched.into_iter().collect::<Result<Vec<_>>>().map(|cells| cells.into_iter().unzip())
    }

    /// The second pass of [`Binned::rasterize_attributed`]: the values of the voxels of the
    /// cells `cells`, whose bricks and their triangles [`Binned::touch_bricks`] gave, in order.
    /// On all cores; one [`Progress::advance`] per cell.
    pub(crate) fn attribute_values<A: PointAttribute>(
        &self,
        cells: std::ops::Range<usize>,
        (bricks, touched): (&[CellBricks], &[BrickTriangles]),
        progress: &dyn Progress,
        prepare: impl Fn(usize) -> A + Sync,
    ) -> Result<Vec<A::Value>> {
        let mut values = vec![A::Value::default(); touched.iter().map(|c| c.voxels).sum()];
        // Fresh pages, every one written once (Spot's 35 MB at 2048³: 8,500 faults, a tenth of
        // the pass's time in the kernel).
        crate::budget::advise_huge_pages(&mut values);
        split_by_lengths(&mut values, touched.iter().map(|c| c.voxels))
            .into_par_iter()
            .zip(bricks)
            .zip(touched)
            .zip(&self.groups[cells])
            .try_for_each_init(
                || (Vec::new(), Vec::new(), Vec::new()),
                |(told, candidates, block_tris), (((out, bricks), touched), range)| {
                    if progress.cancelled() {
                        return Err(Error::Cancelled);
                    }
                    let (_, origin, _) = self.subcube(range.start);
                    let pairs = &self.pairs[range.clone()];
                    let triangles: Vec<CellTriangle<'_, A>> = pairs
                        .iter()
                        .map(|&(_, t)| {
                            let v = &self.tris[t as usize];
                            CellTriangle {
                                v,
                                cells: cell_bounds(v, self.grid_max),
                                overlap: Overlap::new(v),
                                nearest: NearestPoint::new(v),
                                attribute: prepare(t as usize),
                            }
                        })
                        .collect();
                    let cell = CellValues {
                        bricks,
                        touched,
                        triangles: &triangles,
                        origin,
                        local_mask: (1u64 << (3 * self.cell_bits - 6)) - 1,
                    };
                    let mut written = 0;
                    let mut k = 0;
                    while k < cell.bricks.len() {
                        let (end, n) = cell.block(k, MAX_BLOCK_LEVEL);
                        cell.block_values(
                            MAX_BLOCK_LEVEL,
                            k..end,
                            (told, candidates, block_tris),
                            &mut out[written..written + n],
                        );
                        written += n;
                        k = end;
                    }
                    debug_assert_eq!(written, out.len());
                    progress.advance(1);
                    Ok(())
                },
            )?;
        Ok(values)
    }
}

/// One cell of [`Binned::rasterize_attributed`]'s second pass: its bricks and their triangles,
/// with what its voxels' values are computed from.
struct CellValues<'c, 't, A> {
    bricks: &'c [(u64, u64)],
    touched: &'c BrickTriangles,
    triangles: &'c [CellTriangle<'t, A>],
    /// The sub-cube's first cell.
    origin: [u32; 3],
    /// The bits of a brick's code within its sub-cube.
    local_mask: u64,
}

/// The largest block of bricks told at once: 8³ bricks (a 32³ block of voxels, a 64th of a
/// sub-cube); 85 % of Spot's voxels at 2048³ are coloured in blocks of 2³ bricks or more (a
/// largest block of 4³ bricks measured a few per cent slower in the whole voxelization).
const MAX_BLOCK_LEVEL: u32 = 3;

/// The scratch of [`CellValues::block_values`]: each triangle's value over a brick, a voxel's
/// triangles, a block's triangles.
type BlockScratch<'s, V> = (&'s mut Vec<Option<V>>, &'s mut Vec<u32>, &'s mut Vec<u32>);

impl<A: PointAttribute> CellValues<'_, '_, A> {
    /// The end of the block of `8^level` bricks that brick `k` begins (the bricks sharing its
    /// code above the lowest `3 × level` bits), and the block's voxels.
    fn block(&self, k: usize, level: u32) -> (usize, usize) {
        let bricks = self.bricks;
        let block = bricks[k].0 >> (3 * level);
        let end = k + bricks[k..].iter().take_while(|b| b.0 >> (3 * level) == block).count();
        (end, bricks[k..end].iter().map(|b| b.1.count_ones() as usize).sum())
    }

    /// The first cell of brick `code`'s block of `8^level` bricks.
    fn corner(&self, code: u64, level: u32) -> [u32; 3] {
        let corner = morton::decode((code & self.local_mask) >> (3 * level)).map(|x| x << (2 + level));
        [0, 1, 2].map(|a| self.origin[a] + corner[a])
    }

    /// Triangle `j`'s value over every voxel of the block of `8^level` bricks whose first cell is
    /// `corner` that it touches, where that is one value: told over the box the voxels' nearest
    /// points lie in (each within `NEAREST_REACH` of its voxel's centre).
    fn told_over(&self, corner: [u32; 3], level: u32) -> impl Fn(u32) -> Option<A::Value> + '_ {
        let low = corner.map(|c| f64::from(c) + 0.5);
        let side = f64::from((4u32 << level) - 1);
        let (lo, hi) = (low.map(|x| x - NEAREST_REACH), low.map(|x| x + side + NEAREST_REACH));
        move |j| {
            let t = &self.triangles[j as usize];
            t.nearest.bary_ranges(lo, hi).and_then(|(v, w)| t.attribute.constant_over(v, w))
        }
    }

    /// The values of the voxels of the bricks `bricks`, one block of `8^level` bricks, in
    /// order, into `out`: all at once where every one of their triangles is one and the same
    /// value over the whole block (told over the box the block's voxels' nearest points lie
    /// in), else block by block one level down, to single bricks.
    fn block_values(
        &self,
        level: u32,
        bricks: std::ops::Range<usize>,
        (told, candidates, block_tris): BlockScratch<'_, A::Value>,
        out: &mut [A::Value],
    ) {
        if level == 0 {
            let (code, word) = self.bricks[bricks.start];
            self.brick_values(self.touched.listed(bricks.start), self.corner(code, 0), word, (told, candidates), out);
            return;
        }
        if bricks.len() > 1 {
            block_tris.clear();
            bricks.clone().for_each(|b| block_tris.extend_from_slice(self.touched.listed(b)));
            block_tris.sort_unstable();
            block_tris.dedup();
            let tell = self.told_over(self.corner(self.bricks[bricks.start].0, level), level);
            if let Some(v) = tell(block_tris[0]).filter(|&v| block_tris[1..].iter().all(|&j| tell(j) == Some(v))) {
                out.fill(v);
                return;
            }
        }
        let (mut k, mut written) = (bricks.start, 0);
        while k < bricks.end {
            let (end, n) = self.block(k, level - 1);
            self.block_values(level - 1, k..end, (told, candidates, block_tris), &mut out[written..written + n]);
            written += n;
            k = end;
        }
    }

    /// The values of the voxels of one brick (first cell `corner`, voxels `word`) whose
    /// triangles (positions in `triangles`, ascending) are `listed`, in order, into `out`.
    /// `told` is scratch: each listed triangle's value over the whole brick, where it is one.
    fn brick_values(
        &self,
        listed: &[u32],
        corner: [u32; 3],
        word: u64,
        (told, candidates): (&mut Vec<Option<A::Value>>, &mut Vec<u32>),
        out: &mut [A::Value],
    ) {
        let centre_of = |bit: u32| {
            let offset = BRICK_OFFSETS[bit as usize];
            [0, 1, 2].map(|k| f64::from(corner[k] + u32::from(offset[k])) + 0.5)
        };
        // A triangle's value is mostly one value (one texel's colour) over all the brick's voxels
        // it touches: told once for the brick.
        told.clear();
        let tell = self.told_over(corner, 0);
        told.extend(listed.iter().map(|&j| tell(j)));
        if let Some(value) = told[0].filter(|v| told[1..].iter().all(|u| *u == Some(*v))) {
            // Whichever of them a voxel is nearest to, it gives this value.
            out.fill(value);
            return;
        }
        // A triangle's value at its point nearest to `p`.
        let at = |t: &CellTriangle<'_, A>, p: [f64; 3]| t.attribute.at(t.nearest.closest(t.v, p).1);
        let bits = Brick(word).voxel_bits();
        if let [only] = listed {
            // The triangle found once for the brick, not once a voxel (measured 3–6 % of the
            // whole coloured voxelization).
            let t = &self.triangles[*only as usize];
            out.iter_mut().zip(bits).for_each(|(o, bit)| *o = at(t, centre_of(bit)));
            return;
        }
        // Each voxel's triangles, by the voxelization's own test (`voxelize_reference`'s: a
        // candidate cell of the triangle that `Overlap` passes, which the rasterizer's runs
        // equal), ascending; the first of them where all give one value, else the nearest.
        for (o, bit) in out.iter_mut().zip(bits) {
            let offset = BRICK_OFFSETS[bit as usize];
            let cell = [0, 1, 2].map(|k| corner[k] + u32::from(offset[k]));
            let p = cell.map(f64::from);
            candidates.clear();
            candidates.extend((0..listed.len() as u32).filter(|&li| {
                let t = &self.triangles[listed[li as usize] as usize];
                (0..3).all(|k| t.cells.0[k] <= cell[k] && cell[k] <= t.cells.1[k]) && t.overlap.overlaps(p)
            }));
            debug_assert!(!candidates.is_empty(), "a voxel of the brick is touched by one of its triangles");
            if candidates.is_empty() {
                // Never, as the rasterizer's runs are its test's (checked in debug builds); a
                // release build would take the nearest of all the brick's triangles.
                candidates.extend(0..listed.len() as u32);
            }
            let mut li = candidates[0] as usize;
            let mut value = told[li];
            if candidates.len() > 1 && (value.is_none() || candidates[1..].iter().any(|&i| told[i as usize] != value)) {
                // The nearest of the voxel's triangles, ties in distance (rounded to `f32`) to the
                // lowest position.
                let p = centre_of(bit);
                let key = |li: usize| {
                    let t = &self.triangles[listed[li] as usize];
                    let (d2, _) = t.nearest.closest(t.v, p);
                    ((d2 as f32).to_bits(), li)
                };
                li = candidates[1..].iter().map(|&i| key(i as usize)).fold(key(li), std::cmp::min).1;
                value = told[li];
            }
            *o = value.unwrap_or_else(|| at(&self.triangles[listed[li] as usize], centre_of(bit)));
        }
    }
}

/// One of a cell's triangles with what its voxels' attributes are computed from.
struct CellTriangle<'a, A> {
    v: &'a [[f64; 3]; 3],
    /// Its candidate cells ([`cell_bounds`]) and overlap test: which voxels it touches.
    cells: ([u32; 3], [u32; 3]),
    overlap: Overlap,
    nearest: NearestPoint,
    attribute: A,
}

/// For each brick of one rasterised cell of [`Binned::touch_bricks`], the positions (in the
/// cell's triangles, ascending) of the triangles that touch it.
pub(crate) struct BrickTriangles {
    /// Brick `k`'s triangles are `triangles[ends[k - 1]..ends[k]]` (from 0 for the first).
    ends: Vec<u32>,
    triangles: Vec<u32>,
    /// The voxels of all the bricks.
    voxels: usize,
}

impl BrickTriangles {
    /// The triangles of brick `k`.
    fn listed(&self, k: usize) -> &[u32] {
        let start = if k == 0 { 0 } else { self.ends[k - 1] };
        &self.triangles[start as usize..self.ends[k] as usize]
    }
}

/// Which triangles touch which brick of a sub-cube, as it is rasterised one triangle after the
/// other: a table of the bricks (4³ bricks of a 128³ sub-cube: 128 KiB a table, cache-resident,
/// where a table of the voxels was 8 MiB) holding the last triangle that touched each, and the
/// list of each first touch.
struct BrickTouches {
    /// Per brick, 1 + the position of the last triangle that touched it; 0 for none.
    last: Vec<u32>,
    /// A bit a brick, set where it was touched: the bricks to read out of the bitmap, without
    /// scanning all of it.
    touched: Vec<u64>,
    /// Per brick, how many triangles touched it.
    count: Vec<u32>,
    /// `(brick, 1 + position)` of each first touch, in the triangles' order.
    touches: Vec<(u32, u32)>,
}

impl BrickTouches {
    fn new(cell_bits: u32) -> BrickTouches {
        let bricks = 1usize << (3 * cell_bits).saturating_sub(6);
        BrickTouches {
            last: vec![0; bricks],
            touched: vec![0; bricks.div_ceil(64)],
            count: vec![0; bricks],
            touches: Vec::new(),
        }
    }

    /// Triangle `mark` (1 + its position) touches brick `brick`.
    #[inline]
    fn touch(&mut self, brick: usize, mark: u32) {
        if self.last[brick] != mark {
            self.last[brick] = mark;
            self.touched[brick / 64] |= 1 << (brick % 64);
            self.count[brick] += 1;
            self.touches.push((brick as u32, mark));
        }
    }

    /// The bricks of `bitmap` (whose first brick's code is `first`) with their triangles,
    /// leaving out the bricks touched with no cell set (only [`touch_large`] finds such);
    /// clears the bitmap and the tables for the next cell.
    fn drain(&mut self, bitmap: &mut CellBitmap, first: u64) -> (CellBricks, BrickTriangles) {
        let mut bricks = Vec::new();
        let mut cell = BrickTriangles { ends: Vec::new(), triangles: Vec::new(), voxels: 0 };
        let mut end = 0u32;
        bitmap.drain_words(&mut self.touched, |wi, word| {
            let count = std::mem::take(&mut self.count[wi]);
            if word == 0 {
                // No list: its triangles are skipped below.
                self.last[wi] = u32::MAX;
                return;
            }
            bricks.push((first | wi as u64, word));
            cell.voxels += word.count_ones() as usize;
            // From here on `last` holds where the brick's list is filled to.
            self.last[wi] = end;
            end += count;
            cell.ends.push(end);
        });
        cell.triangles = vec![0; end as usize];
        for &(brick, mark) in &self.touches {
            let at = &mut self.last[brick as usize];
            if *at != u32::MAX {
                cell.triangles[*at as usize] = mark - 1;
                *at += 1;
            }
        }
        for &(brick, _) in &self.touches {
            self.last[brick as usize] = 0;
        }
        self.touches.clear();
        (bricks, cell)
    }
}

/// Whether a triangle is large enough in a sub-cube of `2^cell_bits` cells a side for
/// [`touch_large`]: the two longest sides of its bounds (each at most the sub-cube's side) span
/// at least `area` cells. Its bricks are then found faster at the bricks' scale (a rasterisation
/// of their own, set up at about the cost of telling a few dozen cells' bricks apart) than cell
/// by cell.
#[inline]
fn is_large(v: &[[f64; 3]; 3], cell_bits: u32, area: f64) -> bool {
    let side = f64::from(1u32 << cell_bits);
    let [x, y, z] = [0, 1, 2].map(|k| {
        let (lo, hi) = (v[0][k].min(v[1][k]).min(v[2][k]), v[0][k].max(v[1][k]).max(v[2][k]));
        (hi - lo + 1.0).min(side)
    });
    (x * y).max(y * z).max(z * x) >= area
}

/// [`is_large`]'s area: at 256 cells Spot's and Lucy's first pass at 2048³ and 4096³ took 7–9 %
/// less time, the dragon's, of small triangles, the same (BENCHMARKS.md, issue 11).
const LARGE_TRIANGLE_AREA: f64 = 256.0;

/// How far (in bricks) a brick is enlarged when [`touch_large`] finds the triangles that touch
/// it: 2^-24 of a brick, 2^-22 of a cell, where the cells' own test is decided within about
/// 2^-33 of a cell (the rounding of its predicates, [`Crossing`]), so that every triangle that
/// sets one of a brick's cells is found.
const BRICK_MARGIN: f64 = 1.0 / (1u64 << 24) as f64;

/// A large triangle's cells set in `bitmap`, and `touches` told that triangle `mark` (1 + its
/// position) touches every brick of the sub-cube `[origin, last]` that the rasterisation at the
/// bricks' scale finds: the triangle scaled by ¼ (exactly, a power of two), its test with cells
/// enlarged by [`BRICK_MARGIN`] (a brick holds a cell the triangle touches only if the triangle
/// touches the brick: each predicate of the test is monotone in the box; the margin keeps
/// rounding from losing one). It may find a brick none of whose cells the triangle sets (within
/// the margin, or by the cells' own rounding): the attributes' pass tests each cell of a brick of
/// several triangles, and [`BrickTouches::drain`] leaves out the bricks with no cell. Apart from
/// [`Binned::touch_bricks`]' loop (and not inlined), so that the small triangles' code there is
/// what it was without it.
#[inline(never)]
fn touch_large(
    v: &[[f64; 3]; 3],
    grid_max: u32,
    origin: [u32; 3],
    last: [u32; 3],
    bitmap: &mut CellBitmap,
    touches: &mut BrickTouches,
    mark: u32,
) {
    rasterize(v, grid_max, origin, last, |code, _| bitmap.set(code));
    let quarter = v.map(|p| p.map(|x| x * 0.25));
    let test = Overlap::with_margin(&quarter, BRICK_MARGIN);
    let (origin, last) = (origin.map(|c| c >> 2), last.map(|c| c >> 2));
    rasterize_by(&test, &quarter, grid_max >> 2, origin, last, |brick, _| touches.touch(brick as usize, mark));
}

/// A triangle's orthogonal projection as affine maps of the point projected: its barycentric
/// coordinates `v`, `w` (of the second and third corners) and its signed distance to the plane.
/// Where the projection falls inside the triangle it is the closest point, which is found so for
/// most voxels at the price of three dot products instead of [`closest_point`]'s case analysis.
struct NearestPoint {
    /// `v = bary_v[..3] · p + bary_v[3]`.
    bary_v: [f64; 4],
    /// `w = bary_w[..3] · p + bary_w[3]`.
    bary_w: [f64; 4],
    /// The signed distance `plane[..3] · p + plane[3]` (a unit normal).
    plane: [f64; 4],
    /// Whether the triangle is far enough from degenerate for [`NearestPoint::bary_ranges`].
    ranged: bool,
}

/// How far from a voxel's centre the nearest point of a triangle that touches the voxel can be:
/// half the cell's diagonal (√3/2), rounded up.
const NEAREST_REACH: f64 = 0.867;

/// The largest `d00·d11 / (d00·d11 − d01²)` (1 / sin² of the angle between two edges) for which
/// [`NearestPoint::bary_ranges`] is given: slivers beyond it are left to the point-by-point path,
/// where the affine maps' rounding could exceed the ranges' slack.
const MAX_SLIVER: f64 = 1e4;

/// What [`NearestPoint::bary_ranges`] adds to each side of a range, beyond its evaluation's
/// rounding: the difference between the affine maps and [`closest_point`]'s coordinates, which for
/// a triangle within [`MAX_SLIVER`] is many orders below it.
const BARY_SLACK: f64 = 1e-9;

impl NearestPoint {
    fn new(v: &[[f64; 3]; 3]) -> NearestPoint {
        let sub = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
        let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
        let (e0, e1) = (sub(v[1], v[0]), sub(v[2], v[0]));
        let (d00, d01, d11) = (dot(e0, e0), dot(e0, e1), dot(e1, e1));
        let denom = d00 * d11 - d01 * d01;
        let n = [e0[1] * e1[2] - e0[2] * e1[1], e0[2] * e1[0] - e0[0] * e1[2], e0[0] * e1[1] - e0[1] * e1[0]];
        let len = dot(n, n).sqrt();
        let affine = |g: [f64; 3]| {
            if denom > 0.0 && len > 0.0 && g.iter().all(|x| x.is_finite()) {
                [g[0], g[1], g[2], -dot(g, v[0])]
            } else {
                [f64::NAN; 4] // degenerate: no projection test passes, `closest_point` decides
            }
        };
        let gv = [0, 1, 2].map(|k| (d11 * e0[k] - d01 * e1[k]) / denom);
        let gw = [0, 1, 2].map(|k| (d00 * e1[k] - d01 * e0[k]) / denom);
        let ranged = denom > 0.0 && d00 * d11 <= MAX_SLIVER * denom;
        NearestPoint { bary_v: affine(gv), bary_w: affine(gw), plane: affine(n.map(|x| x / len)), ranged }
    }

    /// The ranges, within `0..=1`, of the barycentric coordinates `v` and `w` of the triangle's
    /// nearest point to any point of the box `lo..=hi`: the affine maps' ranges over the box
    /// (where a point's projection falls inside, its coordinates are the maps'; elsewhere the
    /// nearest point lies in the box too, given a box that holds every point within reach, and on
    /// the triangle's plane the maps give its coordinates), widened by their rounding and
    /// [`BARY_SLACK`]. `None` for a degenerate triangle or a sliver ([`MAX_SLIVER`]).
    fn bary_ranges(&self, lo: [f64; 3], hi: [f64; 3]) -> Option<([f64; 2], [f64; 2])> {
        if !self.ranged {
            return None;
        }
        let mid = [0, 1, 2].map(|k| 0.5 * (lo[k] + hi[k]));
        let half = [0, 1, 2].map(|k| 0.5 * (hi[k] - lo[k]));
        let range = |g: &[f64; 4]| {
            let at = g[0] * mid[0] + g[1] * mid[1] + g[2] * mid[2] + g[3];
            let spread: f64 = (0..3).map(|k| g[k].abs() * half[k]).sum();
            // The terms' size bounds the rounding of the maps at any point of the box.
            let size: f64 = (0..3).map(|k| g[k].abs() * (mid[k].abs() + half[k])).sum::<f64>() + g[3].abs();
            let slack = BARY_SLACK + size * 1e-14;
            [(at - spread - slack).max(0.0), (at + spread + slack).min(1.0)]
        };
        Some((range(&self.bary_v), range(&self.bary_w)))
    }

    /// [`closest_point`] of triangle `v` (the one this was made from) to `p`: the projection where
    /// it falls inside the closed triangle, the case analysis elsewhere. Always inlined: returned
    /// through the stack, the coordinates were read back before their stores had landed (a stall
    /// that cost a quarter of a coloured voxelization).
    #[inline(always)]
    fn closest(&self, v: &[[f64; 3]; 3], p: [f64; 3]) -> (f64, [f64; 3]) {
        let at = |g: &[f64; 4]| g[0] * p[0] + g[1] * p[1] + g[2] * p[2] + g[3];
        let (bv, bw) = (at(&self.bary_v), at(&self.bary_w));
        let bu = 1.0 - bv - bw;
        if bv >= 0.0 && bw >= 0.0 && bu >= 0.0 {
            let d = at(&self.plane);
            return (d * d, [bu, bv, bw]);
        }
        closest_point(v, p)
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

    /// The test for cells enlarged by `margin` on every side: each predicate's constant moved
    /// out by `margin` times its coefficients' absolute sum (the linear function's largest gain
    /// over the enlargement).
    fn with_margin(v: &[[f64; 3]; 3], margin: f64) -> Overlap {
        let mut t = Overlap::new(v);
        let grow = margin * (t.n[0].abs() + t.n[1].abs() + t.n[2].abs());
        t.d1 += grow;
        t.d2 -= grow;
        for e in t.edges.iter_mut().flatten() {
            e[2] += margin * (e[0].abs() + e[1].abs());
        }
        t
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

/// The cell of each of a 4³ brick's 64 Morton codes, from the brick's first.
const BRICK_OFFSETS: [[u8; 3]; 64] = {
    let mut table = [[0u8; 3]; 64];
    let mut code = 0;
    while code < 64 {
        let mut k = 0;
        while k < 3 {
            table[code][k] = ((code >> k) & 1 | (code >> (k + 2)) & 2) as u8;
            k += 1;
        }
        code += 1;
    }
    table
};

/// Bit `i` of a local coordinate (below `2^SUBCUBE_BITS`) moved to bit `3i`: [`morton::encode`]
/// by table for the cells of a sub-cube.
const LOCAL_SPREAD: [u32; 1 << SUBCUBE_BITS] = {
    let mut table = [0u32; 1 << SUBCUBE_BITS];
    let mut v = 0;
    while v < table.len() {
        let mut bit = 0;
        while bit < SUBCUBE_BITS {
            table[v] |= ((v as u32 >> bit) & 1) << (3 * bit);
            bit += 1;
        }
        v += 1;
    }
    table
};

/// The Morton code of cell `c` within the sub-cube whose first cell is `origin`.
#[inline]
fn local_code(c: [u32; 3], origin: [u32; 3]) -> u64 {
    let spread = |k: usize| LOCAL_SPREAD[(c[k] - origin[k]) as usize];
    u64::from(spread(0) | spread(1) << 1 | spread(2) << 2)
}

/// Calls `on_cell` with the local Morton code and the cell of every cell of the sub-cube
/// `[origin, last]` that the triangle touches.
fn rasterize(v: &[[f64; 3]; 3], grid_max: u32, origin: [u32; 3], last: [u32; 3], on_cell: impl FnMut(u64, [u32; 3])) {
    rasterize_by(&Overlap::new(v), v, grid_max, origin, last, on_cell);
}

/// [`rasterize`] by the test `t` of the triangle `v`.
#[inline]
fn rasterize_by(
    t: &Overlap,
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
    let mut set = |c: [u32; 3]| on_cell(local_code(c, origin), c);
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
    columns(t, w, lo, hi, &mut set);
}

/// [`rasterize`]'s walk for a triangle whose normal's dominant axis is `w`: rows across `w`,
/// columns along it. Each predicate of the overlap test is linear in the coordinate walked, so
/// the cells of a row that pass, and of a column, are one run, bounded by the crossings of its
/// predicates ([`Crossing`]); where a crossing is too close to a cell boundary for rounding to be
/// ruled out, that row or column is found by exact tests instead ([`run_ends`]).
fn columns(t: &Overlap, w: usize, lo: [u32; 3], hi: [u32; 3], set: &mut impl FnMut([u32; 3])) {
    let (a, b) = ((w + 1) % 3, (w + 2) % 3);
    let walk = Walk::new(t, w);
    let (s_lo, s_hi) = (-t.d1.max(t.d2), -t.d1.min(t.d2));
    let mut p = [0.0; 3];
    let (w_lo, w_hi) = (f64::from(lo[w]), f64::from(hi[w]));
    // The projection across `a` depends on the column's `b` only: its range for each `b`, once
    // (NaN where a crossing is uncertain: a plain array of ranges measured faster than one of
    // options). The sub-cube bounds `b` to `2^SUBCUBE_BITS` values.
    let mut across_a = [(f64::NAN, f64::NAN); 1 << SUBCUBE_BITS];
    for cb in lo[b]..=hi[b] {
        let pb = f64::from(cb);
        let range = walk
            .across_a
            .iter()
            .try_fold((w_lo, w_hi), |run, e| e.passing(e.other * pb + e.constant).map(|r| meet(run, r)));
        across_a[(cb - lo[b]) as usize] = range.unwrap_or((f64::NAN, f64::NAN));
    }
    for ca in lo[a]..=hi[a] {
        p[a] = f64::from(ca);
        // The row: the projection across `w`, walked along `b`.
        let row = walk.row.iter().try_fold((f64::from(lo[b]), f64::from(hi[b])), |run, e| {
            e.passing(e.other * p[a] + e.constant).map(|r| meet(run, r))
        });
        let (b0, b1) = match row {
            Some((from, to)) if from <= to => (from as u32, to as u32),
            Some(_) => continue,
            None => {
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
                let Some(run) = run_ends(lo[b], hi[b], row_lo, row_hi, in_row) else { continue };
                run
            }
        };
        // The projection across `b` depends on the column's `a` only: one range for the row.
        let across_b = walk
            .across_b
            .iter()
            .try_fold((w_lo, w_hi), |run, e| e.passing(e.other * p[a] + e.constant).map(|r| meet(run, r)));
        for cb in b0..=b1 {
            p[b] = f64::from(cb);
            let rest = t.n[a] * p[a] + t.n[b] * p[b];
            let plane = walk.plane.passing_between(rest + t.d1, rest + t.d2);
            let by_b = across_a[(cb - lo[b]) as usize];
            let column = across_b.zip(plane).map(|(r, s)| meet(meet(r, s), by_b)).filter(|_| !by_b.0.is_nan());
            let (w_first, w_last) = match column {
                Some((from, to)) if from <= to => (from as u32, to as u32),
                Some(_) => continue,
                None => {
                    // n·p must lie in [s_lo, s_hi]: the column's estimate. Cells more than one
                    // cell outside it fail the plane test (|n_w| is n's largest component, so
                    // rounding moves the estimate by far less than a cell).
                    let (mut w0, mut w1) = ((s_lo - rest) / t.n[w], (s_hi - rest) / t.n[w]);
                    if w0 > w1 {
                        std::mem::swap(&mut w0, &mut w1);
                    }
                    let from = (w0.floor() - 1.0).max(w_lo);
                    let to = (w1.ceil() + 1.0).min(w_hi);
                    if from > to {
                        continue;
                    }
                    let in_column = |cw: u32| {
                        let mut q = p;
                        q[w] = f64::from(cw);
                        t.plane(q) && t.projection(a, q) && t.projection(b, q)
                    };
                    let Some(run) = run_ends(from as u32, to as u32, w0, w1, in_column) else { continue };
                    run
                }
            };
            // One loop per axis, each placing the coordinates by constant indices: a cell
            // assembled by indexing with `w` went through memory, and reading it back stalled on
            // the partial stores (a third of the rasterizer's time).
            match w {
                0 => (w_first..=w_last).for_each(|cw| set([cw, ca, cb])),
                1 => (w_first..=w_last).for_each(|cw| set([cb, cw, ca])),
                _ => (w_first..=w_last).for_each(|cw| set([ca, cb, cw])),
            }
        }
    }
}

/// The intersection of two ranges of cells (empty when `from > to`).
#[inline]
fn meet(r: (f64, f64), s: (f64, f64)) -> (f64, f64) {
    (r.0.max(s.0), r.1.min(s.1))
}

/// How far, in cells, a crossing's estimate must be from a cell boundary to be trusted: 2^-44 of
/// the largest coordinate a crossing can involve (see [`Crossing::new`]).
const CROSSING_SLACK: f64 = 1.0 / (1u64 << 44) as f64;

/// The largest cell coordinate of any grid, plus one.
const COORDINATE_LIMIT: f64 = (1u64 << Depth::MAX) as f64;

/// One linear predicate of the overlap test along the axis walked, `alpha·x + other·o + constant
/// >= 0` for a cell at `x` whose other coordinate in the predicate is `o`, evaluated in `f64` as
/// [`Overlap`] does.
///
/// Its cells are those on one side of the real root `r = −(other·o + constant) / alpha`, except
/// within rounding of it. The f64 evaluation errs by at most `γ₄ (|alpha·x| + |other·o| +
/// |constant|)` (Higham, *Accuracy and Stability of Numerical Algorithms*, §3.1; `γ₄ ≈ 4u`, `u =
/// 2^-53`), i.e. by `γ₄ (|x| + M / |alpha|)` cells with `M = |other|·L + |constant|`, `L` the
/// largest coordinate, and the estimate `r̂` of `r` (two roundings in the numerator, one in the
/// reciprocal and one in the product) by at most `4.1u · M / |alpha|`. So when `r̂` is more than
/// `8u (L + M / |alpha|)` from every integer, each cell's evaluated sign is its side of `r̂`;
/// `tol` asks 64 times that ([`CROSSING_SLACK`]; the plane test's bound, with two roundings more,
/// is about `9.1u (…)`, still 56 times under it). Closer (a fraction of about `2 · tol` of the
/// crossings), the caller falls back on exact tests.
#[derive(Clone, Copy)]
struct Crossing {
    alpha: f64,
    other: f64,
    constant: f64,
    inv_alpha: f64,
    tol: f64,
}

impl Crossing {
    /// The predicate `alpha·x + other·o + constant >= 0`; `magnitude` bounds `|other·o| +
    /// |constant|` over the grid.
    fn new(alpha: f64, other: f64, constant: f64, magnitude: f64) -> Crossing {
        let (inv_alpha, tol) = crossing_tolerance(alpha, magnitude);
        Crossing { alpha, other, constant, inv_alpha, tol }
    }

    /// A projection's edge function `(e[0], e[1], e[2])`, walked along its `along`-th coordinate.
    fn edge(e: [f64; 3], along: usize) -> Crossing {
        let (alpha, other) = if along == 0 { (e[0], e[1]) } else { (e[1], e[0]) };
        Crossing::new(alpha, other, e[2], other.abs() * COORDINATE_LIMIT + e[2].abs())
    }

    /// The cells `[from, to]` (either end may be infinite) where the predicate holds, given
    /// `beta = other·o + constant` evaluated as `fl(fl(other·o) + constant)` — or `None` when
    /// rounding could decide a cell next to the crossing. With `alpha == 0` that `beta` is the
    /// overlap test's own value of the predicate (`0·x` adds an exact zero), whatever `x`.
    #[inline]
    fn passing(&self, beta: f64) -> Option<(f64, f64)> {
        if self.alpha == 0.0 {
            return Some(if beta >= 0.0 {
                (f64::NEG_INFINITY, f64::INFINITY)
            } else {
                (f64::INFINITY, f64::NEG_INFINITY)
            });
        }
        let boundary = certified_floor(-beta * self.inv_alpha, self.tol)?;
        Some(if self.alpha > 0.0 { (boundary + 1.0, f64::INFINITY) } else { (f64::NEG_INFINITY, boundary) })
    }
}

/// `1 / alpha` and the distance from a cell boundary beyond which a crossing of `alpha·x + beta`
/// is trusted, `magnitude` bounding `|beta|`'s terms over the grid (see [`Crossing`]).
fn crossing_tolerance(alpha: f64, magnitude: f64) -> (f64, f64) {
    let inv_alpha = 1.0 / alpha;
    // Below 1e-100 products may underflow, where the error bound does not hold (and the plane
    // test's product of two such values could round to zero): exact tests only.
    let tol = if alpha.abs() < 1e-100 {
        f64::INFINITY
    } else {
        CROSSING_SLACK * (COORDINATE_LIMIT + magnitude * inv_alpha.abs())
    };
    (inv_alpha, tol)
}

/// The floor of `root` when `root` is more than `tol` from every integer and within the
/// coordinates a crossing can involve (beyond them, a cell's side of it is the same for every
/// cell: ±`COORDINATE_LIMIT` stands in for it), else `None`.
#[inline]
fn certified_floor(root: f64, tol: f64) -> Option<f64> {
    if root.abs() < COORDINATE_LIMIT {
        // `floor` without a libm call (baseline x86-64 has no rounding instruction).
        let truncated = (root as i64) as f64;
        let floor = truncated - f64::from(u8::from(truncated > root));
        let frac = root - floor;
        (frac > tol && frac < 1.0 - tol).then_some(floor)
    } else if root >= COORDINATE_LIMIT && tol < 1.0 {
        Some(COORDINATE_LIMIT)
    } else if root <= -COORDINATE_LIMIT && tol < 1.0 {
        Some(-COORDINATE_LIMIT - 1.0)
    } else {
        None // NaN: `alpha` too small for its reciprocal
    }
}

/// The plane test along the column: `n·p + d1` and `n·p + d2` of opposite signs, i.e. the cells
/// between the two crossings (in either order).
#[derive(Clone, Copy)]
struct PlaneCrossings {
    inv_alpha: f64,
    tol: f64,
}

impl PlaneCrossings {
    /// The cells between the crossings of `alpha·x + beta1` and `alpha·x + beta2`, or `None`
    /// when rounding could decide a cell next to either.
    #[inline]
    fn passing_between(&self, beta1: f64, beta2: f64) -> Option<(f64, f64)> {
        let r1 = certified_floor(-beta1 * self.inv_alpha, self.tol)?;
        let r2 = certified_floor(-beta2 * self.inv_alpha, self.tol)?;
        Some((r1.min(r2) + 1.0, r1.max(r2)))
    }
}

/// The crossings of a triangle's predicates along its columns and rows (see [`columns`]).
struct Walk {
    /// The projection across `w`, walked along `b`, its other coordinate `a`.
    row: [Crossing; 3],
    /// The projection across `a` (coordinates `(b, w)`), walked along `w`, its other coordinate `b`.
    across_a: [Crossing; 3],
    /// The projection across `b` (coordinates `(w, a)`), walked along `w`, its other coordinate `a`.
    across_b: [Crossing; 3],
    plane: PlaneCrossings,
}

impl Walk {
    fn new(t: &Overlap, w: usize) -> Walk {
        let (a, b) = ((w + 1) % 3, (w + 2) % 3);
        let magnitude = (t.n[a].abs() + t.n[b].abs()) * COORDINATE_LIMIT + t.d1.abs().max(t.d2.abs());
        let (inv_alpha, tol) = crossing_tolerance(t.n[w], magnitude);
        Walk {
            row: t.edges[w].map(|e| Crossing::edge(e, 1)),
            across_a: t.edges[a].map(|e| Crossing::edge(e, 1)),
            across_b: t.edges[b].map(|e| Crossing::edge(e, 0)),
            plane: PlaneCrossings { inv_alpha, tol },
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
    use crate::NoProgress;
    use crate::mesh::Material;

    /// An attribute asked point by point: `constant_over` never answers.
    struct PointByPoint<A>(A);

    /// An attribute that counts the times `constant_over` answers.
    struct Counted<'c, A>(A, &'c std::sync::atomic::AtomicUsize);

    impl<A: PointAttribute> PointAttribute for Counted<'_, A> {
        type Value = A::Value;
        fn at(&self, bary: [f64; 3]) -> A::Value {
            self.0.at(bary)
        }
        fn constant_over(&self, v: [f64; 2], w: [f64; 2]) -> Option<A::Value> {
            let c = self.0.constant_over(v, w);
            self.1.fetch_add(usize::from(c.is_some()), std::sync::atomic::Ordering::Relaxed);
            c
        }
    }

    impl<A: PointAttribute> PointAttribute for PointByPoint<A> {
        type Value = A::Value;
        fn at(&self, bary: [f64; 3]) -> A::Value {
            self.0.at(bary)
        }
        fn constant_over(&self, _: [f64; 2], _: [f64; 2]) -> Option<A::Value> {
            None
        }
    }

    /// The rule of [`voxelize_coloured`] the plain way: every triangle rasterised over every
    /// sub-cube it is binned in, each voxel keeping the nearest of the triangles that touch it (by
    /// its distance rounded to `f32`, ties to the lower index) and the value there; in voxel
    /// order. None of the two passes' shortcuts (brick lists, one value a brick, overlap tests
    /// voxel by voxel) is used.
    fn attributes_by_nearest_triangle<A: PointAttribute>(
        binned: &Binned,
        prepare: impl Fn(usize) -> A,
    ) -> Vec<(u64, A::Value)> {
        let mut nearest: std::collections::HashMap<u64, ((u32, u32), A::Value)> = Default::default();
        for group in &binned.groups {
            let (_, origin, last) = binned.subcube(group.start);
            for &(_, t) in &binned.pairs[group.clone()] {
                let v = &binned.tris[t as usize];
                let (projection, attribute) = (NearestPoint::new(v), prepare(t as usize));
                rasterize(v, binned.grid_max, origin, last, |_, c| {
                    let (d2, bary) = projection.closest(v, c.map(|x| f64::from(x) + 0.5));
                    let key = ((d2 as f32).to_bits(), t);
                    let entry = nearest.entry(morton::encode(c[0], c[1], c[2])).or_insert((key, attribute.at(bary)));
                    if key < entry.0 {
                        *entry = (key, attribute.at(bary));
                    }
                });
            }
        }
        let mut voxels: Vec<(u64, A::Value)> = nearest.into_iter().map(|(code, (_, value))| (code, value)).collect();
        voxels.sort_unstable_by_key(|&(code, _)| code);
        voxels
    }

    /// Both passes give every voxel the value of its nearest triangle, as the plain rule does: on
    /// Spot's colours (textured: most bricks one texel's colour, some of several triangles whose
    /// colours differ), on its smooth normals (never one value over a brick, so every voxel of a
    /// brick of several triangles is settled by the overlap tests), and on a mesh of triangles
    /// that cross and overlap each other in one brick, coloured apart — each with the bricks'
    /// triangles found at the bricks' scale for every triangle, for none, and as a build finds
    /// them.
    #[test]
    fn attributed_voxels_take_their_nearest_triangles_value() {
        fn check<A: PointAttribute>(name: &str, binned: &mut Binned, prepare: impl Fn(usize) -> A + Sync)
        where
            A::Value: std::fmt::Debug,
        {
            let expected = attributes_by_nearest_triangle(binned, &prepare);
            for area in [0.0, f64::INFINITY, LARGE_TRIANGLE_AREA] {
                binned.large_triangle_area = area;
                let cells = 0..binned.cell_count();
                let (bricks, values) = binned.rasterize_attributed(cells, &NoProgress, &prepare).unwrap();
                let codes = expand_bricks(&bricks);
                assert_eq!(codes.len(), expected.len(), "{name} ({area}): voxels");
                for (i, (&code, &value)) in codes.iter().zip(&values).enumerate() {
                    assert_eq!((code, value), expected[i], "{name} ({area}): voxel {i}");
                }
            }
        }
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/models/spot.obj");
        let spot = Mesh::load(&path).unwrap();
        let frame = GridFrame::enclosing(&spot.bounds());
        let mut binned = Binned::new(&spot, &frame, Depth::new(8).unwrap());
        let colours = SurfaceColours::new(&spot);
        check("spot colours", &mut binned, |t| colours.triangle(t));
        let smooth = SmoothNormals::new(&spot);
        check("spot normals", &mut binned, |t| smooth.triangle(t));
        // A fan of crossing triangles through one brick, each its own colour.
        let mut fan = Mesh::from_parts(
            "fan",
            vec![[0.0, 0.0, 0.0], [8.0, 8.0, 8.0], [8.0, 0.0, 3.0], [0.0, 8.0, 5.0], [3.0, 3.0, 0.0], [5.0, 5.0, 8.0]],
            vec![[0, 1, 2], [0, 1, 3], [2, 3, 4], [2, 3, 5], [4, 5, 0], [4, 5, 1]],
        )
        .unwrap();
        fan.appearance = Some(Appearance {
            materials: (0..6).map(|m| Material { base: [0.1 * m as f32, 0.5, 1.0, 1.0], texture: None }).collect(),
            triangle_materials: (0..6).collect(),
            ..Default::default()
        });
        let frame = GridFrame::enclosing(&fan.bounds());
        let mut binned = Binned::new(&fan, &frame, Depth::new(3).unwrap());
        let colours = SurfaceColours::new(&fan);
        check("fan", &mut binned, |t| colours.triangle(t));
        // Triangles on the bricks' boundaries and corners, crossing each other, coloured apart.
        let lattice = lattice_triangles();
        let mut binned = Binned::new(&lattice, &GridFrame::UNIT, Depth::new(5).unwrap());
        let colours = SurfaceColours::new(&lattice);
        check("lattice", &mut binned, |t| colours.triangle(t));
    }

    /// Triangles of the unit cube at 32³ whose corners lie on quarters of cells — many on the
    /// corners, edges and faces of 4³ bricks, where a cell's test is decided by equality — with a
    /// box whose faces lie on brick boundaries, random slivers and degenerate ones among them;
    /// each its own colour.
    fn lattice_triangles() -> Mesh {
        let mut x = 11u64;
        let mut next = |n: u64| {
            x = x.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
            (x >> 33) % n
        };
        let mut positions: Vec<[f32; 3]> = Vec::new();
        let mut triangles = Vec::new();
        let mut add = |positions: &mut Vec<[f32; 3]>, corners: [[f32; 3]; 3]| {
            let first = positions.len() as u32;
            positions.extend(corners);
            triangles.push([first, first + 1, first + 2]);
        };
        // A box from brick corner (4, 8, 4) to (20, 24, 16), in cells: its faces on brick planes.
        let (lo, hi) = ([4.0f32, 8.0, 4.0], [20.0f32, 24.0, 16.0]);
        let corner = |i: usize| [0, 1, 2].map(|k| if i >> k & 1 == 1 { hi[k] } else { lo[k] } / 32.0);
        for [a, b, c, d] in [[0, 1, 3, 2], [4, 5, 7, 6], [0, 1, 5, 4], [2, 3, 7, 6], [0, 2, 6, 4], [1, 3, 7, 5]] {
            add(&mut positions, [corner(a), corner(b), corner(c)]);
            add(&mut positions, [corner(a), corner(c), corner(d)]);
        }
        for i in 0..300 {
            // Corners on quarters of cells (most on brick lattice points when `step` is 16), large
            // and small triangles, some with two corners equal (degenerate) or three in a line.
            let step = [16, 4, 1][i % 3];
            let point = |next: &mut dyn FnMut(u64) -> u64| [0; 3].map(|_| (next(128 / step + 1) * step) as f32 / 128.0);
            let a = point(&mut next);
            let b = if i % 17 == 0 { a } else { point(&mut next) };
            let c = if i % 23 == 0 {
                [0, 1, 2].map(|k| 2.0 * b[k] - a[k]).map(|v| v.clamp(0.0, 1.0))
            } else {
                point(&mut next)
            };
            add(&mut positions, [a, b, c]);
        }
        let count = triangles.len();
        let mut mesh = Mesh::from_parts("lattice", positions, triangles).unwrap();
        mesh.appearance = Some(Appearance {
            materials: (0..count)
                .map(|m| Material {
                    base: [(m % 7) as f32 / 7.0, (m % 11) as f32 / 11.0, (m % 13) as f32 / 13.0, 1.0],
                    texture: None,
                })
                .collect(),
            triangle_materials: (0..count as u32).collect(),
            ..Default::default()
        });
        mesh
    }

    /// The bricks' triangles found at the bricks' scale (here for every triangle) hold every
    /// triangle found as the cells are set, and nothing else on the lattice's brick boundaries
    /// (a triangle is listed more there only within the margin of a brick it does not touch).
    #[test]
    fn bricks_found_at_the_bricks_scale_hold_the_triangles_found_cell_by_cell() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/models/spot.obj");
        let spot = Mesh::load(&path).unwrap();
        let spot_frame = GridFrame::enclosing(&spot.bounds());
        let lattice = lattice_triangles();
        for (name, mesh, frame, depth) in [("spot", &spot, spot_frame, 9), ("lattice", &lattice, GridFrame::UNIT, 5)] {
            let mut binned = Binned::new(mesh, &frame, Depth::new(depth).unwrap());
            let cells = 0..binned.cell_count();
            binned.large_triangle_area = f64::INFINITY;
            let (bricks, by_cells) = binned.touch_bricks(cells.clone(), &NoProgress).unwrap();
            binned.large_triangle_area = 0.0;
            let (same, by_bricks) = binned.touch_bricks(cells, &NoProgress).unwrap();
            assert_eq!(bricks, same, "{name}: the bricks");
            let (mut listed, mut more) = (0, 0);
            for (c, (a, b)) in by_cells.iter().zip(&by_bricks).enumerate() {
                assert_eq!(a.voxels, b.voxels, "{name}: cell {c}");
                for k in 0..bricks[c].len() {
                    let (a, b) = (a.listed(k), b.listed(k));
                    assert!(
                        b.is_sorted() && a.iter().all(|t| b.contains(t)),
                        "{name}: cell {c} brick {k}: {a:?} ⊄ {b:?}"
                    );
                    (listed, more) = (listed + a.len(), more + b.len() - a.len());
                }
            }
            assert!(listed > 1000, "{name}: {listed} listed");
            assert_eq!(more, 0, "{name}: {more} more of {listed}");
        }
    }

    /// A triangle that passes within the margin of bricks it does not touch (the plane x + y =
    /// 16 + 2^-35, in cells, past the corner of the bricks at x, y < 8) lists itself in them at
    /// the bricks' scale, with no cell set there: those bricks are left out, and the bricks and
    /// their triangles are those found cell by cell.
    #[test]
    fn bricks_touched_only_within_the_margin_are_left_out() {
        let mesh = Mesh::from_parts(
            "past a corner",
            vec![[4.0 / 32.0, 12.0 / 32.0, 0.0], [12.0 / 32.0, 4.0 / 32.0, 0.0], [4.0 / 32.0, 12.0 / 32.0, 0.5]],
            vec![[0, 1, 2]],
        )
        .unwrap();
        // Cells shifted by 2^-35 along x: no f32 corner could be so near the bricks' corner.
        let frame = GridFrame { origin: [-(2f64.powi(-40)), 0.0, 0.0], side: 1.0 };
        let mut binned = Binned::new(&mesh, &frame, Depth::new(5).unwrap());
        assert_eq!(binned.tris[0][0][0], 4.0 + 2f64.powi(-35));
        let cells = 0..binned.cell_count();
        binned.large_triangle_area = f64::INFINITY;
        let (bricks, by_cells) = binned.touch_bricks(cells.clone(), &NoProgress).unwrap();
        binned.large_triangle_area = 0.0;
        let (same, by_bricks) = binned.touch_bricks(cells, &NoProgress).unwrap();
        assert_eq!(bricks, same);
        assert!(bricks[0].iter().all(|&(_, word)| word != 0));
        assert_eq!((&by_cells[0].ends, &by_cells[0].triangles), (&by_bricks[0].ends, &by_bricks[0].triangles));
        // The brick at (1, 1, 0), below x + y = 16, holds no cell of it.
        let corner = morton::encode(1, 1, 0);
        assert!(bricks[0].iter().all(|&(code, _)| code != corner));
    }

    /// The colours told a brick at a time, where `constant_over` answers, equal those asked point
    /// by point, to the bit: on the bundled Spot as it is, tinted (a base colour that is not
    /// white), with its texture replaced by blocks of 24 × 24 texels (about three bricks wide),
    /// clamped and mirrored with coordinates beyond `0..1`, and with an untextured material.
    #[test]
    fn colours_told_a_brick_at_a_time_equal_those_asked_point_by_point() {
        use crate::mesh::Wrap;
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/models/spot.obj");
        let spot = Mesh::load(&path).unwrap();
        let mut tinted = spot.clone();
        let a = tinted.appearance.as_mut().unwrap();
        a.materials[0].base = [0.5, 0.8, 1.0, 1.0];
        let mut blocks = spot.clone();
        let a = blocks.appearance.as_mut().unwrap();
        let t = &mut a.textures[0];
        let (w, h) = (t.width as usize, t.height as usize);
        t.texels = (0..w * h).map(|i| [((i % w) / 24 * 40) as u8, ((i / w) / 24 * 70) as u8, 9, 255]).collect();
        let mut wrapped = blocks.clone();
        let a = wrapped.appearance.as_mut().unwrap();
        a.textures[0].wrap = [Wrap::ClampToEdge, Wrap::MirroredRepeat];
        a.corner_uvs.iter_mut().for_each(|uv| *uv = uv.map(|c| 3.0 * c - 1.0));
        let mut untextured = spot.clone();
        let a = untextured.appearance.as_mut().unwrap();
        a.materials.push(crate::mesh::Material { base: [0.2, 0.4, 0.6, 1.0], texture: None });
        a.triangle_materials.iter_mut().step_by(3).for_each(|m| *m = 1);
        // With the coordinates tripled most footprints wrap, which the shortcut leaves alone.
        let cases = [("spot", &spot, true), ("tinted", &tinted, true), ("blocks", &blocks, true)];
        for (name, mesh, mostly) in
            cases.into_iter().chain([("wrapped", &wrapped, false), ("untextured", &untextured, true)])
        {
            let frame = GridFrame::enclosing(&mesh.bounds());
            let depth = Depth::new(8).unwrap();
            let binned = Binned::new(mesh, &frame, depth);
            let colours = SurfaceColours::new(mesh);
            let cells = 0..binned.cell_count();
            let told = std::sync::atomic::AtomicUsize::new(0);
            let (bricks, fast) = binned
                .rasterize_attributed(cells.clone(), &NoProgress, |t| Counted(colours.triangle(t), &told))
                .unwrap();
            let (same, slow) =
                binned.rasterize_attributed(cells, &NoProgress, |t| PointByPoint(colours.triangle(t))).unwrap();
            assert_eq!(bricks, same, "{name}");
            let differ = fast.iter().zip(&slow).filter(|(a, b)| a != b).count();
            assert_eq!(differ, 0, "{name}: {differ} of {} voxels", fast.len());
            // The shortcut is taken (a brick's triangle at a time), else this tests nothing.
            let told = told.into_inner();
            let enough = if mostly { bricks.iter().map(Vec::len).sum::<usize>() / 2 } else { 10 };
            assert!(told > enough, "{name}: {told} answers");
        }
    }

    /// The projection shortcut finds the point `closest_point`'s case analysis finds, on random
    /// triangles (slivers and degenerate ones among them) and points on both sides of the plane.
    #[test]
    fn nearest_points_by_projection_equal_the_case_analysis() {
        let mut x = 3u64;
        let mut unit = || {
            x = x.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
            (x >> 11) as f64 / (1u64 << 53) as f64
        };
        let (mut inside, mut total) = (0, 0);
        for case in 0..2000 {
            let mut v: [[f64; 3]; 3] = std::array::from_fn(|_| std::array::from_fn(|_| 100.0 * unit()));
            match case % 5 {
                3 => v[2] = [0, 1, 2].map(|k| v[0][k] + 1e-7 * (v[1][k] - v[0][k]) + 1e-9), // a sliver
                4 => v[2] = v[1],                                                           // degenerate
                _ => {}
            }
            let near = NearestPoint::new(&v);
            let point = |b: [f64; 3]| [0, 1, 2].map(|k| b[0] * v[0][k] + b[1] * v[1][k] + b[2] * v[2][k]);
            for i in 0..50 {
                // Half the points anywhere, half near the triangle (over its inside, mostly).
                let p = if i % 2 == 0 {
                    [0, 1, 2].map(|_| 120.0 * unit() - 10.0)
                } else {
                    let (s, t) = (unit(), unit());
                    let (s, t) = if s + t > 1.0 { (1.0 - s, 1.0 - t) } else { (s, t) };
                    let q = point([1.0 - s - t, s, t]);
                    [0, 1, 2].map(|k| q[k] + 4.0 * unit() - 2.0)
                };
                let (d2, bary) = near.closest(&v, p);
                let (want_d2, want) = closest_point(&v, p);
                let (q, r) = (point(bary), point(want));
                assert!((d2 - want_d2).abs() <= 1e-9 * want_d2.max(1.0), "{v:?} {p:?}: {d2} against {want_d2}");
                assert!((0..3).all(|k| (q[k] - r[k]).abs() <= 1e-6), "{v:?} {p:?}: {q:?} against {r:?}");
                inside += usize::from(want.iter().all(|&b| b > 0.0));
                total += 1;
            }
        }
        // Many points project inside their triangle, where the shortcut answers.
        assert!(inside * 10 > total, "{inside} of {total}");
    }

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
    fn certified_floor_trusts_only_roots_clear_of_cell_boundaries() {
        let tol = 1e-6;
        assert_eq!(certified_floor(3.5, tol), Some(3.0));
        assert_eq!(certified_floor(-3.5, tol), Some(-4.0));
        assert_eq!(certified_floor(0.25, tol), Some(0.0));
        for near in [3.0, 3.0 + 1e-7, 3.0 - 1e-7, -2.0, 0.0, -1e-9] {
            assert_eq!(certified_floor(near, tol), None, "{near}");
        }
        assert_eq!(certified_floor(3.5, 0.6), None);
        assert_eq!(certified_floor(f64::NAN, tol), None);
        assert_eq!(certified_floor(1e30, tol), Some(COORDINATE_LIMIT));
        assert_eq!(certified_floor(f64::NEG_INFINITY, tol), Some(-COORDINATE_LIMIT - 1.0));
        assert_eq!(certified_floor(1e30, f64::INFINITY), None);
    }

    #[test]
    fn crossings_on_cell_boundaries_and_deep_grids_voxelize_as_the_exhaustive_reference() {
        // Small triangles anywhere in grids up to 2^21 a side (where a crossing's rounding is
        // largest): vertices on cell corners (crossings exactly on cell boundaries, which the
        // walk must leave to exact tests), edges parallel to an axis (predicates that do not
        // change along a walk) and vertices anywhere.
        let mut bits = crate::test_support::xorshift(0x2545_f491_4f6c_dd1d);
        for d in [9, 14, Depth::MAX] {
            let depth = Depth::new(d).unwrap();
            let grid = depth.grid() as f64;
            let mut below = |n: f64| ((bits() >> 11) as f64 / (1u64 << 53) as f64 * n).floor();
            // Two point triangles at the corners fix the grid to the unit cube.
            let mut positions = vec![[0.0f32; 3], [1.0; 3]];
            let mut triangles = vec![[0, 0, 0], [1, 1, 1]];
            for i in 0..240u32 {
                let base = [0; 3].map(|_| below(grid - 16.0));
                let corner = |off: [f64; 3]| [0, 1, 2].map(|k| ((base[k] + off[k]) / grid) as f32);
                let step = |below: &mut dyn FnMut(f64) -> f64| match i % 3 {
                    0 => [0; 3].map(|_| below(12.0)),
                    1 => [0; 3].map(|_| below(12.0) + below(1024.0) / 1024.0),
                    _ => [0; 3].map(|_| below(12.0) + below(3.0) / 3.0),
                };
                let o = step(&mut below);
                let mut q = step(&mut below);
                let r = step(&mut below);
                if i % 3 == 1 {
                    q = [q[0], o[1], o[2]]; // an edge parallel to x
                }
                let first = positions.len() as u32;
                positions.extend([corner(o), corner(q), corner(r)]);
                triangles.push([first, first + 1, first + 2]);
            }
            let mesh = Mesh::from_parts("crossings", positions, triangles).unwrap();
            let frame = GridFrame::enclosing(&mesh.bounds());
            assert_eq!((frame.origin, frame.side), ([0.0; 3], 1.0));
            let fast = voxelize(&mesh, &frame, depth, &crate::NoProgress).unwrap();
            let slow = voxelize_reference(&mesh, &frame, depth).unwrap();
            assert!(fast.len() > 2000, "{}", fast.len());
            assert_eq!(fast.difference_count(&slow), 0, "depth {d}");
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
