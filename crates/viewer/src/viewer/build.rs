//! Building a model on a background thread, with progress and cancellation, so the window never
//! waits for a voxelization. In the browser (`wasm32`, where the page has one thread) the build
//! runs in a Web Worker, a second instance of the same module (the `web_worker` module): the page
//! goes on drawing frames, with the build's live progress, and a cancel ends the worker.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
#[cfg(not(target_arch = "wasm32"))]
use std::sync::mpsc::{Receiver, TryRecvError};
use std::sync::{Arc, Mutex};
use svdag_core::{
    AttributeBuffer, BuildOptions, Depth, EncodedColours, EncodedNormals, InputKind, MemoryBudget, Model, Progress,
    Stage, Stats, WordBuffer,
};

/// Why a build produced nothing to show.
#[derive(Debug, thiserror::Error)]
pub enum BuildError {
    /// The core refused or failed (`svdag_core::Error::Cancelled` when cancelled).
    #[error(transparent)]
    Core(#[from] svdag_core::Error),
    /// The model's colours cannot be given to the tracer.
    #[error("{0}")]
    Colours(String),
    /// A dropped file the browser could not read.
    #[error("{name}: the browser could not read the file: {why}")]
    Unreadable {
        /// The file's name.
        name: String,
        /// The browser's reason.
        why: String,
    },
    /// The build thread ended without an answer.
    #[error("the build thread stopped unexpectedly")]
    Lost,
    /// The browser's build worker failed; its message.
    #[error("{0}")]
    Worker(String),
}

impl BuildError {
    /// Whether the user cancelled the build.
    pub fn is_cancelled(&self) -> bool {
        matches!(self, BuildError::Core(svdag_core::Error::Cancelled))
    }
}

/// What to show.
#[derive(Clone, PartialEq, Eq)]
pub enum Source {
    /// The bundled default model.
    Default,
    /// A mesh, `.octree` or `.svdag` file.
    Path(PathBuf),
    /// A file's bytes and name, as a browser's file picker or a drop hands them over.
    Bytes {
        /// The file's name (its extension tells the format).
        name: String,
        /// Its contents.
        bytes: Arc<[u8]>,
    },
    /// A dropped file the browser could not read (the build reports it).
    Unreadable {
        /// The file's name.
        name: String,
        /// Why.
        why: String,
    },
}

impl std::fmt::Debug for Source {
    /// The source without a file's bytes (which may be megabytes).
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Source::Default => f.write_str("Default"),
            Source::Path(p) => f.debug_tuple("Path").field(p).finish(),
            Source::Bytes { name, bytes } => write!(f, "Bytes {{ name: {name:?}, {} bytes }}", bytes.len()),
            Source::Unreadable { name, why } => {
                f.debug_struct("Unreadable").field("name", name).field("why", why).finish()
            }
        }
    }
}

impl Source {
    /// The name shown in the window.
    pub fn name(&self) -> String {
        match self {
            Source::Default => crate::default_model::NAME.to_owned(),
            Source::Path(p) => p.display().to_string(),
            Source::Bytes { name, .. } | Source::Unreadable { name, .. } => name.clone(),
        }
    }

    /// Whether the depth can be chosen (meshes) or is the file's.
    pub fn has_free_depth(&self) -> bool {
        let path = match self {
            Source::Default => return true,
            Source::Path(p) => p.as_path(),
            Source::Bytes { name, .. } | Source::Unreadable { name, .. } => std::path::Path::new(name),
        };
        InputKind::of(path).map(|k| k == InputKind::Mesh).unwrap_or(true)
    }
}

/// A finished build: its statistics and the three encodings, each with its colour buffer when
/// the model has colours.
pub struct Built {
    /// Where it came from.
    pub source: Source,
    /// Per-level figures and timings.
    pub stats: Stats,
    /// The SVO's words, or why there are none.
    pub svo: Result<Coloured, String>,
    /// The TDAG's words, or why there are none.
    pub tdag: Result<Coloured, String>,
    /// The DAG's words.
    pub dag: Coloured,
    /// Why the model's colours were left out, when they were.
    pub colour_note: Option<String>,
}

/// A structure's words and, when the model has colours, the colour buffer that goes with them.
pub struct Coloured {
    /// The words.
    pub words: WordBuffer,
    /// The colour buffer (`None`: no colours).
    pub colours: Option<AttributeBuffer>,
}

/// Progress shared between the build thread (in the browser: the worker's messages) and the
/// window.
pub(crate) struct Shared {
    stage: Mutex<&'static str>,
    done: AtomicU64,
    total: AtomicU64,
    cancel: AtomicBool,
    /// The window's context, asked to repaint as progress comes.
    pub(crate) ctx: egui::Context,
}

impl Progress for Shared {
    fn begin(&self, stage: Stage, total: u64) {
        *self.stage.lock().expect("stage lock") = stage.name();
        self.done.store(0, Ordering::Relaxed);
        self.total.store(total, Ordering::Relaxed);
        self.ctx.request_repaint();
    }
    fn advance(&self, units: u64) {
        self.done.fetch_add(units, Ordering::Relaxed);
        self.ctx.request_repaint();
    }
    fn cancelled(&self) -> bool {
        self.cancel.load(Ordering::Relaxed)
    }
}

/// A build running on its own thread (in the browser: in a worker).
pub struct BuildJob {
    shared: Arc<Shared>,
    #[cfg(not(target_arch = "wasm32"))]
    rx: Receiver<Result<Built, BuildError>>,
    #[cfg(target_arch = "wasm32")]
    worker: crate::web_worker::WorkerBuild,
    /// When it started.
    pub started: web_time::Instant,
}

impl BuildJob {
    /// Starts building `source` at `depth` (ignored for files with a depth of their own).
    pub fn start(source: Source, depth: Depth, ctx: &egui::Context) -> BuildJob {
        let shared = Arc::new(Shared {
            stage: Mutex::new("load"),
            done: AtomicU64::new(0),
            total: AtomicU64::new(0),
            cancel: AtomicBool::new(false),
            ctx: ctx.clone(),
        });
        #[cfg(target_arch = "wasm32")]
        {
            let worker = crate::web_worker::WorkerBuild::start(source, depth, Arc::clone(&shared));
            BuildJob { shared, worker, started: web_time::Instant::now() }
        }
        #[cfg(not(target_arch = "wasm32"))]
        {
            let (tx, rx) = std::sync::mpsc::channel();
            let progress = Arc::clone(&shared);
            std::thread::spawn(move || {
                let result = build(source, depth, &*progress);
                let _ = tx.send(result);
                progress.ctx.request_repaint();
            });
            BuildJob { shared, rx, started: web_time::Instant::now() }
        }
    }

    /// The result, once there is one.
    #[cfg(not(target_arch = "wasm32"))]
    pub fn poll(&self) -> Option<Result<Built, BuildError>> {
        match self.rx.try_recv() {
            Ok(r) => Some(r),
            Err(TryRecvError::Empty) => None,
            Err(TryRecvError::Disconnected) => Some(Err(BuildError::Lost)),
        }
    }

    /// The result, once the worker has sent it.
    #[cfg(target_arch = "wasm32")]
    pub fn poll(&self) -> Option<Result<Built, BuildError>> {
        self.worker.poll()
    }

    /// The current stage and its completed fraction (`None` when unknown).
    pub fn progress(&self) -> (&'static str, Option<f32>) {
        let stage = *self.shared.stage.lock().expect("stage lock");
        let total = self.shared.total.load(Ordering::Relaxed);
        let done = self.shared.done.load(Ordering::Relaxed);
        (stage, (total > 0).then(|| (done as f32 / total as f32).min(1.0)))
    }

    /// Asks the build to stop; it ends with [`BuildError::is_cancelled`] (in the browser at once:
    /// the worker is ended).
    pub fn cancel(&self) {
        self.shared.cancel.store(true, Ordering::Relaxed);
        #[cfg(target_arch = "wasm32")]
        self.worker.cancel();
    }
}

/// A finished build as plain parts: what the browser's worker hands to the page, and what
/// [`Built`] is made of (the attribute buffers are made from the colours and normals for each
/// structure, by [`into_built`](Self::into_built); the TDAG's from its own copy of them, already
/// moved to its voxel order where the build ran, so that the page's thread does not move them).
pub(crate) struct BuiltParts {
    /// Per-level figures and timings, the input's name included.
    pub stats: Stats,
    /// The DAG's words.
    pub dag: WordBuffer,
    /// The SVO's words, or why there are none.
    pub svo: Result<WordBuffer, String>,
    /// The TDAG's words, or why there are none.
    pub tdag: Result<WordBuffer, String>,
    /// The voxel colours, when the model has them.
    pub colours: Option<EncodedColours>,
    /// The voxel normals, when the model has them.
    pub normals: Option<EncodedNormals>,
    /// The colours and normals in the TDAG's voxel order
    /// ([`AttributeBuffer::in_buffer_order`]), when there is a TDAG.
    pub tdag_attributes: (Option<EncodedColours>, Option<EncodedNormals>),
    /// Why the model's colours were left out, when they were.
    pub colour_note: Option<String>,
}

impl BuiltParts {
    /// The parts of `model`, built from `source` (the TDAG's attributes' move shown as the
    /// attributes' stage on `progress`).
    fn of(model: Model, source: &Source, budget: &MemoryBudget, progress: &dyn Progress) -> BuiltParts {
        let mut stats = model.stats().clone();
        stats.input = source.name();
        // A streamed build kept no SVO: rebuild it only when the budget allows.
        let svo = model.svo_buffer(budget).map_err(|e| e.to_string());
        let (colours, normals) = (model.colours(), model.normals());
        let mut tdag_attributes = (None, None);
        let tdag = model.tdag_buffer().cloned().map_err(|e| e.to_string()).and_then(|tdag| {
            if colours.is_some() || normals.is_some() {
                // A walk over every voxel (0.2 s at 2048³ on two cores): a stage of its own.
                progress.begin(Stage::Attributes, 0);
                let moved = AttributeBuffer::in_buffer_order(&tdag, colours, normals);
                progress.finish(Stage::Attributes);
                tdag_attributes = moved.map_err(|e| format!("colours: {e}"))?;
            }
            Ok(tdag)
        });
        BuiltParts {
            stats,
            dag: model.dag().clone(),
            svo,
            tdag,
            colours: colours.cloned(),
            normals: normals.cloned(),
            tdag_attributes,
            colour_note: model.colour_note().map(str::to_owned),
        }
    }

    /// The model to show, each structure with its attribute buffer.
    pub(crate) fn into_built(self, source: Source) -> Result<Built, BuildError> {
        let (colours, normals) = (self.colours.as_ref(), self.normals.as_ref());
        let coloured = |words: WordBuffer| -> Result<Coloured, String> {
            let colours = AttributeBuffer::new_if_any(&words, colours, normals).map_err(|e| format!("colours: {e}"))?;
            Ok(Coloured { words, colours })
        };
        let svo = self.svo.and_then(coloured);
        let (tdag_colours, tdag_normals) = (self.tdag_attributes.0.as_ref(), self.tdag_attributes.1.as_ref());
        let tdag = self.tdag.and_then(|words| {
            let colours = AttributeBuffer::from_buffer_order_if_any(&words, tdag_colours, tdag_normals)
                .map_err(|e| format!("colours: {e}"))?;
            Ok(Coloured { words, colours })
        });
        let dag = coloured(self.dag).map_err(BuildError::Colours)?;
        Ok(Built { source, stats: self.stats, svo, tdag, dag, colour_note: self.colour_note })
    }
}

/// Builds `source` at `depth` (ignored for files with a depth of their own) and gives its parts.
pub(crate) fn build_parts(source: &Source, depth: Depth, progress: &dyn Progress) -> Result<BuiltParts, BuildError> {
    let budget = MemoryBudget::from_environment();
    // Colours when the input has them, and smooth normals, when the build is in memory; files
    // with a depth of their own keep it.
    let depth = source.has_free_depth().then_some(depth);
    let options = BuildOptions { depth, budget, normals: svdag_core::NormalMode::Auto, ..Default::default() };
    let model = match source {
        Source::Default => crate::default_model::build(&options, progress)?,
        Source::Path(p) => svdag_core::build(p, &options, progress)?,
        Source::Bytes { name, bytes } => svdag_core::build_bytes(name, bytes, &options, progress)?,
        Source::Unreadable { name, why } => {
            return Err(BuildError::Unreadable { name: name.clone(), why: why.clone() });
        }
    };
    if progress.cancelled() {
        return Err(svdag_core::Error::Cancelled.into());
    }
    Ok(BuiltParts::of(model, source, &budget, progress))
}

#[cfg(not(target_arch = "wasm32"))]
fn build(source: Source, depth: Depth, progress: &dyn Progress) -> Result<Built, BuildError> {
    build_parts(&source, depth, progress)?.into_built(source)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The TDAG's attribute buffer made from the attributes moved where the build ran (the
    /// browser's worker) holds the words the buffer made from the Morton-ordered ones holds; the
    /// DAG's is made from those.
    #[test]
    fn the_tdag_buffer_from_the_moved_attributes_is_the_one_made_from_morton_order() {
        let depth = Depth::new(7).unwrap();
        let parts = build_parts(&Source::Default, depth, &svdag_core::NoProgress).unwrap();
        let (colours, normals) = (parts.colours.clone(), parts.normals.clone());
        assert!(colours.is_some() && normals.is_some(), "the bundled Spot has colours and normals");
        assert!(parts.tdag_attributes.0.is_some() && parts.tdag_attributes.1.is_some());
        let built = parts.into_built(Source::Default).unwrap();
        let tdag = built.tdag.as_ref().unwrap();
        let expected = AttributeBuffer::new(&tdag.words, colours.as_ref(), normals.as_ref()).unwrap();
        assert_eq!(tdag.colours.as_ref().unwrap().words(), expected.words());
        let dag = AttributeBuffer::new(&built.dag.words, colours.as_ref(), normals.as_ref()).unwrap();
        assert_eq!(built.dag.colours.as_ref().unwrap().words(), dag.words());
    }
}
