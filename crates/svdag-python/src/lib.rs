//! `svdag._svdag`: the extension module behind the Python package `svdag` (issue 12).
//!
//! This layer stays thin: it turns Python arguments into svdag-core's options, runs the core with
//! the GIL released, and hands arrays back and forth as little-endian bytes (`bytes` in,
//! `bytearray` out), which `python/svdag/__init__.py` views as NumPy arrays without a copy. So the
//! wheel needs no NumPy at build time and one abi3 build serves every CPython from 3.9 on. Every
//! core error becomes `svdag.SvdagError` carrying the core's message; arguments the core never
//! sees (an unknown mode name, a ragged array) raise `ValueError`.
#![forbid(unsafe_code)]

use pyo3::create_exception;
use pyo3::exceptions::{PyException, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyByteArray;
use rayon::prelude::*;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;
use svdag_core::{
    AxisDir, Bounds, BuildOptions, Camera, ColourMode, Depth, Fill, FrameOptions, MemoryBudget, Mesh, NormalMode,
    Progress, ShadeMode, StructureKind, View,
};

create_exception!(
    _svdag,
    SvdagError,
    PyException,
    "An error of svdag's core: a file that cannot be read or parsed, a build over the memory budget, a grid frame that cannot be made, ..."
);

/// A core error as a Python exception.
fn py_error(e: svdag_core::Error) -> PyErr {
    SvdagError::new_err(e.to_string())
}

/// The cancellation flag the core polls.
struct CancelFlag(AtomicBool);

impl Progress for CancelFlag {
    fn cancelled(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }
}

/// Runs `work` with the GIL released, on a thread of its own, while the calling thread waits
/// and, every 50 ms, lets Python run its signal handlers (Python runs them on its main thread
/// only, so the waiting thread does it, not the core's workers). An exception from one (Ctrl-C's
/// `KeyboardInterrupt`) cancels the work and is raised in its place; every other core error
/// becomes [`SvdagError`].
fn interruptible<T: Send>(
    py: Python<'_>,
    work: impl FnOnce(&dyn Progress) -> svdag_core::Result<T> + Send,
) -> PyResult<T> {
    let flag = CancelFlag(AtomicBool::new(false));
    let (result, pending) = py.detach(|| {
        let waiting = std::thread::current();
        std::thread::scope(|scope| {
            let worker = scope.spawn(|| {
                let result = work(&flag);
                waiting.unpark();
                result
            });
            let mut pending = None;
            while !worker.is_finished() {
                std::thread::park_timeout(Duration::from_millis(50));
                if pending.is_none()
                    && !worker.is_finished()
                    && let Err(e) = Python::attach(|py| py.check_signals())
                {
                    pending = Some(e);
                    flag.0.store(true, Ordering::Relaxed);
                }
            }
            let result = worker.join().unwrap_or_else(|panic| std::panic::resume_unwind(panic));
            (result, pending)
        })
    });
    match (result, pending) {
        (Err(svdag_core::Error::Cancelled), Some(e)) => Err(e),
        (r, _) => r.map_err(py_error),
    }
}

/// The build options of the keyword arguments shared by `build_path` and `build_arrays`.
fn options(
    depth: Option<u32>,
    voxel_size: Option<f64>,
    bbox: Option<[f64; 6]>,
    fill: &str,
    colours: &str,
    normals: bool,
) -> PyResult<BuildOptions> {
    let depth = match (depth, voxel_size) {
        (Some(_), Some(_)) => return Err(PyValueError::new_err("give depth= or voxel_size=, not both")),
        (None, None) => Some(10),
        (d, _) => d,
    };
    let fill = match fill {
        "surface" => Fill::Surface,
        "solid" => Fill::Solid,
        other => return Err(PyValueError::new_err(format!("fill={other:?}: expected \"surface\" or \"solid\""))),
    };
    let colours: ColourMode =
        colours.parse().map_err(|e: svdag_core::ParseError| PyValueError::new_err(e.to_string()))?;
    let bbox =
        bbox.map(|b| Bounds { min: [b[0], b[1], b[2]].map(|c| c as f32), max: [b[3], b[4], b[5]].map(|c| c as f32) });
    Ok(BuildOptions {
        depth: depth.map(Depth::new).transpose().map_err(py_error)?,
        frame: FrameOptions { bbox, voxel_size },
        fill,
        colours,
        normals: if normals { NormalMode::Required } else { NormalMode::None },
        budget: MemoryBudget::from_environment(),
        ..Default::default()
    })
}

/// Builds the file at `path` (a mesh, an `.octree` or an `.svdag`).
#[pyfunction]
#[pyo3(signature = (path, depth=None, voxel_size=None, bbox=None, fill="surface", colours="auto", normals=false))]
#[allow(clippy::too_many_arguments)] // Python's keyword arguments, one a parameter
fn build_path(
    py: Python<'_>,
    path: PathBuf,
    depth: Option<u32>,
    voxel_size: Option<f64>,
    bbox: Option<[f64; 6]>,
    fill: &str,
    colours: &str,
    normals: bool,
) -> PyResult<Model> {
    let mut options = options(depth, voxel_size, bbox, fill, colours, normals)?;
    if !matches!(svdag_core::InputKind::of(&path), Ok(svdag_core::InputKind::Mesh)) {
        // A file's depth is its own unless asked for.
        options.depth = depth.map(Depth::new).transpose().map_err(py_error)?;
    }
    interruptible(py, |progress| svdag_core::build(&path, &options, progress)).map(|model| Model { model })
}

/// Builds region `index` of `count` of the mesh at `path` and writes its part file to `output`;
/// returns the part's voxel count.
#[pyfunction]
#[pyo3(signature = (path, index, count, output, depth=None, voxel_size=None, bbox=None, colours="auto", normals=false))]
#[allow(clippy::too_many_arguments)] // Python's keyword arguments, one a parameter
fn build_region_path(
    py: Python<'_>,
    path: PathBuf,
    index: u64,
    count: u64,
    output: PathBuf,
    depth: Option<u32>,
    voxel_size: Option<f64>,
    bbox: Option<[f64; 6]>,
    colours: &str,
    normals: bool,
) -> PyResult<u64> {
    let mut options = options(depth, voxel_size, bbox, "surface", colours, normals)?;
    if let ColourMode::Lossy { .. } = options.colours {
        // Parts keep lossless colours; a lossy codec is the merge's.
        options.colours = ColourMode::Lossless;
    }
    let region = svdag_core::Region::new(index, count).map_err(py_error)?;
    interruptible(py, |progress| {
        let part = svdag_core::build_region(&path, &options, region, progress)?;
        part.save(&output)?;
        Ok(part.voxels())
    })
}

/// Merges the part files `paths` (all of a region build, any order) into the whole model.
#[pyfunction]
#[pyo3(signature = (paths, colours="auto"))]
fn merge_part_paths(py: Python<'_>, paths: Vec<PathBuf>, colours: &str) -> PyResult<Model> {
    let colours: ColourMode =
        colours.parse().map_err(|e: svdag_core::ParseError| PyValueError::new_err(e.to_string()))?;
    let options = BuildOptions { colours, budget: MemoryBudget::from_environment(), ..Default::default() };
    interruptible(py, |progress| svdag_core::merge_parts(&paths, &options, progress)).map(|model| Model { model })
}

/// Builds a mesh given as little-endian `f64` vertex triples and `i64` face triples.
#[pyfunction]
#[pyo3(signature = (name, vertices, faces, depth=None, voxel_size=None, bbox=None, fill="surface"))]
#[allow(clippy::too_many_arguments)] // Python's keyword arguments, one a parameter
fn build_arrays(
    py: Python<'_>,
    name: String,
    vertices: &[u8],
    faces: &[u8],
    depth: Option<u32>,
    voxel_size: Option<f64>,
    bbox: Option<[f64; 6]>,
    fill: &str,
) -> PyResult<Model> {
    let options = options(depth, voxel_size, bbox, fill, "none", false)?;
    if !vertices.len().is_multiple_of(24) || !faces.len().is_multiple_of(24) {
        return Err(PyValueError::new_err("vertices and faces must be (N, 3) arrays"));
    }
    let positions: Vec<[f32; 3]> = vertices
        .chunks_exact(24)
        .map(|v| [0, 8, 16].map(|k| f64::from_le_bytes(v[k..k + 8].try_into().expect("8 bytes")) as f32))
        .collect();
    let mut triangles = Vec::with_capacity(faces.len() / 24);
    for (i, f) in faces.chunks_exact(24).enumerate() {
        let t = [0, 8, 16].map(|k| i64::from_le_bytes(f[k..k + 8].try_into().expect("8 bytes")));
        let Some(t) = t.iter().map(|&v| u32::try_from(v).ok()).collect::<Option<Vec<u32>>>() else {
            return Err(PyValueError::new_err(format!("face {i} has an index outside 0..2^32: {t:?}")));
        };
        triangles.push([t[0], t[1], t[2]]);
    }
    interruptible(py, |progress| {
        let mesh = Mesh::from_parts(name.clone(), positions, triangles)?;
        svdag_core::build_mesh(name, mesh, &options, progress)
    })
    .map(|model| Model { model })
}

/// A built model: its minimal DAG in a world frame, with the figures of the build.
#[pyclass(frozen, module = "svdag._svdag")]
struct Model {
    model: svdag_core::Model,
}

fn structure(name: &str) -> PyResult<StructureKind> {
    match name {
        "dag" => Ok(StructureKind::Dag),
        "svo" => Ok(StructureKind::Svo),
        "tdag" => Ok(StructureKind::Tdag),
        other => Err(PyValueError::new_err(format!("structure={other:?}: expected \"dag\", \"svo\" or \"tdag\""))),
    }
}

#[pymethods]
impl Model {
    /// The model's name (the path it was built from).
    #[getter]
    fn name(&self) -> &str {
        self.model.name()
    }

    /// The grid depth `D` (a `2^D` grid).
    #[getter]
    fn depth(&self) -> u32 {
        self.model.depth().get()
    }

    /// The number of voxels.
    #[getter]
    fn voxel_count(&self) -> u64 {
        self.model.voxel_count()
    }

    /// The grid's world minimum corner.
    #[getter]
    fn origin(&self) -> [f64; 3] {
        self.model.frame().origin
    }

    /// The grid cube's world side.
    #[getter]
    fn side(&self) -> f64 {
        self.model.frame().side
    }

    /// The statistics as `svdag stats --json` prints them.
    fn stats_json(&self) -> String {
        self.model.stats().to_json()
    }

    /// The voxels' `x, y, z` as little-endian `u32`s, in voxel (Morton) order.
    fn voxels_bytes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyByteArray>> {
        let bytes = py.detach(|| -> svdag_core::Result<Vec<u8>> {
            let voxels = self.model.voxel_set(&MemoryBudget::from_environment())?;
            Ok(voxels
                .codes()
                .par_iter()
                .flat_map_iter(|&c| svdag_core::morton_decode(c).into_iter().flat_map(u32::to_le_bytes))
                .collect())
        });
        Ok(PyByteArray::new(py, &bytes.map_err(py_error)?))
    }

    /// One byte (0 or 1) per world point of `points` (little-endian `f64` triples): whether the
    /// voxel holding it is set (points outside the grid are not).
    fn contains_bytes<'py>(&self, py: Python<'py>, points: &[u8]) -> PyResult<Bound<'py, PyByteArray>> {
        if !points.len().is_multiple_of(24) {
            return Err(PyValueError::new_err("points must be an (N, 3) array"));
        }
        let (frame, depth, dag) = (self.model.frame(), self.model.depth(), self.model.dag());
        let inside: Vec<u8> = py.detach(|| {
            points
                .par_chunks_exact(24)
                .map(|p| {
                    let p = [0, 8, 16].map(|k| f64::from_le_bytes(p[k..k + 8].try_into().expect("8 bytes")));
                    frame.voxel_at(depth, p).is_some_and(|v| dag.contains(v)) as u8
                })
                .collect()
        });
        Ok(PyByteArray::new(py, &inside))
    }

    /// Writes the structure `structure` (`"dag"`, `"svo"` or `"tdag"`) as an `.svdag` file, with
    /// the model's colours and normals.
    #[pyo3(signature = (path, structure="dag"))]
    fn save(&self, py: Python<'_>, path: PathBuf, structure: &str) -> PyResult<()> {
        let kind = self::structure(structure)?;
        py.detach(|| self.model.to_file(kind, &MemoryBudget::from_environment())?.save(&path)).map_err(py_error)
    }

    /// Renders: RGBA8 rows from the top-left, and the device that traced them. `camera` is
    /// `None` (the default view), `"ex,ey,ez,tx,ty,tz,ux,uy,uz,fov"` in the unit cube, or an
    /// axis (`"+x"`, `"-z"`, …) for an orthographic view. `device`: `"cpu"` (the reference
    /// tracer), `"gpu"` (the WGSL kernel on the best adapter there is, an error without one) or
    /// `"auto"` (the GPU when a real one is present, else the CPU tracer).
    #[pyo3(signature = (width, height, camera=None, mode="shaded", structure="dag", colours=true, device="auto"))]
    #[allow(clippy::too_many_arguments)] // Python's keyword arguments, one a parameter
    fn render_bytes<'py>(
        &self,
        py: Python<'py>,
        width: u32,
        height: u32,
        camera: Option<&str>,
        mode: &str,
        structure: &str,
        colours: bool,
        device: &str,
    ) -> PyResult<(Bound<'py, PyByteArray>, String)> {
        let bad = |e: svdag_core::ParseError| PyValueError::new_err(e.to_string());
        let camera = match camera {
            None => Camera::DEFAULT,
            Some(s) if s.contains(',') => Camera::parse_perspective(s).map_err(bad)?,
            Some(s) => Camera::Ortho(s.parse::<AxisDir>().map_err(bad)?),
        };
        let mode: ShadeMode = mode.parse().map_err(bad)?;
        if width == 0 || height == 0 {
            return Err(PyValueError::new_err("the image needs a width and a height"));
        }
        let kind = self::structure(structure)?;
        let device = match device {
            "auto" => Device::Auto,
            "cpu" => Device::Cpu,
            "gpu" => Device::Gpu,
            other => {
                return Err(PyValueError::new_err(format!("device={other:?}: expected \"auto\", \"cpu\" or \"gpu\"")));
            }
        };
        let budget = MemoryBudget::from_environment();
        svdag_core::Limit::ImagePixels.check(u64::from(width) * u64::from(height), &budget).map_err(py_error)?;
        let (rgba, traced_on) = py.detach(|| -> PyResult<(Vec<u8>, String)> {
            let buffer = self.model.structure_buffer(kind, &budget).map_err(py_error)?;
            let attributes = self.model.attribute_buffer(&buffer).map_err(py_error)?;
            let mut view = View::new(camera, width, height, mode);
            view.colours = colours;
            #[cfg(feature = "gpu")]
            if let Some(gpu) = gpu::for_device(device)? {
                return gpu.render(&buffer, attributes.as_ref(), &view);
            }
            #[cfg(not(feature = "gpu"))]
            if device == Device::Gpu {
                return Err(SvdagError::new_err("this build of svdag has no GPU support (the `gpu` feature)"));
            }
            let frame = svdag_core::render_coloured(&buffer, attributes.as_ref(), &view).map_err(py_error)?;
            Ok((frame.rgba, "cpu".to_owned()))
        })?;
        Ok((PyByteArray::new(py, &rgba), traced_on))
    }

    fn __repr__(&self) -> String {
        format!("<svdag.Model {:?}: {} voxels at depth {}>", self.model.name(), self.voxel_count(), self.depth())
    }
}

/// Where a render runs.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Device {
    Auto,
    Cpu,
    Gpu,
}

/// The GPU side of `render`: one device and kernel for the process, opened on first use.
#[cfg(feature = "gpu")]
mod gpu {
    use super::{Device, SvdagError};
    use pyo3::PyResult;
    use std::sync::{Mutex, OnceLock};
    use svdag_core::{AttributeBuffer, View, WordBuffer};
    use svdag_gpu::{Gpu, GpuWords, Renderer};

    /// The device and its kernels.
    pub(crate) struct Traced {
        gpu: Gpu,
        renderer: Renderer,
    }

    fn gpu_error(e: svdag_gpu::GpuError) -> pyo3::PyErr {
        SvdagError::new_err(e.to_string())
    }

    /// The process's device, opened once: `Err` holds why there is none.
    fn shared() -> &'static Result<Mutex<Traced>, String> {
        static SHARED: OnceLock<Result<Mutex<Traced>, String>> = OnceLock::new();
        SHARED.get_or_init(|| {
            let gpu = Gpu::new().map_err(|e| e.to_string())?;
            let renderer = Renderer::new(&gpu).map_err(|e| e.to_string())?;
            Ok(Mutex::new(Traced { gpu, renderer }))
        })
    }

    /// The device `device` asks for: `None` for the CPU tracer (asked for, or `auto` finding no
    /// GPU but a CPU adapter or none at all).
    pub(crate) fn for_device(device: Device) -> PyResult<Option<std::sync::MutexGuard<'static, Traced>>> {
        if device == Device::Cpu {
            return Ok(None);
        }
        match shared() {
            Ok(t) => {
                let traced = t.lock().unwrap_or_else(|e| e.into_inner());
                let cpu_adapter = traced.gpu.adapter.get_info().device_type == svdag_gpu::wgpu::DeviceType::Cpu;
                Ok((device == Device::Gpu || !cpu_adapter).then_some(traced))
            }
            Err(_) if device == Device::Auto => Ok(None),
            Err(why) => Err(SvdagError::new_err(why.clone())),
        }
    }

    /// The name of the adapter `render(device="gpu")` uses, if there is one.
    pub(crate) fn adapter_name() -> Option<String> {
        shared().as_ref().ok().map(|t| t.lock().unwrap_or_else(|e| e.into_inner()).gpu.adapter_name())
    }

    impl Traced {
        /// The frame of `view` traced by the WGSL kernel, and the adapter's name.
        pub(crate) fn render(
            &self,
            buffer: &WordBuffer,
            attributes: Option<&AttributeBuffer>,
            view: &View,
        ) -> PyResult<(Vec<u8>, String)> {
            let mut words = GpuWords::upload(&self.gpu, buffer).map_err(gpu_error)?;
            if let Some(a) = attributes {
                words.attach_attributes(&self.gpu, a).map_err(gpu_error)?;
            }
            let frame = self.renderer.render(&self.gpu, &words, view).map_err(gpu_error)?.frame;
            Ok((frame.rgba, self.gpu.adapter_name()))
        }
    }
}

/// The name and backend of the GPU adapter that `render(device="gpu")` uses, or `None` when
/// there is none (or this build has no GPU support).
#[pyfunction]
fn gpu_adapter(py: Python<'_>) -> Option<String> {
    #[cfg(feature = "gpu")]
    return py.detach(gpu::adapter_name);
    #[cfg(not(feature = "gpu"))]
    {
        let _ = py;
        None
    }
}

/// The extension module.
#[pymodule]
fn _svdag(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("SvdagError", m.py().get_type::<SvdagError>())?;
    m.add_class::<Model>()?;
    m.add_function(wrap_pyfunction!(build_path, m)?)?;
    m.add_function(wrap_pyfunction!(build_arrays, m)?)?;
    m.add_function(wrap_pyfunction!(build_region_path, m)?)?;
    m.add_function(wrap_pyfunction!(merge_part_paths, m)?)?;
    m.add_function(wrap_pyfunction!(gpu_adapter, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
