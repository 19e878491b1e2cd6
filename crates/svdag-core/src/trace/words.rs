//! Twin of `shaders/words.wgsl` (and `words_split.wgsl`): word `i` of the buffer. On the CPU the
//! buffer is one slice however large; on the GPU it may be split over several bindings.

/// Word `i` of the buffer.
#[inline]
pub fn word(words: &[u32], i: u32) -> u32 {
    words[i as usize]
}
