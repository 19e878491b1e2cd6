//! glTF 2.0 loading: the document through the `gltf` crate, the buffers read here (data URIs,
//! files beside the `.gltf`, the GLB chunk), the default scene's node transforms applied.

use super::Mesh;
use crate::error::{GltfBufferProblem, GltfPrimitiveProblem, MeshProblem};
use crate::{Error, Result};
use std::path::Path;

/// Node visits after which a hierarchy counts as cyclic or too large.
const MAX_NODE_VISITS: usize = 1_000_000;

/// Loads the default scene (else the first) of the glTF file at `path`.
pub(super) fn load(path: &Path) -> Result<Mesh> {
    let err = |problem: MeshProblem| Error::Mesh { path: path.to_owned(), problem };
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    let gltf = gltf::Gltf::from_slice(&bytes).map_err(|e| err(MeshProblem::Gltf(Box::new(e))))?;
    let base = path.parent().unwrap_or_else(|| Path::new("."));
    let buffers = load_buffers(&gltf.document, base, gltf.blob.as_deref()).map_err(err)?;
    let scene = gltf.document.default_scene().or_else(|| gltf.document.scenes().next());
    let Some(scene) = scene else {
        return Err(err(MeshProblem::GltfNoScene));
    };
    let mut mesh = Mesh::default();
    let mut stack: Vec<(gltf::Node<'_>, [[f64; 4]; 4])> = scene.nodes().map(|n| (n, IDENTITY)).collect();
    let mut visited = 0usize;
    while let Some((node, parent)) = stack.pop() {
        visited += 1;
        if visited > MAX_NODE_VISITS {
            return Err(err(MeshProblem::GltfNodeGraph { limit: MAX_NODE_VISITS }));
        }
        let local = node.transform().matrix().map(|c| c.map(f64::from));
        let world = mul(&parent, &local);
        if let Some(m) = node.mesh() {
            for (primitive, prim) in m.primitives().enumerate() {
                add_primitive(&mut mesh, &prim, &buffers, &world).map_err(|reason| {
                    err(MeshProblem::GltfPrimitive { mesh: m.name().unwrap_or("").to_owned(), primitive, reason })
                })?;
            }
        }
        stack.extend(node.children().map(|c| (c, world)));
    }
    Ok(mesh)
}

/// Every buffer's bytes, in document order.
fn load_buffers(doc: &gltf::Document, base: &Path, blob: Option<&[u8]>) -> Result<Vec<Vec<u8>>, MeshProblem> {
    doc.buffers()
        .map(|b| {
            let fail = |uri: String, reason| MeshProblem::GltfBuffer { index: b.index(), uri, reason };
            let (uri, data) = match b.source() {
                gltf::buffer::Source::Bin => {
                    let data = blob.ok_or_else(|| fail("GLB chunk".into(), GltfBufferProblem::NoBinaryChunk))?;
                    ("GLB chunk".to_owned(), data.to_vec())
                }
                gltf::buffer::Source::Uri(u) if u.starts_with("data:") => {
                    let data =
                        decode_data_uri(u).ok_or_else(|| fail("data URI".into(), GltfBufferProblem::BadDataUri))?;
                    ("data URI".to_owned(), data)
                }
                gltf::buffer::Source::Uri(u) => {
                    let file = base.join(percent_decode(u));
                    let shown = file.display().to_string();
                    let data = std::fs::read(&file).map_err(|e| fail(shown.clone(), GltfBufferProblem::Io(e)))?;
                    (shown, data)
                }
            };
            if (data.len() as u64) < b.length() as u64 {
                return Err(fail(
                    uri,
                    GltfBufferProblem::TooShort { declared: b.length() as u64, actual: data.len() as u64 },
                ));
            }
            Ok(data)
        })
        .collect()
}

/// The bytes of a `data:[<mime>][;base64],<data>` URI (base64 only, as glTF writers emit).
fn decode_data_uri(uri: &str) -> Option<Vec<u8>> {
    use base64::Engine;
    let (meta, data) = uri.strip_prefix("data:")?.split_once(',')?;
    if !meta.ends_with(";base64") {
        return None;
    }
    base64::engine::general_purpose::STANDARD.decode(data).ok()
}

/// `%XX` escapes of a relative URI decoded (glTF URIs are RFC 3986).
fn percent_decode(uri: &str) -> String {
    let b = uri.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        let hex = |c: u8| (c as char).to_digit(16);
        if b[i] == b'%'
            && i + 2 < b.len()
            && let (Some(h), Some(l)) = (hex(b[i + 1]), hex(b[i + 2]))
        {
            out.push((h * 16 + l) as u8);
            i += 3;
        } else {
            out.push(b[i]);
            i += 1;
        }
    }
    String::from_utf8_lossy(&out).into_owned()
}

fn add_primitive(
    mesh: &mut Mesh,
    prim: &gltf::Primitive<'_>,
    buffers: &[Vec<u8>],
    world: &[[f64; 4]; 4],
) -> Result<(), GltfPrimitiveProblem> {
    use gltf::mesh::Mode;
    let mode = prim.mode();
    if !matches!(mode, Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan) {
        return Ok(());
    }
    let reader = prim.reader(|b| buffers.get(b.index()).map(|d| &d[..]));
    let Some(positions) = reader.read_positions() else {
        return Err(GltfPrimitiveProblem::NoPositions);
    };
    let base = mesh.positions.len() as u32;
    let before = mesh.positions.len();
    mesh.positions.extend(positions.map(|p| transform(world, p)));
    let count = (mesh.positions.len() - before) as u32;
    let indices: Vec<u32> = match reader.read_indices() {
        Some(ix) => ix.into_u32().collect(),
        None => (0..count).collect(),
    };
    if let Some(&bad) = indices.iter().find(|&&i| i >= count) {
        return Err(GltfPrimitiveProblem::IndexOutOfRange { index: bad, vertices: count });
    }
    let mut push = |a: u32, b: u32, c: u32| mesh.triangles.push([base + a, base + b, base + c]);
    match mode {
        Mode::TriangleStrip => {
            for i in 2..indices.len() {
                let (a, b, c) = (indices[i - 2], indices[i - 1], indices[i]);
                if i % 2 == 0 { push(a, b, c) } else { push(b, a, c) }
            }
        }
        Mode::TriangleFan => {
            for i in 2..indices.len() {
                push(indices[0], indices[i - 1], indices[i]);
            }
        }
        _ => indices.chunks_exact(3).for_each(|t| push(t[0], t[1], t[2])),
    }
    Ok(())
}

const IDENTITY: [[f64; 4]; 4] =
    [[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]];

/// Column-major 4×4 product `a * b`.
fn mul(a: &[[f64; 4]; 4], b: &[[f64; 4]; 4]) -> [[f64; 4]; 4] {
    let mut out = [[0.0; 4]; 4];
    for (c, col) in out.iter_mut().enumerate() {
        for (r, v) in col.iter_mut().enumerate() {
            *v = (0..4).map(|k| a[k][r] * b[c][k]).sum();
        }
    }
    out
}

fn transform(m: &[[f64; 4]; 4], p: [f32; 3]) -> [f32; 3] {
    let p = p.map(f64::from);
    let mut out = [0f32; 3];
    for (r, o) in out.iter_mut().enumerate() {
        *o = (m[0][r] * p[0] + m[1][r] * p[1] + m[2][r] * p[2] + m[3][r]) as f32;
    }
    out
}
