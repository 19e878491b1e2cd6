//! Verification: that a model's structures are valid, lossless, minimal and canonical — what
//! `svdag verify` runs, as a library call returning a report.
//!
//! - **valid**: each word buffer keeps the brick encoding (every pointer inside, levels tiling the
//!   buffer), the SVO with one parent a node;
//! - **lossless**: the SVO and the DAG expand to the voxel set;
//! - **minimal**: no level of the DAG holds two identical nodes, and the other reducer finds the
//!   same DAG, word for word;
//! - **canonical**: decoding and re-encoding the DAG gives the same words, and an `.svdag` file's
//!   body is the canonical encoding of what it holds, with a header that counts its voxels.

use crate::budget::{self, MemoryBudget};
use crate::error::BudgetedWork;
use crate::{Model, Reducer, Result, StructureKind, SvdagFile, WordBuffer};

/// What one check looked at.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum CheckKind {
    /// The SVO's words keep the encoding, every node with one parent.
    SvoValid,
    /// The DAG's words keep the encoding, no two nodes of a level equal.
    DagMinimal,
    /// The SVO expands to the voxel set.
    SvoLossless,
    /// The DAG expands to the voxel set.
    DagLossless,
    /// The transform-aware DAG made from the DAG expands to the voxel set.
    TdagLossless,
    /// The sort and hash reducers give the same words.
    ReducersAgree,
    /// Decoding and re-encoding the DAG gives the same words.
    DagCanonical,
    /// An `.svdag` file's body is canonical and its header counts its voxels.
    FileCanonical,
}

impl CheckKind {
    /// A sentence saying what passing means.
    pub fn describe(self) -> &'static str {
        match self {
            CheckKind::SvoValid => "SVO encoding valid (every node one parent)",
            CheckKind::DagMinimal => "DAG encoding valid and minimal (no two equal nodes in a level)",
            CheckKind::SvoLossless => "expand(SVO) == voxel set",
            CheckKind::DagLossless => "expand(DAG) == voxel set",
            CheckKind::TdagLossless => "expand(TDAG) == voxel set",
            CheckKind::ReducersAgree => "sort reducer == hash reducer, word for word",
            CheckKind::DagCanonical => "decode(DAG) re-encodes to the same words",
            CheckKind::FileCanonical => "file header and body canonical (voxel count, layout)",
        }
    }
}

/// The outcome of one check.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Check {
    /// What was checked.
    pub kind: CheckKind,
    /// Whether it held.
    pub passed: bool,
    /// Figures or the reason it failed.
    pub detail: String,
}

/// What [`verify`] found.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct VerifyReport {
    /// Voxels of the voxel set.
    pub voxels: u64,
    /// The voxel count in the `.svdag` header, when a file was checked.
    pub header_voxels: Option<u64>,
    /// Words of the SVO.
    pub svo_words: u64,
    /// Words of the DAG.
    pub dag_words: u64,
    /// Every check, in the order run.
    pub checks: Vec<Check>,
}

impl VerifyReport {
    fn all(&self, kinds: &[CheckKind]) -> bool {
        self.checks.iter().filter(|c| kinds.contains(&c.kind)).all(|c| c.passed)
    }

    /// Whether both structures hold exactly the voxel set.
    pub fn lossless(&self) -> bool {
        self.all(&[CheckKind::SvoLossless, CheckKind::DagLossless, CheckKind::TdagLossless])
    }

    /// Whether the DAG is the minimal one.
    pub fn minimal(&self) -> bool {
        self.all(&[CheckKind::DagMinimal, CheckKind::ReducersAgree])
    }

    /// Whether the encodings (and the file, if any) are canonical.
    pub fn canonical(&self) -> bool {
        self.all(&[CheckKind::SvoValid, CheckKind::DagCanonical, CheckKind::FileCanonical])
    }

    /// Whether every check passed.
    pub fn passed(&self) -> bool {
        self.checks.iter().all(|c| c.passed)
    }
}

/// Verifies `model` (and `file`, the `.svdag` file it was loaded from, if any) within `budget`.
/// A check that fails is reported, not returned as an error; errors are for what stops the checks
/// from running (the budget, an I/O error).
///
/// ```
/// use svdag_core::{BuildOptions, Depth, MemoryBudget, Mesh, NoProgress, build_mesh, verify};
/// let mesh = Mesh::from_parts("tri", vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 1.0]], vec![[0, 1, 2]])?;
/// let model = build_mesh("tri", mesh, &BuildOptions { depth: Some(Depth::new(6)?), ..Default::default() }, &NoProgress)?;
/// let report = verify(&model, None, &MemoryBudget::UNLIMITED)?;
/// assert!(report.passed() && report.lossless() && report.minimal() && report.canonical());
/// # Ok::<(), svdag_core::Error>(())
/// ```
pub fn verify(model: &Model, file: Option<&SvdagFile>, budget: &MemoryBudget) -> Result<VerifyReport> {
    let stats = model.stats();
    budget.check(BudgetedWork::Verification, model.name(), budget::verification_bytes(stats))?;
    let voxels = model.voxel_set(&MemoryBudget::UNLIMITED)?;
    let svo = model.svo(&MemoryBudget::UNLIMITED)?;
    let dag = model.dag();
    let mut checks = Vec::new();
    let mut check = |kind, passed: bool, detail: String| checks.push(Check { kind, passed, detail });
    let svo_buf = WordBuffer::from_svo(&svo)?;
    match svo_buf.validate() {
        Ok(_) => check(CheckKind::SvoValid, true, format!("{} words", svo_buf.words().len())),
        Err(e) => check(CheckKind::SvoValid, false, e.to_string()),
    }
    match dag.validate() {
        Ok(_) => check(CheckKind::DagMinimal, true, format!("{} words", dag.words().len())),
        Err(e) => check(CheckKind::DagMinimal, false, e.to_string()),
    }
    let same = |buffer: &WordBuffer| buffer.voxels().eq(voxels.codes().iter().copied());
    check(CheckKind::SvoLossless, same(&svo_buf), format!("{} voxels", voxels.len()));
    check(CheckKind::DagLossless, same(dag), format!("{} voxels", voxels.len()));
    match model.tdag_buffer() {
        Ok(tdag) => check(CheckKind::TdagLossless, same(tdag), format!("{} words", tdag.words().len())),
        Err(e) => check(CheckKind::TdagLossless, false, e.to_string()),
    }
    let words_of = |reducer| WordBuffer::from_dag(&svo.reduce(reducer));
    let (hash, sort) = (words_of(Reducer::Hash)?, words_of(Reducer::Sort)?);
    check(
        CheckKind::ReducersAgree,
        hash == sort && hash == *dag,
        if hash == sort { "same words".into() } else { "the reducers differ".into() },
    );
    let re_encoded = WordBuffer::from_dag(&dag.decode_dag()?)?;
    check(CheckKind::DagCanonical, re_encoded == *dag, String::new());
    let mut header_voxels = None;
    if let Some(file) = file {
        header_voxels = Some(file.voxels());
        let canonical = match file.buffer().kind() {
            StructureKind::Dag => file.buffer() == dag,
            StructureKind::Svo => *file.buffer() == svo_buf,
            StructureKind::Tdag => model.tdag_buffer().is_ok_and(|t| t == file.buffer()),
        };
        let counted = file.voxels() == voxels.len() as u64;
        let detail = match (canonical, counted) {
            (true, true) => format!("{} voxels in the header", file.voxels()),
            (false, _) => format!("the file's {} is valid but not in canonical form", file.buffer().kind()),
            (true, false) => format!("the header says {} voxels, the body holds {}", file.voxels(), voxels.len()),
        };
        check(CheckKind::FileCanonical, canonical && counted, detail);
    }
    Ok(VerifyReport {
        voxels: voxels.len() as u64,
        header_voxels,
        svo_words: svo_buf.words().len() as u64,
        dag_words: dag.words().len() as u64,
        checks,
    })
}
