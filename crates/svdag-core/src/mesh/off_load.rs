//! The OFF reader (Object File Format, issue 12), a small one of its own: a line `OFF` (or
//! `COFF`, `NOFF`, `CNOFF`: the extra per-vertex values are skipped), the counts `vertices faces
//! edges`, a line per vertex (`x y z`, anything after ignored), a line per face (`n i0 … i(n−1)`,
//! fanned into triangles; a colour after it ignored). `#` starts a comment; blank lines are
//! skipped. The header may share its line with the counts (`OFF 8 6 0`).

use crate::budget::{Limit, MemoryBudget};
use crate::error::MeshProblem;
use crate::mesh::Mesh;
use crate::{Error, Result};
use std::path::Path;

/// Parses OFF `bytes` (`path` goes into errors) within `budget`.
pub(super) fn parse(path: &Path, bytes: &[u8], budget: &MemoryBudget) -> Result<Mesh> {
    let fail = |line, what| Error::Mesh { path: path.to_owned(), problem: MeshProblem::Off { line, what } };
    let text = std::str::from_utf8(bytes).map_err(|_| fail(1, "the file is not text"))?;
    // Meaningful lines with their numbers (from 1), comments cut.
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.split('#').next().unwrap_or("").trim()))
        .filter(|(_, l)| !l.is_empty());
    let (first_line, first) = lines.next().ok_or_else(|| fail(1, "the file is empty"))?;
    let mut words = first.split_ascii_whitespace();
    if !matches!(words.next(), Some("OFF" | "COFF" | "NOFF" | "CNOFF")) {
        return Err(fail(first_line, "the file does not start with OFF"));
    }
    let mut counts: Vec<&str> = words.collect();
    let mut counts_line = first_line;
    if counts.is_empty() {
        let (n, l) = lines.next().ok_or_else(|| fail(first_line, "no vertex and face counts"))?;
        counts_line = n;
        counts = l.split_ascii_whitespace().collect();
    }
    let count = |i: usize| counts.get(i).and_then(|c| c.parse::<u64>().ok());
    let (Some(nv), Some(nf)) = (count(0), count(1)) else {
        return Err(fail(counts_line, "the counts line needs the vertex and face counts"));
    };
    // Every vertex and face takes a line of at least two bytes.
    if nv.saturating_add(nf).saturating_mul(2) > bytes.len() as u64 {
        return Err(fail(counts_line, "more vertices and faces than the file has lines"));
    }
    let mut positions = Vec::with_capacity(nv as usize);
    for _ in 0..nv {
        let (n, l) = lines.next().ok_or_else(|| fail(counts_line, "the file ends before its vertices"))?;
        let mut p = [0f32; 3];
        let mut w = l.split_ascii_whitespace();
        for c in &mut p {
            *c = w.next().and_then(|v| v.parse().ok()).ok_or_else(|| fail(n, "a vertex needs three numbers"))?;
        }
        positions.push(p);
    }
    let mut triangles: Vec<[u32; 3]> = Vec::new();
    let mut corners: Vec<u32> = Vec::new();
    for _ in 0..nf {
        let (n, l) = lines.next().ok_or_else(|| fail(counts_line, "the file ends before its faces"))?;
        let mut w = l.split_ascii_whitespace();
        let k = w
            .next()
            .and_then(|v| v.parse::<usize>().ok())
            .ok_or_else(|| fail(n, "a face starts with its corner count"))?;
        if k < 3 {
            return Err(fail(n, "a face needs three vertices"));
        }
        corners.clear();
        for _ in 0..k {
            let i = w
                .next()
                .and_then(|v| v.parse::<u64>().ok())
                .ok_or_else(|| fail(n, "a face has fewer indices than its count"))?;
            if i >= positions.len() as u64 {
                return Err(Error::VertexIndexOutOfRange {
                    path: path.to_owned(),
                    triangle: triangles.len(),
                    index: u32::try_from(i).unwrap_or(u32::MAX),
                    vertices: positions.len(),
                });
            }
            corners.push(i as u32);
        }
        for c in corners[1..].windows(2) {
            triangles.push([corners[0], c[0], c[1]]);
        }
        Limit::Triangles.check(triangles.len() as u64, budget)?;
    }
    Ok(Mesh { positions, triangles, appearance: None })
}
