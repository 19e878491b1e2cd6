//! Wavefront OBJ: the positions (`v`) and faces (`f`) of every object and group, polygons fanned
//! into triangles (`a b c d` → `a b c`, `a c d`), 1-based indices or negative ones counted back
//! from the last vertex read. Texture coordinates, normals, materials, lines and every other
//! statement are skipped: the voxelizer needs none of them. Every number and index is checked;
//! nothing here can panic or overflow.

use super::Mesh;
use crate::error::MeshProblem;
use crate::{Error, Result};
use std::io::BufRead;
use std::path::Path;

/// Parses OBJ text from `reader`; `path` names it in errors.
pub(super) fn parse(path: &Path, reader: &mut impl BufRead) -> Result<Mesh> {
    let bad = |line: usize, what: &'static str| Error::Mesh {
        path: path.to_owned(),
        problem: MeshProblem::ObjLine { line, what },
    };
    let mut mesh = Mesh::default();
    // Face corners as read, three a triangle: vertex indices, checked at the end (positive indices may name
    // vertices that come later in the file).
    let mut corners: Vec<u64> = Vec::new();
    let mut buf = Vec::new();
    let mut line_no = 0usize;
    loop {
        buf.clear();
        let n = reader.read_until(b'\n', &mut buf).map_err(|e| Error::io(path, e))?;
        if n == 0 {
            break;
        }
        line_no += 1;
        let text = match buf.iter().position(|&b| b == b'#') {
            Some(i) => &buf[..i],
            None => &buf[..],
        };
        let mut tokens = text.split(|b| b.is_ascii_whitespace()).filter(|t| !t.is_empty());
        match tokens.next() {
            Some(b"v") => {
                let mut p = [0f32; 3];
                for c in &mut p {
                    let t = tokens.next().ok_or_else(|| bad(line_no, "a vertex needs three coordinates"))?;
                    *c = std::str::from_utf8(t)
                        .ok()
                        .and_then(|s| s.parse::<f32>().ok())
                        .ok_or_else(|| bad(line_no, "a vertex coordinate is not a number"))?;
                }
                if mesh.positions.len() >= u32::MAX as usize {
                    return Err(bad(line_no, "more than 2^32 vertices"));
                }
                mesh.positions.push(p);
            }
            Some(b"f") => {
                let first = corners.len();
                for t in tokens {
                    let v = t.split(|&b| b == b'/').next().unwrap_or(t);
                    let i: i64 = std::str::from_utf8(v)
                        .ok()
                        .and_then(|s| s.parse().ok())
                        .ok_or_else(|| bad(line_no, "a face vertex index is not a whole number"))?;
                    let index = match i {
                        0 => return Err(bad(line_no, "face vertex index 0 (indices start at 1)")),
                        i if i > 0 => (i - 1) as u64,
                        i => {
                            let back = i.unsigned_abs();
                            let count = mesh.positions.len() as u64;
                            if back > count {
                                return Err(bad(line_no, "a negative face index reaches before the first vertex"));
                            }
                            count - back
                        }
                    };
                    corners.push(index);
                }
                let n = corners.len() - first;
                if n < 3 {
                    return Err(bad(line_no, "a face needs three vertices"));
                }
                // Fan the polygon into triangles, in corner order.
                let polygon = corners.split_off(first);
                for k in 1..n - 1 {
                    corners.extend([polygon[0], polygon[k], polygon[k + 1]]);
                }
            }
            _ => {}
        }
    }
    let count = mesh.positions.len() as u64;
    mesh.triangles.reserve(corners.len() / 3);
    for (t, tri) in corners.chunks_exact(3).enumerate() {
        let mut out = [0u32; 3];
        for (o, &index) in out.iter_mut().zip(tri) {
            if index >= count {
                let index = u32::try_from(index).unwrap_or(u32::MAX);
                return Err(Error::VertexIndexOutOfRange {
                    path: path.to_owned(),
                    triangle: t,
                    index,
                    vertices: count as usize,
                });
            }
            *o = index as u32;
        }
        mesh.triangles.push(out);
    }
    Ok(mesh)
}
