//! `.svdag` loading: header, checksum, structure, voxel count; then what the tools do with a file.
//! Part files (kind 3, of region builds) too: loaded as parts, and merged.
#![no_main]

mod common;

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let path = common::scratch().join("in.svdag");
    std::fs::write(&path, data).expect("scratch write");
    // Half of the inputs get valid checksums (the header's over header and body, each attribute
    // section's over the section: the colours', the normals', then a part's), so that the structural checks
    // behind them are reached.
    if data.len() >= 80 && data[0] & 1 == 1 {
        let mut fixed = data.to_vec();
        let words = u64::from_le_bytes(fixed[64..72].try_into().expect("8 bytes"));
        let end = usize::try_from(words).ok().and_then(|w| w.checked_mul(4)).and_then(|n| n.checked_add(80)).map_or(fixed.len(), |e| e.min(fixed.len()));
        let crc = crc32(&fixed[..72], &fixed[80..end]);
        fixed[72..76].copy_from_slice(&crc.to_le_bytes());
        let mut at = end;
        for _ in 0..3 {
            // A section: 24 bytes of head (its word count at bytes 16–23), the words, the CRC.
            let Some(head) = fixed.get(at..at + 24) else { break };
            let words = u64::from_le_bytes(head[16..24].try_into().expect("8 bytes"));
            let len = usize::try_from(words).ok().and_then(|w| w.checked_mul(4)).and_then(|n| n.checked_add(28));
            let Some(last) = len.and_then(|l| at.checked_add(l)).filter(|&e| e <= fixed.len()).map(|e| e - 4) else {
                break;
            };
            let crc = crc32(&fixed[at..last], &[]);
            fixed[last..last + 4].copy_from_slice(&crc.to_le_bytes());
            at = last + 4;
        }
        std::fs::write(&path, &fixed).expect("scratch write");
    }
    if let Ok(part) = svdag_core::Part::load_within(&path, &common::budget()) {
        let body = svdag_core::WordBuffer::from_dag(part.dag()).expect("a loaded part encodes");
        assert_eq!(body.voxel_count(), part.voxels(), "a part's voxel count is its body's");
        let options = svdag_core::BuildOptions { budget: common::budget(), ..Default::default() };
        let merged = svdag_core::merge_parts(&[&path], &options, &svdag_core::NoProgress);
        if part.region().count() == 1 {
            assert_eq!(merged.expect("a whole-grid part merges").stats().voxels, part.voxels());
        }
    }
    if let Ok(file) = svdag_core::SvdagFile::load_within(&path, &common::budget()) {
        common::exercise(file.buffer());
        let _ = file.buffer().decode();
        if let Some(c) = file.colours() {
            assert_eq!(c.decode().len() as u64, file.voxels(), "a colour a voxel");
        }
        if let Some(n) = file.normals() {
            assert!((0..file.voxels()).all(|i| n.get(i).is_some()), "a normal a voxel");
        }
        // What the tracer is given: the attribute buffer, and the colours and normals of a few voxels.
        if (file.colours().is_some() || file.normals().is_some()) && file.voxels() <= 100_000 {
            let buffer = svdag_core::AttributeBuffer::new(file.buffer(), file.colours(), file.normals())
                .expect("a loaded file's attributes fit the tracer");
            // Moved apart (as the browser's worker does), the same buffer.
            let (c, n) = svdag_core::AttributeBuffer::in_buffer_order(file.buffer(), file.colours(), file.normals())
                .expect("the attributes move as they fit");
            let apart = svdag_core::AttributeBuffer::from_buffer_order(file.buffer(), c.as_ref(), n.as_ref())
                .expect("the moved attributes fit");
            assert_eq!(apart.words(), buffer.words(), "the buffer from the moved attributes");
            for (i, v) in file.buffer().voxels().take(64).enumerate() {
                let v = svdag_core::morton_decode(v);
                assert_eq!(buffer.colour(file.buffer(), v), file.colours().and_then(|c| c.get(i as u64)), "each voxel its own colour");
                assert_eq!(buffer.normal_code(file.buffer(), v), file.normals().and_then(|n| n.get(i as u64)), "and normal");
            }
        }
    }
});

/// CRC-32 (IEEE) of two slices, bit by bit (no dependency; speed does not matter here).
fn crc32(a: &[u8], b: &[u8]) -> u32 {
    let mut crc = !0u32;
    for &byte in a.iter().chain(b) {
        crc ^= u32::from(byte);
        for _ in 0..8 {
            crc = if crc & 1 == 1 { (crc >> 1) ^ 0xEDB8_8320 } else { crc >> 1 };
        }
    }
    !crc
}
