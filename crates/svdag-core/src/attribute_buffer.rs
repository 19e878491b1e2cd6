//! The attribute buffer (issue 11): what the tracer reads to colour and shade a hit, one `u32`
//! word buffer beside a structure's word buffer. The structure stays as it is; this buffer holds
//! its **voxel counts**, with which a hit finds its voxel's **rank** (its index in the buffer's
//! voxel order, the order the attributes are stored in here), and the encoded colours and
//! normals.
//!
//! The **buffer's voxel order** is the one its structure's walk counts in: the cells of the rank
//! table's level (below) in Morton order, and within a cell each node's children in their stored
//! slot order, each brick's voxels in their stored bit order. For an SVO or a DAG that is Morton
//! order, the order of the colours everywhere else (the `.svdag` file, the build): a voxel's rank
//! is the number of voxels before it, walking from the root, the voxels of every child passed
//! over on the way (a child in a lower slot) plus, in the brick, the set bits below the voxel's.
//! A TDAG reaches a node through a symmetry that reorders its slots, so Morton order would make
//! its walk add, a level, the counts of the real slots below the voxel's through the slot map (up
//! to seven fields); in its own order the walk reads one field a level, as a DAG's does, and the
//! buffer holds the colours and normals moved there (one walk over the voxels when the buffer is
//! made, `tdag_reordered`; encoded again by the same codecs; or apart, on another thread,
//! [`AttributeBuffer::in_buffer_order`], and the buffer made from them with
//! [`AttributeBuffer::from_buffer_order`]). A node's voxels are one span of
//! either order; a node of a level of detail is coloured by the first voxel of its span (for a
//! TDAG, below the table's level, possibly another voxel of the node than its first in Morton
//! order).
//!
//! Layout (`docs/formats.md`):
//! - words 0–11, the header: the voxel count, the start of the counts
//!   ([`ATTRIBUTE_HEADER_WORDS`]), then two five-word descriptors, the colours' (words 2–6) and the
//!   normals' (words 7–11): the codec's id ([`NO_ATTRIBUTE`] for none), the start of its words,
//!   and the codec's three region starts relative to them (`Palette`: the indices;
//!   `BlockPalette`: block records, block data, in the tracer's block layout, which the buffer
//!   makes from the stored one: a block of one colour's record holds the colour, any other's
//!   where its indices and colours are; see [`EncodedColours`]; the normals'
//!   16-bit octahedral codes are stored by the same codecs or as they are, codec
//!   [`NORMALS_RAW16`](crate::NORMALS_RAW16), [`EncodedNormals`]); then the first word of the
//!   rank table and its level;
//! - the counts are bit fields of one width a level (the fewest bits that hold the level's
//!   largest count: a level near the bricks counts few voxels), found through a table at their
//!   start; bit positions are relative to the counts' first word;
//! - SVO and DAG counts: per interior level `l < B` two table words, the bit position of the
//!   level's fields less the level's first word times the width (wrapping, so that word `i`'s
//!   field is at `table + i × width`) and the width; then per word of the level a field: at a
//!   pointer word the voxels of the node's children in lower slots than that child's (one field a
//!   level finds the rank), at a header word zero;
//! - TDAG counts: per interior level 23 table words, the level's width and the bit position of
//!   each class's fields; then, class by class and node by node, for each stored child reference
//!   the voxels of the references stored before it in its node. The walk maps the voxel's real
//!   slot to its stored slot (the slot map, as the traversal keeps it) and adds that reference's
//!   field, one a level, and in the brick the stored bits below the voxel's stored bit;
//! - the **rank table**: the walk's start at level `K` ([`rank_table_level`]: the brick level, at
//!   most [`RANK_TABLE_MAX_LEVEL`], shallower for few voxels), one entry for each of the `8^K`
//!   cells of that level in Morton order — the voxels before the cell (the rank of its first
//!   voxel, for an empty cell too), then the node the walk would reach there (an SVO's or a DAG's
//!   node word; a TDAG's child code, or oriented brick's word at the brick level, and slot map:
//!   two words a cell, or three), so that a hit's walk starts at level `K` instead of the root.
//!   The count fields of the levels above `K` are then never read and take no bits (width 0);
//! - the colours' words ([`EncodedColours::words`], a block palette's in the tracer's block
//!   layout), then the normals'.

use crate::colours::Bits;
use crate::encode::WordBuffer;
use crate::trace::kernel::{
    DESC_CLASSES, IDENTITY_MAP, TDAG_CLASS_WORDS, TDAG_COUNT_ENTRY_WORDS, child_map, child_rank, has_child, map_slot,
    tdag_brick, tdag_child, tdag_level, tdag_node, tdag_root,
};
use crate::{
    EncodedColours, EncodedNormals, Error, Result, StructureKind, TDAG_CLASS_BITS, TDAG_CLASSES, TDAG_SYMMETRY_BITS,
};

/// Words of the attribute buffer's header.
pub const ATTRIBUTE_HEADER_WORDS: u32 = 14;

/// The deepest level of an attribute buffer's rank table: `8^5` cells (256 KiB for a DAG, 384
/// KiB for a TDAG), which spares a hit's walk five of its levels; a level deeper would take
/// eight times the bytes (more than a 2048³ model's voxel counts) to spare one more.
pub const RANK_TABLE_MAX_LEVEL: u32 = 5;

/// The fewest voxels a rank table's cell stands for on average: a structure of few voxels gets a
/// shallower table, so that its table takes at most a word for every 128 voxels (a TDAG's, 85):
/// a quarter of a bit a voxel (three eighths), little beside its colours (a small model is
/// traced fast without a deep table).
pub const RANK_TABLE_VOXELS_PER_CELL: u64 = 256;

/// The level of the rank table of a structure of depth `depth` with `voxels` voxels: its brick
/// level, at most [`RANK_TABLE_MAX_LEVEL`], and no deeper than gives each cell
/// [`RANK_TABLE_VOXELS_PER_CELL`] voxels on average — but level 1 (eight cells) at least below
/// a root that is not the brick (a TDAG's walk starts below the root, whose node is read apart).
pub fn rank_table_level(depth: crate::Depth, voxels: u64) -> u32 {
    let mut k = depth.brick_level().min(RANK_TABLE_MAX_LEVEL);
    while k > 1 && RANK_TABLE_VOXELS_PER_CELL << (3 * k) > voxels {
        k -= 1;
    }
    k
}

/// Words of a rank table's entry: the voxels before the cell and the node word for an SVO or a
/// DAG; for a TDAG also the slot map.
pub(crate) fn rank_table_entry_words(kind: StructureKind) -> u32 {
    if kind == StructureKind::Tdag { 3 } else { 2 }
}

/// Words of a rank table of level `level` for a structure of `kind`.
fn rank_table_words(kind: StructureKind, level: u32) -> u64 {
    u64::from(rank_table_entry_words(kind)) << (3 * level)
}

/// Words of an attribute buffer's **directory**: the words that a hit's lookup reads at the same
/// place for every pixel, which the GPU keeps in a uniform copy (`shaders/attributes.wgsl`; on
/// lavapipe a storage read at a per-invocation index is a loop over the SIMD lanes, a uniform
/// read one gather) — the header, the first word of the colours' and of the normals' data (a
/// palette's size), and the counts' table, two words a level for an SVO or a DAG and
/// [`TDAG_COUNT_ENTRY_WORDS`] for a TDAG, as many levels as the deepest grid has
/// ([`Depth::MAX`](crate::Depth::MAX)).
pub const ATTRIBUTE_DIRECTORY_WORDS: u32 =
    ATTRIBUTE_HEADER_WORDS + 2 + TDAG_COUNT_ENTRY_WORDS * (crate::Depth::MAX - 2);

/// An attribute's codec id, region starts and words, as the buffer lays them out.
type Part<'a> = (u32, [usize; 3], std::borrow::Cow<'a, [u32]>);

/// The most words an attribute buffer may have: its bit positions stay below `2^32`, as the
/// kernel computes them in `u32`.
pub const ATTRIBUTE_BUFFER_MAX_WORDS: u64 = 1 << 27;

/// The codec id of a descriptor with nothing behind it (a buffer without colours or normals).
pub const NO_ATTRIBUTE: u32 = 0xffff_ffff;

/// A structure's voxel attributes — colours, normals or both — as the tracer reads them (layout
/// in the module docs above): [`render_coloured`](crate::render_coloured) on the CPU, the GPU
/// kernel through `svdag-gpu`.
///
/// ```
/// use svdag_core::{AttributeBuffer, Depth, Reducer, Svo, VoxelSet, WordBuffer, encode_colours};
/// let voxels = VoxelSet::from_unsorted(Depth::new(4)?, vec![3, 70, 4000])?;
/// let dag = WordBuffer::from_dag(&Svo::build(&voxels).reduce(Reducer::Hash))?;
/// let colours = encode_colours(&[[255, 0, 0], [0, 255, 0], [0, 0, 255]]);
/// let buffer = AttributeBuffer::new(&dag, Some(&colours), None)?;
/// // Voxel 70 (Morton code) is the second voxel: rank 1.
/// let [x, y, z] = svdag_core::morton_decode(70);
/// assert_eq!(buffer.rank(&dag, [x, y, z]), Some(1));
/// assert_eq!(buffer.rank(&dag, [15, 15, 15]), None);
/// assert_eq!(buffer.colour(&dag, [x, y, z]), Some([0, 255, 0]));
/// # Ok::<(), svdag_core::Error>(())
/// ```
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct AttributeBuffer {
    words: Vec<u32>,
    kind: StructureKind,
    depth: crate::Depth,
    structure_words: u64,
    counts_words: u64,
    has_colours: bool,
    has_normals: bool,
}

impl AttributeBuffer {
    /// The attribute buffer of `structure`'s voxels with `colours` and/or `normals` (one a voxel
    /// each, in Morton order, as a build and a file keep them; a TDAG's buffer holds them moved
    /// to its own order, see the module docs). [`Error::ColourCount`] when a count differs from
    /// the structure's, [`Error::TooLargeForAttributes`] past `2^32 − 1` voxels or
    /// [`ATTRIBUTE_BUFFER_MAX_WORDS`] words.
    pub fn new(
        structure: &WordBuffer,
        colours: Option<&EncodedColours>,
        normals: Option<&EncodedNormals>,
    ) -> Result<AttributeBuffer> {
        Self::with_table_level(structure, (colours, normals), VoxelOrder::Morton, None)
    }

    /// [`new`](Self::new) for colours and normals already in the buffer's voxel order, as
    /// [`in_buffer_order`](Self::in_buffer_order) gives them (for an SVO or a DAG that is Morton
    /// order, and this is `new`): a TDAG's buffer then skips the move of its attributes (a walk
    /// over every voxel). What they are ordered by is not checked: in another order the tracer
    /// finds other voxels' colours.
    pub fn from_buffer_order(
        structure: &WordBuffer,
        colours: Option<&EncodedColours>,
        normals: Option<&EncodedNormals>,
    ) -> Result<AttributeBuffer> {
        Self::with_table_level(structure, (colours, normals), VoxelOrder::Buffer, None)
    }

    /// `colours` and `normals` (in Morton order, as a build and a file keep them) in the voxel
    /// order of `structure`'s attribute buffer: a TDAG's moved there and encoded again by the
    /// same codecs (the module docs; the same words [`new`](Self::new) holds), an SVO's or a
    /// DAG's as they are (copies: Morton order is theirs). So that one thread moves them and
    /// another makes the buffer with [`from_buffer_order`](Self::from_buffer_order) — the
    /// browser's build worker and its page. Errors as [`new`](Self::new)'s.
    pub fn in_buffer_order(
        structure: &WordBuffer,
        colours: Option<&EncodedColours>,
        normals: Option<&EncodedNormals>,
    ) -> Result<(Option<EncodedColours>, Option<EncodedNormals>)> {
        check_attribute_counts(structure, colours, normals)?;
        if structure.kind() != StructureKind::Tdag || (colours.is_none() && normals.is_none()) {
            return Ok((colours.cloned(), normals.cloned()));
        }
        // The order's cells are those of the rank table `new` would make: its level, from the
        // voxels (a root that is the brick has one cell, level 0, and no nodes).
        if structure.depth().brick_level() == 0 {
            return Ok(tdag_reordered(structure, &[], 0, colours, normals));
        }
        let TdagVoxels { nodes, voxels, .. } = tdag_voxels(structure);
        let level = rank_table_level(structure.depth(), u64::from(voxels));
        Ok(tdag_reordered(structure, &nodes, level, colours, normals))
    }

    /// [`new`](Self::new) with the attributes in `order`, and the rank table at `table_level`
    /// (at most the brick level and [`RANK_TABLE_MAX_LEVEL`], at least 1 below a root that is
    /// not the brick) instead of [`rank_table_level`]'s, for tests of every level.
    fn with_table_level(
        structure: &WordBuffer,
        (colours, normals): (Option<&EncodedColours>, Option<&EncodedNormals>),
        order: VoxelOrder,
        table_level: Option<u32>,
    ) -> Result<AttributeBuffer> {
        let voxels = structure.voxel_count();
        check_attribute_counts(structure, colours, normals)?;
        let too_large = |words: u64| Error::TooLargeForAttributes { voxels, words, limit: ATTRIBUTE_BUFFER_MAX_WORDS };
        let Counts { fields: counts, table, table_level, tdag_voxels } = counts_of(structure, table_level);
        // A TDAG's attributes in its own voxel order (the module docs): the given ones, when they
        // are in Morton order, moved to their voxels' ranks and encoded again by the same codecs.
        let reordered = tdag_voxels
            .filter(|_| order == VoxelOrder::Morton && (colours.is_some() || normals.is_some()))
            .map(|node_voxels| tdag_reordered(structure, &node_voxels, table_level, colours, normals));
        let (colours, normals) = match &reordered {
            Some((c, n)) => (c.as_ref(), n.as_ref()),
            None => (colours, normals),
        };
        let total = u64::from(ATTRIBUTE_HEADER_WORDS)
            + counts.len() as u64
            + table.len() as u64
            + colours.map_or(0, EncodedColours::tracer_len)
            + normals.map_or(0, EncodedNormals::tracer_len);
        if total > ATTRIBUTE_BUFFER_MAX_WORDS {
            return Err(too_large(total));
        }
        // Each attribute: its codec, regions and words as the tracer reads them.
        let parts: [Option<Part<'_>>; 2] = [
            colours.map(|c| (c.codec.id(), c.region_starts(), c.tracer_words())),
            normals.map(|n| (n.codec_id(), n.region_starts(), n.tracer_words())),
        ];
        let mut words = Vec::with_capacity(total as usize);
        words.extend([voxels as u32, ATTRIBUTE_HEADER_WORDS]);
        let table_start = ATTRIBUTE_HEADER_WORDS + counts.len() as u32;
        let mut at = table_start + table.len() as u32;
        for part in &parts {
            match part {
                Some((codec, regions, data)) => {
                    words.extend([*codec, at]);
                    words.extend(regions.map(|r| r as u32));
                    at += data.len() as u32;
                }
                None => words.extend([NO_ATTRIBUTE, 0, 0, 0, 0]),
            }
        }
        words.extend([table_start, table_level]);
        words.extend_from_slice(&counts);
        words.extend_from_slice(&table);
        for (_, _, data) in parts.iter().flatten() {
            words.extend_from_slice(data);
        }
        Ok(AttributeBuffer {
            words,
            kind: structure.kind(),
            depth: structure.depth(),
            structure_words: structure.words().len() as u64,
            counts_words: (counts.len() + table.len()) as u64,
            has_colours: colours.is_some(),
            has_normals: normals.is_some(),
        })
    }

    /// [`from_buffer_order`](Self::from_buffer_order) when there are colours or normals; `None`
    /// when there are neither.
    pub fn from_buffer_order_if_any(
        structure: &WordBuffer,
        colours: Option<&EncodedColours>,
        normals: Option<&EncodedNormals>,
    ) -> Result<Option<AttributeBuffer>> {
        if colours.is_none() && normals.is_none() {
            return Ok(None);
        }
        AttributeBuffer::from_buffer_order(structure, colours, normals).map(Some)
    }

    /// [`new`](Self::new) when there are colours or normals; `None` when there are neither
    /// (nothing for the tracer to bind).
    pub fn new_if_any(
        structure: &WordBuffer,
        colours: Option<&EncodedColours>,
        normals: Option<&EncodedNormals>,
    ) -> Result<Option<AttributeBuffer>> {
        if colours.is_none() && normals.is_none() {
            return Ok(None);
        }
        AttributeBuffer::new(structure, colours, normals).map(Some)
    }

    /// Whether it holds colours.
    pub fn has_colours(&self) -> bool {
        self.has_colours
    }

    /// Whether it holds normals.
    pub fn has_normals(&self) -> bool {
        self.has_normals
    }

    /// The kernel's `attributes` parameter for a view that asks for `colours` and `normals`:
    /// bit 0 shades with the colours, bit 1 with the normals, each only where the buffer has them.
    pub fn flags(&self, colours: bool, normals: bool) -> u32 {
        u32::from(colours && self.has_colours) | u32::from(normals && self.has_normals) << 1
    }

    /// The words, as the kernel binds them.
    pub fn words(&self) -> &[u32] {
        &self.words
    }

    /// The directory ([`ATTRIBUTE_DIRECTORY_WORDS`] words, zero-padded): header words
    /// `0..ATTRIBUTE_HEADER_WORDS`, the first word of the colours' and of the normals' data (0
    /// without them), then the counts' table. Every word is one of the buffer's, where the
    /// CPU tracer reads it.
    pub fn directory(&self) -> Vec<u32> {
        let mut d = vec![0u32; ATTRIBUTE_DIRECTORY_WORDS as usize];
        let header = ATTRIBUTE_HEADER_WORDS as usize;
        d[..header].copy_from_slice(&self.words[..header]);
        for (k, desc) in [2usize, 7].into_iter().enumerate() {
            let at = self.words[desc + 1] as usize;
            if self.words[desc] != NO_ATTRIBUTE && at < self.words.len() {
                d[header + k] = self.words[at];
            }
        }
        let per_level = if self.symmetric() != 0 { TDAG_COUNT_ENTRY_WORDS } else { 2 };
        let table = (per_level * self.depth.get().saturating_sub(2)) as usize;
        let counts = self.words[1] as usize;
        d[header + 2..header + 2 + table].copy_from_slice(&self.words[counts..counts + table]);
        d
    }

    /// Bytes of the whole buffer.
    pub fn bytes(&self) -> u64 {
        4 * self.words.len() as u64
    }

    /// Bytes of the voxel counts and the rank table (what finding a hit's rank costs on top of
    /// the colours).
    pub fn count_bytes(&self) -> u64 {
        4 * self.counts_words
    }

    /// The structure the counts are for.
    pub fn kind(&self) -> StructureKind {
        self.kind
    }

    /// The rank of voxel `voxel` (grid coordinates) of `structure` as the tracer finds it — its
    /// index in the buffer's voxel order: Morton order for an SVO or a DAG, the TDAG's own order
    /// for a TDAG (the module docs) — `None` when it is not one of its voxels or the buffer was
    /// made for another structure.
    pub fn rank(&self, structure: &WordBuffer, voxel: [u32; 3]) -> Option<u32> {
        if !self.is_for(structure) || !structure.contains(voxel) {
            return None;
        }
        let depth = self.depth.get();
        Some(crate::trace::kernel::voxel_rank(structure.words(), &self.words, voxel, depth, depth, self.symmetric()))
    }

    /// The colour the tracer shows for voxel `voxel` of `structure` (its colour as given, in
    /// whatever order the buffer keeps it), `None` without colours or where
    /// [`rank`](Self::rank) is `None`.
    pub fn colour(&self, structure: &WordBuffer, voxel: [u32; 3]) -> Option<[u8; 3]> {
        let rank = self.rank(structure, voxel).filter(|_| self.has_colours)?;
        let c = crate::trace::kernel::attribute_value(&self.words, crate::trace::kernel::COLOUR_DESCRIPTOR, rank);
        Some([(c >> 16) as u8, (c >> 8) as u8, c as u8])
    }

    /// The 16-bit octahedral normal code the tracer shades voxel `voxel` of `structure` with,
    /// `None` without normals or where [`rank`](Self::rank) is `None`.
    pub fn normal_code(&self, structure: &WordBuffer, voxel: [u32; 3]) -> Option<u16> {
        let rank = self.rank(structure, voxel).filter(|_| self.has_normals)?;
        Some(crate::trace::kernel::attribute_value(&self.words, crate::trace::kernel::NORMAL_DESCRIPTOR, rank) as u16)
    }

    /// 1 for a TDAG's counts, as the kernel's `SYMMETRIC`.
    pub(crate) fn symmetric(&self) -> u32 {
        u32::from(self.kind == StructureKind::Tdag)
    }

    /// Whether the buffer was made for a structure of `structure`'s kind, depth and size (a cheap
    /// guard against pairing it with another one, which would colour hits wrongly).
    pub fn is_for(&self, structure: &WordBuffer) -> bool {
        self.kind == structure.kind() && self.is_for_words(structure.depth(), structure.words().len() as u64)
    }

    /// [`is_for`](Self::is_for) given a structure's depth and word count (its kind checked
    /// apart), for a structure that is no longer at hand, as on a GPU.
    pub fn is_for_words(&self, depth: crate::Depth, words: u64) -> bool {
        self.depth == depth && self.structure_words == words
    }
}

/// A structure's voxel counts and rank table (its kind's layout, in the module docs).
struct Counts {
    fields: Vec<u32>,
    table: Vec<u32>,
    table_level: u32,
    /// A TDAG's nodes' voxels, per level, per class, per node (what its voxels' ranks are found
    /// from); `None` for an SVO or a DAG.
    tdag_voxels: Option<TdagNodeVoxels>,
}

/// A TDAG's nodes' voxels: per interior level, per class, per node.
type TdagNodeVoxels = Vec<Vec<Vec<u32>>>;

/// The voxel counts of `structure` and its rank table, at `table_level` where given, else at
/// [`rank_table_level`]'s.
/// In which voxel order an [`AttributeBuffer`] is handed its attributes.
#[derive(Clone, Copy, PartialEq, Eq)]
enum VoxelOrder {
    /// Morton order: a TDAG's are moved to its own.
    Morton,
    /// The buffer's own ([`AttributeBuffer::in_buffer_order`]).
    Buffer,
}

/// [`Error::ColourCount`] when the colours or normals are not one a voxel of `structure`,
/// [`Error::TooLargeForAttributes`] past `2^32 − 1` voxels.
fn check_attribute_counts(
    structure: &WordBuffer,
    colours: Option<&EncodedColours>,
    normals: Option<&EncodedNormals>,
) -> Result<()> {
    let voxels = structure.voxel_count();
    for given in [colours.map(|c| c.voxels), normals.map(|n| n.voxels())].into_iter().flatten() {
        if given != voxels {
            return Err(Error::ColourCount { colours: given, voxels });
        }
    }
    if voxels > u64::from(u32::MAX) {
        return Err(Error::TooLargeForAttributes { voxels, words: 0, limit: ATTRIBUTE_BUFFER_MAX_WORDS });
    }
    Ok(())
}

fn counts_of(structure: &WordBuffer, table_level: Option<u32>) -> Counts {
    match structure.kind() {
        StructureKind::Tdag => tdag_counts(structure, table_level),
        _ => {
            let fields = PointerFields::of(structure, table_level);
            let fill = pointer_rank_table(structure, &fields);
            Counts { fields: pointer_counts(&fields), table: fill.table, table_level: fill.level, tdag_voxels: None }
        }
    }
}

/// Words of `structure`'s voxel counts and rank table in an attribute buffer; `None` where its
/// voxels do not fit 32 bits (which [`AttributeBuffer::new`] refuses). The colours do not change
/// them, so a build computes them beside its colours ([`count_bytes_with`] then adds those).
pub(crate) fn count_words_of(structure: &WordBuffer) -> Option<u64> {
    match structure.kind() {
        StructureKind::Tdag => {
            if structure.voxel_count() > u64::from(u32::MAX) {
                return None;
            }
            let counts = tdag_counts(structure, None);
            Some((counts.fields.len() + counts.table.len()) as u64)
        }
        _ => {
            let widths = PointerFields::widths(structure);
            if widths.voxels(structure) > u64::from(u32::MAX) {
                return None;
            }
            let bits: u64 = widths.levels.iter().map(|(range, w)| range.len() as u64 * u64::from(*w)).sum();
            let table = rank_table_words(structure.kind(), widths.table_level);
            Some(2 * widths.levels.len() as u64 + bits.div_ceil(32) + table)
        }
    }
}

/// Bytes of a structure's voxel counts (its [`count_words_of`]), as
/// [`AttributeBuffer::count_bytes`] of a buffer with `colours` would give them, without building
/// the buffer (no copy of the colours, and for an SVO or a DAG no packing of the fields: their
/// widths give their length); `None` where [`AttributeBuffer::new`] would refuse it
/// ([`Error::TooLargeForAttributes`]).
pub(crate) fn count_bytes_with(count_words: Option<u64>, colours: &EncodedColours) -> Option<u64> {
    let counts = count_words?;
    let total = u64::from(ATTRIBUTE_HEADER_WORDS) + counts + colours.tracer_len();
    (total <= ATTRIBUTE_BUFFER_MAX_WORDS).then_some(4 * counts)
}

/// Bits that hold every value up to `max`.
fn width_for(max: u32) -> u32 {
    32 - max.leading_zeros()
}

/// An SVO's or a DAG's counts: per interior level a table entry (the bit position of the level's
/// fields less its first word times the width, wrapping, and the width), then per word of the
/// level a field: at a pointer the voxels of the node's children before it, at a header zero.
fn pointer_counts(fields: &PointerFields) -> Vec<u32> {
    let mut table = Vec::with_capacity(2 * fields.levels.len());
    let mut packed = Bits::new();
    let table_bits = 64 * fields.levels.len() as u64;
    for (range, w) in &fields.levels {
        let base = (table_bits + packed.len) as u32;
        table.push(base.wrapping_sub((range.start as u32).wrapping_mul(*w)));
        table.push(*w);
        for &c in &fields.before[range.clone()] {
            packed.push(c, *w);
        }
    }
    table.extend(packed.words);
    table
}

/// The rank table of an SVO or a DAG of `fields` (its nodes' voxels): for each cell of its
/// level, in Morton order, the voxels before it and its node's word (0 where empty).
fn pointer_rank_table(structure: &WordBuffer, fields: &PointerFields) -> RankTableFill {
    fn visit(words: &[u32], voxels: &[u32], fill: &mut RankTableFill, node: u32, level: u32, code: usize) {
        if level == fill.level {
            fill.cell(code, &[node], voxels[node as usize]);
            return;
        }
        let mask = words[node as usize] & crate::HEADER_MASK_BITS;
        for slot in 0..8 {
            let child = code << 3 | slot as usize;
            if has_child(mask, slot) {
                let pointer = node + 1 + child_rank(mask, slot);
                visit(words, voxels, fill, words[pointer as usize], level + 1, child);
            } else {
                fill.empty(level + 1, child);
            }
        }
    }
    let mut fill = RankTableFill::new(structure.kind(), fields.table_level);
    visit(structure.words(), &fields.voxels, &mut fill, 0, 0, 0);
    fill
}

/// A rank table filled cell by cell in Morton order (the layout in the module docs).
struct RankTableFill {
    table: Vec<u32>,
    entry: usize,
    /// The table's level.
    level: u32,
    /// The voxels of the cells filled so far.
    before: u32,
}

impl RankTableFill {
    fn new(kind: StructureKind, level: u32) -> RankTableFill {
        RankTableFill {
            table: vec![0; rank_table_words(kind, level) as usize],
            entry: rank_table_entry_words(kind) as usize,
            level,
            before: 0,
        }
    }

    /// Cell `code` of the table's level is the node `node` (the entry's words after the rank),
    /// of `voxels` voxels.
    fn cell(&mut self, code: usize, node: &[u32], voxels: u32) {
        let at = self.entry * code;
        self.table[at] = self.before;
        self.table[at + 1..at + 1 + node.len()].copy_from_slice(node);
        self.before = self.before.saturating_add(voxels);
    }

    /// The cell `code` of level `level` (at most the table's) is empty: so are its cells at the
    /// table's level, each with the voxels before it and no node.
    fn empty(&mut self, level: u32, code: usize) {
        let span = 1usize << (3 * (self.level - level));
        for c in code * span..(code + 1) * span {
            self.table[self.entry * c] = self.before;
        }
    }
}

/// What [`pointer_counts`] packs: per word of an SVO's or a DAG's interior levels the voxels
/// before it among its node's children (zero at a header), and per level its words and their
/// field width (0 above the rank table's level, whose fields are never read); with the root's
/// voxels as far as 32 bits count them.
struct PointerFields {
    /// Per interior word; empty when made by [`PointerFields::widths`].
    before: Vec<u32>,
    /// Per node, by its first word, its voxels (bricks included); empty when made by
    /// [`PointerFields::widths`].
    voxels: Vec<u32>,
    /// The rank table's level ([`rank_table_level`]).
    table_level: u32,
    levels: Vec<(std::ops::Range<usize>, u32)>,
    /// The root's voxels, saturated at `u32::MAX` as every node's sum is (only a structure of
    /// fewer voxels gets counts).
    root_voxels: u32,
}

impl PointerFields {
    /// The fields of `structure`.
    fn of(structure: &WordBuffer, table_level: Option<u32>) -> PointerFields {
        Self::walk(structure, true, table_level)
    }

    /// The levels and their widths only (`before` left empty): what the fields' length needs.
    fn widths(structure: &WordBuffer) -> PointerFields {
        Self::walk(structure, false, None)
    }

    /// Levels are laid out root first and pointers lead forward, so one backward pass over the
    /// nodes counts every node after its children; `before` and `voxels` are kept where `keep` asks.
    fn walk(structure: &WordBuffer, keep: bool, table_level: Option<u32>) -> PointerFields {
        let layout = structure.layout();
        let words = structure.words();
        let bl = structure.depth().brick_level() as usize;
        let level_end =
            |l: usize| layout.node_starts.get(l + 1).and_then(|b| b.first()).map_or(words.len(), |&b| b as usize);
        let interior_words = if bl == 0 { 0 } else { level_end(bl - 1) };
        let mut before = vec![0u32; if keep { interior_words } else { 0 }];
        // Voxels of every node by its word, bricks included.
        let mut voxels = vec![0u32; words.len()];
        for &b in layout.node_starts.get(bl).into_iter().flatten() {
            voxels[b as usize] = brick_voxels(words, b);
        }
        let mut widest = vec![0u32; bl];
        for (l, level) in layout.node_starts[..bl].iter().enumerate().rev() {
            let mut most = 0u32;
            for &n in level.iter().rev() {
                let n = n as usize;
                let mut sum = 0u32;
                for k in 0..(words[n] & crate::HEADER_MASK_BITS).count_ones() as usize {
                    if keep {
                        before[n + 1 + k] = sum;
                    }
                    most = most.max(sum);
                    sum = sum.saturating_add(voxels[words[n + 1 + k] as usize]);
                }
                voxels[n] = sum;
            }
            widest[l] = most;
        }
        let root_voxels = voxels.first().copied().unwrap_or(0);
        let table_level = table_level.unwrap_or_else(|| rank_table_level(structure.depth(), u64::from(root_voxels)));
        let width = |l: usize| if l < table_level as usize { 0 } else { width_for(widest[l]) };
        let levels = (0..bl).map(|l| (layout.node_starts[l][0] as usize..level_end(l), width(l))).collect();
        PointerFields { before, voxels: if keep { voxels } else { Vec::new() }, table_level, levels, root_voxels }
    }

    /// The structure's voxel count where 32 bits hold it; counted again (in 64 bits) where not.
    fn voxels(&self, structure: &WordBuffer) -> u64 {
        if self.root_voxels < u32::MAX { u64::from(self.root_voxels) } else { structure.voxel_count() }
    }
}

/// Voxels of the brick whose first word is `b` (the set bits of its two words).
fn brick_voxels(words: &[u32], b: u32) -> u32 {
    words[b as usize].count_ones() + words[b as usize + 1].count_ones()
}

/// The voxels of the TDAG node of code `code` (its class in the low bits, then its index in the
/// class) at `level`, from `node_voxels` (per level, per class, per node).
fn tdag_node_voxels(node_voxels: &[Vec<Vec<u32>>], level: u32, code: u32) -> u32 {
    node_voxels[level as usize][(code & ((1 << TDAG_CLASS_BITS) - 1)) as usize][(code >> TDAG_CLASS_BITS) as usize]
}

/// A TDAG's voxels counted bottom-up from the bricks ([`tdag_voxels`]).
struct TdagVoxels {
    /// Per interior level, per class, for each stored child reference (node by node) the voxels
    /// of the references stored before it in its node.
    before: TdagNodeVoxels,
    /// Per interior level, per class, each node's voxels.
    nodes: TdagNodeVoxels,
    /// The root's voxels (a 32-bit sum: a structure of more gets no buffer).
    voxels: u32,
}

/// The voxel counts of the TDAG `structure` (whose root is not the brick) below each of its
/// stored references and nodes: what its count fields hold and what the walks over its voxels
/// ([`TdagRankWalk`]) read.
fn tdag_voxels(structure: &WordBuffer) -> TdagVoxels {
    let words = structure.words();
    let bl = structure.depth().brick_level();
    let classes = TDAG_CLASSES as usize;
    let mut before: TdagNodeVoxels = vec![Vec::new(); bl as usize];
    let mut node_voxels: TdagNodeVoxels = vec![Vec::new(); bl as usize];
    for l in (0..bl).rev() {
        let d = tdag_level(l);
        let mut nodes = vec![Vec::new(); classes];
        let mut refs = vec![Vec::new(); classes];
        for c in 0..classes as u32 {
            let n = words[(d + DESC_CLASSES + TDAG_CLASS_WORDS * c + 1) as usize];
            for local in 0..n {
                let [pos, mask, w] =
                    if l == 0 { tdag_root(words) } else { tdag_node(words, l, local << TDAG_CLASS_BITS | c) };
                let mut total = 0u32;
                for rank in 0..mask.count_ones() {
                    let child = tdag_child(words, w, pos, rank);
                    let v = if l + 1 == bl {
                        brick_voxels(words, tdag_brick(bl, child))
                    } else {
                        tdag_node_voxels(&node_voxels, l + 1, child >> TDAG_SYMMETRY_BITS)
                    };
                    // The voxels of the references stored before this one: its children's
                    // first rank within the node, in the TDAG's order.
                    refs[c as usize].push(total);
                    total += v;
                }
                nodes[c as usize].push(total);
            }
        }
        node_voxels[l as usize] = nodes;
        before[l as usize] = refs;
    }
    let voxels = node_voxels[0].iter().flatten().fold(0u32, |a, &v| a.saturating_add(v));
    TdagVoxels { before, nodes: node_voxels, voxels }
}

/// A TDAG's counts and rank table. The counts: per interior level a table entry (the level's
/// field width, 0 above the rank table's level, then the bit position of each class's fields),
/// then, class by class, node by node, each stored child reference's voxels, counted bottom-up
/// from the bricks.
fn tdag_counts(structure: &WordBuffer, table_level: Option<u32>) -> Counts {
    let words = structure.words();
    let bl = structure.depth().brick_level();
    if bl == 0 {
        // The root is the brick: no reference to count, one cell.
        let mut fill = RankTableFill::new(StructureKind::Tdag, 0);
        fill.cell(0, &[tdag_brick(0, 0), IDENTITY_MAP], 0);
        return Counts { fields: Vec::new(), table: fill.table, table_level: 0, tdag_voxels: Some(Vec::new()) };
    }
    let TdagVoxels { before: per_level, nodes: node_voxels, voxels } = tdag_voxels(structure);
    let level = table_level.unwrap_or_else(|| rank_table_level(structure.depth(), u64::from(voxels)));
    let mut fill = RankTableFill::new(StructureKind::Tdag, level);
    let entry = TDAG_COUNT_ENTRY_WORDS as usize;
    let mut table = vec![0u32; bl as usize * entry];
    let mut fields = Bits::new();
    let table_bits = 32 * table.len() as u64;
    for (l, refs) in per_level.iter().enumerate() {
        let w = if (l as u32) < fill.level { 0 } else { width_for(refs.iter().flatten().copied().max().unwrap_or(0)) };
        table[l * entry] = w;
        for (c, r) in refs.iter().enumerate() {
            table[l * entry + 1 + c] = (table_bits + fields.len) as u32;
            for &v in r {
                fields.push(v, w);
            }
        }
    }
    table.extend(fields.words);
    let walk = TdagRankWalk { words, bl, node_voxels: &node_voxels, table_level: fill.level };
    let root = RankSubtree { node: tdag_root(words), code: 0, level: 0, map: IDENTITY_MAP, first: 0, voxels };
    walk.rank_cells(root, &mut fill, 0);
    Counts { fields: table, table: fill.table, table_level: fill.level, tdag_voxels: Some(node_voxels) }
}

/// `colours` and `normals` (one a voxel each, in Morton order) moved into the TDAG `structure`'s
/// own order (the module docs), encoded again as they were stored: the order of the cells of the
/// rank table's level `table_level` in Morton order, and within a cell the order the walk counts
/// in — each node's children in stored slot order, each brick's voxels in stored bit order.
///
/// One walk in Morton order, which gives each voxel its rank: above the table's level a child's
/// voxels follow its real siblings' before it, below it its stored siblings'. The subtrees of one
/// level (each a run of Morton order, and one span of the TDAG's) are its tasks, on all cores:
/// each decodes its run of the given values and writes them into its own span of the output, so
/// that nothing but the output (and one run a core) is held beside the given values.
fn tdag_reordered(
    structure: &WordBuffer,
    node_voxels: &[Vec<Vec<u32>>],
    table_level: u32,
    colours: Option<&EncodedColours>,
    normals: Option<&EncodedNormals>,
) -> (Option<EncodedColours>, Option<EncodedNormals>) {
    /// The level whose subtrees are the walk's tasks: up to 512 of them.
    const TASK_LEVEL: u32 = 3;
    let words = structure.words();
    let bl = structure.depth().brick_level();
    let voxels = structure.voxel_count() as u32;
    let walk = TdagRankWalk { words, bl, node_voxels, table_level };
    let node = if bl == 0 { [tdag_brick(0, 0), 0, 0] } else { tdag_root(words) };
    let root = RankSubtree { node, code: 0, level: 0, map: IDENTITY_MAP, first: 0, voxels };
    let mut tasks = Vec::new();
    walk.subtrees(root, TASK_LEVEL.min(bl), &mut tasks);
    let recoded = |c: &EncodedColours| {
        let values = walk.scatter(&tasks, |start, len| c.decode_range(start, len));
        crate::encode_colours_with(&values, c.codec).unwrap_or_else(|| crate::encode_colours(&values))
    };
    let normals = normals.map(|n| match n.coded() {
        Some(c) => EncodedNormals::from_coded(recoded(c)),
        None => EncodedNormals::from_raw(
            &walk.scatter(&tasks, |start, len| (start..start + len).map(|i| n.get(i as u64).unwrap_or(0)).collect()),
        ),
    });
    (colours.map(recoded), normals)
}

/// A subtree of a TDAG's walk in Morton order ([`tdag_reordered`]'s, the rank table's): a node
/// (its first reference's bit, mask and reference width; its code, class and index in the class)
/// at `level`, or at the brick level an oriented brick (`node[0]` its first word), reached with
/// slot map `map` (a brick's: its parent's), with the rank of its first voxel in the TDAG's order
/// and its voxels.
#[derive(Clone, Copy)]
struct RankSubtree {
    node: [u32; 3],
    code: u32,
    level: u32,
    map: u32,
    first: u32,
    voxels: u32,
}

/// What a TDAG's walk in Morton order reads.
struct TdagRankWalk<'a> {
    words: &'a [u32],
    bl: u32,
    node_voxels: &'a [Vec<Vec<u32>>],
    table_level: u32,
}

impl TdagRankWalk<'_> {
    /// The children of the node subtree `t`, slot by slot in Morton order (real slots through the
    /// map to the stored children; `None` for an empty slot), each with the rank of its first
    /// voxel.
    fn children(&self, t: RankSubtree, mut f: impl FnMut(u32, Option<RankSubtree>)) {
        let words = self.words;
        let [pos, mask, w] = t.node;
        let (level, brick) = (t.level + 1, t.level + 1 == self.bl);
        // Each stored child's reference, voxels and first rank among its stored siblings.
        let mut stored = [(0u32, 0u32, 0u32); 8];
        let mut sum = 0u32;
        for (r, entry) in stored.iter_mut().enumerate().take(mask.count_ones() as usize) {
            let child = tdag_child(words, w, pos, r as u32);
            let voxels = if brick {
                brick_voxels(words, tdag_brick(self.bl, child))
            } else {
                tdag_node_voxels(self.node_voxels, level, child >> TDAG_SYMMETRY_BITS)
            };
            *entry = (child, voxels, sum);
            sum += voxels;
        }
        let mut real_before = 0u32;
        for slot in 0..8 {
            let s = map_slot(t.map, slot);
            if !has_child(mask, s) {
                f(slot, None);
                continue;
            }
            let (child, voxels, stored_before) = stored[child_rank(mask, s) as usize];
            let first = t.first + if t.level < self.table_level { real_before } else { stored_before };
            real_before += voxels;
            f(
                slot,
                Some(if brick {
                    // An oriented brick, stored as its parent sees it: the parent's map.
                    RankSubtree { node: [tdag_brick(self.bl, child), 0, 0], code: 0, level, map: t.map, first, voxels }
                } else {
                    let code = child >> TDAG_SYMMETRY_BITS;
                    let node = tdag_node(words, level, code);
                    RankSubtree { node, code, level, map: child_map(t.map, child & 63), first, voxels }
                }),
            );
        }
    }

    /// The subtrees at level `split` (or bricks above it) below `t`, in Morton order.
    fn subtrees(&self, t: RankSubtree, split: u32, out: &mut Vec<RankSubtree>) {
        if t.level < split && t.level < self.bl {
            self.children(t, |_, c| c.into_iter().for_each(|c| self.subtrees(c, split, out)));
        } else {
            out.push(t);
        }
    }

    /// The rank of each voxel of `t`, in Morton order.
    fn visit(&self, t: RankSubtree, f: &mut impl FnMut(u32)) {
        if t.level == self.bl {
            brick_ranks(self.words, t.node[0], t.map, t.first, f);
        } else {
            self.children(t, |_, c| c.into_iter().for_each(|c| self.visit(c, f)));
        }
    }

    /// Fills `fill` with the cells below the node subtree `t`, whose cell is `code`, in Morton
    /// order: at the table's level each child's code (or, at the brick level, its oriented
    /// brick's word) and slot map, as the kernel's walk holds them there.
    fn rank_cells(&self, t: RankSubtree, fill: &mut RankTableFill, code: usize) {
        self.children(t, |slot, child| {
            let cell = code << 3 | slot as usize;
            match child {
                None => fill.empty(t.level + 1, cell),
                Some(c) if c.level == self.bl => fill.cell(cell, &[c.node[0], c.map], c.voxels),
                Some(c) if c.level == fill.level => fill.cell(cell, &[c.code, c.map], c.voxels),
                Some(c) => self.rank_cells(c, fill, cell),
            }
        });
    }

    /// Values in Morton order (`values_of(start, len)` gives a run of them) moved to their
    /// voxels' ranks, `tasks` (the subtrees that make up the structure, in Morton order) on all
    /// cores, each into its own span of the output.
    fn scatter<T: Copy + Default + Send>(
        &self,
        tasks: &[RankSubtree],
        values_of: impl Fn(usize, usize) -> Vec<T> + Sync,
    ) -> Vec<T> {
        use rayon::prelude::*;
        let total: usize = tasks.iter().map(|t| t.voxels as usize).sum();
        let mut out = vec![T::default(); total];
        // Each task's run of Morton order, then the tasks by their spans of the TDAG's order,
        // which tile it: each gets its slice of the output.
        let mut runs = Vec::with_capacity(tasks.len());
        let mut start = 0usize;
        for t in tasks {
            runs.push((*t, start));
            start += t.voxels as usize;
        }
        runs.sort_by_key(|(t, _)| t.first);
        let mut parts = Vec::with_capacity(runs.len());
        let mut rest = &mut out[..];
        for (t, start) in runs {
            debug_assert_eq!(t.first as usize, total - rest.len(), "the subtrees' spans tile the order");
            let (span, tail) = rest.split_at_mut((t.voxels as usize).min(rest.len()));
            parts.push((t, start, span));
            rest = tail;
        }
        parts.into_par_iter().for_each(|(t, start, span)| {
            let values = values_of(start, t.voxels as usize);
            let mut next = values.iter();
            self.visit(t, &mut |rank| {
                // (Always inside the span for a TDAG that passed its checks.)
                if let (Some(slot), Some(&v)) = (span.get_mut(rank.wrapping_sub(t.first) as usize), next.next()) {
                    *slot = v;
                }
            });
        });
        out
    }
}

/// The ranks of the voxels of the brick whose first word is `b`, seen through slot map `map`,
/// whose first voxel has rank `first`, given to `f` in Morton order: each voxel's rank is `first`
/// and the stored bits below its stored bit (its real octant and voxel through the map).
fn brick_ranks(words: &[u32], b: u32, map: u32, first: u32, f: &mut impl FnMut(u32)) {
    let stored = u64::from(words[b as usize]) | u64::from(words[b as usize + 1]) << 32;
    if map == IDENTITY_MAP {
        (0..stored.count_ones()).for_each(|k| f(first + k));
        return;
    }
    let mut real_of = [0u32; 8];
    for real in 0..8 {
        real_of[map_slot(map, real) as usize] = real;
    }
    // The stored bits in order give the ranks; their real bits, the order they are given in.
    let (mut rank_at, mut real) = ([0u32; 64], 0u64);
    let mut m = stored;
    let mut rank = first;
    while m != 0 {
        let s = m.trailing_zeros();
        let r = real_of[(s / 8) as usize] * 8 + real_of[(s % 8) as usize];
        rank_at[r as usize] = rank;
        real |= 1 << r;
        rank += 1;
        m &= m - 1;
    }
    while real != 0 {
        f(rank_at[real.trailing_zeros() as usize]);
        real &= real - 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{
        BLOCK_VOXELS, ColourCodec, Depth, EncodedNormals, Reducer, Svo, Tdag, VoxelSet, encode_colours,
        encode_colours_with, morton,
    };

    fn random_voxels(depth: u32, n: usize, seed: u64) -> VoxelSet {
        let mut x = seed;
        let grid = 1u64 << (3 * depth);
        let codes = (0..n)
            .map(|_| {
                x = x.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                // Clustered, so that the DAG and the TDAG share subtrees.
                ((x >> 20) % grid) & !0b100_100
            })
            .collect();
        VoxelSet::from_unsorted(Depth::new(depth).unwrap(), codes).unwrap()
    }

    /// The SVO, the DAG and the TDAG of `voxels`, as word buffers.
    fn every_structure(voxels: &VoxelSet) -> [WordBuffer; 3] {
        let svo = Svo::build(voxels);
        let dag = svo.reduce(Reducer::Hash);
        [
            WordBuffer::from_svo(&svo).unwrap(),
            WordBuffer::from_dag(&dag).unwrap(),
            WordBuffer::from_tdag(&Tdag::from_dag(&dag)).unwrap(),
        ]
    }

    fn colours_for(n: usize) -> EncodedColours {
        encode_colours(&(0..n).map(|i| [i as u8, (i >> 8) as u8, 7]).collect::<Vec<_>>())
    }

    /// Normals stored both ways: codes that change from voxel to voxel (raw codes) and in runs
    /// (a block palette).
    fn normals_for(n: usize) -> [EncodedNormals; 2] {
        let normals = [
            EncodedNormals::new(&(0..n).map(|i| (i as u16).wrapping_mul(7919)).collect::<Vec<_>>()),
            EncodedNormals::new(&(0..n).map(|i| (i / 40) as u16).collect::<Vec<_>>()),
        ];
        if n >= 200 {
            assert_eq!(normals.each_ref().map(EncodedNormals::codec_name), ["raw16", "block_palette"]);
        }
        normals
    }

    /// Every voxel's colour and normal, as the tracer finds them through each structure's
    /// counts, are its own (those given at its index in Morton order); its rank is that index in
    /// an SVO or a DAG, and the ranks of a TDAG's voxels are each of `0..n` once.
    #[test]
    fn every_voxel_gets_its_own_attributes_in_every_structure() {
        for (depth, n, seed) in [(2, 20, 1), (3, 60, 2), (5, 900, 3), (6, 3000, 4), (7, 5000, 5)] {
            let voxels = random_voxels(depth, n, seed);
            let structures = every_structure(&voxels);
            let colours = colours_for(voxels.len());
            for (s, normals) in structures.iter().flat_map(|s| normals_for(voxels.len()).map(|n| (s, n))) {
                let buffer = AttributeBuffer::new(s, Some(&colours), Some(&normals)).unwrap();
                // The attributes moved apart, and the buffer made from them, are the same words.
                let (c, n) = AttributeBuffer::in_buffer_order(s, Some(&colours), Some(&normals)).unwrap();
                let apart = AttributeBuffer::from_buffer_order(s, c.as_ref(), n.as_ref()).unwrap();
                assert_eq!(apart.words(), buffer.words(), "{:?} depth {depth}: moved apart", s.kind());
                let mut seen = vec![false; voxels.len()];
                for (i, &code) in voxels.codes().iter().enumerate() {
                    let v = morton::decode(code);
                    let rank = buffer.rank(s, v).unwrap();
                    if s.kind() != StructureKind::Tdag {
                        assert_eq!(rank, i as u32, "{:?} depth {depth}: Morton order", s.kind());
                    }
                    assert!(!std::mem::replace(&mut seen[rank as usize], true), "{:?} rank {rank} twice", s.kind());
                    assert_eq!(buffer.colour(s, v), colours.get(i as u64), "{:?} depth {depth} voxel {i}", s.kind());
                    assert_eq!(
                        buffer.normal_code(s, v),
                        normals.get(i as u64),
                        "{:?} depth {depth} voxel {i}",
                        s.kind()
                    );
                }
            }
        }
    }

    /// A shape and its mirror image and rotation side by side: the TDAG stores one and reaches the
    /// others through symmetries, which reorder slots; every voxel still gets its own colour.
    #[test]
    fn colours_are_right_through_symmetries() {
        let depth = 6;
        let half = 1u32 << (depth - 1);
        let base = random_voxels(depth - 1, 400, 11);
        let mut codes = Vec::new();
        for &c in base.codes() {
            let [x, y, z] = morton::decode(c);
            codes.push(morton::encode(x, y, z));
            codes.push(morton::encode(2 * half - 1 - x, y, z)); // mirrored along x
            codes.push(morton::encode(y, x, z + half)); // x and y swapped
        }
        let voxels = VoxelSet::from_unsorted(Depth::new(depth).unwrap(), codes).unwrap();
        let dag = Svo::build(&voxels).reduce(Reducer::Hash);
        let tdag = Tdag::from_dag(&dag);
        assert!(tdag.level_counts()[1] < dag.levels().level_len(1) as u64, "the halves merge");
        let words = WordBuffer::from_tdag(&tdag).unwrap();
        let colours = colours_for(voxels.len());
        for table_level in 1..=depth - 2 {
            let buffer = AttributeBuffer::with_table_level(
                &words,
                (Some(&colours), None),
                VoxelOrder::Morton,
                Some(table_level),
            )
            .unwrap();
            let mut moved = 0;
            for (i, &code) in voxels.codes().iter().enumerate() {
                let v = morton::decode(code);
                assert_eq!(buffer.colour(&words, v), colours.get(i as u64), "voxel {i}, table at {table_level}");
                moved += usize::from(buffer.rank(&words, v) != Some(i as u32));
            }
            assert!(moved > 0, "the symmetries reorder some voxels (table at {table_level})");
        }
    }

    /// A node's rank, at every level above, at and below the rank table's, with the table at
    /// every level it may take: in an SVO or a DAG its first voxel's index in Morton order; in a
    /// TDAG the least of its voxels' ranks, which take a run of consecutive ranks (a node's
    /// voxels are one span of the buffer's order, so a level of detail shows one of its own).
    #[test]
    fn node_ranks_are_their_first_voxels_at_every_level() {
        use crate::trace::kernel::voxel_rank;
        // (depth, voxels drawn, seed, every how many voxels checked, whether the cells of level 2
        // are left empty in thirds: a node above the table's level whose first cell there is empty
        // has the voxels before that cell as its rank)
        let cases = [(2, 20, 5, 1, false), (3, 40, 6, 1, false), (5, 3000, 7, 1, true), (7, 20_000, 8, 7, true)];
        for (depth, n, seed, every, sparse) in cases {
            let mut voxels = random_voxels(depth, n, seed);
            if sparse {
                let shift = 3 * (depth - 2);
                let kept = voxels.codes().iter().copied().filter(|&c| (c >> shift) % 3 != 0).collect();
                voxels = VoxelSet::from_unsorted(Depth::new(depth).unwrap(), kept).unwrap();
            }
            let structures = every_structure(&voxels);
            let codes = voxels.codes();
            let bl = depth - 2;
            for k in bl.min(1)..=bl.min(RANK_TABLE_MAX_LEVEL) {
                for s in &structures {
                    let colours = colours_for(voxels.len());
                    let buffer =
                        AttributeBuffer::with_table_level(s, (Some(&colours), None), VoxelOrder::Morton, Some(k))
                            .unwrap();
                    assert_eq!(buffer.words()[13], k);
                    let (w, a) = (s.words(), buffer.words());
                    let symmetric = buffer.symmetric();
                    let ranks: Vec<u32> =
                        codes.iter().map(|&c| voxel_rank(w, a, morton::decode(c), depth, depth, symmetric)).collect();
                    for &code in codes.iter().step_by(every) {
                        for level in 0..=depth {
                            let shift = 3 * (depth - level);
                            let first = code >> shift << shift;
                            let inside = codes.partition_point(|&c| c < first)
                                ..codes.partition_point(|&c| c >> shift <= code >> shift);
                            let got = voxel_rank(w, a, morton::decode(first), level, depth, symmetric);
                            let what = format!("{:?} depth {depth} level {level} (table at {k})", s.kind());
                            if s.kind() != StructureKind::Tdag {
                                assert_eq!(got, inside.start as u32, "{what}");
                                continue;
                            }
                            let own = &ranks[inside.clone()];
                            let (least, most) = (*own.iter().min().unwrap(), *own.iter().max().unwrap());
                            assert_eq!(got, least, "{what}");
                            assert_eq!((most - least) as usize + 1, inside.len(), "{what}: one span");
                        }
                    }
                }
            }
        }
    }

    /// The table's level: the brick level, at most five, shallower for fewer voxels, at least 1.
    #[test]
    fn the_rank_tables_level_follows_the_voxels() {
        let level = |depth, voxels| rank_table_level(Depth::new(depth).unwrap(), voxels);
        assert_eq!(level(2, 50), 0, "the root is the brick");
        assert_eq!(level(3, 1), 1);
        assert_eq!(level(11, 11_555_229), 5, "Spot at 2048³");
        assert_eq!(level(11, 8 << 20), 5);
        assert_eq!(level(11, (8 << 20) - 1), 4);
        assert_eq!(level(6, 11_242), 1, "Spot at 64³");
        assert_eq!(level(4, u64::MAX >> 8), 2, "the brick level");
    }

    /// The kernel's decoder reads every codec's colours as the codec's own reader does: blocks
    /// of many colours, of every index width, and of one colour (which the tracer's block layout
    /// keeps in the record), a last block cut short.
    #[test]
    fn the_kernel_decodes_every_codec() {
        let voxels = random_voxels(6, 2000, 21);
        assert_ne!(voxels.len() % BLOCK_VOXELS, 0, "a last block cut short");
        let dag = WordBuffer::from_dag(&Svo::build(&voxels).reduce(Reducer::Hash)).unwrap();
        let mut x = 5u32;
        let mut random = || {
            x = x.wrapping_mul(1103515245).wrapping_add(12345);
            [(x >> 24) as u8, (x >> 16) as u8, (x >> 8) as u8]
        };
        // Runs of a few colours, as a texture gives.
        let mixed: Vec<[u8; 3]> = (0..voxels.len()).map(|i| if i % 7 < 4 { random() } else { [10, 20, 30] }).collect();
        // Block b of 64 voxels draws from 2^(b % 8) colours (one colour, then widths 1 to 7).
        let widths: Vec<[u8; 3]> = (0..voxels.len())
            .map(|i| {
                let kinds = 1u32 << ((i / BLOCK_VOXELS) % 8);
                let c = (i as u32).wrapping_mul(2654435761) % kinds;
                [c as u8, (i / BLOCK_VOXELS) as u8, 0xff]
            })
            .collect();
        for colours in [&mixed, &widths] {
            for codec in [ColourCodec::Rgb8, ColourCodec::Palette, ColourCodec::BlockPalette] {
                let encoded = encode_colours_with(colours, codec).unwrap();
                let buffer = AttributeBuffer::new(&dag, Some(&encoded), None).unwrap();
                assert_eq!(
                    buffer.words().len() as u64,
                    u64::from(buffer.words()[3]) + encoded.tracer_len(),
                    "the colours' words come last, as long as reckoned"
                );
                for (i, c) in colours.iter().enumerate() {
                    let got = crate::trace::kernel::voxel_colour(buffer.words(), i as u32);
                    assert_eq!(got, c.map(|v| v as f32 * (1.0 / 255.0)), "{codec:?} voxel {i}");
                }
            }
        }
    }

    /// Normals stored by the block palette read back through the tracer's block layout as the
    /// codes they are, beside colours stored by it too.
    #[test]
    fn the_kernel_decodes_block_palette_normals() {
        let voxels = random_voxels(6, 2000, 22);
        let dag = WordBuffer::from_dag(&Svo::build(&voxels).reduce(Reducer::Hash)).unwrap();
        // Blocks of one code and blocks of three, from many codes.
        let codes: Vec<u16> = (0..voxels.len())
            .map(|i| {
                let b = (i / BLOCK_VOXELS) as u16;
                if b.is_multiple_of(2) { b.wrapping_mul(1000) } else { b.wrapping_mul(1000) + (i % 3) as u16 }
            })
            .collect();
        let normals = crate::EncodedNormals::new(&codes);
        assert_eq!(normals.codec_name(), "block_palette");
        let colours = encode_colours_with(&colours_for(voxels.len()).decode(), ColourCodec::BlockPalette).unwrap();
        let buffer = AttributeBuffer::new(&dag, Some(&colours), Some(&normals)).unwrap();
        for (i, &code) in codes.iter().enumerate() {
            let got = crate::trace::kernel::attribute_value(
                buffer.words(),
                crate::trace::kernel::NORMAL_DESCRIPTOR,
                i as u32,
            );
            assert_eq!(got, u32::from(code), "voxel {i}");
            assert_eq!(
                crate::trace::kernel::voxel_colour(buffer.words(), i as u32),
                colours.get(i as u64).unwrap().map(|v| v as f32 * (1.0 / 255.0))
            );
        }
    }

    /// The statistics' count figure, made without a buffer, is the buffer's.
    #[test]
    fn count_bytes_without_a_buffer_equal_the_buffers() {
        let voxels = random_voxels(6, 3000, 4);
        let dag = Svo::build(&voxels).reduce(Reducer::Hash);
        let colours = colours_for(voxels.len());
        for s in [WordBuffer::from_dag(&dag).unwrap(), WordBuffer::from_tdag(&Tdag::from_dag(&dag)).unwrap()] {
            let buffer = AttributeBuffer::new(&s, Some(&colours), None).unwrap();
            assert_eq!(count_bytes_with(count_words_of(&s), &colours), Some(buffer.count_bytes()), "{:?}", s.kind());
        }
    }

    /// The directory, which the kernel reads from a uniform copy, holds the words the CPU tracer
    /// reads from the buffer, at the places the kernel expects them.
    #[test]
    fn the_directory_holds_the_words_the_tracer_reads() {
        use crate::trace::kernel::{attribute_first, attribute_header, count_table};
        for depth in [2, 5, 7] {
            let voxels = random_voxels(depth, 1500, 31);
            let colours = colours_for(voxels.len());
            let normals = crate::EncodedNormals::new(&(0..voxels.len()).map(|i| (i % 5) as u16).collect::<Vec<_>>());
            for s in every_structure(&voxels) {
                for (c, n) in [(Some(&colours), None), (None, Some(&normals)), (Some(&colours), Some(&normals))] {
                    let buffer = AttributeBuffer::new(&s, c, n).unwrap();
                    let (w, d) = (buffer.words(), buffer.directory());
                    assert_eq!(d.len(), ATTRIBUTE_DIRECTORY_WORDS as usize);
                    let header = ATTRIBUTE_HEADER_WORDS as usize;
                    for (i, &x) in d.iter().enumerate().take(header) {
                        assert_eq!(x, attribute_header(w, i as u32), "header word {i}");
                    }
                    for (k, desc, present) in [(0, 2, c.is_some()), (1, 7, n.is_some())] {
                        let want = if present { attribute_first(w, desc) } else { 0 };
                        assert_eq!(d[header + k], want, "first word of descriptor {desc}");
                    }
                    let per_level = if s.kind() == StructureKind::Tdag { TDAG_COUNT_ENTRY_WORDS } else { 2 };
                    let table = (per_level * (depth - 2)) as usize;
                    for j in 0..table {
                        assert_eq!(d[header + 2 + j], count_table(w, j as u32), "{:?} table word {j}", s.kind());
                    }
                    assert!(d[header + 2 + table..].iter().all(|&x| x == 0));
                }
            }
        }
    }

    #[test]
    fn a_colour_count_that_differs_is_refused() {
        let voxels = random_voxels(4, 50, 9);
        let dag = WordBuffer::from_dag(&Svo::build(&voxels).reduce(Reducer::Hash)).unwrap();
        let err = AttributeBuffer::new(&dag, Some(&colours_for(voxels.len() + 1)), None).unwrap_err();
        assert!(matches!(err, Error::ColourCount { .. }), "{err}");
        let tdag = WordBuffer::from_tdag(&Tdag::from_dag(&Svo::build(&voxels).reduce(Reducer::Hash))).unwrap();
        let err = AttributeBuffer::in_buffer_order(&tdag, None, Some(&normals_for(voxels.len() - 1)[0])).unwrap_err();
        assert!(matches!(err, Error::ColourCount { .. }), "{err}");
    }
}
