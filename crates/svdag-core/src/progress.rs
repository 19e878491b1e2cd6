//! Progress reporting and cancellation for long work.
//!
//! The library knows nothing of terminals or windows: long operations take a `&dyn Progress`,
//! announce each [`Stage`] with the amount of work in it, report steps as they finish (from any
//! thread) and poll [`Progress::cancelled`], returning [`Error::Cancelled`](crate::Error::Cancelled)
//! when it is true. The CLI draws bars from it; the viewer draws its own. One stage is under way
//! at a time as a [`Progress`] sees it: work that runs beside others (the voxels' attributes,
//! computed while the SVO is built) is shown when the others are done and it is not.

use std::sync::atomic::{AtomicU64, Ordering};

/// A named step of the pipeline.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Stage {
    /// Reading and parsing the input.
    Load,
    /// Turning triangles into voxels (units: sub-cubes; on the streaming path, which computes
    /// the attributes as it goes, two a sub-cube where they are asked for).
    Voxelize,
    /// The voxels' colours and normals, and the colours' encoding (units: sub-cubes). In a build
    /// in memory it runs beside [`BuildSvo`](Stage::BuildSvo), [`Reduce`](Stage::Reduce) and
    /// [`Encode`](Stage::Encode), and begins, with the sub-cubes done so far, only if it outlasts
    /// them; on the streaming path (whose voxelization computes the values) and for colours read
    /// from a file or merged from parts it is the encoding alone, of unknown length.
    Attributes,
    /// Building the SVO.
    BuildSvo,
    /// Reducing the SVO to the DAG.
    Reduce,
    /// Writing the word buffer.
    Encode,
    /// Writing an output file.
    Write,
}

impl Stage {
    /// Every stage, in pipeline order.
    pub const ALL: [Stage; 7] =
        [Stage::Load, Stage::Voxelize, Stage::Attributes, Stage::BuildSvo, Stage::Reduce, Stage::Encode, Stage::Write];

    /// The stage called `name` (as [`name`](Self::name) spells it), `None` for no stage.
    pub fn from_name(name: &str) -> Option<Stage> {
        Stage::ALL.into_iter().find(|s| s.name() == name)
    }

    /// A short lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            Stage::Load => "load",
            Stage::Voxelize => "voxelize",
            Stage::Attributes => "attributes",
            Stage::BuildSvo => "build_svo",
            Stage::Reduce => "reduce",
            Stage::Encode => "encode",
            Stage::Write => "write",
        }
    }
}

/// Receives progress from long operations; every method has a do-nothing default.
pub trait Progress: Sync {
    /// A stage starts with `total` units of work (0 when unknown).
    fn begin(&self, _stage: Stage, _total: u64) {}
    /// `units` more units are done (called from worker threads).
    fn advance(&self, _units: u64) {}
    /// The stage is done.
    fn finish(&self, _stage: Stage) {}
    /// Whether the caller wants the work to stop.
    fn cancelled(&self) -> bool {
        false
    }
}

/// Ignores all progress and never cancels.
#[derive(Clone, Copy, Debug, Default)]
pub struct NoProgress;

impl Progress for NoProgress {}

/// A stage that runs beside others (the background) under one [`Progress`], which shows one
/// stage at a time: the background's steps are counted, not passed on, while the foreground's
/// stages are shown; [`BackgroundStage::show`], called when the foreground is done (or, on one
/// thread, before the background starts), begins the stage with the steps done so far, and the
/// steps after are passed on as they come; the stage finishes when both sides are done. Each step
/// reaches the progress once, and the stage finishes once: the count and the two marks (shown,
/// done) are one atomic word, so a step is either in the count `show` passes on or sees the mark
/// and passes itself on, and of `show` and [`BackgroundStage::done`] the later finishes the stage.
pub(crate) struct BackgroundStage<'a> {
    progress: &'a dyn Progress,
    stage: Stage,
    total: u64,
    /// The steps done; [`SHOWN`](Self::SHOWN) and [`DONE`](Self::DONE) in the top bits.
    state: AtomicU64,
}

impl<'a> BackgroundStage<'a> {
    const SHOWN: u64 = 1 << 63;
    const DONE: u64 = 1 << 62;
    const STEPS: u64 = Self::DONE - 1;

    /// The background stage `stage` of `total` steps, reported to `progress` once shown.
    pub(crate) fn new(progress: &'a dyn Progress, stage: Stage, total: u64) -> Self {
        BackgroundStage { progress, stage, total, state: AtomicU64::new(0) }
    }

    /// The background's work is over (called by the background, after its last step): the
    /// stage finishes if it is shown.
    pub(crate) fn done(&self) {
        if self.state.fetch_or(Self::DONE, Ordering::SeqCst) & Self::SHOWN != 0 {
            self.progress.finish(self.stage);
        }
    }

    /// The foreground is done (or has not started): unless the background is done too, or has
    /// no steps at all (no work asked of it), its stage begins with the steps done so far.
    pub(crate) fn show(&self) {
        if self.total == 0 || self.state.load(Ordering::SeqCst) & Self::DONE != 0 {
            return;
        }
        self.progress.begin(self.stage, self.total);
        let before = self.state.fetch_or(Self::SHOWN, Ordering::SeqCst);
        if before & Self::STEPS > 0 {
            self.progress.advance(before & Self::STEPS);
        }
        // Done between the test above and the mark: `done` saw no mark, so the stage ends here.
        if before & Self::DONE != 0 {
            self.progress.finish(self.stage);
        }
    }
}

/// The progress the background reports to: its steps, counted or passed on, and the foreground's
/// cancellation. Stages it begins or finishes itself are not passed on.
impl Progress for BackgroundStage<'_> {
    fn advance(&self, units: u64) {
        if self.state.fetch_add(units, Ordering::SeqCst) & Self::SHOWN != 0 {
            self.progress.advance(units);
        }
    }
    fn cancelled(&self) -> bool {
        self.progress.cancelled()
    }
}

#[cfg(test)]
mod tests {
    use super::{BackgroundStage, Progress, Stage};
    use std::sync::Mutex;

    /// Records what it is told: `(stage begun, total)`, then each advance, then `finish`.
    #[derive(Default)]
    struct Recorder(Mutex<Vec<(&'static str, u64)>>);

    impl Progress for Recorder {
        fn begin(&self, stage: Stage, total: u64) {
            self.0.lock().unwrap().push((stage.name(), total));
        }
        fn advance(&self, units: u64) {
            self.0.lock().unwrap().push(("advance", units));
        }
        fn finish(&self, stage: Stage) {
            self.0.lock().unwrap().push(("finish", stage as u64));
        }
    }

    #[test]
    fn a_background_stage_is_shown_only_when_it_outlasts_the_foreground() {
        let finish = ("finish", Stage::Attributes as u64);
        // Done first: nothing reaches the progress.
        let recorder = Recorder::default();
        let background = BackgroundStage::new(&recorder, Stage::Attributes, 10);
        background.advance(10);
        background.done();
        background.show();
        assert!(recorder.0.lock().unwrap().is_empty());
        // Still under way: begun with its total and the steps so far, then the rest as they come.
        let recorder = Recorder::default();
        let background = BackgroundStage::new(&recorder, Stage::Attributes, 10);
        background.advance(3);
        background.advance(4);
        background.begin(Stage::Voxelize, 99); // not passed on
        background.show();
        background.advance(3);
        background.done();
        assert_eq!(*recorder.0.lock().unwrap(), [("attributes", 10), ("advance", 7), ("advance", 3), finish]);
        // Shown before it starts (one thread): every step passed on as it comes.
        let recorder = Recorder::default();
        let background = BackgroundStage::new(&recorder, Stage::Attributes, 2);
        background.show();
        background.advance(1);
        background.advance(1);
        background.done();
        background.show(); // the foreground, after: nothing more
        assert_eq!(*recorder.0.lock().unwrap(), [("attributes", 2), ("advance", 1), ("advance", 1), finish]);
        // No work asked of it: never shown.
        let recorder = Recorder::default();
        let background = BackgroundStage::new(&recorder, Stage::Attributes, 0);
        background.show();
        background.done();
        assert!(recorder.0.lock().unwrap().is_empty());
    }

    #[test]
    fn every_background_step_is_passed_on_once_and_the_stage_finishes_once() {
        use std::sync::atomic::{AtomicU32, Ordering};
        let mut shown = 0;
        for round in 0..200 {
            let recorder = Recorder::default();
            let background = BackgroundStage::new(&recorder, Stage::Attributes, 4000);
            let running = AtomicU32::new(4);
            std::thread::scope(|s| {
                for _ in 0..4 {
                    s.spawn(|| {
                        (0..1000).for_each(|_| background.advance(1));
                        // The last worker's end is the background's.
                        if running.fetch_sub(1, Ordering::SeqCst) == 1 {
                            background.done();
                        }
                    });
                }
                // Shown at some point while the steps come, or after they are all done.
                (0..round % 7).for_each(|_| std::thread::yield_now());
                background.show();
            });
            let events = recorder.0.lock().unwrap();
            if events.is_empty() {
                continue; // done before it was shown
            }
            shown += 1;
            let passed: u64 = events.iter().filter(|e| e.0 == "advance").map(|e| e.1).sum();
            assert_eq!(passed, 4000, "round {round}");
            assert_eq!(events[0], ("attributes", 4000), "round {round}");
            assert_eq!(events.iter().filter(|e| e.0 == "finish").count(), 1, "round {round}");
            assert_eq!(events.last().unwrap().0, "finish", "round {round}");
        }
        assert!(shown > 0, "never shown in 200 rounds");
    }

    #[test]
    fn every_stage_is_found_by_its_name() {
        for stage in Stage::ALL {
            assert_eq!(Stage::from_name(stage.name()), Some(stage));
        }
        assert_eq!(Stage::from_name("sort"), None);
    }
}
