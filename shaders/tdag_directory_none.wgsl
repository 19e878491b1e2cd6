// The SVO and DAG variants bind no directory (tdag_directory.wgsl): their `tdag_record` reads the
// buffer, and is never called (SYMMETRIC is 0).

// Word `i` of the buffer.
fn tdag_record(i: u32) -> u32 {
    return word(i);
}
