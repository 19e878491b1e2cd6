//! NumPy `.npy` export (issue 12): the voxels as an `(N, 3)` array of `uint32` grid coordinates
//! (`x, y, z` a row, in voxel order), or, for small grids, as a dense `(2^D, 2^D, 2^D)` boolean
//! array indexed `[x, y, z]` (C order, so `z` varies fastest). The format is NumPy's version 1.0:
//! the magic `\x93NUMPY`, the version bytes `1, 0`, a little-endian `u16` header length, the
//! header (a Python dict literal: `descr`, `fortran_order`, `shape`) padded with spaces and a
//! newline so that the data start on a multiple of 64 bytes, then the data.

use crate::{Error, Result, VoxelSet, morton};
use std::path::Path;

/// The deepest grid a dense export writes (`2^30` cells, 1 GiB of booleans).
pub const NPY_DENSE_MAX_DEPTH: u32 = 10;

/// The `.npy` preamble (magic, version, header) for `descr` and `shape`.
fn preamble(descr: &str, shape: &[u64]) -> Vec<u8> {
    let dims: Vec<String> = shape.iter().map(u64::to_string).collect();
    let shape = if dims.len() == 1 { format!("({},)", dims[0]) } else { format!("({})", dims.join(", ")) };
    let mut header = format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': {shape}, }}");
    // Magic (6) + version (2) + length (2) + header + '\n', padded to 64.
    let unpadded = 10 + header.len() + 1;
    header.push_str(&" ".repeat(unpadded.next_multiple_of(64) - unpadded));
    header.push('\n');
    let mut out = b"\x93NUMPY\x01\x00".to_vec();
    out.extend((header.len() as u16).to_le_bytes());
    out.extend(header.bytes());
    out
}

/// Writes `voxels` to `path` as `.npy` (atomically): dense booleans when `dense` (refused past
/// [`NPY_DENSE_MAX_DEPTH`] with [`Error::TooLargeForExport`]), else `(N, 3)` coordinates.
pub fn export_npy(voxels: &VoxelSet, path: impl AsRef<Path>, dense: bool) -> Result<()> {
    let depth = voxels.depth().get();
    if dense {
        if depth > NPY_DENSE_MAX_DEPTH {
            return Err(Error::TooLargeForExport {
                format: "a dense .npy grid",
                depth,
                max_depth: NPY_DENSE_MAX_DEPTH,
            });
        }
        let g = voxels.depth().grid();
        let mut cells = vec![0u8; (g * g * g) as usize];
        for &code in voxels.codes() {
            let [x, y, z] = morton::decode(code).map(u64::from);
            cells[((x * g + y) * g + z) as usize] = 1;
        }
        let head = preamble("|b1", &[g, g, g]);
        return crate::fsutil::write_atomically(path, |w| {
            w.write_all(&head)?;
            w.write_all(&cells)
        });
    }
    let head = preamble("<u4", &[voxels.len() as u64, 3]);
    crate::fsutil::write_atomically(path, |w| {
        w.write_all(&head)?;
        for &code in voxels.codes() {
            for c in morton::decode(code) {
                w.write_all(&c.to_le_bytes())?;
            }
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Depth;

    /// Reads back what [`export_npy`] wrote: the header's dict and the data.
    fn read(path: &Path) -> (String, Vec<u8>) {
        let b = std::fs::read(path).unwrap();
        assert_eq!(&b[..8], b"\x93NUMPY\x01\x00");
        let len = u16::from_le_bytes([b[8], b[9]]) as usize;
        assert_eq!((10 + len) % 64, 0, "the data start on a multiple of 64");
        let header = String::from_utf8(b[10..10 + len].to_vec()).unwrap();
        assert!(header.ends_with('\n'));
        (header.trim_end().to_owned(), b[10 + len..].to_vec())
    }

    #[test]
    fn coordinates_and_dense_grids_read_back() {
        let voxels = VoxelSet::from_unsorted(Depth::new(3).unwrap(), vec![0, 9, 300, 511]).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("v.npy");
        export_npy(&voxels, &p, false).unwrap();
        let (header, data) = read(&p);
        assert_eq!(header, "{'descr': '<u4', 'fortran_order': False, 'shape': (4, 3), }");
        let coords: Vec<u32> = data.chunks_exact(4).map(|c| u32::from_le_bytes(c.try_into().unwrap())).collect();
        let want: Vec<u32> = voxels.codes().iter().flat_map(|&c| morton::decode(c)).collect();
        assert_eq!(coords, want);
        export_npy(&voxels, &p, true).unwrap();
        let (header, data) = read(&p);
        assert_eq!(header, "{'descr': '|b1', 'fortran_order': False, 'shape': (8, 8, 8), }");
        assert_eq!(data.len(), 512);
        for (i, &b) in data.iter().enumerate() {
            let (x, y, z) = ((i / 64) as u32, (i / 8 % 8) as u32, (i % 8) as u32);
            assert_eq!(b == 1, voxels.codes().contains(&morton::encode(x, y, z)), "[{x}, {y}, {z}]");
        }
        let deep = VoxelSet::from_unsorted(Depth::new(11).unwrap(), vec![5]).unwrap();
        assert!(matches!(export_npy(&deep, &p, true), Err(Error::TooLargeForExport { .. })));
    }
}
