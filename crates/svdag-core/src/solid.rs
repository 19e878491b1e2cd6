//! Solid voxelization (issue 12, `--fill solid`): the surface voxels and every voxel whose centre
//! lies inside the closed mesh, by the **parity rule along grid columns**: the line through a
//! column's centres (`x + ½`, `y + ½`, along `z`) crosses the surface an even number of times
//! when the mesh is closed; a centre is inside when an odd number of crossings lie below it.
//!
//! Crossings are counted exactly once where the line passes through an edge or a vertex shared
//! by several triangles: each triangle is taken counter-clockwise in the `xy` projection and owns
//! the points of its top and left edges only (the rasterization tie rule), so the triangles that
//! meet along an edge never both count it. Triangles whose projection has no area (parallel to
//! `z`) are skipped: the line runs along them or misses them, and their neighbours' crossings
//! already count the surface. A column with an odd number of crossings means the mesh is not
//! closed there: [`Error::OpenMesh`].

use crate::budget::MemoryBudget;
use crate::error::BudgetedWork;
use crate::mesh::Mesh;
use crate::voxelize::GridFrame;
use crate::{Depth, Error, Result, VoxelSet, morton};

/// The surface `surface` of `mesh` (in `frame` at `depth`) with the mesh's inside filled; `name`
/// goes into errors. The filled set's size is checked against `budget` before it is made.
pub fn fill_solid(
    name: &str,
    mesh: &Mesh,
    frame: &GridFrame,
    surface: &VoxelSet,
    budget: &MemoryBudget,
) -> Result<VoxelSet> {
    let depth: Depth = surface.depth();
    let g = depth.grid() as i64;
    let tris: Vec<[[f64; 3]; 3]> =
        mesh.triangles.iter().map(|t| t.map(|i| frame.to_grid(depth, mesh.positions[i as usize]))).collect();
    // Every crossing: (column x + g·y, z).
    let mut crossings: Vec<(u64, f64)> = Vec::new();
    for v in &tris {
        let [a, b, c] = *v;
        let area = orient(a, b, c);
        if area == 0.0 || !area.is_finite() {
            continue;
        }
        // Counter-clockwise in xy.
        let (a, b, c) = if area > 0.0 { (a, b, c) } else { (a, c, b) };
        let lo = |k: usize| (a[k].min(b[k]).min(c[k]) - 0.5).ceil().max(0.0) as i64;
        let hi = |k: usize| ((a[k].max(b[k]).max(c[k]) - 0.5).floor() as i64).min(g - 1);
        for y in lo(1)..=hi(1) {
            for x in lo(0)..=hi(0) {
                let p = [x as f64 + 0.5, y as f64 + 0.5, 0.0];
                let (w0, w1, w2) = (orient(b, c, p), orient(c, a, p), orient(a, b, p));
                if !(owns(w0, b, c) && owns(w1, c, a) && owns(w2, a, b)) {
                    continue;
                }
                let sum = w0 + w1 + w2;
                let z = (w0 * a[2] + w1 * b[2] + w2 * c[2]) / sum;
                crossings.push((x as u64 + (g as u64) * y as u64, z));
            }
        }
    }
    crossings.sort_by(|p, q| p.0.cmp(&q.0).then(p.1.total_cmp(&q.1)));
    // Inside runs of each column: centres k + ½ in [z0, z1).
    let mut runs: Vec<(u64, i64, i64)> = Vec::new();
    let mut inside_voxels = 0u64;
    for column in crossings.chunk_by(|p, q| p.0 == q.0) {
        if column.len() % 2 == 1 {
            let (x, y) = (column[0].0 % g as u64, column[0].0 / g as u64);
            return Err(Error::OpenMesh { path: name.into(), column: [x as u32, y as u32] });
        }
        for pair in column.chunks_exact(2) {
            let first = ((pair[0].1 - 0.5).ceil().max(0.0) as i64).min(g);
            let end = ((pair[1].1 - 0.5).ceil().max(0.0) as i64).min(g);
            if end > first {
                runs.push((pair[0].0, first, end));
                inside_voxels += (end - first) as u64;
            }
        }
    }
    budget.check(
        BudgetedWork::Expansion,
        name,
        crate::budget::expansion_bytes(inside_voxels + surface.len() as u64),
    )?;
    let mut codes: Vec<u64> = surface.codes().to_vec();
    codes.reserve(inside_voxels as usize);
    for (column, first, end) in runs {
        let (x, y) = ((column % g as u64) as u32, (column / g as u64) as u32);
        codes.extend((first..end).map(|z| morton::encode(x, y, z as u32)));
    }
    VoxelSet::from_unsorted(depth, codes)
}

/// Twice the signed area of `a, b, p` in the `xy` plane (positive: counter-clockwise).
fn orient(a: [f64; 3], b: [f64; 3], p: [f64; 3]) -> f64 {
    (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0])
}

/// Whether a point at edge function `w` of the counter-clockwise edge `from → to` belongs to the
/// triangle: inside (`w > 0`), or on a top or left edge (`w == 0`).
fn owns(w: f64, from: [f64; 3], to: [f64; 3]) -> bool {
    if w != 0.0 {
        return w > 0.0;
    }
    let (dx, dy) = (to[0] - from[0], to[1] - from[1]);
    // Counter-clockwise: a top edge runs left (horizontal, dx < 0), a left edge runs down (dy < 0).
    (dy == 0.0 && dx < 0.0) || dy < 0.0
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{NoProgress, voxelize};

    /// An axis-aligned box mesh, outward faces, 12 triangles.
    fn cuboid(lo: [f32; 3], hi: [f32; 3]) -> Mesh {
        let p: Vec<[f32; 3]> = (0..8)
            .map(|i| {
                [
                    if i & 1 == 1 { hi[0] } else { lo[0] },
                    if i & 2 == 2 { hi[1] } else { lo[1] },
                    if i & 4 == 4 { hi[2] } else { lo[2] },
                ]
            })
            .collect();
        let quads = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]];
        let tris = quads.iter().flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]]).collect();
        Mesh::from_parts("box", p, tris).unwrap()
    }

    #[test]
    fn a_box_fills_exactly_the_cells_it_meets() {
        let frame = GridFrame { origin: [0.0; 3], side: 16.0 };
        let depth = Depth::new(4).unwrap();
        for (lo, hi) in [
            ([2.3, 3.7, 1.2], [9.6, 12.1, 7.8]),
            ([2.5, 3.5, 1.5], [9.5, 12.5, 7.5]),
            ([3.0, 3.0, 3.0], [8.0, 9.0, 10.0]),
        ] {
            let mesh = cuboid(lo, hi);
            let surface = voxelize(&mesh, &frame, depth, &NoProgress).unwrap();
            let solid = fill_solid("box", &mesh, &frame, &surface, &MemoryBudget::UNLIMITED).unwrap();
            // The cells floor(lo)..=floor(hi) on each axis: those the closed box meets, as the
            // surface voxelizer takes its candidates (a face on a cell boundary sets the cell
            // above it, not the one below).
            let range = |k: usize| lo[k].floor() as u32..=hi[k].floor() as u32;
            let want: Vec<u64> = {
                let mut v = Vec::new();
                for x in range(0) {
                    for y in range(1) {
                        for z in range(2) {
                            v.push(morton::encode(x, y, z));
                        }
                    }
                }
                v.sort_unstable();
                v
            };
            assert_eq!(solid.codes(), &want[..], "box {lo:?}–{hi:?}");
        }
    }

    #[test]
    fn an_open_mesh_is_refused() {
        let frame = GridFrame { origin: [0.0; 3], side: 16.0 };
        let depth = Depth::new(4).unwrap();
        let mesh = Mesh::from_parts("tri", vec![[1.0, 1.0, 2.0], [12.0, 2.0, 3.0], [3.0, 12.0, 9.0]], vec![[0, 1, 2]])
            .unwrap();
        let surface = voxelize(&mesh, &frame, depth, &NoProgress).unwrap();
        let err = fill_solid("tri", &mesh, &frame, &surface, &MemoryBudget::UNLIMITED).unwrap_err();
        assert!(matches!(err, Error::OpenMesh { .. }), "{err}");
    }
}
