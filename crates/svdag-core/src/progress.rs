//! Progress reporting and cancellation for long work.
//!
//! The library knows nothing of terminals or windows: long operations take a `&dyn Progress`,
//! announce each [`Stage`] with the amount of work in it, report steps as they finish (from any
//! thread) and poll [`Progress::cancelled`], returning [`Error::Cancelled`](crate::Error::Cancelled)
//! when it is true. The CLI draws bars from it; the viewer draws its own.

/// A named step of the pipeline.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Stage {
    /// Reading and parsing the input.
    Load,
    /// Turning triangles into voxels (units: sub-cubes).
    Voxelize,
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
    pub const ALL: [Stage; 6] =
        [Stage::Load, Stage::Voxelize, Stage::BuildSvo, Stage::Reduce, Stage::Encode, Stage::Write];

    /// The stage called `name` (as [`name`](Self::name) spells it), `None` for no stage.
    pub fn from_name(name: &str) -> Option<Stage> {
        Stage::ALL.into_iter().find(|s| s.name() == name)
    }

    /// A short lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            Stage::Load => "load",
            Stage::Voxelize => "voxelize",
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

#[cfg(test)]
mod tests {
    use super::Stage;

    #[test]
    fn every_stage_is_found_by_its_name() {
        for stage in Stage::ALL {
            assert_eq!(Stage::from_name(stage.name()), Some(stage));
        }
        assert_eq!(Stage::from_name("sort"), None);
    }
}
