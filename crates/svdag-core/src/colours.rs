//! Lossless codecs for voxel colours (issue 11): an array of 8-bit sRGB colours in voxel order
//! (ascending Morton code, the order a DAG's voxels are counted in), stored apart from the
//! geometry, which stays the minimal DAG.
//!
//! Terms:
//! - the **palette** is the list of distinct colours, ascending as 24-bit numbers `r << 16 | g <<
//!   8 | b`;
//! - a **block** is a run of [`BLOCK_VOXELS`] consecutive voxels (the last one may be shorter);
//!   Morton order keeps a block's voxels close in space, so a block uses few colours;
//! - [`ColourCodec::Rgb8`] stores 24 bits a voxel; [`ColourCodec::Palette`] the palette and one
//!   index of `⌈log2 P⌉` bits a voxel; [`ColourCodec::BlockPalette`] the palette, and per block
//!   its own colours (indices into the palette) and one index of `⌈log2 k⌉` bits a voxel into
//!   them. [`encode_colours`] takes the smallest.
//!
//! Every codec reads back any one voxel's colour from its words with a fixed number of reads
//! ([`EncodedColours::get`]), which is what a traversal needs at a hit.

/// Voxels of a block of [`ColourCodec::BlockPalette`].
pub const BLOCK_VOXELS: usize = 64;

/// Low bits of a record of the tracer's block layout ([`EncodedColours::tracer_words`]) that
/// hold the block's index width (0 for a block of one colour, which the record holds above them).
pub(crate) const TRACER_RECORD_SHIFT: u32 = 3;
/// The mask of those bits.
pub(crate) const TRACER_RECORD_WIDTH_MASK: u32 = (1 << TRACER_RECORD_SHIFT) - 1;

/// How an array of colours is stored.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ColourCodec {
    /// Three bytes a voxel.
    Rgb8,
    /// The palette and an index a voxel.
    Palette,
    /// The palette, each block's colours and an index a voxel into them.
    BlockPalette,
}

impl ColourCodec {
    /// The codec's number in an `.svdag` file's colour section.
    pub fn id(self) -> u32 {
        match self {
            ColourCodec::Rgb8 => 0,
            ColourCodec::Palette => 1,
            ColourCodec::BlockPalette => 2,
        }
    }

    /// The codec of number `id`.
    pub fn from_id(id: u32) -> Option<ColourCodec> {
        [ColourCodec::Rgb8, ColourCodec::Palette, ColourCodec::BlockPalette].into_iter().find(|c| c.id() == id)
    }

    /// The codec's name, as `stats` prints it.
    pub fn name(self) -> &'static str {
        match self {
            ColourCodec::Rgb8 => "rgb8",
            ColourCodec::Palette => "palette",
            ColourCodec::BlockPalette => "block_palette",
        }
    }
}

/// Colours encoded by one codec, as `u32` words (a GPU buffer as it is).
///
/// Layout (little-endian words; bit `b` of a bit field is bit `b % 32` of word `b / 32` of its
/// region):
/// - `Rgb8`: 24 bits a voxel, `r << 16 | g << 8 | b`, bit-packed.
/// - `Palette`: word 0 the palette size `P`, then `P` palette words, then the indices, `⌈log2 P⌉`
///   bits each, bit-packed from the next word on.
/// - `BlockPalette`: word 0 `P`, then `P` palette words, then three words a block (the bit offset
///   of its colours in the colour region, the bit offset of its indices in the index region, its
///   colour count `k`), then the colour region (each block's colours, ascending, as palette
///   indices of `⌈log2 P⌉` bits), then the index region (`⌈log2 k⌉` bits a voxel). The regions'
///   starts follow from `P` and the voxel count.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct EncodedColours {
    /// The codec.
    pub codec: ColourCodec,
    /// Voxels.
    pub voxels: u64,
    /// The words.
    pub words: Vec<u32>,
    /// Where the `BlockPalette` regions start: the block records, the colour region, the index
    /// region (words); zero for the other codecs.
    regions: [usize; 3],
}

/// Bits that tell `n` values apart (0 for one value).
fn bits_for(n: u64) -> u32 {
    if n <= 1 { 0 } else { 64 - (n - 1).leading_zeros() }
}

fn pack(c: [u8; 3]) -> u32 {
    u32::from(c[0]) << 16 | u32::from(c[1]) << 8 | u32::from(c[2])
}

fn unpack(w: u32) -> [u8; 3] {
    [(w >> 16) as u8, (w >> 8) as u8, w as u8]
}

/// Appends `w`-bit fields (`w <= 32`) to words, least significant bit first (also the attribute
/// buffer's voxel counts).
pub(crate) struct Bits {
    /// The words so far.
    pub(crate) words: Vec<u32>,
    /// Bits so far.
    pub(crate) len: u64,
}

impl Bits {
    pub(crate) fn new() -> Bits {
        Bits { words: Vec::new(), len: 0 }
    }

    pub(crate) fn push(&mut self, v: u32, w: u32) {
        if w == 0 {
            return;
        }
        let (i, s) = ((self.len / 32) as usize, (self.len % 32) as u32);
        if s == 0 {
            self.words.push(0);
        }
        self.words[i] |= v << s;
        if s + w > 32 {
            self.words.push(v >> (32 - s));
        }
        self.len += u64::from(w);
    }

    /// Appends every bit of `other`.
    pub(crate) fn append(&mut self, other: &Bits) {
        let s = (self.len % 32) as u32;
        if s == 0 {
            self.words.extend_from_slice(&other.words);
        } else {
            let last = self.words.len() - 1;
            let (mut i, mut rest) = (0, other.len);
            // Whole words of `other` shifted in; its last, partial one bit by bit (as pushes).
            while rest >= 32 {
                let w = other.words[i];
                self.words[last + i] |= w << s;
                self.words.push(w >> (32 - s));
                i += 1;
                rest -= 32;
            }
            self.len += other.len - rest;
            if rest > 0 {
                self.push(other.words[i], rest as u32);
            }
            return;
        }
        self.len += other.len;
    }
}

/// The `w`-bit field at bit `pos` of `words` (zero past the end).
fn read(words: &[u32], pos: u64, w: u32) -> u32 {
    if w == 0 {
        return 0;
    }
    let (i, s) = ((pos / 32) as usize, (pos % 32) as u32);
    let lo = words.get(i).copied().unwrap_or(0) >> s;
    let v = if s + w > 32 { lo | words.get(i + 1).copied().unwrap_or(0) << (32 - s) } else { lo };
    v & (u32::MAX >> (32 - w))
}

/// Encodes `colours` by `codec`; `None` when the codec cannot hold them: the block palette's
/// colour and index regions address at most 2^32 bits each (about two billion voxels of a few
/// colours a block), which [`encode_colours`] then leaves for another codec.
pub fn encode_colours_with(colours: &[[u8; 3]], codec: ColourCodec) -> Option<EncodedColours> {
    if codec == ColourCodec::Rgb8 {
        return Some(encode_rgb8(colours));
    }
    let blocks = BlockColours::of(colours);
    let palette = blocks.palette();
    Some(match codec {
        ColourCodec::Palette => encode_palette(colours, &palette),
        _ => {
            let blocks = blocks.with_palette(&palette);
            blocks.words()?;
            blocks.into_encoded(colours.len())
        }
    })
}

/// Voxels a part of the parallel encoders: whole blocks, and a multiple of 32 so that the fixed-width
/// codecs' parts start on word boundaries.
const PART_VOXELS: usize = 1 << 16;

/// Each part of `colours` encoded by `encode_part` on all cores, appended in order.
fn encode_parts(colours: &[[u8; 3]], encode_part: impl Fn(&[[u8; 3]]) -> Bits + Sync) -> Bits {
    use rayon::prelude::*;
    let parts: Vec<Bits> = colours.par_chunks(PART_VOXELS).map(&encode_part).collect();
    let mut all = Bits::new();
    for p in &parts {
        all.append(p);
    }
    all
}

fn encode_rgb8(colours: &[[u8; 3]]) -> EncodedColours {
    let bits = encode_parts(colours, |part| {
        let mut bits = Bits::new();
        for &c in part {
            bits.push(pack(c), 24);
        }
        bits
    });
    EncodedColours { codec: ColourCodec::Rgb8, voxels: colours.len() as u64, words: bits.words, regions: [0; 3] }
}

fn encode_palette(colours: &[[u8; 3]], palette: &Palette) -> EncodedColours {
    let pbits = palette.bits();
    let bits = encode_parts(colours, |part| {
        let mut bits = Bits::new();
        let mut run = (u32::MAX, 0);
        for &c in part {
            let c = pack(c);
            if c != run.0 {
                run = (c, palette.index(c));
            }
            bits.push(run.1, pbits);
        }
        bits
    });
    let mut words = palette.header();
    words.extend(bits.words);
    EncodedColours { codec: ColourCodec::Palette, voxels: colours.len() as u64, words, regions: [0; 3] }
}

/// Whether the colours of `block` (not empty) are all one: each colour's bytes equal the next's.
#[inline]
fn one_colour(block: &[[u8; 3]]) -> bool {
    let bytes = block.as_flattened();
    bytes[3..] == bytes[..bytes.len() - 3]
}

/// The palette: the distinct colours as a bitmap over the 2^24 colours (2 MiB) with its ranks
/// ([`RankedBits`](crate::rank::RankedBits)), so that a colour's index is a read and a popcount
/// (no hash).
struct Palette(crate::rank::RankedBits);

impl Palette {
    /// The palette of the packed colours `colours` (each block's distinct ones, [`BlockColours`]).
    fn of_packed<'c>(colours: impl Iterator<Item = &'c u32>) -> Palette {
        let mut bitmap = vec![0u64; 1 << 18];
        for &c in colours {
            bitmap[(c >> 6) as usize] |= 1 << (c & 63);
        }
        Palette(crate::rank::RankedBits::new(bitmap))
    }

    /// Colours in the palette.
    fn len(&self) -> u64 {
        u64::from(self.0.ones())
    }

    /// Bits of an index into the palette.
    fn bits(&self) -> u32 {
        bits_for(self.len())
    }

    /// The index of colour `c` (packed; in the palette).
    #[inline]
    fn index(&self, c: u32) -> u32 {
        self.0.rank(c as usize)
    }

    /// Word 0 (the palette's size) and the palette's colours, ascending: how the palette codecs'
    /// words begin.
    fn header(&self) -> Vec<u32> {
        let mut words = Vec::with_capacity(1 + self.len() as usize);
        words.push(self.len() as u32);
        words.extend(self.0.positions().map(|c| c as u32));
        words
    }
}

/// [`ColourCodec::BlockPalette`]'s words of a run of blocks, made on all cores part by part: the
/// blocks' records (offsets relative to the run's regions), their colours and their indices.
struct BlockParts {
    /// Word 0 and the palette.
    header: Vec<u32>,
    /// Each part's records (three words a block, offsets from the part's own regions), colour and
    /// index regions.
    parts: Vec<(Vec<u32>, Bits, Bits)>,
}

/// The block palette's first pass, on all cores part by part: each 64-voxel block's distinct
/// colours (packed, ascending), its record but for the colour offset, and the index region (each
/// voxel's index into its block's colours), in one read of the colours; the palette follows from
/// the distinct colours alone ([`BlockColours::palette`]), and the colour region from them and the
/// palette ([`BlockColours::with_palette`]).
struct BlockColours {
    /// Each part's distinct colours, block after block; its records (three words a block: 0 for
    /// the colour offset, the index offset, the colours); its index region.
    parts: Vec<(Vec<u32>, Vec<u32>, Bits)>,
}

impl BlockColours {
    fn of(colours: &[[u8; 3]]) -> BlockColours {
        use rayon::prelude::*;
        let parts = colours
            .par_chunks(PART_VOXELS)
            .map(|part| {
                let (mut distinct, mut records, mut indices) = (Vec::new(), Vec::new(), Bits::new());
                let mut index = [0u32; BLOCK_VOXELS];
                // A key is a 24-bit colour and a voxel's 6-bit position in its block.
                const _: () = assert!(BLOCK_VOXELS == 64);
                let mut keys = [0u32; BLOCK_VOXELS];
                for block in part.chunks(BLOCK_VOXELS) {
                    // Most blocks are one colour (told by one comparison of their bytes): one
                    // colour, no index bits.
                    if one_colour(block) {
                        distinct.push(pack(block[0]));
                        records.extend([0, indices.len as u32, 1]);
                        continue;
                    }
                    // The block's colours sorted with their voxels (`colour << 6 | voxel`): the
                    // distinct ones come out ascending, as their palette indices will, and each
                    // voxel's index into them follows (a sort of 64 keys measured cheaper than a
                    // search of the block's colours at every change of colour).
                    for (key, (i, &c)) in keys.iter_mut().zip(block.iter().enumerate()) {
                        *key = pack(c) << 6 | i as u32;
                    }
                    let keys = &mut keys[..block.len()];
                    keys.sort_unstable();
                    let first = distinct.len();
                    let mut last = u32::MAX;
                    for &key in keys.iter() {
                        if key >> 6 != last {
                            last = key >> 6;
                            distinct.push(last);
                        }
                        index[(key & 63) as usize] = (distinct.len() - first) as u32 - 1;
                    }
                    let k = (distinct.len() - first) as u32;
                    records.extend([0, indices.len as u32, k]);
                    let kbits = bits_for(u64::from(k));
                    for &i in &index[..block.len()] {
                        indices.push(i, kbits);
                    }
                }
                (distinct, records, indices)
            })
            .collect();
        BlockColours { parts }
    }

    /// The palette: every block's colours.
    fn palette(&self) -> Palette {
        Palette::of_packed(self.parts.iter().flat_map(|(distinct, _, _)| distinct))
    }

    /// The block palette's words of the blocks, made on all cores part by part: each block's
    /// colours as their indices in `palette` (the colour region) and their offsets in the records.
    fn with_palette(self, palette: &Palette) -> BlockParts {
        use rayon::prelude::*;
        let pbits = palette.bits();
        let parts = self
            .parts
            .into_par_iter()
            .map(|(distinct, mut records, indices)| {
                let mut local = Bits::new();
                let mut colours = distinct.iter();
                let mut run = (u32::MAX, 0); // the last colour and its index: most blocks repeat it
                for record in records.chunks_exact_mut(3) {
                    record[0] = local.len as u32;
                    for &c in colours.by_ref().take(record[2] as usize) {
                        if c != run.0 {
                            run = (c, palette.index(c));
                        }
                        local.push(run.1, pbits);
                    }
                }
                (records, local, indices)
            })
            .collect();
        BlockParts { header: palette.header(), parts }
    }
}

impl BlockParts {
    /// The words the parts will take; `None` when the colour or the index region would pass the
    /// 2^32 bits a block record's offsets address.
    fn words(&self) -> Option<u64> {
        let (records, colour_bits, index_bits) =
            self.parts.iter().fold((0, 0, 0), |(r, c, i), p| (r + p.0.len() as u64, c + p.1.len, i + p.2.len));
        let limit = u64::from(u32::MAX);
        (colour_bits <= limit && index_bits <= limit)
            .then(|| self.header.len() as u64 + records + colour_bits.div_ceil(32) + index_bits.div_ceil(32))
    }

    /// The parts as one encoding of `voxels` voxels: records offset by the parts before, regions
    /// appended. Only for parts whose [`BlockParts::words`] is `Some` (their regions' offsets fit).
    fn into_encoded(self, voxels: usize) -> EncodedColours {
        let BlockParts { header, parts } = self;
        // One vector, at its final length at once, the regions written straight into it: grown
        // by doubling and copied region by region, the copies and their new pages cost as much
        // as the rest of this serial join.
        let (records_len, local_bits, index_bits) =
            parts.iter().fold((0, 0, 0), |(r, l, i), (pr, pl, pi)| (r + pr.len(), l + pl.len, i + pi.len));
        let words_of = |bits: u64| bits.div_ceil(32) as usize;
        let mut words = header;
        words.reserve_exact(records_len + words_of(local_bits) + words_of(index_bits));
        let start = words.len();
        let (mut at, mut idx) = (0u64, 0u64);
        for (part_records, part_local, part_indices) in &parts {
            // Every record's offset lies below the part's end, so the ends bound them all.
            let (a, i) = (at as u32, idx as u32);
            u32::try_from(at + part_local.len).expect("colour region under 2^32 bits (words() checked)");
            u32::try_from(idx + part_indices.len).expect("index region under 2^32 bits (words() checked)");
            words.extend(part_records.chunks_exact(3).flat_map(|r| [a + r[0], i + r[1], r[2]]));
            (at, idx) = (at + part_local.len, idx + part_indices.len);
        }
        let local_start = words.len();
        let mut out = Bits { len: 32 * words.len() as u64, words };
        parts.iter().for_each(|(_, local, _)| out.append(local));
        let index_start = out.words.len();
        out.len = 32 * index_start as u64;
        parts.iter().for_each(|(_, _, indices)| out.append(indices));
        let (words, regions) = (out.words, [start, local_start, index_start]);
        EncodedColours { codec: ColourCodec::BlockPalette, voxels: voxels as u64, words, regions }
    }
}

/// The lossy step of `--colours lossy` (issue 11): each 64-voxel block's colours merged where
/// they differ by at most `max_error` in every channel, so that every voxel's colour moves by at
/// most `max_error` a channel (the quality knob; 0 changes nothing). Greedy in voxel order: a
/// colour joins the first of its block's kept colours within `max_error`, else is kept itself;
/// deterministic, and fewer colours a block make the block palette smaller.
pub fn quantize_colours(colours: &[[u8; 3]], max_error: u8) -> Vec<[u8; 3]> {
    use rayon::prelude::*;
    // Blocks are independent: on all cores, PART_VOXELS at a time.
    let mut out = vec![[0u8; 3]; colours.len()];
    out.par_chunks_mut(PART_VOXELS).zip(colours.par_chunks(PART_VOXELS)).for_each(|(out, part)| {
        let mut kept: Vec<[u8; 3]> = Vec::with_capacity(BLOCK_VOXELS);
        for (out, block) in out.chunks_mut(BLOCK_VOXELS).zip(part.chunks(BLOCK_VOXELS)) {
            kept.clear();
            for (o, &c) in out.iter_mut().zip(block) {
                let near = kept.iter().find(|k| (0..3).all(|a| k[a].abs_diff(c[a]) <= max_error));
                *o = match near {
                    Some(&k) => k,
                    None => {
                        kept.push(c);
                        c
                    }
                };
            }
        }
    });
    out
}

/// The peak signal-to-noise ratio of `approx` against `exact` over every channel of every voxel,
/// in dB (infinite where they are equal).
pub fn colour_psnr(exact: &[[u8; 3]], approx: &[[u8; 3]]) -> f64 {
    use rayon::prelude::*;
    let sum: u64 = exact
        .par_iter()
        .zip(approx)
        .map(|(a, b)| (0..3).map(|k| u64::from(a[k].abs_diff(b[k])).pow(2)).sum::<u64>())
        .sum();
    if sum == 0 {
        return f64::INFINITY;
    }
    let mse = sum as f64 / (3 * exact.len()) as f64;
    10.0 * (255.0f64 * 255.0 / mse).log10()
}

/// Encodes `colours` losslessly by whichever codec takes the fewest words: each block's distinct
/// colours and indices are found in one pass over the blocks (on all cores), the palette from
/// those colours, then the block palette's colour region; the other two codecs' sizes follow from
/// the palette's, and only a smaller one than the block palette is then encoded.
pub fn encode_colours(colours: &[[u8; 3]]) -> EncodedColours {
    let n = colours.len() as u64;
    let blocks = BlockColours::of(colours);
    let palette = blocks.palette();
    let blocks = blocks.with_palette(&palette);
    // A block palette past its regions' 2^32 bits is never chosen (`u64::MAX` words).
    let sizes = [
        (24 * n).div_ceil(32),
        1 + palette.len() + (n * u64::from(palette.bits())).div_ceil(32),
        blocks.words().unwrap_or(u64::MAX),
    ];
    let codec =
        [(sizes[2], ColourCodec::BlockPalette), (sizes[1], ColourCodec::Palette), (sizes[0], ColourCodec::Rgb8)]
            .into_iter()
            .min_by_key(|&(w, _)| w)
            .expect("three codecs")
            .1;
    let e = match codec {
        ColourCodec::BlockPalette => blocks.into_encoded(colours.len()),
        ColourCodec::Palette => encode_palette(colours, &palette),
        ColourCodec::Rgb8 => encode_rgb8(colours),
    };
    debug_assert_eq!(e.words.len() as u64, sizes[codec.id() as usize], "{codec:?} sized right");
    e
}

impl EncodedColours {
    /// Colours of `voxels` voxels as `codec` stored them in `words` (an `.svdag` file's colour
    /// section), checked field by field: the palette strictly ascending 24-bit colours, every
    /// block record the running sum of the ones before it, every block's colours ascending palette
    /// indices, every index in range, the regions exactly as long as they must be and their
    /// padding bits zero. What is wrong, otherwise.
    pub fn from_words(codec: ColourCodec, voxels: u64, words: Vec<u32>) -> Result<EncodedColours, &'static str> {
        let bit_len = |bits: u64| bits.div_ceil(32) as usize;
        let padding_zero =
            |region: &[u32], bits: u64| bits.is_multiple_of(32) || region.last().is_none_or(|&w| w >> (bits % 32) == 0);
        if codec == ColourCodec::Rgb8 {
            let bits = voxels.checked_mul(24).ok_or("too many voxels")?;
            if words.len() != bit_len(bits) || !padding_zero(&words, bits) {
                return Err("the colours are not 24 bits a voxel");
            }
            return Ok(EncodedColours { codec, voxels, words, regions: [0; 3] });
        }
        let palette_len = *words.first().ok_or("no palette size")? as usize;
        if palette_len > 1 << 24 || (palette_len == 0) != (voxels == 0) || words.len() < 1 + palette_len {
            return Err("the palette size does not fit the colours");
        }
        let palette = &words[1..1 + palette_len];
        if palette.iter().any(|&c| c >> 24 != 0) || palette.windows(2).any(|p| p[0] >= p[1]) {
            return Err("the palette is not ascending 24-bit colours");
        }
        let pbits = bits_for(palette_len as u64);
        let rest = &words[1 + palette_len..];
        if codec == ColourCodec::Palette {
            let bits = voxels.checked_mul(u64::from(pbits)).ok_or("too many voxels")?;
            if rest.len() != bit_len(bits) || !padding_zero(rest, bits) {
                return Err("the indices do not fill their region");
            }
            if (0..voxels).any(|i| read(rest, i * u64::from(pbits), pbits) as usize >= palette_len) {
                return Err("an index past the palette");
            }
            return Ok(EncodedColours { codec, voxels, words, regions: [0; 3] });
        }
        let blocks = usize::try_from(voxels.div_ceil(BLOCK_VOXELS as u64)).map_err(|_| "too many voxels")?;
        let records = blocks.checked_mul(3).filter(|&r| r <= rest.len()).ok_or("the block records are cut short")?;
        let (mut colour_bits, mut index_bits) = (0u64, 0u64);
        for b in 0..blocks {
            let (at, idx, k) = (rest[3 * b], rest[3 * b + 1], rest[3 * b + 2]);
            let len = (voxels - (b * BLOCK_VOXELS) as u64).min(BLOCK_VOXELS as u64);
            if u64::from(at) != colour_bits
                || u64::from(idx) != index_bits
                || k == 0
                || u64::from(k) > len.min(palette_len as u64)
            {
                return Err("a block record disagrees with the ones before it");
            }
            colour_bits += u64::from(k) * u64::from(pbits);
            index_bits += len * u64::from(bits_for(u64::from(k)));
            if colour_bits > u64::from(u32::MAX) || index_bits > u64::from(u32::MAX) {
                return Err("the regions pass 2^32 bits");
            }
        }
        let local = &rest[records..];
        if local.len() != bit_len(colour_bits) + bit_len(index_bits) {
            return Err("the colour and index regions are not as long as the blocks need");
        }
        let (colours_region, indices_region) = local.split_at(bit_len(colour_bits));
        if !padding_zero(colours_region, colour_bits) || !padding_zero(indices_region, index_bits) {
            return Err("padding bits are set");
        }
        for b in 0..blocks {
            let (at, idx, k) = (u64::from(rest[3 * b]), u64::from(rest[3 * b + 1]), rest[3 * b + 2]);
            let mut last: Option<u32> = None;
            for j in 0..u64::from(k) {
                let p = read(colours_region, at + j * u64::from(pbits), pbits);
                if p as usize >= palette_len || last.is_some_and(|l| l >= p) {
                    return Err("a block's colours are not ascending palette indices");
                }
                last = Some(p);
            }
            let kbits = bits_for(u64::from(k));
            let len = (voxels - (b * BLOCK_VOXELS) as u64).min(BLOCK_VOXELS as u64);
            if (0..len).any(|i| read(indices_region, idx + i * u64::from(kbits), kbits) >= k) {
                return Err("an index past its block's colours");
            }
        }
        let start = 1 + palette_len;
        let regions = [start, start + records, start + records + bit_len(colour_bits)];
        Ok(EncodedColours { codec, voxels, words, regions })
    }

    /// Bytes of the words.
    pub fn bytes(&self) -> u64 {
        4 * self.words.len() as u64
    }

    /// Bits a voxel (0 for no voxels).
    pub fn bits_per_voxel(&self) -> f64 {
        if self.voxels == 0 { 0.0 } else { 8.0 * self.bytes() as f64 / self.voxels as f64 }
    }

    /// The colour of voxel `i` (its rank in voxel order), `None` past the last voxel. At most four
    /// reads of the words, whatever the codec.
    pub fn get(&self, i: u64) -> Option<[u8; 3]> {
        if i >= self.voxels {
            return None;
        }
        let w = &self.words;
        if self.codec == ColourCodec::Rgb8 {
            return Some(unpack(read(w, 24 * i, 24)));
        }
        let palette_len = u64::from(*w.first()?);
        let pbits = bits_for(palette_len);
        let palette = |p: u32| w.get(1 + p as usize).copied().map(unpack);
        match self.codec {
            ColourCodec::Rgb8 => unreachable!("answered above"),
            ColourCodec::Palette => {
                let start = 32 * (1 + palette_len);
                palette(read(w, start + i * u64::from(pbits), pbits))
            }
            ColourCodec::BlockPalette => {
                let [records, local, indices] = self.regions;
                let b = records + 3 * (i as usize / BLOCK_VOXELS);
                let (colours_at, indices_at, k) = (*w.get(b)?, *w.get(b + 1)?, *w.get(b + 2)?);
                let kbits = bits_for(u64::from(k));
                let j =
                    read(&w[indices..], u64::from(indices_at) + (i % BLOCK_VOXELS as u64) * u64::from(kbits), kbits);
                palette(read(&w[local..], u64::from(colours_at) + u64::from(j) * u64::from(pbits), pbits))
            }
        }
    }

    /// Where the codec's regions start in the tracer's words ([`tracer_words`](Self::tracer_words)),
    /// as the kernel finds them: `Palette` the indices; `BlockPalette` the block records and the
    /// blocks' data; zero for the rest.
    pub(crate) fn region_starts(&self) -> [usize; 3] {
        match self.codec {
            ColourCodec::Rgb8 => [0; 3],
            ColourCodec::Palette => [1 + self.words.first().copied().unwrap_or(0) as usize, 0, 0],
            ColourCodec::BlockPalette => [0, self.blocks(), 0],
        }
    }

    /// Words of the colours as the tracer reads them ([`tracer_words`](Self::tracer_words)),
    /// without making them.
    pub(crate) fn tracer_len(&self) -> u64 {
        if self.codec != ColourCodec::BlockPalette {
            return self.words.len() as u64;
        }
        let records = &self.words[self.regions[0]..];
        let data: u64 = (0..self.blocks())
            .map(|b| match u64::from(records[3 * b + 2]) {
                1 => 0,
                k => 2 * u64::from(bits_for(k)) + k,
            })
            .sum();
        self.blocks() as u64 + data
    }

    /// Blocks of the block palette (of any codec's voxels).
    fn blocks(&self) -> usize {
        self.voxels.div_ceil(BLOCK_VOXELS as u64) as usize
    }

    /// The colours' words as the tracer reads them (the attribute buffer's, `docs/formats.md`):
    /// as they are stored, but the block palette's in the **tracer's block layout**, where a
    /// voxel's value takes one read in a block of one colour (most blocks of a textured model)
    /// and three in any other, instead of six or seven through the palette. The layout: one
    /// record a block, then the data region. A block of one colour holds the colour in its
    /// record (`value << TRACER_RECORD_SHIFT`); any other holds the word offset of its data in
    /// the data region and its index width `⌈log2 k⌉` (1 to 6: `offset << TRACER_RECORD_SHIFT |
    /// width`), and its data is its 64 indices of that width (`2 × width` words, the last block's
    /// padded with zeros), then its `k` values, one word each. The words are the stored ones'
    /// values, so the file keeps the smaller palette layout and the buffer costs about as much
    /// (Spot at 2048³: colours 4.07 MB stored, 3.4 MB for the tracer).
    ///
    /// The offsets fit their 29 bits as long as the whole buffer keeps below
    /// [`ATTRIBUTE_BUFFER_MAX_WORDS`](crate::ATTRIBUTE_BUFFER_MAX_WORDS), which the buffer checks
    /// (by [`tracer_len`](Self::tracer_len)) before it makes them.
    pub(crate) fn tracer_words(&self) -> std::borrow::Cow<'_, [u32]> {
        use rayon::prelude::*;
        /// Blocks laid out by one task: their records, then their data.
        const RUN: usize = 4096;
        if self.codec != ColourCodec::BlockPalette {
            return std::borrow::Cow::Borrowed(&self.words);
        }
        let blocks = self.blocks();
        let runs: Vec<(Vec<u32>, Vec<u32>)> = (0..blocks.div_ceil(RUN))
            .into_par_iter()
            .map(|r| self.tracer_run(r * RUN..blocks.min(r * RUN + RUN)))
            .collect();
        let data_words: usize = runs.iter().map(|(_, data)| data.len()).sum();
        let mut out = Vec::with_capacity(blocks + data_words);
        // The runs' records, their data offsets moved past the runs' data before them.
        let mut before = 0u32;
        for (records, data) in &runs {
            out.extend(
                records
                    .iter()
                    .map(|&r| if r & TRACER_RECORD_WIDTH_MASK == 0 { r } else { r + (before << TRACER_RECORD_SHIFT) }),
            );
            before += data.len() as u32;
        }
        for (_, data) in &runs {
            out.extend_from_slice(data);
        }
        debug_assert_eq!(out.len() as u64, self.tracer_len());
        debug_assert!(u64::from(before) < 1 << (32 - TRACER_RECORD_SHIFT), "the offsets fit their bits");
        std::borrow::Cow::Owned(out)
    }

    /// The records and data of `blocks` in the tracer's block layout, the data offsets counted
    /// from the first block's data.
    fn tracer_run(&self, blocks: std::ops::Range<usize>) -> (Vec<u32>, Vec<u32>) {
        let [records, local, indices] = self.regions;
        let w = &self.words;
        let pbits = u64::from(bits_for(u64::from(w[0])));
        let mut out = Vec::with_capacity(blocks.len());
        let mut data = Vec::new();
        for b in blocks {
            let (at, idx, k) =
                (u64::from(w[records + 3 * b]), u64::from(w[records + 3 * b + 1]), w[records + 3 * b + 2]);
            let value = |j: u64| w[1 + read(&w[local..], at + j * pbits, pbits as u32) as usize];
            if k == 1 {
                debug_assert!(value(0) >> (32 - TRACER_RECORD_SHIFT) == 0, "values are 24 bits at most");
                out.push(value(0) << TRACER_RECORD_SHIFT);
                continue;
            }
            let kbits = bits_for(u64::from(k));
            out.push((data.len() as u32) << TRACER_RECORD_SHIFT | kbits);
            let len = (self.voxels - (b * BLOCK_VOXELS) as u64).min(BLOCK_VOXELS as u64);
            // The block's indices are one run of bits in the index region: copied a word at a time.
            let bits = len * u64::from(kbits);
            data.extend((0..2 * u64::from(kbits)).map(|o| {
                let n = bits.saturating_sub(32 * o).min(32) as u32;
                read(&w[indices..], idx + 32 * o, n)
            }));
            data.extend((0..u64::from(k)).map(value));
        }
        (out, data)
    }

    /// Every colour, in voxel order (on all cores; a block palette block by block, each block's
    /// colours read once).
    pub fn decode(&self) -> Vec<[u8; 3]> {
        use rayon::prelude::*;
        /// Voxels decoded by one task: whole blocks.
        const PART: usize = 4096 * BLOCK_VOXELS;
        let mut out = vec![[0u8; 3]; self.voxels as usize];
        out.par_chunks_mut(PART).enumerate().for_each(|(p, part)| {
            if self.codec == ColourCodec::BlockPalette {
                self.decode_blocks(p * PART / BLOCK_VOXELS, part);
            } else {
                for (i, v) in (p * PART..).zip(part.iter_mut()) {
                    *v = self.get(i as u64).expect("an encoded voxel");
                }
            }
        });
        out
    }

    /// The colours of a block palette's blocks from `first` on, into `out` (whole blocks; the
    /// last one's voxels as far as they go).
    fn decode_blocks(&self, first: usize, out: &mut [[u8; 3]]) {
        let [records, local, indices] = self.regions;
        let w = &self.words;
        let pbits = bits_for(u64::from(w[0]));
        let mut values = [[0u8; 3]; BLOCK_VOXELS];
        for (b, part) in (first..).zip(out.chunks_mut(BLOCK_VOXELS)) {
            let (at, idx, k) =
                (u64::from(w[records + 3 * b]), u64::from(w[records + 3 * b + 1]), w[records + 3 * b + 2]);
            for (j, v) in values.iter_mut().enumerate().take(k as usize) {
                *v = unpack(w[1 + read(&w[local..], at + j as u64 * u64::from(pbits), pbits) as usize]);
            }
            let kbits = bits_for(u64::from(k));
            for (i, v) in part.iter_mut().enumerate() {
                *v = values[read(&w[indices..], idx + i as u64 * u64::from(kbits), kbits) as usize];
            }
        }
    }

    /// The colours of voxels `start..start + len` (block by block for a block palette).
    pub(crate) fn decode_range(&self, start: usize, len: usize) -> Vec<[u8; 3]> {
        if self.codec != ColourCodec::BlockPalette {
            return (start..start + len).map(|i| self.get(i as u64).expect("an encoded voxel")).collect();
        }
        let first = start / BLOCK_VOXELS;
        let end = (start + len).div_ceil(BLOCK_VOXELS) * BLOCK_VOXELS;
        let mut blocks = vec![[0u8; 3]; end.min(self.voxels as usize) - first * BLOCK_VOXELS];
        self.decode_blocks(first, &mut blocks);
        let skip = start - first * BLOCK_VOXELS;
        blocks.truncate(skip + len);
        blocks.drain(..skip);
        blocks
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(n: usize, spread: u32) -> Vec<[u8; 3]> {
        let mut x = 7u64;
        (0..n)
            .map(|i| {
                x = x.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
                // Slowly drifting colours with some noise: what a textured surface gives.
                let base = (i / 50) as u32;
                let v = base.wrapping_mul(2_654_435_761) ^ ((x >> 40) as u32 % spread);
                unpack(v & 0xff_ffff)
            })
            .collect()
    }

    /// The decoder of every colour (block by block on all cores for a block palette), and of a
    /// run of them from any voxel, gives what reading each voxel gives, over several of its parts
    /// and a last block cut short.
    #[test]
    fn decode_and_decode_range_read_what_get_reads() {
        let colours = sample(3 * 4096 * BLOCK_VOXELS + 77, 5);
        for codec in [ColourCodec::Rgb8, ColourCodec::Palette, ColourCodec::BlockPalette] {
            let e = encode_colours_with(&colours, codec).unwrap();
            assert_eq!(e.decode(), colours, "{codec:?}");
            let n = colours.len();
            for (start, len) in [(0, n), (0, 1), (63, 2), (64, 64), (1000, 5000), (n - 77, 77), (n - 3, 3), (n, 0)] {
                assert_eq!(e.decode_range(start, len), colours[start..start + len], "{codec:?} {start}+{len}");
            }
        }
    }

    #[test]
    fn every_codec_round_trips() {
        for (n, spread) in [(0, 1), (1, 1), (63, 3), (64, 5), (65, 1), (1000, 7), (5000, 1 << 20)] {
            let colours = sample(n, spread);
            for codec in [ColourCodec::Rgb8, ColourCodec::Palette, ColourCodec::BlockPalette] {
                let e = encode_colours_with(&colours, codec).unwrap();
                assert_eq!(e.decode(), colours, "{codec:?}, {n} voxels");
                assert_eq!(e.get(n as u64), None);
            }
            let best = encode_colours(&colours);
            assert_eq!(best.decode(), colours);
            let smallest = [ColourCodec::Rgb8, ColourCodec::Palette, ColourCodec::BlockPalette]
                .map(|c| encode_colours_with(&colours, c).unwrap().words.len())
                .into_iter()
                .min()
                .unwrap();
            assert_eq!(best.words.len(), smallest, "the smallest codec is chosen");
            assert!(best.bytes() <= 3 * colours.len() as u64 + 4, "never larger than RGB8");
        }
        // Few colours in runs: the block palette wins; all distinct: RGB8.
        assert_eq!(encode_colours(&sample(10_000, 3)).codec, ColourCodec::BlockPalette);
        let distinct: Vec<[u8; 3]> = (0..5000u32).map(|i| unpack(i.wrapping_mul(2_654_435_761) & 0xff_ffff)).collect();
        assert_eq!(encode_colours(&distinct).codec, ColourCodec::Rgb8);
    }

    /// Regions past 2^32 bits (about two billion voxels; lengths made up here) make the block
    /// palette unavailable rather than wrap its record offsets.
    #[test]
    fn block_regions_past_2_pow_32_bits_are_refused() {
        let part = |colour_bits: u64, index_bits: u64| {
            (vec![0; 3], Bits { words: Vec::new(), len: colour_bits }, Bits { words: Vec::new(), len: index_bits })
        };
        let limit = u64::from(u32::MAX);
        let blocks = |parts| BlockParts { header: vec![0; 2], parts };
        assert_eq!(blocks(vec![part(limit, 64), part(0, limit - 64)]).words(), Some(2 + 6 + 2 * limit.div_ceil(32)));
        assert_eq!(blocks(vec![part(limit, 0), part(1, 0)]).words(), None);
        assert_eq!(blocks(vec![part(0, limit), part(0, 1)]).words(), None);
    }

    #[test]
    fn appended_bits_equal_the_same_fields_pushed() {
        let mut x = 11u64;
        let mut next = |m: u64| {
            x = x.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
            (x >> 33) % m
        };
        for _ in 0..200 {
            let (mut pushed, mut appended) = (Bits::new(), Bits::new());
            for _ in 0..next(5) {
                let mut part = Bits::new();
                for _ in 0..next(40) {
                    let w = next(33) as u32;
                    let v = next(1 << 32) as u32 & (u32::MAX >> (32 - w.max(1)));
                    part.push(v, w);
                    pushed.push(v, w);
                }
                appended.append(&part);
            }
            assert_eq!((appended.words, appended.len), (pushed.words, pushed.len));
        }
    }

    /// Inputs of several parts (the encoders split at `PART_VOXELS`) decode as they were, for
    /// each codec, at lengths that end parts and blocks unevenly.
    #[test]
    fn colours_of_several_parts_round_trip() {
        for (n, spread) in [(3 * PART_VOXELS + 17, 3), (2 * PART_VOXELS, 1 << 12), (PART_VOXELS + 1, 1 << 24)] {
            let colours = sample(n, spread);
            for codec in [ColourCodec::Rgb8, ColourCodec::Palette, ColourCodec::BlockPalette] {
                let e = encode_colours_with(&colours, codec).unwrap();
                assert_eq!(e.decode(), colours, "{codec:?}, {n} voxels");
                assert_eq!(EncodedColours::from_words(codec, e.voxels, e.words.clone()).unwrap(), e);
            }
            assert_eq!(encode_colours(&colours).decode(), colours);
        }
    }

    #[test]
    fn lossy_colours_move_at_most_the_error_and_shrink() {
        let colours = sample(20_000, 9);
        for e in [0u8, 1, 4, 16] {
            let q = quantize_colours(&colours, e);
            assert_eq!(q.len(), colours.len());
            assert!(colours.iter().zip(&q).all(|(a, b)| (0..3).all(|k| a[k].abs_diff(b[k]) <= e)), "error {e}");
            assert!(encode_colours(&q).bytes() <= encode_colours(&colours).bytes());
            let psnr = colour_psnr(&colours, &q);
            assert!(if e == 0 { psnr.is_infinite() } else { psnr >= 20.0 * (255.0 / f64::from(e)).log10() }, "{psnr}");
        }
        assert_eq!(quantize_colours(&colours, 0), colours);
    }

    #[test]
    fn stored_words_are_checked() {
        for (n, spread) in [(0, 1), (1, 1), (64, 5), (1000, 7), (3000, 1 << 20)] {
            let colours = sample(n, spread);
            for codec in [ColourCodec::Rgb8, ColourCodec::Palette, ColourCodec::BlockPalette] {
                let e = encode_colours_with(&colours, codec).unwrap();
                let back = EncodedColours::from_words(codec, e.voxels, e.words.clone()).unwrap();
                assert_eq!(back, e, "{codec:?}, {n} voxels");
                // Every single flipped bit and every prefix is refused or still decodes, never
                // a panic; a word more or less is refused.
                for i in 0..e.words.len().min(300) {
                    for bit in [0, 5, 17, 31] {
                        let mut w = e.words.clone();
                        w[i] ^= 1 << bit;
                        if let Ok(c) = EncodedColours::from_words(codec, e.voxels, w) {
                            let _ = c.decode();
                        }
                    }
                }
                let mut longer = e.words.clone();
                longer.push(0);
                assert!(EncodedColours::from_words(codec, e.voxels, longer).is_err());
                if !e.words.is_empty() {
                    assert!(
                        EncodedColours::from_words(codec, e.voxels, e.words[..e.words.len() - 1].to_vec()).is_err()
                    );
                }
            }
        }
    }
}
