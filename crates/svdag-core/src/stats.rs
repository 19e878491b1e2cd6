//! Statistics of an SVO, its minimal DAG and its transform-aware DAG, per level, in the JSON shape
//! of `docs/formats.md`.
//!
//! Node counts are reported per level down to the voxel level, the convention of
//! ooc_svo_builder and the original SVDAG tool: SVO level `D` counts voxels, DAG level `D − 1`
//! counts distinct 2³ voxel masks and DAG level `D` is 1 (the single voxel leaf) when any voxel
//! exists. Bytes are those of the brick encoding (`4 ×` words). All SVO figures are derived from
//! the DAG alone, through the multiplicity of each DAG node, so they cost nothing to compute even
//! for DAGs whose SVO would not fit in memory.

use crate::tree::NodeLevels;
use serde::{Deserialize, Serialize};

/// Node counts at one level.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct LevelStats {
    /// The level (root = 0).
    pub level: u32,
    /// Nodes of the SVO at this level.
    pub svo_nodes: u64,
    /// Nodes of the minimal DAG at this level.
    pub dag_nodes: u64,
    /// Nodes of the transform-aware DAG at this level.
    pub tdag_nodes: u64,
}

/// Totals of one structure.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct StructureStats {
    /// Sum of the per-level node counts (voxel level included).
    pub nodes: u64,
    /// Bytes of the brick encoding.
    pub bytes: u64,
}

/// Wall time of each pipeline step, in milliseconds (0 for a step the input did not need).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Timings {
    /// Reading and parsing the input.
    pub load: f64,
    /// Voxelization (on the streaming path: the whole region loop, reduction included). A mesh
    /// built in memory with colours or normals finds here which triangles touch each brick; its
    /// voxels' values are in `colours`.
    pub voxelize: f64,
    /// SVO build.
    pub build_svo: f64,
    /// DAG reduction (on the streaming path: the table look-ups, which overlap `voxelize`).
    pub reduce: f64,
    /// Encoding the word buffers.
    pub encode: f64,
    /// Merging the DAG under the cube's symmetries (the TDAG).
    pub tdag: f64,
    /// Encoding the voxel colours; 0 without colours. A mesh built in memory computes its voxels'
    /// colours and normals from the bricks' triangles, and encodes the colours, while it builds,
    /// reduces and encodes the DAG, so this holds those too and overlaps `build_svo`, `reduce`
    /// and `encode` (on the streaming path the values are in `voxelize`).
    pub colours: f64,
}

/// What a build's voxel colours take (issue 11).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ColourStats {
    /// The codec: `rgb8`, `palette` or `block_palette`.
    pub codec: &'static str,
    /// Bytes of the encoded colours.
    pub bytes: u64,
    /// Bits a voxel.
    pub bits_per_voxel: f64,
    /// PSNR against the lossless colours, in dB, for lossy colours; `None` (JSON `null`) for
    /// lossless ones (and for lossy ones equal to them, whose PSNR is infinite).
    pub psnr_db: Option<f64>,
    /// Bytes of the DAG's voxel counts, with which the tracer finds a hit's colour
    /// ([`AttributeBuffer::count_bytes`](crate::AttributeBuffer::count_bytes)); `None` (JSON `null`)
    /// when the tracer cannot address the colours.
    pub dag_count_bytes: Option<u64>,
}

impl ColourStats {
    /// The figures of encoded colours of `dag`'s voxels.
    pub fn of(colours: &crate::EncodedColours, dag: &crate::WordBuffer) -> ColourStats {
        Self::counted(colours, crate::attribute_buffer::count_words_of(dag))
    }

    /// [`ColourStats::of`] with the DAG's count words known ([`count_words_of`] of its words).
    ///
    /// [`count_words_of`]: crate::attribute_buffer::count_words_of
    pub(crate) fn counted(colours: &crate::EncodedColours, dag_count_words: Option<u64>) -> ColourStats {
        ColourStats {
            codec: colours.codec.name(),
            bytes: colours.bytes(),
            bits_per_voxel: colours.bits_per_voxel(),
            psnr_db: None,
            dag_count_bytes: crate::attribute_buffer::count_bytes_with(dag_count_words, colours),
        }
    }
}

/// What a build's voxel normals take (issue 11).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct NormalStats {
    /// The codec that stores the 16-bit octahedral codes: `raw16`, `rgb8`, `palette` or
    /// `block_palette`.
    pub codec: &'static str,
    /// Bytes of the encoded normals.
    pub bytes: u64,
    /// Bits a voxel.
    pub bits_per_voxel: f64,
}

impl NormalStats {
    /// The figures of encoded normals.
    pub fn of(normals: &crate::EncodedNormals) -> NormalStats {
        NormalStats { codec: normals.codec_name(), bytes: normals.bytes(), bits_per_voxel: normals.bits_per_voxel() }
    }
}

/// Where a build's grid lies in the world (issue 12).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct FrameStats {
    /// World position of the grid's minimum corner.
    pub origin: [f64; 3],
    /// World length of the grid cube's side.
    pub side: f64,
    /// World edge of one voxel (`side / 2^D`).
    pub voxel_size: f64,
}

impl FrameStats {
    /// The figures of `frame` at `depth`.
    pub fn of(frame: &crate::GridFrame, depth: crate::Depth) -> FrameStats {
        FrameStats { origin: frame.origin, side: frame.side, voxel_size: frame.voxel_size(depth) }
    }
}

/// Per-level and total figures of a voxel set's SVO and minimal DAG.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Stats {
    /// The input file as given.
    pub input: String,
    /// Depth `D`.
    pub depth: u32,
    /// Grid side `2^D`.
    pub grid: u64,
    /// Number of voxels.
    pub voxels: u64,
    /// Levels `0..=D`.
    pub levels: Vec<LevelStats>,
    /// SVO totals.
    pub svo: StructureStats,
    /// DAG totals.
    pub dag: StructureStats,
    /// Transform-aware DAG totals.
    pub tdag: StructureStats,
    /// DAG bytes over SVO bytes.
    pub dag_to_svo_bytes: f64,
    /// DAG bits per voxel.
    pub dag_bits_per_voxel: f64,
    /// The voxel colours, when the build made them; JSON `null` otherwise.
    pub colours: Option<ColourStats>,
    /// The voxel normals, when the build made them; JSON `null` otherwise.
    pub normals: Option<NormalStats>,
    /// Where the grid lies in the world (the unit cube for inputs without a placement).
    pub frame: FrameStats,
    /// Step timings.
    pub timings_ms: Timings,
}

impl Stats {
    /// The figures of a minimal DAG (as built by [`Svo::reduce`](crate::Svo::reduce)); the SVO
    /// and TDAG figures follow from it.
    pub fn of_dag(input: impl Into<String>, dag: &crate::Dag, timings: Timings) -> Stats {
        let mut timings = timings;
        let start = web_time::Instant::now();
        let tdag = crate::Tdag::from_dag(dag);
        timings.tdag = start.elapsed().as_secs_f64() * 1e3;
        let mut s = Self::without_tdag(input.into(), dag, timings);
        s.add_tdag(&tdag, tdag.bytes());
        s
    }

    /// The figures of a minimal DAG, with zero for the TDAG's (which [`Stats::add_tdag`] fills
    /// in).
    pub(crate) fn without_tdag(input: String, dag: &crate::Dag, timings: Timings) -> Stats {
        Self::of_levels(input, dag.levels(), timings)
    }

    /// Fills in the figures of `tdag`, made from the DAG these are of, whose word buffer takes
    /// `tdag_bytes`.
    pub(crate) fn add_tdag(&mut self, tdag: &crate::Tdag, tdag_bytes: u64) {
        let counts = tdag.level_counts();
        for (l, c) in self.levels.iter_mut().zip(&counts) {
            l.tdag_nodes = *c;
        }
        let d = self.depth as usize;
        self.levels[d - 1].tdag_nodes = tdag.distinct_octants();
        self.levels[d].tdag_nodes = self.levels[d].dag_nodes;
        self.tdag = StructureStats { nodes: self.levels.iter().map(|l| l.tdag_nodes).sum(), bytes: tdag_bytes };
    }

    fn of_levels(input: String, dag: &NodeLevels, timings: Timings) -> Stats {
        let depth = dag.depth();
        let d = depth.get();
        let bl = depth.brick_level();
        let mult = dag.multiplicities();
        let mut levels = Vec::with_capacity(d as usize + 1);
        for l in 0..=bl {
            let svo_nodes: u64 = mult[l as usize].iter().fold(0u64, |a, &m| a.saturating_add(m));
            levels.push(LevelStats { level: l, svo_nodes, dag_nodes: dag.level_len(l) as u64, tdag_nodes: 0 });
        }
        // Levels D−1 and D live inside the bricks.
        let bricks = dag.bricks();
        let brick_mult = &mult[bl as usize];
        let (mut svo_above, mut voxels) = (0u64, 0u64);
        let mut distinct = [false; 256];
        // Saturating: a hostile DAG of depth 21 can stand for up to 2^63 voxels.
        for (b, &m) in bricks.iter().zip(brick_mult) {
            svo_above = svo_above.saturating_add(m.saturating_mul(u64::from(b.child_mask().count())));
            voxels = voxels.saturating_add(m.saturating_mul(u64::from(b.voxel_count())));
            for k in 0..8 {
                distinct[((b.0 >> (8 * k)) & 0xff) as usize] = true;
            }
        }
        let dag_above = distinct[1..].iter().filter(|&&x| x).count() as u64;
        levels.push(LevelStats { level: d - 1, svo_nodes: svo_above, dag_nodes: dag_above, tdag_nodes: 0 });
        levels.push(LevelStats { level: d, svo_nodes: voxels, dag_nodes: u64::from(voxels > 0), tdag_nodes: 0 });
        // Words: interior nodes take 1 + children, bricks 2.
        let mut svo_words = 0u64;
        let mut dag_words = 0u64;
        for l in 0..bl as usize {
            svo_words = svo_words.saturating_add(levels[l].svo_nodes.saturating_add(levels[l + 1].svo_nodes));
            dag_words += dag.interior(l as u32).len() as u64 + dag.interior(l as u32).pointer_count() as u64;
        }
        svo_words = svo_words.saturating_add(levels[bl as usize].svo_nodes.saturating_mul(2));
        dag_words += 2 * bricks.len() as u64;
        let sum = |f: fn(&LevelStats) -> u64| levels.iter().map(f).fold(0u64, u64::saturating_add);
        let svo = StructureStats { nodes: sum(|l| l.svo_nodes), bytes: svo_words.saturating_mul(4) };
        let dag_s = StructureStats { nodes: sum(|l| l.dag_nodes), bytes: 4 * dag_words };
        Stats {
            input,
            depth: d,
            grid: depth.grid(),
            voxels,
            levels,
            svo,
            dag: dag_s,
            tdag: StructureStats { nodes: 0, bytes: 0 },
            dag_to_svo_bytes: if svo.bytes > 0 { dag_s.bytes as f64 / svo.bytes as f64 } else { 0.0 },
            dag_bits_per_voxel: if voxels > 0 { 8.0 * dag_s.bytes as f64 / voxels as f64 } else { 0.0 },
            colours: None,
            normals: None,
            frame: FrameStats::of(&crate::GridFrame::UNIT, depth),
            timings_ms: timings,
        }
    }

    /// The JSON object, pretty-printed.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("stats serialise")
    }

    /// Reads back what [`to_json`](Self::to_json) wrote (the browser's build worker hands its
    /// figures over so); [`Error::BadStatsJson`](crate::Error::BadStatsJson) for anything else.
    pub fn from_json(text: &str) -> crate::Result<Stats> {
        serde_json::from_str(text).map_err(|e| crate::Error::BadStatsJson(e.to_string()))
    }
}

/// The codec names a stats file may hold, as the codecs spell them.
const CODEC_NAMES: [&str; 4] = ["rgb8", "palette", "block_palette", "raw16"];

/// A codec's name as one of [`CODEC_NAMES`].
fn codec_name(name: &str) -> Result<&'static str, String> {
    CODEC_NAMES.into_iter().find(|n| *n == name).ok_or_else(|| format!("unknown codec {name:?}"))
}

/// [`ColourStats`] as JSON holds it (the codec's name as text).
#[derive(Deserialize)]
struct ColourStatsJson {
    codec: String,
    bytes: u64,
    bits_per_voxel: f64,
    psnr_db: Option<f64>,
    dag_count_bytes: Option<u64>,
}

impl TryFrom<ColourStatsJson> for ColourStats {
    type Error = String;
    fn try_from(j: ColourStatsJson) -> Result<ColourStats, String> {
        Ok(ColourStats {
            codec: codec_name(&j.codec)?,
            bytes: j.bytes,
            bits_per_voxel: j.bits_per_voxel,
            psnr_db: j.psnr_db,
            dag_count_bytes: j.dag_count_bytes,
        })
    }
}

/// [`NormalStats`] as JSON holds it.
#[derive(Deserialize)]
struct NormalStatsJson {
    codec: String,
    bytes: u64,
    bits_per_voxel: f64,
}

impl TryFrom<NormalStatsJson> for NormalStats {
    type Error = String;
    fn try_from(j: NormalStatsJson) -> Result<NormalStats, String> {
        Ok(NormalStats { codec: codec_name(&j.codec)?, bytes: j.bytes, bits_per_voxel: j.bits_per_voxel })
    }
}

// By hand: a derive would ask for `'de: 'static` because of the `&'static str` names.
impl<'de> Deserialize<'de> for ColourStats {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        ColourStatsJson::deserialize(deserializer)?.try_into().map_err(serde::de::Error::custom)
    }
}

impl<'de> Deserialize<'de> for NormalStats {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        NormalStatsJson::deserialize(deserializer)?.try_into().map_err(serde::de::Error::custom)
    }
}
