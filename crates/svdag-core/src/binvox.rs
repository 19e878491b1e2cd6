//! binvox export (issue 12): the `.binvox` format of Patrick Min's binvox, which viewvox,
//! trimesh and binvox-rw-py read. A text header — `#binvox 1`, `dim D D D`, `translate x y z`
//! (the grid's world minimum corner), `scale s` (the cube's world side), `data` — then the dense
//! grid run-length encoded as byte pairs `(value, count)`, `count` in `1..=255`, in the format's
//! cell order: `x` slowest, then `z`, `y` fastest (index `x·D² + z·D + y`). Voxel `(x, y, z)`'s
//! centre lies at `translate + scale·((x, y, z) + ½)/D`, which is our [`GridFrame`]'s cell
//! centre, so the export keeps the world placement.

use crate::{Depth, Error, GridFrame, Result, VoxelSet, morton};
use rayon::prelude::*;
use std::path::Path;

/// The deepest grid a binvox export writes: the readers expand the runs into a dense grid (one
/// byte a cell, 1 GiB at depth 10), and binvox itself stops at 1024³.
pub const BINVOX_MAX_DEPTH: u32 = 10;

/// The cell index of grid position `[x, y, z]` in binvox order (`y` fastest, then `z`, then `x`).
fn binvox_index(depth: Depth, [x, y, z]: [u32; 3]) -> u64 {
    let g = depth.grid();
    (u64::from(x) * g + u64::from(z)) * g + u64::from(y)
}

/// Appends the runs of `count` cells of `value` as `(value, n ≤ 255)` pairs.
fn push_runs(out: &mut Vec<u8>, value: u8, mut count: u64) {
    while count > 0 {
        let n = count.min(255);
        out.extend([value, n as u8]);
        count -= n;
    }
}

/// Writes `voxels` placed in `frame` to `path` as `.binvox` (atomically). Refused past
/// [`BINVOX_MAX_DEPTH`] with [`Error::TooLargeForExport`].
///
/// ```
/// use svdag_core::{Depth, GridFrame, VoxelSet, export_binvox, morton_encode};
/// let voxels = VoxelSet::from_unsorted(Depth::new(2)?, vec![morton_encode(1, 2, 3)])?;
/// let path = std::env::temp_dir().join(format!("svdag-doc-{}.binvox", std::process::id()));
/// export_binvox(&voxels, &GridFrame::UNIT, &path)?;
/// let bytes = std::fs::read(&path).unwrap();
/// let head = b"#binvox 1\ndim 4 4 4\ntranslate 0 0 0\nscale 1\ndata\n";
/// assert_eq!(&bytes[..head.len()], head);
/// // Cell (1, 2, 3) is index 1·16 + 3·4 + 2 = 30: 30 empty cells, one full, 33 empty.
/// assert_eq!(&bytes[head.len()..], &[0, 30, 1, 1, 0, 33]);
/// # std::fs::remove_file(&path).ok();
/// # Ok::<(), svdag_core::Error>(())
/// ```
pub fn export_binvox(voxels: &VoxelSet, frame: &GridFrame, path: impl AsRef<Path>) -> Result<()> {
    let depth = voxels.depth();
    if depth.get() > BINVOX_MAX_DEPTH {
        return Err(Error::TooLargeForExport { format: "binvox", depth: depth.get(), max_depth: BINVOX_MAX_DEPTH });
    }
    let mut cells: Vec<u64> = voxels.codes().par_iter().map(|&c| binvox_index(depth, morton::decode(c))).collect();
    cells.par_sort_unstable();
    let mut data = Vec::new();
    let mut next = 0u64; // the first cell not yet encoded
    let mut run = 0u64; // full cells pending, ending at `next`
    for &cell in &cells {
        if cell != next {
            push_runs(&mut data, 1, run);
            push_runs(&mut data, 0, cell - next);
            run = 0;
        }
        run += 1;
        next = cell + 1;
    }
    push_runs(&mut data, 1, run);
    let total = depth.grid().pow(3);
    push_runs(&mut data, 0, total - next);
    let g = depth.grid();
    let [ox, oy, oz] = frame.origin;
    let head = format!("#binvox 1\ndim {g} {g} {g}\ntranslate {ox} {oy} {oz}\nscale {}\ndata\n", frame.side);
    crate::fsutil::write_atomically(path, |w| {
        w.write_all(head.as_bytes())?;
        w.write_all(&data)?;
        w.flush()
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Reads a `.binvox` file the way binvox-rw-py does: the header, then the runs expanded into
    /// the dense grid, returned as the full cells' `[x, y, z]` (independently of the writer's
    /// index helper).
    fn read(path: &Path) -> (String, Vec<[u32; 3]>) {
        let bytes = std::fs::read(path).unwrap();
        let end = bytes.windows(5).position(|w| w == b"data\n").unwrap() + 5;
        let header = String::from_utf8(bytes[..end].to_vec()).unwrap();
        let dim: u32 = header.lines().nth(1).unwrap().split(' ').nth(1).unwrap().parse().unwrap();
        let mut dense = Vec::new();
        for pair in bytes[end..].chunks_exact(2) {
            assert!(pair[0] <= 1 && pair[1] >= 1, "run {pair:?}");
            dense.extend(std::iter::repeat_n(pair[0], usize::from(pair[1])));
        }
        assert_eq!(dense.len() as u64, u64::from(dim).pow(3));
        let d = dim as usize;
        let full = dense.iter().enumerate().filter(|(_, v)| **v == 1).map(|(i, _)| {
            let (x, z, y) = (i / (d * d), i / d % d, i % d);
            [x as u32, y as u32, z as u32]
        });
        (header, full.collect())
    }

    #[test]
    fn runs_expand_to_the_voxels() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("v.binvox");
        let depth = Depth::new(4).unwrap();
        // Runs longer than 255 (a full x = 1 slab and more), isolated cells, the last cell.
        let mut want: Vec<[u32; 3]> = (0..16).flat_map(|y| (0..16).map(move |z| [1, y, z])).collect();
        want.extend([[0, 0, 0], [0, 5, 0], [3, 3, 3], [15, 15, 15], [2, 0, 0], [2, 1, 0]]);
        let voxels =
            VoxelSet::from_unsorted(depth, want.iter().map(|&[x, y, z]| morton::encode(x, y, z)).collect()).unwrap();
        let frame = GridFrame { origin: [-1.5, 0.25, 2.0], side: 3.0 };
        export_binvox(&voxels, &frame, &path).unwrap();
        let (header, mut got) = read(&path);
        assert_eq!(header, "#binvox 1\ndim 16 16 16\ntranslate -1.5 0.25 2\nscale 3\ndata\n");
        got.sort_unstable();
        want.sort_unstable();
        assert_eq!(got, want);

        let empty = VoxelSet::from_unsorted(depth, vec![]).unwrap();
        export_binvox(&empty, &frame, &path).unwrap();
        assert!(read(&path).1.is_empty());
        let deep = VoxelSet::from_unsorted(Depth::new(11).unwrap(), vec![1]).unwrap();
        assert!(matches!(export_binvox(&deep, &frame, &path), Err(Error::TooLargeForExport { .. })));
    }
}
