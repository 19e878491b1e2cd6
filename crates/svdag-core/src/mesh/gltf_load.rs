//! glTF 2.0 loading. The `gltf` crate parses the JSON (and the GLB container); everything after
//! that is done here, from the JSON, with every reference checked before it is followed: accessor,
//! buffer-view and buffer indices, component types, counts, strides and byte ranges, the node graph
//! (cycles are refused) and the number of triangles after instancing (capped by the memory
//! budget). Buffers are read from data URIs, the GLB chunk, or files inside the glTF's folder
//! (absolute URIs and `..` are refused), each within the input-size limit.

use super::Mesh;
use crate::budget::{Limit, MemoryBudget};
use crate::error::{GltfBufferProblem, GltfPrimitiveProblem, MeshProblem};
use crate::{Error, Result};
use gltf::json;
use gltf::json::validation::Checked;
use std::path::{Component, Path};

/// Loads the default scene (else the first) of the glTF file at `path`.
pub(super) fn load(path: &Path, budget: &MemoryBudget) -> Result<Mesh> {
    let bytes = crate::fsutil::read_input(path, budget)?;
    let base = path.parent().unwrap_or_else(|| Path::new("."));
    from_slice(path, &bytes, base, budget)
}

/// Loads glTF or GLB bytes whose external buffers live in `base`; `path` names it in errors.
pub(super) fn from_slice(path: &Path, bytes: &[u8], base: &Path, budget: &MemoryBudget) -> Result<Mesh> {
    let err = |problem: MeshProblem| Error::Mesh { path: path.to_owned(), problem };
    // The gltf crate subtracts the header size from the declared length unchecked.
    if bytes.starts_with(b"glTF") {
        let declared = bytes.get(8..12).map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]));
        match declared {
            Some(len) if (20..=bytes.len() as u64).contains(&u64::from(len)) => {}
            Some(_) => return Err(err(MeshProblem::Glb("the declared length is not that of a GLB file this size"))),
            None => return Err(err(MeshProblem::Glb("the header is truncated"))),
        }
    }
    let gltf = gltf::Gltf::from_slice_without_validation(bytes).map_err(|e| err(MeshProblem::Gltf(Box::new(e))))?;
    let root = gltf.document.as_json();
    let buffers = load_buffers(root, base, gltf.blob.as_deref(), budget).map_err(err)?;
    let scene = match root.scene {
        Some(s) => root.scenes.get(s.value()).ok_or(MeshProblem::GltfIndex { what: "scene", index: s.value() }),
        None => root.scenes.first().ok_or(MeshProblem::GltfNoScene),
    }
    .map_err(err)?;
    let max_triangles = budget.limit().map_or(u64::MAX, |b| b / Limit::TRIANGLE_BYTES);
    let mut mesh = Mesh::default();
    // Depth-first over the scene's node trees; `on_path` marks the nodes between the root and the
    // current one, so a node that is its own ancestor is a cycle.
    let mut on_path = vec![false; root.nodes.len()];
    for &top in &scene.nodes {
        let mut stack: Vec<(usize, [[f64; 4]; 4], bool)> = vec![(top.value(), IDENTITY, false)];
        while let Some((n, parent, leaving)) = stack.pop() {
            if leaving {
                on_path[n] = false;
                continue;
            }
            let node = root.nodes.get(n).ok_or_else(|| err(MeshProblem::GltfIndex { what: "node", index: n }))?;
            if on_path[n] {
                return Err(err(MeshProblem::GltfNodeCycle { node: n }));
            }
            on_path[n] = true;
            let world = mul(&parent, &local_matrix(node));
            if let Some(m) = node.mesh {
                let index = m.value();
                let gm = root.meshes.get(index).ok_or_else(|| err(MeshProblem::GltfIndex { what: "mesh", index }))?;
                for (primitive, prim) in gm.primitives.iter().enumerate() {
                    add_primitive(&mut mesh, root, prim, &buffers, &world).map_err(|reason| {
                        err(MeshProblem::GltfPrimitive { mesh: gm.name.clone().unwrap_or_default(), primitive, reason })
                    })?;
                    if mesh.triangles.len() as u64 > max_triangles {
                        return Err(Error::LimitExceeded {
                            limit: Limit::Triangles,
                            value: mesh.triangles.len() as u64,
                            max: max_triangles,
                        });
                    }
                }
            }
            stack.push((n, world, true));
            for c in node.children.iter().flatten().rev() {
                stack.push((c.value(), world, false));
            }
        }
    }
    Ok(mesh)
}

/// Every buffer's bytes, in document order.
fn load_buffers(
    root: &json::Root,
    base: &Path,
    blob: Option<&[u8]>,
    budget: &MemoryBudget,
) -> Result<Vec<Vec<u8>>, MeshProblem> {
    let max = budget.limit().unwrap_or(u64::MAX);
    root.buffers
        .iter()
        .enumerate()
        .map(|(index, b)| {
            let fail = |uri: &str, reason| MeshProblem::GltfBuffer { index, uri: uri.to_owned(), reason };
            let declared = b.byte_length.0;
            if declared > max {
                return Err(fail("-", GltfBufferProblem::TooLarge { bytes: declared, max }));
            }
            let (uri, data) = match b.uri.as_deref() {
                None => {
                    let data = blob.ok_or_else(|| fail("GLB chunk", GltfBufferProblem::NoBinaryChunk))?;
                    ("GLB chunk", data.to_vec())
                }
                Some(u) if u.starts_with("data:") => {
                    let data = decode_data_uri(u).ok_or_else(|| fail("data URI", GltfBufferProblem::BadDataUri))?;
                    ("data URI", data)
                }
                Some(u) => {
                    let relative = percent_decode(u);
                    let file = inside(base, &relative).ok_or_else(|| fail(u, GltfBufferProblem::OutsideFolder))?;
                    let limited = MemoryBudget::bytes(max);
                    let data = crate::fsutil::read_input(&file, &limited).map_err(|e| match e {
                        Error::Io { source, .. } => fail(u, GltfBufferProblem::Io(source)),
                        Error::NotARegularFile { .. } => fail(u, GltfBufferProblem::NotARegularFile),
                        _ => fail(u, GltfBufferProblem::TooLarge { bytes: declared, max }),
                    })?;
                    (u, data)
                }
            };
            if (data.len() as u64) < declared {
                return Err(fail(uri, GltfBufferProblem::TooShort { declared, actual: data.len() as u64 }));
            }
            Ok(data)
        })
        .collect()
}

/// `base/relative` when `relative` is a plain relative path that stays inside `base` (no root, no
/// drive, no `..`).
fn inside(base: &Path, relative: &str) -> Option<std::path::PathBuf> {
    let rel = Path::new(relative);
    rel.components().all(|c| matches!(c, Component::Normal(_) | Component::CurDir)).then(|| base.join(rel))
}

/// The bytes of a `data:[<mime>];base64,<data>` URI (base64 only, as glTF writers emit).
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

/// An accessor's elements, checked: `(bytes of the buffer view, first byte, stride, count)`.
struct Elements<'a> {
    bytes: &'a [u8],
    stride: usize,
    count: usize,
}

impl Elements<'_> {
    fn element(&self, i: usize) -> &[u8] {
        &self.bytes[i * self.stride..]
    }
}

/// Resolves accessor `index` of component type `want` (any of them when `None`) and `components`
/// per element, checking every index and byte range.
fn elements<'a>(
    root: &json::Root,
    buffers: &'a [Vec<u8>],
    index: usize,
    accept: &[json::accessor::ComponentType],
    components: usize,
) -> Result<(Elements<'a>, json::accessor::ComponentType), GltfPrimitiveProblem> {
    use GltfPrimitiveProblem as P;
    let acc = root.accessors.get(index).ok_or(P::BadReference { what: "accessor", index })?;
    let Checked::Valid(json::accessor::GenericComponentType(ct)) = acc.component_type else {
        return Err(P::BadAccessor { accessor: index, why: "unknown component type" });
    };
    if !accept.contains(&ct) || acc.normalized {
        return Err(P::BadAccessor { accessor: index, why: "unsupported component type" });
    }
    let dims = match acc.type_ {
        Checked::Valid(json::accessor::Type::Scalar) => 1,
        Checked::Valid(json::accessor::Type::Vec3) => 3,
        _ => 0,
    };
    if dims != components {
        return Err(P::BadAccessor { accessor: index, why: "wrong element type" });
    }
    if acc.sparse.is_some() {
        return Err(P::BadAccessor { accessor: index, why: "sparse accessors are not supported" });
    }
    let view_index = acc.buffer_view.ok_or(P::BadAccessor { accessor: index, why: "no buffer view" })?.value();
    let view = root.buffer_views.get(view_index).ok_or(P::BadReference { what: "buffer view", index: view_index })?;
    let buffer =
        buffers.get(view.buffer.value()).ok_or(P::BadReference { what: "buffer", index: view.buffer.value() })?;
    let size = ct.size() * components;
    let stride = view.byte_stride.map_or(size, |s| s.0);
    let out_of_range = P::BadAccessor { accessor: index, why: "its bytes lie outside its buffer view or buffer" };
    let view_start = view.byte_offset.map_or(0, |o| o.0);
    let view_end = view_start.checked_add(view.byte_length.0).ok_or(out_of_range.clone())?;
    if view_end > buffer.len() as u64 || stride < size {
        return Err(out_of_range);
    }
    let count = acc.count.0;
    let offset = acc.byte_offset.map_or(0, |o| o.0);
    if count > 0 {
        let last = (count - 1).checked_mul(stride as u64).and_then(|l| l.checked_add(offset + size as u64));
        if last.is_none_or(|end| end > view.byte_length.0) {
            return Err(out_of_range);
        }
    }
    let start = (view_start + offset) as usize;
    let bytes = &buffer[start.min(view_end as usize)..view_end as usize];
    Ok((Elements { bytes, stride, count: count as usize }, ct))
}

fn add_primitive(
    mesh: &mut Mesh,
    root: &json::Root,
    prim: &json::mesh::Primitive,
    buffers: &[Vec<u8>],
    world: &[[f64; 4]; 4],
) -> Result<(), GltfPrimitiveProblem> {
    use json::accessor::ComponentType as C;
    use json::mesh::Mode;
    let mode = match prim.mode {
        Checked::Valid(m @ (Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan)) => m,
        _ => return Ok(()),
    };
    let position = prim
        .attributes
        .iter()
        .find(|(k, _)| matches!(k, Checked::Valid(json::mesh::Semantic::Positions)))
        .map(|(_, v)| v.value())
        .ok_or(GltfPrimitiveProblem::NoPositions)?;
    let (positions, _) = elements(root, buffers, position, &[C::F32], 3)?;
    let base = mesh.positions.len() as u32;
    let count = u32::try_from(positions.count).map_err(|_| GltfPrimitiveProblem::TooManyVertices)?;
    if u64::from(base) + u64::from(count) > u64::from(u32::MAX) {
        return Err(GltfPrimitiveProblem::TooManyVertices);
    }
    mesh.positions.reserve(positions.count);
    for i in 0..positions.count {
        let e = positions.element(i);
        let f = |k: usize| f32::from_le_bytes(e[4 * k..4 * k + 4].try_into().expect("4 bytes"));
        mesh.positions.push(transform(world, [f(0), f(1), f(2)]));
    }
    let indices: Vec<u32> = match prim.indices {
        Some(ix) => {
            let (e, ct) = elements(root, buffers, ix.value(), &[C::U8, C::U16, C::U32], 1)?;
            (0..e.count)
                .map(|i| {
                    let b = e.element(i);
                    match ct {
                        C::U8 => u32::from(b[0]),
                        C::U16 => u32::from(u16::from_le_bytes([b[0], b[1]])),
                        _ => u32::from_le_bytes([b[0], b[1], b[2], b[3]]),
                    }
                })
                .collect()
        }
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

/// A node's local transform, column-major: its matrix, or translation × rotation × scale.
fn local_matrix(node: &json::Node) -> [[f64; 4]; 4] {
    if let Some(m) = node.matrix {
        let m = m.map(f64::from);
        return [0, 1, 2, 3].map(|c| [m[4 * c], m[4 * c + 1], m[4 * c + 2], m[4 * c + 3]]);
    }
    let t = node.translation.unwrap_or([0.0; 3]).map(f64::from);
    let [x, y, z, w] = node.rotation.map_or([0.0, 0.0, 0.0, 1.0], |q| q.0).map(f64::from);
    let s = node.scale.unwrap_or([1.0; 3]).map(f64::from);
    let r = [
        [1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y + z * w), 2.0 * (x * z - y * w)],
        [2.0 * (x * y - z * w), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z + x * w)],
        [2.0 * (x * z + y * w), 2.0 * (y * z - x * w), 1.0 - 2.0 * (x * x + y * y)],
    ];
    [
        [r[0][0] * s[0], r[0][1] * s[0], r[0][2] * s[0], 0.0],
        [r[1][0] * s[1], r[1][1] * s[1], r[1][2] * s[1], 0.0],
        [r[2][0] * s[2], r[2][1] * s[2], r[2][2] * s[2], 0.0],
        [t[0], t[1], t[2], 1.0],
    ]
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
