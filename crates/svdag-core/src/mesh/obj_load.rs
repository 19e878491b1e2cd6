//! Wavefront OBJ: the positions (`v`) and faces (`f`) of every object and group, polygons fanned
//! into triangles (`a b c d` → `a b c`, `a c d`), 1-based indices or negative ones counted back
//! from the last vertex read; for colours, texture coordinates (`vt`, the `vt` index of each face
//! corner), material libraries (`mtllib`) and the material of each face (`usemtl`), which the
//! caller resolves ([`ObjMaterials`]). Normals, lines and every other statement are skipped.
//! Every number and index is checked; nothing here can panic or overflow.

use super::Mesh;
use crate::error::MeshProblem;
use crate::{Error, Result};
use std::io::BufRead;
use std::path::Path;

/// What an OBJ says about its colours, before its libraries are read.
#[derive(Clone, Debug, Default)]
pub(super) struct ObjMaterials {
    /// Triangles of the mesh.
    pub(super) triangles: usize,
    /// `mtllib` files, as written, in order.
    pub(super) libraries: Vec<String>,
    /// Material names `usemtl` gives, in order of first use.
    pub(super) names: Vec<String>,
    /// Each triangle's index into `names`, or `u32::MAX` before any `usemtl`; empty when no
    /// face has a material.
    pub(super) triangle_names: Vec<u32>,
    /// Texture coordinates (`vt`), `v` flipped to point down the image.
    pub(super) uvs: Vec<[f32; 2]>,
    /// Each triangle corner's index into `uvs`, or `u32::MAX` where the face gives none; empty
    /// when no face gives any.
    pub(super) corner_uvs: Vec<u32>,
}

/// Parses OBJ text from `reader`; `path` names it in errors.
pub(super) fn parse(path: &Path, reader: &mut impl BufRead) -> Result<(Mesh, ObjMaterials)> {
    let bad = |line: usize, what: &'static str| Error::Mesh {
        path: path.to_owned(),
        problem: MeshProblem::ObjLine { line, what },
    };
    let mut mesh = Mesh::default();
    let mut materials = ObjMaterials::default();
    let mut current = u32::MAX;
    // Face corners as read, three a triangle: vertex and texture-coordinate indices, checked at
    // the end (positive indices may name vertices that come later in the file).
    let mut corners: Vec<u64> = Vec::new();
    // Texture-coordinate indices of the corners (`NONE` where a face gives none), and the
    // material of each triangle: both kept only from the first face that needs them (earlier
    // ones are filled in then), so that a mesh without colours pays nothing for them.
    let mut corner_vt: Vec<u32> = Vec::new();
    let mut face_vt: Vec<u32> = Vec::new();
    let (mut any_vt, mut any_material) = (false, false);
    const NONE: u32 = u32::MAX;
    let mut buf = Vec::new();
    let mut line_no = 0usize;
    while let Some(text) = super::next_line(reader, &mut buf).map_err(|e| Error::io(path, e))? {
        line_no += 1;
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
            Some(b"vt") => {
                let mut uv = [0f32; 2];
                for c in &mut uv {
                    let t = tokens.next().ok_or_else(|| bad(line_no, "a texture coordinate needs two numbers"))?;
                    *c = std::str::from_utf8(t)
                        .ok()
                        .and_then(|s| s.parse::<f32>().ok())
                        .filter(|v| v.is_finite())
                        .ok_or_else(|| bad(line_no, "a texture coordinate is not a finite number"))?;
                }
                if materials.uvs.len() >= u32::MAX as usize - 1 {
                    return Err(bad(line_no, "more than 2^32 texture coordinates"));
                }
                materials.uvs.push([uv[0], 1.0 - uv[1]]);
            }
            Some(b"mtllib") => {
                let names =
                    std::str::from_utf8(text).map_err(|_| bad(line_no, "a material library name is not UTF-8"))?;
                materials.libraries.extend(names.split_ascii_whitespace().skip(1).map(str::to_owned));
            }
            Some(b"usemtl") => {
                let name: Vec<&[u8]> = tokens.collect();
                let name = std::str::from_utf8(&name.join(&b' '))
                    .map_err(|_| bad(line_no, "a material name is not UTF-8"))?
                    .to_owned();
                current = match materials.names.iter().position(|n| *n == name) {
                    Some(i) => i as u32,
                    None => {
                        materials.names.push(name);
                        materials.names.len() as u32 - 1
                    }
                };
            }
            Some(b"f") => {
                let first = corners.len();
                face_vt.clear();
                for t in tokens {
                    let mut parts = t.split(|&b| b == b'/');
                    let v = parts.next().unwrap_or(t);
                    let index = face_index(v, mesh.positions.len() as u64).map_err(|what| bad(line_no, what))?;
                    corners.push(index);
                    let vt = match parts.next() {
                        Some(vt) if !vt.is_empty() => face_index(vt, materials.uvs.len() as u64)
                            .ok()
                            .and_then(|i| u32::try_from(i).ok().filter(|&i| i != NONE))
                            .ok_or_else(|| {
                                bad(line_no, "a face's texture-coordinate index is not one of the vt read")
                            })?,
                        _ => NONE,
                    };
                    face_vt.push(vt);
                }
                let n = corners.len() - first;
                if n < 3 {
                    return Err(bad(line_no, "a face needs three vertices"));
                }
                // Fan the polygon into triangles, in corner order.
                let polygon = corners.split_off(first);
                if !any_vt && face_vt.iter().any(|&v| v != NONE) {
                    any_vt = true;
                    corner_vt.resize(first, NONE);
                }
                if !any_material && current != NONE {
                    any_material = true;
                    materials.triangle_names.resize(first / 3, NONE);
                }
                for k in 1..n - 1 {
                    corners.extend([polygon[0], polygon[k], polygon[k + 1]]);
                    if any_vt {
                        corner_vt.extend([face_vt[0], face_vt[k], face_vt[k + 1]]);
                    }
                    if any_material {
                        materials.triangle_names.push(current);
                    }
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
    // Texture coordinates may be named before they are read, as vertices may; past the last is
    // an error (reported at the end of the file, where it is found).
    let uv_count = materials.uvs.len() as u64;
    if corner_vt.iter().any(|&i| i != NONE && u64::from(i) >= uv_count) {
        return Err(bad(line_no, "a face's texture-coordinate index names no vt of the file"));
    }
    materials.corner_uvs = corner_vt;
    materials.triangles = mesh.triangles.len();
    Ok((mesh, materials))
}

/// A face's 1-based (or negative, counted back from the last of `count` read) index as 0-based.
/// Positive indices may name entries read later; the caller checks them at the end.
fn face_index(token: &[u8], count: u64) -> std::result::Result<u64, &'static str> {
    let i: i64 = std::str::from_utf8(token)
        .ok()
        .and_then(|s| s.parse().ok())
        .ok_or("a face vertex index is not a whole number")?;
    match i {
        0 => Err("face vertex index 0 (indices start at 1)"),
        i if i > 0 => Ok((i - 1) as u64),
        i => {
            let back = i.unsigned_abs();
            if back > count {
                return Err("a negative face index reaches before the first vertex");
            }
            Ok(count - back)
        }
    }
}
