//! Triangle meshes: loading Wavefront OBJ (a parser of its own) and glTF 2.0 (JSON through `gltf`).
//!
//! A [`Mesh`] is a position array and a triangle index array, in file units (glTF: world space,
//! the default scene's node transforms applied). Loading checks what the voxelizer relies on:
//! at least one triangle, finite positions, indices in range. Each format is a Cargo feature
//! (`obj`, `gltf`).

use crate::budget::{Limit, MemoryBudget};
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
    /// Loads a mesh, choosing the format by extension: `.obj`, `.gltf` or `.glb`, within the
    /// budget of the environment ([`MemoryBudget::from_environment`]).
    pub fn load(path: impl AsRef<Path>) -> Result<Mesh> {
        Self::load_within(path, &MemoryBudget::from_environment())
    }

    /// [`Mesh::load`] within `budget`: the file (and a glTF's buffers) must be regular files within
    /// the input limit, and the triangles after instancing within the triangle limit.
    pub fn load_within(path: impl AsRef<Path>, budget: &MemoryBudget) -> Result<Mesh> {
        let path = path.as_ref();
        match extension(path).as_deref() {
            Some("obj") => Self::obj_within(path, budget),
            Some("gltf" | "glb") => Self::gltf_within(path, budget),
            _ => Err(Error::UnsupportedFormat { path: path.to_owned() }),
        }
    }

    /// Loads every object of a Wavefront OBJ file, triangulating polygons. Materials are ignored.
    ///
    /// ```
    /// let bunny = concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/fixtures/models/bunny.obj");
    /// let mesh = svdag_core::Mesh::load_obj(bunny)?;
    /// assert_eq!(mesh.triangles.len(), 69_451);
    /// # Ok::<(), svdag_core::Error>(())
    /// ```
    pub fn load_obj(path: impl AsRef<Path>) -> Result<Mesh> {
        Self::obj_within(path.as_ref(), &MemoryBudget::from_environment())
    }

    fn obj_within(path: &Path, budget: &MemoryBudget) -> Result<Mesh> {
        use std::io::Read;
        let (file, len) = crate::fsutil::open_input(path, budget)?;
        let mesh = Self::load_obj_from(path, &mut std::io::BufReader::new(file.take(len)))?;
        Limit::Triangles.check(mesh.triangles.len() as u64, budget)?;
        Ok(mesh)
    }

    /// Loads OBJ text from a reader: here, where the `obj` feature is off, always
    /// [`MeshProblem::FormatDisabled`](crate::MeshProblem::FormatDisabled).
    #[cfg(not(feature = "obj"))]
    pub fn load_obj_from(name: impl AsRef<Path>, _reader: &mut impl std::io::BufRead) -> Result<Mesh> {
        Err(Error::Mesh { path: name.as_ref().to_owned(), problem: crate::MeshProblem::FormatDisabled("OBJ") })
    }

    /// Loads OBJ text from a reader (`name` goes into errors): positions and faces, polygons
    /// fanned into triangles; materials and every other statement are ignored.
    #[cfg(feature = "obj")]
    pub fn load_obj_from(name: impl AsRef<Path>, reader: &mut impl std::io::BufRead) -> Result<Mesh> {
        let path = name.as_ref();
        let mesh = obj_load::parse(path, reader)?;
        mesh.check(path)?;
        Ok(mesh)
    }

    /// Loads the default scene (else the first) of a glTF 2.0 file (`.gltf` with external or
    /// data-URI buffers, or `.glb`), with node transforms applied. Every primitive of mode
    /// triangles, triangle strip or triangle fan counts, indexed or not; other modes are skipped.
    /// Without the `gltf` feature: [`MeshProblem::FormatDisabled`](crate::MeshProblem::FormatDisabled).
    pub fn load_gltf(path: impl AsRef<Path>) -> Result<Mesh> {
        Self::gltf_within(path.as_ref(), &MemoryBudget::from_environment())
    }

    fn gltf_within(path: &Path, budget: &MemoryBudget) -> Result<Mesh> {
        #[cfg(feature = "gltf")]
        {
            let mesh = gltf_load::load(path, budget)?;
            mesh.check(path)?;
            Ok(mesh)
        }
        #[cfg(not(feature = "gltf"))]
        {
            let _ = budget;
            Err(Error::Mesh { path: path.to_owned(), problem: crate::MeshProblem::FormatDisabled("glTF") })
        }
    }

    /// glTF or GLB bytes whose external buffers are files in `base`, within `budget`; `name` goes
    /// into errors. (What [`Mesh::load_gltf`] does after reading the file; for fuzzing.)
    #[doc(hidden)]
    pub fn load_gltf_from(name: &Path, bytes: &[u8], base: &Path, budget: &MemoryBudget) -> Result<Mesh> {
        #[cfg(feature = "gltf")]
        {
            let mesh = gltf_load::from_slice(name, bytes, base, budget)?;
            mesh.check(name)?;
            Ok(mesh)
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

/// The lower-case extension of a path.
pub(crate) fn extension(path: &Path) -> Option<String> {
    path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase)
}

#[cfg(feature = "obj")]
mod obj_load;

#[cfg(feature = "gltf")]
mod gltf_load;
