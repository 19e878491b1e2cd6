//! glTF 2.0 loading. The `gltf` crate parses the JSON (and the GLB container); everything after
//! that is done here, from the JSON, with every reference checked before it is followed: accessor,
//! buffer-view and buffer indices, component types, counts, strides and byte ranges, the node graph
//! (cycles are refused) and the number of triangles after instancing (capped by the memory
//! budget). Buffers are read from data URIs, the GLB chunk, or files inside the glTF's folder
//! (absolute URIs and `..` are refused), each within the input-size limit.

use super::{Appearance, Material, Mesh, PendingTexture, Wrap};
use crate::budget::{Limit, MemoryBudget};
use crate::error::{GltfBufferProblem, GltfPrimitiveProblem, MeshProblem};
use crate::{Error, Result};
use gltf::json;
use gltf::json::validation::Checked;
use rustc_hash::FxHashMap;
use std::path::Path;

/// Loads the default scene (else the first) of the glTF file at `path`.
/// With `colours`, also its materials, textures and vertex colours: the mesh without them, and
/// apart its appearance with the textures it waits for (where anything colours it).
pub(super) fn load(path: &Path, budget: &MemoryBudget, colours: bool) -> Result<(Mesh, ColouredBy)> {
    let bytes = crate::fsutil::read_input(path, budget)?;
    let base = path.parent().unwrap_or_else(|| Path::new("."));
    from_slice(path, &bytes, base, budget, colours)
}

/// Loads glTF or GLB bytes whose external buffers live in `base`; `path` names it in errors.
pub(super) fn from_slice(
    path: &Path,
    bytes: &[u8],
    base: &Path,
    budget: &MemoryBudget,
    colours_too: bool,
) -> Result<(Mesh, ColouredBy)> {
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
    let mut colours = Colours {
        path,
        base,
        budget,
        appearance: Appearance::default(),
        materials: FxHashMap::default(),
        uv_sets: Vec::new(),
        textures: FxHashMap::default(),
        pending: Vec::new(),
        any_uv: false,
        any_colour: false,
    };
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
                    let first = mesh.triangles.len();
                    let vertices = mesh.positions.len() as u32;
                    let prim_err = |reason| {
                        err(MeshProblem::GltfPrimitive { mesh: gm.name.clone().unwrap_or_default(), primitive, reason })
                    };
                    add_primitive(&mut mesh, root, prim, &buffers, &world).map_err(prim_err)?;
                    if colours_too {
                        colours.add(root, prim, &buffers, &mesh.triangles[first..], vertices).map_err(|e| match e {
                            ColourError::Primitive(reason) => prim_err(reason),
                            ColourError::Load(e) => e,
                        })?;
                    }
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
    Ok((mesh, colours.finish()))
}

/// What colours a loaded mesh: its appearance, its textures (in order) still to decode.
pub(super) type ColouredBy = Option<(Appearance, Vec<PendingTexture>)>;

/// The colours of the primitives loaded so far (issue 11): each triangle's material (glTF
/// `baseColorFactor` and `baseColorTexture`, the texture's `TEXCOORD_n` set and sampler wrap
/// modes), its corners' texture coordinates and `COLOR_0` vertex colours. Textures are PNG or
/// JPEG images (glTF's two core formats) from data URIs, files inside the glTF's folder or
/// buffer views, each read once (and decoded once, by [`super::LoadedMesh`]).
struct Colours<'a> {
    path: &'a Path,
    base: &'a Path,
    budget: &'a MemoryBudget,
    appearance: Appearance,
    /// Appearance material of each glTF material loaded, and of "no material" (last).
    materials: FxHashMap<Option<usize>, usize>,
    /// The texture-coordinate set each appearance material samples its texture with.
    uv_sets: Vec<u32>,
    /// Appearance texture of each glTF texture loaded.
    textures: FxHashMap<usize, usize>,
    /// The appearance's textures, read and not yet decoded.
    pending: Vec<PendingTexture>,
    any_uv: bool,
    any_colour: bool,
}

/// Why a primitive's colours cannot be read: a bad reference or accessor, or a texture that
/// cannot be loaded.
enum ColourError {
    Primitive(GltfPrimitiveProblem),
    Load(Error),
}

impl From<GltfPrimitiveProblem> for ColourError {
    fn from(p: GltfPrimitiveProblem) -> Self {
        ColourError::Primitive(p)
    }
}

impl From<Error> for ColourError {
    fn from(e: Error) -> Self {
        ColourError::Load(e)
    }
}

impl Colours<'_> {
    /// Adds the colours of `triangles`, a primitive's, whose vertices start at `first_vertex`.
    /// The outer result is a texture that cannot be loaded; the inner one a bad accessor.
    fn add(
        &mut self,
        root: &json::Root,
        prim: &json::mesh::Primitive,
        buffers: &[Vec<u8>],
        triangles: &[[u32; 3]],
        first_vertex: u32,
    ) -> std::result::Result<(), ColourError> {
        use json::accessor::ComponentType as C;
        let material = self.material(root, buffers, prim.material.map(|m| m.value()))?;
        let find = |semantic: json::mesh::Semantic| {
            prim.attributes.iter().find(|(k, _)| **k == Checked::Valid(semantic.clone())).map(|(_, v)| v.value())
        };
        let uv_set = self.uv_sets[material];
        let uvs = match find(json::mesh::Semantic::TexCoords(uv_set)) {
            Some(a) if self.appearance.materials[material].texture.is_some() => {
                let (e, ct, _) = attribute(root, buffers, a, &[C::F32, C::U8, C::U16], &[2])?;
                Some((e, ct, a))
            }
            _ => None,
        };
        let colours = match find(json::mesh::Semantic::Colors(0)) {
            Some(a) => {
                let (e, ct, _) = attribute(root, buffers, a, &[C::F32, C::U8, C::U16], &[3, 4])?;
                Some((e, ct, a))
            }
            None => None,
        };
        let vertices = triangles.iter().flatten().map(|&v| v - first_vertex + 1).max().unwrap_or(0) as usize;
        for (e, _, a) in uvs.iter().chain(colours.iter()) {
            if e.count < vertices {
                return Err(
                    GltfPrimitiveProblem::BadAccessor { accessor: *a, why: "fewer elements than vertices" }.into()
                );
            }
        }
        // The corner arrays start with the first primitive that has texture coordinates or vertex
        // colours (the corners before it filled in then), so that a mesh without them pays
        // nothing for them.
        let a = &mut self.appearance;
        let corners = 3 * a.triangle_materials.len();
        if uvs.is_some() && !self.any_uv {
            self.any_uv = true;
            a.corner_uvs.resize(corners, [0.0; 2]);
        }
        if colours.is_some() && !self.any_colour {
            self.any_colour = true;
            a.corner_colours.resize(corners, [1.0; 4]);
        }
        for tri in triangles {
            a.triangle_materials.push(material as u32);
            for &v in tri {
                let local = (v - first_vertex) as usize;
                if self.any_uv {
                    a.corner_uvs.push(uvs.as_ref().map_or([0.0; 2], |(e, ct, _)| {
                        let f = e.floats(local, *ct);
                        [f[0], f[1]]
                    }));
                }
                if self.any_colour {
                    a.corner_colours.push(colours.as_ref().map_or([1.0; 4], |(e, ct, _)| e.floats(local, *ct)));
                }
            }
        }
        Ok(())
    }

    /// The appearance material of glTF material `index` (`None`: the default, white), loading it
    /// and its texture on first use.
    fn material(
        &mut self,
        root: &json::Root,
        buffers: &[Vec<u8>],
        index: Option<usize>,
    ) -> std::result::Result<usize, ColourError> {
        if let Some(&m) = self.materials.get(&index) {
            return Ok(m);
        }
        let mut material = Material::default();
        let mut uv_set = 0;
        if let Some(i) = index {
            let m = root.materials.get(i).ok_or(GltfPrimitiveProblem::BadReference { what: "material", index: i })?;
            let pbr = &m.pbr_metallic_roughness;
            material.base = pbr.base_color_factor.0;
            if let Some(info) = &pbr.base_color_texture {
                uv_set = info.tex_coord;
                material.texture = Some(self.texture(root, buffers, info.index.value())?);
            }
        }
        self.appearance.materials.push(material);
        self.uv_sets.push(uv_set);
        let m = self.appearance.materials.len() - 1;
        self.materials.insert(index, m);
        Ok(m)
    }

    /// The appearance texture of glTF texture `index`, decoded on first use.
    fn texture(
        &mut self,
        root: &json::Root,
        buffers: &[Vec<u8>],
        index: usize,
    ) -> std::result::Result<usize, ColourError> {
        use crate::error::ResourceProblem as R;
        if let Some(&t) = self.textures.get(&index) {
            return Ok(t);
        }
        let bad = |what, index| GltfPrimitiveProblem::BadReference { what, index };
        let texture = root.textures.get(index).ok_or(bad("texture", index))?;
        let image_index = texture.source.value();
        let image = root.images.get(image_index).ok_or(bad("image", image_index))?;
        let path = self.path;
        let fail = |uri: &str, reason| Error::Mesh {
            path: path.to_owned(),
            problem: MeshProblem::Resource { kind: "texture", uri: uri.to_owned(), reason },
        };
        let (uri, bytes): (String, Vec<u8>) = match (&image.uri, image.buffer_view) {
            (Some(u), _) if u.starts_with("data:") => {
                let bytes = decode_data_uri(u).ok_or_else(|| fail("data URI", R::Decode("a bad data URI".into())))?;
                ("data URI".into(), bytes)
            }
            (Some(u), _) => {
                let bytes = crate::fsutil::read_inside(self.base, &percent_decode(u), self.budget)
                    .map_err(|reason| fail(u, reason))?;
                (u.clone(), bytes)
            }
            (None, Some(v)) => {
                let view = root.buffer_views.get(v.value()).ok_or(bad("buffer view", v.value()))?;
                let buffer = buffers.get(view.buffer.value()).ok_or(bad("buffer", view.buffer.value()))?;
                let start = view.byte_offset.map_or(0, |o| o.0);
                let end = start.checked_add(view.byte_length.0).filter(|&e| e <= buffer.len() as u64);
                let end = end.ok_or(bad("buffer view", v.value()))?;
                (format!("buffer view {}", v.value()), buffer[start as usize..end as usize].to_vec())
            }
            (None, None) => return Err(bad("image source", image_index).into()),
        };
        // By the bytes, not the declared `mimeType` (`image/png` or `image/jpeg`), which can lie.
        let mut t = PendingTexture::read(self.path, &uri, bytes, self.budget)?;
        if let Some(sampler) = texture.sampler.and_then(|s| root.samplers.get(s.value())) {
            let mode = |w: &Checked<json::texture::WrappingMode>| match w {
                Checked::Valid(json::texture::WrappingMode::ClampToEdge) => Wrap::ClampToEdge,
                Checked::Valid(json::texture::WrappingMode::MirroredRepeat) => Wrap::MirroredRepeat,
                _ => Wrap::Repeat,
            };
            t.wrap = [mode(&sampler.wrap_s), mode(&sampler.wrap_t)];
        }
        self.pending.push(t);
        let t = self.pending.len() - 1;
        self.textures.insert(index, t);
        Ok(t)
    }

    /// The appearance, if anything can colour the mesh.
    fn finish(self) -> ColouredBy {
        self.appearance.is_coloured().then_some((self.appearance, self.pending))
    }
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
                    let file = crate::fsutil::inside(base, &relative)
                        .ok_or_else(|| fail(u, GltfBufferProblem::OutsideFolder))?;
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
    components: usize,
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
    let (e, ct, normalized) = attribute(root, buffers, index, accept, &[components])?;
    if normalized {
        return Err(GltfPrimitiveProblem::BadAccessor { accessor: index, why: "unsupported component type" });
    }
    Ok((e, ct))
}

/// [`elements`] for an attribute of any of `dims` components a element, normalized integers
/// allowed: the elements, their component type, whether normalized.
fn attribute<'a>(
    root: &json::Root,
    buffers: &'a [Vec<u8>],
    index: usize,
    accept: &[json::accessor::ComponentType],
    dims: &[usize],
) -> Result<(Elements<'a>, json::accessor::ComponentType, bool), GltfPrimitiveProblem> {
    use GltfPrimitiveProblem as P;
    let acc = root.accessors.get(index).ok_or(P::BadReference { what: "accessor", index })?;
    let Checked::Valid(json::accessor::GenericComponentType(ct)) = acc.component_type else {
        return Err(P::BadAccessor { accessor: index, why: "unknown component type" });
    };
    if !accept.contains(&ct) || (acc.normalized && ct == json::accessor::ComponentType::F32) {
        return Err(P::BadAccessor { accessor: index, why: "unsupported component type" });
    }
    let components = match acc.type_ {
        Checked::Valid(json::accessor::Type::Scalar) => 1,
        Checked::Valid(json::accessor::Type::Vec2) => 2,
        Checked::Valid(json::accessor::Type::Vec3) => 3,
        Checked::Valid(json::accessor::Type::Vec4) => 4,
        _ => 0,
    };
    if !dims.contains(&components) {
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
    Ok((Elements { bytes, stride, count: count as usize, components }, ct, acc.normalized))
}

impl Elements<'_> {
    /// Element `i` as floats: `F32` as it is, normalized unsigned integers divided by their
    /// maximum (the glTF rule for `TEXCOORD_n` and `COLOR_n`).
    fn floats(&self, i: usize, ct: json::accessor::ComponentType) -> [f32; 4] {
        use json::accessor::ComponentType as C;
        let e = self.element(i);
        let mut out = [0.0, 0.0, 0.0, 1.0];
        for (k, o) in out.iter_mut().enumerate().take(self.components) {
            *o = match ct {
                C::U8 => f32::from(e[k]) / 255.0,
                C::U16 => f32::from(u16::from_le_bytes([e[2 * k], e[2 * k + 1]])) / 65535.0,
                _ => f32::from_le_bytes(e[4 * k..4 * k + 4].try_into().expect("4 bytes")),
            };
        }
        out
    }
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
