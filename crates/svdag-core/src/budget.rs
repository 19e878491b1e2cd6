//! The memory budget: how many bytes a piece of work may take, and the one estimate of each kind
//! of work, so that a build that cannot fit stops before it starts instead of dying half way.
//!
//! - A **budget** is a byte count ([`MemoryBudget`]): by default [`HEADROOM`] of the memory the
//!   operating system reports as available (Linux, macOS and Windows alike), or what
//!   `SVDAG_MEMORY_BUDGET_MB` says, or unlimited.
//! - An **estimate** is an upper-leaning forecast of a step's peak bytes, made from what is known
//!   before the step runs: the mesh for a build ([`estimate`]), the statistics for an expansion,
//!   an SVO rebuild or a verification. All estimate arithmetic saturates, so a hostile header
//!   cannot wrap a size to zero.
//! - The **build plan** ([`plan_build`]): in memory or streaming, and whether it fits.
//!
//! Every memory decision of the library, the CLI and the viewer goes through this module.

use crate::error::BudgetedWork;
use crate::mesh::Mesh;
use crate::pipeline::BuildPath;
use crate::stats::Stats;
use crate::voxelize::GridFrame;
use crate::{Depth, Error, Result};

/// The share of the available memory a default budget allows: the rest is left to the operating
/// system, the other programs and the allocator's slack.
pub const HEADROOM: f64 = 0.9;

/// The environment variable that sets the budget in MB (it wins over the available memory).
pub const BUDGET_ENV: &str = "SVDAG_MEMORY_BUDGET_MB";

/// From this depth on, [`BuildPath::Auto`] streams whatever the estimate.
pub const STREAMING_DEPTH: u32 = 12;

/// A limit on what an input may make the library allocate. Each follows from the memory budget,
/// so `SVDAG_MEMORY_BUDGET_MB` raises all of them.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Limit {
    /// Bytes of one input file (a file is read whole, so it must fit the budget).
    InputFileBytes,
    /// Triangles of a mesh after instancing (each costs [`Limit::TRIANGLE_BYTES`] to voxelize).
    Triangles,
    /// Words of a structure a header announces (4 bytes each).
    HeaderWords,
    /// Pixels of an image (hits and colour: [`Limit::PIXEL_BYTES`] each).
    ImagePixels,
    /// Texels of a decoded texture (4 bytes each).
    TextureTexels,
}

impl Limit {
    /// Bytes a triangle takes from loading to binning: three positions and indices (48) and its
    /// binned copy (88).
    pub const TRIANGLE_BYTES: u64 = 136;
    /// Bytes a pixel of a frame takes: its hit (32 on the GPU, 24 on the CPU) and its colour (4).
    pub const PIXEL_BYTES: u64 = 36;

    /// The largest value `budget` allows.
    pub fn max(self, budget: &MemoryBudget) -> u64 {
        let b = budget.limit().unwrap_or(u64::MAX);
        match self {
            Limit::InputFileBytes => b,
            Limit::Triangles => b / Limit::TRIANGLE_BYTES,
            Limit::HeaderWords => b / 4,
            Limit::ImagePixels => b / Limit::PIXEL_BYTES,
            Limit::TextureTexels => b / 4,
        }
    }

    /// `Ok` when `value` is within the limit under `budget`, else [`Error::LimitExceeded`].
    pub fn check(self, value: u64, budget: &MemoryBudget) -> Result<()> {
        let max = self.max(budget);
        if value > max { Err(Error::LimitExceeded { limit: self, value, max }) } else { Ok(()) }
    }
}

impl std::fmt::Display for Limit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Limit::InputFileBytes => "input file bytes",
            Limit::Triangles => "triangles after instancing",
            Limit::HeaderWords => "words announced by a header",
            Limit::ImagePixels => "image pixels",
            Limit::TextureTexels => "texture texels",
        })
    }
}

/// How many bytes work may take.
///
/// ```
/// use svdag_core::{BuildOptions, Depth, Error, MemoryBudget, Mesh, NoProgress, build_mesh};
/// let mesh = Mesh::from_parts("t", vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 1.0]], vec![[0, 1, 2]])?;
/// let tiny = BuildOptions { depth: Some(Depth::new(8)?), budget: MemoryBudget::bytes(1000), ..Default::default() };
/// assert!(matches!(build_mesh("t", mesh, &tiny, &NoProgress), Err(Error::OverBudget { .. })));
/// # Ok::<(), svdag_core::Error>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MemoryBudget {
    bytes: Option<u64>,
}

impl MemoryBudget {
    /// No limit: every check passes.
    pub const UNLIMITED: MemoryBudget = MemoryBudget { bytes: None };

    /// A budget of `bytes`.
    pub fn bytes(bytes: u64) -> MemoryBudget {
        MemoryBudget { bytes: Some(bytes) }
    }

    /// `SVDAG_MEMORY_BUDGET_MB` when set, else [`HEADROOM`] of the available memory, else (when
    /// the system does not say) unlimited. A value that is not a whole number is passed over here;
    /// [`try_from_environment`](Self::try_from_environment) refuses it (the CLI checks it so at
    /// start).
    pub fn from_environment() -> MemoryBudget {
        Self::try_from_environment().unwrap_or_else(|_| Self::of_available_memory())
    }

    /// [`from_environment`](Self::from_environment), but [`ParseError::EnvNumber`](crate::ParseError::EnvNumber) when
    /// `SVDAG_MEMORY_BUDGET_MB` is set to something other than a whole number of megabytes.
    /// (Tested through the CLI, whose tests set the variable in a child process's environment.)
    pub fn try_from_environment() -> Result<MemoryBudget, crate::ParseError> {
        match std::env::var(BUDGET_ENV) {
            Ok(v) => match v.trim().parse::<u64>() {
                Ok(mb) => Ok(MemoryBudget::bytes(mb.saturating_mul(1 << 20))),
                Err(_) => Err(crate::ParseError::EnvNumber { name: BUDGET_ENV, found: v }),
            },
            Err(_) => Ok(Self::of_available_memory()),
        }
    }

    /// [`HEADROOM`] of the available memory, or unlimited when the system does not say.
    fn of_available_memory() -> MemoryBudget {
        match available_memory() {
            Some(a) => MemoryBudget::bytes((a as f64 * HEADROOM) as u64),
            None => MemoryBudget::UNLIMITED,
        }
    }

    /// The limit in bytes, `None` when unlimited.
    pub fn limit(&self) -> Option<u64> {
        self.bytes
    }

    /// Whether `needed` bytes fit.
    pub fn fits(&self, needed: u64) -> bool {
        self.bytes.is_none_or(|b| needed <= b)
    }

    /// `Ok` when `needed` bytes fit, else [`Error::OverBudget`] naming the work and its subject.
    pub fn check(&self, work: BudgetedWork, subject: &str, needed: u64) -> Result<()> {
        match self.bytes {
            Some(budget) if needed > budget => {
                Err(Error::OverBudget { work, subject: subject.to_owned(), needed_bytes: needed, budget_bytes: budget })
            }
            _ => Ok(()),
        }
    }
}

impl Default for MemoryBudget {
    /// [`MemoryBudget::from_environment`].
    fn default() -> Self {
        MemoryBudget::from_environment()
    }
}

/// Memory the operating system says is available, in bytes (`None` when it does not say).
#[cfg(target_arch = "wasm32")]
fn available_memory() -> Option<u64> {
    // A wasm32 page addresses at most 4 GiB, whatever the machine has; builds may plan on half.
    Some(2 << 30)
}

#[cfg(not(target_arch = "wasm32"))]
fn available_memory() -> Option<u64> {
    use sysinfo::{MemoryRefreshKind, RefreshKind, System};
    let kind = RefreshKind::nothing().with_memory(MemoryRefreshKind::nothing().with_ram());
    let system = System::new_with_specifics(kind).ok()?;
    Some(system.available_memory()).filter(|&b| b > 0)
}

/// A forecast of a build's size, made before it starts from the mesh alone.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimate {
    /// Voxels expected: surface area in voxel units times the conservative-voxelization factor,
    /// at least one a triangle, at most the grid's cells.
    pub voxels: u64,
    /// Peak bytes of the in-memory path (binned triangles, voxel codes, SVO, DAG).
    pub in_memory_bytes: u64,
    /// Peak bytes of the streaming path (binned triangles, DAG tables, one region).
    pub streaming_bytes: u64,
    /// Texels of the mesh's textures, whose table of equal-texel runs a coloured build makes (2
    /// bytes a texel).
    pub texture_texels: u64,
}

/// Bytes a voxel's colour takes while a build makes it: the raw colour (3), its encoded form (up
/// to 3), and on top the codec's working set (the palette, each block's colours). The lists of
/// each 4³ brick's triangles that the values are made from, held while the SVO is built and
/// reduced, are 4 bytes a brick and 4 a triangle listed: 0.6 bytes a voxel for Spot at 2048³
/// (0.72 M bricks, 0.91 M listed), 1.6 for the finer dragon (0.67 M, 3.7 M) — within the
/// estimate's 21 bytes a voxel for the geometry, of which the in-memory path holds about 6.
pub const COLOUR_BYTES_PER_VOXEL: u64 = 8;

/// Bytes a voxel's normal takes while a build makes it: the raw 16-bit code (2), its encoded form
/// (up to 2), and the codec's working set.
pub const NORMAL_BYTES_PER_VOXEL: u64 = 6;

/// Bytes a texel's entry takes in the table of equal-texel runs that a coloured voxelization
/// reads to colour a brick's voxels at once.
pub(crate) const TEXEL_RUN_BYTES: u64 = 2;

impl Estimate {
    /// The estimate of a build that also makes colours and/or normals: both paths hold them for
    /// every voxel until they are encoded (and colours the textures' runs).
    pub fn with_attributes(self, colours: bool, normals: bool) -> Estimate {
        let per_voxel = u64::from(colours) * COLOUR_BYTES_PER_VOXEL + u64::from(normals) * NORMAL_BYTES_PER_VOXEL;
        let runs = u64::from(colours) * self.texture_texels.saturating_mul(TEXEL_RUN_BYTES);
        let extra = self.voxels.saturating_mul(per_voxel).saturating_add(runs);
        Estimate {
            in_memory_bytes: self.in_memory_bytes.saturating_add(extra),
            streaming_bytes: self.streaming_bytes.saturating_add(extra),
            ..self
        }
    }
}

/// Voxels per unit of surface area (voxel units) that conservative voxelization sets: measured
/// 1.42–1.45 on the bundled meshes (bunny, spot) at 256³–1024³; a margin above that is used.
const VOXELS_PER_AREA: f64 = 1.6;

/// Bytes a triangle takes once binned: its corners in grid units (72) and one `(cell, triangle)`
/// pair (16) for each sub-cube it overlaps, most often one.
const BINNED_TRIANGLE_BYTES: f64 = 88.0;

/// Estimates the size of a build of `mesh` at `depth` with streaming regions of `region_bits`.
pub fn estimate(mesh: &Mesh, frame: &GridFrame, depth: Depth, region_bits: u32) -> Estimate {
    let scale = depth.grid() as f64 / frame.side;
    let area: f64 = mesh
        .triangles
        .iter()
        .map(|t| {
            let p = t.map(|i| mesh.positions[i as usize].map(f64::from));
            let a = [p[1][0] - p[0][0], p[1][1] - p[0][1], p[1][2] - p[0][2]];
            let b = [p[2][0] - p[0][0], p[2][1] - p[0][1], p[2][2] - p[0][2]];
            let c = [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
            0.5 * (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt()
        })
        .sum::<f64>()
        * scale
        * scale;
    // Small triangles still set at least one voxel each; overlapping ones (copies, layers) set
    // each cell once, so no grid holds more voxels than cells.
    let voxels = (area * VOXELS_PER_AREA).max(mesh.triangles.len() as f64).min(depth.cell_count() as f64);
    let triangles = mesh.triangles.len() as f64 * BINNED_TRIANGLE_BYTES;
    // In memory: codes twice while concatenating (16 B), bricks and interior levels (~3 B),
    // DAG tables (~2 B) per voxel.
    let in_memory = voxels * 21.0 + triangles;
    // Streaming: the DAG (a few % of the voxels' nodes, ~60 B each in its tables) plus one
    // region's codes twice; a region holds at most a share of the surface.
    let regions_per_axis = (depth.grid() >> region_bits.min(depth.get())).max(1) as f64;
    let region_voxels = (voxels / regions_per_axis.powi(2)).min(voxels) * 2.0;
    let streaming = voxels * 1.5 + region_voxels * 16.0 + triangles;
    let texture_texels = mesh.appearance.as_ref().map_or(0, |a| a.textures.iter().map(|t| t.texels.len() as u64).sum());
    Estimate {
        voxels: voxels as u64,
        in_memory_bytes: in_memory as u64,
        streaming_bytes: streaming as u64,
        texture_texels,
    }
}

/// Which path a build takes and what it is expected to need.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BuildPlan {
    /// Whether it streams.
    pub streaming: bool,
    /// The estimate it was planned from.
    pub estimate: Estimate,
}

impl BuildPlan {
    /// Peak bytes of the chosen path.
    pub fn needed_bytes(&self) -> u64 {
        if self.streaming { self.estimate.streaming_bytes } else { self.estimate.in_memory_bytes }
    }
}

/// Plans a mesh build: [`BuildPath::Auto`] streams from [`STREAMING_DEPTH`] on or when the
/// in-memory estimate exceeds the budget. Unless `force`, a plan whose path does not fit the budget
/// is [`Error::OverBudget`].
pub fn plan_build(
    subject: &str,
    estimate: Estimate,
    depth: Depth,
    path: BuildPath,
    budget: &MemoryBudget,
    force: bool,
) -> Result<BuildPlan> {
    let streaming = match path {
        BuildPath::InMemory => false,
        BuildPath::Streaming => true,
        BuildPath::Auto => depth.get() >= STREAMING_DEPTH || !budget.fits(estimate.in_memory_bytes),
    };
    let plan = BuildPlan { streaming, estimate };
    if !force {
        let work = if streaming { BudgetedWork::StreamingBuild } else { BudgetedWork::InMemoryBuild };
        budget.check(work, &format!("{subject} at {}³", depth.grid()), plan.needed_bytes())?;
    }
    Ok(plan)
}

/// Bytes of the voxel list of `voxels` voxels (8 a voxel).
pub fn expansion_bytes(voxels: u64) -> u64 {
    voxels.saturating_mul(8)
}

/// Bytes of rebuilding an SVO from a DAG: the expanded voxel list, the SVO's levels and its words.
pub fn svo_rebuild_bytes(stats: &Stats) -> u64 {
    expansion_bytes(stats.voxels).saturating_add(stats.svo.bytes.saturating_mul(2))
}

/// Bytes of verifying a structure: the voxel list, its SVO (levels and words), a second expansion
/// to compare with, and the DAG of the other reducer.
pub fn verification_bytes(stats: &Stats) -> u64 {
    expansion_bytes(stats.voxels)
        .saturating_mul(2)
        .saturating_add(stats.svo.bytes.saturating_mul(3))
        .saturating_add(stats.dag.bytes.saturating_mul(2))
}

/// Bytes the TDAG takes beside its DAG of `dag_nodes` nodes while it is merged and encoded: its
/// merge tables, its nodes and its words. Measured (peak resident memory over the DAG's,
/// 2026-12-18): 77–90 bytes a DAG node for the bunny and the dragon at 2048³–8192³ (61–123 before
/// the merge's partitioned hash).
pub fn tdag_bytes(dag_nodes: u64) -> u64 {
    dag_nodes.saturating_mul(128)
}

/// Bytes of writing an `.octree` triple: the voxel list and every level's prefixes and masks.
pub fn octree_export_bytes(voxels: u64) -> u64 {
    voxels.saturating_mul(40)
}

/// Asks the kernel to back the whole 2 MiB pages of `buffer`, before it is first written, with
/// transparent huge pages (Linux, where they are enabled for buffers that ask: one fault and one
/// clearing a 2 MiB page instead of 512): for the large buffers that a build allocates fresh and
/// writes once. Elsewhere, or where the kernel refuses, nothing changes: the advice is only about
/// how the memory is backed, never what it holds.
#[allow(unsafe_code)]
pub(crate) fn advise_huge_pages<T>(buffer: &mut [T]) {
    #[cfg(target_os = "linux")]
    {
        const HUGE_PAGE: usize = 2 << 20;
        let start = buffer.as_mut_ptr() as usize;
        let end = start + std::mem::size_of_val(buffer);
        let (first, last) = (start.next_multiple_of(HUGE_PAGE), end / HUGE_PAGE * HUGE_PAGE);
        if last > first {
            // SAFETY: `first..last` lies inside `buffer`, a live allocation that this borrow
            // holds; MADV_HUGEPAGE changes how the kernel backs those pages, not their contents
            // or their mapping (rustix's `madvise` is unsafe for advice such as MADV_DONTNEED,
            // which discards contents; this one does not).
            let advised = unsafe {
                rustix::mm::madvise(first as *mut std::ffi::c_void, last - first, rustix::mm::Advice::LinuxHugepage)
            };
            // A kernel without transparent huge pages refuses (EINVAL): the buffer stays as it is.
            let _ = advised;
        }
    }
    #[cfg(not(target_os = "linux"))]
    let _ = buffer;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn checks_and_plans() {
        let small = MemoryBudget::bytes(1000);
        assert!(small.fits(1000) && !small.fits(1001));
        assert!(matches!(
            small.check(BudgetedWork::Expansion, "x", 2000),
            Err(Error::OverBudget { needed_bytes: 2000, budget_bytes: 1000, .. })
        ));
        assert!(MemoryBudget::UNLIMITED.check(BudgetedWork::Expansion, "x", u64::MAX).is_ok());
        let e = Estimate { voxels: 10, in_memory_bytes: 5000, streaming_bytes: 500, texture_texels: 0 };
        let d = Depth::new(8).unwrap();
        let plan = plan_build("m", e, d, BuildPath::Auto, &small, false).unwrap();
        assert!(plan.streaming, "too big in memory: streams");
        assert!(plan_build("m", e, d, BuildPath::InMemory, &small, false).is_err());
        assert!(!plan_build("m", e, d, BuildPath::InMemory, &small, true).unwrap().streaming);
        assert!(
            plan_build("m", e, Depth::new(12).unwrap(), BuildPath::Auto, &MemoryBudget::UNLIMITED, false)
                .unwrap()
                .streaming
        );
        assert_eq!(expansion_bytes(u64::MAX / 2), u64::MAX, "saturates");
    }
}
