//! The `.svdag` file: a fixed 80-byte header and the word buffer as its body.
//!
//! | bytes | field |
//! |---|---|
//! | 0–7 | magic `\x89SVDAG\r\n` (catches text-mode transfers like PNG's) |
//! | 8–11 | format version, `u32` = 2 (1 is still read for SVOs and DAGs) |
//! | 12–15 | structure kind, `u32`: 0 = SVO, 1 = DAG, 2 = TDAG |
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
//! Everything is little-endian. The body is the GPU buffer as is: loading reads it in one go, with
//! no per-node parsing, then checks the checksum and the structure. Files are written atomically.

use crate::budget::{Limit, MemoryBudget};
use crate::encode::WordBuffer;
use crate::error::SvdagFileProblem;
use crate::fsutil::write_atomically;
use crate::voxelize::GridFrame;
use crate::{ColourCodec, Depth, EncodedColours, Error, Result, StructureKind};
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
}

/// Bit of the header's flags word (bytes 20–23): a colour section follows the body.
const FLAG_COLOURS: u32 = 1;
/// The colour section's first word, `COLR` in ASCII.
const COLOUR_MAGIC: u32 = u32::from_le_bytes(*b"COLR");
/// Words of the colour section before its colours: magic, codec, voxels (2), words (2).
const COLOUR_HEADER_WORDS: usize = 6;

fn header_bytes(file: &SvdagFile) -> [u8; HEADER_BYTES] {
    let mut h = [0u8; HEADER_BYTES];
    h[0..8].copy_from_slice(&MAGIC);
    h[8..12].copy_from_slice(&VERSION.to_le_bytes());
    let kind: u32 = match file.buffer.kind() {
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
    if file.colours.is_some() {
        h[20..24].copy_from_slice(&FLAG_COLOURS.to_le_bytes());
    }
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
        SvdagFile { frame, voxels, buffer, colours: None }
    }

    /// The file with voxel colours (in voxel order), which must be one a voxel.
    pub fn with_colours(self, colours: EncodedColours) -> Result<SvdagFile> {
        if colours.voxels != self.voxels {
            return Err(Error::ColourCount { colours: colours.voxels, voxels: self.voxels });
        }
        Ok(SvdagFile { colours: Some(colours), ..self })
    }

    /// The voxel colours, when the file has them.
    pub fn colours(&self) -> Option<&EncodedColours> {
        self.colours.as_ref()
    }

    /// The voxel colours, taken out of the file (which then has none).
    pub fn take_colours(&mut self) -> Option<EncodedColours> {
        self.colours.take()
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
        let section = self.colours.as_ref().map(colour_section);
        write_atomically(path, |w| {
            w.write_all(&header)?;
            for chunk in self.buffer.words().chunks(CHUNK_WORDS) {
                le_bytes(chunk, &mut bytes);
                w.write_all(&bytes)?;
            }
            if let Some(section) = &section {
                for chunk in section.chunks(CHUNK_WORDS) {
                    le_bytes(chunk, &mut bytes);
                    w.write_all(&bytes)?;
                }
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
        let problem = |p| Error::SvdagFile { path: path.to_owned(), problem: p };
        let (f, len) = crate::fsutil::open_input(path, budget)?;
        let mut f = f.take(len);
        let mut h = [0u8; HEADER_BYTES];
        let got = read_up_to(&mut f, &mut h).map_err(|e| Error::io(path, e))?;
        if got < MAGIC.len() || h[0..8] != MAGIC {
            return Err(problem(SvdagFileProblem::BadMagic));
        }
        let u32_at = |i: usize| u32::from_le_bytes(h[i..i + 4].try_into().expect("4 bytes"));
        let u64_at = |i: usize| u64::from_le_bytes(h[i..i + 8].try_into().expect("8 bytes"));
        let f64_at = |i: usize| f64::from_le_bytes(h[i..i + 8].try_into().expect("8 bytes"));
        if got < 12 || !(OLDEST_VERSION..=VERSION).contains(&u32_at(8)) {
            let found = if got >= 12 { u32_at(8) } else { 0 };
            return Err(problem(SvdagFileProblem::UnsupportedVersion { found, supported: VERSION }));
        }
        if got < HEADER_BYTES {
            return Err(problem(SvdagFileProblem::SizeMismatch { expected: HEADER_BYTES as u64, actual: len }));
        }
        let kind = match u32_at(12) {
            0 => StructureKind::Svo,
            1 => StructureKind::Dag,
            2 if u32_at(8) < 3 => return Err(problem(SvdagFileProblem::OldTdagLayout { version: u32_at(8) })),
            2 => StructureKind::Tdag,
            k => return Err(problem(SvdagFileProblem::UnknownKind(k))),
        };
        let depth = Depth::new(u32_at(16)).map_err(|_| problem(SvdagFileProblem::DepthOutOfRange(u32_at(16))))?;
        let origin = [f64_at(24), f64_at(32), f64_at(40)];
        let side = f64_at(48);
        if !(origin.iter().all(|c| c.is_finite()) && side.is_finite() && side > 0.0) {
            return Err(problem(SvdagFileProblem::BadFrame { origin, side }));
        }
        let flags = u32_at(20);
        // Flags came with version 3; before, the word was reserved.
        if (flags & !FLAG_COLOURS != 0 || (flags != 0 && u32_at(8) < 3)) || h[76..80] != [0; 4] {
            return Err(problem(SvdagFileProblem::ReservedNotZero));
        }
        let voxels = u64_at(56);
        let words = u64_at(64);
        Limit::HeaderWords.check(words, budget)?;
        let expected = (HEADER_BYTES as u64).saturating_add(words.saturating_mul(4));
        if (flags == 0 && expected != len) || expected > len {
            return Err(problem(SvdagFileProblem::SizeMismatch { expected, actual: len }));
        }
        let words = usize::try_from(words)
            .map_err(|_| problem(SvdagFileProblem::SizeMismatch { expected: words, actual: len }))?;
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
        let colours = if flags & FLAG_COLOURS != 0 {
            Some(read_colour_section(&mut f, len - expected, voxels, budget).map_err(|e| match e {
                SectionError::Io(e) => Error::io(path, e),
                SectionError::Limit(e) => e,
                SectionError::Bad(p) => problem(p),
            })?)
        } else {
            None
        };
        Ok(SvdagFile { frame: GridFrame { origin, side }, voxels, buffer, colours })
    }
}

/// The colour section's words: magic, codec, voxels, word count, the colours, and the CRC-32 of
/// the section's bytes before it.
fn colour_section(c: &EncodedColours) -> Vec<u32> {
    let (v, w) = (c.voxels, c.words.len() as u64);
    let mut out = vec![COLOUR_MAGIC, c.codec.id(), v as u32, (v >> 32) as u32, w as u32, (w >> 32) as u32];
    out.extend_from_slice(&c.words);
    let mut crc = crc32fast::Hasher::new();
    let mut bytes = Vec::new();
    le_bytes(&out, &mut bytes);
    crc.update(&bytes);
    out.push(crc.finalize());
    out
}

/// Why a colour section cannot be read.
enum SectionError {
    Io(std::io::Error),
    Limit(Error),
    Bad(SvdagFileProblem),
}

/// Reads the colour section, the `left` bytes after the body, for `voxels` voxels.
fn read_colour_section(
    f: &mut impl Read,
    left: u64,
    voxels: u64,
    budget: &MemoryBudget,
) -> std::result::Result<EncodedColours, SectionError> {
    let bad = |what| SectionError::Bad(SvdagFileProblem::BadColours(what));
    let mut head = [0u8; 4 * COLOUR_HEADER_WORDS];
    if left < head.len() as u64 + 4 {
        return Err(bad("the colour section is cut short"));
    }
    f.read_exact(&mut head).map_err(SectionError::Io)?;
    let word = |i: usize| u32::from_le_bytes(head[4 * i..4 * i + 4].try_into().expect("4 bytes"));
    if word(0) != COLOUR_MAGIC {
        return Err(bad("the colour section does not start with COLR"));
    }
    let codec = ColourCodec::from_id(word(1)).ok_or(bad("an unknown colour codec"))?;
    let section_voxels = u64::from(word(2)) | u64::from(word(3)) << 32;
    let words = u64::from(word(4)) | u64::from(word(5)) << 32;
    if section_voxels != voxels {
        return Err(bad("the colour section's voxel count is not the header's"));
    }
    Limit::HeaderWords.check(words, budget).map_err(SectionError::Limit)?;
    if left != head.len() as u64 + 4 * words + 4 {
        return Err(bad("the colour section's length is not the one it announces"));
    }
    let mut crc = crc32fast::Hasher::new();
    crc.update(&head);
    let mut colours = Vec::with_capacity(words as usize);
    let mut bytes = vec![0u8; 4 * CHUNK_WORDS];
    while (colours.len() as u64) < words {
        let n = (words as usize - colours.len()).min(CHUNK_WORDS);
        f.read_exact(&mut bytes[..4 * n]).map_err(SectionError::Io)?;
        crc.update(&bytes[..4 * n]);
        colours.extend(bytes[..4 * n].chunks_exact(4).map(|b| u32::from_le_bytes(b.try_into().expect("4 bytes"))));
    }
    let mut stored = [0u8; 4];
    f.read_exact(&mut stored).map_err(SectionError::Io)?;
    if crc.finalize() != u32::from_le_bytes(stored) {
        return Err(bad("the colour section's checksum does not match"));
    }
    EncodedColours::from_words(codec, voxels, colours).map_err(bad)
}

fn le_bytes(words: &[u32], out: &mut Vec<u8>) {
    out.clear();
    out.extend(words.iter().flat_map(|w| w.to_le_bytes()));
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
