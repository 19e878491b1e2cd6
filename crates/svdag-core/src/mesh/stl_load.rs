//! The STL reader (issue 12), binary and ASCII, a small one of its own. STL stores each triangle's
//! three corners; equal corners (bit for bit) are merged into one vertex, so that the mesh has the
//! shared vertices its smooth normals need. The facet normals and the binary attribute bytes are
//! ignored.
//!
//! A file is binary when its length is exactly `84 + 50 n` for the count `n` at bytes 80–83
//! (binary files may begin with `solid` too); otherwise it must be ASCII: `solid`, then
//! `facet … outer loop vertex x y z … endloop endfacet` (a loop of more than three vertices is
//! fanned), then `endsolid`.

use crate::budget::{Limit, MemoryBudget};
use crate::error::MeshProblem;
use crate::mesh::Mesh;
use crate::{Error, Result};
use rustc_hash::FxHashMap;
use std::path::Path;

/// Shared corners: each distinct position once.
struct Corners {
    positions: Vec<[f32; 3]>,
    index: FxHashMap<[u32; 3], u32>,
}

impl Corners {
    fn id(&mut self, p: [f32; 3]) -> u32 {
        // +0 and −0 are one position.
        let key = p.map(|c| if c == 0.0 { 0 } else { c.to_bits() });
        let next = self.positions.len() as u32;
        *self.index.entry(key).or_insert_with(|| {
            self.positions.push(p);
            next
        })
    }
}

/// Parses STL `bytes` (`path` goes into errors) within `budget`.
pub(super) fn parse(path: &Path, bytes: &[u8], budget: &MemoryBudget) -> Result<Mesh> {
    let fail = |facet, what| Error::Mesh { path: path.to_owned(), problem: MeshProblem::Stl { facet, what } };
    let mut corners = Corners { positions: Vec::new(), index: FxHashMap::default() };
    let mut triangles: Vec<[u32; 3]> = Vec::new();
    let binary_count = bytes.get(80..84).map(|c| u32::from_le_bytes(c.try_into().expect("4 bytes")) as u64);
    if let Some(n) = binary_count.filter(|&n| 84 + 50 * n == bytes.len() as u64) {
        Limit::Triangles.check(n, budget)?;
        triangles.reserve(n as usize);
        for record in bytes[84..].chunks_exact(50) {
            let f = |i: usize| f32::from_le_bytes(record[i..i + 4].try_into().expect("4 bytes"));
            let corner = |k: usize| [f(12 + 12 * k), f(16 + 12 * k), f(20 + 12 * k)];
            triangles.push([0, 1, 2].map(|k| corners.id(corner(k))));
        }
        return Ok(Mesh { positions: corners.positions, triangles, appearance: None });
    }
    let text = std::str::from_utf8(bytes).map_err(|_| fail(0, "neither a binary STL (84 + 50 n bytes) nor text"))?;
    let mut tokens = text.split_ascii_whitespace();
    if tokens.next() != Some("solid") {
        return Err(fail(0, "neither a binary STL (84 + 50 n bytes) nor ASCII starting with solid"));
    }
    let mut facet = 0usize;
    let mut loop_corners: Vec<u32> = Vec::new();
    let mut in_facet = false;
    let mut ended = false;
    while let Some(t) = tokens.next() {
        match t {
            "facet" => {
                if in_facet {
                    return Err(fail(facet, "a facet inside a facet"));
                }
                in_facet = true;
                loop_corners.clear();
            }
            "vertex" => {
                if !in_facet {
                    return Err(fail(facet, "a vertex outside a facet"));
                }
                let mut p = [0f32; 3];
                for c in &mut p {
                    *c = tokens
                        .next()
                        .and_then(|v| v.parse().ok())
                        .ok_or_else(|| fail(facet, "a vertex needs three numbers"))?;
                }
                loop_corners.push(corners.id(p));
            }
            "endfacet" => {
                if !in_facet {
                    return Err(fail(facet, "endfacet without a facet"));
                }
                if loop_corners.len() < 3 {
                    return Err(fail(facet, "a facet needs three vertices"));
                }
                for w in loop_corners[1..].windows(2) {
                    triangles.push([loop_corners[0], w[0], w[1]]);
                }
                Limit::Triangles.check(triangles.len() as u64, budget)?;
                in_facet = false;
                facet += 1;
            }
            "endsolid" => {
                ended = true;
                break;
            }
            // Keywords and numbers between them (`normal nx ny nz`, `outer loop`, `endloop`, the
            // solid's name) carry nothing the voxelizer uses.
            _ => {}
        }
    }
    if in_facet || !ended {
        return Err(fail(facet, "the file ends inside the solid (no endsolid)"));
    }
    Ok(Mesh { positions: corners.positions, triangles, appearance: None })
}
