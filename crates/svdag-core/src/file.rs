//! The `.svdag` file: a fixed 80-byte header and the word buffer as its body.
//!
//! | bytes | field |
//! |---|---|
//! | 0–7 | magic `\x89SVDAG\r\n` (catches text-mode transfers like PNG's) |
//! | 8–11 | format version, `u32` = 2 (1 is still read for SVOs and DAGs) |
//! | 12–15 | structure kind, `u32`: 0 = SVO, 1 = DAG, 2 = TDAG, 3 = part (a DAG of one region, below) |
//! | 16–19 | depth `D`, `u32` |
//! | 20–23 | reserved, 0 |
//! | 24–47 | grid origin in world units, 3 × `f64` (corner of cell (0, 0, 0)) |
//! | 48–55 | grid cube side in world units, `f64` |
//! | 56–63 | voxel count, `u64` |
//! | 64–71 | word count `W`, `u64` |
//! | 72–75 | CRC-32 (IEEE) of bytes 0–71 followed by the body |
//! | 76–79 | reserved, 0 |
//! | 80– | the body: `W` little-endian `u32` words, the [brick encoding](crate::encode) |
//!
//! Flags (bytes 20–23): bit 0, a colour section follows the body; bit 1, a normal section
//! follows (after the colours); bit 2, a part section follows (last). A **part** (kind 3, written
//! by region builds, read by [`merge_parts`](crate::merge_parts)) is the minimal DAG of one region
//! of a build as a DAG of its own: the header's depth is the region's (`D − k` for a region at
//! level `k`), its frame the whole build's; the part section says which region it is
//! ([`Part`](crate::Part)). [`SvdagFile::load`] refuses parts with
//! [`SvdagFileProblem::IsPart`].
//!
//! Everything is little-endian. The body is the GPU buffer as is: loading reads it in one go, with
//! no per-node parsing, then checks the checksum and the structure. Files are written atomically.

use crate::budget::{Limit, MemoryBudget};
use crate::encode::WordBuffer;
use crate::error::SvdagFileProblem;
use crate::fsutil::write_atomically;
use crate::voxelize::GridFrame;
use crate::{ColourCodec, Depth, EncodedColours, EncodedNormals, Error, Result, StructureKind};
use std::io::Read;
use std::path::Path;

/// The magic bytes at the start of every `.svdag` file.
pub const MAGIC: [u8; 8] = *b"\x89SVDAG\r\n";
/// The format version this build writes (and the newest it reads). Versions 2 and 3 changed only
/// the TDAG's body (the compact layout, then one class numbering for every level); SVO and DAG
/// files of every version still load, older TDAGs are refused with
/// [`SvdagFileProblem::OldTdagLayout`](crate::SvdagFileProblem::OldTdagLayout).
pub const VERSION: u32 = 3;
/// The oldest version this build reads.
const OLDEST_VERSION: u32 = 1;
/// Header size in bytes.
pub const HEADER_BYTES: usize = 80;

/// A structure with its placement, as stored in an `.svdag` file.
///
/// The voxel count of the header is always the body's: [`SvdagFile::new`] counts it, and
/// [`SvdagFile::load`] refuses a file whose header disagrees.
///
/// ```
/// use svdag_core::{Depth, GridFrame, Reducer, SvdagFile, Svo, VoxelSet, WordBuffer};
/// let voxels = VoxelSet::from_unsorted(Depth::new(5)?, vec![1, 2, 3, 400])?;
/// let dag = WordBuffer::from_dag(&Svo::build(&voxels).reduce(Reducer::Hash))?;
/// let file = SvdagFile::new(GridFrame::UNIT, dag);
/// assert_eq!(file.voxels(), 4);
/// let path = std::env::temp_dir().join(format!("svdag-file-doc-{}.svdag", std::process::id()));
/// file.save(&path)?;
/// assert_eq!(SvdagFile::load(&path)?, file);
/// # std::fs::remove_file(&path).ok();
/// # Ok::<(), svdag_core::Error>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct SvdagFile {
    frame: GridFrame,
    voxels: u64,
    buffer: WordBuffer,
    /// The voxel colours, in voxel order (the optional colour section).
    colours: Option<EncodedColours>,
    /// The voxel normals, in voxel order (the optional normal section).
    normals: Option<EncodedNormals>,
    /// A part's section words (kind 3): what region of which build it is (`region.rs`).
    pub(crate) part: Option<Vec<u32>>,
}

/// Bit of the header's flags word (bytes 20–23): a colour section follows the body.
const FLAG_COLOURS: u32 = 1;
/// Bit of the flags: a normal section follows (after the colour section, when both are there).
const FLAG_NORMALS: u32 = 2;
/// Bit of the flags: a part section follows (last), and the file is a part (kind 3).
const FLAG_PART: u32 = 4;
/// Structure kind 3: a part.
const PART_KIND: u32 = 3;
/// The version of a part section's words (its "codec" field).
const PART_FORMAT: u32 = 1;
/// Data words of a part section.
pub(crate) const PART_WORDS: usize = 6;
/// Words of an attribute section before its data: magic, codec, voxels (2), words (2).
const SECTION_HEAD_WORDS: usize = 6;

/// What tells one attribute section from another: its magic and how its problems read.
struct SectionKind {
    /// The first word (`COLR` or `NRML` in ASCII).
    magic: u32,
    cut_short: &'static str,
    bad_magic: &'static str,
    known_codec: fn(u32) -> bool,
    unknown_codec: &'static str,
    voxel_count: &'static str,
    length: &'static str,
    checksum: &'static str,
    problem: fn(&'static str) -> SvdagFileProblem,
}

const COLOUR_SECTION: SectionKind = SectionKind {
    magic: u32::from_le_bytes(*b"COLR"),
    cut_short: "the colour section is cut short",
    bad_magic: "the colour section does not start with COLR",
    known_codec: |id| ColourCodec::from_id(id).is_some(),
    unknown_codec: "an unknown colour codec",
    voxel_count: "the colour section's voxel count is not the header's",
    length: "the colour section's length is not the one it announces",
    checksum: "the colour section's checksum does not match",
    problem: SvdagFileProblem::BadColours,
};

const PART_SECTION: SectionKind = SectionKind {
    magic: u32::from_le_bytes(*b"PART"),
    cut_short: "the part section is cut short",
    bad_magic: "the part section does not start with PART",
    known_codec: |id| id == PART_FORMAT,
    unknown_codec: "an unknown part section format",
    voxel_count: "the part section's voxel count is not the header's",
    length: "the part section's length is not the one it announces",
    checksum: "the part section's checksum does not match",
    problem: SvdagFileProblem::BadPart,
};

const NORMAL_SECTION: SectionKind = SectionKind {
    magic: u32::from_le_bytes(*b"NRML"),
    cut_short: "the normal section is cut short",
    bad_magic: "the normal section does not start with NRML",
    known_codec: EncodedNormals::is_codec,
    unknown_codec: "an unknown normal codec",
    voxel_count: "the normal section's voxel count is not the header's",
    length: "the normal section's length is not the one it announces",
    checksum: "the normal section's checksum does not match",
    problem: SvdagFileProblem::BadNormals,
};

fn header_bytes(file: &SvdagFile) -> [u8; HEADER_BYTES] {
    let mut h = [0u8; HEADER_BYTES];
    h[0..8].copy_from_slice(&MAGIC);
    h[8..12].copy_from_slice(&VERSION.to_le_bytes());
    let kind: u32 = match file.buffer.kind() {
        _ if file.part.is_some() => PART_KIND,
        StructureKind::Svo => 0,
        StructureKind::Dag => 1,
        StructureKind::Tdag => 2,
    };
    h[12..16].copy_from_slice(&kind.to_le_bytes());
    h[16..20].copy_from_slice(&file.buffer.depth().get().to_le_bytes());
    for k in 0..3 {
        h[24 + 8 * k..32 + 8 * k].copy_from_slice(&file.frame.origin[k].to_le_bytes());
    }
    h[48..56].copy_from_slice(&file.frame.side.to_le_bytes());
    let flags = (u32::from(file.colours.is_some()) * FLAG_COLOURS)
        | (u32::from(file.normals.is_some()) * FLAG_NORMALS)
        | (u32::from(file.part.is_some()) * FLAG_PART);
    h[20..24].copy_from_slice(&flags.to_le_bytes());
    h[56..64].copy_from_slice(&file.voxels.to_le_bytes());
    h[64..72].copy_from_slice(&(file.buffer.words().len() as u64).to_le_bytes());
    h
}

/// Words converted per chunk while reading or writing (4 MiB).
const CHUNK_WORDS: usize = 1 << 20;

impl SvdagFile {
    /// A file of `buffer` placed in `frame`; its voxel count is counted from the buffer.
    pub fn new(frame: GridFrame, buffer: WordBuffer) -> SvdagFile {
        let voxels = buffer.voxel_count();
        SvdagFile::counted(frame, buffer, voxels)
    }

    /// [`SvdagFile::new`] of a buffer known to hold `voxels` voxels (a model's count: counting
    /// them again took a few per cent of a build).
    pub(crate) fn counted(frame: GridFrame, buffer: WordBuffer, voxels: u64) -> SvdagFile {
        debug_assert_eq!(buffer.voxel_count(), voxels, "the buffer holds the voxels it is said to");
        SvdagFile { frame, voxels, buffer, colours: None, normals: None, part: None }
    }

    /// The file with voxel colours (in voxel order), which must be one a voxel.
    pub fn with_colours(self, colours: EncodedColours) -> Result<SvdagFile> {
        if colours.voxels != self.voxels {
            return Err(Error::ColourCount { colours: colours.voxels, voxels: self.voxels });
        }
        Ok(SvdagFile { colours: Some(colours), ..self })
    }

    /// The file with whichever of the colours and normals are given ([`SvdagFile::with_colours`],
    /// [`SvdagFile::with_normals`]).
    pub(crate) fn with_attributes(
        self,
        colours: Option<EncodedColours>,
        normals: Option<EncodedNormals>,
    ) -> Result<SvdagFile> {
        let file = match colours {
            Some(c) => self.with_colours(c)?,
            None => self,
        };
        match normals {
            Some(n) => file.with_normals(n),
            None => Ok(file),
        }
    }

    /// The voxel colours, when the file has them.
    pub fn colours(&self) -> Option<&EncodedColours> {
        self.colours.as_ref()
    }

    /// The voxel colours, taken out of the file (which then has none).
    pub fn take_colours(&mut self) -> Option<EncodedColours> {
        self.colours.take()
    }

    /// The file with voxel normals (in voxel order), which must be one a voxel.
    pub fn with_normals(self, normals: EncodedNormals) -> Result<SvdagFile> {
        if normals.voxels() != self.voxels {
            return Err(Error::ColourCount { colours: normals.voxels(), voxels: self.voxels });
        }
        Ok(SvdagFile { normals: Some(normals), ..self })
    }

    /// The voxel normals, when the file has them.
    pub fn normals(&self) -> Option<&EncodedNormals> {
        self.normals.as_ref()
    }

    /// The voxel normals, taken out of the file (which then has none).
    pub fn take_normals(&mut self) -> Option<EncodedNormals> {
        self.normals.take()
    }

    /// The world cube the grid spans.
    pub fn frame(&self) -> GridFrame {
        self.frame
    }

    /// Number of voxels (the header's, which equals the body's).
    pub fn voxels(&self) -> u64 {
        self.voxels
    }

    /// The word buffer (its depth and kind included).
    pub fn buffer(&self) -> &WordBuffer {
        &self.buffer
    }

    /// The word buffer, by value.
    pub fn into_buffer(self) -> WordBuffer {
        self.buffer
    }

    /// Writes the file atomically (a temporary file renamed into place).
    pub fn save(&self, path: impl AsRef<Path>) -> Result<()> {
        let mut header = header_bytes(self);
        let mut crc = crc32fast::Hasher::new();
        crc.update(&header[..72]);
        let mut bytes = Vec::with_capacity(4 * CHUNK_WORDS);
        for chunk in self.buffer.words().chunks(CHUNK_WORDS) {
            le_bytes(chunk, &mut bytes);
            crc.update(&bytes);
        }
        header[72..76].copy_from_slice(&crc.finalize().to_le_bytes());
        let sections: Vec<Section<'_>> = [
            self.colours.as_ref().map(|c| section(&COLOUR_SECTION, c.codec.id(), c.voxels, &c.words)),
            self.normals.as_ref().map(|n| section(&NORMAL_SECTION, n.codec_id(), n.voxels(), n.words())),
            self.part.as_ref().map(|p| section(&PART_SECTION, PART_FORMAT, self.voxels, p)),
        ]
        .into_iter()
        .flatten()
        .collect();
        write_atomically(path, |w| {
            w.write_all(&header)?;
            for chunk in self.buffer.words().chunks(CHUNK_WORDS) {
                le_bytes(chunk, &mut bytes);
                w.write_all(&bytes)?;
            }
            for s in &sections {
                s.write(w, &mut bytes)?;
            }
            Ok(())
        })
    }

    /// Reads a file: header, body in chunks, checksum, then the structural check of the words and
    /// the voxel count, within the budget of the environment.
    pub fn load(path: impl AsRef<Path>) -> Result<SvdagFile> {
        Self::load_within(path, &MemoryBudget::from_environment())
    }

    /// [`SvdagFile::load`] within `budget`: the file must be a regular file whose header announces
    /// no more words than the budget holds (checked before anything is allocated).
    pub fn load_within(path: impl AsRef<Path>, budget: &MemoryBudget) -> Result<SvdagFile> {
        let path = path.as_ref();
        let (f, len) = crate::fsutil::open_input(path, budget)?;
        Self::read_from(path, f.take(len), len, budget, false)
    }

    /// A part file (kind 3), read and checked as [`SvdagFile::load_within`] reads the others; its
    /// part section's words in `part`. [`SvdagFileProblem::NotPart`] for any other kind.
    pub(crate) fn load_part_within(path: &Path, budget: &MemoryBudget) -> Result<SvdagFile> {
        let (f, len) = crate::fsutil::open_input(path, budget)?;
        Self::read_from(path, f.take(len), len, budget, true)
    }

    /// A part file's header fields (depth, frame, voxels) and its part section's words, read
    /// from the header and the file's end without the body (whose checksum is checked when the
    /// part is loaded).
    pub(crate) fn read_part_header(path: &Path, budget: &MemoryBudget) -> Result<PartHeader> {
        use std::io::{Seek, SeekFrom};
        let problem = |p| Error::SvdagFile { path: path.to_owned(), problem: p };
        let (mut f, len) = crate::fsutil::open_input(path, budget)?;
        let mut h = [0u8; HEADER_BYTES];
        let got = read_up_to(&mut f, &mut h).map_err(|e| Error::io(path, e))?;
        let header = parse_header(&h, got, len).map_err(problem)?;
        if header.kind != PART_KIND {
            return Err(problem(SvdagFileProblem::NotPart));
        }
        let section_bytes = 4 * (SECTION_HEAD_WORDS + PART_WORDS + 1) as u64;
        if len < HEADER_BYTES as u64 + section_bytes {
            return Err(problem(SvdagFileProblem::BadPart(PART_SECTION.cut_short)));
        }
        f.seek(SeekFrom::Start(len - section_bytes)).map_err(|e| Error::io(path, e))?;
        let mut left = section_bytes;
        let (_, words) =
            read_section(&mut f, &mut left, header.voxels, budget, &PART_SECTION).map_err(|e| e.of(path))?;
        if words.len() != PART_WORDS {
            return Err(problem(SvdagFileProblem::BadPart(PART_SECTION.length)));
        }
        Ok(PartHeader {
            depth: header.depth,
            frame: header.frame,
            colours: header.flags & FLAG_COLOURS != 0,
            normals: header.flags & FLAG_NORMALS != 0,
            words,
        })
    }

    /// An `.svdag` file's bytes (`name` goes into errors), checked as [`SvdagFile::load_within`]
    /// checks a file: for files that come without a path (a browser's file picker).
    pub fn from_bytes(name: impl AsRef<Path>, bytes: &[u8], budget: &MemoryBudget) -> Result<SvdagFile> {
        Self::read_from(name.as_ref(), bytes, bytes.len() as u64, budget, false)
    }

    /// Reads the `len` bytes of `f` as an `.svdag` file named `path`: a part (kind 3) when
    /// `want_part`, any other kind otherwise.
    fn read_from(path: &Path, mut f: impl Read, len: u64, budget: &MemoryBudget, want_part: bool) -> Result<SvdagFile> {
        let problem = |p| Error::SvdagFile { path: path.to_owned(), problem: p };
        let mut h = [0u8; HEADER_BYTES];
        let got = read_up_to(&mut f, &mut h).map_err(|e| Error::io(path, e))?;
        let Header { kind: kind_code, depth, frame, flags, voxels, words } =
            parse_header(&h, got, len).map_err(problem)?;
        let kind = match kind_code {
            PART_KIND if !want_part => return Err(problem(SvdagFileProblem::IsPart)),
            PART_KIND => StructureKind::Dag,
            _ if want_part => return Err(problem(SvdagFileProblem::NotPart)),
            0 => StructureKind::Svo,
            1 => StructureKind::Dag,
            _ => StructureKind::Tdag,
        };
        Limit::HeaderWords.check(words, budget)?;
        let expected = (HEADER_BYTES as u64).saturating_add(words.saturating_mul(4));
        if (flags == 0 && expected != len) || expected > len {
            return Err(problem(SvdagFileProblem::SizeMismatch { expected, actual: len }));
        }
        let words = usize::try_from(words)
            .map_err(|_| problem(SvdagFileProblem::SizeMismatch { expected: words, actual: len }))?;
        let u32_at = |i: usize| u32::from_le_bytes(h[i..i + 4].try_into().expect("4 bytes"));
        let mut crc = crc32fast::Hasher::new();
        crc.update(&h[..72]);
        let mut body: Vec<u32> = Vec::with_capacity(words);
        let mut bytes = vec![0u8; 4 * CHUNK_WORDS];
        while body.len() < words {
            let n = (words - body.len()).min(CHUNK_WORDS);
            f.read_exact(&mut bytes[..4 * n]).map_err(|e| Error::io(path, e))?;
            crc.update(&bytes[..4 * n]);
            body.extend(bytes[..4 * n].chunks_exact(4).map(|b| u32::from_le_bytes(b.try_into().expect("4 bytes"))));
        }
        let computed = crc.finalize();
        let stored = u32_at(72);
        if computed != stored {
            return Err(problem(SvdagFileProblem::ChecksumMismatch { stored, computed }));
        }
        let (buffer, layout) = WordBuffer::from_words_with_layout(depth, kind, body)
            .map_err(|e| problem(SvdagFileProblem::Encoding(e)))?;
        let body_voxels = buffer.voxel_count_in(&layout);
        if body_voxels != voxels {
            return Err(problem(SvdagFileProblem::VoxelCountMismatch { header: voxels, body: body_voxels }));
        }
        let section_error = |e: SectionError| e.of(path);
        let mut left = len - expected;
        let mut last = None;
        let mut colours = None;
        if flags & FLAG_COLOURS != 0 {
            let (codec, words) =
                read_section(&mut f, &mut left, voxels, budget, &COLOUR_SECTION).map_err(section_error)?;
            let codec = ColourCodec::from_id(codec).expect("checked by read_section");
            colours = Some(
                EncodedColours::from_words(codec, voxels, words)
                    .map_err(|e| problem(SvdagFileProblem::BadColours(e)))?,
            );
            last = Some(&COLOUR_SECTION);
        }
        let mut normals = None;
        if flags & FLAG_NORMALS != 0 {
            let (codec, words) =
                read_section(&mut f, &mut left, voxels, budget, &NORMAL_SECTION).map_err(section_error)?;
            normals = Some(
                EncodedNormals::from_words(codec, voxels, words)
                    .map_err(|e| problem(SvdagFileProblem::BadNormals(e)))?,
            );
            last = Some(&NORMAL_SECTION);
        }
        let mut part = None;
        if flags & FLAG_PART != 0 {
            let (_, words) = read_section(&mut f, &mut left, voxels, budget, &PART_SECTION).map_err(section_error)?;
            if words.len() != PART_WORDS {
                return Err(problem(SvdagFileProblem::BadPart(PART_SECTION.length)));
            }
            part = Some(words);
            last = Some(&PART_SECTION);
        }
        if let (Some(kind), true) = (last, left != 0) {
            return Err(problem((kind.problem)(kind.length)));
        }
        Ok(SvdagFile { frame, voxels, buffer, colours, normals, part })
    }
}

/// What a part file's header and part section say ([`SvdagFile::read_part_header`]).
pub(crate) struct PartHeader {
    /// The body's depth.
    pub(crate) depth: Depth,
    pub(crate) frame: GridFrame,
    pub(crate) colours: bool,
    pub(crate) normals: bool,
    /// The part section's words.
    pub(crate) words: Vec<u32>,
}

/// The fields of a checked 80-byte header.
struct Header {
    kind: u32,
    depth: Depth,
    frame: GridFrame,
    flags: u32,
    voxels: u64,
    words: u64,
}

/// Checks the `got` header bytes of `h` (of a file of `len` bytes): magic, version, kind, depth,
/// frame, flags (a part, kind 3, has the part flag and only it has), reserved bytes.
fn parse_header(h: &[u8; HEADER_BYTES], got: usize, len: u64) -> std::result::Result<Header, SvdagFileProblem> {
    if got < MAGIC.len() || h[0..8] != MAGIC {
        return Err(SvdagFileProblem::BadMagic);
    }
    let u32_at = |i: usize| u32::from_le_bytes(h[i..i + 4].try_into().expect("4 bytes"));
    let u64_at = |i: usize| u64::from_le_bytes(h[i..i + 8].try_into().expect("8 bytes"));
    let f64_at = |i: usize| f64::from_le_bytes(h[i..i + 8].try_into().expect("8 bytes"));
    if got < 12 || !(OLDEST_VERSION..=VERSION).contains(&u32_at(8)) {
        let found = if got >= 12 { u32_at(8) } else { 0 };
        return Err(SvdagFileProblem::UnsupportedVersion { found, supported: VERSION });
    }
    if got < HEADER_BYTES {
        return Err(SvdagFileProblem::SizeMismatch { expected: HEADER_BYTES as u64, actual: len });
    }
    let kind = match u32_at(12) {
        2 if u32_at(8) < 3 => return Err(SvdagFileProblem::OldTdagLayout { version: u32_at(8) }),
        k @ 0..=PART_KIND => k,
        k => return Err(SvdagFileProblem::UnknownKind(k)),
    };
    let depth = Depth::new(u32_at(16)).map_err(|_| SvdagFileProblem::DepthOutOfRange(u32_at(16)))?;
    let origin = [f64_at(24), f64_at(32), f64_at(40)];
    let side = f64_at(48);
    if !(origin.iter().all(|c| c.is_finite()) && side.is_finite() && side > 0.0) {
        return Err(SvdagFileProblem::BadFrame { origin, side });
    }
    let flags = u32_at(20);
    // Flags came with version 3; before, the word was reserved.
    let part_flag = (flags & FLAG_PART != 0) != (kind == PART_KIND);
    if (flags & !(FLAG_COLOURS | FLAG_NORMALS | FLAG_PART) != 0 || (flags != 0 && u32_at(8) < 3))
        || part_flag
        || h[76..80] != [0; 4]
    {
        return Err(SvdagFileProblem::ReservedNotZero);
    }
    let voxels = u64_at(56);
    let words = u64_at(64);
    Ok(Header { kind, depth, frame: GridFrame { origin, side }, flags, voxels, words })
}

/// An attribute section as it is written: its first words (magic, codec, voxels, word count),
/// its data, and the CRC-32 of the section's bytes before it.
struct Section<'a> {
    head: [u32; 6],
    data: &'a [u32],
}

/// The section of `words` (borrowed: a copy of the data cost as many new pages as the data).
fn section<'a>(kind: &SectionKind, codec: u32, voxels: u64, words: &'a [u32]) -> Section<'a> {
    let (v, w) = (voxels, words.len() as u64);
    Section { head: [kind.magic, codec, v as u32, (v >> 32) as u32, w as u32, (w >> 32) as u32], data: words }
}

impl Section<'_> {
    /// Writes the section to `w` in chunks of at most [`CHUNK_WORDS`] (`bytes` their scratch),
    /// its CRC taken from the bytes as they are written and written after them.
    fn write(&self, w: &mut dyn std::io::Write, bytes: &mut Vec<u8>) -> std::io::Result<()> {
        let mut crc = crc32fast::Hasher::new();
        for chunk in std::iter::once(&self.head[..]).chain(self.data.chunks(CHUNK_WORDS)) {
            le_bytes(chunk, bytes);
            crc.update(bytes);
            w.write_all(bytes)?;
        }
        w.write_all(&crc.finalize().to_le_bytes())
    }
}

/// Why an attribute section cannot be read.
enum SectionError {
    Io(std::io::Error),
    Limit(Error),
    Bad(SvdagFileProblem),
}

impl SectionError {
    /// The error of the file at `path`.
    fn of(self, path: &Path) -> Error {
        match self {
            SectionError::Io(e) => Error::io(path, e),
            SectionError::Limit(e) => e,
            SectionError::Bad(p) => Error::SvdagFile { path: path.to_owned(), problem: p },
        }
    }
}

/// Reads an attribute section of `kind` from the `left` bytes after what came before (less what
/// it takes, on return) for `voxels` voxels: its codec and data words, their checksum checked.
/// The words' own rules are the caller's to check.
fn read_section(
    f: &mut impl Read,
    left: &mut u64,
    voxels: u64,
    budget: &MemoryBudget,
    kind: &SectionKind,
) -> std::result::Result<(u32, Vec<u32>), SectionError> {
    let bad = |what| SectionError::Bad((kind.problem)(what));
    let mut head = [0u8; 4 * SECTION_HEAD_WORDS];
    if *left < head.len() as u64 + 4 {
        return Err(bad(kind.cut_short));
    }
    f.read_exact(&mut head).map_err(SectionError::Io)?;
    let word = |i: usize| u32::from_le_bytes(head[4 * i..4 * i + 4].try_into().expect("4 bytes"));
    if word(0) != kind.magic {
        return Err(bad(kind.bad_magic));
    }
    let codec = word(1);
    if !(kind.known_codec)(codec) {
        return Err(bad(kind.unknown_codec));
    }
    let section_voxels = u64::from(word(2)) | u64::from(word(3)) << 32;
    let words = u64::from(word(4)) | u64::from(word(5)) << 32;
    if section_voxels != voxels {
        return Err(bad(kind.voxel_count));
    }
    Limit::HeaderWords.check(words, budget).map_err(SectionError::Limit)?;
    let needed = (head.len() as u64 + 4).saturating_add(words.saturating_mul(4));
    if *left < needed {
        return Err(bad(kind.length));
    }
    *left -= needed;
    let mut crc = crc32fast::Hasher::new();
    crc.update(&head);
    let mut data = Vec::with_capacity(words as usize);
    let mut bytes = vec![0u8; 4 * CHUNK_WORDS];
    while (data.len() as u64) < words {
        let n = (words as usize - data.len()).min(CHUNK_WORDS);
        f.read_exact(&mut bytes[..4 * n]).map_err(SectionError::Io)?;
        crc.update(&bytes[..4 * n]);
        data.extend(bytes[..4 * n].chunks_exact(4).map(|b| u32::from_le_bytes(b.try_into().expect("4 bytes"))));
    }
    let mut stored = [0u8; 4];
    f.read_exact(&mut stored).map_err(SectionError::Io)?;
    if crc.finalize() != u32::from_le_bytes(stored) {
        return Err(bad(kind.checksum));
    }
    Ok((codec, data))
}

fn le_bytes(words: &[u32], out: &mut Vec<u8>) {
    // Sized first, then filled four bytes a word (a loop the compiler turns into copies; an
    // extend from a flattened iterator went byte by byte).
    out.clear();
    out.resize(4 * words.len(), 0);
    for (bytes, w) in out.chunks_exact_mut(4).zip(words) {
        bytes.copy_from_slice(&w.to_le_bytes());
    }
}

fn read_up_to(f: &mut impl Read, buf: &mut [u8]) -> std::io::Result<usize> {
    let mut got = 0;
    while got < buf.len() {
        match f.read(&mut buf[got..])? {
            0 => break,
            n => got += n,
        }
    }
    Ok(got)
}
