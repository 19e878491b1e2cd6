//! Morton codes: the interleaved bits of a voxel's `(x, y, z)` grid coordinates.
//!
//! Bit `3i` of a code is bit `i` of `x`, bit `3i + 1` of `y`, bit `3i + 2` of `z`, so the three
//! bits at position `3(D − 1 − l)` are the child slot at level `l` (the root holds the most
//! significant digit), and sorting codes sorts voxels in depth-first octree order. This is the
//! convention of ooc_svo_builder and libmorton.

/// Spreads the low 21 bits of `v` so that bit `i` lands on bit `3i`.
#[inline]
fn spread3(v: u32) -> u64 {
    let mut x = u64::from(v) & 0x1f_ffff;
    x = (x | x << 32) & 0x001f_0000_0000_ffff;
    x = (x | x << 16) & 0x001f_0000_ff00_00ff;
    x = (x | x << 8) & 0x100f_00f0_0f00_f00f;
    x = (x | x << 4) & 0x10c3_0c30_c30c_30c3;
    x = (x | x << 2) & 0x1249_2492_4924_9249;
    x
}

/// Gathers bits `3i` of `x` into bit `i` (inverse of `spread3`).
#[inline]
fn compact3(v: u64) -> u32 {
    let mut x = v & 0x1249_2492_4924_9249;
    x = (x | x >> 2) & 0x10c3_0c30_c30c_30c3;
    x = (x | x >> 4) & 0x100f_00f0_0f00_f00f;
    x = (x | x >> 8) & 0x001f_0000_ff00_00ff;
    x = (x | x >> 16) & 0x001f_0000_0000_ffff;
    x = (x | x >> 32) & 0x1f_ffff;
    x as u32
}

/// The Morton code of grid cell `(x, y, z)`; each coordinate must be below `2^21`.
#[inline]
pub fn encode(x: u32, y: u32, z: u32) -> u64 {
    spread3(x) | spread3(y) << 1 | spread3(z) << 2
}

/// The grid cell `[x, y, z]` of a Morton code.
#[inline]
pub fn decode(code: u64) -> [u32; 3] {
    [compact3(code), compact3(code >> 1), compact3(code >> 2)]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_slot_convention() {
        assert_eq!(encode(1, 0, 0), 1);
        assert_eq!(encode(0, 1, 0), 2);
        assert_eq!(encode(0, 0, 1), 4);
        assert_eq!(encode(2, 0, 0), 8);
        for &(x, y, z) in &[(0, 0, 0), (5, 9, 1_000_000), (0x1f_ffff, 0x1f_ffff, 0x1f_ffff), (123, 0, 77)] {
            assert_eq!(decode(encode(x, y, z)), [x, y, z]);
        }
    }
}
