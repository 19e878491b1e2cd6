//! Rank queries on a bitmap: the number of set bits below a position, in constant time, from the
//! count of set bits before each 64-bit word (4 bytes a word beside the bitmap's 8).
//!
//! Used where a sorted set of integers must map each member to its index: the palette of the
//! colour codecs (a bit per 24-bit colour) and the node starts of a word buffer's level.

/// A bitmap with the count of set bits before each of its words.
pub(crate) struct RankedBits {
    words: Vec<u64>,
    before: Vec<u32>,
    ones: u32,
}

impl RankedBits {
    /// Ranks over `words` (bit `i % 64` of word `i / 64` is position `i`).
    pub(crate) fn new(words: Vec<u64>) -> RankedBits {
        let mut before = Vec::with_capacity(words.len());
        let mut ones = 0u32;
        for w in &words {
            before.push(ones);
            ones += w.count_ones();
        }
        RankedBits { words, before, ones }
    }

    /// The bitmap of `positions`, all below `len`, with its ranks.
    pub(crate) fn of_positions(positions: impl Iterator<Item = usize>, len: usize) -> RankedBits {
        let mut words = vec![0u64; len.div_ceil(64)];
        for i in positions {
            words[i / 64] |= 1 << (i % 64);
        }
        RankedBits::new(words)
    }

    /// The number of set bits below position `i`.
    #[inline]
    pub(crate) fn rank(&self, i: usize) -> u32 {
        let (w, bit) = (i / 64, i % 64);
        self.before[w] + (self.words[w] & ((1u64 << bit) - 1)).count_ones()
    }

    /// Whether position `i` is set.
    #[inline]
    pub(crate) fn contains(&self, i: usize) -> bool {
        self.words[i / 64] >> (i % 64) & 1 == 1
    }

    /// The number of set bits.
    pub(crate) fn ones(&self) -> u32 {
        self.ones
    }

    /// The set positions, ascending.
    pub(crate) fn positions(&self) -> impl Iterator<Item = usize> + '_ {
        self.words.iter().enumerate().flat_map(|(i, &w)| {
            let mut m = w;
            std::iter::from_fn(move || {
                (m != 0).then(|| {
                    let p = i << 6 | m.trailing_zeros() as usize;
                    m &= m - 1;
                    p
                })
            })
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranks_count_the_set_positions_below() {
        let set = [0usize, 1, 63, 64, 65, 200, 1000];
        let r = RankedBits::of_positions(set.iter().copied(), 1001);
        assert_eq!(r.ones(), set.len() as u32);
        assert_eq!(r.positions().collect::<Vec<_>>(), set);
        for (k, &p) in set.iter().enumerate() {
            assert!(r.contains(p));
            assert_eq!(r.rank(p), k as u32);
        }
        assert!(!r.contains(2) && !r.contains(999));
        assert_eq!(r.rank(999), 6);
    }
}
