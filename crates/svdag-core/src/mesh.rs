//! Triangle meshes: loading Wavefront OBJ (through `tobj`) and glTF 2.0 (through `gltf`).
//!
//! A [`Mesh`] is a position array and a triangle index array, in file units (glTF: world space,
//! the default scene's node transforms applied). Loading checks what the voxelizer relies on:
//! at least one triangle, finite positions, indices in range.

use crate::{Error, Result};
use std::path::{Path, PathBuf};

/// A triangle soup: positions and index triples.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    /// Vertex positions.
    pub positions: Vec<[f32; 3]>,
    /// Triangles as indices into `positions`.
    pub triangles: Vec<[u32; 3]>,
}

/// Axis-aligned bounds of a mesh's positions.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bounds {
    /// Smallest coordinate along each axis.
    pub min: [f32; 3],
    /// Largest coordinate along each axis.
    pub max: [f32; 3],
}

impl Mesh {
    /// Loads a mesh, choosing the format by extension: `.obj`, `.gltf` or `.glb`.
    pub fn load(path: impl AsRef<Path>) -> Result<Mesh> {
        let path = path.as_ref();
        match extension(path).as_deref() {
            Some("obj") => Self::load_obj(path),
            Some("gltf" | "glb") => Self::load_gltf(path),
            _ => Err(Error::UnsupportedFormat { path: path.to_owned() }),
        }
    }

    /// Loads every object of a Wavefront OBJ file, triangulating polygons. Materials are ignored.
    pub fn load_obj(path: impl AsRef<Path>) -> Result<Mesh> {
        let path = path.as_ref();
        let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
        Self::load_obj_from(path, &mut std::io::BufReader::new(file))
    }

    /// Loads OBJ text from a reader (`name` goes into errors); `mtllib` references are ignored.
    pub fn load_obj_from(name: impl AsRef<Path>, reader: &mut impl std::io::BufRead) -> Result<Mesh> {
        let path = name.as_ref();
        let options = tobj::LoadOptions { triangulate: true, single_index: false, ..Default::default() };
        let (models, _materials) = tobj::load_obj_buf(reader, &options, |_| Err(tobj::LoadError::OpenFileFailed))
            .map_err(|e| Error::Mesh { path: path.to_owned(), message: format!("OBJ: {e}") })?;
        let mut mesh = Mesh::default();
        for model in &models {
            let m = &model.mesh;
            let base = mesh.positions.len() as u32;
            let count = m.positions.len() / 3;
            mesh.positions.extend(m.positions.chunks_exact(3).map(|p| [p[0], p[1], p[2]]));
            for (t, tri) in m.indices.chunks_exact(3).enumerate() {
                for &i in tri {
                    if i as usize >= count {
                        return Err(Error::VertexIndexOutOfRange {
                            path: path.to_owned(),
                            triangle: mesh.triangles.len() + t,
                            index: i,
                            vertices: count,
                        });
                    }
                }
                mesh.triangles.push([base + tri[0], base + tri[1], base + tri[2]]);
            }
        }
        mesh.check(path)?;
        Ok(mesh)
    }

    /// Loads the default scene (else the first) of a glTF 2.0 file (`.gltf` with external or
    /// data-URI buffers, or `.glb`), with node transforms applied. Every primitive of mode
    /// triangles, triangle strip or triangle fan counts, indexed or not; other modes are skipped.
    pub fn load_gltf(path: impl AsRef<Path>) -> Result<Mesh> {
        let path = path.as_ref();
        let err = |message: String| Error::Mesh { path: path.to_owned(), message };
        let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
        let gltf = gltf::Gltf::from_slice(&bytes).map_err(|e| err(format!("glTF: {e}")))?;
        let base = path.parent().unwrap_or_else(|| Path::new("."));
        let buffers = gltf::import_buffers(&gltf.document, Some(base), gltf.blob.clone()).map_err(|e| {
            err(format!("glTF: cannot load a buffer ({e}); buffers: {}", describe_buffers(&gltf.document, base)))
        })?;
        let scene = gltf.document.default_scene().or_else(|| gltf.document.scenes().next());
        let Some(scene) = scene else {
            return Err(Error::EmptyMesh { path: path.to_owned() });
        };
        let mut mesh = Mesh::default();
        let mut stack: Vec<(gltf::Node<'_>, [[f64; 4]; 4])> = scene.nodes().map(|n| (n, IDENTITY)).collect();
        let mut visited = 0usize;
        while let Some((node, parent)) = stack.pop() {
            visited += 1;
            if visited > 1_000_000 {
                return Err(err("glTF: node hierarchy too deep or cyclic".into()));
            }
            let local = node.transform().matrix().map(|c| c.map(f64::from));
            let world = mul(&parent, &local);
            if let Some(m) = node.mesh() {
                for (pi, prim) in m.primitives().enumerate() {
                    mesh.add_primitive(&prim, &buffers, &world)
                        .map_err(|e| err(format!("glTF: mesh {:?} primitive {pi}: {e}", m.name().unwrap_or(""))))?;
                }
            }
            stack.extend(node.children().map(|c| (c, world)));
        }
        mesh.check(path)?;
        Ok(mesh)
    }

    fn add_primitive(
        &mut self,
        prim: &gltf::Primitive<'_>,
        buffers: &[gltf::buffer::Data],
        world: &[[f64; 4]; 4],
    ) -> std::result::Result<(), String> {
        use gltf::mesh::Mode;
        let mode = prim.mode();
        if !matches!(mode, Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan) {
            return Ok(());
        }
        let reader = prim.reader(|b| buffers.get(b.index()).map(|d| &d.0[..]));
        let Some(positions) = reader.read_positions() else {
            return Err("no POSITION attribute".into());
        };
        let base = self.positions.len() as u32;
        let before = self.positions.len();
        self.positions.extend(positions.map(|p| transform(world, p)));
        let count = (self.positions.len() - before) as u32;
        let indices: Vec<u32> = match reader.read_indices() {
            Some(ix) => ix.into_u32().collect(),
            None => (0..count).collect(),
        };
        if let Some(&bad) = indices.iter().find(|&&i| i >= count) {
            return Err(format!("index {bad} out of range for {count} vertices"));
        }
        let mut push = |a: u32, b: u32, c: u32| self.triangles.push([base + a, base + b, base + c]);
        match mode {
            Mode::Triangles => indices.chunks_exact(3).for_each(|t| push(t[0], t[1], t[2])),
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
            _ => unreachable!("filtered above"),
        }
        Ok(())
    }

    /// A mesh from positions and triangles, checked like a loaded one (`name` goes into errors).
    pub fn from_parts(name: impl Into<PathBuf>, positions: Vec<[f32; 3]>, triangles: Vec<[u32; 3]>) -> Result<Mesh> {
        let name = name.into();
        let mesh = Mesh { positions, triangles };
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

fn describe_buffers(doc: &gltf::Document, base: &Path) -> String {
    doc.buffers()
        .map(|b| match b.source() {
            gltf::buffer::Source::Bin => format!("#{} (GLB chunk)", b.index()),
            gltf::buffer::Source::Uri(u) if u.starts_with("data:") => format!("#{} (data URI)", b.index()),
            gltf::buffer::Source::Uri(u) => format!("#{} {}", b.index(), base.join(u).display()),
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// The lower-case extension of a path.
pub(crate) fn extension(path: &Path) -> Option<String> {
    path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase)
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
