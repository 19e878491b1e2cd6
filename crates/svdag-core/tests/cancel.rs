//! Cancellation: a cancel that arrives in the middle of any stage stops the build within 100 ms,
//! with `Error::Cancelled`.

use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};
use std::time::{Duration, Instant};
use svdag_core::{BuildOptions, BuildPath, Depth, Error, Mesh, Progress, Stage, build_mesh};

const BUNNY: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/fixtures/models/bunny.obj");

/// Cancels once `stage` has begun and its `cancelled` has been polled `after` times: so the
/// cancel arrives while the stage is under way, not before it.
struct CancelIn {
    stage: Stage,
    after: u32,
    active: AtomicBool,
    polls: AtomicU32,
    at: Mutex<Option<Instant>>,
}

impl CancelIn {
    fn new(stage: Stage, after: u32) -> Self {
        CancelIn { stage, after, active: AtomicBool::new(false), polls: AtomicU32::new(0), at: Mutex::new(None) }
    }
}

impl Progress for CancelIn {
    fn begin(&self, stage: Stage, _total: u64) {
        if stage == self.stage {
            self.active.store(true, Ordering::SeqCst);
        }
    }
    fn cancelled(&self) -> bool {
        if !self.active.load(Ordering::SeqCst) {
            return false;
        }
        if self.polls.fetch_add(1, Ordering::SeqCst) < self.after {
            return false;
        }
        self.at.lock().unwrap().get_or_insert_with(Instant::now);
        true
    }
}

#[test]
fn every_stage_stops_within_100_ms_of_cancel() {
    let mesh = Mesh::load(BUNNY).unwrap();
    let depth = Depth::new(10).unwrap();
    let cases = [
        (BuildPath::InMemory, Stage::Voxelize, 20),
        (BuildPath::InMemory, Stage::BuildSvo, 1),
        (BuildPath::InMemory, Stage::Reduce, 2),
        (BuildPath::InMemory, Stage::Encode, 2),
        (BuildPath::Streaming, Stage::Voxelize, 20),
    ];
    for (path, stage, after) in cases {
        let progress = CancelIn::new(stage, after);
        let options = BuildOptions { depth: Some(depth), path, force: true, ..Default::default() };
        let result = build_mesh("bunny", mesh.clone(), &options, &progress);
        let done = Instant::now();
        assert!(matches!(result, Err(Error::Cancelled)), "{path:?} {stage:?}: {:?}", result.map(|m| m.stats().voxels));
        let at = progress.at.lock().unwrap().expect("the cancel was seen");
        let latency = done - at;
        println!("{path:?} {stage:?}: stopped {:.2} ms after the cancel", latency.as_secs_f64() * 1e3);
        assert!(latency < Duration::from_millis(100), "{path:?} {stage:?} took {latency:?}");
        assert!(progress.polls.load(Ordering::SeqCst) > after, "{stage:?} was under way");
    }
}

/// The voxels' colours, computed after the voxelization as a stage of their own, stop as soon.
#[test]
fn the_attributes_stage_stops_within_100_ms_of_cancel() {
    const SPOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/models/spot.obj");
    let spot = Mesh::load(SPOT).unwrap();
    let frame = svdag_core::GridFrame::enclosing(&spot.bounds());
    let progress = CancelIn::new(Stage::Attributes, 20);
    let result = svdag_core::voxelize_coloured(&spot, &frame, Depth::new(10).unwrap(), &progress);
    let done = Instant::now();
    assert!(matches!(result, Err(Error::Cancelled)), "{:?}", result.map(|(v, _)| v.len()));
    let latency = done - progress.at.lock().unwrap().expect("the cancel was seen");
    println!("attributes: stopped {:.2} ms after the cancel", latency.as_secs_f64() * 1e3);
    assert!(latency < Duration::from_millis(100), "took {latency:?}");
    assert!(progress.polls.load(Ordering::SeqCst) > 20, "the stage was under way");
}
