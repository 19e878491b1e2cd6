//! Triangle meshes: loading Wavefront OBJ, Stanford PLY, STL and OFF (parsers of their own) and
//! glTF 2.0 (JSON through `gltf`).
//!
//! A [`Mesh`] is a position array and a triangle index array, in file units (glTF: world space,
//! the default scene's node transforms applied). Loading checks what the voxelizer relies on:
//! at least one triangle, finite positions, indices in range. Each format is a Cargo feature
//! (`obj`, `gltf`).

use crate::budget::{Limit, MemoryBudget};
use crate::{Error, Result};
use std::path::{Path, PathBuf};

pub use appearance::{Appearance, Material, Texture, Wrap, decode_srgb, encode_srgb};
pub(crate) use appearance::{PendingTexture, TriangleColour};

/// A triangle soup: positions and index triples, and optionally their surface colours.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    /// Vertex positions.
    pub positions: Vec<[f32; 3]>,
    /// Triangles as indices into `positions`.
    pub triangles: Vec<[u32; 3]>,
    /// Materials, textures and per-corner colour data; `None` for a mesh without any (then every
    /// voxel is uncoloured and no colours are stored).
    pub appearance: Option<Appearance>,
}

/// A mesh as its loader leaves it: its geometry checked, its textures read (their headers checked)
/// but not yet decoded, its [`Appearance`] (where it has one) without them until
/// [`LoadedMesh::install_textures`] gives it the [decoded](LoadedMesh::decode_textures) ones and
/// checks it. A build decodes them beside its first pass, which needs the geometry alone; every
/// public loader [finishes](LoadedMesh::finish) it at once.
pub(crate) struct LoadedMesh {
    /// The mesh; its appearance's `textures` empty while `textures` waits.
    pub(crate) mesh: Mesh,
    /// The mesh's name in errors.
    path: PathBuf,
    /// The textures the appearance's materials name, in their order; `None` once the appearance
    /// is complete (or for a mesh that came complete).
    textures: Option<Vec<PendingTexture>>,
}

impl LoadedMesh {
    /// A mesh whose textures, if any, are decoded: nothing waits.
    pub(crate) fn complete(mesh: Mesh) -> LoadedMesh {
        LoadedMesh { mesh, path: PathBuf::new(), textures: None }
    }

    /// `mesh` (geometry checked, appearance not) with its appearance and the textures it waits for.
    fn pending(mesh: Mesh, path: &Path, appearance: Option<(Appearance, Vec<PendingTexture>)>) -> LoadedMesh {
        let (appearance, textures) = appearance.unzip();
        LoadedMesh {
            mesh: Mesh { appearance, ..mesh },
            path: path.to_owned(),
            textures: Some(textures.unwrap_or_default()),
        }
    }

    /// The texels of the textures still to decode, from their headers (a build's memory estimate
    /// counts them as if decoded).
    pub(crate) fn pending_texels(&self) -> u64 {
        self.textures.iter().flatten().map(PendingTexture::texels).sum()
    }

    /// The textures waiting, decoded (one a core where there are several); none where nothing
    /// waits.
    pub(crate) fn decode_textures(&self, budget: &MemoryBudget) -> Result<Vec<Texture>> {
        use rayon::prelude::*;
        let waiting = self.textures.as_deref().unwrap_or_default();
        waiting.par_iter().map(|t| t.decode(&self.path, budget)).collect()
    }

    /// Gives the appearance its decoded `textures` (those of [`LoadedMesh::decode_textures`]) and
    /// checks it as a loader does, where it waits for them: then nothing waits.
    pub(crate) fn install_textures(&mut self, textures: Vec<Texture>) -> Result<()> {
        if self.textures.take().is_some()
            && let Some(a) = &mut self.mesh.appearance
        {
            a.textures = textures;
            a.check(self.mesh.triangles.len(), &self.path)?;
        }
        Ok(())
    }

    /// Leaves the appearance out, and the textures with it.
    pub(crate) fn drop_appearance(&mut self) {
        self.mesh.appearance = None;
        self.textures = None;
    }

    /// The mesh, its textures decoded and its appearance checked.
    pub(crate) fn finish(mut self, budget: &MemoryBudget) -> Result<Mesh> {
        let textures = self.decode_textures(budget)?;
        self.install_textures(textures)?;
        Ok(self.mesh)
    }
}

/// Axis-aligned bounds of a mesh's positions.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bounds {
    /// Smallest coordinate along each axis.
    pub min: [f32; 3],
    /// Largest coordinate along each axis.
    pub max: [f32; 3],
}

impl std::str::FromStr for Bounds {
    type Err = crate::ParseError;

    /// `minx,miny,minz,maxx,maxy,maxz` (what `--bbox` takes): six finite numbers, each minimum at
    /// or below its maximum.
    fn from_str(s: &str) -> std::result::Result<Bounds, Self::Err> {
        let bad = crate::ParseError::BadBox;
        let v: Vec<f32> = s
            .split(',')
            .map(|x| x.trim().parse::<f32>())
            .collect::<std::result::Result<_, _>>()
            .map_err(|_| bad("a component is not a number"))?;
        let [a, b, c, d, e, f] = v[..] else { return Err(bad("not six numbers")) };
        if !v.iter().all(|x| x.is_finite()) || a > d || b > e || c > f {
            return Err(bad("expected finite numbers, each minimum at or below its maximum"));
        }
        Ok(Bounds { min: [a, b, c], max: [d, e, f] })
    }
}

impl Mesh {
    /// Loads a mesh, choosing the format by extension: `.obj`, `.gltf`, `.glb`, `.ply`, `.stl` or
    /// `.off`, within the
    /// budget of the environment ([`MemoryBudget::from_environment`]).
    pub fn load(path: impl AsRef<Path>) -> Result<Mesh> {
        Self::load_within(path, &MemoryBudget::from_environment())
    }

    /// [`Mesh::load`] within `budget`: the file (and a glTF's buffers) must be regular files within
    /// the input limit, and the triangles after instancing within the triangle limit.
    pub fn load_within(path: impl AsRef<Path>, budget: &MemoryBudget) -> Result<Mesh> {
        Self::load_pending_within(path.as_ref(), budget)?.finish(budget)
    }

    /// [`Mesh::load_within`], its textures left to decode.
    pub(crate) fn load_pending_within(path: &Path, budget: &MemoryBudget) -> Result<LoadedMesh> {
        match extension(path).as_deref() {
            Some("obj") => Self::obj_within(path, budget, true),
            Some("gltf" | "glb") => Self::gltf_within(path, budget, true),
            Some("ply") => Self::ply_within(path, budget, true).map(LoadedMesh::complete),
            Some(ext @ ("stl" | "off")) => {
                let bytes = crate::fsutil::read_input(path, budget)?;
                Self::load_simple_from(ext, path, &bytes, budget).map(LoadedMesh::complete)
            }
            _ => Err(Error::UnsupportedFormat { path: path.to_owned() }),
        }
    }

    /// A mesh file's bytes, its format chosen by `name`'s extension as [`Mesh::load_within`]
    /// chooses it, for files that come without a folder (a browser's file picker): an OBJ's
    /// geometry only (its material library cannot be reached), a glTF's embedded buffers only.
    pub fn load_bytes_within(name: impl AsRef<Path>, bytes: &[u8], budget: &MemoryBudget) -> Result<Mesh> {
        let name = name.as_ref();
        match extension(name).as_deref() {
            Some("obj") => Self::load_obj_from(name, &mut std::io::Cursor::new(bytes)),
            Some("gltf" | "glb") => Self::load_gltf_from(name, bytes, Path::new(""), budget),
            Some("ply") => Self::load_ply_from(name, bytes, budget),
            Some(ext @ ("stl" | "off")) => Self::load_simple_from(ext, name, bytes, budget),
            _ => Err(Error::UnsupportedFormat { path: name.to_owned() }),
        }
    }

    /// Loads a Stanford PLY file (ASCII, binary little- or big-endian): the `vertex` element's
    /// `x`, `y`, `z` and, when present, `red`, `green`, `blue` as vertex colours; the `face`
    /// element's vertex-index lists, polygons fanned into triangles; every other element and
    /// property ignored.
    ///
    /// ```
    /// let ply = b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n\
    ///             property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n\
    ///             0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
    /// let mesh = svdag_core::Mesh::load_ply_from("t.ply", ply, &svdag_core::MemoryBudget::UNLIMITED)?;
    /// assert_eq!((mesh.positions.len(), mesh.triangles.len()), (3, 1));
    /// # Ok::<(), svdag_core::Error>(())
    /// ```
    pub fn load_ply(path: impl AsRef<Path>) -> Result<Mesh> {
        Self::ply_within(path.as_ref(), &MemoryBudget::from_environment(), true)
    }

    fn ply_within(path: &Path, budget: &MemoryBudget, colours: bool) -> Result<Mesh> {
        let bytes = crate::fsutil::read_input(path, budget)?;
        let mesh = ply_load::parse(path, &bytes, budget, colours)?;
        mesh.check(path)?;
        Ok(mesh)
    }

    /// STL (`format` `"stl"`, binary or ASCII) or OFF (`"off"`) bytes (`name` goes into errors)
    /// within `budget`: what [`Mesh::load`] does with such a file after reading it (and what the
    /// fuzz target feeds). STL corners that are equal bit for bit become one vertex.
    ///
    /// ```
    /// let off = b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
    /// let mesh = svdag_core::Mesh::load_simple_from("off", "t.off", off, &svdag_core::MemoryBudget::UNLIMITED)?;
    /// assert_eq!(mesh.triangles, vec![[0, 1, 2]]);
    /// # Ok::<(), svdag_core::Error>(())
    /// ```
    pub fn load_simple_from(format: &str, name: impl AsRef<Path>, bytes: &[u8], budget: &MemoryBudget) -> Result<Mesh> {
        let name = name.as_ref();
        let mesh = match format {
            "stl" => stl_load::parse(name, bytes, budget)?,
            "off" => off_load::parse(name, bytes, budget)?,
            _ => return Err(Error::UnsupportedFormat { path: name.to_owned() }),
        };
        mesh.check(name)?;
        Ok(mesh)
    }

    /// PLY bytes (`name` goes into errors) within `budget`, with vertex colours; what
    /// [`Mesh::load_ply`] does after reading the file (and what the fuzz target feeds).
    pub fn load_ply_from(name: impl AsRef<Path>, bytes: &[u8], budget: &MemoryBudget) -> Result<Mesh> {
        let mesh = ply_load::parse(name.as_ref(), bytes, budget, true)?;
        mesh.check(name.as_ref())?;
        Ok(mesh)
    }

    /// Loads a mesh like [`Mesh::load`], without its colours: no material library or texture is
    /// read, and the mesh has no [`Appearance`] (what `--colours none` loads).
    pub fn load_geometry(path: impl AsRef<Path>) -> Result<Mesh> {
        Self::load_geometry_within(path, &MemoryBudget::from_environment())
    }

    /// [`Mesh::load_geometry`] within `budget`. (The pipeline loads meshes this way until colours
    /// reach the structures it builds: issue 11.)
    pub fn load_geometry_within(path: impl AsRef<Path>, budget: &MemoryBudget) -> Result<Mesh> {
        let path = path.as_ref();
        let mut mesh = match extension(path).as_deref() {
            Some("obj") => Self::obj_within(path, budget, false)?.mesh,
            Some("gltf" | "glb") => Self::gltf_within(path, budget, false)?.mesh,
            Some("ply") => Self::ply_within(path, budget, false)?,
            _ => Self::load_within(path, budget)?,
        };
        mesh.appearance = None;
        Ok(mesh)
    }

    /// Loads every object of a Wavefront OBJ file, triangulating polygons, with its colours: the
    /// `mtllib` libraries (relative to the file's folder, refused when they leave it), each face's
    /// `usemtl` material (`Kd` and `map_Kd`, PNG or JPEG textures relative to their library) and
    /// texture coordinates. A mesh without materials, or whose materials are all plain white, has
    /// no [`Appearance`].
    ///
    /// ```
    /// let bunny = concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/fixtures/models/bunny.obj");
    /// let mesh = svdag_core::Mesh::load_obj(bunny)?;
    /// assert_eq!(mesh.triangles.len(), 69_451);
    /// assert!(mesh.appearance.is_none());
    /// # Ok::<(), svdag_core::Error>(())
    /// ```
    pub fn load_obj(path: impl AsRef<Path>) -> Result<Mesh> {
        let budget = MemoryBudget::from_environment();
        Self::obj_within(path.as_ref(), &budget, true)?.finish(&budget)
    }

    /// An OBJ file, with its colours where `colours` asks (its textures left to decode).
    fn obj_within(path: &Path, budget: &MemoryBudget, colours: bool) -> Result<LoadedMesh> {
        use std::io::Read;
        let (file, len) = crate::fsutil::open_input(path, budget)?;
        let (mesh, materials) = Self::parse_obj(path, &mut std::io::BufReader::new(file.take(len)))?;
        Limit::Triangles.check(mesh.triangles.len() as u64, budget)?;
        #[cfg(feature = "obj")]
        if colours {
            let folder = path.parent().unwrap_or(Path::new(""));
            let read = |uri: &str| crate::fsutil::read_inside(folder, uri, budget);
            let appearance = obj_appearance(path, &materials, budget, &read)?;
            return Ok(LoadedMesh::pending(mesh, path, appearance));
        }
        #[cfg(not(feature = "obj"))]
        let _ = (colours, materials); // unused without the `obj` feature
        Ok(LoadedMesh::complete(mesh))
    }

    /// Loads OBJ text from a reader: here, where the `obj` feature is off, always
    /// [`MeshProblem::FormatDisabled`](crate::MeshProblem::FormatDisabled).
    #[cfg(not(feature = "obj"))]
    pub fn load_obj_from(name: impl AsRef<Path>, _reader: &mut impl std::io::BufRead) -> Result<Mesh> {
        Err(Error::Mesh { path: name.as_ref().to_owned(), problem: crate::MeshProblem::FormatDisabled("OBJ") })
    }

    /// Loads OBJ text from a reader (`name` goes into errors): positions and faces, polygons
    /// fanned into triangles. A reader has no folder to find material libraries in, so the mesh
    /// has no colours; [`Mesh::appearance`] can be set afterwards.
    #[cfg(feature = "obj")]
    pub fn load_obj_from(name: impl AsRef<Path>, reader: &mut impl std::io::BufRead) -> Result<Mesh> {
        Ok(Self::parse_obj(name.as_ref(), reader)?.0)
    }

    /// Parses an MTL material library from a reader (`name` goes into errors) and returns how many
    /// materials it defines. (The part of [`Mesh::load_obj`] that reads libraries; for fuzzing.)
    #[doc(hidden)]
    #[cfg(feature = "obj")]
    pub fn load_mtl_from(name: &str, reader: &mut impl std::io::BufRead) -> Result<usize> {
        let path = Path::new(name);
        mtl_load::parse(name, reader).map(|m| m.len()).map_err(|problem| Error::Mesh { path: path.to_owned(), problem })
    }

    /// Loads OBJ text from a reader with its colours, the files it names (material libraries,
    /// textures, by their paths relative to the OBJ as written) coming from `files` (`None`: no
    /// such file) rather than a folder: for meshes embedded in a program, or given by a page.
    ///
    /// ```
    /// let obj = b"mtllib m.mtl\nusemtl red\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
    /// let files = |name: &str| (name == "m.mtl").then(|| b"newmtl red\nKd 1 0 0\n".to_vec());
    /// let budget = svdag_core::MemoryBudget::UNLIMITED;
    /// let mesh = svdag_core::Mesh::load_obj_with("m.obj", &mut &obj[..], &files, &budget)?;
    /// assert_eq!(mesh.appearance.unwrap().colour(0, [1.0, 0.0, 0.0]), [255, 0, 0]);
    /// # Ok::<(), svdag_core::Error>(())
    /// ```
    #[cfg(feature = "obj")]
    pub fn load_obj_with(
        name: impl AsRef<Path>,
        reader: &mut impl std::io::BufRead,
        files: &dyn Fn(&str) -> Option<Vec<u8>>,
        budget: &MemoryBudget,
    ) -> Result<Mesh> {
        Self::load_obj_pending_with(name.as_ref(), reader, files, budget)?.finish(budget)
    }

    /// [`Mesh::load_obj_with`], its textures left to decode.
    #[cfg(feature = "obj")]
    pub(crate) fn load_obj_pending_with(
        path: &Path,
        reader: &mut impl std::io::BufRead,
        files: &dyn Fn(&str) -> Option<Vec<u8>>,
        budget: &MemoryBudget,
    ) -> Result<LoadedMesh> {
        let (mesh, materials) = Self::parse_obj(path, reader)?;
        Limit::Triangles.check(mesh.triangles.len() as u64, budget)?;
        let read = |uri: &str| {
            files(uri).ok_or_else(|| crate::error::ResourceProblem::Io(std::io::ErrorKind::NotFound.into()))
        };
        let appearance = obj_appearance(path, &materials, budget, &read)?;
        Ok(LoadedMesh::pending(mesh, path, appearance))
    }

    #[cfg(feature = "obj")]
    fn parse_obj(path: &Path, reader: &mut impl std::io::BufRead) -> Result<(Mesh, obj_load::ObjMaterials)> {
        let (mesh, materials) = obj_load::parse(path, reader)?;
        mesh.check(path)?;
        Ok((mesh, materials))
    }

    #[cfg(not(feature = "obj"))]
    fn parse_obj(path: &Path, reader: &mut impl std::io::BufRead) -> Result<(Mesh, ())> {
        Ok((Self::load_obj_from(path, reader)?, ()))
    }

    /// Loads the default scene (else the first) of a glTF 2.0 file (`.gltf` with external or
    /// data-URI buffers, or `.glb`), with node transforms applied. Every primitive of mode
    /// triangles, triangle strip or triangle fan counts, indexed or not; other modes are skipped.
    /// Without the `gltf` feature: [`MeshProblem::FormatDisabled`](crate::MeshProblem::FormatDisabled).
    pub fn load_gltf(path: impl AsRef<Path>) -> Result<Mesh> {
        let budget = MemoryBudget::from_environment();
        Self::gltf_within(path.as_ref(), &budget, true)?.finish(&budget)
    }

    /// A glTF file, with its colours where `colours` asks (its textures left to decode).
    fn gltf_within(path: &Path, budget: &MemoryBudget, colours: bool) -> Result<LoadedMesh> {
        #[cfg(feature = "gltf")]
        {
            let (mesh, appearance) = gltf_load::load(path, budget, colours)?;
            mesh.check(path)?;
            Ok(LoadedMesh::pending(mesh, path, appearance))
        }
        #[cfg(not(feature = "gltf"))]
        {
            let _ = (budget, colours);
            Err(Error::Mesh { path: path.to_owned(), problem: crate::MeshProblem::FormatDisabled("glTF") })
        }
    }

    /// glTF or GLB bytes whose external buffers are files in `base`, within `budget`; `name` goes
    /// into errors. (What [`Mesh::load_gltf`] does after reading the file; for fuzzing.)
    #[doc(hidden)]
    pub fn load_gltf_from(name: &Path, bytes: &[u8], base: &Path, budget: &MemoryBudget) -> Result<Mesh> {
        #[cfg(feature = "gltf")]
        {
            let (mesh, appearance) = gltf_load::from_slice(name, bytes, base, budget, true)?;
            mesh.check(name)?;
            LoadedMesh::pending(mesh, name, appearance).finish(budget)
        }
        #[cfg(not(feature = "gltf"))]
        {
            let _ = (bytes, base, budget);
            Err(Error::Mesh { path: name.to_owned(), problem: crate::MeshProblem::FormatDisabled("glTF") })
        }
    }

    /// A mesh from positions and triangles, checked like a loaded one (`name` goes into errors).
    pub fn from_parts(name: impl Into<PathBuf>, positions: Vec<[f32; 3]>, triangles: Vec<[u32; 3]>) -> Result<Mesh> {
        let name = name.into();
        let mesh = Mesh { positions, triangles, appearance: None };
        for (t, tri) in mesh.triangles.iter().enumerate() {
            if let Some(&i) = tri.iter().find(|&&i| i as usize >= mesh.positions.len()) {
                return Err(Error::VertexIndexOutOfRange {
                    path: name,
                    triangle: t,
                    index: i,
                    vertices: mesh.positions.len(),
                });
            }
        }
        mesh.check(&name)?;
        Ok(mesh)
    }

    fn check(&self, path: &Path) -> Result<()> {
        if self.triangles.is_empty() {
            return Err(Error::EmptyMesh { path: path.to_owned() });
        }
        if let Some(a) = &self.appearance {
            a.check(self.triangles.len(), path)?;
        }
        if let Some((index, &position)) =
            self.positions.iter().enumerate().find(|(_, p)| !p.iter().all(|c| c.is_finite()))
        {
            return Err(Error::NonFiniteVertex { path: path.to_owned(), index, position });
        }
        Ok(())
    }

    /// The bounds of the vertices that triangles use.
    pub fn bounds(&self) -> Bounds {
        let mut min = [f32::INFINITY; 3];
        let mut max = [f32::NEG_INFINITY; 3];
        for tri in &self.triangles {
            for &i in tri {
                let p = self.positions[i as usize];
                for k in 0..3 {
                    min[k] = min[k].min(p[k]);
                    max[k] = max[k].max(p[k]);
                }
            }
        }
        Bounds { min, max }
    }
}

/// The colours an OBJ's materials give (see [`Mesh::load_obj`]).
#[cfg(feature = "obj")]
/// `files` reads a file the OBJ names, by its path relative to the OBJ.
fn obj_appearance(
    path: &Path,
    m: &obj_load::ObjMaterials,
    budget: &MemoryBudget,
    files: &dyn Fn(&str) -> std::result::Result<Vec<u8>, crate::error::ResourceProblem>,
) -> Result<Option<(Appearance, Vec<PendingTexture>)>> {
    use crate::error::MeshProblem;
    if m.names.is_empty() {
        return Ok(None);
    }
    let fail = |kind, uri: &str, reason| Error::Mesh {
        path: path.to_owned(),
        problem: MeshProblem::Resource { kind, uri: uri.to_owned(), reason },
    };
    let read = |kind, uri: &str| -> Result<Vec<u8>> { files(uri).map_err(|reason| fail(kind, uri, reason)) };
    // Each library's materials, with the library's folder (relative to the OBJ's) for textures.
    let mut defined: Vec<(mtl_load::MtlMaterial, String)> = Vec::new();
    for lib in &m.libraries {
        let bytes = read("material library", lib)?;
        let parsed =
            mtl_load::parse(lib, &mut &bytes[..]).map_err(|problem| Error::Mesh { path: path.to_owned(), problem })?;
        let dir = Path::new(lib).parent().map(|d| d.to_string_lossy().into_owned()).unwrap_or_default();
        defined.extend(parsed.into_iter().map(|mat| (mat, dir.clone())));
    }
    let mut appearance = Appearance::default();
    let mut texture_files: Vec<String> = Vec::new();
    let mut textures = Vec::new();
    for name in &m.names {
        // The first library that defines a name wins, as in most readers.
        let (mat, dir) = defined.iter().find(|(d, _)| d.name == *name).ok_or_else(|| Error::Mesh {
            path: path.to_owned(),
            problem: MeshProblem::UnknownMaterial(name.clone()),
        })?;
        let kd = mat.kd.unwrap_or([1.0; 3]);
        let texture = match &mat.map_kd {
            None => None,
            Some(map) => {
                let uri = if dir.is_empty() { map.clone() } else { format!("{dir}/{map}") };
                Some(match texture_files.iter().position(|t| *t == uri) {
                    Some(i) => i,
                    None => {
                        let bytes = read("texture", &uri)?;
                        textures.push(PendingTexture::read(path, &uri, bytes, budget)?);
                        texture_files.push(uri);
                        texture_files.len() - 1
                    }
                })
            }
        };
        appearance.materials.push(Material { base: [kd[0], kd[1], kd[2], 1.0], texture });
    }
    // Faces before any usemtl get a plain white material (`names` is not empty, so some face has
    // a material, and `triangle_names` covers every triangle up to the last one read).
    let default = appearance.materials.len() as u32;
    let triangles = m.triangles;
    if m.triangle_names.len() < triangles || m.triangle_names.contains(&u32::MAX) {
        appearance.materials.push(Material::default());
    }
    appearance.triangle_materials = (0..triangles)
        .map(|t| match m.triangle_names.get(t) {
            Some(&n) if n != u32::MAX => n,
            _ => default,
        })
        .collect();
    if !m.corner_uvs.is_empty() {
        appearance.corner_uvs = (0..3 * triangles)
            .map(|c| match m.corner_uvs.get(c) {
                Some(&i) if i != u32::MAX => m.uvs[i as usize],
                _ => [0.0; 2],
            })
            .collect();
    }
    Ok(appearance.is_coloured().then_some((appearance, textures)))
}

#[cfg(feature = "obj")]
/// The next line of a line-oriented text format (OBJ, MTL) into `buf`, without its `#` comment;
/// `None` at the end of the input.
fn next_line<'b>(reader: &mut impl std::io::BufRead, buf: &'b mut Vec<u8>) -> std::io::Result<Option<&'b [u8]>> {
    buf.clear();
    if reader.read_until(b'\n', buf)? == 0 {
        return Ok(None);
    }
    Ok(Some(match buf.iter().position(|&b| b == b'#') {
        Some(i) => &buf[..i],
        None => &buf[..],
    }))
}

/// The lower-case extension of a path.
pub(crate) fn extension(path: &Path) -> Option<String> {
    path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase)
}

mod appearance;
#[cfg(feature = "obj")]
mod mtl_load;
#[cfg(feature = "obj")]
mod obj_load;
mod off_load;
mod ply_load;
mod stl_load;

#[cfg(feature = "gltf")]
mod gltf_load;
