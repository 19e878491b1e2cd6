//! The browser's build worker (issue 13): the page builds a model in a Web Worker, a second
//! instance of the same wasm module, so that its frames, the progress bar and the Cancel button
//! go on while the model builds (the page has one thread; a build on it would freeze the tab).
//!
//! Terms: the *page* is the document's thread, where the viewer runs; the *worker* is the
//! dedicated module worker started from `worker.js` (beside `index.html`), which loads the module
//! and calls [`build_in_worker`] for the one message the page posts it. The messages:
//!
//! - page → worker: `{name, bytes, depth}`: the file's name and bytes (`name` null for the
//!   bundled model), the depth for meshes;
//! - worker → page: `{kind: "begin", stage, total}` and `{kind: "advance", units}` as the core
//!   reports progress (advances gathered, at most one message every [`ADVANCE_INTERVAL_MS`]),
//!   then one `{kind: "done", stats, note, dag, svo, tdag, colours, normals, tdag_colours,
//!   tdag_normals}` — the stats as `svdag stats --json` text, each structure's words as a
//!   `Uint32Array` (or, for the SVO and the TDAG, the text of why there are none), the colours and
//!   normals as `{codec, voxels, words}` or null (in Morton order; `tdag_colours` and
//!   `tdag_normals` the same moved to the TDAG's voxel order, which the worker does so that the
//!   page does not), their buffers transferred, not copied — or one `{kind: "error", message}`.
//!
//! The page checks what it receives as it checks a file (every word buffer, the colours and the
//! normals through the core's validating constructors) and cancels by ending the worker.

use crate::viewer::build::{BuildError, Built, BuiltParts, Shared, Source, build_parts};
use js_sys::{Array, Object, Reflect, Uint8Array, Uint32Array};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use svdag_core::{
    ColourCodec, Depth, EncodedColours, EncodedNormals, Progress, Stage, Stats, StructureKind, WordBuffer,
};
use wasm_bindgen::prelude::*;
use wasm_bindgen::{JsCast, JsValue};

/// The least time between two `advance` messages, in milliseconds: a bar moves in steps the eye
/// cannot tell apart, and the page is not flooded with messages from fine-grained work.
pub const ADVANCE_INTERVAL_MS: f64 = 30.0;

/// What `#svdag-progress` shows from the worker's result until the model is shown.
const RECEIVE_SIGNAL: &str = r#"{"stage": "receive", "fraction": null}"#;

/// The worker script's address, relative to the page.
const WORKER_SCRIPT: &str = "worker.js";

// ---- the worker's side ----

/// Builds what the page asked for and posts progress and the result back (the worker's entry,
/// called by `worker.js`).
#[wasm_bindgen]
pub fn build_in_worker(name: Option<String>, bytes: Option<Vec<u8>>, depth: u32) {
    let source = match name {
        None => Source::Default,
        Some(name) => Source::Bytes { name, bytes: bytes.unwrap_or_default().into() },
    };
    let progress = PostProgress::default();
    let result = Depth::new(depth).map_err(BuildError::from).and_then(|depth| build_parts(&source, depth, &progress));
    progress.flush();
    match result {
        Ok(parts) => {
            let (message, transfer) = done_message(parts);
            post(&message, Some(&transfer));
        }
        Err(e) => post(&object(&[("kind", "error".into()), ("message", format!("{e:#}").into())]), None),
    }
}

/// Progress posted to the page.
#[derive(Default)]
struct PostProgress {
    /// Units done since the last `advance` message.
    pending: AtomicU64,
    /// When the last message went out.
    last: Mutex<Option<web_time::Instant>>,
}

impl PostProgress {
    /// Posts the units not yet reported.
    fn flush(&self) {
        let units = self.pending.swap(0, Ordering::Relaxed);
        if units > 0 {
            post(&object(&[("kind", "advance".into()), ("units", (units as f64).into())]), None);
        }
        *self.last.lock().expect("progress lock") = Some(web_time::Instant::now());
    }
}

impl Progress for PostProgress {
    fn begin(&self, stage: Stage, total: u64) {
        self.flush();
        post(
            &object(&[("kind", "begin".into()), ("stage", stage.name().into()), ("total", (total as f64).into())]),
            None,
        );
    }

    fn advance(&self, units: u64) {
        self.pending.fetch_add(units, Ordering::Relaxed);
        let due = self
            .last
            .lock()
            .expect("progress lock")
            .is_none_or(|t| t.elapsed().as_secs_f64() * 1e3 >= ADVANCE_INTERVAL_MS);
        if due {
            self.flush();
        }
    }
}

/// The `done` message of `parts` and the buffers it transfers.
fn done_message(parts: BuiltParts) -> (Object, Array) {
    let transfer = Array::new();
    let words = |w: &[u32]| -> JsValue {
        let array = Uint32Array::from(w);
        transfer.push(&array.buffer());
        array.into()
    };
    let structure = |w: &Result<WordBuffer, String>| match w {
        Ok(b) => words(b.words()),
        Err(why) => why.as_str().into(),
    };
    let svo = structure(&parts.svo);
    let tdag = structure(&parts.tdag);
    let dag = words(parts.dag.words());
    let colours = |c: Option<&EncodedColours>| {
        c.map_or(JsValue::NULL, |c| {
            object(&[("codec", c.codec.id().into()), ("voxels", (c.voxels as f64).into()), ("words", words(&c.words))])
                .into()
        })
    };
    let normals = |n: Option<&EncodedNormals>| {
        n.map_or(JsValue::NULL, |n| {
            let words = words(n.words());
            object(&[("codec", n.codec_id().into()), ("voxels", (n.voxels() as f64).into()), ("words", words)]).into()
        })
    };
    let (tdag_colours, tdag_normals) =
        (colours(parts.tdag_attributes.0.as_ref()), normals(parts.tdag_attributes.1.as_ref()));
    let (colours, normals) = (colours(parts.colours.as_ref()), normals(parts.normals.as_ref()));
    let note = parts.colour_note.as_deref().map_or(JsValue::NULL, JsValue::from);
    let message = object(&[
        ("kind", "done".into()),
        ("stats", parts.stats.to_json().into()),
        ("note", note),
        ("dag", dag),
        ("svo", svo),
        ("tdag", tdag),
        ("colours", colours),
        ("normals", normals),
        ("tdag_colours", tdag_colours),
        ("tdag_normals", tdag_normals),
    ]);
    (message, transfer)
}

/// Posts `message` to the page, moving the buffers in `transfer`.
fn post(message: &JsValue, transfer: Option<&Array>) {
    let scope: web_sys::DedicatedWorkerGlobalScope = js_sys::global().unchecked_into();
    let sent = match transfer {
        Some(t) => scope.post_message_with_transfer(message, t),
        None => scope.post_message(message),
    };
    if let Err(e) = sent {
        web_sys::console::error_2(&"svdag worker: a message could not be posted".into(), &e);
    }
}

/// A plain object with `fields`.
fn object(fields: &[(&str, JsValue)]) -> Object {
    let o = Object::new();
    for (k, v) in fields {
        // Setting a property of a fresh plain object cannot fail.
        let _ = Reflect::set(&o, &(*k).into(), v);
    }
    o
}

// ---- the page's side ----

/// What the page's message handler leaves for the next poll.
type Outcome = Arc<Mutex<Option<Result<Built, BuildError>>>>;

/// The worker's message and error handlers.
type Handlers = (Closure<dyn FnMut(web_sys::MessageEvent)>, Closure<dyn FnMut(web_sys::ErrorEvent)>);

/// A build running in a worker, seen from the page.
pub struct WorkerBuild {
    worker: Option<web_sys::Worker>,
    outcome: Outcome,
    /// The handlers, kept alive as long as the worker may call them.
    _handlers: Option<Handlers>,
}

impl WorkerBuild {
    /// Starts a worker that builds `source` at `depth`, reporting its progress to `shared`.
    pub(crate) fn start(source: Source, depth: Depth, shared: Arc<Shared>) -> WorkerBuild {
        let (name, bytes) = match &source {
            Source::Default => (JsValue::NULL, JsValue::NULL),
            Source::Bytes { name, bytes } => (name.as_str().into(), Uint8Array::from(&bytes[..]).into()),
            // A page has no paths: the worker reports the name as an empty file.
            Source::Path(p) => (p.display().to_string().into(), JsValue::NULL),
            // The page knows the answer already.
            Source::Unreadable { name, why } => {
                return Self::answered(Err(BuildError::Unreadable { name: name.clone(), why: why.clone() }), &shared);
            }
        };
        let request = object(&[("name", name), ("bytes", bytes), ("depth", depth.get().into())]);
        let outcome: Outcome = Arc::new(Mutex::new(None));
        match Self::spawn(&request, source, &shared, &outcome) {
            Ok((worker, handlers)) => WorkerBuild { worker: Some(worker), outcome, _handlers: Some(handlers) },
            Err(e) => {
                let why = format!("the page could not start its build worker ({WORKER_SCRIPT}): {}", describe(&e));
                Self::answered(Err(BuildError::Worker(why)), &shared)
            }
        }
    }

    /// A build answered without a worker.
    fn answered(result: Result<Built, BuildError>, shared: &Shared) -> WorkerBuild {
        shared.ctx.request_repaint();
        WorkerBuild { worker: None, outcome: Arc::new(Mutex::new(Some(result))), _handlers: None }
    }

    /// Starts the worker on `request`; its messages about `source`'s build go to `shared` and
    /// `outcome`.
    fn spawn(
        request: &Object,
        source: Source,
        shared: &Arc<Shared>,
        outcome: &Outcome,
    ) -> Result<(web_sys::Worker, Handlers), JsValue> {
        let options = web_sys::WorkerOptions::new();
        options.set_type(web_sys::WorkerType::Module);
        let worker = web_sys::Worker::new_with_options(WORKER_SCRIPT, &options)?;
        let on_message = {
            let (shared, outcome) = (Arc::clone(shared), Arc::clone(outcome));
            Closure::<dyn FnMut(web_sys::MessageEvent)>::new(move |event: web_sys::MessageEvent| {
                if let Some(result) = receive(&event.data(), &shared, &source) {
                    *outcome.lock().expect("outcome lock") = Some(result);
                }
                shared.ctx.request_repaint();
            })
        };
        let on_error = {
            let (shared, outcome) = (Arc::clone(shared), Arc::clone(outcome));
            Closure::<dyn FnMut(web_sys::ErrorEvent)>::new(move |event: web_sys::ErrorEvent| {
                // A panic in the worker, or a module that failed to load there.
                let why = format!("the build worker failed: {}", event.message());
                outcome.lock().expect("outcome lock").get_or_insert(Err(BuildError::Worker(why)));
                shared.ctx.request_repaint();
            })
        };
        worker.set_onmessage(Some(on_message.as_ref().unchecked_ref()));
        worker.set_onerror(Some(on_error.as_ref().unchecked_ref()));
        worker.post_message(request)?;
        Ok((worker, (on_message, on_error)))
    }

    /// Ends the worker, if there is one running.
    fn end(&self) {
        if let Some(w) = &self.worker {
            w.terminate();
        }
    }

    /// The result, once the worker has sent it (the worker is then ended).
    pub fn poll(&self) -> Option<Result<Built, BuildError>> {
        let result = self.outcome.lock().expect("outcome lock").take()?;
        self.end();
        Some(result)
    }

    /// Ends the worker; the next poll reports the cancel.
    pub fn cancel(&self) {
        self.end();
        *self.outcome.lock().expect("outcome lock") = Some(Err(svdag_core::Error::Cancelled.into()));
    }
}

impl Drop for WorkerBuild {
    fn drop(&mut self) {
        self.end();
    }
}

/// Handles one message from the worker: progress goes to `shared`; the result is returned.
fn receive(data: &JsValue, shared: &Shared, source: &Source) -> Option<Result<Built, BuildError>> {
    let field = |k: &str| Reflect::get(data, &k.into()).unwrap_or(JsValue::UNDEFINED);
    let number = |k: &str| field(k).as_f64().unwrap_or(0.0).max(0.0) as u64;
    match field("kind").as_string().as_deref() {
        Some("begin") => {
            // A stage this page does not know (a newer worker) still moves the bar.
            let stage = field("stage").as_string().and_then(|s| Stage::from_name(&s)).unwrap_or(Stage::Load);
            shared.begin(stage, number("total"));
            None
        }
        Some("advance") => {
            shared.advance(number("units"));
            None
        }
        Some("done") => {
            // For tests: the worker's part is over; what follows is the page's.
            crate::web::set_signal("svdag-progress", RECEIVE_SIGNAL);
            Some(decode_done(data).and_then(|parts| parts.into_built(source.clone())))
        }
        Some("error") => {
            Some(Err(BuildError::Worker(field("message").as_string().unwrap_or_else(|| "the build failed".into()))))
        }
        _ => Some(Err(BuildError::Worker("the build worker sent a message this page does not understand".into()))),
    }
}

/// The parts in a `done` message, checked.
fn decode_done(data: &JsValue) -> Result<BuiltParts, BuildError> {
    let bad = |what: &str| BuildError::Worker(format!("the build worker's result is damaged: {what}"));
    let field = |o: &JsValue, k: &str| Reflect::get(o, &k.into()).unwrap_or(JsValue::UNDEFINED);
    let stats = Stats::from_json(&field(data, "stats").as_string().ok_or_else(|| bad("no stats"))?)?;
    let depth = Depth::new(stats.depth)?;
    let words = |v: &JsValue| v.dyn_ref::<Uint32Array>().map(Uint32Array::to_vec);
    let structure = |k: &str, kind: StructureKind| -> Result<Result<WordBuffer, String>, BuildError> {
        let v = field(data, k);
        if let Some(why) = v.as_string() {
            return Ok(Err(why));
        }
        let w = words(&v).ok_or_else(|| bad(k))?;
        let buffer = WordBuffer::from_words(depth, kind, w).map_err(|e| bad(&format!("{k}: {e}")))?;
        Ok(Ok(buffer))
    };
    let dag = structure("dag", StructureKind::Dag)?.map_err(|_| bad("no DAG"))?;
    let svo = structure("svo", StructureKind::Svo)?;
    let tdag = structure("tdag", StructureKind::Tdag)?;
    let attribute = |k: &str| -> Result<Option<(u32, u64, Vec<u32>)>, BuildError> {
        let v = field(data, k);
        if v.is_null() || v.is_undefined() {
            return Ok(None);
        }
        let codec = field(&v, "codec").as_f64().ok_or_else(|| bad(k))? as u32;
        let voxels = field(&v, "voxels").as_f64().ok_or_else(|| bad(k))? as u64;
        Ok(Some((codec, voxels, words(&field(&v, "words")).ok_or_else(|| bad(k))?)))
    };
    let colours = |k: &str| -> Result<Option<EncodedColours>, BuildError> {
        attribute(k)?
            .map(|(codec, voxels, w)| {
                let codec = ColourCodec::from_id(codec).ok_or_else(|| bad("colour codec"))?;
                EncodedColours::from_words(codec, voxels, w).map_err(|e| bad(&format!("{k}: {e}")))
            })
            .transpose()
    };
    let normals = |k: &str| -> Result<Option<EncodedNormals>, BuildError> {
        attribute(k)?
            .map(|(codec, voxels, w)| {
                EncodedNormals::from_words(codec, voxels, w).map_err(|e| bad(&format!("{k}: {e}")))
            })
            .transpose()
    };
    let tdag_attributes = (colours("tdag_colours")?, normals("tdag_normals")?);
    let (colours, normals) = (colours("colours")?, normals("normals")?);
    let colour_note = field(data, "note").as_string();
    Ok(BuiltParts { stats, dag, svo, tdag, colours, normals, tdag_attributes, colour_note })
}

/// A JavaScript error's text.
fn describe(e: &JsValue) -> String {
    e.dyn_ref::<js_sys::Error>()
        .map(|e| String::from(e.message()))
        .or_else(|| e.as_string())
        .unwrap_or_else(|| format!("{e:?}"))
}
